#!/usr/bin/env python3
"""Generate the deterministic fixtures of `meshcheck fix` in ``fixtures/repair/``.

One small file per repair step, each built here from integers (or short decimals) by the tiny
writers below — standard library only, no mesh library, nothing copied — so the tests know the
answer from the construction: which faces are flipped, which vertices are unused, which hole has
four edges. The formats vary on purpose (OBJ with texture coordinates, normals and groups, PLY
binary with vertex colours, binary STL with attribute bytes, OFF) so that attribute preservation
is tested through every writer. Running the script twice gives byte-identical files.

Usage::

    python scripts/make_repair_fixtures.py [--out DIR]
"""

from __future__ import annotations

import argparse
import math
import struct
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_OUT = ROOT / "fixtures" / "repair"

Point = tuple[float, float, float]
Face = tuple[int, ...]

CUBE: list[Point] = [
    (0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0),
    (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1),
]  # fmt: skip
#: the six faces of the unit cube as outward quads (0-based)
CUBE_QUADS: list[Face] = [
    (0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7),
]  # fmt: skip
#: the same cube as 12 outward triangles (each quad fanned from its first corner)
CUBE_TRIANGLES: list[Face] = [
    t for q in CUBE_QUADS for t in ((q[0], q[1], q[2]), (q[0], q[2], q[3]))
]


def _num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else repr(float(x))


def obj_text(points: list[Point], faces: list[Face], header: str) -> str:
    lines = [f"# {header}"]
    lines += ["v " + " ".join(_num(c) for c in p) for p in points]
    lines += ["f " + " ".join(str(i + 1) for i in f) for f in faces]
    return "\n".join(lines) + "\n"


def off_text(points: list[Point], faces: list[Face]) -> str:
    lines = ["OFF", f"{len(points)} {len(faces)} 0"]
    lines += [" ".join(_num(c) for c in p) for p in points]
    lines += [f"{len(f)} " + " ".join(str(i) for i in f) for f in faces]
    return "\n".join(lines) + "\n"


def stl_binary(points: list[Point], faces: list[Face], attributes: list[int]) -> bytes:
    out = bytearray(b"meshcheck repair fixture".ljust(80, b" "))
    out += struct.pack("<I", len(faces))
    for face, attribute in zip(faces, attributes, strict=True):
        a, b, c = (points[i] for i in face)
        u = [b[k] - a[k] for k in range(3)]
        v = [c[k] - a[k] for k in range(3)]
        n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
        length = math.sqrt(sum(x * x for x in n)) or 1.0
        out += struct.pack("<3f", *(x / length for x in n))
        for p in (a, b, c):
            out += struct.pack("<3f", *p)
        out += struct.pack("<H", attribute)
    return bytes(out)


def ply_colours(points: list[Point], colours: list[tuple[int, ...]], faces: list[Face]) -> bytes:
    header = "\n".join(
        [
            "ply",
            "format binary_little_endian 1.0",
            "comment meshcheck repair fixture: a cube with vertex colours",
            f"element vertex {len(points)}",
            "property float x",
            "property float y",
            "property float z",
            "property uchar red",
            "property uchar green",
            "property uchar blue",
            "property uchar alpha",
            f"element face {len(faces)}",
            "property list uchar int vertex_indices",
            "end_header",
        ]
    )
    body = bytearray()
    for p, rgba in zip(points, colours, strict=True):
        body += struct.pack("<3f4B", *p, *rgba)
    for f in faces:
        body += struct.pack(f"<B{len(f)}i", len(f), *f)
    return (header + "\n").encode("ascii") + bytes(body)


def reversed_face(face: Face) -> Face:
    return (face[0], *face[:0:-1])


def textured_obj() -> str:
    """A unit cube of quads, each with its own 4 texture coordinates and one normal, in two
    groups with materials; the right-hand quad (+x) is written reversed, corners and all."""
    normals = [(0, 0, -1), (0, 0, 1), (0, -1, 0), (1, 0, 0), (0, 1, 0), (-1, 0, 0)]
    lines = ["# textured cube; the +x quad (face 4) is wound backwards, UVs with its corners"]
    lines.append("mtllib cube.mtl")
    lines += ["v " + " ".join(_num(c) for c in p) for p in CUBE]
    for k in range(6):
        u0 = k / 6
        for du, dv in ((0, 0), (1, 0), (1, 1), (0, 1)):
            lines.append(f"vt {_num(round(u0 + du / 6, 6))} {_num(dv)}")
    lines += ["vn " + " ".join(_num(c) for c in n) for n in normals]
    for k, quad in enumerate(CUBE_QUADS):
        if k == 0:
            lines += ["g caps", "usemtl cap_material", "s off"]
        if k == 2:
            lines += ["g sides", "usemtl side_material", "s 1"]
        corners = [(v, 4 * k + j, k) for j, v in enumerate(quad)]
        if k == 3:
            corners = [corners[0], *corners[:0:-1]]
        lines.append("f " + " ".join(f"{v + 1}/{t + 1}/{n + 1}" for v, t, n in corners))
    return "\n".join(lines) + "\n"


def moebius(segments: int = 12) -> tuple[list[Point], list[Face]]:
    points: list[Point] = []
    for i in range(segments):
        t = 2 * math.pi * i / segments
        for w in (-1.0, 1.0):
            r = 3 + w * math.cos(t / 2)
            points.append(
                (
                    round(r * math.cos(t), 6),
                    round(r * math.sin(t), 6),
                    round(w * math.sin(t / 2), 6),
                )
            )
    faces: list[Face] = []
    for i in range(segments):
        a, b = 2 * i, 2 * i + 1
        if i + 1 < segments:
            c, d = 2 * i + 3, 2 * i + 2
        else:  # the half twist: the strip comes back with its sides exchanged
            c, d = 0, 1
        faces += [(a, b, c), (a, c, d)]
    return points, faces


def build(out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    files: dict[str, bytes | str] = {}
    tri = list(CUBE_TRIANGLES)

    flipped = list(tri)
    flipped[5] = reversed_face(flipped[5])
    colours = [(30 * i, 255 - 30 * i, (97 * i) % 256, 255) for i in range(8)]
    files["flipped_face.ply"] = ply_colours(CUBE, colours, flipped)

    inverted = [reversed_face(f) for f in tri]
    files["inverted_solid.stl"] = stl_binary(CUBE, inverted, [0x7C00 + i for i in range(12)])

    files["duplicate_face.obj"] = obj_text(
        CUBE, [*tri, tri[7]], "unit cube, triangle 8 written twice"
    )
    files["degenerate_face.off"] = off_text(CUBE, [*tri[:6], (1, 1, 2), *tri[6:]])
    extra = [(5, 5, 5), (-2, 0, 0), (0.5, 0.5, 0.5)]
    files["unreferenced_vertices.obj"] = obj_text(
        [*CUBE, *extra], tri, "unit cube plus three vertices no face uses"
    )
    files["open_box.obj"] = obj_text(
        CUBE, [q for k, q in enumerate(CUBE_QUADS) if k != 1], "unit cube of quads, top missing"
    )
    tetra = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (-1, 0, 0), (0, -1, 0), (0, 0, -1)]
    files["pinch_vertex.obj"] = obj_text(
        tetra,
        [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3), (0, 4, 5), (0, 6, 4), (0, 5, 6), (4, 6, 5)],
        "two closed tetrahedra touching at vertex 1 only",
    )
    files["fin.obj"] = obj_text(
        [*CUBE, (0.5, -0.2, -0.2)],
        [*tri, (0, 1, 8)],
        "unit cube plus a small fin triangle on the edge 1-2 (three faces on one edge)",
    )
    files["moebius.obj"] = obj_text(*moebius(), "Moebius strip: one-sided, cannot be oriented")
    files["textured_flipped.obj"] = textured_obj()
    crack = 1 + 2.0**-20  # 8 float32 steps from 1: a hairline crack, not a gap
    cracked = [*CUBE, (crack, 1, 1)]
    top = [tuple(8 if v == 6 else v for v in f) for f in tri[2:4]]
    files["cracked_cube.stl"] = stl_binary(cracked, [*tri[:2], *top, *tri[4:]], [0] * 12)
    far = [(3, 3, 3), (3.5, 3, 3), (3, 3.5, 3), (3, 3, 3.5)]
    files["two_shells.obj"] = obj_text(
        [*CUBE, *far],
        [*tri, (8, 10, 9), (8, 9, 11), (8, 11, 10), (9, 10, 11)],
        "unit cube and a small separate tetrahedron",
    )
    written = []
    for name, content in sorted(files.items()):
        path = out / name
        data = content.encode("ascii") if isinstance(content, str) else content
        path.write_bytes(data)
        written.append(path)
    return written


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args()
    for path in build(args.out):
        print(path.relative_to(ROOT) if path.is_relative_to(ROOT) else path)


if __name__ == "__main__":
    main()
