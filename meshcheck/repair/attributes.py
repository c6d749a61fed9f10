"""Attribute-aware loading: the readers' Mesh plus what a repair must not lose.

`meshcheck.io` readers deliberately carry positions and faces only (a validator needs no more).
A repair that writes a file must keep what the input had: OBJ texture coordinates and normals
per corner, OBJ groups, objects, materials and smoothing groups, PLY vertex properties (colours,
texture coordinates, quality…) and binary STL attribute bytes. This module re-reads those from
the same bytes, aligned with the reader's triangles (the same fan triangulation), and states
plainly what it cannot carry. When its view of the file disagrees with the reader's (a record
count differs), it carries nothing and says so, rather than attach data to the wrong corners.
"""

from __future__ import annotations

import re

import numpy as np

from meshcheck.io.text import fan_triangulate, normalise_text, strip_comments
from meshcheck.mesh import Mesh
from meshcheck.repair.state import Extras, MeshState

_OBJ_STATE = (b"o", b"g", b"usemtl", b"s")
_OBJ_IGNORED = (b"vt", b"vn", b"v", b"f", b"mtllib", *_OBJ_STATE)


def load_state(mesh: Mesh, data: bytes) -> MeshState:
    """Build the repair state for `mesh`, read from `data`, with the attributes it can carry."""
    fmt = mesh.source.format
    faces = np.ascontiguousarray(mesh.faces, dtype=np.int64)
    n_faces = faces.shape[0]
    polygon = (
        mesh.face_source.astype(np.int64)
        if mesh.face_source is not None
        else np.arange(n_faces, dtype=np.int64)
    )
    n_poly = int(polygon.max()) + 1 if n_faces else 0
    counts = np.bincount(polygon, minlength=n_poly)
    first = np.concatenate(([0], np.cumsum(counts)[:-1])) if n_poly else counts
    per_face = {
        "polygon": polygon,
        "fan": np.arange(n_faces, dtype=np.int64) - first[polygon] if n_faces else polygon,
        "flipped": np.zeros(n_faces, dtype=bool),
    }
    notes = []
    if mesh.source.short_faces:
        notes.append(f"{mesh.source.short_faces} face records with fewer than 3 indices left out")
    extras = Extras(
        source_format=fmt,
        float_precision=mesh.source.float_precision,
        polygon_sizes=counts + 2,
        notes=tuple(notes),
    )
    state = MeshState(
        vertices=np.ascontiguousarray(mesh.vertices, dtype=np.float64),
        faces=faces,
        corners={},
        per_face=per_face,
        vertex_data=None,
        extras=extras,
    )
    if fmt == "obj":
        return _obj(state, mesh, data)
    if fmt == "ply":
        return _ply(state, data)
    if fmt == "stl":
        return _stl(state, mesh, data)
    if fmt == "off":
        return _off(state, data)
    return state


def _with(state: MeshState, **changes) -> MeshState:
    from dataclasses import replace

    extras = changes.pop("extras", {})
    return replace(state, extras=replace(state.extras, **extras), **changes)


# -- OBJ ----------------------------------------------------------------------------------------


def _obj(state: MeshState, mesh: Mesh, data: bytes) -> MeshState:
    text, _ = normalise_text(data, "obj")
    mtllib = tuple(
        line.strip() for line in text.split(b"\n") if line.lstrip().startswith(b"mtllib")
    )
    lines = strip_comments(text).split(b"\n")
    uv_lines: list[bytes] = []
    normal_lines: list[bytes] = []
    sizes: list[int] = []
    vt_flat: list[int] = []
    vn_flat: list[int] = []
    group_of_poly: list[int] = []
    groups: dict[tuple[bytes, ...], int] = {}
    current = {key: b"" for key in _OBJ_STATE}
    dropped: list[tuple[str, str]] = []
    other: set[str] = set()
    wide_vertices = False
    for raw in lines:
        words = raw.split()
        if not words:
            continue
        key = words[0]
        if key == b"v" and raw.lstrip()[1:2] in (b" ", b"\t"):
            wide_vertices = wide_vertices or len(words) > 4
        elif key == b"vt":
            uv_lines.append(b" ".join(words[1:]))
        elif key == b"vn":
            normal_lines.append(b" ".join(words[1:]))
        elif key == b"f" and raw.lstrip()[1:2] in (b" ", b"\t"):
            n_uv, n_normal = len(uv_lines), len(normal_lines)
            sizes.append(len(words) - 1)
            for corner in words[1:]:
                parts = corner.split(b"/")
                vt_flat.append(_obj_index(parts[1] if len(parts) > 1 else b"", n_uv))
                vn_flat.append(_obj_index(parts[2] if len(parts) > 2 else b"", n_normal))
            state_key = tuple(current[k] for k in _OBJ_STATE)
            group_of_poly.append(groups.setdefault(state_key, len(groups)))
        elif key in _OBJ_STATE:
            current[key] = b" ".join(words)
        elif key not in _OBJ_IGNORED:
            other.add(key.decode("latin-1")[:12])
    if wide_vertices:
        dropped.append(("OBJ vertex colours/weights on `v` lines", "not carried by the repair"))
    if other:
        names = ", ".join(sorted(other))
        dropped.append((f"OBJ statements {names}", "not faces: the repair writes faces only"))
    size_array = np.asarray(sizes, dtype=np.int64)
    if size_array.size != mesh.source.polygons:
        dropped.append(
            ("OBJ texture coordinates, normals and groups", "face records did not line up")
        )
        return _with(state, extras={"dropped": tuple(dropped), "mtllib": mtllib})
    corners = {}
    kept = []
    vt = np.asarray(vt_flat, dtype=np.int64)
    vn = np.asarray(vn_flat, dtype=np.int64)
    if uv_lines and (vt >= 0).any():
        corners["uv"] = fan_triangulate(size_array, vt)[0]
        kept.append(f"texture coordinates on {int((corners['uv'] >= 0).sum())} corners")
    if normal_lines and (vn >= 0).any():
        corners["normal"] = fan_triangulate(size_array, vn)[0]
        kept.append(f"normals on {int((corners['normal'] >= 0).sum())} corners")
    per_face = dict(state.per_face)
    group_list = sorted(groups, key=lambda key: groups[key])
    if any(any(k) for k in group_list):
        poly_group = np.asarray(group_of_poly, dtype=np.int64)
        per_face["group"] = poly_group[state.per_face["polygon"]]
        kept.append("groups/objects/materials/smoothing statements")
    for name in ("uv", "normal"):
        if name in corners and corners[name].shape[0] != state.n_faces:
            dropped.append(("OBJ corner attributes", "face records did not line up"))
            return _with(state, extras={"dropped": tuple(dropped), "mtllib": mtllib})
    if mtllib:
        kept.append("mtllib references")
    return _with(
        state,
        corners=corners,
        per_face=per_face,
        extras={
            "uv_lines": tuple(uv_lines),
            "normal_lines": tuple(normal_lines),
            "groups": tuple(group_list),
            "mtllib": mtllib,
            "kept": tuple(kept),
            "dropped": tuple(dropped),
        },
    )


def _obj_index(token: bytes, count: int) -> int:
    """A 1-based (or negative, relative) OBJ attribute index as 0-based, -1 when absent/bad."""
    if not token:
        return -1
    try:
        value = int(token)
    except ValueError:
        return -1
    index = count + value if value < 0 else value - 1
    return index if 0 <= index < count else -1


# -- PLY ----------------------------------------------------------------------------------------


def _ply(state: MeshState, data: bytes) -> MeshState:
    """PLY vertex properties, read by the reader's own parser: scalars are carried, lists and
    other elements are named as dropped."""
    from meshcheck.errors import MeshReadError
    from meshcheck.io.ply import read_vertex_properties

    try:
        found = read_vertex_properties(data)
    except MeshReadError:
        return state  # the check already refused the file; nothing to carry
    dropped: list[tuple[str, str]] = []
    if found.face_properties:
        dropped.append((f"PLY face properties {', '.join(found.face_properties)}", "not carried"))
    for name in found.other_elements:
        dropped.append((f"PLY element '{name}'", "only vertices and faces are written"))
    if found.lists:
        dropped.append(
            (
                f"PLY vertex list properties {', '.join(found.lists)}",
                "the PLY writer carries scalar vertex properties only",
            )
        )
    if not found.scalars:
        return _with(state, extras={"dropped": tuple(dropped)})
    count = len(next(iter(found.scalars.values())))
    if count != state.n_vertices:
        dropped.append(("PLY vertex properties", "vertex records did not line up"))
        return _with(state, extras={"dropped": tuple(dropped)})
    out_dtype = np.dtype(
        [(name, "<" + column.dtype.str[1:]) for name, column in found.scalars.items()]
    )
    vertex_data = np.empty(count, dtype=out_dtype)
    for name, column in found.scalars.items():
        vertex_data[name] = column
    kept = (f"PLY vertex properties {', '.join(found.scalars)}",)
    return _with(state, vertex_data=vertex_data, extras={"kept": kept, "dropped": tuple(dropped)})


# -- STL and OFF --------------------------------------------------------------------------------


def _stl(state: MeshState, mesh: Mesh, data: bytes) -> MeshState:
    if mesh.source.encoding != "binary" or state.n_faces == 0:
        return state
    record = np.dtype([("head", "V48"), ("attribute", "<u2")])
    attrs = np.frombuffer(data, dtype=record, count=state.n_faces, offset=84)["attribute"]
    if not attrs.any():
        return state
    per_face = dict(state.per_face)
    per_face["stl_attribute"] = attrs.astype(np.uint16)
    kept = (f"STL attribute bytes on {int((attrs != 0).sum())} facets",)
    return _with(state, per_face=per_face, extras={"kept": kept})


_OFF_KEYWORD = re.compile(rb"^\s*(ST)?(C)?(N)?OFF")


def _off(state: MeshState, data: bytes) -> MeshState:
    match = _OFF_KEYWORD.match(data[:64])
    if not match or not any(match.groups()):
        return state
    names = ("texture coordinates", "colours", "normals")
    what = "OFF vertex " + "/".join(n for n, g in zip(names, match.groups(), strict=True) if g)
    return _with(state, extras={"dropped": ((what, "the OFF writer writes positions only"),)})
