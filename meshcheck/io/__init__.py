"""Readers by file extension, and `load`, the one entry point that turns a path into a Mesh.

`load` refuses what is not a regular file or is larger than the limit before reading a byte,
and turns every reader failure into a MeshReadError with a code.
"""

from __future__ import annotations

import os
import stat
from collections.abc import Callable
from typing import TYPE_CHECKING

from meshcheck.errors import MeshReadError

if TYPE_CHECKING:
    from meshcheck.mesh import Mesh

#: extension -> (format name, reader module, reader function name); imported on first use
LOADERS: dict[str, tuple[str, str, str]] = {
    ".stl": ("stl", "meshcheck.io.stl", "read_stl"),
    ".obj": ("obj", "meshcheck.io.obj", "read_obj"),
    ".ply": ("ply", "meshcheck.io.ply", "read_ply"),
    ".off": ("off", "meshcheck.io.off", "read_off"),
}

MESH_EXTENSIONS = tuple(LOADERS)


def format_of(path: str) -> str | None:
    """The format name for a path's extension (case-insensitive), or None."""
    entry = LOADERS.get(os.path.splitext(path)[1].lower())
    return entry[0] if entry else None


def reader_for(path: str) -> Callable[[bytes], Mesh]:
    """The reader function for a path, or MC007 for an extension no reader handles."""
    import importlib

    entry = LOADERS.get(os.path.splitext(path)[1].lower())
    if entry is None:
        known = ", ".join(MESH_EXTENSIONS)
        raise MeshReadError("MC007", f"unsupported file type (meshcheck reads {known})")
    return getattr(importlib.import_module(entry[1]), entry[2])


def read_bytes(path: str, max_file_size: int) -> bytes:
    """Read a regular file whole, refusing FIFOs, devices, folders and oversized files."""
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise MeshReadError("MC009", "no such file") from None
    except OSError as error:
        raise MeshReadError("MC009", f"cannot stat: {error.strerror}") from None
    if not stat.S_ISREG(info.st_mode):
        kind = "a directory" if stat.S_ISDIR(info.st_mode) else "not a regular file"
        raise MeshReadError("MC009", f"{kind}: only regular files are read")
    if info.st_size > max_file_size:
        raise MeshReadError(
            "MC008",
            f"file is {info.st_size} bytes, above --max-file-size {max_file_size}",
        )
    try:
        with open(path, "rb") as handle:
            return handle.read(max_file_size + 1)
    except PermissionError:
        raise MeshReadError("MC009", "permission denied") from None
    except OSError as error:
        raise MeshReadError("MC001", f"read failed: {error.strerror}") from None


def load(path: str, max_file_size: int = 4 << 30) -> Mesh:
    """Read `path` with the reader its extension names."""
    reader_for(path)
    return load_bytes(path, read_bytes(path, max_file_size))


def load_bytes(path: str, data: bytes) -> Mesh:
    """Parse bytes already read from `path` (the extension picks the reader)."""
    reader = reader_for(path)
    if not data:
        raise MeshReadError("MC002", "the file is empty (0 bytes)")
    return reader(data)
