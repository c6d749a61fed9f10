"""Writers for the repaired mesh (STL binary, OBJ, PLY binary, OFF) and the atomic install.

Polygons come back: a polygon of the input whose fan triangles all survived, untouched and wound
alike, is written as that polygon again (reversed if it was flipped), so a quad stays a quad and
`meshcheck check` fan-triangulates it into the very triangles the repair proved. Coordinates are
written losslessly (shortest round-trip text, or float32 in PLY only when that is exact); STL
can only hold float32, and the report says when that rounds anything. Carried attributes are
written where the output format can hold them; everything else is named in `dropped`.

A file is staged as a temporary file in OUT's own folder (fsynced), proved by re-checking those
very bytes, and only then renamed over OUT (`os.replace`, then the folder is fsynced); on any
failure the temporary file is removed, so no half-written OUT can exist.
"""

from __future__ import annotations

import os
import struct
from dataclasses import dataclass

import numpy as np

from meshcheck import safe_write
from meshcheck._version import __version__
from meshcheck.repair.state import MeshState

FORMATS = {".stl": "stl", ".obj": "obj", ".ply": "ply", ".off": "off"}
EXTENSIONS = {v: k for k, v in FORMATS.items()}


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


# -- polygons ------------------------------------------------------------------------------------


def polygons(state: MeshState) -> tuple[np.ndarray, np.ndarray, int]:
    """Records to write: (sizes, flat corner positions into `faces.reshape(-1)`, rejoined).

    Corner position 3f+k is corner k of face f, so the same index reads vertex ids and every
    per-corner attribute. Records are ordered by their first face."""
    n = state.n_faces
    flipped = state.per_face["flipped"]
    sizes_in = state.extras.polygon_sizes
    n_poly = sizes_in.size
    poly = state.per_face["polygon"]
    valid = (poly >= 0) & (poly < n_poly)
    poly = np.where(valid, poly, n_poly)  # n_poly: "no polygon"
    need = np.append(sizes_in - 2, 0)[poly]
    # positions of the corners in the unflipped frame: the order the input's fan wrote them
    col = np.where(flipped[:, None], np.array([0, 2, 1]), np.array([0, 1, 2]))
    pos = 3 * np.arange(n, dtype=np.int64)[:, None] + col
    unflipped = state.faces.reshape(-1)[pos]

    order = np.lexsort((state.per_face["fan"], poly))
    p_s = poly[order]
    counts = np.bincount(p_s, minlength=n_poly + 1)
    rank = np.arange(n, dtype=np.int64) - (np.cumsum(counts) - counts)[p_s]
    good = (
        (need[order] >= 2) & (counts[p_s] == need[order]) & (state.per_face["fan"][order] == rank)
    )
    bad = np.zeros(n_poly + 1, dtype=bool)
    np.logical_or.at(bad, p_s, ~good)
    flip_count = np.bincount(p_s, weights=flipped[order], minlength=n_poly + 1)
    bad |= (flip_count != 0) & (flip_count != counts)
    u_s = unflipped[order]
    same = p_s[1:] == p_s[:-1]
    broken = same & ((u_s[1:, 1] != u_s[:-1, 2]) | (u_s[1:, 0] != u_s[:-1, 0]))
    bad[p_s[1:][broken]] = True
    bad[n_poly] = True
    joined = ~bad[p_s]

    lone_ids = np.sort(order[~joined])
    j_faces = order[joined]
    j_poly = p_s[joined]
    j_first = rank[joined] == 0
    # a joined polygon: its first face gives corners 0, 1, 2, every later face its corner 2
    per_face_take = np.where(j_first, 3, 1)
    j_corner = np.repeat(pos[j_faces], per_face_take, axis=0)
    within_face = np.arange(j_corner.shape[0]) - np.repeat(
        np.cumsum(per_face_take) - per_face_take, per_face_take
    )
    column = np.where(np.repeat(j_first, per_face_take), within_face, 2)
    j_flat = j_corner[np.arange(j_corner.shape[0]), column]
    poly_ids, j_sizes = np.unique(j_poly, return_counts=True)
    j_sizes = j_sizes + 2
    j_start = np.cumsum(j_sizes) - j_sizes
    # a flipped polygon is the reversed cycle from the same first corner
    within = np.arange(j_flat.size) - np.repeat(j_start, j_sizes)
    size_rep = np.repeat(j_sizes, j_sizes)
    j_flip = np.repeat(flipped[j_faces[j_first]], j_sizes)
    reverse = (size_rep - within) % size_rep
    j_flat = j_flat[np.repeat(j_start, j_sizes) + np.where(j_flip, reverse, within)]
    j_key = np.full(n_poly + 1, n, dtype=np.int64)
    np.minimum.at(j_key, j_poly, j_faces)

    sizes = np.concatenate([np.full(lone_ids.size, 3, dtype=np.int64), j_sizes])
    keys = np.concatenate([lone_ids, j_key[poly_ids]])
    lone_start = 3 * np.arange(lone_ids.size, dtype=np.int64)
    rec_start = np.concatenate([lone_start, 3 * lone_ids.size + j_start])
    corners = np.concatenate([(3 * lone_ids[:, None] + np.arange(3)).reshape(-1), j_flat])
    rec_order = np.argsort(keys, kind="stable")
    sizes = sizes[rec_order]
    offsets = np.arange(int(sizes.sum())) - np.repeat(np.cumsum(sizes) - sizes, sizes)
    flat = corners[np.repeat(rec_start[rec_order], sizes) + offsets]
    return sizes, flat.astype(np.int64), int(poly_ids.size)


def _record_of_corner(sizes: np.ndarray) -> np.ndarray:
    return np.repeat(np.arange(sizes.size), sizes)


# -- encoders ------------------------------------------------------------------------------------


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
    if fmt == "stl":
        data, notes = _stl(state, keep_attribute=same)
        notes += shared_notes
        if extras.source_format != "stl":
            notes.append("polygons written as triangles (STL holds triangles only)")
        return Encoded(data, fmt, state.n_faces, 0, tuple(notes), tuple(kept), tuple(dropped))
    sizes, flat, rejoined = polygons(state)
    if fmt == "obj":
        data, notes = _obj(state, sizes, flat, carry=same)
    elif fmt == "ply":
        data, notes = _ply(state, sizes, flat, carry=same)
    elif fmt == "off":
        data, notes = _off(state, sizes, flat)
    else:
        raise ValueError(f"no writer for {fmt!r}")
    notes += shared_notes
    if rejoined:
        notes.append(f"{rejoined} input polygons written as polygons again")
    return Encoded(data, fmt, int(sizes.size), rejoined, tuple(notes), tuple(kept), tuple(dropped))


def _stl(state: MeshState, keep_attribute: bool) -> tuple[bytes, list[str]]:
    notes = ["facet normals recomputed from the winding"]
    corners = state.vertices[state.faces] if state.n_faces else np.zeros((0, 3, 3))
    single = corners.astype(np.float32)
    with np.errstate(all="ignore"):
        if not np.array_equal(single.astype(np.float64), corners, equal_nan=True):
            notes.append("coordinates rounded to float32 (STL stores single precision)")
        p = single.astype(np.float64)
        normal = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        length = np.linalg.norm(normal, axis=1)
        normal = np.where(length[:, None] > 0, normal / np.where(length > 0, length, 1)[:, None], 0)
    record = np.dtype([("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])
    out = np.zeros(state.n_faces, dtype=record)
    out["normal"] = normal
    out["corners"] = single
    if keep_attribute and "stl_attribute" in state.per_face:
        out["attribute"] = state.per_face["stl_attribute"]
    header = f"meshcheck fix {__version__}: binary STL".encode("ascii").ljust(80, b" ")
    return header + struct.pack("<I", state.n_faces) + out.tobytes(), notes


def _number_lines(prefix: str, rows: np.ndarray) -> list[str]:
    return [prefix + " ".join(repr(x) for x in row) for row in rows.tolist()]


def _obj(state: MeshState, sizes, flat, carry: bool) -> tuple[bytes, list[str]]:
    extras = state.extras
    lines = [f"# written by meshcheck fix {__version__}"]
    if carry:
        lines += [m.decode("utf-8", "replace") for m in extras.mtllib]
    lines += _number_lines("v ", state.vertices)
    uv = state.corners.get("uv") if carry else None
    normal = state.corners.get("normal") if carry else None
    if uv is not None:
        lines += ["vt " + t.decode("utf-8", "replace") for t in extras.uv_lines]
    if normal is not None:
        lines += ["vn " + t.decode("utf-8", "replace") for t in extras.normal_lines]
    record = _record_of_corner(sizes)
    tokens = (state.faces.reshape(-1)[flat] + 1).astype(str).astype(object)
    notes = []
    parts = []
    for values, what in ((uv, "texture coordinates"), (normal, "normals")):
        if values is None:
            parts.append((np.zeros(flat.size, dtype=bool), None))
            continue
        index = values.reshape(-1)[flat]
        whole = np.bincount(record, weights=index < 0, minlength=sizes.size) == 0
        parts.append((whole[record], (index + 1).astype(str).astype(object)))
        if (~whole).any():
            notes.append(
                f"{int((~whole).sum())} faces written without {what} "
                "(they had none, or a step added them)"
            )
    (has_uv, uv_text), (has_n, n_text) = parts
    if uv_text is not None:
        tokens = np.where(has_uv, tokens + "/" + uv_text, tokens)
    if n_text is not None:
        tokens = np.where(has_n, tokens + np.where(has_uv, "/", "//") + n_text, tokens)
    group = state.per_face.get("group") if carry else None
    face_of_record = flat[np.cumsum(sizes) - sizes] // 3 if sizes.size else flat
    start = np.concatenate(([0], np.cumsum(sizes))).tolist()
    token_list = tokens.tolist()
    statements = list(extras.groups)
    current: tuple[bytes, ...] = (b"", b"", b"", b"")
    for r in range(sizes.size):
        if group is not None:
            g = int(group[face_of_record[r]])
            wanted = statements[g] if g >= 0 else _added(current)
            for old, new in zip(current, wanted, strict=True):
                if new and new != old:
                    lines.append(new.decode("utf-8", "replace"))
            current = wanted
        lines.append("f " + " ".join(token_list[start[r] : start[r + 1]]))
    return ("\n".join(lines) + "\n").encode("utf-8"), notes


def _added(current: tuple[bytes, ...]) -> tuple[bytes, ...]:
    """The statements for faces a step added: the current ones, in a group of their own."""
    o, _, usemtl, smooth = current
    return (o, b"g meshcheck_added_faces", usemtl, smooth)


def _ply(state: MeshState, sizes, flat, carry: bool) -> tuple[bytes, list[str]]:
    vertices = state.vertices
    single = vertices.astype(np.float32)
    exact = np.array_equal(single.astype(np.float64), vertices, equal_nan=True)
    kind = ("float", "<f4") if exact else ("double", "<f8")
    fields = [(axis, kind[1]) for axis in "xyz"]
    data = state.vertex_data if carry else None
    names = list(data.dtype.names or ()) if data is not None else []
    fields += [(name, data.dtype[name].str) for name in names] if data is not None else []
    records = np.empty(state.n_vertices, dtype=np.dtype(fields))
    for k, axis in enumerate("xyz"):
        records[axis] = vertices[:, k]
    for name in names:
        assert data is not None
        records[name] = data[name]
    ply_type = {"f4": "float", "f8": "double", "u1": "uchar", "i1": "char"}
    ply_type |= {"u2": "ushort", "i2": "short", "u4": "uint", "i4": "int"}
    wide = sizes.size and int(sizes.max()) > 255
    count_type, count_code = ("int", "i4") if wide else ("uchar", "u1")
    header = [
        "ply",
        "format binary_little_endian 1.0",
        f"comment written by meshcheck fix {__version__}",
        f"element vertex {state.n_vertices}",
    ]
    header += [f"property {kind[0]} {axis}" for axis in "xyz"]
    header += [f"property {ply_type[data.dtype[n].str[1:]]} {n}" for n in names if data is not None]
    header += [f"element face {sizes.size}", f"property list {count_type} int vertex_indices"]
    header.append("end_header")
    count_size = np.dtype(count_code).itemsize
    record_bytes = count_size + 4 * sizes
    total = int(record_bytes.sum())
    body = np.zeros(total, dtype=np.uint8)
    starts = (np.cumsum(record_bytes) - record_bytes).astype(np.int64)
    count_bytes = sizes.astype("<" + count_code).view(np.uint8).reshape(-1, count_size)
    body[(starts[:, None] + np.arange(count_size)).reshape(-1)] = count_bytes.reshape(-1)
    index = state.faces.reshape(-1)[flat].astype("<i4").view(np.uint8)
    record = _record_of_corner(sizes)
    within = np.arange(flat.size) - np.repeat(np.cumsum(sizes) - sizes, sizes)
    first_byte = starts[record] + count_size + 4 * within
    body[(first_byte[:, None] + np.arange(4)).reshape(-1)] = index
    text = ("\n".join(header) + "\n").encode("ascii")
    notes = [] if exact else ["coordinates written as double (float32 would round them)"]
    return text + records.tobytes() + body.tobytes(), notes


def _off(state: MeshState, sizes, flat) -> tuple[bytes, list[str]]:
    lines = ["OFF", f"{state.n_vertices} {sizes.size} 0"]
    lines += _number_lines("", state.vertices)
    vertex = state.faces.reshape(-1)[flat].tolist()
    start = np.concatenate(([0], np.cumsum(sizes))).tolist()
    for r, size in enumerate(sizes.tolist()):
        lines.append(f"{size} " + " ".join(map(str, vertex[start[r] : start[r + 1]])))
    return ("\n".join(lines) + "\n").encode("ascii"), []


# -- atomic files ----------------------------------------------------------------------------------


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
