#!/usr/bin/env python3
"""Generate the hostile-input catalogue in ``fixtures/hostile/`` and its ``expected.json``.

Why this exists: a CI gate and a batch audit meet files that were truncated by an upload,
written by a buggy exporter, or made to break parsers.  Every case here is one small file that
pins down one such situation, and ``expected.json`` records the *right* answer for it, decided
from the construction (not from what meshcheck happens to print): either the file is refused
(``status: error`` with one ``code``, and words the message must contain so the refusal names
the line or record and the reason) or it is read (``status: ok`` with the exact set of 0xx/1xx…
finding codes the construction implies).

The valid meshes are a tetrahedron (4 vertices, 4 triangles, closed, outward) and a unit cube;
each case changes one thing.  Cases too big to ship (a 1 MiB comment line, many thousands of
degenerate faces) are written at test time by :func:`write_big_cases`.  Only the standard
library and numpy are used; running the script twice gives byte-identical files.

Usage::

    python scripts/make_hostile.py [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import struct
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "fixtures" / "hostile"

TETRA_V = ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
TETRA_F = ((0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3))  # outward
CUBE_V = (
    (0.0, 0.0, 0.0),
    (1.0, 0.0, 0.0),
    (1.0, 1.0, 0.0),
    (0.0, 1.0, 0.0),
    (0.0, 0.0, 1.0),
    (1.0, 0.0, 1.0),
    (1.0, 1.0, 1.0),
    (0.0, 1.0, 1.0),
)
CUBE_QUADS = (
    (0, 3, 2, 1),  # z = 0, facing -z
    (4, 5, 6, 7),  # z = 1
    (0, 1, 5, 4),  # y = 0
    (2, 3, 7, 6),  # y = 1
    (1, 2, 6, 5),  # x = 1
    (0, 4, 7, 3),  # x = 0
)


@dataclass(frozen=True)
class Case:
    """One hostile file: its bytes, what it shows, and the right answer for it."""

    name: str
    what: str
    data: bytes
    status: str  # "ok" or "error"
    code: str | None = None  # the error code when status == "error"
    findings: tuple[str, ...] = ()  # exact finding codes when status == "ok"
    message: tuple[str, ...] = ()  # substrings the error/finding message must contain
    notes: tuple[str, ...] = field(default=())  # substrings a source note must contain

    def expected(self) -> dict[str, object]:
        record: dict[str, object] = {"what": self.what, "status": self.status}
        if self.status == "error":
            record["code"] = self.code
        else:
            record["findings"] = sorted(self.findings)
        if self.message:
            record["message_contains"] = list(self.message)
        if self.notes:
            record["notes_contain"] = list(self.notes)
        return record


# --- writers ------------------------------------------------------------------------------


def obj_text(
    vertices=TETRA_V, faces=TETRA_F, *, head: str = "", eol: str = "\n", tail: str = ""
) -> bytes:
    lines = [f"v {x:g} {y:g} {z:g}" for x, y, z in vertices]
    lines += ["f " + " ".join(str(i + 1) for i in f) for f in faces]
    return (head + eol.join(lines) + eol + tail).encode()


def stl_records(vertices=TETRA_V, faces=TETRA_F, *, dtype: str = "<f4") -> bytes:
    corners = np.array(vertices, dtype=np.float64)[np.array(faces)]
    records = np.zeros(len(faces), dtype=[("n", dtype, 3), ("c", dtype, (3, 3)), ("a", "<u2")])
    records["c"] = corners
    with np.errstate(all="ignore"):
        normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        length = np.linalg.norm(normals, axis=1, keepdims=True)
        unit = np.where(length > 0, normals / np.where(length > 0, length, 1), 0)
    records["n"] = np.where(np.isfinite(unit), unit, 0)
    return records.tobytes()


def stl_binary(records: bytes, count: int, header: bytes = b"meshcheck hostile fixture") -> bytes:
    return header.ljust(80, b" ") + struct.pack("<I", count) + records


def stl_ascii(vertices=TETRA_V, faces=TETRA_F, *, end: bool = True) -> bytes:
    out = ["solid hostile"]
    for face in faces:
        out.append("  facet normal 0 0 0")
        out.append("    outer loop")
        out += [f"      vertex {x:g} {y:g} {z:g}" for x, y, z in (vertices[i] for i in face)]
        out.append("    endloop")
        out.append("  endfacet")
    if end:
        out.append("endsolid hostile")
    return ("\n".join(out) + "\n").encode()


def ply_header(fmt: str, n_vertices, n_faces, *, vertex_type="float", extra: str = "") -> str:
    return (
        f"ply\nformat {fmt} 1.0\ncomment meshcheck hostile fixture\n{extra}"
        f"element vertex {n_vertices}\nproperty {vertex_type} x\nproperty {vertex_type} y\n"
        f"property {vertex_type} z\nelement face {n_faces}\n"
        "property list uchar int vertex_indices\nend_header\n"
    )


def ply_ascii(vertices=TETRA_V, faces=TETRA_F, *, header: str | None = None) -> bytes:
    head = header if header is not None else ply_header("ascii", len(vertices), len(faces))
    body = [f"{x:g} {y:g} {z:g}" for x, y, z in vertices]
    body += [" ".join(str(i) for i in (len(f), *f)) for f in faces]
    return (head + "\n".join(body) + "\n").encode()


def ply_binary_body(vertices, faces) -> bytes:
    out = np.array(vertices, dtype="<f4").tobytes()
    for face in faces:
        out += struct.pack("<B", len(face)) + struct.pack(f"<{len(face)}i", *face)
    return out


def ply_binary(vertices=TETRA_V, faces=TETRA_F, *, header: str | None = None) -> bytes:
    head = header or ply_header("binary_little_endian", len(vertices), len(faces))
    return head.encode() + ply_binary_body(vertices, faces)


def ply_vertex_list_header(
    fmt: str, n_vertices: int, n_faces: int | None, count_type="uchar"
) -> str:
    """A tetrahedron header whose vertices carry `list <count_type> float texcoords` after x y z."""
    faces = (
        f"element face {n_faces}\nproperty list uchar int vertex_indices\n"
        if n_faces is not None
        else ""
    )
    return (
        f"ply\nformat {fmt} 1.0\ncomment meshcheck hostile fixture\nelement vertex {n_vertices}\n"
        "property float x\nproperty float y\nproperty float z\n"
        f"property list {count_type} float texcoords\n{faces}end_header\n"
    )


def ply_vertex_list_ascii(lists: list[str], faces=TETRA_F, with_faces: bool = True) -> bytes:
    """ASCII tetrahedron whose vertex rows end with the given list text (count and items)."""
    head = ply_vertex_list_header("ascii", len(TETRA_V), len(faces) if with_faces else None)
    rows = zip(TETRA_V, lists, strict=True)
    body = [f"{x:g} {y:g} {z:g} {tail}".rstrip() for (x, y, z), tail in rows]
    if with_faces:
        body += [" ".join(str(i) for i in (len(f), *f)) for f in faces]
    return (head + "\n".join(body) + "\n").encode()


def ply_vertex_list_binary(lengths: list[int], with_faces: bool = True) -> bytes:
    """Binary LE tetrahedron whose vertices carry float lists of the given lengths."""
    head = ply_vertex_list_header("binary_little_endian", 4, 4 if with_faces else None)
    out = b""
    for vertex, n in zip(TETRA_V, lengths, strict=True):
        out += struct.pack("<3fB", *vertex, n) + struct.pack(f"<{n}f", *([0.5] * n))
    if with_faces:
        for face in TETRA_F:
            out += struct.pack("<B", len(face)) + struct.pack(f"<{len(face)}i", *face)
    return head.encode() + out


def off_text(vertices=TETRA_V, faces=TETRA_F, *, counts: str | None = None, tail="") -> bytes:
    lines = ["OFF", counts or f"{len(vertices)} {len(faces)} 0"]
    lines += [f"{x:g} {y:g} {z:g}" for x, y, z in vertices]
    lines += [" ".join(str(i) for i in (len(f), *f)) for f in faces]
    return ("\n".join(lines) + "\n" + tail).encode()


def garbage(size: int, seed: int) -> bytes:
    data = np.random.default_rng(seed).integers(0, 256, size, dtype=np.uint8).tobytes()
    return b"\x8f\x01" + data[2:]  # never starts with a keyword or a BOM


def zip_archive(name: str, data: bytes) -> bytes:
    """A one-member ZIP (stored, fixed date): what a 3MF print job looks like from outside."""
    import io
    import zipfile

    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_STORED) as archive:
        archive.writestr(zipfile.ZipInfo(name, date_time=(2026, 1, 1, 0, 0, 0)), data)
    return buffer.getvalue()


def _cube_mixed() -> tuple[tuple[int, ...], ...]:
    """The cube with three faces as quads and three split into two triangles each."""
    faces: list[tuple[int, ...]] = []
    for k, quad in enumerate(CUBE_QUADS):
        if k % 2:
            a, b, c, d = quad
            faces += [(a, b, c), (a, c, d)]
        else:
            faces.append(quad)
    return tuple(faces)


# --- the catalogue ------------------------------------------------------------------------


def cases() -> list[Case]:
    tetra_records = stl_records()
    tri4 = len(TETRA_F)
    v = obj_text
    out = [
        # OBJ indices
        Case(
            "obj_index_zero.obj",
            "a face uses index 0 (OBJ counts from 1)",
            v(faces=()) + b"f 0 1 2\n",
            "error",
            "MC003",
            message=("line 5", "index 0"),
        ),
        Case(
            "obj_index_n_plus_1.obj",
            "a face uses index n+1 with n = 4 vertices",
            v(faces=()) + b"f 1 2 5\n",
            "error",
            "MC003",
            message=("line 5", "index 5"),
        ),
        Case(
            "obj_index_negative_beyond.obj",
            "a relative index -(n+1) reaches before the first vertex",
            v(faces=()) + b"f -1 -2 -5\n",
            "error",
            "MC003",
            message=("line 5", "index -5"),
        ),
        Case(
            "obj_index_non_integer.obj",
            "a face index written as 2.5",
            v(faces=()) + b"f 1 2.5 3\n",
            "error",
            "MC001",
            message=("line 5", "2.5"),
        ),
        Case(
            "obj_index_huge.obj",
            "a face index 2**70, beyond any integer type",
            v(faces=()) + b"f 1 2 %d\n" % 2**70,
            "error",
            "MC003",
            message=("line 5", str(2**70)),
        ),
        Case(
            "obj_index_int64_min.obj",
            "a relative index -2**63 (wraps around in naive int64 arithmetic)",
            v(faces=()) + b"f 1 2 %d\n" % -(2**63),
            "error",
            "MC003",
            message=("line 5", str(-(2**63))),
        ),
        # OBJ text conventions that are valid
        Case(
            "obj_cr_only.obj",
            "a valid tetrahedron with CR-only line endings (classic Mac)",
            v(eol="\r"),
            "ok",
        ),
        Case("obj_crlf.obj", "a valid tetrahedron with CRLF line endings", v(eol="\r\n"), "ok"),
        Case(
            "obj_mixed_endings.obj",
            "a valid tetrahedron whose lines end in LF, CRLF and CR in turn",
            b"v 0 0 0\nv 1 0 0\r\nv 0 1 0\rv 0 0 1\n f 1 3 2\r\nf 1 2 4\rf 1 4 3\nf 2 3 4\r\n",
            "ok",
        ),
        Case(
            "obj_utf8_bom.obj", "a valid tetrahedron after a UTF-8 BOM", b"\xef\xbb\xbf" + v(), "ok"
        ),
        Case(
            "obj_utf16.obj",
            "the tetrahedron in UTF-16 LE with a BOM",
            b"\xff\xfe" + v().decode().encode("utf-16-le"),
            "error",
            "MC012",
            message=("UTF-16",),
        ),
        Case(
            "obj_utf16_le_nobom.obj",
            "the tetrahedron in UTF-16 LE without a BOM",
            v().decode().encode("utf-16-le"),
            "error",
            "MC012",
            message=("UTF-16",),
        ),
        Case(
            "obj_utf16_be_nobom.obj",
            "the tetrahedron in UTF-16 BE without a BOM",
            v().decode().encode("utf-16-be"),
            "error",
            "MC012",
            message=("UTF-16",),
        ),
        Case(
            "obj_utf32.obj",
            "the tetrahedron in UTF-32 LE with a BOM",
            v().decode().encode("utf-32"),
            "error",
            "MC012",
            message=("UTF-32",),
        ),
        Case(
            "obj_invalid_utf8_comment.obj",
            "invalid UTF-8 bytes in a comment and an object name",
            b"# caf\xe9 \xff\xfe\xc3\x28\no bad\xff\xc0name\n" + v(),
            "ok",
        ),
        Case(
            "obj_nul_bytes.obj",
            "NUL bytes in a comment and in a group name",
            b"# nul \x00 here\ng group\x00name\n" + v(),
            "ok",
        ),
        Case(
            "obj_escape_in_names.obj",
            "terminal escape sequences in a group and a material name",
            b"g \x1b[2J\x1b]0;pwned\x07\nusemtl \x1b[31mred\n" + v(),
            "ok",
        ),
        Case(
            "obj_tabs.obj",
            "tabs between and before the tokens",
            v().replace(b" ", b"\t").replace(b"\nf", b"\n\t f"),
            "ok",
        ),
        Case(
            "obj_continuations.obj",
            "face and vertex lines continued with a backslash (also before CRLF)",
            b"v 0 0 0\nv 1 \\\n 0 0\nv 0 1 0\nv 0 0 1\r\nf 1 3 \\\r\n 2\nf 1 2 4\nf 1 4 \\\n3\n"
            b"f 2 3 4\n",
            "ok",
        ),
        Case(
            "obj_short_faces.obj",
            "the tetrahedron plus faces with 0, 1 and 2 indices",
            v() + b"f\nf 1\nf 1 2\nf \n",
            "ok",
            findings=("MC011",),
            message=("4 face records",),
        ),
        Case(
            "obj_repeated_indices.obj",
            "the tetrahedron plus faces repeating an index (f 1 1 1, f 1 2 1)",
            v() + b"f 1 1 1\nf 1 2 1\n",
            "ok",
            findings=("MC104",),
        ),
        Case(
            "obj_only_vertices.obj",
            "four v lines and no face",
            v(faces=()),
            "ok",
            findings=("MC002",),
        ),
        Case(
            "obj_comments_only.obj",
            "comments and blank lines, no statement at all",
            b"# nothing here\n\n   \n# still nothing\n",
            "error",
            "MC002",
        ),
        Case(
            "obj_garbage.obj",
            "random bytes named .obj",
            garbage(700, 1),
            "error",
            "MC001",
            message=("line 1",),
        ),
        Case(
            "obj_garbage_appended.obj",
            "a valid tetrahedron followed by binary junk lines",
            v() + b"\x01\x02junk\n\xfe\xff\x00\x13\n",
            "ok",
            findings=("MC017",),
            message=("line 9",),
        ),
        Case(
            "obj_mtllib_dev_zero.obj",
            "mtllib /dev/zero (a reader that opens it never finishes)",
            b"mtllib /dev/zero\nusemtl x\n" + v(),
            "ok",
            findings=("MC015",),
            message=("/dev/zero",),
        ),
        Case(
            "obj_mtllib_etc_passwd.obj",
            "mtllib ../../etc/passwd (a path outside the tree)",
            b"mtllib ../../etc/passwd\nusemtl x\n" + v(),
            "ok",
            findings=("MC015",),
            message=("../../etc/passwd",),
        ),
        Case(
            "obj_vertex_short.obj",
            "a v line with only two coordinates",
            b"v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n",
            "error",
            "MC001",
            message=("line 2",),
        ),
        Case(
            "obj_vertex_not_a_number.obj",
            "a coordinate written as 0,5",
            b"v 0 0 0\nv 1 0 0\nv 0 0,5 0\nf 1 2 3\n",
            "error",
            "MC001",
            message=("line 3", "0,5"),
        ),
        Case(
            "obj_slash_forms.obj",
            "faces in all index forms: v, v/vt, v//vn, v/vt/vn and negative",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nvn 0 0 1\n"
            b"f 1/1 3/1 2/1\nf 1//1 2//1 4//1\nf 1/1/1 4/1/1 3/1/1\nf -3 -2 -1\n",
            "ok",
        ),
        # OBJ numbers
        Case(
            "nan_vertex.obj",
            "a NaN coordinate",
            v(vertices=((0, 0, 0), (1, 0, 0), (0, float("nan"), 0), (0, 0, 1))),
            "ok",
            findings=("MC004",),
        ),
        Case(
            "obj_inf_vertex.obj",
            "an infinite coordinate, written 1e999",
            b"v 0 0 0\nv 1e999 0 0\nv 0 1 0\nv 0 0 1\n" + b"f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
            "ok",
            findings=("MC004",),
        ),
        Case(
            "obj_huge_coordinates.obj",
            "a tetrahedron 1e300 across: finite coordinates whose squares overflow",
            v(vertices=tuple(tuple(c * 1e300 for c in p) for p in TETRA_V)),
            "ok",
            findings=("MC018",),
            message=("overflow",),
        ),
        Case(
            "obj_huge_open.obj",
            "one triangle 1e300 across: an open surface whose measures overflow",
            b"v 0 0 0\nv 1e+300 0 0\nv 0 1e+300 0\nf 1 2 3\n",
            "ok",
            findings=("MC018", "MC101", "MC201"),
            message=("overflow",),
        ),
        Case(
            "obj_subnormal.obj",
            "a tetrahedron 1e-310 across (subnormal float64 coordinates)",
            v(vertices=tuple(tuple(c * 1e-310 for c in p) for p in TETRA_V)),
            "ok",
            findings=("MC018",),
            message=("subnormal",),
        ),
        # OFF
        Case(
            "off_index_out_of_range.off",
            "a face uses vertex 4 of a 4-vertex OFF (0-based)",
            off_text(faces=(*TETRA_F[:3], (1, 2, 4))),
            "error",
            "MC003",
            message=("face 3", "line 10", "index 4"),
        ),
        Case(
            "off_index_negative.off",
            "a face uses vertex -1",
            off_text(faces=(*TETRA_F[:3], (1, -1, 3))),
            "error",
            "MC003",
            message=("face 3", "index -1"),
        ),
        Case(
            "off_huge_counts.off",
            "the header declares 10**9 vertices and faces for a 4-vertex body",
            off_text(counts="1000000000 1000000000 0"),
            "error",
            "MC013",
            message=("1000000000",),
        ),
        Case(
            "off_count_overflow.off",
            "a vertex count of 2**70",
            off_text(counts=f"{2**70} 4 0"),
            "error",
            "MC013",
            message=(str(2**70),),
        ),
        Case(
            "off_truncated.off",
            "four faces declared, the file ends inside the third",
            off_text()[:-12],
            "error",
            "MC013",
            message=("face",),
        ),
        Case(
            "off_short_faces.off",
            "the tetrahedron plus records with 0, 1 and 2 indices",
            off_text(faces=(*TETRA_F, (), (1,), (1, 2))),
            "ok",
            findings=("MC011",),
        ),
        Case(
            "off_trailing_data.off",
            "two extra lines of numbers after the last declared face",
            off_text(tail="3 0 1 2\n9 9 9\n"),
            "ok",
            findings=("MC016",),
        ),
        Case(
            "off_crlf_tabs.off",
            "a valid OFF with CRLF endings, tabs and comments",
            off_text().replace(b"\n", b"\t# c\r\n").replace(b" ", b"\t"),
            "ok",
        ),
        Case("off_garbage.off", "random bytes named .off", garbage(500, 2), "error", "MC001"),
        Case(
            "off_negative_count.off", "a count of -4", off_text(counts="-4 4 0"), "error", "MC001"
        ),
        # PLY
        Case(
            "ply_huge_counts.ply",
            "a 460-byte binary PLY whose header claims 10**9 vertices and faces",
            _huge_ply(),
            "error",
            "MC013",
            message=("1000000000",),
        ),
        Case(
            "ply_ascii_huge_face_count.ply",
            "an ASCII PLY declaring 10**12 faces",
            ply_ascii(header=ply_header("ascii", 4, 10**12)),
            "error",
            "MC013",
            message=(str(10**12),),
        ),
        Case(
            "ply_list_count_huge.ply",
            "a binary face list whose uint count is 4e9",
            ply_binary(
                faces=(),
                header=ply_header("binary_little_endian", 4, 1).replace(
                    "list uchar int", "list uint int"
                ),
            )
            + struct.pack("<I", 4_000_000_000)
            + struct.pack("<3i", 0, 1, 2),
            "error",
            "MC013",
            message=("face 0",),
        ),
        Case(
            "ply_header_only.ply",
            "a header declaring 4 vertices and 4 faces, no body",
            ply_header("binary_little_endian", 4, 4).encode(),
            "error",
            "MC013",
            message=("vertex",),
        ),
        Case(
            "ply_header_only_zero_counts.ply",
            "a header declaring 0 vertices and 0 faces, no body (valid, empty)",
            ply_header("ascii", 0, 0).encode(),
            "ok",
            findings=("MC002",),
        ),
        Case(
            "ply_unknown_format.ply",
            "format binary_middle_endian",
            ply_binary(header=ply_header("binary_middle_endian", 4, 4)),
            "error",
            "MC007",
            message=("line 2", "binary_middle_endian"),
        ),
        Case(
            "ply_unknown_property_type.ply",
            "a vertex property of type float128",
            ply_ascii(header=ply_header("ascii", 4, 4, vertex_type="float128")),
            "error",
            "MC007",
            message=("line 5", "float128"),
        ),
        Case(
            "ply_blank_header_line.ply",
            "a blank line inside the header (not allowed, but unambiguous)",
            ply_ascii(header=ply_header("ascii", 4, 4).replace("comment", "\ncomment")),
            "ok",
            findings=("MC017",),
            message=("line 3",),
        ),
        Case(
            "ply_no_end_header.ply",
            "the header runs into the body: no end_header line",
            ply_ascii(header=ply_header("ascii", 4, 4).replace("end_header\n", "")),
            "error",
            "MC001",
            message=("line 10", "end_header"),
        ),
        Case(
            "ply_truncated_header.ply",
            "the file ends inside the header",
            ply_header("ascii", 4, 4).encode()[:70],
            "error",
            "MC013",
            message=("end_header",),
        ),
        Case(
            "ply_end_header_in_comment.ply",
            "a comment that mentions end_header before the real one",
            ply_binary(
                header=ply_header("binary_little_endian", 4, 4, extra="comment end_header x\n")
            ),
            "ok",
        ),
        Case(
            "ply_crlf_binary.ply",
            "a binary PLY whose header lines end in CRLF",
            ply_header("binary_little_endian", 4, 4).replace("\n", "\r\n").encode()
            + ply_binary_body(TETRA_V, TETRA_F),
            "ok",
        ),
        Case(
            "ply_mixed_quads_triangles.ply",
            "a binary cube of 3 quads and 6 triangles (valid)",
            ply_binary(vertices=CUBE_V, faces=_cube_mixed()),
            "ok",
        ),
        Case(
            "ply_face_extra_values.ply",
            "an ASCII PLY whose face rows carry 2 values past their declared properties "
            "(as VCGLIB writes): read, with a deviation warning",
            ply_ascii().replace(b"3 0 2 1\n", b"3 0 2 1 9 9\n"),
            "ok",
            findings=("MC017",),
            message=("face 0", "6 values", "take 4"),
        ),
        Case(
            "ply_point_cloud_vertex_lists.ply",
            "a binary point cloud: 4 vertices with a texcoords list each and no face element",
            ply_vertex_list_binary([2, 1, 0, 3], with_faces=False),
            "ok",
            findings=("MC002",),
            message=("4 vertices",),
        ),
        Case(
            "ply_vertex_list_missing.ply",
            "an ASCII PLY whose header declares a vertex list property the rows do not hold",
            ply_vertex_list_ascii(["", "", "", ""]),
            "error",
            "MC001",
            message=("vertex 0", "list property 'texcoords'", "ends after 3 values"),
        ),
        Case(
            "ply_vertex_list_past_end.ply",
            "a binary PLY whose last vertex declares a list of 200 floats the file does not hold",
            ply_vertex_list_binary([1, 1, 1, 200], with_faces=False)[: -199 * 4],
            "error",
            "MC013",
            message=("vertex 3", "200"),
        ),
        Case(
            "ply_vertex_list_negative.ply",
            "an ASCII PLY whose vertex 1 declares a list length of -2",
            ply_vertex_list_ascii(["1 0.5", "-2 0.5 0.5", "0", "0"]),
            "error",
            "MC001",
            message=("vertex 1", "-2"),
        ),
        Case(
            "ply_vertex_list_enormous.ply",
            "an ASCII PLY whose vertex 2 declares a list length of 10**30",
            ply_vertex_list_ascii(["0", "0", "1" + "0" * 30 + " 1", "0"]),
            "error",
            "MC001",
            message=("vertex 2",),
        ),
        Case(
            "ply_vertex_list_float_count.ply",
            "a PLY whose vertex list property has a float count type",
            ply_vertex_list_header("ascii", 4, 4, count_type="float").encode()
            + b"0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n",
            "error",
            "MC007",
            message=("list",),
        ),
        Case(
            "ply_binary_truncated.ply",
            "a binary PLY cut in the middle of its last face record",
            ply_binary()[:-6],
            "error",
            "MC013",
            message=("face 3",),
        ),
        Case(
            "ply_binary_trailing.ply",
            "a binary PLY with 9 bytes after the last element",
            ply_binary() + b"\x00" * 9,
            "ok",
            findings=("MC016",),
        ),
        Case(
            "ply_ascii_trailing_lines.ply",
            "an ASCII PLY with two lines after the last face",
            ply_ascii() + b"3 0 1 2\n1 2 3\n",
            "ok",
            findings=("MC016",),
        ),
        Case(
            "ply_short_faces.ply",
            "ASCII face lists of 0, 1 and 2 indices after the tetrahedron",
            ply_ascii(
                faces=(*TETRA_F, (), (1,), (1, 2)),
                header=ply_header("ascii", 4, 7),
            ),
            "ok",
            findings=("MC011",),
        ),
        Case(
            "ply_index_out_of_range.ply",
            "a binary face index 7 with 4 vertices",
            ply_binary(faces=(*TETRA_F[:3], (1, 2, 7))),
            "error",
            "MC003",
            message=("face 3", "index 7"),
        ),
        Case(
            "ply_nan_vertex.ply",
            "a binary float NaN coordinate",
            ply_binary(vertices=((0, 0, 0), (1, 0, 0), (0, float("nan"), 0), (0, 0, 1))),
            "ok",
            findings=("MC004",),
        ),
        Case(
            "ply_double_signalling_nan.ply",
            "a binary PLY of doubles with a signalling NaN coordinate",
            _signalling_nan_ply(),
            "ok",
            findings=("MC004",),
        ),
        Case(
            "ply_extra_list_element.ply",
            "a binary PLY with a second list element (not faces) after the faces",
            ply_binary(
                header=ply_header("binary_little_endian", 4, 4).replace(
                    "end_header", "element group 2\nproperty list uchar int members\nend_header"
                )
            )
            + struct.pack("<B2i", 2, 0, 1)
            + struct.pack("<B2i", 2, 2, 3),
            "ok",
        ),
        Case(
            "ply_empty_elements.ply",
            "an element of 4e9 records with no properties (zero bytes each)",
            ply_binary(
                header=ply_header(
                    "binary_little_endian", 4, 4, extra="element nothing 4000000000\n"
                )
            ),
            "ok",
        ),
        Case(
            "ply_garbage.ply",
            "random bytes named .ply",
            garbage(600, 3),
            "error",
            "MC001",
            message=("ply",),
        ),
        # STL binary
        Case(
            "stl_wrong_count.stl",
            "count field 1000, the size is exactly 84 + 50*4: salvaged",
            stl_binary(tetra_records, 1000),
            "ok",
            findings=("MC005",),
            notes=("declares 1000",),
        ),
        Case(
            "stl_wrong_count_small.stl",
            "count field 2, the size is exactly 84 + 50*4: salvaged",
            stl_binary(tetra_records, 2),
            "ok",
            findings=("MC005",),
        ),
        Case(
            "stl_count_too_big.stl",
            "count field 100 for 4 records and 10 stray bytes",
            stl_binary(tetra_records + b"\x00" * 10, 100),
            "error",
            "MC013",
            message=("100",),
        ),
        Case(
            "stl_count_too_small.stl",
            "count field 3 for 4 records and 10 bytes: the rest is trailing",
            stl_binary(tetra_records + b"\x00" * 10, 3),
            "ok",
            findings=("MC016", "MC101", "MC201"),
        ),
        Case(
            "stl_truncated.stl",
            "a binary STL cut inside its third record",
            stl_binary(tetra_records, tri4)[: 84 + 2 * 50 + 23],
            "error",
            "MC013",
            message=("triangle 2", "23 bytes"),
        ),
        Case(
            "stl_trailing_bytes.stl",
            "7 bytes after the declared records",
            stl_binary(tetra_records + b"garbage", tri4),
            "ok",
            findings=("MC016",),
        ),
        Case(
            "stl_header_only.stl",
            "an 84-byte binary STL declaring 0 triangles (valid, empty)",
            stl_binary(b"", 0),
            "ok",
            findings=("MC002",),
        ),
        Case(
            "stl_header_only_count5.stl",
            "an 84-byte binary STL declaring 5 triangles",
            stl_binary(b"", 5),
            "error",
            "MC013",
        ),
        Case(
            "stl_too_short.stl",
            "40 bytes: shorter than a binary STL header, not ASCII",
            garbage(40, 4),
            "error",
            "MC013",
            message=("40 bytes",),
        ),
        Case(
            "stl_garbage.stl",
            "1000 random bytes named .stl",
            garbage(1000, 5),
            "error",
            "MC013",
        ),
        Case(
            "stl_solid_header_binary.stl",
            "a binary STL whose header starts with 'solid' and a count that lies",
            stl_binary(tetra_records, 9, header=b"solid exported by a CAD tool"),
            "ok",
            findings=("MC005",),
        ),
        Case(
            "stl_float32_huge.stl",
            "a binary tetrahedron 3e38 across (near float32 max: squares overflow in float32)",
            stl_binary(stl_records(vertices=tuple(tuple(c * 3e38 for c in p) for p in TETRA_V)), 4),
            "ok",
            findings=("MC503",),
        ),
        Case(
            "stl_float32_inf.stl",
            "a binary STL with an infinite coordinate",
            stl_binary(stl_records(vertices=((0, 0, 0), (np.inf, 0, 0), (0, 1, 0), (0, 0, 1))), 4),
            "ok",
            findings=("MC004", "MC101", "MC201"),
        ),
        Case(
            "stl_nan.stl",
            "a binary STL with NaN coordinates and NaN normals",
            stl_binary(stl_records(vertices=((0, 0, 0), (1, 0, 0), (np.nan, 1, 0), (0, 0, 1))), 4),
            "ok",
            findings=("MC004", "MC101", "MC201"),
        ),
        Case(
            "stl_float32_subnormal.stl",
            "a binary tetrahedron 1e-40 across (subnormal float32)",
            stl_binary(
                stl_records(vertices=tuple(tuple(c * 1e-40 for c in p) for p in TETRA_V)), 4
            ),
            "ok",
            findings=("MC018", "MC503"),
            message=("subnormal",),
        ),
        Case(
            "stl_signalling_nan.stl",
            "a binary STL whose coordinate bits are a signalling NaN (0x7f800001)",
            _signalling_nan_stl(tetra_records),
            "ok",
            findings=("MC004", "MC101", "MC201"),
        ),
        # STL ASCII
        Case(
            "stl_ascii_no_endsolid.stl",
            "an ASCII STL without its endsolid line",
            stl_ascii(end=False),
            "ok",
            findings=("MC017",),
            message=("endsolid",),
        ),
        Case(
            "stl_ascii_facet_4_vertices.stl",
            "an ASCII STL facet with 4 vertices",
            stl_ascii().replace(
                b"      vertex 1 0 0\n    endloop",
                b"      vertex 1 0 0\n      vertex 1 1 1\n    endloop",
                1,
            ),
            "error",
            "MC001",
            message=("facet 0", "line 2", "4 vertices"),
        ),
        Case(
            "stl_ascii_truncated.stl",
            "an ASCII STL cut inside its last facet",
            stl_ascii()[:-60],
            "error",
            "MC013",
            message=("facet 3",),
        ),
        Case(
            "stl_ascii_bad_number.stl",
            "a vertex coordinate that is not a number",
            stl_ascii().replace(b"vertex 0 1 0", b"vertex 0 one 0", 1),
            "error",
            "MC001",
            message=("line 5", "one"),
        ),
        Case(
            "stl_ascii_trailing_text.stl",
            "an ASCII STL followed by a line of text after endsolid",
            stl_ascii() + b"exported with a trial licence\n",
            "ok",
            findings=("MC016",),
        ),
        Case(
            "stl_ascii_stray_token.stl",
            "an ASCII STL with a stray word inside a facet",
            stl_ascii().replace(b"    endloop\n", b"    endloop colour\n", 1),
            "error",
            "MC001",
            message=("line 7", "colour"),
        ),
        Case(
            "stl_ascii_empty_solid.stl",
            "solid/endsolid with no facet (valid, empty)",
            b"solid empty\nendsolid empty\n",
            "ok",
            findings=("MC002",),
        ),
        Case(
            "stl_ascii_escape_name.stl",
            "an ASCII STL whose solid name holds terminal escape sequences",
            stl_ascii().replace(b"solid hostile", b"solid \x1b[2J\x1b]0;owned\x07", 1),
            "ok",
        ),
        Case(
            "stl_ascii_uppercase_crlf.stl",
            "an ASCII STL in upper case with CRLF endings",
            stl_ascii().upper().replace(b"\n", b"\r\n"),
            "ok",
        ),
        # empty files
        Case("empty.stl", "0 bytes", b"", "error", "MC002", message=("empty",)),
        Case(
            "zip_named.stl",
            "a ZIP archive (a 3MF's packaging) renamed .stl",
            zip_archive("3D/3dmodel.model", b"<model unit='millimeter'/>"),
            "error",
            "MC007",
            message=("3MF", "named .stl", "rename it .3mf"),
        ),
        Case(
            "glb_named.obj",
            "a binary glTF header renamed .obj",
            b"glTF" + struct.pack("<II", 2, 28) + struct.pack("<I4s", 8, b"JSON") + b"{}      ",
            "error",
            "MC007",
            message=("GLB", "named .obj", "rename it .glb"),
        ),
        Case(
            "ply_named.stl",
            "a valid ASCII PLY tetrahedron renamed .stl",
            ply_ascii(),
            "error",
            "MC007",
            message=("a PLY file named .stl", "rename it .ply"),
        ),
        Case("empty.obj", "0 bytes", b"", "error", "MC002", message=("empty",)),
        Case("empty.ply", "0 bytes", b"", "error", "MC002", message=("empty",)),
        Case("empty.off", "0 bytes", b"", "error", "MC002", message=("empty",)),
    ]
    return out


def _signalling_nan_stl(records: bytes) -> bytes:
    """Corner 0 of triangle 1 gets x = a float32 signalling NaN (raises on any arithmetic)."""
    data = bytearray(records)
    at = 50 + 12  # record 1, after its normal
    data[at : at + 4] = struct.pack("<I", 0x7F800001)
    return stl_binary(bytes(data), len(TETRA_F))


def _signalling_nan_ply() -> bytes:
    head = ply_header("binary_little_endian", 4, 4, vertex_type="double").encode()
    vertices = bytearray(np.array(TETRA_V, dtype="<f8").tobytes())
    vertices[8:16] = struct.pack("<Q", 0x7FF0000000000001)  # vertex 0, y
    faces = b"".join(struct.pack("<B3i", 3, *f) for f in TETRA_F)
    return head + bytes(vertices) + faces


def _huge_ply() -> bytes:
    """A 460-byte binary PLY: a real header and a little body, counts of 10**9."""
    head = ply_header("binary_little_endian", 10**9, 10**9).encode()
    body = ply_binary_body(TETRA_V, TETRA_F)
    data = head + body
    return data + b"\x00" * (460 - len(data))


# --- cases generated at test time (too big to ship) ----------------------------------------


def big_cases() -> list[tuple[Case, Callable[[Path], None]]]:
    """Cases written by a function (file path -> None) because they are large."""

    def long_comment(path: Path) -> None:
        path.write_bytes(b"# " + b"x" * (1 << 20) + b"\n" + obj_text())

    def many_degenerate(path: Path) -> None:
        n = 100_000
        records = np.zeros(n, dtype=[("n", "<f4", 3), ("c", "<f4", (3, 3)), ("a", "<u2")])
        path.write_bytes(stl_binary(records.tobytes(), n))

    def many_duplicates(path: Path) -> None:
        n = 100_000
        path.write_bytes(b"v 0 0 0\nv 1 0 0\nv 0 1 0\n" + b"f 1 2 3\n" * n)

    return [
        (
            Case("obj_long_comment.obj", "a 1 MiB comment line before the tetrahedron", b"", "ok"),
            long_comment,
        ),
        (
            Case(
                "stl_many_degenerate.stl",
                "100 000 triangles all at the origin: nothing left after the weld",
                b"",
                "ok",
                findings=("MC002", "MC104"),
            ),
            many_degenerate,
        ),
        (
            Case(
                "obj_many_duplicate_faces.obj",
                "100 000 copies of one triangle",
                b"",
                "ok",
                findings=("MC102", "MC103", "MC201", "MC204", "MC504"),
            ),
            many_duplicates,
        ),
    ]


def write_big_cases(folder: Path) -> dict[str, dict[str, object]]:
    """Write the big cases into `folder`; return their expected records by file name."""
    folder.mkdir(parents=True, exist_ok=True)
    expected = {}
    for case, write in big_cases():
        write(folder / case.name)
        expected[case.name] = case.expected()
    return expected


def write_all(folder: Path) -> dict[str, dict[str, object]]:
    """Write every shipped case and expected.json into `folder`; return the expectations."""
    folder.mkdir(parents=True, exist_ok=True)
    expected: dict[str, dict[str, object]] = {}
    for case in cases():
        if case.name in expected:
            raise SystemExit(f"duplicate case {case.name}")
        (folder / case.name).write_bytes(case.data)
        expected[case.name] = case.expected()
    text = json.dumps(dict(sorted(expected.items())), indent=2, ensure_ascii=True) + "\n"
    (folder / "expected.json").write_text(text)
    return expected


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args()
    expected = write_all(args.out)
    print(f"wrote {len(expected)} hostile fixtures and expected.json to {args.out}")


if __name__ == "__main__":
    main()
