"""STL reader: binary or ASCII decided by size (84 + 50·n), never by the word `solid`.

Many CAD exporters write binary files whose 80-byte header starts with `solid`, so the header
text proves nothing; the size equation does. STL is a triangle soup: every triangle gets three
vertices of its own and the weld (not this reader) joins them.
"""

from __future__ import annotations

import re

import numpy as np

from meshcheck.errors import MeshReadError
from meshcheck.io.text import normalise_text, to_float
from meshcheck.mesh import Mesh, SourceFacts

_RECORD = np.dtype(
    [("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)), ("attribute", "<u2")]
)  # 50 bytes per triangle
_VERTEX = re.compile(rb"vertex\s+(\S+)\s+(\S+)\s+(\S+)")
_NORMAL = re.compile(rb"facet\s+normal\s+(\S+)\s+(\S+)\s+(\S+)")


def read_stl(data: bytes) -> Mesh:
    """Read STL bytes (binary or ASCII)."""
    size = len(data)
    if size >= 84:
        declared = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
        if 84 + 50 * declared == size:
            return _read_binary(data, declared, declared, 0)
    if _looks_ascii(data):
        return _read_ascii(data)
    if size < 84:
        raise MeshReadError(
            "MC013", f"truncated: {size} bytes, shorter than a binary STL header (84)"
        )
    whole = (size - 84) // 50
    trailing = (size - 84) - 50 * whole
    if whole == 0:
        raise MeshReadError(
            "MC013",
            f"binary STL declares {declared} triangles but holds no complete 50-byte record",
        )
    if declared > whole:
        if trailing == 0:  # the count field is wrong, the size says exactly n records
            return _read_binary(data, declared, whole, 0)
        raise MeshReadError(
            "MC013",
            f"truncated: header declares {declared} triangles, the file holds {whole} "
            f"complete records and {trailing} stray bytes",
        )
    if declared == 0 and trailing == 0:
        return _read_binary(data, declared, whole, 0)
    return _read_binary(data, declared, declared, size - 84 - 50 * declared)


def _looks_ascii(data: bytes) -> bool:
    head = data[:512].lstrip()
    if head[:5].lower() != b"solid":
        return False
    return b"\x00" not in data[:4096] and (b"facet" in data[:4096] or b"endsolid" in data)


def _read_binary(data: bytes, declared: int, count: int, trailing: int) -> Mesh:
    records = np.frombuffer(data, dtype=_RECORD, count=count, offset=84)
    vertices = records["corners"].reshape(-1, 3).astype(np.float64)
    faces = np.arange(3 * count, dtype=np.int64).reshape(count, 3)
    notes: list[str] = []
    if declared != count:
        notes.append(
            f"header declares {declared} triangles; the file size holds exactly {count}: "
            f"read {count}"
        )
    source = SourceFacts(
        format="stl",
        encoding="binary",
        float_precision="float32",
        polygons=count,
        polygon_sizes={3: count} if count else {},
        declared={"faces": declared},
        found={"faces": count},
        trailing_bytes=trailing,
        notes=tuple(notes),
    )
    return Mesh(
        vertices=vertices,
        faces=faces,
        source=source,
        stored_normals=records["normal"].astype(np.float64),
    )


def _read_ascii(data: bytes) -> Mesh:
    text, notes = normalise_text(data, "stl")
    corner_words = _VERTEX.findall(text)
    facets = len(re.findall(rb"\bfacet\b", text))
    loops = len(re.findall(rb"\bouter\s+loop\b", text))
    if len(corner_words) != 3 * facets or loops != facets:
        raise MeshReadError(
            "MC001",
            f"ASCII STL: {facets} facets, {loops} outer loops and {len(corner_words)} vertices "
            "(every facet needs one loop of exactly 3 vertices)",
        )
    flat = [w for triple in corner_words for w in triple]
    vertices = to_float(flat, "ASCII STL vertex").reshape(-1, 3)
    normal_words = _NORMAL.findall(text)
    normals = None
    if len(normal_words) == facets:
        normals = to_float([w for t in normal_words for w in t], "ASCII STL normal").reshape(-1, 3)
    extra = list(notes)
    if not re.search(rb"\bendsolid\b", text):
        extra.append("no 'endsolid' line")
    faces = np.arange(3 * facets, dtype=np.int64).reshape(facets, 3)
    source = SourceFacts(
        format="stl",
        encoding="ascii",
        float_precision="float64",
        polygons=facets,
        polygon_sizes={3: facets} if facets else {},
        found={"faces": facets},
        notes=tuple(extra),
    )
    return Mesh(vertices=vertices, faces=faces, source=source, stored_normals=normals)
