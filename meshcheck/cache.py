"""The result cache: a FileReport keyed by file content, meshcheck version and options.

A second run over an unchanged repository reads each file and hashes it, but skips the
analysis. Entries are JSON files written atomically; a corrupt or mismatched entry is ignored
(and overwritten), never trusted.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from typing import Any

from meshcheck._version import __version__


def default_dir() -> str:
    import platformdirs

    return platformdirs.user_cache_dir("meshcheck", appauthor=False)


def options_digest(options: Any) -> str:
    text = json.dumps(options.cache_dict(), sort_keys=True)
    return hashlib.sha256(f"{__version__}\n{_code_fingerprint()}\n{text}".encode()).hexdigest()[:32]


_FINGERPRINT: list[str] = []


def _code_fingerprint() -> str:
    """Size and mtime of every module of the package: an edited checkout never reuses results."""
    if not _FINGERPRINT:
        root = os.path.dirname(os.path.abspath(__file__))
        parts = []
        for folder, _, names in sorted(os.walk(root)):
            for name in sorted(names):
                if name.endswith(".py"):
                    info = os.stat(os.path.join(folder, name))
                    parts.append(f"{name}:{info.st_size}:{info.st_mtime_ns}")
        _FINGERPRINT.append(hashlib.sha256("\n".join(parts).encode()).hexdigest())
    return _FINGERPRINT[0]


def key(data: bytes, digest: str, path: str = "") -> str:
    """Content hash + options digest + the extension (which picks the reader)."""
    extension = os.path.splitext(path)[1].lower().lstrip(".") or "none"
    return hashlib.sha256(data).hexdigest() + "-" + digest + "-" + extension


def get(folder: str, entry_key: str) -> dict | None:
    path = os.path.join(folder, entry_key[:2], entry_key + ".json")
    try:
        with open(path, encoding="utf-8") as handle:
            record = json.load(handle)
    except (OSError, ValueError):
        return None
    if not isinstance(record, dict) or record.get("key") != entry_key:
        return None
    report = record.get("report")
    return report if isinstance(report, dict) and "status" in report else None


def put(folder: str, entry_key: str, report: dict) -> None:
    target = os.path.join(folder, entry_key[:2])
    try:
        os.makedirs(target, exist_ok=True)
        fd, temp = tempfile.mkstemp(dir=target, prefix=".tmp-")
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            json.dump({"key": entry_key, "report": report}, handle)
        os.replace(temp, os.path.join(target, entry_key + ".json"))
    except OSError:
        pass  # a cache that cannot be written only costs time
