"""Process lifetimes: children die with their parent, and SIGTERM/SIGHUP stop a run cleanly.

Why: a CI cancel or the OOM killer ends `meshcheck check` with SIGTERM or SIGKILL. Its
workers, blocked reading their pipe, used to live on forever (PPID 1, hundreds of MB each), and
`fix`'s engine child with them. Every child we start asks the kernel to kill it when its parent
dies (Linux `PR_SET_PDEATHSIG`); where that does not exist, closing the pipe ends a worker
does not own lets it see EOF. SIGTERM and SIGHUP are handled like Ctrl-C (partial summary,
temporary files removed) and exit 128 + the signal number, as shells expect.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
from collections.abc import Iterator

_PR_SET_PDEATHSIG = 1


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised where Ctrl-C would be, so the same cleanup runs."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def die_with_parent(parent_pid: int) -> None:
    """Have the kernel SIGKILL this process when its parent dies (Linux); exit now if the
    parent is already gone (it may have died before the request was made)."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent_pid:
        os._exit(1)


def exit_status(stop: BaseException) -> int:
    """128 + the signal that stopped the run (SIGINT for Ctrl-C)."""
    return 128 + int(getattr(stop, "signum", signal.SIGINT))


def signal_name(stop: BaseException) -> str:
    signum = int(getattr(stop, "signum", signal.SIGINT))
    return (
        "interrupted" if signum == signal.SIGINT else f"terminated ({signal.Signals(signum).name})"
    )


@contextlib.contextmanager
def terminate_as_interrupt() -> Iterator[None]:
    """Within the block, SIGTERM and SIGHUP raise `Terminated` (a KeyboardInterrupt) in the
    main thread, unless they were ignored when we started (nohup keeps them ignored)."""

    def raise_terminated(signum: int, _frame: object) -> None:
        raise Terminated(signum)

    previous = {}
    for signum in (signal.SIGTERM, signal.SIGHUP):
        try:
            if signal.getsignal(signum) is signal.SIG_IGN:
                continue
            previous[signum] = signal.signal(signum, raise_terminated)
        except (ValueError, OSError):  # not the main thread, or no such signal here
            pass
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
