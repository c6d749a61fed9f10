"""The worker process analysing this file died (a signal, or the out-of-memory killer).

What it detects:
    A batch worker that ended while analysing the file: a segfault in a native library, the
    kernel's OOM killer, or the `--max-memory` limit. The message names the signal. A fresh
    worker takes over and the other files are still reported.

Why it matters:
    One corrupt file must never stop an audit of a thousand; and a crash is a finding about
    the file (and possibly a bug to report), not a silent gap in the report.

Example:
    A file far larger than `--max-memory` allows.

How to fix:
    Re-run that file alone to see the reason; raise `--max-memory`; report the file.

Options:
    `--max-memory`.
"""

CODE = "MC014"
NAME = "worker-crashed"
SEVERITY = "error"
SUMMARY = "The worker analysing this file died (signal or out of memory)."
OPTIONS = ("max-memory",)
