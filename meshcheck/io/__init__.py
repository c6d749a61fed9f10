"""Mesh files: the format registry (`registry.FORMATS`) and `load`, which turns a path into a Mesh.

`load` refuses what is not a regular file or is larger than the limit before reading a byte,
and turns every reader failure into a MeshReadError with a code. The file is opened without
blocking and checked again on the open descriptor, so a path swapped for a FIFO or a device
between the check and the read cannot hang the run; nothing but the named file is ever opened
(materials and textures a mesh names are recorded, never read).
"""

from __future__ import annotations

import os
import re
import stat
from collections.abc import Callable
from typing import TYPE_CHECKING

from meshcheck.io.registry import EXTENSIONS, FORMATS, Format, format_for
from meshcheck.model import MeshReadError

if TYPE_CHECKING:
    from meshcheck.core.mesh import Mesh

#: the extensions meshcheck reads, from the one format registry
MESH_EXTENSIONS = EXTENSIONS

#: A reader note starting with this is a format rule the file breaks but that could be read
#: past unambiguously (a blank PLY header line, a missing `endsolid`); MC017 reports them.
DEVIATION = "format deviation: "


def format_of(path: str) -> str | None:
    """The format name for a path's extension (case-insensitive), or None."""
    found = format_for(path)
    return found.name if found else None


def reader_for(path: str) -> Callable[..., Mesh]:
    """The reader function for a path, or MC007 for an extension no reader handles."""
    found = format_for(path)
    if found is None:
        known = ", ".join(MESH_EXTENSIONS)
        raise MeshReadError("MC007", f"unsupported file type (meshcheck reads {known})")
    return lambda data, max_faces=None: found.read(data, max_faces, path)


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def read_bytes(path: str, max_file_size: int) -> bytes:
    """Read a regular file whole, refusing FIFOs, devices, folders and oversized files."""
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise MeshReadError("MC009", "no such file") from None
    except OSError as error:
        raise MeshReadError("MC009", f"cannot stat: {error.strerror}") from None
    if not stat.S_ISREG(info.st_mode):
        raise MeshReadError("MC009", f"{_kind(info.st_mode)}: only regular files are read")
    if info.st_size > max_file_size:
        raise MeshReadError(
            "MC008",
            f"file is {info.st_size} bytes, above --max-file-size {max_file_size}",
        )
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0)
    flags |= getattr(os, "O_BINARY", 0)
    try:
        fd = os.open(path, flags)
    except PermissionError:
        raise MeshReadError("MC009", "permission denied") from None
    except OSError as error:
        raise MeshReadError("MC009", f"cannot open: {error.strerror}") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):  # swapped between stat and open
            raise MeshReadError("MC009", f"{_kind(mode)}: only regular files are read")
        with os.fdopen(fd, "rb", closefd=False) as handle:
            data = handle.read(min(info.st_size, max_file_size) + 1)
    except OSError as error:
        raise MeshReadError("MC001", f"read failed: {error.strerror}") from None
    finally:
        os.close(fd)
    if len(data) > info.st_size:
        raise MeshReadError("MC001", "the file grew while it was being read")
    return data


def load(path: str, max_file_size: int = 4 << 30, max_faces: int | None = None) -> Mesh:
    """Read `path` with the reader its extension names.

    `max_faces` lets a reader refuse (MC008) a header or record count above it before it
    allocates anything for the faces.
    """
    reader_for(path)  # refuse an unknown extension before reading
    return load_bytes(path, read_bytes(path, max_file_size), max_faces)


def load_bytes(path: str, data: bytes, max_faces: int | None = None) -> Mesh:
    """Parse bytes already read from `path` (the extension picks the reader)."""
    reader = reader_for(path)
    if not data:
        raise MeshReadError("MC002", "the file is empty (0 bytes)")
    misnamed = sniff_misnamed(path, data)
    if misnamed:
        kind, hint = misnamed
        ext = os.path.splitext(path)[1]
        raise MeshReadError("MC007", f"this is {kind} named {ext}{hint}")
    return reader(data, max_faces=max_faces)


def sniff_misnamed(path: str, data: bytes) -> tuple[str, str] | None:
    """(what the content says the file is, a hint) when that contradicts its extension.

    Why: a 3MF renamed `.stl` read as a binary STL is "truncated, declaring 3262008276
    triangles" — true of the bytes, useless to the user. Only unambiguous signatures count,
    and a binary STL whose size matches its count is an STL whatever its header says."""
    ext = os.path.splitext(path)[1].lower()
    head = data[:16]
    named = _signature_of(head)
    if named is None or ext in named.extensions:
        return None
    article = "an" if named.name[0] in "aeiou" else "a"
    kind = f"{article} {named.name.upper()} file", f": rename it {named.extensions[0]}"
    if ext == ".stl" and len(data) >= 84:
        declared = int.from_bytes(data[80:84], "little")
        if 84 + 50 * declared == len(data):
            return None
    return kind


def _signature_of(head: bytes) -> Format | None:
    """The registered format whose signature the first bytes carry, if any."""
    for candidate in FORMATS:
        if candidate.magic is not None and re.match(candidate.magic, head):
            return candidate
    return None


def refuse_faces(count: int, max_faces: int | None, what: str = "faces") -> None:
    """MC008 when a count a reader is about to allocate for exceeds --max-faces."""
    if max_faces is not None and count > max_faces:
        raise MeshReadError("MC008", f"{count} {what}, above --max-faces {max_faces}")
