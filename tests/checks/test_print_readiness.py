"""Print readiness end to end (issue 27): off by default (its stats null), on with a printer
profile or explicit values, from the command line or a config `[printer]` table; exact
answers on the constructions of the issue, in millimetres whatever the file's unit."""

from __future__ import annotations

import base64
import json
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import meshcheck
from meshcheck.cli import main
from meshcheck.core.printability import THICKNESS_REACH
from meshcheck.core.stats import PRINT_STATS
from meshcheck.printers import PROFILES, profile_for
from tests.conftest import FIXTURES

CUBE = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
QUADS = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
BOX = np.array([t for a, b, c, d in QUADS for t in ((a, b, c), (a, c, d))], dtype=np.int64)


def write_obj(path: Path, verts: np.ndarray, faces: np.ndarray) -> Path:
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in verts.tolist()]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces.tolist()]
    path.write_text("\n".join(lines) + "\n")
    return path


def box(size, at=(0, 0, 0)) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(at, float) + CUBE * np.asarray(size, float), BOX


def codes(report) -> dict[str, str]:
    return {f.code: f.severity.label for f in report.findings}


def test_off_by_default_its_stats_are_null() -> None:
    report = meshcheck.check_file(str(FIXTURES / "thin_plate.stl"))
    assert [report.stats[k] for k in PRINT_STATS] == [None] * 4
    assert not {"MC601", "MC602", "MC603", "MC605"} & set(codes(report))


def test_a_half_millimetre_plate_is_thin_for_fdm_and_fine_for_resin() -> None:
    fdm = meshcheck.check_file(str(FIXTURES / "thin_plate.stl"), printer="fdm-0.4")
    assert fdm.stats["min_wall_thickness"] == pytest.approx(0.5, rel=0.02)
    assert fdm.stats["thin_wall_area"] == pytest.approx(840.0)  # every face: 2·400 + 4·10
    assert codes(fdm)["MC601"] == "warning"  # 0.5 mm is above fdm-0.4's unprintable 0.4 mm
    resin = meshcheck.check_file(str(FIXTURES / "thin_plate.stl"), printer="resin")
    assert resin.stats["thin_wall_area"] == 0.0 and "MC601" not in codes(resin)


def test_a_wall_below_the_unprintable_one_is_an_error(tmp_path: Path) -> None:
    path = write_obj(tmp_path / "foil.obj", *box((20, 20, 0.3)))
    report = meshcheck.check_file(str(path), printer="fdm-0.4")
    assert codes(report)["MC601"] == "error"
    assert "cannot print at all" in next(f.message for f in report.findings if f.code == "MC601")
    # the user's severity for the code still wins over the check's own grading
    softened = meshcheck.check_file(str(path), printer="fdm-0.4", severity={"MC601": "info"})
    assert codes(softened)["MC601"] == "info"


@pytest.mark.parametrize("thickness", [0.5, 2.0])
def test_plates_read_their_thickness_within_two_percent(tmp_path: Path, thickness: float) -> None:
    path = write_obj(tmp_path / "plate.obj", *box((30, 20, thickness)))
    report = meshcheck.check_file(str(path), min_wall=1.0)
    assert report.stats["min_wall_thickness"] == pytest.approx(thickness, rel=0.02)
    assert ("MC601" in codes(report)) == (thickness < 1.0)
    # only the wall was asked for: no overhang, build volume or cavity judged
    assert report.stats["overhang_area"] is None and report.stats["build_volume_fit"] is None


@pytest.mark.parametrize(("wall", "thin"), [(0.4, True), (2.0, False)])
def test_hollow_cubes_are_thin_or_not_and_always_trap_resin(
    tmp_path: Path, wall: float, thin: bool
) -> None:
    outer, faces = box((20, 20, 20))
    inner, _ = box((20 - 2 * wall,) * 3, at=(wall,) * 3)
    verts = np.concatenate([outer, inner])
    path = write_obj(tmp_path / "hollow.obj", verts, np.concatenate([faces, faces[:, ::-1] + 8]))
    report = meshcheck.check_file(str(path), printer="resin", min_wall=1.0)
    assert report.stats["min_wall_thickness"] == pytest.approx(wall, rel=0.02)
    assert ("MC601" in codes(report)) == thin
    assert codes(report)["MC605"] == "warning"
    void = (20 - 2 * wall) ** 3
    message = next(f.message for f in report.findings if f.code == "MC605")
    assert f"({void:.4g} mm³)" in message


def test_the_t_overhangs_200_square_millimetres() -> None:
    report = meshcheck.check_file(str(FIXTURES / "t_overhang.stl"), printer="fdm-0.4")
    assert report.stats["overhang_area"] == 200.0
    assert "(200 mm²)" in next(f.message for f in report.findings if f.code == "MC602")


def chamfered_t(tmp_path: Path) -> Path:
    """The T of `t_overhang.stl` with 45° chamfers under its arms (10 mm deep, 10 mm down):
    the arms' undersides now slope at exactly 45°."""
    profile = [(10, 0), (20, 0), (20, 10), (30, 20), (30, 30), (0, 30), (0, 20), (10, 10)]
    cap = [(0, 1, 2), (0, 2, 7), (6, 7, 5), (7, 2, 5), (2, 4, 5), (2, 3, 4)]
    n = len(profile)
    verts = np.array([(x, 0.0, z) for x, z in profile] + [(x, 10.0, z) for x, z in profile])
    tris = cap + [(c + n, b + n, a + n) for a, b, c in cap]
    for k in range(n):
        j = (k + 1) % n
        tris += [(k, k + n, j + n), (k, j + n, j)]
    return write_obj(tmp_path / "chamfered_t.obj", verts, np.array(tris))


@pytest.mark.parametrize(("limit", "area"), [(45.0, 0.0), (30.0, 200 * math.sqrt(2))])
def test_a_chamfer_at_45_degrees_overhangs_only_under_a_stricter_limit(
    tmp_path: Path, limit: float, area: float
) -> None:
    report = meshcheck.check_file(str(chamfered_t(tmp_path)), max_overhang=limit)
    assert report.stats["overhang_area"] == pytest.approx(area, abs=1e-6)  # (stats: 6 places)
    assert ("MC602" in codes(report)) == (area > 0)


def test_a_lifted_cube_rests_on_the_bed_at_its_lowest_z(tmp_path: Path) -> None:
    path = write_obj(tmp_path / "lifted.obj", *box((10, 10, 10), at=(0, 0, 5)))
    report = meshcheck.check_file(str(path), printer="fdm-0.4")
    assert report.stats["overhang_area"] == 0.0 and "MC602" not in codes(report)


@pytest.mark.parametrize(
    ("size", "fits", "words"),
    [
        ((300, 10, 10), False, "it fits when rotated"),
        ((200, 10, 10), True, ""),
        ((10, 230, 10), False, "it fits when rotated"),
        ((300, 300, 300), False, "no orientation fits: it is longer than the volume's diagonal"),
    ],
)
def test_bars_against_a_250_by_210_by_220_volume(
    tmp_path: Path, size: tuple, fits: bool, words: str
) -> None:
    path = write_obj(tmp_path / "bar.obj", *box(size))
    report = meshcheck.check_file(str(path), build_volume=(250, 210, 220))
    assert report.stats["build_volume_fit"] is fits
    assert ("MC603" in codes(report)) == (not fits)
    if words:
        message = next(f.message for f in report.findings if f.code == "MC603")
        assert words in message and "250 × 210 × 220 mm" in message


def test_a_gltf_in_metres_is_judged_in_millimetres(tmp_path: Path) -> None:
    """A 20 × 20 × 0.5 mm plate written in metres (glTF's unit): 0.5 mm thin for fdm-0.4."""
    verts, faces = box((0.02, 0.02, 0.0005))
    corners = np.ascontiguousarray(verts[faces.reshape(-1)], dtype="<f4")
    document = {
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "accessors": [
            {
                "bufferView": 0,
                "componentType": 5126,
                "count": len(corners),
                "type": "VEC3",
                "min": corners.min(axis=0).tolist(),
                "max": corners.max(axis=0).tolist(),
            }
        ],
        "bufferViews": [{"buffer": 0, "byteLength": corners.nbytes}],
        "buffers": [
            {
                "byteLength": corners.nbytes,
                "uri": "data:application/octet-stream;base64,"
                + base64.b64encode(corners.tobytes()).decode(),
            }
        ],
    }
    path = tmp_path / "plate.gltf"
    path.write_text(json.dumps(document))
    report = meshcheck.check_file(str(path), printer="fdm-0.4")
    assert report.status == "ok", report.error
    assert report.stats["min_wall_thickness"] == pytest.approx(0.5, rel=0.02)
    assert codes(report)["MC601"] == "warning"


def test_an_open_or_crossing_part_gets_no_thickness_but_still_a_build_volume(
    tmp_path: Path,
) -> None:
    verts, faces = box((300, 10, 10))
    path = write_obj(tmp_path / "open.obj", verts, faces[1:])  # one triangle missing
    report = meshcheck.check_file(str(path), printer="fdm-0.4")
    assert "MC101" in codes(report)
    assert report.stats["min_wall_thickness"] is None and report.stats["overhang_area"] is None
    assert report.stats["build_volume_fit"] is False and "MC603" in codes(report)


def test_the_command_line_and_a_config_printer_table(tmp_path: Path) -> None:
    part = write_obj(tmp_path / "plate.obj", *box((20, 20, 1.0)))
    runner = CliRunner()
    plain = runner.invoke(main, ["check", "--format", "json", "--printer", "fdm-0.4", str(part)])
    record = json.loads(plain.output)["files"][0]
    assert record["stats"]["min_wall_thickness"] == pytest.approx(1.0, rel=0.02)
    assert json.loads(plain.output)["options"]["printer"]["name"] == "fdm-0.4"
    assert "MC601" not in {f["code"] for f in record["findings"]}
    # a user profile: fdm-0.6 as the base with its own minimum wall; the flag still wins
    (tmp_path / "meshcheck.toml").write_text(
        '[printer]\nbase = "fdm-0.6"\nmin-wall = 1.5\nbuild-volume = "180x180x180"\n'
    )
    from_config = runner.invoke(main, ["check", "--format", "json", str(part)])
    report = json.loads(from_config.output)
    printer = report["options"]["printer"]
    assert (printer["name"], printer["min_wall"], printer["build_volume"]) == (
        "fdm-0.6",
        1.5,
        [180.0, 180.0, 180.0],
    )
    assert "MC601" in {f["code"] for f in report["files"][0]["findings"]}
    flagged = runner.invoke(main, ["check", "--format", "json", "--min-wall", "0.9", str(part)])
    assert json.loads(flagged.output)["options"]["printer"]["min_wall"] == 0.9
    bad = runner.invoke(main, ["check", "--printer", "fdm-9", str(part)])
    assert bad.exit_code == 2 and "fdm-0.4" in bad.output
    (tmp_path / "meshcheck.toml").write_text('[printer]\nbase = "fdm-0.4"\nnozzle = 0.4\n')
    refused = runner.invoke(main, ["check", str(part)])
    assert refused.exit_code == 2 and "nozzle" in refused.output


def test_meshcheck_printers_lists_every_profile_with_its_values() -> None:
    result = CliRunner().invoke(main, ["printers"])
    assert result.exit_code == 0, result.output
    for profile in PROFILES.values():
        assert profile.name in result.output and profile.summary in result.output
    assert "250 × 210 × 220" in result.output and "0.8 mm" in result.output


def test_explicit_values_replace_a_profiles_own() -> None:
    assert profile_for(None) is None
    custom = profile_for(None, min_wall=1.0)
    assert custom is not None and (custom.name, custom.max_overhang) == ("custom", None)
    mine = profile_for("sls", max_overhang=60.0)
    assert mine is not None and (mine.min_wall, mine.max_overhang) == (0.7, 60.0)


def test_a_3mf_plate_is_judged_whole_for_the_build_volume(tmp_path: Path) -> None:
    """Two 10 mm cubes 290 mm apart: each fits a 250 × 210 × 220 mm volume, the plate (300 mm
    across) does not — MC603 is the build's, once, for the file; each object still gets its
    own thickness and overhang judgement in its build placement."""
    from tests.io.test_objects_decide import cubes_3mf

    path = cubes_3mf(tmp_path / "plate.3mf", [(0, 0, 0), (290, 0, 0)])
    report = meshcheck.check_file(path, printer="fdm-0.4")
    found = [(f.code, f.object) for f in report.findings if f.code.startswith("MC6")]
    assert found == [("MC603", None)]
    assert report.stats["build_volume_fit"] is False
    assert [o["stats"]["build_volume_fit"] for o in report.objects] == [True, True]
    # a 10 mm wall is measured up to 4 × fdm-0.4's 0.8 mm minimum, and reads that bound
    reach = THICKNESS_REACH * PROFILES["fdm-0.4"].min_wall  # type: ignore[operator]
    assert [o["stats"]["min_wall_thickness"] for o in report.objects] == [reach, reach]
    apart = cubes_3mf(tmp_path / "near.3mf", [(0, 0, 0), (200, 0, 0)])
    assert "MC603" not in codes(meshcheck.check_file(apart, printer="fdm-0.4"))
