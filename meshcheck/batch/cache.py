"""The result cache: a FileReport keyed by file content, meshcheck's code and the options.

The code is its version and a fingerprint of every file of the installed package (see
`_code_fingerprint`): an edited check message, a rebuilt kernel or a new schema is a miss.

A second run over an unchanged repository reads each file and hashes it, but skips the
analysis. An entry is `<folder>/<first 2 hex digits of its key>/<key>.json`: a JSON envelope
holding the report as JSON text (nothing is unpickled). It is written to a temporary file
(O_CREAT|O_EXCL|O_NOFOLLOW, mode 0600) that is renamed into place; a write that fails (a full
disk) removes its temporary file.

The cache folder is untrusted input: it may be restored from a CI artifact or shared through
`--cache-dir`. So an entry is used only if

- its HMAC-SHA256 verifies. The secret is 32 random bytes in `<user cache root>/meshcheck.key`
  (`~/.cache/meshcheck.key` on Linux), created once with O_CREAT|O_EXCL and mode 0600 - beside
  the default cache folder, not in it, so an artifact of the folder does not carry the key. The
  MAC covers the entry's key and its report text, so entry A's content under entry B's name
  fails. A key file that is a symlink, not a regular file, not owned by the user or open to
  group or others turns the cache off. A cache folder therefore only serves the user (and the
  machine) that wrote it: entries from anywhere else are misses.
- its report passes `record_problem`: the fields of a file record (`report-v1.schema.json`)
  with their types, and nothing else; no C0/C1 control character in any string.

Anything else is a miss, never an error: the entry is removed and the file analysed again.
`put` stores no record that `get` would refuse, and stores `path` as "" (an entry is shared by
every file with the same bytes and extension; the caller sets the path).

Folders are checked like OpenSSH's StrictModes: the cache folder and each shard folder are
used only if they are real folders (not symlinks), owned by the current user and not writable
by group or others. Otherwise that folder is not used (no cache, silently; `refusal` says why,
for a caller that wants to warn). Files are opened relative to the checked folder's descriptor
with O_NOFOLLOW, so a folder swapped for a symlink afterwards is not followed either.

Pruning: the first `put` of a process prunes the folder, unless another process did within
PRUNE_INTERVAL (one hour; a `.pruned` stamp in the folder). Entries not used for MAX_AGE_DAYS
(30; a hit refreshes an entry's mtime at most once a day) are removed, then the least recently
used until the entries total at most MAX_BYTES (256 MiB), and temporary files over an hour old
(left by a crash). A run can exceed the cap by its own new entries until the next prune.
MESHCHECK_CACHE_MAX_BYTES and MESHCHECK_CACHE_MAX_AGE_DAYS (numbers) override the two limits.
"""

from __future__ import annotations

import contextlib
import errno
import functools
import hashlib
import hmac
import json
import math
import os
import re
import secrets
import stat
import time
from collections.abc import Callable
from typing import Any

from meshcheck._version import __version__
from meshcheck.io.registry import NAMES

MAX_BYTES = 256 * 1024 * 1024  # entries above this total are pruned, least recently used first
MAX_AGE_DAYS = 30.0  # entries not used for this long are pruned
PRUNE_INTERVAL = 3600.0  # seconds between two prunes of one folder, across processes
TOUCH_AFTER = 86400.0  # a hit refreshes an entry's mtime if it is older than this
TEMP_MAX_AGE = 3600.0  # a temporary file older than this was left by a crash
MAX_ENTRY_BYTES = 1 << 20  # larger entries are neither written nor read
KEY_FILE = "meshcheck.key"
STAMP = ".pruned"
FORMAT = "meshcheck-cache/v2"

_KEY = re.compile(r"[0-9a-f]{64}-[0-9a-f]{32}-[0-9a-z]{1,16}")
_SHARD = re.compile(r"[0-9a-f]{2}")
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_DIRECTORY = getattr(os, "O_DIRECTORY", 0)
_NONBLOCK = getattr(os, "O_NONBLOCK", 0)  # a FIFO planted under an entry's name never blocks
_FLAGS = getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_BINARY", 0)
_READ = os.O_RDONLY | _NOFOLLOW | _NONBLOCK | _FLAGS
_OPEN_DIR = os.O_RDONLY | _DIRECTORY | _NOFOLLOW | _FLAGS
_CREATE = os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW | _FLAGS
_STAMP_FLAGS = os.O_WRONLY | os.O_CREAT | _NOFOLLOW | _NONBLOCK | _FLAGS
# *at() calls (POSIX): every file is opened relative to a checked folder's descriptor
_AT = (
    bool(_DIRECTORY)
    and {os.open, os.mkdir, os.unlink, os.rename, os.stat} <= os.supports_dir_fd
    and os.scandir in os.supports_fd
)
_MISSING = "does not exist"


def default_dir() -> str:
    import platformdirs

    return platformdirs.user_cache_dir("meshcheck", appauthor=False)


def key_path() -> str:
    """The MAC secret: in the user's cache root, beside (not in) the default cache folder."""
    import platformdirs

    return os.path.join(platformdirs.user_cache_dir(appauthor=False), KEY_FILE)


def options_digest(options: Any) -> str:
    text = json.dumps(options.cache_dict(), sort_keys=True)
    return hashlib.sha256(f"{__version__}\n{_code_fingerprint()}\n{text}".encode()).hexdigest()[:32]


_SKIPPED_DIRS = frozenset({"__pycache__"})  # bytecode caches: written by runs
_SKIPPED_SUFFIXES = (".pyc", ".pyo")


@functools.cache
def _code_fingerprint() -> str:
    """SHA-256 over every file of the installed package: relative path, size and bytes.

    A cached report must come from the code that runs now, and a check's message, a compiled
    kernel or the report schema is as much that code as `runner.py` is - so every file under
    the `meshcheck` package folder counts (`.py`, `.so`/`.pyd`, `.c`, JSON, the viewer's
    assets), wherever this module sits in it. Only `__pycache__` and stray bytecode are left
    out: runs write them, and they would make each process's fingerprint differ.

    Content, not mtimes: a fresh checkout or an unpacked wheel with the same bytes reuses the
    cache, an edit that keeps the size and the mtime does not. Files are taken in the order of
    their relative paths (with `/`), each framed by its path and length, so the same tree gives
    the same digest anywhere. The package is about 2 MB; it is read once per process (cached
    here), and only by a run that uses the cache.

    A package that is not a plain folder (a zip import) or a file that cannot be read gives a
    fingerprint of its own to this process: no report is reused, which only costs time.
    """
    # the package folder is the one above this module's (meshcheck/batch/cache.py): found
    # from here, without importing the package from below it
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    if not os.path.isfile(os.path.join(root, "__init__.py")):
        return secrets.token_hex(32)  # not a plain package folder: nothing is reused
    digest = hashlib.sha256(b"meshcheck-code/v1\0")
    files: list[tuple[str, str]] = []
    for folder, folders, names in os.walk(root):
        folders[:] = [name for name in folders if name not in _SKIPPED_DIRS]
        relative = os.path.relpath(folder, root).replace(os.sep, "/")
        prefix = "" if relative == "." else relative + "/"
        for name in names:
            if not name.endswith(_SKIPPED_SUFFIXES):
                files.append((prefix + name, os.path.join(folder, name)))
    if not files:
        return secrets.token_hex(32)  # not a folder we can read: nothing is reused
    for relative, path in sorted(files):
        try:
            with open(path, "rb") as handle:
                data = handle.read()
        except OSError:
            return secrets.token_hex(32)  # vanished or unreadable: nothing is reused
        label = relative.encode("utf-8", "surrogateescape")
        digest.update(len(label).to_bytes(8, "big") + label + len(data).to_bytes(8, "big"))
        digest.update(data)
    return digest.hexdigest()


def key(data: bytes, digest: str, path: str = "") -> str:
    """Content hash + options digest + the extension (which picks the reader)."""
    extension = os.path.splitext(path)[1].lower().lstrip(".") or "none"
    return hashlib.sha256(data).hexdigest() + "-" + digest + "-" + extension


def get(folder: str, entry_key: str) -> dict | None:
    """The cached report for `entry_key`, or None: missing, unauthentic or malformed."""
    try:
        return _get(folder, entry_key)
    except OSError:
        return None


def put(folder: str, entry_key: str, report: dict) -> None:
    """Store `report` under `entry_key`; a cache that cannot be written only costs time."""
    with contextlib.suppress(OSError):
        _put(folder, entry_key, report)


def _get(folder: str, entry_key: str) -> dict | None:
    if not isinstance(entry_key, str) or not _KEY.fullmatch(entry_key):
        return None
    secret = _secret()
    if secret is None:
        return None
    root = _open_dir(None, os.path.abspath(folder), create=False)
    if isinstance(root, str):
        return None
    with root:
        shard = _open_dir(root, entry_key[:2], create=False)
        if isinstance(shard, str):
            return None
        with shard:
            return _read_entry(shard, entry_key, secret)


def _put(folder: str, entry_key: str, report: dict) -> None:
    if not isinstance(entry_key, str) or not _KEY.fullmatch(entry_key):
        return
    if not isinstance(report, dict):
        return
    record = dict(report, path="")
    if record_problem(record) is not None:
        return
    text = json.dumps(record, allow_nan=False)
    secret = _secret()
    if secret is None:
        return
    envelope = {"format": FORMAT, "key": entry_key, "mac": _mac(secret, entry_key, text)}
    data = json.dumps({**envelope, "report": text}).encode("ascii")
    if len(data) > MAX_ENTRY_BYTES:
        return
    root = _open_dir(None, os.path.abspath(folder), create=True)
    if isinstance(root, str):
        return
    with root:
        shard = _open_dir(root, entry_key[:2], create=True)
        if isinstance(shard, str):
            return
        with shard:
            _write_entry(shard, entry_key + ".json", data)
        _maybe_prune(root)


def refusal(folder: str) -> str | None:
    """Why `folder` cannot serve as the cache, or None (it can, or will be made on first use).

    `get` and `put` quietly do nothing for such a folder; a caller can show this once.
    """
    root = _open_dir(None, os.path.abspath(folder), create=False)
    if isinstance(root, str):
        if root != _MISSING:
            return f"cache folder {folder} {root}"
    else:
        root.close()
    if _secret() is None:
        return str(_SECRETS.get(_key_path_or_none() or "", "no cache key"))
    return None


# --- the secret ---------------------------------------------------------------------------

_SECRETS: dict[str, bytes | str] = {}  # key file -> its secret, or why there is none


def _key_path_or_none() -> str | None:
    try:
        return key_path()
    except Exception:  # no home folder, platformdirs unusable: no cache
        return None


def _secret() -> bytes | None:
    path = _key_path_or_none()
    if path is None:
        return None
    if path not in _SECRETS:
        _SECRETS[path] = _load_secret(path)
    found = _SECRETS[path]
    return found if isinstance(found, bytes) else None


def _load_secret(path: str) -> bytes | str:
    found = _read_secret(path)
    if found is None:
        with contextlib.suppress(OSError):  # another process may have made it: read again
            _create_secret(path)
        found = _read_secret(path)
    return f"cache key {path} cannot be created" if found is None else found


def _read_secret(path: str) -> bytes | str | None:
    """The key file's 32 bytes, None if it is missing, or why it is refused."""
    try:
        fd = os.open(path, _READ)
    except FileNotFoundError:
        return None
    except OSError as error:  # ELOOP: a symlink
        return f"cache key {path} cannot be opened ({error.strerror})"
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            return f"cache key {path} is not a regular file"
        if hasattr(os, "geteuid"):
            if info.st_uid != os.geteuid():
                return f"cache key {path} is not owned by the current user"
            if info.st_mode & 0o077:
                return f"cache key {path} is open to group or others (chmod 600 it)"
        data = os.read(fd, 64)
    except OSError as error:
        return f"cache key {path} cannot be read ({error.strerror})"
    finally:
        os.close(fd)
    return data if len(data) == 32 else f"cache key {path} is not a 32-byte key"


def _create_secret(path: str) -> None:
    """Write a new key under a temporary name, then link it into place: the key file appears
    whole or not at all, and when two processes race, both use the one that won."""
    folder = os.path.dirname(path)
    os.makedirs(folder, mode=0o700, exist_ok=True)
    temp = os.path.join(folder, f".{KEY_FILE}.{secrets.token_hex(8)}")
    fd = os.open(temp, _CREATE, 0o600)
    try:
        try:
            _write_all(fd, secrets.token_bytes(32))
        finally:
            os.close(fd)
        try:
            os.link(temp, path)
        except FileExistsError:
            pass
        except OSError:  # no hard links on this file system: create the key itself
            fd = os.open(path, _CREATE, 0o600)
            try:
                _write_all(fd, secrets.token_bytes(32))
            finally:
                os.close(fd)
    finally:
        with contextlib.suppress(OSError):
            os.unlink(temp)


def _mac(secret: bytes, entry_key: str, text: str) -> str:
    message = b"\0".join((FORMAT.encode(), entry_key.encode("ascii"), text.encode("utf-8")))
    return hmac.new(secret, message, hashlib.sha256).hexdigest()


# --- folders --------------------------------------------------------------------------------


class _Dir:
    """A checked folder: its descriptor where the platform has *at() calls, else its path."""

    def __init__(self, fd: int | None, path: str) -> None:
        self.fd = fd
        self.path = path

    def at(self, name: str) -> tuple[str, int | None]:
        """(name, dir_fd) for the os functions."""
        if self.fd is not None:
            return name, self.fd
        return os.path.join(self.path, name), None

    def close(self) -> None:
        if self.fd is not None:
            fd, self.fd = self.fd, None
            with contextlib.suppress(OSError):
                os.close(fd)

    def __enter__(self) -> _Dir:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()


def _unsafe(info: os.stat_result) -> str | None:
    if stat.S_ISLNK(info.st_mode):
        return "is a symlink"
    if not stat.S_ISDIR(info.st_mode):
        return "is not a folder"
    if hasattr(os, "geteuid"):
        if info.st_uid != os.geteuid():
            return "is not owned by the current user"
        if info.st_mode & 0o022:
            return "is writable by group or others"
    return None


def _open_dir(parent: _Dir | None, name: str, create: bool) -> _Dir | str:
    """Open and check the folder `name` (in `parent`, or an absolute path); a str says why not."""
    target, dir_fd = parent.at(name) if parent else (name, None)
    shown = os.path.join(parent.path, name) if parent else name
    for attempt in (1, 2):
        try:
            fd: int | None = None
            if _AT:
                opened = os.open(target, _OPEN_DIR, dir_fd=dir_fd)
                try:
                    info = os.fstat(opened)
                except OSError:
                    os.close(opened)
                    raise
                fd = opened
            else:
                info = os.stat(target, follow_symlinks=False)
        except FileNotFoundError:
            if not create or attempt == 2:
                return _MISSING
            try:
                if parent is None:
                    os.makedirs(os.path.dirname(target), exist_ok=True)
                os.mkdir(target, 0o700, dir_fd=dir_fd)
            except FileExistsError:
                pass
            except OSError as error:
                return f"cannot be created ({error.strerror})"
            continue
        except OSError as error:  # ELOOP (a symlink, with O_NOFOLLOW) or ENOTDIR
            try:
                if stat.S_ISLNK(os.stat(target, dir_fd=dir_fd, follow_symlinks=False).st_mode):
                    return "is a symlink"
            except OSError:
                pass
            return f"cannot be opened ({error.strerror})"
        reason = _unsafe(info)
        if reason is not None:
            if fd is not None:
                os.close(fd)
            return reason
        return _Dir(fd, shown)
    return _MISSING  # not reached


# --- entries --------------------------------------------------------------------------------


def _read_entry(shard: _Dir, entry_key: str, secret: bytes) -> dict | None:
    name = entry_key + ".json"
    target, dir_fd = shard.at(name)
    try:
        fd = os.open(target, _READ, dir_fd=dir_fd)
    except FileNotFoundError:
        return None
    except OSError:
        try:  # a symlink under an entry's name: never followed, removed
            if stat.S_ISLNK(os.stat(target, dir_fd=dir_fd, follow_symlinks=False).st_mode):
                _discard(shard, name)
        except OSError:
            pass
        return None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode) or info.st_size > MAX_ENTRY_BYTES:
            record = None
        else:
            record = _open_envelope(_read_all(fd, MAX_ENTRY_BYTES), entry_key, secret)
        if record is not None and time.time() - info.st_mtime > TOUCH_AFTER:
            _touch(fd, target, dir_fd)  # the mtime says when the entry was last used
    except OSError:
        return None
    finally:
        os.close(fd)
    if record is None:
        _discard(shard, name, info)
    return record


def _open_envelope(raw: bytes | None, entry_key: str, secret: bytes) -> dict | None:
    if raw is None:
        return None
    try:
        envelope = json.loads(raw)
    except (ValueError, RecursionError):
        return None
    if not isinstance(envelope, dict) or set(envelope) != {"format", "key", "mac", "report"}:
        return None
    text, mac = envelope["report"], envelope["mac"]
    if envelope["format"] != FORMAT or envelope["key"] != entry_key:
        return None
    if not isinstance(text, str) or not isinstance(mac, str) or not mac.isascii():
        return None
    try:
        expected = _mac(secret, entry_key, text)
    except UnicodeEncodeError:  # a lone surrogate
        return None
    if not hmac.compare_digest(expected, mac):
        return None
    try:
        record = json.loads(text)
    except (ValueError, RecursionError):
        return None
    return record if record_problem(record) is None else None


def _read_all(fd: int, limit: int) -> bytes | None:
    """Up to `limit` bytes; None if the file holds more."""
    chunks: list[bytes] = []
    size = 0
    while True:
        chunk = os.read(fd, limit + 1 - size)
        if not chunk:
            return b"".join(chunks)
        chunks.append(chunk)
        size += len(chunk)
        if size > limit:
            return None


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        written = os.write(fd, view)
        if written <= 0:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        view = view[written:]


def _write_entry(shard: _Dir, name: str, data: bytes) -> None:
    temp = f".tmp-{secrets.token_hex(8)}"
    temp_target, dir_fd = shard.at(temp)
    try:
        fd = os.open(temp_target, _CREATE, 0o600, dir_fd=dir_fd)
    except OSError:
        return
    stored = False
    try:
        try:
            _write_all(fd, data)
        finally:
            os.close(fd)
        target, _ = shard.at(name)
        os.replace(temp_target, target, src_dir_fd=dir_fd, dst_dir_fd=dir_fd)
        stored = True
    except OSError:
        pass  # a full disk, a read-only folder: only costs time
    finally:
        if not stored:
            _discard(shard, temp)


def _touch(fd: int, target: str, dir_fd: int | None) -> None:
    try:
        if os.utime in os.supports_fd:
            os.utime(fd)
        else:
            os.utime(target, dir_fd=dir_fd)
    except OSError:
        pass


def _discard(shard: _Dir, name: str, seen: os.stat_result | None = None) -> None:
    """Remove `name` - if given what was read, only if it is still that file."""
    target, dir_fd = shard.at(name)
    try:
        if seen is not None:
            now = os.stat(target, dir_fd=dir_fd, follow_symlinks=False)
            if (now.st_dev, now.st_ino) != (seen.st_dev, seen.st_ino):
                return  # rewritten meanwhile
        os.unlink(target, dir_fd=dir_fd)
    except OSError:
        pass


# --- pruning --------------------------------------------------------------------------------

_PRUNED: set[str] = set()  # folders this process has pruned (or decided not to)


def prune(folder: str, max_bytes: float | None = None, max_age_days: float | None = None) -> int:
    """Remove stale and least recently used entries (see the module docstring); how many."""
    root = _open_dir(None, os.path.abspath(folder), create=False)
    if isinstance(root, str):
        return 0
    with root:
        return _prune(root, max_bytes, max_age_days)


def _limit(name: str, default: float) -> float:
    try:
        value = float(os.environ[name])
    except (KeyError, ValueError):
        return default
    return value if math.isfinite(value) and value >= 0 else default


def _maybe_prune(root: _Dir) -> None:
    if root.path in _PRUNED:
        return
    _PRUNED.add(root.path)
    target, dir_fd = root.at(STAMP)
    try:
        info = os.stat(target, dir_fd=dir_fd, follow_symlinks=False)
        if 0 <= time.time() - info.st_mtime < PRUNE_INTERVAL:
            return
    except FileNotFoundError:
        pass
    except OSError:
        return
    try:  # claim this round first, so that other processes skip it
        fd = os.open(target, _STAMP_FLAGS, 0o600, dir_fd=dir_fd)
        try:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                return
            _touch(fd, target, dir_fd)
        finally:
            os.close(fd)
    except OSError:
        return
    _prune(root, None, None)


def _prune(root: _Dir, max_bytes: float | None, max_age_days: float | None) -> int:
    if max_bytes is None:
        max_bytes = _limit("MESHCHECK_CACHE_MAX_BYTES", MAX_BYTES)
    if max_age_days is None:
        max_age_days = _limit("MESHCHECK_CACHE_MAX_AGE_DAYS", MAX_AGE_DAYS)
    now = time.time()
    doomed: dict[str, list[str]] = {}
    kept: list[tuple[float, int, str, str]] = []
    for shard_name in _names(root, lambda e: e.is_dir(follow_symlinks=False)):
        if not _SHARD.fullmatch(shard_name):
            continue
        shard = _open_dir(root, shard_name, create=False)
        if isinstance(shard, str):
            continue  # a symlink or someone else's folder: not ours to walk
        with shard:
            for name in _names(shard, lambda e: e.is_file(follow_symlinks=False)):
                if name.startswith(".tmp-"):
                    limit = TEMP_MAX_AGE
                elif name.endswith(".json") and _KEY.fullmatch(name[:-5]):
                    limit = max_age_days * 86400.0
                else:
                    continue  # not ours
                target, dir_fd = shard.at(name)
                try:
                    info = os.stat(target, dir_fd=dir_fd, follow_symlinks=False)
                except OSError:
                    continue
                if now - info.st_mtime > limit:
                    doomed.setdefault(shard_name, []).append(name)
                elif not name.startswith(".tmp-"):
                    kept.append((info.st_mtime, info.st_size, shard_name, name))
    total = sum(size for _, size, _, _ in kept)
    for _, size, shard_name, name in sorted(kept):
        if total <= max_bytes:
            break
        doomed.setdefault(shard_name, []).append(name)
        total -= size
    removed = 0
    for shard_name, names in doomed.items():
        shard = _open_dir(root, shard_name, create=False)
        if isinstance(shard, str):
            continue
        with shard:
            for name in names:
                target, dir_fd = shard.at(name)
                try:
                    os.unlink(target, dir_fd=dir_fd)
                    removed += 1
                except OSError:
                    pass
    return removed


def _names(folder: _Dir, keep: Callable[[os.DirEntry], bool]) -> list[str]:
    try:
        with os.scandir(folder.fd if folder.fd is not None else folder.path) as entries:
            return [entry.name for entry in entries if keep(entry)]
    except OSError:
        return []


# --- the record -----------------------------------------------------------------------------


class _Invalid(Exception):
    pass


_CONTROL = re.compile("[\x00-\x1f\x7f-\x9f]")
_CODE = re.compile(r"MC[0-9]{3}")
_ERROR_CODE = re.compile(r"MC0[0-9]{2}")
_NAME = re.compile(r"[a-z0-9]+(?:-[a-z0-9]+)*")
_DIGITS = re.compile(r"[0-9]{1,9}")
RECORD_FIELDS = ("path", "status", "format", "verdict", "stats", "findings", "error", "source")
FINDING_FIELDS = ("code", "name", "severity", "message", "count", "sample")
FORMATS = (*NAMES, None)
SEVERITIES = ("error", "warning", "info")


def _text(value: Any, where: str) -> str:
    if not isinstance(value, str):
        raise _Invalid(f"{where}: not a string")
    if _CONTROL.search(value):
        raise _Invalid(f"{where}: a control character")
    return value


def _matching(pattern: re.Pattern, value: Any, where: str) -> None:
    if not pattern.fullmatch(_text(value, where)):
        raise _Invalid(f"{where}: {value!r} does not match {pattern.pattern}")


def _integer(value: Any, where: str) -> None:
    if type(value) is not int:
        raise _Invalid(f"{where}: not an integer")


def _count(value: Any, where: str) -> None:
    _integer(value, where)
    if value < 0:
        raise _Invalid(f"{where}: negative")


def _number(value: Any, where: str) -> None:
    if type(value) not in (int, float) or not math.isfinite(value):
        raise _Invalid(f"{where}: not a finite number")


def _boolean(value: Any, where: str) -> None:
    if type(value) is not bool:
        raise _Invalid(f"{where}: not true or false")


def _optional(check: Callable[[Any, str], None]) -> Callable[[Any, str], None]:
    def optional(value: Any, where: str) -> None:
        if value is not None:
            check(value, where)

    return optional


def _fields(value: Any, names: tuple[str, ...] | list[str], where: str) -> dict:
    if type(value) is not dict:
        raise _Invalid(f"{where}: not an object")
    if set(value) != set(names):
        raise _Invalid(f"{where}: fields {sorted(map(str, value))} are not {sorted(names)}")
    return value


def _list(value: Any, where: str) -> list:
    if type(value) is not list:
        raise _Invalid(f"{where}: not a list")
    return value


def _bbox(value: Any, where: str) -> None:
    corners = _list(value, where)
    if len(corners) != 2:
        raise _Invalid(f"{where}: not two corners")
    for corner in corners:
        if len(_list(corner, where)) != 3:
            raise _Invalid(f"{where}: a corner without 3 coordinates")
        for x in corner:
            _number(x, where)


def _histogram(value: Any, where: str) -> None:
    if type(value) is not dict:
        raise _Invalid(f"{where}: not an object")
    for degree, n in value.items():
        _matching(_DIGITS, degree, where)
        _count(n, where)
        if n < 1:
            raise _Invalid(f"{where}: a zero count")


STATS: dict[str, Callable[[Any, str], None]] = {
    "vertices": _count,
    "unreferenced_vertices": _count,
    "duplicate_vertices": _count,
    "faces": _count,
    "polygons": _count,
    "edges": _count,
    "boundary_edges": _count,
    "non_manifold_edges": _count,
    "boundary_loops": _count,
    "euler_characteristic": _integer,
    "components": _count,
    "genus": _optional(_count),
    "closed": _boolean,
    "orientable": _boolean,
    "winding_consistent": _boolean,
    "non_manifold_vertices": _count,
    "duplicate_faces": _count,
    "degenerate_faces": _count,
    "zero_area_faces": _count,
    "self_intersections": _optional(_count),
    "self_intersecting_faces": _optional(_count),
    "triangulation_dependent_crossings": _optional(_count),
    "volume": _optional(_number),
    "area": _optional(_number),
    "bbox": _optional(_bbox),
    "degree_min": _optional(_integer),
    "degree_max": _optional(_integer),
    "degree_mean": _optional(_number),
    "degree_histogram": _histogram,
    "min_wall_thickness": _optional(_number),
    "thin_wall_area": _optional(_number),
    "overhang_area": _optional(_number),
    "build_volume_fit": _optional(_boolean),
}


def _plain_json(value: Any, where: str, depth: int = 0) -> None:
    """`source` is free-form: JSON values, finite numbers, no control characters, shallow."""
    if depth > 8:
        raise _Invalid(f"{where}: nested too deep")
    if type(value) is dict:
        for name, item in value.items():
            _text(name, where)
            _plain_json(item, f"{where}.{name}", depth + 1)
    elif type(value) is list:
        for item in value:
            _plain_json(item, where, depth + 1)
    elif type(value) is str:
        _text(value, where)
    elif type(value) in (int, float):
        _number(value, where)
    elif value is not None and type(value) is not bool:
        raise _Invalid(f"{where}: not a JSON value")


def _check_record(record: Any) -> None:
    if type(record) is dict and "objects" in record:  # a container's objects: optional
        _check_objects(record["objects"])
        record = {k: v for k, v in record.items() if k != "objects"}
    _fields(record, RECORD_FIELDS, "record")
    _text(record["path"], "path")
    status = record["status"]
    if status not in ("ok", "error"):
        raise _Invalid(f"status: {status!r} is not ok or error")
    if record["format"] not in FORMATS:
        raise _Invalid(f"format: {record['format']!r} is not one of {FORMATS}")
    _text(record["verdict"], "verdict")
    for i, finding in enumerate(_list(record["findings"], "findings")):
        where = f"findings[{i}]"
        # a container's finding names its object (optional: absent on a file's own findings)
        named = isinstance(finding, dict) and "object" in finding
        _fields(finding, (*FINDING_FIELDS, "object") if named else FINDING_FIELDS, where)
        if named:
            _text(finding["object"], f"{where}.object")
        _matching(_CODE, finding["code"], f"{where}.code")
        _matching(_NAME, finding["name"], f"{where}.name")
        if finding["severity"] not in SEVERITIES:
            raise _Invalid(f"{where}.severity: {finding['severity']!r}")
        _text(finding["message"], f"{where}.message")
        _count(finding["count"], f"{where}.count")
        for index in _list(finding["sample"], f"{where}.sample"):
            _count(index, f"{where}.sample")
    if status == "ok":
        if record["error"] is not None:
            raise _Invalid("error: set on an ok record")
        stats = _fields(record["stats"], list(STATS), "stats")
        for name, check in STATS.items():
            check(stats[name], f"stats.{name}")
    else:
        if record["stats"] is not None:
            raise _Invalid("stats: set on an error record")
        error = _fields(record["error"], ("code", "message"), "error")
        _matching(_ERROR_CODE, error["code"], "error.code")
        _text(error["message"], "error.message")
    if record["source"] is not None:
        if type(record["source"]) is not dict:
            raise _Invalid("source: not an object")
        _plain_json(record["source"], "source")


def _check_objects(objects: Any) -> None:
    for i, obj in enumerate(_list(objects, "objects")):
        where = f"objects[{i}]"
        _fields(
            obj, ("name", "id", "transform", "verdict", "stats", "findings", "instances"), where
        )
        for k, instance in enumerate(_list(obj["instances"], f"{where}.instances")):
            _fields(instance, ("id", "transform"), f"{where}.instances[{k}]")
            _text(instance["id"], f"{where}.instances[{k}].id")
            _plain_json(instance["transform"], f"{where}.instances[{k}].transform")
        _text(obj["name"], f"{where}.name")
        _text(obj["id"], f"{where}.id")
        _text(obj["verdict"], f"{where}.verdict")
        _plain_json(obj["transform"], f"{where}.transform")
        stats = _fields(obj["stats"], list(STATS), f"{where}.stats")
        for name, check in STATS.items():
            check(stats[name], f"{where}.stats.{name}")
        for k, finding in enumerate(_list(obj["findings"], f"{where}.findings")):
            _fields(finding, FINDING_FIELDS, f"{where}.findings[{k}]")
            _matching(_CODE, finding["code"], f"{where}.findings[{k}].code")
            _text(finding["message"], f"{where}.findings[{k}].message")


def record_problem(record: Any) -> str | None:
    """What makes `record` unfit to come out of the cache, or None if it is a sane file record.

    A structural check of the schema's file record (meshcheck/report/report-v1.schema.json):
    every field present, of its type, and no other (no `timings`); no string holds a C0/C1
    control character. (jsonschema is a test dependency only.)
    """
    try:
        _check_record(record)
    except _Invalid as problem:
        return str(problem)
    except RecursionError:
        return "nested too deep"
    return None
