"""meshcheck itself failed on this file (a bug: please report it with the file).

What it detects:
    An unexpected exception inside meshcheck while analysing the file. The file gets an
    error record, the other files are still analysed, and the run exits with code 3.

Why it matters:
    A validator's own bug must never pass as a clean file, nor stop a batch audit.

Example:
    None ships: each one found is a bug to fix and a fixture to add.

How to fix:
    Report it with the file; run with `--select` to work around the failing check.

Options:
    None.
"""

CODE = "MC090"
NAME = "internal-error"
SEVERITY = "error"
SUMMARY = "meshcheck failed on this file (a bug in meshcheck)."
