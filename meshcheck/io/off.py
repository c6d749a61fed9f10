"""OFF reader (and its COFF/NOFF/STOFF variants): a token stream whose records may wrap lines.

Vertices are a fixed number of tokens each, so they are one reshape. Face records are
`n i1 … in [colour]`: when every record is on its own line the line structure gives each
record's length (vectorised); when records wrap, the stream is walked record by record.
"""

from __future__ import annotations

import re

import numpy as np

from meshcheck.errors import MeshReadError
from meshcheck.io.text import (
    fan_triangulate,
    normalise_text,
    polygon_size_counts,
    strip_comments,
    to_float,
    to_int,
    tokenize,
)
from meshcheck.mesh import Mesh, SourceFacts

_KEYWORD = re.compile(r"^(ST)?(C)?(N)?(4)?(n)?OFF$")
_GLUED = re.compile(rb"^((?:ST)?C?N?4?n?OFF)(\d+)$")


def read_off(data: bytes) -> Mesh:
    """Read OFF bytes into a Mesh."""
    text, notes = normalise_text(data, "off")
    tokens = tokenize(strip_comments(text))
    words, word_line = tokens.words, tokens.line
    if not words:
        raise MeshReadError("MC001", "OFF file holds no data")
    glued = _GLUED.match(words[0])
    if glued:  # "OFF8 6 12": the keyword written against the first count
        words = [glued.group(1), glued.group(2), *words[1:]]
        word_line = np.concatenate([word_line[:1], word_line])
        notes = (*notes, "header keyword joined to the vertex count")
    pos = 0
    per_vertex = 3
    keyword = words[0].decode("latin-1")
    match = _KEYWORD.match(keyword)
    if match:
        texture, colour, normal, four, ndim = match.groups()
        if four or ndim:
            raise MeshReadError("MC007", f"OFF variant {keyword!r} (not 3-D) is not supported")
        per_vertex += 3 * bool(normal) + 4 * bool(colour) + 2 * bool(texture)
        pos = 1
    elif keyword.endswith("OFF"):
        raise MeshReadError("MC007", f"unknown OFF variant {keyword!r}")
    if len(words) < pos + 3:
        raise MeshReadError("MC013", "truncated: OFF header needs vertex, face and edge counts")
    nv, nf, _ = (int(x) for x in to_int(words[pos : pos + 3], "OFF header counts"))
    if nv < 0 or nf < 0:
        raise MeshReadError("MC001", f"OFF header counts are negative: {nv} {nf}")
    pos += 3
    vertex_end = pos + nv * per_vertex
    if vertex_end > len(words) and colour:
        per_vertex -= 1  # COFF with RGB instead of RGBA
        vertex_end = pos + nv * per_vertex
    if vertex_end > len(words):
        raise MeshReadError(
            "MC013",
            f"truncated: OFF header declares {nv} vertices, the file holds "
            f"{(len(words) - pos) // per_vertex}",
        )
    block = to_float(words[pos:vertex_end], "OFF vertex").reshape(nv, per_vertex)
    vertices = np.ascontiguousarray(block[:, :3])
    sizes, flat = _read_faces(words, word_line, vertex_end, nf)
    if flat.size:
        bad = (flat < 0) | (flat >= nv)
        if bad.any():
            k = int(np.argmax(bad))
            record = int(np.searchsorted(np.cumsum(sizes), k, side="right"))
            raise MeshReadError(
                "MC003",
                f"face {record}: vertex index {int(flat[k])} is out of range "
                f"(the file has {nv} vertices)",
            )
    faces, face_source = fan_triangulate(sizes, flat)
    short = np.flatnonzero(sizes < 3)
    source = SourceFacts(
        format="off",
        encoding="ascii",
        polygons=int(sizes.size),
        polygon_sizes=polygon_size_counts(sizes[sizes >= 3]),
        declared={"vertices": nv, "faces": nf},
        found={"vertices": nv, "faces": int(sizes.size)},
        short_faces=int(short.size),
        short_face_records=tuple(int(i) for i in short[:20]),
        notes=notes,
    )
    return Mesh(vertices=vertices, faces=faces, source=source, face_source=face_source)


def _read_faces(
    words: list[bytes], line: np.ndarray, start: int, nf: int
) -> tuple[np.ndarray, np.ndarray]:
    if nf == 0:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty
    if start >= len(words):
        raise MeshReadError("MC013", f"truncated: OFF header declares {nf} faces, none follow")
    rest_lines = line[start:]
    line_ids, first, length = np.unique(rest_lines, return_index=True, return_counts=True)
    del line_ids
    if first.size >= nf:
        heads = to_int([words[start + i] for i in first[:nf].tolist()], "OFF face size")
        if (
            (heads >= 0).all()
            and (length[:nf] >= heads + 1).all()
            and (length[:nf] <= heads + 5).all()
        ):
            return _gather(words, start + first[:nf], heads)
    return _walk(words, start, nf)


def _gather(words: list[bytes], record_start: np.ndarray, sizes: np.ndarray):
    total = int(sizes.sum())
    record_of = np.repeat(np.arange(sizes.size), sizes)
    within = np.arange(total) - np.repeat(np.cumsum(sizes) - sizes, sizes)
    at = record_start[record_of] + 1 + within
    return sizes.astype(np.int64), to_int([words[i] for i in at.tolist()], "OFF face index")


def _walk(words: list[bytes], start: int, nf: int) -> tuple[np.ndarray, np.ndarray]:
    """Records wrap across lines: follow the stream (`n` then n indices), no colours allowed."""
    sizes = np.empty(nf, dtype=np.int64)
    record_start = np.empty(nf, dtype=np.int64)
    pos = start
    total = len(words)
    for record in range(nf):
        if pos >= total:
            raise MeshReadError(
                "MC013", f"truncated: OFF header declares {nf} faces, the file holds {record}"
            )
        try:
            n = int(words[pos])
        except ValueError:
            raise MeshReadError(
                "MC001", f"OFF face {record}: size {words[pos][:20]!r} is not an integer"
            ) from None
        if n < 0 or pos + 1 + n > total:
            raise MeshReadError("MC013", f"truncated: OFF face {record} is cut short")
        sizes[record] = n
        record_start[record] = pos
        pos += 1 + n
    return _gather(words, record_start, sizes)
