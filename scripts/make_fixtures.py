#!/usr/bin/env python3
"""Generate the deterministic mesh fixtures in ``fixtures/`` and ``fixtures/expected.json``.

Every fixture is built here from a few integers (or simple decimals) and written by the tiny
writers in this file: binary STL, ASCII STL, OBJ, PLY (ascii, binary little endian, binary big
endian) and OFF.  Only numpy and the standard library are used; no mesh library is involved and
no third-party data is copied.  Running the script twice gives byte-identical files.

``expected.json`` maps every fixture file name to a one-line ``"what"`` description plus the
topological values that follow from the construction (they are derived by hand below, from the
construction parameters; no topology algorithm is run).  A key is present only when its value is
certain from the construction and the definitions; ambiguous keys are left out on purpose.

Definitions (counts are taken after an exact weld of vertices with identical coordinates; faces
are triangles after fan-triangulating polygons, ``(p0, pk, pk+1)``):

* ``vertices``: distinct positions used by at least one face.
* ``faces``: triangles (including degenerate ones).
* ``edges``: distinct undirected edges of non-degenerate triangles.
* ``boundary_edges``: edges used by exactly one triangle.
* ``non_manifold_edges``: distinct edges used by three or more triangles.
* ``boundary_loops``: closed loops formed by the boundary edges.
* ``euler_characteristic``: V - E + F over the non-degenerate triangles.
* ``components``: triangles connected through shared edges.
* ``genus``: sum over orientable manifold components of (2 - chi_i - b_i) / 2, or null when a
  component is non-orientable or non-manifold.
* ``closed``: no boundary edge and no non-manifold edge.
* ``orientable``: every component admits a consistent orientation.
* ``winding_consistent``: every edge used by exactly two triangles is traversed once in each
  direction.
* ``non_manifold_vertices``: vertices whose incident triangles form more than one fan and that
  do not lie on a non-manifold edge (pinch / bowtie vertices).
* ``duplicate_faces``: triangles with the same vertex set as an earlier triangle.
* ``degenerate_faces``: triangles with a repeated vertex index after the weld.
* ``unreferenced_vertices``: file vertices used by no face.
* ``duplicate_vertices``: file vertex count minus distinct positions among all file vertices (for
  STL the file vertex count is 3 x facets).
* ``volume_sign``: +1 when the enclosed signed volume is positive (outward winding), -1 when it is
  negative, null when the mesh is not closed and consistently wound.

Usage::

    python scripts/make_fixtures.py [--out DIR]
"""

from __future__ import annotations

import argparse
import base64
import json
import math
import struct
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

Point = tuple[float, float, float]
Polygon = tuple[int, ...]
Triangle = tuple[int, int, int]
Expected = dict[str, object]

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_OUT = ROOT / "fixtures"

KEYS = (
    "vertices",
    "faces",
    "polygons",
    "edges",
    "boundary_edges",
    "non_manifold_edges",
    "boundary_loops",
    "euler_characteristic",
    "components",
    "genus",
    "closed",
    "orientable",
    "winding_consistent",
    "non_manifold_vertices",
    "duplicate_faces",
    "degenerate_faces",
    "self_intersections",
    "self_intersecting_faces",
    "unreferenced_vertices",
    "duplicate_vertices",
    "volume_sign",
)

# --------------------------------------------------------------------------------------------
# Small helpers
# --------------------------------------------------------------------------------------------


def num(x: float) -> str:
    """Shortest fixed-point text for ``x`` (at most 6 decimals, never ``-0``)."""
    text = f"{x:.6f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def clean(x: float) -> float:
    """Round to 6 decimals and turn ``-0.0`` into ``0.0`` so text and binary agree exactly."""
    return round(x, 6) + 0.0


def fan(poly: Sequence[int]) -> list[Triangle]:
    """Fan-triangulate a polygon from its first corner."""
    return [(poly[0], poly[k], poly[k + 1]) for k in range(1, len(poly) - 1)]


def triangulate(polys: Sequence[Sequence[int]]) -> list[Triangle]:
    """Fan-triangulate every polygon of a face list."""
    return [tri for poly in polys for tri in fan(poly)]


def reverse(poly: Sequence[int]) -> Polygon:
    """Return the polygon with opposite winding (first corner kept)."""
    return (poly[0], *reversed(poly[1:]))


def unit_normal(a: Point, b: Point, c: Point) -> Point:
    """Right-hand-rule unit normal of triangle ``abc`` (zero vector for a degenerate one)."""
    n = np.cross(np.subtract(b, a, dtype=np.float64), np.subtract(c, a, dtype=np.float64))
    length = float(np.linalg.norm(n))
    if length == 0.0:
        return (0.0, 0.0, 0.0)
    return (float(n[0]) / length + 0.0, float(n[1]) / length + 0.0, float(n[2]) / length + 0.0)


def expect(what: str, **values: object) -> Expected:
    """Build an expectation record with keys in canonical order."""
    unknown = set(values) - set(KEYS)
    if unknown:
        raise ValueError(f"unknown expectation keys: {sorted(unknown)}")
    record: Expected = {"what": what}
    record.update({key: values[key] for key in KEYS if key in values})
    return record


def clean_closed(
    what: str,
    *,
    v: int,
    f: int,
    components: int = 1,
    genus: int = 0,
    file_vertices: int | None = None,
    volume_sign: int = 1,
    polygons: int | None = None,
    sides: int | None = None,
    self_intersections: int = 0,
    self_intersecting_faces: int = 0,
) -> Expected:
    """Describe closed, consistently wound 2-manifold(s) without defects (crossings only where
    the construction puts them).

    `f` counts triangles (after fan triangulation). For a polygon mesh give `polygons` and
    their total `sides`: an edge is a polygon side, shared by exactly two polygons, so
    E = sides / 2 and chi = V - E + polygons; for triangles E = 3F/2 and chi = V - E + F. The
    hand counts are checked against Euler-Poincare (chi = 2 * components - 2 * genus).
    """
    if polygons is None:
        polygons, sides = f, 3 * f
    if sides is None or sides % 2:
        raise ValueError("a closed surface's polygon sides pair up: give an even `sides`")
    e = sides // 2
    chi = v - e + polygons
    if chi != 2 * components - 2 * genus:
        raise ValueError(f"{what}: hand counts give chi={chi}, inconsistent with the genus")
    n_file = v if file_vertices is None else file_vertices
    return expect(
        what,
        vertices=v,
        faces=f,
        polygons=polygons,
        edges=e,
        boundary_edges=0,
        non_manifold_edges=0,
        boundary_loops=0,
        euler_characteristic=chi,
        components=components,
        genus=genus,
        closed=True,
        orientable=True,
        winding_consistent=True,
        non_manifold_vertices=0,
        duplicate_faces=0,
        degenerate_faces=0,
        unreferenced_vertices=0,
        duplicate_vertices=n_file - v,
        volume_sign=volume_sign,
        self_intersections=self_intersections,
        self_intersecting_faces=self_intersecting_faces,
    )


# --------------------------------------------------------------------------------------------
# Writers
# --------------------------------------------------------------------------------------------


def stl_binary(
    header: str,
    verts: Sequence[Point],
    tris: Sequence[Triangle],
    *,
    negate_normals: bool = False,
    override: dict[tuple[int, int], Point] | None = None,
) -> bytes:
    """Binary STL: 80-byte header, uint32 count, then normal + 3 vertices (float32) + uint16.

    ``override`` maps (triangle number, corner number) to a replacement position for that one
    corner only (used to make a hairline crack).
    """
    head = header.encode("ascii")
    if len(head) > 80:
        raise ValueError("STL header longer than 80 bytes")
    out = [head.ljust(80, b" "), struct.pack("<I", len(tris))]
    for t, tri in enumerate(tris):
        corners = [verts[i] for i in tri]
        if override:
            corners = [override.get((t, k), p) for k, p in enumerate(corners)]
        normal = unit_normal(*corners)
        if negate_normals:
            normal = (-normal[0] + 0.0, -normal[1] + 0.0, -normal[2] + 0.0)
        values = np.array([normal, *corners], dtype="<f4")
        out.append(values.tobytes() + struct.pack("<H", 0))
    return b"".join(out)


def stl_ascii(name: str, verts: Sequence[Point], tris: Sequence[Triangle]) -> bytes:
    """ASCII STL with ``%e`` coordinates."""
    lines = [f"solid {name}"]
    for tri in tris:
        corners = [verts[i] for i in tri]
        n = unit_normal(*corners)
        lines.append(f"  facet normal {n[0]:e} {n[1]:e} {n[2]:e}")
        lines.append("    outer loop")
        for p in corners:
            lines.append(f"      vertex {p[0] + 0.0:e} {p[1] + 0.0:e} {p[2] + 0.0:e}")
        lines.append("    endloop")
        lines.append("  endfacet")
    lines.append(f"endsolid {name}")
    return ("\n".join(lines) + "\n").encode("ascii")


def obj_text(
    verts: Sequence[Point],
    faces: Sequence[Sequence[int]],
    comments: Sequence[str] = (),
    newline: str = "\n",
) -> bytes:
    """Plain OBJ (``v`` and 1-based ``f`` lines)."""
    lines = [f"# {c}" for c in comments]
    lines += [f"v {num(p[0])} {num(p[1])} {num(p[2])}" for p in verts]
    lines += ["f " + " ".join(str(i + 1) for i in face) for face in faces]
    return (newline.join(lines) + newline).encode("ascii")


def off_text(verts: Sequence[Point], faces: Sequence[Sequence[int]], n_edges: int = 0) -> bytes:
    """Plain OFF (one record per line)."""
    lines = ["OFF", f"{len(verts)} {len(faces)} {n_edges}"]
    lines += [f"{num(p[0])} {num(p[1])} {num(p[2])}" for p in verts]
    lines += [f"{len(face)} " + " ".join(str(i) for i in face) for face in faces]
    return ("\n".join(lines) + "\n").encode("ascii")


PLY_TYPES = {
    "char": "b",
    "uchar": "B",
    "short": "h",
    "ushort": "H",
    "int": "i",
    "uint": "I",
    "float": "f",
    "double": "d",
}


def ply(
    fmt: str,
    vertex_props: Sequence[tuple[str, str]],
    vertex_rows: Sequence[Sequence[float]],
    faces: Sequence[Sequence[int]],
    *,
    list_types: tuple[str, str] = ("uchar", "int"),
    face_extra: Sequence[tuple[str, str]] = (),
    face_extra_rows: Sequence[Sequence[int]] = (),
    comment: str = "",
) -> bytes:
    """PLY writer for ``ascii``, ``binary_little_endian`` and ``binary_big_endian``.

    The face element is ``list <count> <index> vertex_indices`` followed by ``face_extra``.
    """
    header = ["ply", f"format {fmt} 1.0", "comment generated by scripts/make_fixtures.py"]
    if comment:
        header.append(f"comment {comment}")
    header.append(f"element vertex {len(vertex_rows)}")
    header += [f"property {t} {name}" for t, name in vertex_props]
    header.append(f"element face {len(faces)}")
    header.append(f"property list {list_types[0]} {list_types[1]} vertex_indices")
    header += [f"property {t} {name}" for t, name in face_extra]
    header.append("end_header")
    head = ("\n".join(header) + "\n").encode("ascii")
    extras = face_extra_rows or [()] * len(faces)

    if fmt == "ascii":

        def cell(t: str, x: float) -> str:
            return num(x) if t in ("float", "double") else str(int(x))

        rows = [
            " ".join(cell(t, x) for (t, _), x in zip(vertex_props, row, strict=True))
            for row in vertex_rows
        ]
        for face, extra in zip(faces, extras, strict=True):
            items = [str(len(face)), *(str(i) for i in face), *(str(x) for x in extra)]
            rows.append(" ".join(items))
        return head + ("\n".join(rows) + "\n").encode("ascii")

    order = {"binary_little_endian": "<", "binary_big_endian": ">"}[fmt]
    vfmt = order + "".join(PLY_TYPES[t] for t, _ in vertex_props)
    body = [struct.pack(vfmt, *row) for row in vertex_rows]
    efmt = order + "".join(PLY_TYPES[t] for t, _ in face_extra)
    for face, extra in zip(faces, extras, strict=True):
        ffmt = order + PLY_TYPES[list_types[0]] + PLY_TYPES[list_types[1]] * len(face)
        body.append(struct.pack(ffmt, len(face), *face) + struct.pack(efmt, *extra))
    return head + b"".join(body)


PlyProperty = tuple[str, ...]  # ("float", "x") or ("list", "uchar", "float", "texcoords")


def ply_elements(
    fmt: str, elements: Sequence[tuple[str, Sequence[PlyProperty], Sequence[Sequence[object]]]]
) -> bytes:
    """PLY writer for any elements whose properties may be lists (a list cell is a sequence).

    Each element is ``(name, properties, rows)``; a property is ``(type, name)`` or
    ``("list", count_type, item_type, name)``. Written in the order given."""
    header = ["ply", f"format {fmt} 1.0", "comment generated by scripts/make_fixtures.py"]
    for name, props, rows in elements:
        header.append(f"element {name} {len(rows)}")
        header += [f"property {' '.join(prop)}" for prop in props]
    header.append("end_header")
    head = ("\n".join(header) + "\n").encode("ascii")

    def floaty(t: str) -> bool:
        return t in ("float", "double")

    if fmt == "ascii":
        lines = []
        for _, props, rows in elements:
            for row in rows:
                cells: list[str] = []
                for prop, value in zip(props, row, strict=True):
                    if prop[0] == "list":
                        items = list(value)  # type: ignore[call-overload]
                        cells.append(str(len(items)))
                        cells += [num(x) if floaty(prop[2]) else str(int(x)) for x in items]
                    else:
                        cells.append(num(value) if floaty(prop[0]) else str(int(value)))  # type: ignore[arg-type]
                lines.append(" ".join(cells))
        return head + ("\n".join(lines) + "\n").encode("ascii")
    order = {"binary_little_endian": "<", "binary_big_endian": ">"}[fmt]
    body = []
    for _, props, rows in elements:
        for row in rows:
            for prop, value in zip(props, row, strict=True):
                if prop[0] == "list":
                    items = list(value)  # type: ignore[call-overload]
                    body.append(struct.pack(order + PLY_TYPES[prop[1]], len(items)))
                    body.append(struct.pack(order + PLY_TYPES[prop[2]] * len(items), *items))
                else:
                    body.append(struct.pack(order + PLY_TYPES[prop[0]], value))
    return head + b"".join(body)


# --------------------------------------------------------------------------------------------
# Base shapes (outward = counter-clockwise seen from outside)
# --------------------------------------------------------------------------------------------

# Unit cube: 0-3 bottom ring (counter-clockwise seen from +z), 4-7 top ring above them.
CUBE_V: list[Point] = [
    (0, 0, 0),
    (1, 0, 0),
    (1, 1, 0),
    (0, 1, 0),
    (0, 0, 1),
    (1, 0, 1),
    (1, 1, 1),
    (0, 1, 1),
]


def prism_faces(n: int) -> list[Polygon]:
    """Outward faces of a prism over a convex ``n``-gon ring 0..n-1 (ccw) with top ring n..2n-1.

    Order: bottom cap (reversed ring), top cap, then the side quads.
    """
    bottom = reverse(tuple(range(n)))
    top = tuple(range(n, 2 * n))
    sides = [(k, (k + 1) % n, n + (k + 1) % n, n + k) for k in range(n)]
    return [bottom, top, *sides]


CUBE_Q: list[Polygon] = prism_faces(4)  # 6 outward quads
CUBE_T: list[Triangle] = triangulate(CUBE_Q)  # 12 outward triangles

# Tetrahedron on the unit axes, outward.
TET_V: list[Point] = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
TET_T: list[Triangle] = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]


def translate(verts: Sequence[Point], d: Point) -> list[Point]:
    """Shift every vertex by ``d``."""
    return [(p[0] + d[0], p[1] + d[1], p[2] + d[2]) for p in verts]


# --------------------------------------------------------------------------------------------
# Fixtures.  Each builder returns {file name: (bytes, expectations)}.
# --------------------------------------------------------------------------------------------

Fixtures = dict[str, tuple[bytes, Expected]]

# A closed cube: V = 8, F = 12 (6 quads x 2), E = 18, chi = 2.
CUBE_V_COUNT = 8
CUBE_F_COUNT = 12


def stl_fixtures() -> Fixtures:
    """STL files: tetrahedron, cubes, the hairline crack, two shells, wrong normals."""
    out: Fixtures = {}
    out["tetrahedron.stl"] = (
        stl_binary("solid tetrahedron - binary STL, header starts with 'solid'", TET_V, TET_T),
        clean_closed(
            "Binary STL unit tetrahedron whose 80-byte header starts with 'solid '; outward "
            "winding, correct normals",
            v=4,
            f=4,
            file_vertices=3 * 4,
        ),
    )
    out["cube_binary_solid_header.stl"] = (
        stl_binary("solid cube exported by a CAD tool (this is binary STL)", CUBE_V, CUBE_T),
        clean_closed(
            "Binary STL unit cube, 12 outward triangles, header starts with 'solid'",
            v=CUBE_V_COUNT,
            f=CUBE_F_COUNT,
            file_vertices=3 * CUBE_F_COUNT,
        ),
    )
    out["cube_ascii.stl"] = (
        stl_ascii("cube", CUBE_V, CUBE_T),
        clean_closed(
            "ASCII STL unit cube, 12 outward triangles",
            v=CUBE_V_COUNT,
            f=CUBE_F_COUNT,
            file_vertices=3 * CUBE_F_COUNT,
        ),
    )
    out["wrong_normals.stl"] = (
        stl_binary(
            "solid cube with every facet normal negated", CUBE_V, CUBE_T, negate_normals=True
        ),
        clean_closed(
            "Binary STL unit cube with outward winding but every stored facet normal negated "
            "(topology and volume sign come from the winding)",
            v=CUBE_V_COUNT,
            f=CUBE_F_COUNT,
            file_vertices=3 * CUBE_F_COUNT,
        ),
    )
    # Two disjoint unit cubes, the second shifted by 3 along x.
    two_v = CUBE_V + translate(CUBE_V, (3, 0, 0))
    two_t = CUBE_T + [(a + 8, b + 8, c + 8) for a, b, c in CUBE_T]
    out["two_shells.stl"] = (
        stl_binary("solid two disjoint cubes", two_v, two_t),
        clean_closed(
            "Binary STL of two disjoint closed unit cubes ([0,1]^3 and [3,4]x[0,1]^2)",
            v=2 * CUBE_V_COUNT,
            f=2 * CUBE_F_COUNT,
            components=2,
            file_vertices=3 * 2 * CUBE_F_COUNT,
        ),
    )

    # Hairline crack.  CUBE_T[0] is the bottom triangle (0,0,0)-(0,1,0)-(1,1,0); its copy of
    # corner (0,0,0) is moved to (1e-9, 0, 0) (1e-9 of the unit bbox; representable in float32
    # because it sits next to 0).  After the exact weld that triangle uses a 9th vertex P', so the
    # edges P-(0,1,0) and P-(1,1,0) keep only their other triangle, and P'-(0,1,0), P'-(1,1,0)
    # are used once: 4 boundary edges forming the single loop P-(0,1,0)-P'-(1,1,0)-P.
    # V = 9, F = 12, E = 18 + 2 = 20, chi = 1, one disc-like boundary -> genus (2-1-1)/2 = 0.
    if CUBE_T[0] != (0, 3, 2):
        raise AssertionError("cube triangulation changed; re-derive the hairline crack")
    crack = {(0, 0): (1e-9, 0.0, 0.0)}
    out["hairline_crack.stl"] = (
        stl_binary("solid cube with a hairline crack", CUBE_V, CUBE_T, override=crack),
        expect(
            "Binary STL unit cube; in bottom triangle (0,0,0)-(0,1,0)-(1,1,0) the copy of corner "
            "(0,0,0) is moved to (1e-9,0,0), so the exact weld leaves 4 boundary edges in 1 loop: "
            "(0,0,0)-(0,1,0), (0,0,0)-(1,1,0), (1e-9,0,0)-(0,1,0), (1e-9,0,0)-(1,1,0)",
            vertices=9,
            faces=12,
            edges=20,
            boundary_edges=4,
            non_manifold_edges=0,
            boundary_loops=1,
            euler_characteristic=9 - 20 + 12,
            components=1,
            genus=0,
            closed=False,
            orientable=True,
            winding_consistent=True,
            non_manifold_vertices=0,
            duplicate_faces=0,
            degenerate_faces=0,
            unreferenced_vertices=0,
            duplicate_vertices=3 * 12 - 9,
            volume_sign=None,
        ),
    )
    # The same cracked cube beside a second closed cube whose corner sits 5e-10 from the
    # crack's corner (0,0,0): the cube [-1-5e-10, -5e-10] x [-1,0] x [-1,0] (in float32 its
    # low x is -1). The weld that closes the crack (1e-9, chained) also joins the second
    # cube's corner to the first cube: a pinch vertex appears (0 -> 1), so it must not be
    # recommended. V = 9 + 8, E = 20 + 18, F = 24, one loop of 4 boundary edges.
    near = [(-1.0 - 5e-10 if x == 0 else -5e-10, y - 1.0, z - 1.0) for x, y, z in CUBE_V]
    both_t = CUBE_T + [(a + 8, b + 8, c + 8) for a, b, c in CUBE_T]
    out["hairline_crack_near_shell.stl"] = (
        stl_binary(
            "cracked cube and a cube touching its corner", CUBE_V + near, both_t, override=crack
        ),
        expect(
            "Binary STL: hairline_crack.stl's cube plus a closed cube whose corner is 5e-10 "
            "from the crack's corner; welding the crack would pinch the two cubes together",
            vertices=17,
            faces=24,
            edges=38,
            boundary_edges=4,
            non_manifold_edges=0,
            boundary_loops=1,
            euler_characteristic=17 - 38 + 24,
            components=2,
            genus=0,
            closed=False,
            orientable=True,
            winding_consistent=True,
            non_manifold_vertices=0,
            duplicate_faces=0,
            degenerate_faces=0,
            unreferenced_vertices=0,
            duplicate_vertices=3 * 24 - 17,
            volume_sign=None,
        ),
    )
    return out


def ply_off_fixtures() -> Fixtures:
    """PLY (ascii / binary LE / binary BE / mixed polygons) and OFF fixtures."""
    out: Fixtures = {}
    cube = clean_closed("", v=CUBE_V_COUNT, f=CUBE_F_COUNT, polygons=6, sides=24)
    xyz_float = [("float", "x"), ("float", "y"), ("float", "z")]

    def with_what(what: str, base: Expected) -> Expected:
        return {**base, "what": what}

    out["cube_ascii.ply"] = (
        ply("ascii", xyz_float, CUBE_V, CUBE_Q),
        with_what("PLY ascii unit cube as 6 outward quads (float xyz, list uchar int)", cube),
    )
    out["cube_binary_le.ply"] = (
        ply("binary_little_endian", xyz_float, CUBE_V, CUBE_Q),
        with_what(
            "PLY binary_little_endian unit cube as 6 outward quads (float xyz, list uchar int)",
            cube,
        ),
    )
    colours = [(255 * (i & 1), 255 * ((i >> 1) & 1), 255 * ((i >> 2) & 1)) for i in range(8)]
    rows_be = [(*p, *c) for p, c in zip(CUBE_V, colours, strict=True)]
    props_be = [("double", "x"), ("double", "y"), ("double", "z")]
    props_be += [("uchar", "red"), ("uchar", "green"), ("uchar", "blue")]
    out["cube_binary_be.ply"] = (
        ply("binary_big_endian", props_be, rows_be, CUBE_Q, list_types=("ushort", "uint")),
        with_what(
            "PLY binary_big_endian unit cube as 6 outward quads (double xyz + uchar rgb, "
            "list ushort uint)",
            cube,
        ),
    )

    # Square pyramid: base ring 0-3 (ccw from +z), apex 4.  1 quad + 4 triangles.
    # V = 5, F = 2 + 4 = 6 triangles, 5 polygons of 16 sides: E = 8, chi = 5 - 8 + 5 = 2.
    pyr_v: list[Point] = [(0, 0, 0), (2, 0, 0), (2, 2, 0), (0, 2, 0), (1, 1, 2)]
    pyr_f: list[Polygon] = [reverse((0, 1, 2, 3))] + [(k, (k + 1) % 4, 4) for k in range(4)]
    flags = [(k + 1,) for k in range(len(pyr_f))]
    out["mixed_polygons_binary.ply"] = (
        ply(
            "binary_little_endian",
            xyz_float,
            pyr_v,
            pyr_f,
            face_extra=[("uchar", "flags")],
            face_extra_rows=flags,
            comment="square pyramid: one quad and four triangles; extra face property flags",
        ),
        clean_closed(
            "PLY binary_little_endian closed square pyramid mixing 1 quad and 4 triangles, with "
            "an extra 'uchar flags' face property after the index list",
            v=5,
            f=6,
            polygons=5,
            sides=16,
        ),
    )

    # List properties on any element (PLY allows them everywhere): the same unit cube, its
    # vertices carrying a per-vertex list of varying length (1 or 2 floats), in all three
    # encodings; its faces carrying a texcoord list beside the indices; and a vendor element
    # with lists between the vertices and the faces. Each is the cube above: same expectations.
    vertex_lists = [("float", "x"), ("float", "y"), ("float", "z")]
    vertex_lists.append(("list", "uchar", "float", "texcoords"))  # type: ignore[arg-type]
    lists_rows = [(*p, [i * 0.5] if i % 2 else [i * 0.25, 1.0]) for i, p in enumerate(CUBE_V)]
    face_index = [("list", "uchar", "int", "vertex_indices")]
    cube_faces = [(list(q),) for q in CUBE_Q]
    for fmt, tag in (
        ("ascii", "ascii"),
        ("binary_little_endian", "binary_le"),
        ("binary_big_endian", "binary_be"),
    ):
        out[f"cube_vertex_lists_{tag}.ply"] = (
            ply_elements(
                fmt, [("vertex", vertex_lists, lists_rows), ("face", face_index, cube_faces)]
            ),
            with_what(
                f"PLY {fmt} unit cube as 6 outward quads whose vertices carry a list property "
                "(list uchar float texcoords, 1 or 2 items) after x y z",
                cube,
            ),
        )
    face_texcoords = [*face_index, ("list", "uchar", "float", "texcoord"), ("uchar", "flags")]
    corner_uv = [[0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0]] * len(CUBE_Q)
    out["cube_face_texcoords.ply"] = (
        ply_elements(
            "binary_little_endian",
            [
                ("vertex", xyz_float, CUBE_V),
                (
                    "face",
                    face_texcoords,
                    [(*f, uv, 7) for f, uv in zip(cube_faces, corner_uv, strict=True)],
                ),
            ],
        ),
        with_what(
            "PLY binary_little_endian unit cube as 6 outward quads whose faces carry a "
            "per-corner texcoord list and a uchar flags after vertex_indices",
            cube,
        ),
    )
    vendor = [("list", "uchar", "int", "members"), ("float", "weight")]
    vendor_rows = [([0, 1, 2], 0.5), ([], 1.5), ([7] * 5, 2.5)]
    for fmt, tag in (("ascii", "ascii"), ("binary_big_endian", "binary_be")):
        out[f"cube_vendor_element_{tag}.ply"] = (
            ply_elements(
                fmt,
                [
                    ("vertex", xyz_float, CUBE_V),
                    ("vendor_groups", vendor, vendor_rows),
                    ("face", face_index, cube_faces),
                ],
            ),
            with_what(
                f"PLY {fmt} unit cube as 6 outward quads with a vendor element of 3 records "
                "(a list of 3, 0 and 5 ints, then a float) between the vertices and the faces",
                cube,
            ),
        )

    out["cube.off"] = (
        off_text(CUBE_V, CUBE_Q, n_edges=12),
        with_what("OFF unit cube as 6 outward quads", cube),
    )

    # Tetrahedron with records wrapped across lines and comments everywhere.  Vertex records
    # are free-format (two on one line, one split over lines); face records wrap too, but each
    # one ends its line, because in Geomview OFF numbers after the last index of a face are a
    # colour specification (so two faces on one line would be ambiguous).
    wrapped = "\n".join(
        [
            "OFF",
            "# a tetrahedron whose records wrap across lines",
            "4 4",
            "0  # counts may wrap too; the edge count is on its own line",
            "# vertex 0 split over two lines",
            "0 0",
            "0",
            "1 0 0   0 1 0  # vertices 1 and 2 share a line",
            "0",
            "0",
            "1",
            "3 0 2 1",
            "3 0",
            "# a comment inside a face record",
            "1 3",
            "3",
            "0 3 2",
            "3 1 2",
            "3  # a face record still ends its line: trailing numbers would be a colour",
            "",
        ]
    )
    out["wrapped_records.off"] = (
        wrapped.encode("ascii"),
        clean_closed(
            "OFF unit tetrahedron whose count, vertex and face records wrap across lines, with "
            "'#' comments",
            v=4,
            f=4,
        ),
    )
    return out


def simple_obj_fixtures() -> Fixtures:
    """OBJ fixtures with simple v/f lines."""
    out: Fixtures = {}

    # Open box: the cube without its top quad.  V = 8, 5 quads (F = 10 triangles), E = 12
    # sides, chi = 8 - 12 + 5 = 1; the 4 top rim edges are the one boundary loop; genus
    # (2 - 1 - 1) / 2 = 0.
    box_q = [q for q in CUBE_Q if q != (4, 5, 6, 7)]
    out["open_box.obj"] = (
        obj_text(CUBE_V, box_q, ["unit cube without its top quad"]),
        expect(
            "Unit cube missing its top quad: one 4-edge boundary loop",
            vertices=8,
            faces=10,
            polygons=5,
            edges=12,
            boundary_edges=4,
            non_manifold_edges=0,
            boundary_loops=1,
            euler_characteristic=8 - 12 + 5,
            components=1,
            genus=0,
            closed=False,
            orientable=True,
            winding_consistent=True,
            non_manifold_vertices=0,
            duplicate_faces=0,
            degenerate_faces=0,
            unreferenced_vertices=0,
            duplicate_vertices=0,
            volume_sign=None,
        ),
    )

    # Fin: three triangles on the edge (0,0,0)-(1,0,0).  V = 5, F = 3, E = 1 + 3 * 2 = 7.
    # The shared edge is used 3 times; the 6 others once.  No edge is used exactly twice, so
    # winding_consistent holds vacuously.  Boundary loops / orientability are ambiguous: omitted.
    fin_v: list[Point] = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (0, -1, -1)]
    fin_f = [(0, 1, 2), (0, 1, 3), (0, 1, 4)]
    out["fin.obj"] = (
        obj_text(fin_v, fin_f, ["three triangles sharing the edge 1-2"]),
        expect(
            "Three triangles sharing one edge (a fin): 1 non-manifold edge used 3 times",
            vertices=5,
            faces=3,
            edges=7,
            boundary_edges=6,
            non_manifold_edges=1,
            euler_characteristic=5 - 7 + 3,
            components=1,
            genus=None,
            closed=False,
            winding_consistent=True,
            non_manifold_vertices=0,
            duplicate_faces=0,
            degenerate_faces=0,
            unreferenced_vertices=0,
            duplicate_vertices=0,
            volume_sign=None,
        ),
    )

    # Bowtie: two triangles meeting only at the origin.  V = 5, F = 2, E = 6, all boundary.
    # Loop count through the pinch and genus are ambiguous: omitted.
    bow_v: list[Point] = [(0, 0, 0), (1, 1, 0), (-1, 1, 0), (-1, -1, 0), (1, -1, 0)]
    bow_f = [(0, 1, 2), (0, 3, 4)]
    out["bowtie.obj"] = (
        obj_text(bow_v, bow_f, ["two triangles sharing only vertex 1"]),
        expect(
            "Two triangles sharing one vertex only (bowtie): 2 components, 1 pinch vertex",
            vertices=5,
            faces=2,
            edges=6,
            boundary_edges=6,
            non_manifold_edges=0,
            euler_characteristic=5 - 6 + 2,
            components=2,
            closed=False,
            orientable=True,
            winding_consistent=True,
            non_manifold_vertices=1,
            duplicate_faces=0,
            degenerate_faces=0,
            unreferenced_vertices=0,
            duplicate_vertices=0,
            volume_sign=None,
        ),
    )

    # Two unit cubes [0,1]^3 and [1,2]x[1,2]x[0,1] sharing the edge (1,1,0)-(1,1,1), which is
    # a side of 2 quads of each cube.  V = 8 + 8 - 2 = 14, 12 quads (F = 24 triangles),
    # E = 12 + 12 - 1 = 23, chi = 14 - 23 + 12 = 3.  Connected through the shared edge.
    second = translate(CUBE_V, (1, 1, 0))
    two_v = CUBE_V + [p for p in second if p not in ((1, 1, 0), (1, 1, 1))]
    index = {p: i for i, p in enumerate(two_v)}
    two_q = CUBE_Q + [tuple(index[second[i]] for i in q) for q in CUBE_Q]
    out["two_cubes_sharing_edge.obj"] = (
        obj_text(two_v, two_q, ["two closed unit cubes sharing the edge (1,1,0)-(1,1,1)"]),
        expect(
            "Two closed unit cubes sharing exactly one edge, used by 4 triangles",
            vertices=14,
            faces=24,
            polygons=12,
            edges=23,
            boundary_edges=0,
            non_manifold_edges=1,
            boundary_loops=0,
            euler_characteristic=14 - 23 + 12,
            components=1,
            genus=None,
            closed=False,
            winding_consistent=True,
            non_manifold_vertices=0,
            duplicate_faces=0,
            degenerate_faces=0,
            unreferenced_vertices=0,
            duplicate_vertices=0,
            volume_sign=None,
        ),
    )

    # Two tetrahedra touching at the origin: the second is the first reflected through the
    # origin (orientation reversing, so its faces are reversed to stay outward).
    # V = 4 + 3 = 7, F = 8, E = 12, chi = 3; 2 components; the origin is a pinch vertex.
    # Per-component genus is ambiguous with a shared vertex: omitted.
    refl_v = TET_V + [(-p[0], -p[1], -p[2]) for p in TET_V[1:]]
    shift = {0: 0, 1: 4, 2: 5, 3: 6}
    refl_t = TET_T + [reverse(tuple(shift[i] for i in t)) for t in TET_T]
    out["tetrahedra_sharing_vertex.obj"] = (
        obj_text(refl_v, refl_t, ["two outward tetrahedra touching at vertex 1 (the origin)"]),
        expect(
            "Two closed outward tetrahedra touching at one vertex: closed, 2 components, "
            "1 non-manifold vertex",
            vertices=7,
            faces=8,
            edges=12,
            boundary_edges=0,
            non_manifold_edges=0,
            boundary_loops=0,
            euler_characteristic=7 - 12 + 8,
            components=2,
            closed=True,
            orientable=True,
            winding_consistent=True,
            non_manifold_vertices=1,
            duplicate_faces=0,
            degenerate_faces=0,
            unreferenced_vertices=0,
            duplicate_vertices=0,
            volume_sign=1,
        ),
    )

    # Cube triangles with triangle 5 reversed: still a closed sphere (orientable), but the
    # winding is inconsistent on its three edges, so volume_sign is null.
    flipped = [reverse(t) if k == 5 else t for k, t in enumerate(CUBE_T)]
    flip_exp = clean_closed("", v=8, f=12)
    flip_exp.update(
        what="Closed unit cube (12 triangles) with one triangle's winding reversed",
        winding_consistent=False,
        volume_sign=None,
    )
    out["flipped_face.obj"] = (obj_text(CUBE_V, flipped, ["cube, triangle 6 reversed"]), flip_exp)

    out["inverted_cube.obj"] = (
        obj_text(CUBE_V, [reverse(q) for q in CUBE_Q], ["unit cube wound inward"]),
        clean_closed(
            "Closed unit cube with all faces wound inward",
            v=8,
            f=12,
            polygons=6,
            sides=24,
            volume_sign=-1,
        ),
    )

    # Tetrahedron + exact copy of its first face.  V = 4, F = 5, E = 6; the copied face's 3
    # edges are used 3 times (non-manifold), the other 3 edges twice (consistently).
    # chi = 4 - 6 + 5 = 3 (the duplicate is not degenerate).
    out["duplicate_face.obj"] = (
        obj_text(TET_V, [*TET_T, TET_T[0]], ["tetrahedron plus a copy of its first face"]),
        expect(
            "Closed tetrahedron plus one exact duplicate of one face",
            vertices=4,
            faces=5,
            edges=6,
            boundary_edges=0,
            non_manifold_edges=3,
            boundary_loops=0,
            euler_characteristic=4 - 6 + 5,
            components=1,
            genus=None,
            closed=False,
            winding_consistent=True,
            non_manifold_vertices=0,
            duplicate_faces=1,
            degenerate_faces=0,
            unreferenced_vertices=0,
            duplicate_vertices=0,
            volume_sign=None,
        ),
    )

    unref_v = [*TET_V, (5, 5, 5), (-5, 2, 7)]
    unref = clean_closed("", v=4, f=4)
    unref.update(
        what="Closed tetrahedron plus 2 vertices no face uses",
        unreferenced_vertices=2,
    )
    out["unreferenced_vertices.obj"] = (
        obj_text(unref_v, TET_T, ["tetrahedron plus two unused vertices"]),
        unref,
    )

    # Tetrahedron + triangle "f 1 1 2".  Degenerate faces do not count for edges / chi.
    # Components and genus are omitted (whether a degenerate face joins a component is an
    # implementation choice).
    degen = clean_closed("", v=4, f=4)
    degen.update(what="Closed tetrahedron plus one triangle 'f 1 1 2' with a repeated index")
    degen.update(faces=5, polygons=5, degenerate_faces=1)
    del degen["components"], degen["genus"]
    out["degenerate_face.obj"] = (
        obj_text(TET_V, [*TET_T, (0, 0, 1)], ["tetrahedron plus the degenerate face 1 1 2"]),
        degen,
    )

    # Pillow: the same triangle twice, opposite windings.  V = 3, F = 2, E = 3, every edge used
    # twice in opposite directions, chi = 2.  The second face repeats the first's vertex set
    # (duplicate_faces = 1).  The signed volume is exactly 0, so volume_sign is omitted.
    pillow = clean_closed("", v=3, f=2)
    # Two faces on the same three vertices always count as one crossing pair.
    pillow.update(
        what="Two triangles on the same 3 vertices with opposite winding: closed, chi 2, "
        "violates the Heawood bound V >= 4",
        duplicate_faces=1,
        self_intersections=1,
        self_intersecting_faces=2,
    )
    del pillow["volume_sign"]
    out["pillow.obj"] = (
        obj_text([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1, 2), (0, 2, 1)], ["pillow"]),
        pillow,
    )

    # Zero-area sliver.  Tetrahedron A B C D with A=(0,0,0) B=(2,0,0) C=(0,2,0) D=(0,0,2) and
    # the midpoint M=(1,0,0) of AB.  The outward y=0 face A B D is replaced by A M D + M B D,
    # and the sliver A B M (collinear, distinct indices) closes the gap between edge AB of the
    # face A C B (traversed B->A) and the path A->M->B, wound so every edge is used once in each
    # direction.
    # V = 5, F = 3 + 2 + 1 = 6, E = 6 + 3 (AM, MB, MD) = 9, chi = 2; every edge used twice.
    za_v: list[Point] = [(0, 0, 0), (2, 0, 0), (0, 2, 0), (0, 0, 2), (1, 0, 0)]
    a, b, c, d, m = range(5)
    za_f = [(a, c, b), (a, d, c), (b, c, d), (a, m, d), (m, b, d), (a, b, m)]
    out["zero_area_face.obj"] = (
        obj_text(za_v, za_f, ["tetrahedron; face ABD split at the midpoint M of AB + sliver ABM"]),
        clean_closed(
            "Closed tetrahedron whose face ABD is split at the midpoint M of AB into AMD + MBD, "
            "with the zero-area sliver A-B-M (distinct, collinear) closing the surface",
            v=5,
            f=6,
            # the sliver takes no part, but M lies on edge AB of face ACB: ACB touches AMD
            # (shared A; M on AMD's far edge MD) and MBD (shared B) there: 2 pairs, 3 faces
            self_intersections=2,
            self_intersecting_faces=3,
        ),
    )

    out["crlf_quads.obj"] = (
        obj_text(CUBE_V, CUBE_Q, ["unit cube, quads, CRLF line endings"], newline="\r\n"),
        clean_closed(
            "Unit cube as 6 outward quads with CRLF line endings", v=8, f=12, polygons=6, sides=24
        ),
    )

    # Pentagonal prism over a convex integer pentagon: 2 pentagons + 5 quads.
    # V = 10, F = 2 * 3 + 5 * 2 = 16 triangles, 7 polygons of 30 sides: E = 15, chi = 2.
    penta = [(0, 0), (2, 0), (3, 2), (1, 3), (-1, 2)]
    pr_v: list[Point] = [(x, y, 0) for x, y in penta] + [(x, y, 2) for x, y in penta]
    out["ngons.obj"] = (
        obj_text(pr_v, prism_faces(5), ["pentagonal prism: 2 pentagons + 5 quads"]),
        clean_closed(
            "Closed pentagonal prism: 2 pentagons + 5 quads",
            v=10,
            f=16,
            polygons=7,
            sides=30,
        ),
    )
    return out


def rich_obj_fixtures() -> Fixtures:
    """OBJ fixtures that exercise vt / vn / negative indices / groups."""
    out: Fixtures = {}

    # Cube with per-face UVs (24 vt: 4 per face in a 4x2 atlas) and per-face normals (6 vn).
    normals = [(0, 0, -1), (0, 0, 1), (0, -1, 0), (1, 0, 0), (0, 1, 0), (-1, 0, 0)]
    lines = [
        "# unit cube with UV seams: every face has its own 4 texture coordinates",
        "mtllib cube.mtl",
        "o textured_cube",
    ]
    lines += [f"v {num(p[0])} {num(p[1])} {num(p[2])}" for p in CUBE_V]
    corners_uv = [(0, 0), (1, 0), (1, 1), (0, 1)]
    for k in range(6):
        u0, v0 = (k % 4) * 0.25, (k // 4) * 0.5
        lines += [f"vt {num(u0 + du * 0.25)} {num(v0 + dv * 0.5)}" for du, dv in corners_uv]
    lines += [f"vn {x} {y} {z}" for x, y, z in normals]
    for k, quad in enumerate(CUBE_Q):
        if k == 0:
            lines += ["g caps", "usemtl cap_material", "s off"]
        if k == 2:
            lines += ["g sides", "usemtl side_material", "s 1"]
        corners = [f"{i + 1}/{4 * k + j + 1}/{k + 1}" for j, i in enumerate(quad)]
        lines.append("f " + " ".join(corners))
    out["textured_uv_seams.obj"] = (
        ("\n".join(lines) + "\n").encode("ascii"),
        clean_closed(
            "Closed unit cube with vt/vn, faces as v/t/n quads whose texture indices differ per "
            "corner (UV seams); mtllib/usemtl/o/g/s lines (cube.mtl intentionally absent)",
            v=8,
            f=12,
            polygons=6,
            sides=24,
        ),
    )

    # Octahedron with negative (relative) indices, interleaving vertex and face definitions so
    # that the same negative number means different vertices in different places.
    # V = 6, F = 8, E = 12, chi = 2.
    oct_v: list[Point] = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]

    def octant_face(sx: int, sy: int, sz: int) -> Triangle:
        ix, iy, iz = (0 if sx > 0 else 1), (2 if sy > 0 else 3), (4 if sz > 0 else 5)
        return (ix, iy, iz) if sx * sy * sz > 0 else (ix, iz, iy)

    lines = ["# octahedron using negative relative indices and v//n corners"]
    lines += [f"v {num(p[0])} {num(p[1])} {num(p[2])}" for p in oct_v[:5]]
    n_normals = 0
    n_verts = 5
    for sz in (1, -1):
        if sz < 0:
            lines.append(f"v {num(oct_v[5][0])} {num(oct_v[5][1])} {num(oct_v[5][2])}")
            n_verts = 6
        for sx in (1, -1):
            for sy in (1, -1):
                lines.append(f"vn {sx} {sy} {sz}")
                n_normals += 1
                tri = octant_face(sx, sy, sz)
                lines.append("f " + " ".join(f"{i - n_verts}//-1" for i in tri))
    out["negative_indices.obj"] = (
        ("\n".join(lines) + "\n").encode("ascii"),
        clean_closed(
            "Closed outward octahedron written with negative relative indices (v//n corners), "
            "vertex, normal and face lines interleaved",
            v=6,
            f=8,
        ),
    )
    return out


def torus_points(m: int, n: int, big_r: float, small_r: float) -> list[Point]:
    """Torus grid positions, vertex i * n + j at angles (2 pi i / m, 2 pi j / n)."""
    pts: list[Point] = []
    for i in range(m):
        theta = 2 * math.pi * i / m
        for j in range(n):
            phi = 2 * math.pi * j / n
            rho = big_r + small_r * math.cos(phi)
            pts.append(
                (
                    clean(rho * math.cos(theta)),
                    clean(rho * math.sin(theta)),
                    clean(small_r * math.sin(phi)),
                )
            )
    return pts


def grid_triangles(cols: int, rows: int, idx: Callable[[int, int], int]) -> list[Triangle]:
    """Two triangles per cell (i, j), i < cols, j < rows, of quad (i,j)(i+1,j)(i+1,j+1)(i,j+1)."""
    tris: list[Triangle] = []
    for i in range(cols):
        for j in range(rows):
            quad = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1))
            tris += fan(quad)
    return tris


def surface_fixtures() -> Fixtures:
    """Torus, double torus, Moebius strip and Klein bottle."""
    out: Fixtures = {}

    # Torus: m x n quad grid, periodic in both directions.  V = mn, F = 2mn, E = 3mn, chi = 0.
    # d/dtheta x d/dphi points outward, so the quad order (i,j)(i+1,j)(i+1,j+1)(i,j+1) is outward.
    m, n = 8, 6
    tor_v = torus_points(m, n, 2.0, 1.0)
    tor_t = grid_triangles(m, n, lambda i, j: (i % m) * n + j % n)
    out["torus.obj"] = (
        obj_text(tor_v, tor_t, [f"torus, {m} x {n} quads triangulated, R=2 r=1"]),
        clean_closed(
            f"Closed outward genus-1 torus, {m}x{n} quad grid triangulated",
            v=m * n,
            f=2 * m * n,
            genus=1,
        ),
    )

    # Double torus: the boundary of a 5 x 3 x 1 slab of unit voxels with the voxels (1,1) and
    # (3,1) removed (two square tunnels, not touching each other or the rim, so no pinches).
    # Counting unit squares: top + bottom = 2 * (15 - 2), outer sides = 2 * (5 + 3), tunnel walls
    # = 2 * 4, so 50 quads, F = 100.  Every lattice point of the 6 x 4 grid survives on both
    # levels: V = 2 * 6 * 4 = 48.  E = 150, chi = -2, genus 2.
    a, b, holes = 5, 3, {(1, 1), (3, 1)}
    voxels = {(x, y, 0) for x in range(a) for y in range(b) if (x, y) not in holes}
    quads_xyz: list[tuple[Point, ...]] = []
    for x, y, z in sorted(voxels):
        faces_here = {
            (-1, 0, 0): ((x, y, z), (x, y, z + 1), (x, y + 1, z + 1), (x, y + 1, z)),
            (1, 0, 0): ((x + 1, y, z), (x + 1, y + 1, z), (x + 1, y + 1, z + 1), (x + 1, y, z + 1)),
            (0, -1, 0): ((x, y, z), (x + 1, y, z), (x + 1, y, z + 1), (x, y, z + 1)),
            (0, 1, 0): ((x, y + 1, z), (x, y + 1, z + 1), (x + 1, y + 1, z + 1), (x + 1, y + 1, z)),
            (0, 0, -1): ((x, y, z), (x, y + 1, z), (x + 1, y + 1, z), (x + 1, y, z)),
            (0, 0, 1): ((x, y, z + 1), (x + 1, y, z + 1), (x + 1, y + 1, z + 1), (x, y + 1, z + 1)),
        }
        for (dx, dy, dz), quad in faces_here.items():
            if (x + dx, y + dy, z + dz) not in voxels:
                quads_xyz.append(quad)
    dt_v: list[Point] = sorted({p for quad in quads_xyz for p in quad})
    dt_index = {p: i for i, p in enumerate(dt_v)}
    dt_q = [tuple(dt_index[p] for p in quad) for quad in quads_xyz]
    n_quads = 2 * (a * b - len(holes)) + 2 * (a + b) + 4 * len(holes)
    out["double_torus.obj"] = (
        obj_text(dt_v, dt_q, ["boundary of a 5x3x1 voxel slab with two square tunnels"]),
        clean_closed(
            "Closed outward genus-2 surface: boundary of a 5x3x1 unit-voxel slab with two square "
            "tunnels (50 quads)",
            v=2 * (a + 1) * (b + 1),
            f=2 * n_quads,
            polygons=n_quads,
            sides=4 * n_quads,
            genus=2,
        ),
    )

    # Moebius strip: m quads, two rails.  Vertex 2i + s (s = 0, 1) sits at
    # c(t) + (2s - 1) * dir(t / 2) with t = 2 pi i / m; at t = 2 pi the direction is reversed,
    # so (m, s) is glued to (0, 1 - s).  V = 2m, F = 2m, chi = 0 (E = 4m); both rails form a
    # single boundary loop of 2m edges.  Non-orientable, hence never consistently wound.
    mm, big_r = 12, 3.0
    mob_v: list[Point] = []
    for i in range(mm):
        t = 2 * math.pi * i / mm
        for s in (0, 1):
            w = (2 * s - 1) * 1.0
            rad = big_r + w * math.cos(t / 2)
            mob_v.append(
                (clean(rad * math.cos(t)), clean(rad * math.sin(t)), clean(w * math.sin(t / 2)))
            )

    def mob_idx(i: int, s: int) -> int:
        return 2 * i + s if i < mm else 1 - s

    mob_t = grid_triangles(mm, 1, mob_idx)
    out["moebius.obj"] = (
        obj_text(mob_v, mob_t, [f"Moebius strip, {mm} quads triangulated"]),
        expect(
            f"Moebius strip of {mm} triangulated quads: non-orientable, one boundary loop",
            vertices=2 * mm,
            faces=2 * mm,
            edges=4 * mm,
            boundary_edges=2 * mm,
            non_manifold_edges=0,
            boundary_loops=1,
            euler_characteristic=0,
            components=1,
            genus=None,
            closed=False,
            orientable=False,
            winding_consistent=False,
            non_manifold_vertices=0,
            duplicate_faces=0,
            degenerate_faces=0,
            unreferenced_vertices=0,
            duplicate_vertices=0,
            volume_sign=None,
        ),
    )

    # Klein bottle: m x n grid, periodic in j, and (m, j) glued to (0, n - 1 - j).  Positions use
    # the figure-8 immersion at v_j = 2 pi (j + 1/2) / n, for which P(theta + 2 pi, v) =
    # P(theta, -v) and -v_j = v_(n-1-j); the half offset keeps v away from 0 and pi (where the
    # figure-8 crosses itself), so all mn positions are distinct.  V = mn, F = 2mn, E = 3mn,
    # chi = 0, every edge used exactly twice; non-orientable.
    km, kn, kr = 8, 6, 3.0
    kl_v: list[Point] = []
    for i in range(km):
        th = 2 * math.pi * i / km
        for j in range(kn):
            vv = 2 * math.pi * (j + 0.5) / kn
            rad = kr + math.cos(th / 2) * math.sin(vv) - math.sin(th / 2) * math.sin(2 * vv)
            zz = math.sin(th / 2) * math.sin(vv) + math.cos(th / 2) * math.sin(2 * vv)
            kl_v.append((clean(rad * math.cos(th)), clean(rad * math.sin(th)), clean(zz)))

    def kl_idx(i: int, j: int) -> int:
        if i == km:
            i, j = 0, kn - 1 - j
        return i * kn + j % kn

    kl_t = grid_triangles(km, kn, kl_idx)
    out["klein_bottle.obj"] = (
        obj_text(kl_v, kl_t, [f"Klein bottle (figure-8 immersion), {km} x {kn} grid"]),
        expect(
            f"Closed non-orientable Klein bottle: {km}x{kn} grid with a twisted identification, "
            "figure-8 immersion (self-intersecting in space), every edge used twice",
            vertices=km * kn,
            faces=2 * km * kn,
            edges=3 * km * kn,
            boundary_edges=0,
            non_manifold_edges=0,
            boundary_loops=0,
            euler_characteristic=0,
            components=1,
            genus=None,
            closed=True,
            orientable=False,
            winding_consistent=False,
            non_manifold_vertices=0,
            duplicate_faces=0,
            degenerate_faces=0,
            unreferenced_vertices=0,
            duplicate_vertices=0,
            volume_sign=None,
        ),
    )
    return out


def catalogue_fixtures() -> Fixtures:
    """Clean closed solids that trigger the informational checks (degree, needles, scale)."""
    out: Fixtures = {}
    n = 40  # a bipyramid over a 40-gon: two apexes of degree 40 (above MC302's default 32)
    ring = [(math.cos(2 * math.pi * k / n), math.sin(2 * math.pi * k / n), 0.0) for k in range(n)]
    ring = [(clean(10 * x), clean(10 * y), 0.0) for x, y, _ in ring]
    verts = [*ring, (0.0, 0.0, 5.0), (0.0, 0.0, -5.0)]
    top, bottom = n, n + 1
    faces = [(k, (k + 1) % n, top) for k in range(n)] + [((k + 1) % n, k, bottom) for k in range(n)]
    out["high_degree_bipyramid.obj"] = (
        obj_text(verts, faces),
        clean_closed("Bipyramid over a 40-gon: apexes of degree 40", v=n + 2, f=2 * n),
    )
    needle = [(0, 0, 0), (10, 0, 0), (0, 10, 0), (0.001, 0.001, 0.003)]
    out["needle_face.obj"] = (
        obj_text(needle, TET_T),
        clean_closed(
            "Tetrahedron whose apex sits 0.0033 from a base corner: two needle faces", v=4, f=4
        ),
    )
    outer = [(3 * x, 3 * y, 3 * z) for x, y, z in CUBE_V]
    inner = [(1 + x, 1 + y, 1 + z) for x, y, z in CUBE_V]
    cavity = [tuple(t + 8 for t in reversed(tri)) for tri in CUBE_T]  # wound inward
    out["hollow_cube.obj"] = (
        obj_text(outer + inner, [*CUBE_T, *cavity]),
        clean_closed(
            "A 3-unit cube with a 1-unit cubic cavity: outer shell outward, cavity inward "
            "(a correct hollow solid, volume 26)",
            v=16,
            f=24,
            components=2,
        ),
    )
    # Two 1-unit blocks embedded in a 5-unit block, all three wound outward: under the
    # nonzero rule (slicers) the blocks are more solid; the enclosed solid is the big block,
    # volume 125. Not a cavity and not inside out.
    body = [(5 * x, 5 * y, 5 * z) for x, y, z in CUBE_V]
    blocks = [
        [(1 + x, 1 + y, 1 + z) for x, y, z in CUBE_V],
        [(3 + x, 3 + y, 3 + z) for x, y, z in CUBE_V],
    ]
    shells = [*CUBE_T, *(tuple(t + 8 for t in tri) for tri in CUBE_T)]
    shells += [tuple(t + 16 for t in tri) for tri in CUBE_T]
    out["embedded_blocks.obj"] = (
        obj_text(body + blocks[0] + blocks[1], shells),
        clean_closed(
            "A 5-unit block with two 1-unit blocks inside it, all three wound outward "
            "(embedded solids: the nonzero rule fills the 5-unit block, volume 125)",
            v=24,
            f=36,
            components=3,
        ),
    )
    # A closed quad mesh with a valence-2 vertex: the unit cube whose top quad (4,5,6,7) is
    # replaced by two quads sharing both sides at a vertex v = 8 raised above the top's
    # centre: (4,5,6,v) and (6,7,4,v). Each quad starts at a corner of the shared diagonal,
    # so fans from corner 0 both make the triangle {4,6,v}: a fan invents a duplicate face and
    # a non-manifold diagonal. As polygons: V = 9, 7 quads, 28 sides, E = 14, chi = 2.
    v2_v = [*CUBE_V, (0.5, 0.5, 1.25)]
    v2_q = [q for q in CUBE_Q if q != (4, 5, 6, 7)] + [(4, 5, 6, 8), (6, 7, 4, 8)]
    out["valence2_quads.obj"] = (
        obj_text(v2_v, v2_q, ["cube with its top as two quads sharing a valence-2 vertex"]),
        clean_closed(
            "Closed quad mesh: a cube whose top is two quads meeting both sides at a valence-2 "
            "vertex; fans from their corner 0 would duplicate a triangle",
            v=9,
            f=14,
            polygons=7,
            sides=28,
        ),
    )
    # A keyhole polygon: the flat square [0,3]^2 with the square hole [1,2]^2, written as ONE
    # polygon that walks the outer ring, crosses a bridge to the hole, walks the hole the
    # other way and comes back over the bridge: outer 0-1-2-3, bridge 0-4, hole 4-7-6-5.
    # As written: V = 8, 10 sides of which the bridge twice, E = 9, chi = 8 - 9 + 1 = 0, two
    # boundary loops (outer and hole, 4 edges each), an open annulus of genus 0.
    key_v = [(0, 0, 0), (3, 0, 0), (3, 3, 0), (0, 3, 0), (1, 1, 0), (2, 1, 0), (2, 2, 0), (1, 2, 0)]
    out["keyhole_polygon.obj"] = (
        obj_text(key_v, [(0, 1, 2, 3, 0, 4, 7, 6, 5, 4)], ["a square with a hole, bridged"]),
        expect(
            "One keyhole polygon: a square with a square hole joined by a bridge edge walked "
            "twice; an annulus (chi 0, 2 boundary loops) with no defect",
            vertices=8,
            faces=8,
            polygons=1,
            edges=9,
            boundary_edges=8,
            non_manifold_edges=0,
            boundary_loops=2,
            euler_characteristic=0,
            components=1,
            genus=0,
            closed=False,
            orientable=True,
            winding_consistent=True,
            non_manifold_vertices=0,
            duplicate_faces=0,
            unreferenced_vertices=0,
            duplicate_vertices=0,
            volume_sign=None,
        ),
    )
    # A twisted ("bowtie") quad: the unit square's corners written in the order
    # (0,0), (1,1), (1,0), (0,1), so its outline crosses itself. One open polygon: V = 4,
    # E = 4 sides, all boundary, one loop, chi = 4 - 4 + 1 = 1.
    out["folded_quad.obj"] = (
        obj_text([(0, 0, 0), (1, 1, 0), (1, 0, 0), (0, 1, 0)], [(0, 1, 2, 3)], ["a bowtie quad"]),
        expect(
            "One quad whose outline crosses itself (a bowtie): it folds over itself in its plane",
            vertices=4,
            faces=2,
            polygons=1,
            edges=4,
            boundary_edges=4,
            non_manifold_edges=0,
            boundary_loops=1,
            euler_characteristic=1,
            components=1,
            genus=0,
            closed=False,
            non_manifold_vertices=0,
            duplicate_faces=0,
            unreferenced_vertices=0,
            duplicate_vertices=0,
            volume_sign=None,
        ),
    )
    tiny = [(0.02 * x, 0.02 * y, 0.02 * z) for x, y, z in CUBE_V]
    out["tiny_cube_in_metres.stl"] = (
        stl_binary("a 20 mm cube written in metres", tiny, CUBE_T),
        clean_closed(
            "Binary STL cube 0.02 across (millimetres read as metres)",
            v=CUBE_V_COUNT,
            f=CUBE_F_COUNT,
            file_vertices=3 * CUBE_F_COUNT,
        ),
    )
    return out


def crossing_fixtures() -> Fixtures:
    """Surfaces that meet themselves, one configuration each; the crossing pairs are counted by
    hand in the comments (MC504; the convention is in meshcheck/core/self_intersections.py)."""
    out: Fixtures = {}
    big = [(4 * x, 4 * y, 4 * z) for x, y, z in TET_V]  # x, y, z >= 0 and x + y + z <= 4
    # B: the same corner tetrahedron moved by (1, 1, 1): its corner (1, 1, 1) is inside A (sum 3);
    # only A's slanted face (x+y+z = 4) meets B, and it crosses B's three faces at that corner
    # (on z = 1 it is the segment x + y = 3, which enters B's face x, y >= 1): 3 pairs, 4 faces
    verts = big + translate(big, (1, 1, 1))
    faces = TET_T + [(a + 4, b + 4, c + 4) for a, b, c in TET_T]
    out["interpenetrating_tetrahedra.obj"] = (
        obj_text(verts, faces, ["tetrahedron B pushed into A by its corner"]),
        clean_closed(
            "Two closed tetrahedra, one's corner pushed into the other: 3 crossing face pairs",
            v=8,
            f=8,
            components=2,
            self_intersections=3,
            self_intersecting_faces=4,
        ),
    )
    # B's corner at (1, 1, 2), exactly on A's slanted face (1 + 1 + 2 = 4), B in z >= 2: they
    # touch at that one point; A's face against B's three faces there: 3 pairs, 4 faces
    verts = big + translate(big, (1, 1, 2))
    out["tetrahedra_touching_at_a_point.obj"] = (
        obj_text(verts, faces, ["tetrahedron B's corner lies on A's slanted face"]),
        clean_closed(
            "Two closed tetrahedra, one's corner exactly on the other's face: 3 touching pairs",
            v=8,
            f=8,
            components=2,
            self_intersections=3,
            self_intersecting_faces=4,
        ),
    )
    # a thin closed slab of six quads over [0, 2]^2 whose twisted top and bottom (non-planar
    # quads) cross on the fan's shorter diagonals (1 pair), not on the top's other diagonal:
    # a crossing that depends on the triangulation (MC505, not MC504)
    verts = [(0, 0, 0), (2, 0, 1), (2, 2, -0.5), (0, 2, 1)]
    verts += [(0, 0, 0.25), (2, 0, 1.25), (2, 2, 0.25), (0, 2, 1.75)]
    quads = [(4, 5, 6, 7), (0, 3, 2, 1), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
    out["twisted_slab.obj"] = (
        obj_text(verts, quads, ["a thin slab whose twisted top and bottom cross on its diagonals"]),
        clean_closed(
            "A thin closed slab of 6 quads, top and bottom twisted: they cross on the shorter "
            "diagonals (1 pair), not on the top's other diagonal",
            v=8,
            f=12,
            polygons=6,
            sides=24,
            self_intersections=1,
            self_intersecting_faces=2,
        ),
    )
    # squares [0,2]x[0,2] and [1,3]x[0,2] in z = 0, each cut along its rising diagonal; in the
    # strip 1 <= x <= 2 the lower triangles overlap each other and the other's upper one, the
    # upper ones overlap each other; only A-upper (y >= x) and B-lower (y <= x - 1) miss: 3 pairs
    verts = [(0, 0, 0), (2, 0, 0), (2, 2, 0), (0, 2, 0), (1, 0, 0), (3, 0, 0), (3, 2, 0), (1, 2, 0)]
    faces = [(0, 1, 2), (0, 2, 3), (4, 5, 6), (4, 6, 7)]
    out["coplanar_overlapping_squares.obj"] = (
        obj_text(verts, faces, ["two squares in one plane, overlapping in 1 <= x <= 2"]),
        expect(
            "Two open squares overlapping in their plane: 3 crossing face pairs",
            vertices=8,
            faces=4,
            boundary_edges=8,
            components=2,
            self_intersections=3,
            self_intersecting_faces=4,
        ),
    )
    # two triangles on the edge (0,0,0)-(1,0,0), both in z = 0 with their third vertices on the
    # same side (y > 0): the second folds flat onto the first: 1 pair
    verts = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0.5, 0.5, 0)]
    out["folded_triangle_pair.obj"] = (
        obj_text(verts, [(0, 1, 2), (1, 0, 3)], ["a triangle folded flat onto its neighbour"]),
        expect(
            "Two triangles on one edge folded flat onto each other: 1 crossing pair",
            vertices=4,
            faces=2,
            edges=5,
            components=1,
            self_intersections=1,
            self_intersecting_faces=2,
        ),
    )
    return out


def threemf_bytes(model: str) -> bytes:
    """A minimal, deterministic 3MF archive around one model part."""
    import io
    import zipfile

    types = (
        '<?xml version="1.0" encoding="UTF-8"?>\n<Types xmlns="http://schemas.openxmlformats.org/'
        'package/2006/content-types"><Default Extension="rels" ContentType="application/'
        'vnd.openxmlformats-package.relationships+xml"/><Default Extension="model" ContentType='
        '"application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/></Types>\n'
    )
    rels = (
        '<?xml version="1.0" encoding="UTF-8"?>\n<Relationships xmlns="http://schemas.'
        'openxmlformats.org/package/2006/relationships"><Relationship Target="/3D/3dmodel.model" '
        'Id="rel0" Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/>'
        "</Relationships>\n"
    )
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, text in (
            ("[Content_Types].xml", types),
            ("_rels/.rels", rels),
            ("3D/3dmodel.model", model),
        ):
            info = zipfile.ZipInfo(name, date_time=(2026, 12, 17, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            archive.writestr(info, text)
    return buffer.getvalue()


def threemf_mesh(verts: Sequence[Point], tris: Sequence[Triangle]) -> str:
    vertices = "".join(f'<vertex x="{num(x)}" y="{num(y)}" z="{num(z)}"/>' for x, y, z in verts)
    triangles = "".join(f'<triangle v1="{a}" v2="{b}" v3="{c}"/>' for a, b, c in tris)
    return f"<mesh><vertices>{vertices}</vertices><triangles>{triangles}</triangles></mesh>"


def glb_bytes(document: dict, binary: bytes) -> bytes:
    """A GLB: header, JSON chunk (space-padded), BIN chunk (zero-padded)."""
    import json as json_module

    text = json_module.dumps(document, separators=(",", ":"), sort_keys=True).encode()
    text += b" " * (-len(text) % 4)
    binary += b"\0" * (-len(binary) % 4)
    body = struct.pack("<II", len(text), 0x4E4F534A) + text
    body += struct.pack("<II", len(binary), 0x004E4942) + binary
    return b"glTF" + struct.pack("<II", 2, 12 + len(body)) + body


def container_fixtures() -> Fixtures:
    """3MF and glTF files: objects placed by transforms, mirrored, instanced, stripped."""
    out: Fixtures = {}
    ns = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"
    # three placements of a 10 mm cube: as is; mirrored in x (det < 0: read in reverse order,
    # so still outward) at x = 30; and through a components object moved to y = 30
    cube = [(10 * x, 10 * y, 10 * z) for x, y, z in CUBE_V]
    model = (
        f'<?xml version="1.0" encoding="UTF-8"?>\n<model unit="millimeter" xmlns="{ns}">'
        f'<resources><object id="1" type="model" name="Cube">{threemf_mesh(cube, CUBE_T)}'
        '</object><object id="2" type="model" name="Moved"><components>'
        '<component objectid="1" transform="1 0 0 0 1 0 0 0 1 0 30 0"/></components></object>'
        f'<object id="3" type="support" name="Support">{threemf_mesh(cube, CUBE_T[:2])}</object>'
        '</resources><build><item objectid="1"/>'
        '<item objectid="1" transform="-1 0 0 0 1 0 0 0 1 40 0 0"/><item objectid="2"/>'
        '<item objectid="3" transform="1 0 0 0 1 0 0 0 1 0 0 50"/></build></model>\n'
    )
    out["mirrored_parts.3mf"] = (
        threemf_bytes(model),
        clean_closed(
            "3MF: a 10 mm cube placed three times (once mirrored, once through a component); "
            "a support object left out",
            v=24,
            f=36,
            components=3,
        ),
    )
    # two 10 mm cubes, two objects placed face to face (a two-colour print): each is a clean
    # solid on its own; their contact is MC506 (info), never a weld or an MC504 error
    two = "".join(
        f'<object id="{i}" type="model" name="Part {i}">{threemf_mesh(cube, CUBE_T)}</object>'
        for i in (1, 2)
    )
    out["touching_parts.3mf"] = (
        threemf_bytes(
            f'<?xml version="1.0" encoding="UTF-8"?>\n<model unit="millimeter" xmlns="{ns}">'
            f'<resources>{two}</resources><build><item objectid="1"/>'
            '<item objectid="2" transform="1 0 0 0 1 0 0 0 1 10 0 0"/></build></model>\n'
        ),
        clean_closed(
            "3MF: two 10 mm cubes, two objects placed face to face (a two-colour print): MC506",
            v=16,
            f=24,
            components=2,
            self_intersections=64,
            self_intersecting_faces=20,
        ),
    )
    # a 20 mm (0.02 m) cube used by two nodes: one by a matrix (moved 0.05 m in x), one by
    # translation + rotation (90° about z, moved 0.05 m in y); float32 positions, uint16 indices
    positions = np.array([(0.02 * x, 0.02 * y, 0.02 * z) for x, y, z in CUBE_V], dtype="<f4")
    indices = np.array(CUBE_T, dtype="<u2").reshape(-1)
    binary = positions.tobytes() + indices.tobytes()
    half = math.sqrt(0.5)
    document = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0, 1]}],
        "nodes": [
            {"mesh": 0, "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0.05, 0, 0, 1]},
            {"mesh": 0, "translation": [0, 0.05, 0], "rotation": [0, 0, half, half]},
        ],
        "meshes": [{"name": "Cube", "primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3"},
            {"bufferView": 1, "componentType": 5123, "count": 36, "type": "SCALAR"},
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": positions.nbytes},
            {"buffer": 0, "byteOffset": positions.nbytes, "byteLength": indices.nbytes},
        ],
        "buffers": [{"byteLength": len(binary)}],
    }
    # the unit cube with radial vertex normals (corner minus centre: outward at every corner of
    # an outward face) and its first two triangles wound backwards: 2 faces whose three
    # normals all point against their winding; the rest agree
    flipped = [tuple(reversed(t)) for t in CUBE_T[:2]] + CUBE_T[2:]
    corners = np.array(CUBE_V, dtype="<f4")
    radial = (corners - 0.5).astype("<f4")
    tri_bytes = np.array(flipped, dtype="<u2").reshape(-1).tobytes()
    blob = corners.tobytes() + radial.tobytes() + tri_bytes
    views = [(0, 96), (96, 96), (192, len(tri_bytes))]
    gltf = {
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "scale": [0.01, 0.01, 0.01]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3"},
            {"bufferView": 1, "componentType": 5126, "count": 8, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5123, "count": 36, "type": "SCALAR"},
        ],
        "bufferViews": [{"buffer": 0, "byteOffset": o, "byteLength": n} for o, n in views],
        "buffers": [
            {
                "byteLength": len(blob),
                "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode(),
            }
        ],
    }
    out["flipped_normals.gltf"] = (
        (json.dumps(gltf, indent=1, sort_keys=True) + "\n").encode(),
        expect(
            "glTF cube, radial vertex normals, first two triangles wound backwards: MC408 on 2",
            vertices=8,
            faces=12,
            closed=True,
            winding_consistent=False,
            components=1,
        ),
    )
    out["assembly.glb"] = (
        glb_bytes(*assembly_gltf()),
        clean_closed(
            "GLB: a node hierarchy (a root moved 0.1 m holding three nodes); mesh Bracket of two "
            "primitives (a 0.02 m cube, a 0.01 m tetrahedron beside it); mesh Pin (a 0.005 m "
            "cube) used by two nodes",
            v=28,
            f=40,
            components=4,
        ),
    )
    out["instanced_cube.glb"] = (
        glb_bytes(document, binary),
        clean_closed(
            "GLB: one 0.02 m cube mesh used by two nodes (a matrix, and translation + rotation)",
            v=16,
            f=24,
            components=2,
        ),
    )
    return out


def assembly_gltf() -> tuple[dict, bytes]:
    """The glTF document and binary of `assembly.glb` (also the input of the Draco fixture)."""
    cube = np.array([(0.02 * x, 0.02 * y, 0.02 * z) for x, y, z in CUBE_V], dtype="<f4")
    tet = np.array([(0.04 + 0.01 * x, 0.01 * y, 0.01 * z) for x, y, z in TET_V], dtype="<f4")
    pin = np.array([(0.005 * x, 0.005 * y, 0.005 * z) for x, y, z in CUBE_V], dtype="<f4")
    cube_t = np.array(CUBE_T, dtype="<u2").reshape(-1)
    tet_t = np.array(TET_T, dtype="<u2").reshape(-1)
    pieces = [cube, cube_t, tet, tet_t, pin]
    views, binary = [], b""
    for piece in pieces:
        views.append({"buffer": 0, "byteOffset": len(binary), "byteLength": piece.nbytes})
        binary += piece.tobytes()
        binary += b"\0" * (-len(binary) % 4)

    def accessor(view: int, piece: np.ndarray) -> dict:
        if piece.ndim == 2:
            return {
                "bufferView": view,
                "componentType": 5126,
                "count": int(piece.shape[0]),
                "type": "VEC3",
                "min": piece.min(axis=0).tolist(),
                "max": piece.max(axis=0).tolist(),
            }
        return {"bufferView": view, "componentType": 5123, "count": piece.size, "type": "SCALAR"}

    document = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [
            {"name": "Assembly", "translation": [0.1, 0, 0], "children": [1, 2, 3]},
            {"name": "Bracket", "mesh": 0},
            {"name": "Pin A", "mesh": 1, "translation": [0, 0.05, 0]},
            {"name": "Pin B", "mesh": 1, "translation": [0.01, 0.05, 0]},
        ],
        "meshes": [
            {
                "name": "Bracket",
                "primitives": [
                    {"attributes": {"POSITION": 0}, "indices": 1},
                    {"attributes": {"POSITION": 2}, "indices": 3},
                ],
            },
            {"name": "Pin", "primitives": [{"attributes": {"POSITION": 4}, "indices": 1}]},
        ],
        "accessors": [accessor(k, piece) for k, piece in enumerate(pieces)],
        "bufferViews": views,
        "buffers": [{"byteLength": len(binary)}],
    }
    return document, binary


#: fixtures made by other programs from one of ours: committed as they wrote them, described
#: here (the command that made each is in PROVENANCE.md)
EXTERNAL: dict[str, Expected] = {
    "draco_assembly.glb": clean_closed(
        "assembly.glb compressed with KHR_draco_mesh_compression by gltf-pipeline 4 (Google's "
        "Draco encoder, 14-bit positions)",
        v=28,
        f=40,
        components=4,
    ),
}


def box_points(size: Point) -> list[Point]:
    """The unit cube's corners scaled to an axis-aligned box of `size` at the origin."""
    return [(size[0] * x, size[1] * y, size[2] * z) for x, y, z in CUBE_V]


# The T of the overhang test, a profile in the (x, z) plane extruded 10 mm along y: a stem
# 10 wide and 20 tall under a bar 30 wide and 10 tall, counter-clockwise in (x, z).
T_PROFILE: list[tuple[float, float]] = [
    (10, 0), (20, 0), (20, 20), (30, 20), (30, 30), (0, 30), (0, 20), (10, 20),
]  # fmt: skip
# the profile cut into triangles along its own vertices (stem, then a fan over the bar)
T_CAP: list[Triangle] = [(0, 1, 2), (0, 2, 7), (6, 7, 5), (7, 2, 5), (2, 4, 5), (2, 3, 4)]


def t_solid() -> tuple[list[Point], list[Triangle]]:
    """The T as a closed, outward mesh: V = 16, F = 2·6 caps + 8·2 sides = 28."""
    n = len(T_PROFILE)
    verts = [(x, 0.0, z) for x, z in T_PROFILE] + [(x, 10.0, z) for x, z in T_PROFILE]
    # counter-clockwise in (x, z) faces −y: the y = 0 cap as is, the y = 10 cap reversed
    tris = list(T_CAP) + [(c + n, b + n, a + n) for a, b, c in T_CAP]
    for k in range(n):
        j = (k + 1) % n
        tris += [(k, k + n, j + n), (k, j + n, j)]
    return verts, tris


def print_fixtures() -> Fixtures:
    """Parts for print readiness (MC601-MC605, `--printer fdm-0.4`); lengths in millimetres."""
    out: Fixtures = {}
    out["thin_plate.stl"] = (
        stl_binary("a 20 x 20 x 0.5 mm plate", box_points((20, 20, 0.5)), CUBE_T),
        clean_closed(
            "A 20 x 20 x 0.5 mm plate: every wall 0.5 mm, below fdm-0.4's 0.8 mm",
            v=CUBE_V_COUNT,
            f=CUBE_F_COUNT,
            file_vertices=3 * CUBE_F_COUNT,
        ),
    )
    verts, tris = t_solid()
    out["t_overhang.stl"] = (
        stl_binary("a T whose arms overhang 200 mm2", verts, tris),
        clean_closed(
            "A T (stem 10 x 10 x 20 mm under a 30 x 10 x 10 mm bar): the arms' undersides, "
            "2 x 100 mm2, face straight down",
            v=16,
            f=28,
            file_vertices=3 * 28,
        ),
    )
    out["long_bar.stl"] = (
        stl_binary("a 300 x 10 x 10 mm bar", box_points((300, 10, 10)), CUBE_T),
        clean_closed(
            "A 300 x 10 x 10 mm bar: longer than a 250 x 210 x 220 mm volume as it lies, "
            "fits diagonally",
            v=CUBE_V_COUNT,
            f=CUBE_F_COUNT,
            file_vertices=3 * CUBE_F_COUNT,
        ),
    )
    return out


def build_all() -> Fixtures:
    """Every fixture, keyed by file name."""
    out: Fixtures = {}
    for builder in (
        stl_fixtures,
        ply_off_fixtures,
        simple_obj_fixtures,
        rich_obj_fixtures,
        surface_fixtures,
        catalogue_fixtures,
        crossing_fixtures,
        container_fixtures,
        print_fixtures,
    ):
        part = builder()
        clash = set(part) & set(out)
        if clash:
            raise ValueError(f"duplicate fixture names: {sorted(clash)}")
        out.update(part)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Write every fixture and ``expected.json`` into the output folder."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder")
    args = parser.parse_args(argv)
    out_dir: Path = args.out
    out_dir.mkdir(parents=True, exist_ok=True)
    fixtures = build_all()
    expected: dict[str, Expected] = {}
    for name in sorted(fixtures):
        data, exp = fixtures[name]
        (out_dir / name).write_bytes(data)
        expected[name] = exp
    for name, exp in EXTERNAL.items():
        if not (out_dir / name).exists():
            if not (DEFAULT_OUT / name).exists():
                raise SystemExit(f"{name} is made by another program: see fixtures/PROVENANCE.md")
            (out_dir / name).write_bytes((DEFAULT_OUT / name).read_bytes())
        expected[name] = exp
    expected = dict(sorted(expected.items()))
    text = json.dumps(expected, indent=2, ensure_ascii=True) + "\n"
    (out_dir / "expected.json").write_bytes(text.encode("ascii"))
    print(f"wrote {len(fixtures)} fixtures and expected.json to {out_dir}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
