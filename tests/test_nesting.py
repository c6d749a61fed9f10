"""Shell nesting decides the right winding: cavities inward, outer shells outward."""

from __future__ import annotations

import numpy as np

import meshcheck
from tests.conftest import FIXTURES, write_obj


def _hollow(tmp_path, flip_outer: bool, flip_inner: bool):
    rows = [r.split() for r in (FIXTURES / "hollow_cube.obj").read_text().splitlines()]
    verts = np.array([[float(x) for x in r[1:4]] for r in rows if r and r[0] == "v"])
    faces = np.array([[int(x) - 1 for x in r[1:]] for r in rows if r and r[0] == "f"])
    outer, inner = faces[:12].copy(), faces[12:].copy()
    if flip_outer:
        outer = outer[:, ::-1]
    if flip_inner:
        inner = inner[:, ::-1]
    return write_obj(tmp_path / "h.obj", verts, np.concatenate([outer, inner]))


def codes(path) -> dict:
    return {f.code: f for f in meshcheck.check_file(str(path)).findings}


def test_a_correct_hollow_solid_passes(tmp_path) -> None:
    assert "MC403" not in codes(_hollow(tmp_path, False, False))


def test_a_cavity_wound_outward_is_reported(tmp_path) -> None:
    found = codes(_hollow(tmp_path, False, True))["MC403"]
    assert found.count == 1 and "cavity shell" in found.message


def test_an_inside_out_outer_shell_is_reported(tmp_path) -> None:
    found = codes(_hollow(tmp_path, True, False))["MC403"]
    assert found.count == 1 and "enclosing material face inward" in found.message
    assert set(found.sample) <= set(range(12)) and len(found.sample) == 10  # outer shell only


def test_two_separate_shells_are_judged_by_sign(tmp_path) -> None:
    found = codes(FIXTURES / "two_shells.stl")
    assert "MC403" not in found
