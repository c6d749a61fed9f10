"""The process's peak resident memory, as the kernel counts it (Linux), for `--timings`.

`reset_peak` sets the high-water mark back to what the process holds now (writing 5 to
/proc/self/clear_refs, Linux 4.0 and later), so that a worker's peak is that of the file it
is analysing, not of the biggest file it analysed before; `peak_bytes` reads the mark
(VmHWM in /proc/self/status). Elsewhere, or where the mark cannot be reset, nothing is
measured: a peak that might be another file's is not reported.
"""

from __future__ import annotations

_STATUS = "/proc/self/status"
_CLEAR_REFS = "/proc/self/clear_refs"


def _status_bytes(field: str) -> int | None:
    """A `kB` line of /proc/self/status in bytes, or None where there is none."""
    try:
        with open(_STATUS, encoding="ascii") as status:
            for line in status:
                if line.startswith(field + ":"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def reset_peak() -> bool:
    """Set the peak back to the current resident size; True if it was (the mark then reads
    no more than the resident size did a moment before, plus what was touched since)."""
    try:
        with open(_CLEAR_REFS, "w", encoding="ascii") as refs:
            refs.write("5")
    except OSError:
        return False
    peak, now = _status_bytes("VmHWM"), _status_bytes("VmRSS")
    # the reset worked if the mark is back near the resident size (pages touched between
    # the two reads can raise it a little)
    return peak is not None and now is not None and peak <= now + (64 << 20)


def peak_bytes() -> int | None:
    """The peak resident size since the last `reset_peak` (or the process's start)."""
    return _status_bytes("VmHWM")
