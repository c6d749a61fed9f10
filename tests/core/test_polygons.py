"""Polygon meshes are judged by their sides, never by the diagonals a triangulation adds.

Random closed polygon meshes — a torus of quads, some merged into hexagons, some split into
triangles, some replaced by two quads sharing both sides at a valence-2 vertex, every polygon
started at a random corner — must report no finding at all, with the exact counts their
construction gives: χ = 0, genus 1, E = Σ|f| / 2. Triangle meshes are unaffected.
"""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import meshcheck
from tests.conftest import FIXTURES


def write_polygons(path, vertices, polygons) -> None:
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in np.asarray(vertices, dtype=float).tolist()]
    lines += ["f " + " ".join(str(i + 1) for i in p) for p in polygons]
    path.write_text("\n".join(lines) + "\n")


@st.composite
def polygon_tori(draw):
    m, n = draw(st.integers(6, 12)), draw(st.integers(5, 9))
    u, v = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    theta, phi = 2 * np.pi * u / m, 2 * np.pi * v / n
    ring = 3 + np.cos(phi)
    points = np.stack([ring * np.cos(theta), ring * np.sin(theta), np.sin(phi)], -1)
    points = list(points.reshape(-1, 3))

    def at(i: int, j: int) -> int:
        return (i % m) * n + (j % n)

    polygons: list[list[int]] = []
    taken = np.zeros((m, n), dtype=bool)
    for i in range(m):
        for j in range(n):
            if taken[i, j]:
                continue
            quad = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]
            choice = draw(st.sampled_from(["quad", "hexagon", "triangles", "valence2"]))
            if choice == "hexagon" and j + 1 < n and not taken[i, j + 1]:
                taken[i, j + 1] = True
                polygons.append([*quad[:3], at(i + 1, j + 2), at(i, j + 2), at(i, j + 1)])
            elif choice == "triangles":
                polygons += [[quad[0], quad[1], quad[2]], [quad[0], quad[2], quad[3]]]
            elif choice == "valence2":
                centre = np.mean([points[k] for k in quad], axis=0)
                points.append(centre * 1.02)  # a little off the quad's surface
                mid = len(points) - 1
                polygons += [[quad[0], quad[1], quad[2], mid], [quad[2], quad[3], quad[0], mid]]
            else:
                polygons.append(quad)
            taken[i, j] = True
    turned = []
    for polygon in polygons:  # every polygon starts at a random corner: fans differ
        k = draw(st.integers(0, len(polygon) - 1))
        turned.append(polygon[k:] + polygon[:k])
    return np.array(points), turned


@settings(
    max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(mesh=polygon_tori())
def test_random_closed_polygon_meshes_have_no_topology_finding(tmp_path, mesh) -> None:
    points, polygons = mesh
    path = tmp_path / "tori.obj"
    write_polygons(path, points, polygons)
    report = meshcheck.check_file(str(path))
    # MC505 may be right: a hexagon spanning two cells of a thin torus is far from planar,
    # and how it is triangulated can decide whether a neighbour crosses it (found by
    # hypothesis); every other finding, topology and real crossings (MC504) included, is not
    assert [(f.code, f.message) for f in report.findings if f.code != "MC505"] == []
    stats = report.stats
    sides = sum(len(p) for p in polygons)
    expected = {
        "closed": True,
        "euler_characteristic": 0,
        "genus": 1,
        "components": 1,
        "polygons": len(polygons),
        "faces": sum(len(p) - 2 for p in polygons),
        "edges": sides // 2,
        "vertices": len(points),
        "boundary_edges": 0,
        "non_manifold_edges": 0,
        "non_manifold_vertices": 0,
        "duplicate_faces": 0,
        "winding_consistent": True,
    }
    assert {k: stats[k] for k in expected} == expected


def test_a_valence_two_vertex_between_two_quads_is_no_defect() -> None:
    report = meshcheck.check_file(str(FIXTURES / "valence2_quads.obj"))
    assert report.findings == () and report.verdict == "closed oriented solid, genus 0, 1 component"
    assert (report.stats["edges"], report.stats["polygons"], report.stats["degree_min"]) == (
        14,
        7,
        2,
    )


def test_a_keyhole_polygon_is_an_annulus() -> None:
    report = meshcheck.check_file(str(FIXTURES / "keyhole_polygon.obj"))
    assert {f.code for f in report.findings} == {"MC101", "MC201"}
    stats = report.stats
    assert (stats["boundary_loops"], stats["euler_characteristic"], stats["degree_max"]) == (
        2,
        0,
        3,
    )
    assert stats["area"] == 8.0  # 3 × 3 less the 1 × 1 hole: ear-clipped, not fanned (12)


def test_triangle_files_count_as_before() -> None:
    stats = meshcheck.check_file(str(FIXTURES / "torus.obj")).stats
    assert (stats["faces"], stats["polygons"], stats["edges"]) == (96, 96, 144)


def test_a_twisted_quad_is_a_folded_polygon() -> None:
    report = meshcheck.check_file(str(FIXTURES / "folded_quad.obj"))
    folded = next(f for f in report.findings if f.code == "MC106")
    assert (folded.count, folded.sample) == (1, (0,))
    for name in ("keyhole_polygon.obj", "valence2_quads.obj", "ngons.obj", "crlf_quads.obj"):
        assert "MC106" not in {f.code for f in meshcheck.check_file(str(FIXTURES / name)).findings}


def _valence2_variant(tmp_path, reverse) -> str:
    rows = (FIXTURES / "valence2_quads.obj").read_text().splitlines()
    out, k = [], 0
    for row in rows:
        if row.startswith("f "):
            corners = row.split()[1:]
            out.append("f " + " ".join(corners[::-1] if reverse(k) else corners))
            k += 1
        else:
            out.append(row)
    path = tmp_path / "variant.obj"
    path.write_text("\n".join(out) + "\n")
    return str(path)


def _fix(source: str, out: str) -> dict:
    import json

    from click.testing import CliRunner

    from meshcheck.cli.fix import fix

    result = CliRunner().invoke(fix, [source, "-o", out, "--no-verify", "--format", "json"])
    return json.loads(result.output)


def test_fix_turns_an_inside_out_polygon_mesh_and_keeps_its_polygons(tmp_path) -> None:
    source = _valence2_variant(tmp_path, lambda k: True)
    assert "MC403" in {f.code for f in meshcheck.check_file(source).findings}
    report = _fix(source, str(tmp_path / "out.obj"))
    steps = {s["name"]: s["status"] for s in report["steps"]}
    assert report["proof"]["fixed"] == ["MC403"] and steps["outward"] == "applied"
    written = meshcheck.check_file(str(tmp_path / "out.obj"))
    assert written.findings == () and written.stats["polygons"] == 7


def test_fix_orients_one_reversed_quad_as_one_polygon(tmp_path) -> None:
    source = _valence2_variant(tmp_path, lambda k: k == 6)
    found = {f.code: f for f in meshcheck.check_file(source).findings}
    assert found["MC402"].count == 1 and found["MC402"].sample == (6,)
    report = _fix(source, str(tmp_path / "out.obj"))
    steps = {s["name"]: s["status"] for s in report["steps"]}
    assert report["proof"]["fixed"] == ["MC402"]
    assert (steps["orient"], steps["outward"]) == ("applied", "no change")
    assert meshcheck.check_file(str(tmp_path / "out.obj")).findings == ()


def test_geometry_triangulates_inside_a_concave_polygon(tmp_path) -> None:
    # the square [0,4]^2 with a notch to (2,1) cut into its top side: area 16 − 6 = 10; a fan
    # from (0,0) would count 14 (one of its triangles lies outside the polygon)
    path = tmp_path / "notch.obj"
    path.write_text("v 0 0 0\nv 4 0 0\nv 4 4 0\nv 2 1 0\nv 0 4 0\nf 1 2 3 4 5\n")
    stats = meshcheck.check_file(str(path)).stats
    assert stats["area"] == 10.0 and stats["polygons"] == 1 and stats["faces"] == 3


def test_a_concave_quad_is_split_from_its_reflex_corner(tmp_path) -> None:
    # an arrowhead (0,0) (2,1) (4,0) (2,3): the diagonal 0–2 runs outside it; area 4
    path = tmp_path / "dart.obj"
    path.write_text("v 0 0 0\nv 2 1 0\nv 4 0 0\nv 2 3 0\nf 1 2 3 4\n")
    assert meshcheck.check_file(str(path)).stats["area"] == 4.0


def test_fix_leaves_a_valid_valence_two_quad_mesh_whole(tmp_path) -> None:
    # the fans' repeated triangle used to be removed as a "duplicate", cutting two holes
    report = _fix(str(FIXTURES / "valence2_quads.obj"), str(tmp_path / "out.obj"))
    steps = {s["name"]: s["status"] for s in report["steps"]}
    assert steps["remove-duplicate-faces"] == "no change" and report["written"]
    written = meshcheck.check_file(str(tmp_path / "out.obj"))
    assert written.findings == () and written.stats["boundary_edges"] == 0
    assert written.stats["polygons"] == 7


def test_fix_writes_a_keyhole_polygon_back_whole(tmp_path) -> None:
    import json

    from click.testing import CliRunner

    from meshcheck.cli.fix import fix

    out = tmp_path / "out.obj"
    source = str(FIXTURES / "keyhole_polygon.obj")
    result = CliRunner().invoke(
        fix, [source, "-o", str(out), "--allow-open", "--no-verify", "--format", "json"]
    )
    report = json.loads(result.output)
    steps = {s["name"]: s["status"] for s in report["steps"]}
    assert report["written"] and steps["remove-degenerate-faces"] == "no change"
    stats = meshcheck.check_file(str(out)).stats
    assert (stats["polygons"], stats["edges"], stats["area"]) == (1, 9, 8.0)
