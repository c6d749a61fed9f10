"""OBJ reader: positions and faces by position index; UVs and normals never split a vertex.

`v` and `f` lines are found by their first bytes over the whole buffer, their tokens parsed
in bulk, and negative (relative) indices resolved against the vertex count at each face line.
`mtllib` and texture files are recorded by name and never opened.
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

_LEADING_SPACE = re.compile(rb"(?m)^[ \t]+")
_SLASH_PARTS = re.compile(rb"/[^\s]*")
_MTLLIB = re.compile(rb"(?m)^mtllib[ \t]+([^\n]*)")


def read_obj(data: bytes) -> Mesh:
    """Read OBJ bytes into a Mesh (vertices, fan-triangulated faces, source facts)."""
    text, notes = normalise_text(data, "obj")
    references = tuple(m.strip().decode("utf-8", "replace")[:200] for m in _MTLLIB.findall(text))
    text = _LEADING_SPACE.sub(b"", strip_comments(text))
    raw = np.frombuffer(text, dtype=np.uint8)
    line_starts = np.concatenate(([0], np.flatnonzero(raw == 10) + 1)) if raw.size else raw
    line_starts = line_starts[line_starts < raw.size]
    first = raw[line_starts]
    second = raw[np.minimum(line_starts + 1, raw.size - 1)]
    sep = (second == 32) | (second == 9)
    is_v = (first == ord("v")) & sep
    is_f = (first == ord("f")) & sep
    vertex_lines = np.flatnonzero(is_v)
    face_lines = np.flatnonzero(is_f)

    vertices = _read_vertices(text, raw, line_starts, vertex_lines)
    sizes, flat, face_line_no = _read_faces(text, raw, line_starts, face_lines)

    vertices_before = np.searchsorted(vertex_lines, face_lines)  # v lines above each f line
    before_per_index = np.repeat(vertices_before, sizes)
    n_vertices = vertices.shape[0]
    resolved = np.where(flat < 0, before_per_index + flat, flat - 1)
    bad = (flat == 0) | (resolved < 0) | (resolved >= n_vertices)
    if flat.size and bad.any():
        k = int(np.argmax(bad))
        poly = int(np.searchsorted(np.cumsum(sizes), k, side="right"))
        line = int(face_line_no[poly]) + 1
        raise MeshReadError(
            "MC003",
            f"face on line {line}: index {int(flat[k])} is out of range "
            f"(OBJ indices are 1..{n_vertices} or -1..-{int(vertices_before[poly])} here)",
        )
    faces, face_source = fan_triangulate(sizes, resolved)
    short = np.flatnonzero(sizes < 3)
    source = SourceFacts(
        format="obj",
        encoding="ascii",
        float_precision="float64",
        polygons=int(sizes.size),
        polygon_sizes=polygon_size_counts(sizes[sizes >= 3]),
        found={"vertices": n_vertices, "faces": int(sizes.size)},
        short_faces=int(short.size),
        short_face_records=tuple(int(i) for i in short[:20]),
        external_references=references,
        notes=notes,
    )
    return Mesh(vertices=vertices, faces=faces, source=source, face_source=face_source)


def _select_lines(raw: np.ndarray, line_starts: np.ndarray, chosen: np.ndarray) -> bytes:
    """The bytes of the chosen lines (each keeps its newline), cut out with one mask."""
    line_of_byte = np.cumsum(np.concatenate(([0], raw[:-1] == 10)), dtype=np.int64)
    keep = np.zeros(line_starts.size + 1, dtype=bool)
    keep[chosen] = True
    return raw[keep[line_of_byte]].tobytes()


def _read_vertices(
    text: bytes, raw: np.ndarray, line_starts: np.ndarray, vertex_lines: np.ndarray
) -> np.ndarray:
    if vertex_lines.size == 0:
        return np.zeros((0, 3), dtype=np.float64)
    tokens = tokenize(_select_lines(raw, line_starts, vertex_lines))
    per_line = np.bincount(tokens.line, minlength=vertex_lines.size)
    if per_line.size and per_line.min() < 4:
        k = int(np.argmin(per_line))
        raise MeshReadError(
            "MC001",
            f"vertex on line {int(vertex_lines[k]) + 1} has "
            f"{per_line[k] - 1} coordinates (needs 3)",
        )
    line_first = np.concatenate(([0], np.cumsum(per_line)[:-1]))
    take = (line_first[:, None] + np.arange(1, 4)).ravel()
    words = tokens.words
    return to_float([words[i] for i in take.tolist()], "OBJ vertex").reshape(-1, 3)


def _read_faces(
    text: bytes, raw: np.ndarray, line_starts: np.ndarray, face_lines: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (polygon sizes, concatenated raw indices as written, line index per polygon)."""
    if face_lines.size == 0:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, empty
    chunk = _SLASH_PARTS.sub(b"", _select_lines(raw, line_starts, face_lines))
    tokens = tokenize(chunk)
    per_line = np.bincount(tokens.line, minlength=face_lines.size)[: face_lines.size]
    is_keyword = np.zeros(len(tokens.words), dtype=bool)
    line_first = np.concatenate(([0], np.cumsum(per_line)[:-1]))
    is_keyword[line_first] = True
    words = tokens.words
    index_words = [words[i] for i in np.flatnonzero(~is_keyword).tolist()]
    flat = to_int(index_words, "OBJ face")
    return per_line - 1, flat, face_lines
