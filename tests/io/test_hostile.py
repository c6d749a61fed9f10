"""Hostile input: every malformed file gets its coded answer, in bounded time, without a crash.

The catalogue in `fixtures/hostile/` is written by `scripts/make_hostile.py`, which also records
the right answer for each file in `expected.json` (decided from the construction). These tests
hold meshcheck to those answers exactly — through `check_file` and through the CLI on the whole
folder — and check what a file must never make meshcheck do: open a file it names, block on a
FIFO or a device, follow a symlink loop forever, or put raw control characters on a terminal.
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

import meshcheck
from tests.conftest import FIXTURES, ROOT

HOSTILE = FIXTURES / "hostile"
EXPECTED: dict[str, dict] = json.loads((HOSTILE / "expected.json").read_text())
MESHCHECK = [sys.executable, "-m", "meshcheck"]
CLI_FLAGS = ["--no-cache", "--isolated", "--no-color"]
HANG = 300  # seconds: only to turn a hang into a failure, never a timing assertion

#: Right answers that need `geometry.measure` to treat overflowed or underflowed measures as
#: not finite (see the hostile-input note); until then MC204/MC501/MC503 fire spuriously.
#: obj_huge_open.obj is worse: cKDTree overflows in MC105 (MC090), so the CLI run excludes it.
NEEDS_GEOMETRY_FIX: set[str] = set()


def _make_hostile():
    spec = importlib.util.spec_from_file_location("make_hostile", ROOT / "scripts/make_hostile.py")
    module = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    sys.modules.setdefault("make_hostile", module)  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def assert_answer(name: str, report, expected: dict) -> None:
    """The report matches the expected record exactly: status, code, finding codes, words."""
    assert report.status == expected["status"], (name, report.error, report.findings)
    if expected["status"] == "error":
        assert report.error["code"] == expected["code"], (name, report.error)
        texts = [report.error["message"]]
    else:
        codes = sorted(f.code for f in report.findings)
        assert codes == expected["findings"], (name, [(f.code, f.message) for f in report.findings])
        texts = [f.message for f in report.findings]
        for key in ("area", "volume"):
            value = report.stats[key]
            assert value is None or math.isfinite(value), (name, key, value)
    for words in expected.get("message_contains", []):
        assert any(words in text for text in texts), (name, words, texts)
    for words in expected.get("notes_contain", []):
        assert any(words in note for note in report.source["notes"]), (name, words, report.source)


def _marks(name: str):
    if name in NEEDS_GEOMETRY_FIX:
        return [pytest.mark.xfail(strict=True, reason="needs the geometry.measure finite fix")]
    return []


@pytest.mark.parametrize(
    "name", [pytest.param(n, marks=_marks(n)) for n in sorted(EXPECTED)], ids=str
)
def test_hostile_file_gets_its_answer(name: str) -> None:
    report = meshcheck.check_file(str(HOSTILE / name))
    assert_answer(name, report, EXPECTED[name])


def test_every_hostile_file_has_an_expectation_and_the_script_reproduces_them(tmp_path) -> None:
    shipped = {p.name for p in HOSTILE.iterdir()} - {"expected.json"}
    assert shipped == set(EXPECTED)
    expected = _make_hostile().write_all(tmp_path)
    assert json.loads((tmp_path / "expected.json").read_text()) == EXPECTED == expected
    for name in shipped:
        assert (tmp_path / name).read_bytes() == (HOSTILE / name).read_bytes(), name
        assert (HOSTILE / name).stat().st_size < 4096, f"{name}: keep shipped cases small"


def test_big_cases_generated_at_test_time(tmp_path) -> None:
    expected = _make_hostile().write_big_cases(tmp_path)
    for name, record in expected.items():
        assert_answer(name, meshcheck.check_file(str(tmp_path / name)), record)


def test_cli_on_the_hostile_folder_gives_one_record_per_file() -> None:
    pending = sorted(NEEDS_GEOMETRY_FIX)  # until the geometry fix: an MC090 would make exit 3
    exclude = [arg for name in pending for arg in ("--exclude", name)]
    result = subprocess.run(
        [*MESHCHECK, "check", "--format", "json", *CLI_FLAGS, *exclude, str(HOSTILE)],
        capture_output=True,
        text=True,
        timeout=HANG,
        cwd=ROOT,
    )
    assert result.returncode == 1, result.stderr
    assert "Traceback" not in result.stderr
    report = json.loads(result.stdout)
    by_name = {Path(r["path"]).name: r for r in report["files"]}
    assert len(report["files"]) == len(by_name) == len(EXPECTED) - len(pending)
    assert set(by_name) == set(EXPECTED) - set(pending)
    for name, record in by_name.items():
        want = EXPECTED[name]
        assert record["status"] == want["status"], name
        if want["status"] == "error":
            assert record["error"]["code"] == want["code"], (name, record["error"])
        else:
            assert sorted(f["code"] for f in record["findings"]) == want["findings"], name
    assert report["summary"]["files"] == len(by_name)


def test_text_report_writes_no_control_characters(tmp_path) -> None:
    hostile_name = tmp_path / "evil\x1b[2J\x07name.obj"
    hostile_name.write_bytes((HOSTILE / "obj_escape_in_names.obj").read_bytes())
    paths = [str(hostile_name), str(HOSTILE / "obj_garbage.obj"), str(HOSTILE / "off_garbage.off")]
    result = subprocess.run(
        [*MESHCHECK, "check", *CLI_FLAGS, *paths], capture_output=True, timeout=HANG
    )
    assert result.returncode == 1, result.stderr
    for stream in (result.stdout, result.stderr):
        assert not set(stream) & (set(range(32)) - {9, 10}), stream


def test_referenced_files_are_never_opened() -> None:
    opened: list[str] = []
    watching = [False]

    def hook(event: str, args: tuple) -> None:
        if watching[0] and event == "open" and isinstance(args[0], str | bytes):
            opened.append(os.fsdecode(args[0]))

    sys.addaudithook(hook)  # audit hooks cannot be removed: it only records while watching
    names = ["obj_mtllib_dev_zero.obj", "obj_mtllib_etc_passwd.obj"]
    watching[0] = True
    try:
        reports = [meshcheck.check_file(str(HOSTILE / n)) for n in names]
    finally:
        watching[0] = False
    assert all(r.status == "ok" for r in reports)
    others = {p for p in opened if not p.endswith((".py", ".pyc", ".so"))}
    assert others <= {str(HOSTILE / n) for n in names}, others


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_fifo_named_on_the_command_line_is_a_usage_error(tmp_path) -> None:
    fifo = tmp_path / "pipe.stl"
    os.mkfifo(fifo)
    result = subprocess.run(
        [*MESHCHECK, "check", *CLI_FLAGS, str(fifo)], capture_output=True, text=True, timeout=HANG
    )
    assert result.returncode == 2, (result.stdout, result.stderr)
    assert "Traceback" not in result.stderr
    report = meshcheck.check_file(str(fifo))  # the library never blocks on it either
    assert (report.status, report.error["code"]) == ("error", "MC009")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_fifo_and_symlink_loops_inside_a_folder_are_skipped(tmp_path) -> None:
    folder = tmp_path / "batch"
    folder.mkdir()
    (folder / "tetra.obj").write_bytes((HOSTILE / "obj_crlf.obj").read_bytes())
    os.mkfifo(folder / "pipe.stl")
    os.symlink(folder, folder / "loop")  # a folder that contains itself
    os.symlink(folder / "b.stl", folder / "a.stl")  # a file link loop
    os.symlink(folder / "a.stl", folder / "b.stl")
    os.symlink("/dev/zero", folder / "zero.obj")
    for follow in ([], ["--follow-symlinks"]):
        result = subprocess.run(
            [*MESHCHECK, "check", "--format", "json", *CLI_FLAGS, *follow, str(folder)],
            capture_output=True,
            text=True,
            timeout=HANG,
        )
        assert result.returncode in (0, 1), result.stderr
        assert "Traceback" not in result.stderr
        names = [Path(r["path"]).name for r in json.loads(result.stdout)["files"]]
        assert names == ["tetra.obj"], (follow, names)


def test_devices_and_folders_are_refused_without_reading(tmp_path) -> None:
    (tmp_path / "folder.stl").mkdir()
    os.symlink("/dev/zero", tmp_path / "zero.stl")
    for name in ("folder.stl", "zero.stl", "missing.ply"):
        report = meshcheck.check_file(str(tmp_path / name))
        assert (report.status, report.error["code"]) == ("error", "MC009"), name


def test_size_and_face_limits_are_refused_up_front(tmp_path) -> None:
    sparse = tmp_path / "huge.stl"
    with open(sparse, "wb") as handle:
        handle.truncate((4 << 30) + 1)  # a sparse file just above the default limit
    report = meshcheck.check_file(str(sparse))
    assert (report.status, report.error["code"]) == ("error", "MC008")
    small = str(HOSTILE / "stl_wrong_count.stl")
    assert meshcheck.check_file(small, max_file_size=100).error["code"] == "MC008"
    assert meshcheck.check_file(small, max_faces=2).error["code"] == "MC008"


@pytest.mark.parametrize(
    "reader,name", [("stl", "stl_trailing_bytes.stl"), ("ply", "ply_crlf_binary.ply")]
)
def test_readers_refuse_declared_face_counts_above_the_limit(reader: str, name: str) -> None:
    from importlib import import_module

    from meshcheck.model import MeshReadError

    read = getattr(import_module(f"meshcheck.io.{reader}"), f"read_{reader}")
    with pytest.raises(MeshReadError) as caught:
        read((HOSTILE / name).read_bytes(), max_faces=3)
    assert caught.value.code == "MC008"


def test_hostile_examples_named_in_the_catalogue_show_their_code() -> None:
    import re

    from meshcheck.checks import ALL

    named = [
        (check.code, name)
        for check in ALL
        for name in re.findall(r"`fixtures/hostile/([\w.]+)`", check.doc)
    ]
    assert named
    for code, name in named:
        report = meshcheck.check_file(str(HOSTILE / name))
        codes = {report.error["code"]} if report.error else {f.code for f in report.findings}
        assert code in codes, (code, name, codes)
