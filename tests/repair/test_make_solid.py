"""`meshcheck fix --make-solid` end to end: the written file is a clean solid (the proof's
re-check on the written bytes), the report says what happened in numbers, attributes follow
their faces, a 3MF object is repaired in place, and what bounds no volume is not written."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from meshcheck.cli import main
from meshcheck.options import CheckOptions
from meshcheck.runner import check_path

pytestmark = [pytest.mark.requires_repair, pytest.mark.requires_libigl]

CUBE_V = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
CUBE_Q = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]


def two_cubes_obj(path: Path, shift=(0.5, 0.5, 0.5)) -> Path:
    """Two unit cubes as quads, the second moved by `shift` (each its own `g` group)."""
    lines = []
    for offset in ((0, 0, 0), shift):
        lines += [f"v {x + offset[0]} {y + offset[1]} {z + offset[2]}" for x, y, z in CUBE_V]
    for k in range(2):
        lines.append(f"g cube{k}")
        lines += ["f " + " ".join(str(8 * k + i + 1) for i in q) for q in CUBE_Q]
    path.write_text("\n".join(lines) + "\n")
    return path


def run_fix(*args: str) -> tuple[int, dict]:
    result = CliRunner().invoke(main, ["fix", *args, "--format", "json"])
    assert result.exit_code in (0, 1), result.output
    return result.exit_code, json.loads(result.output)


def step(report: dict, name: str) -> dict:
    return next(s for s in report["steps"] if s["name"] == name)


def test_overlapping_cubes_become_one_clean_solid(tmp_path: Path) -> None:
    source = two_cubes_obj(tmp_path / "two.obj")
    out = tmp_path / "out.stl"
    code, report = run_fix(str(source), "-o", str(out), "--make-solid")
    assert code == 0 and report["written"]
    resolve = step(report, "resolve-self-intersections")
    assert resolve["status"] == "applied"
    assert resolve["changes"]["crossing_pairs_resolved"] == 18
    assert resolve["changes"]["shells_before"] == 2 and resolve["changes"]["shells_after"] == 1
    assert resolve["details"]["nonzero_volume_after"] == pytest.approx(1.875, abs=1e-12)
    assert "18 crossing pairs of triangles resolved: 2 shells merged into 1" in resolve["message"]
    codes = {row["code"]: row for row in report["proof"]["codes"]}
    assert report["proof"]["fixed"] == ["MC404", "MC504"]
    assert codes["MC504"]["before"] == 6 and codes["MC504"]["after"] == 0  # pairs of quads
    after = check_path(str(out), CheckOptions())
    assert [f.code for f in after.findings] == []
    assert after.stats["volume"] == pytest.approx(1.875, abs=1e-12)
    assert after.stats["components"] == 1 and after.stats["closed"]
    assert after.verdict == "closed oriented solid, genus 0, 1 component"


def test_an_open_self_crossing_file_is_closed_then_resolved(tmp_path: Path) -> None:
    """One face of the second cube is missing: the preset closes the hole first."""
    source = two_cubes_obj(tmp_path / "two.obj")
    text = source.read_text().splitlines()
    text.remove("f 9 12 11 10")  # the second cube's bottom
    source.write_text("\n".join(text) + "\n")
    out = tmp_path / "out.obj"
    code, report = run_fix(str(source), "-o", str(out), "--make-solid")
    assert code == 0, report["verdict"]
    assert step(report, "close-holes")["status"] == "applied"
    after = check_path(str(out), CheckOptions())
    assert [f.code for f in after.findings] == []
    assert after.stats["volume"] == pytest.approx(1.875, abs=1e-12)


def test_without_the_preset_the_verdict_names_it(tmp_path: Path) -> None:
    source = two_cubes_obj(tmp_path / "two.obj")
    code, report = run_fix(str(source), "-o", str(tmp_path / "out.obj"))
    assert code == 1 and not report["written"]
    assert "`meshcheck fix --make-solid`" in report["verdict"]


def test_a_surface_that_bounds_no_volume_is_not_written(tmp_path: Path) -> None:
    source = tmp_path / "square.obj"
    source.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
    out = tmp_path / "out.obj"
    code, report = run_fix(str(source), "-o", str(out), "--make-solid")
    assert code == 1 and not report["written"] and not out.exists()
    resolve = step(report, "resolve-self-intersections")
    assert resolve["status"] == "refused"
    assert "fills nothing" in resolve["message"]


def test_an_open_surface_is_refused_by_the_resolve_step_alone(tmp_path: Path) -> None:
    source = two_cubes_obj(tmp_path / "two.obj")
    text = source.read_text().splitlines()
    text.remove("f 9 12 11 10")
    source.write_text("\n".join(text) + "\n")
    code, report = run_fix(
        str(source), "-o", str(tmp_path / "o.obj"), "--resolve-self-intersections"
    )
    assert code == 1
    resolve = step(report, "resolve-self-intersections")
    assert resolve["status"] == "refused" and resolve["changes"] == {"open_edges": 4}
    assert "an open surface bounds no volume" in resolve["message"]


def test_face_attributes_follow_their_faces(tmp_path: Path) -> None:
    """OBJ groups: every face written under `g cube0` lies on the first cube's surface and
    every face under `g cube1` on the second's, the pieces of cut faces included."""
    source = two_cubes_obj(tmp_path / "two.obj")
    out = tmp_path / "out.obj"
    code, report = run_fix(str(source), "-o", str(out), "--make-solid")
    assert code == 0, report["verdict"]
    vertices, group, centres = [], None, {"cube0": [], "cube1": []}
    for line in out.read_text().splitlines():
        word, *rest = line.split() or [""]
        if word == "v":
            vertices.append([float(x) for x in rest])
        elif word == "g":
            group = rest[0]
        elif word == "f":
            corners = np.array([vertices[int(i.split("/")[0]) - 1] for i in rest])
            centres[group].append(corners.mean(axis=0))
    first, second = np.array(centres["cube0"]), np.array(centres["cube1"])
    assert len(first) and len(second)
    # on cube 0's surface: inside [0, 1]^3 with a coordinate at 0 or 1
    assert ((first >= 0) & (first <= 1)).all()
    assert (np.isclose(first, 0) | np.isclose(first, 1)).any(axis=1).all()
    assert ((second >= 0.5) & (second <= 1.5)).all()
    assert (np.isclose(second, 0.5) | np.isclose(second, 1.5)).any(axis=1).all()


def test_a_3mf_object_that_crosses_itself_is_repaired_in_place(tmp_path: Path) -> None:
    source = two_cubes_obj(tmp_path / "two.obj")
    container = tmp_path / "two.3mf"
    result = CliRunner().invoke(
        main, ["fix", str(source), "-o", str(container), "--no-verify", "--keep-partial"]
    )
    assert container.exists(), result.output
    out = tmp_path / "out.3mf"
    code, report = run_fix(str(container), "-o", str(out), "--make-solid")
    assert code == 0 and report["written"]
    after = check_path(str(out), CheckOptions())
    assert [f.code for f in after.findings] == []
    assert after.stats["volume"] == pytest.approx(1.875, abs=1e-12)


def test_kept_faces_on_an_edge_the_remesher_splits_are_cut_too(tmp_path: Path) -> None:
    # admesh's conveyor test model: collinear (zero-area) faces that the crossing test does not
    # pair share edges with crossing faces, and the remesher splits those edges at their middle
    # vertex; the region it cuts must grow by them, or the arrangement is open (it was MC090)
    from tests.conftest import CORPUS, corpus_available

    source = CORPUS / "admesh" / "conveyor" / "nearby-bad.stl"
    if not corpus_available() or not source.is_file():
        pytest.skip("needs ../shared/corpus (admesh/conveyor/nearby-bad.stl)")
    out = tmp_path / "out.stl"
    code, report = run_fix(str(source), "-o", str(out), "--make-solid")
    assert code == 0 and report["written"]
    assert step(report, "resolve-self-intersections")["changes"]["crossing_pairs_left"] == 0
    after = check_path(str(out), CheckOptions())
    assert after.stats["self_intersections"] == 0
    assert after.stats["boundary_edges"] == 0 and after.stats["non_manifold_edges"] == 0


def test_cubes_edge_to_edge_are_written_as_two_manifold_shells(tmp_path: Path) -> None:
    # the nonzero-rule solid is two cubes meeting along an edge: four faces on that edge
    # (MC102) until the pieces are separated
    # (the step alone: --make-solid would have split the edge before, with pymeshlab)
    source = two_cubes_obj(tmp_path / "edge.obj", shift=(1, 1, 0))
    out = tmp_path / "out.stl"
    code, report = run_fix(str(source), "-o", str(out), "--resolve-self-intersections")
    assert code == 0 and report["written"]
    resolve = step(report, "resolve-self-intersections")
    assert resolve["changes"]["touching_vertices_separated"] == 2
    after = check_path(str(out), CheckOptions())
    assert after.stats["non_manifold_edges"] == 0 and after.stats["components"] == 2
    assert after.stats["self_intersections"] == 0
    assert not [f for f in after.findings if f.severity.name == "ERROR"]


def test_an_arrangement_that_does_not_conform_falls_back_to_libigls_self_union(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # a remesher whose pieces do not close up (one face lost) cannot be classified; libigl's
    # exact self-union answers instead, and the step says so
    from meshcheck.repair import solid

    def broken_remesher(options):
        def remesh(vertices, faces):
            return vertices, faces[1:], np.arange(1, len(faces))

        return remesh

    monkeypatch.setattr(solid, "_remesher", broken_remesher)
    source = two_cubes_obj(tmp_path / "two.obj")
    out = tmp_path / "out.stl"
    code, report = run_fix(str(source), "-o", str(out), "--make-solid")
    assert code == 0 and report["written"]
    resolve = step(report, "resolve-self-intersections")
    assert "libigl's exact self-union (CGAL) classified the pieces" in resolve["message"]
    assert resolve["details"]["nonzero_volume_after"] == pytest.approx(1.875, rel=1e-6)
    after = check_path(str(out), CheckOptions())
    assert after.stats["self_intersections"] == 0 and after.stats["boundary_edges"] == 0


def test_an_open_sheet_is_not_closed_into_an_invented_solid(tmp_path: Path) -> None:
    # libigl's tutorial "2triangles": a bent quad; closing its one hole makes a tetrahedron
    # that the sheet only half wraps — not the solid it describes, so nothing is written
    source = tmp_path / "bent.off"
    source.write_text("OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 1\n2 1 0\n3 0 1 2\n3 1 3 2\n")
    out = tmp_path / "out.stl"
    code, report = run_fix(str(source), "-o", str(out), "--make-solid")
    assert code == 1 and not report["written"] and not out.exists()
    assert "is not the one it describes" in report["verdict"]
    assert "the hole patches would change the shape" in report["verdict"]


def test_a_box_missing_a_face_is_closed_into_its_solid(tmp_path: Path) -> None:
    source = tmp_path / "open_box.obj"
    lines = [f"v {x} {y} {z}" for x, y, z in CUBE_V]
    lines += ["f " + " ".join(str(i + 1) for i in q) for q in CUBE_Q[1:]]  # no bottom
    source.write_text("\n".join(lines) + "\n")
    out = tmp_path / "out.stl"
    code, report = run_fix(str(source), "-o", str(out), "--make-solid")
    assert code == 0 and report["written"]
    after = check_path(str(out), CheckOptions())
    assert after.stats["volume"] == pytest.approx(1, abs=1e-6)
    assert after.stats["boundary_edges"] == 0


REAL = Path(__file__).resolve().parents[2] / "fixtures" / "real"


@pytest.mark.parametrize("name", ["angle_block.STL", "idler_riser.STL"])
def test_real_cad_models_are_made_solid_through_float32_rounding(tmp_path: Path, name: str) -> None:
    """Two real CAD exports (trimesh's test models, in their own face order): open, crossing
    themselves along edges. Their exact arrangement has slivers far below float32's spacing;
    rounded as they are, they fold and cross again, so the cut points are snapped first."""
    out = tmp_path / "out.stl"
    code, report = run_fix(str(REAL / name), "-o", str(out), "--make-solid")
    resolve = step(report, "resolve-self-intersections")
    assert code == 0 and report["written"], resolve["message"]
    assert resolve["changes"]["crossing_pairs_resolved"] > 0
    assert resolve["changes"]["crossing_pairs_left"] == 0
    assert resolve["changes"]["points_snapped"] > 0
    assert "MC504" in report["proof"]["fixed"]
    after = check_path(str(out), CheckOptions())
    assert [f for f in after.findings if f.severity == "error"] == []
    assert after.stats["closed"] and after.stats["self_intersections"] == 0
    # snapping moves only cut points, by at most SNAP_LIMIT of the diagonal: the solid is kept
    before = resolve["details"]["nonzero_volume_before"]
    assert after.stats["volume"] == pytest.approx(before, rel=1e-3)
