"""Run one command as a child process and measure what a user would pay for it.

Wall time is taken around the whole process (spawn, interpreter start, imports, work, exit).
Peak RSS is the kernel's `ru_maxrss` of the child as reaped by `wait4` — but not reaped by the
harness itself: Linux folds the high-water mark of the address space a process had before
`exec` into its `ru_maxrss`, and Python's subprocess spawns with vfork, so a child started
straight from the harness reports at least the harness's own peak (hundreds of MiB once it has
generated a big mesh). So the child is started through a small intermediary whose forked copy
is tiny: GNU time (`/usr/bin/time -f %M`, ~1 MiB) when it is installed, else a stdlib-only
`python -S -I` launcher (~6 MiB) that forks, resets the peak via /proc/self/clear_refs, execs,
and reports `wait4`'s rusage and its own wall clock. For a child that forks workers the figure
is the largest single process of the tree, not their sum.

Output goes to temporary files rather than pipes so a chatty child can neither block nor make
the harness spend CPU while the clock runs. A timeout kills the child's whole process group, so a
hung peer costs a bounded time and is recorded, never fatal.
"""

from __future__ import annotations

import contextlib
import functools
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

GNU_TIME = "/usr/bin/time"

# Fallback launcher: fork (not vfork), reset the inherited peak, exec, wait4, report.
LAUNCHER_SRC = """\
import json, os, sys, time
out, argv = sys.argv[1], sys.argv[2:]
t0 = time.perf_counter()
pid = os.fork()
if pid == 0:
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
    except OSError:
        pass
    try:
        os.execvp(argv[0], argv)
    except OSError as e:
        os.write(2, ("cannot start %s: %s\\n" % (argv[0], e)).encode())
    os._exit(127)
_, st, ru = os.wait4(pid, 0)
wall = time.perf_counter() - t0
with open(out, "w") as f:
    json.dump({"wall": wall, "maxrss_kib": ru.ru_maxrss}, f)
code = os.waitstatus_to_exitcode(st)
os._exit(code if code >= 0 else 128 - code)
"""


@dataclass(frozen=True)
class Run:
    """One finished (or killed) child process."""

    argv: tuple[str, ...]
    returncode: int | None  # None when it could not be started
    wall: float  # seconds
    maxrss_mib: float  # NaN when unknown (killed before it could be read)
    stdout: str
    stderr: str
    timed_out: bool = False

    def stderr_tail(self, lines: int = 8) -> str:
        """The last lines of stderr (or stdout when stderr is empty), for failure reports."""
        text = self.stderr.strip() or self.stdout.strip()
        return "\n".join(text.splitlines()[-lines:])


_FORCED: list[str] = []


def force_rss_method(name: str) -> None:
    """Use 'gnu-time' or 'launcher' regardless of what is installed ('auto' to detect)."""
    _FORCED[:] = [] if name == "auto" else [name]


def rss_method() -> str:
    """'gnu-time' when /usr/bin/time is GNU time, else 'launcher' (the python -S fallback)."""
    return _FORCED[0] if _FORCED else _detect()


@functools.cache
def _detect() -> str:
    try:
        res = subprocess.run(
            [GNU_TIME, "--version"], capture_output=True, text=True, timeout=10, check=False
        )
    except (OSError, subprocess.SubprocessError):
        return "launcher"
    return "gnu-time" if "GNU" in res.stdout + res.stderr else "launcher"


def run_measured(
    argv: list[str], *, cwd: Path, timeout: float, env: dict[str, str] | None = None
) -> Run:
    """Run argv to completion (or until `timeout` s), returning time, peak RSS and output."""
    method = rss_method()
    with (
        tempfile.TemporaryFile() as out,
        tempfile.TemporaryFile() as err,
        tempfile.NamedTemporaryFile("r", suffix=".rusage") as usage,
    ):
        if method == "gnu-time":
            wrapped = [GNU_TIME, "-q", "-f", "%M", "-o", usage.name, *argv]
        else:
            wrapped = [sys.executable, "-S", "-I", "-c", LAUNCHER_SRC, usage.name, *argv]
        t0 = time.perf_counter()
        try:
            proc = subprocess.Popen(
                wrapped,
                cwd=cwd,
                env=env,
                stdin=subprocess.DEVNULL,
                stdout=out,
                stderr=err,
                start_new_session=True,
            )
        except OSError as exc:
            return Run(tuple(argv), None, 0.0, math.nan, "", f"cannot start: {exc}")
        killed = threading.Event()

        def kill_group() -> None:
            killed.set()
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)

        timer = threading.Timer(timeout, kill_group)
        timer.start()
        try:
            proc.wait()
        except BaseException:
            kill_group()
            proc.wait()
            raise
        finally:
            timer.cancel()
        wall = time.perf_counter() - t0
        maxrss, inner_wall = _read_usage(Path(usage.name), method)
        if inner_wall is not None:  # the launcher's own clock excludes its interpreter start
            wall = inner_wall
        out.seek(0)
        err.seek(0)
        return Run(
            tuple(argv),
            proc.returncode,
            wall,
            maxrss,
            out.read().decode("utf-8", "replace"),
            err.read().decode("utf-8", "replace"),
            killed.is_set(),
        )


def _read_usage(path: Path, method: str) -> tuple[float, float | None]:
    """(peak RSS MiB, inner wall s or None) from the intermediary's report; NaN if absent."""
    try:
        text = path.read_text().strip()
    except OSError:
        return math.nan, None
    try:
        if method == "gnu-time":  # last line is %M in KiB (earlier lines: abnormal exits)
            return int(text.splitlines()[-1]) / 1024.0, None
        data = json.loads(text)
        return data["maxrss_kib"] / 1024.0, float(data["wall"])
    except (ValueError, IndexError, KeyError):
        return math.nan, None
