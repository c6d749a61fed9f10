"""Writing the user's output files: atomically, never over what is not a regular file.

Why one module: reports (`-o`), baselines (`--write-baseline`) and repaired meshes (`fix -o`)
must all follow the same rules, found the hard way as root:
- a target that exists and is not a regular file is never renamed over: `-o /dev/null` once
  turned the device into a world-writable regular file. Character devices and FIFOs
  (`/dev/stdout`, `/dev/null`, a named pipe a reader waits on) are written to directly, as
  `sort -o` does; directories, sockets and block devices are refused;
- a symlink is written through: its final target is replaced atomically, the link stays;
- a regular target is replaced by a temporary file in its own folder, fsynced, then renamed,
  so a reader never sees half a file and a crash leaves the old one. The temporary name ends
  in `.meshcheck-partial`, so a folder scan never takes it for a mesh; it is removed on every
  exit path that reaches Python (errors, Ctrl-C, SIGTERM).
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile

PARTIAL_SUFFIX = ".meshcheck-partial"


class TargetError(OSError):
    """A target that cannot be written the way we write (a directory, a socket…)."""


def resolve(path: str) -> tuple[str, str]:
    """(kind, real path) of a target: kind is "new", "regular" or "stream" (device/FIFO)."""
    real = os.path.realpath(path)
    try:
        mode = os.stat(real).st_mode
    except FileNotFoundError:
        return "new", real
    if stat.S_ISREG(mode):
        return "regular", real
    if stat.S_ISCHR(mode) or stat.S_ISFIFO(mode):
        return "stream", real
    what = "a directory" if stat.S_ISDIR(mode) else "not a regular file, device or FIFO"
    raise TargetError(f"{path} is {what}")


def mode_for(path: str) -> int:
    """An existing file's permission bits, else the usual 0o666 less the umask."""
    try:
        return stat.S_IMODE(os.stat(path).st_mode)
    except OSError:
        mask = os.umask(0)
        os.umask(mask)
        return 0o666 & ~mask


def stage(path: str, data: bytes) -> str:
    """Write `data` to a new fsynced temporary file beside `path`'s real target; its name."""
    _, real = resolve(path)
    folder = os.path.dirname(real)
    fd, temp = tempfile.mkstemp(prefix=".meshcheck-", suffix=PARTIAL_SUFFIX, dir=folder)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
    except BaseException:
        discard(temp)
        raise
    return temp


def install(temp: str, path: str) -> None:
    """Put a staged file in place of `path`: renamed over a regular file (keeping its mode) or
    the real target of a symlink; copied into a device or FIFO, which stays what it is."""
    kind, real = resolve(path)
    if kind == "stream":
        with open(temp, "rb") as source, open(real, "wb") as sink:
            while chunk := source.read(1 << 20):
                sink.write(chunk)
        discard(temp)
        return
    os.chmod(temp, mode_for(real))
    if kind == "regular":
        _keep_owner(temp, real)
    os.replace(temp, real)
    fsync_folder(os.path.dirname(real))


def _keep_owner(temp: str, real: str) -> None:
    """Give the new file the old one's owner and group where the process may (as `sed -i`
    does): a repair run as root must not hand a user's file to root."""
    try:
        old = os.stat(real)
        if (old.st_uid, old.st_gid) != (os.getuid(), os.getgid()):
            os.chown(temp, old.st_uid, old.st_gid)
    except (OSError, AttributeError):  # not permitted, or no chown on this platform
        pass


def write(path: str, data: bytes) -> None:
    """Write `data` to `path` by the rules above."""
    kind, real = resolve(path)
    if kind == "stream":
        with open(real, "wb") as sink:
            sink.write(data)
        return
    temp = stage(real, data)
    try:
        install(temp, real)
    finally:
        discard(temp)


def discard(temp: str | None) -> None:
    """Remove a staged file if it is still there."""
    if temp:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temp)


def fsync_folder(folder: str) -> None:
    """Make a rename in `folder` durable (best effort: not every file system allows it)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
