"""Encoding a repaired mesh through the format registry, and the atomic install.

Polygons come back: a polygon of the input whose fan triangles all survived, untouched and wound
alike, is written as that polygon again (reversed if it was flipped), so a quad stays a quad and
`meshcheck check` fan-triangulates it into the very triangles the repair proved. Coordinates are
written losslessly (shortest round-trip text, or float32 in PLY only when that is exact); STL
can only hold float32, and the report says when that rounds anything. Carried attributes are
written where the output format can hold them; everything else is named in `dropped`. Each
format's writer is `write` in its own module (`meshcheck.io.<format>`).

A file is staged as a temporary file in OUT's own folder (fsynced), proved by re-checking those
very bytes, and only then renamed over OUT (`os.replace`, then the folder is fsynced); on any
failure the temporary file is removed, so no half-written OUT can exist.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from meshcheck.core.attributed import MeshState, polygon_records
from meshcheck.io import safe_write
from meshcheck.io.registry import BY_NAME, WRITABLE

#: extension -> format name, for every format with a writer
FORMATS = {ext: f.name for ext, f in WRITABLE.items()}
EXTENSIONS = {f.name: f.extensions[0] for f in BY_NAME.values() if f.writable}


@dataclass(frozen=True)
class Encoded:
    """A file's bytes and what writing it meant."""

    data: bytes
    format: str
    polygons: int  # records written (polygons and lone triangles)
    rejoined: int  # input polygons (4+ sides) written as polygons again
    notes: tuple[str, ...]
    kept: tuple[str, ...]
    dropped: tuple[tuple[str, str], ...]


def encode(state: MeshState, fmt: str) -> Encoded:
    """The bytes of `state` in format `fmt`, and the notes and attributes that go with them."""
    extras = state.extras
    dropped = list(extras.dropped)
    kept: list[str] = []
    shared_notes = list(extras.notes)
    same = fmt == extras.source_format
    if not same:
        for item in extras.kept:
            dropped.append((item, f"{fmt.upper()} output cannot hold it"))
    else:
        kept.extend(extras.kept)
    writer = BY_NAME.get(fmt)
    if writer is None:
        raise ValueError(f"no writer for {fmt!r}")
    if not writer.polygons:
        data, notes = writer.write(state, None, None, carry=same)
        notes += shared_notes
        if BY_NAME[extras.source_format].polygons:
            notes.append(f"polygons written as triangles ({fmt.upper()} holds triangles only)")
        return Encoded(data, fmt, state.n_faces, 0, tuple(notes), tuple(kept), tuple(dropped))
    sizes, flat, rejoined = polygon_records(state)
    data, notes = writer.write(state, sizes, flat, carry=same)
    notes += shared_notes
    if rejoined:
        notes.append(f"{rejoined} input polygons written as polygons again")
    return Encoded(data, fmt, int(sizes.size), rejoined, tuple(notes), tuple(kept), tuple(dropped))


def stage(target: str, data: bytes) -> str:
    """Write `data` to a fsynced temporary file beside `target`'s real target (a name without
    a mesh extension, so a folder scan never takes it for a mesh); return its path."""
    return safe_write.stage(target, data)


def install(temp: str, target: str) -> None:
    """Put the staged file in place of `target` (a symlink's real target; mode and, where the
    process may, owner and group kept)."""
    safe_write.install(temp, target)


def discard(temp: str | None) -> None:
    """Remove a staged file if it is still there."""
    safe_write.discard(temp)


def backup(path: str, backup_path: str) -> None:
    """Copy `path` to `backup_path` atomically and durably (before an in-place write)."""
    with open(path, "rb") as handle:
        data = handle.read()
    safe_write.write(backup_path, data)
    os.chmod(os.path.realpath(backup_path), os.stat(path).st_mode & 0o7777)
