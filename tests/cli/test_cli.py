"""The command line: exit codes, selection, formats, output safety, catalogue commands."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from click.testing import CliRunner

from meshcheck.cli import main
from meshcheck.io.registry import EXTENSIONS
from tests.conftest import FIXTURES, split_runner


def run(*args: str) -> tuple[int, str]:
    result = CliRunner().invoke(main, list(args))
    return result.exit_code, result.output


def test_clean_file_exits_0_and_says_so() -> None:
    code, out = run("check", str(FIXTURES / "tetrahedron.stl"))
    assert code == 0
    assert "closed oriented solid, genus 0, 1 component" in out


def test_defective_file_exits_1_with_codes() -> None:
    code, out = run("check", str(FIXTURES / "open_box.obj"))
    assert code == 1
    assert "MC101 boundary-edge" in out and "1 hole" in out


def test_exit_zero_reports_but_exits_0() -> None:
    code, out = run("check", "--exit-zero", str(FIXTURES / "open_box.obj"))
    assert code == 0 and "MC101" in out


def test_allow_open_makes_holes_info() -> None:
    code, out = run("check", "--allow-open", "--format", "json", str(FIXTURES / "open_box.obj"))
    assert code == 0
    finding = json.loads(out)["files"][0]["findings"][0]
    assert (finding["code"], finding["severity"]) == ("MC101", "info")


def test_fail_on_warning_and_info() -> None:
    path = str(FIXTURES / "degenerate_face.obj")  # only a warning (MC104)
    assert run("check", path)[0] == 0
    assert run("check", "--fail-on", "warning", path)[0] == 1
    assert run("check", "--fail-on", "info", str(FIXTURES / "two_shells.stl"))[0] == 1
    assert run("check", str(FIXTURES / "two_shells.stl"))[0] == 0


def test_select_and_ignore_by_prefix() -> None:
    path = str(FIXTURES / "fin.obj")
    _, out = run("check", "--format", "json", "--select", "MC1", "--ignore", "MC101", path)
    codes = [f["code"] for f in json.loads(out)["files"][0]["findings"]]
    assert codes == ["MC102"]
    code, out = run("check", "--select", "MC9999", path)
    assert code == 2 and "no check code matches" in out


def test_expect_genus_and_components() -> None:
    torus = str(FIXTURES / "torus.obj")
    assert run("check", "--expect-genus", "1", torus)[0] == 0
    code, out = run("check", "--expect-genus", "0", torus)
    assert code == 1 and "MC203" in out and "expected genus 0, found 1" in out
    shells = str(FIXTURES / "two_shells.stl")
    assert run("check", "--expect-components", "2", shells)[0] == 0
    code, out = run("check", "--expect-components", "1", shells)
    assert code == 1 and "MC405" in out


def test_weld_options_change_the_answer() -> None:
    crack = str(FIXTURES / "hairline_crack.stl")
    _, out = run("check", "--format", "json", crack)
    stats = json.loads(out)["files"][0]["stats"]
    assert (stats["boundary_edges"], stats["closed"]) == (4, False)
    code, out = run("check", "--format", "json", "--weld-tolerance", "1e-6", crack)
    doc = json.loads(out)
    assert code == 0 and doc["files"][0]["stats"]["closed"] is True
    assert doc["options"]["weld"] == {"mode": "tolerance", "tolerance": 1e-6}
    _, out = run("check", "--format", "json", "--no-weld", str(FIXTURES / "tetrahedron.stl"))
    stats = json.loads(out)["files"][0]["stats"]
    assert (stats["vertices"], stats["components"], stats["boundary_edges"]) == (12, 4, 12)


def test_missing_path_is_usage_error() -> None:
    assert run("check", "no/such/file.stl")[0] == 2


def test_unreadable_file_is_error_record_and_others_still_reported(tmp_path) -> None:
    bad = tmp_path / "bad.obj"
    bad.write_text("v 1 2 3\nf 1 2 9\n")
    code, out = run("check", "--format", "json", str(bad), str(FIXTURES / "tetrahedron.stl"))
    doc = json.loads(out)
    assert code == 1
    records = {os.path.basename(f["path"]): f for f in doc["files"]}
    assert records["bad.obj"]["status"] == "error"
    assert records["bad.obj"]["error"]["code"] == "MC003"
    assert "line 2" in records["bad.obj"]["error"]["message"]
    assert records["tetrahedron.stl"]["status"] == "ok"
    assert doc["summary"]["errors"] == 1


def test_folder_is_walked_sorted() -> None:
    _, out = run("check", "--format", "json", "--exit-zero", str(FIXTURES))
    paths = [f["path"] for f in json.loads(out)["files"]]
    top = {p.name for p in FIXTURES.iterdir() if p.suffix in set(EXTENSIONS)}
    assert paths == sorted(paths) and top <= {os.path.basename(p) for p in paths}


def test_output_file_is_written_atomically_and_never_over_input(tmp_path) -> None:
    target = tmp_path / "report.json"
    code, _ = run("check", "--format", "json", "-o", str(target), str(FIXTURES / "torus.obj"))
    assert code == 0 and json.loads(target.read_text())["files"][0]["stats"]["genus"] == 1
    assert [p.name for p in tmp_path.iterdir()] == ["report.json"]
    mesh = tmp_path / "m.obj"
    mesh.write_bytes((FIXTURES / "torus.obj").read_bytes())
    before = mesh.read_bytes()
    code, _ = run("check", "-o", str(mesh), str(mesh))
    assert code == 2 and mesh.read_bytes() == before


def test_json_is_deterministic() -> None:
    args = ("check", "--format", "json", "--exit-zero", str(FIXTURES))
    assert run(*args)[1] == run(*args)[1]


def test_rules_and_explain() -> None:
    code, out = run("rules")
    assert code == 0 and "MC101  boundary-edge" in out
    code, out = run("rules", "--format", "json")
    assert {r["code"] for r in json.loads(out)} >= {"MC101", "MC402"}
    code, out = run("explain", "MC401")
    assert code == 0 and "What it detects" in out and "moebius.obj" in out
    code, out = run("explain", "boundary-edge")
    assert code == 0 and out.startswith("MC101")
    code, out = run("explain", "MC10")
    assert code == 2 and "MC101" in out


def test_version() -> None:
    from meshcheck import __version__

    code, out = run("--version")
    assert code == 0 and __version__ in out


def test_no_color_env_and_color_flag(monkeypatch) -> None:
    path = str(FIXTURES / "open_box.obj")
    _, forced = run("check", "--color", path)
    assert "\x1b[" in forced
    monkeypatch.setenv("NO_COLOR", "1")
    _, plain = run("check", path)
    assert "\x1b[" not in plain


def test_quiet_lists_only_failing_files() -> None:
    _, out = run("check", "-q", str(FIXTURES / "torus.obj"), str(FIXTURES / "fin.obj"))
    assert "fin.obj" in out and "torus.obj" not in out


def test_python_dash_m_works() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "meshcheck", "check", str(FIXTURES / "tetrahedron.stl")],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0 and "closed oriented solid" in result.stdout


def test_control_characters_in_names_are_escaped(tmp_path) -> None:
    evil = tmp_path / "evil\x1b[31mname.stl"
    evil.write_bytes((FIXTURES / "tetrahedron.stl").read_bytes())
    _, out = run("check", str(evil))
    assert "\x1b" not in out and "\\x1b[31mname.stl" in out


@pytest.mark.parametrize("fmt", ["text", "json"])
def test_internal_error_gives_exit_3_and_a_record(monkeypatch, fmt) -> None:
    import meshcheck.core.topology

    def boom(*_a, **_k):
        raise RuntimeError("simulated bug")

    monkeypatch.setattr(meshcheck.core.topology, "build", boom)
    code, out = run("check", "--format", fmt, str(FIXTURES / "torus.obj"))
    assert code == 3 and "MC090" in out and "simulated bug" in out


def test_an_unwritable_output_is_a_clear_usage_error(tmp_path) -> None:
    missing = tmp_path / "no" / "such" / "report.json"
    code, out = run("check", "-o", str(missing), str(FIXTURES / "torus.obj"))
    assert code == 2 and "cannot write" in out and "Traceback" not in out
    (tmp_path / "adir").mkdir()
    code, out = run("check", "-o", str(tmp_path / "adir"), str(FIXTURES / "torus.obj"))
    assert code == 2
    assert [p.name for p in tmp_path.iterdir()] == ["adir"] and not list(
        (tmp_path / "adir").iterdir()
    )


def test_console_entry_point_turns_a_bug_into_exit_3(monkeypatch, capsys) -> None:
    import meshcheck.cli as cli

    def broken(**_kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(cli, "main", broken)
    with pytest.raises(SystemExit) as stop:
        cli.run()
    assert stop.value.code == 3 and "internal error: RuntimeError: boom" in capsys.readouterr().err


def test_an_empty_folder_warns(tmp_path) -> None:
    result = split_runner().invoke(main, ["check", str(tmp_path)])
    assert result.exit_code == 0 and "no mesh files" in result.stderr


def test_a_mesh_of_only_degenerate_faces_is_empty(tmp_path) -> None:
    mesh = tmp_path / "degenerate.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 1 2\nf 2 3 3\n")
    code, out = run("check", "--no-cache", str(mesh))
    assert code == 1 and "MC002" in out and "every face is degenerate" in out


def test_a_tolerance_weld_on_overflowing_coordinates_is_a_coded_record(tmp_path) -> None:
    mesh = tmp_path / "huge.obj"
    mesh.write_text("v 0 0 0\nv 1e300 0 0\nv 0 1e300 0\nv 0 0 1e300\nf 1 2 3\nf 1 3 4\n")
    code, out = run("check", "--no-cache", "--format", "json", "--weld-tolerance", "0.1", str(mesh))
    record = json.loads(out)["files"][0]
    assert code == 1 and record["error"]["code"] == "MC018"
