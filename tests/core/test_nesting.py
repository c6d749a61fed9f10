"""Shells combine by the nonzero winding rule: cavities inward, outer shells outward, embedded
solids outward — and the default `fix` never changes the solid a slicer fills."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import meshcheck
from meshcheck.cli.fix import fix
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


def test_a_cavity_wound_outward_is_more_solid_not_inside_out(tmp_path) -> None:
    found = codes(_hollow(tmp_path, False, True))
    assert "MC403" not in found
    assert found["MC407"].count == 1 and set(found["MC407"].sample) <= set(range(12, 24))


def test_an_inside_out_hollow_part_has_both_shells_reported(tmp_path) -> None:
    # outer inward and cavity outward: the whole part is inside out, both shells flip
    found = codes(_hollow(tmp_path, True, True))["MC403"]
    assert found.count == 2 and "1 shell wound inside out" in found.message
    assert "1 shell inside an inside-out shell" in found.message


def test_an_inside_out_outer_shell_around_an_inward_cavity_is_reported(tmp_path) -> None:
    # outer inward, inner inward: winding −1 between them (solid), −2 inside the inner one
    found = codes(_hollow(tmp_path, True, False))["MC403"]
    assert found.count == 2


def test_embedded_outward_blocks_are_not_inside_out() -> None:
    found = codes(FIXTURES / "embedded_blocks.obj")
    assert "MC403" not in found and found["MC407"].count == 2


def test_two_separate_shells_are_judged_by_sign(tmp_path) -> None:
    found = codes(FIXTURES / "two_shells.stl")
    assert "MC403" not in found


# -- the default fix never changes the solid -------------------------------------------------

CUBE_TRIANGLES = np.array(
    [
        [0, 3, 2], [0, 2, 1], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
        [2, 3, 7], [2, 7, 6], [1, 2, 6], [1, 6, 5], [0, 4, 7], [0, 7, 3],
    ]
)  # fmt: skip  # outward for the corner order below
CORNERS = np.array(
    [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]]
)


def box_mesh(boxes: list[tuple[np.ndarray, np.ndarray, int]]) -> tuple[np.ndarray, np.ndarray]:
    vertices, faces = [], []
    for k, (low, high, sign) in enumerate(boxes):
        vertices.append(low + CORNERS * (high - low))
        tris = CUBE_TRIANGLES if sign > 0 else CUBE_TRIANGLES[:, ::-1]
        faces.append(tris + 8 * k)
    return np.concatenate(vertices), np.concatenate(faces)


def filled_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Volume where the winding number of the boxes is not zero, exactly on a cell grid.

    Each run of 12 faces is one box; its sign is the sign of its signed volume."""
    boxes = []
    for k in range(0, faces.shape[0], 12):
        tris = vertices[faces[k : k + 12]]
        signed = np.einsum("ij,ij->i", tris[:, 0], np.cross(tris[:, 1], tris[:, 2])).sum() / 6
        points = tris.reshape(-1, 3)
        boxes.append((points.min(axis=0), points.max(axis=0), 1 if signed > 0 else -1))
    axes = [np.unique(np.concatenate([[b[0][a], b[1][a]] for b in boxes])) for a in range(3)]
    centres = np.meshgrid(*[(c[:-1] + c[1:]) / 2 for c in axes], indexing="ij")
    sizes = np.meshgrid(*[np.diff(c) for c in axes], indexing="ij")
    winding = np.zeros(centres[0].shape, dtype=np.int64)
    for low, high, sign in boxes:
        inside = np.ones(winding.shape, dtype=bool)
        for a in range(3):
            inside &= (centres[a] > low[a]) & (centres[a] < high[a])
        winding += sign * inside
    return float((sizes[0] * sizes[1] * sizes[2])[winding != 0].sum())


@st.composite
def shell_sets(draw) -> list[tuple[np.ndarray, np.ndarray, int]]:
    """2–5 boxes, some nested in earlier ones, some overlapping or apart, random windings;
    each box's offset keeps its faces off every other box's planes."""
    boxes: list[tuple[np.ndarray, np.ndarray, int]] = []
    for k in range(draw(st.integers(2, 5))):
        offset = 0.013 * (k + 1)
        parent = draw(st.integers(-1, len(boxes) - 1))
        if parent >= 0 and draw(st.booleans()):
            low, high, _ = boxes[parent]
            span = high - low
            a = np.array([draw(st.floats(0.1, 0.4)) for _ in range(3)])
            b = np.array([draw(st.floats(0.6, 0.9)) for _ in range(3)])
            box = (low + a * span + offset / 7, low + b * span - offset / 7)
        else:
            low = np.array([draw(st.integers(0, 8)) for _ in range(3)], dtype=float) + offset
            size = np.array([draw(st.integers(2, 8)) for _ in range(3)], dtype=float)
            box = (low, low + size)
        boxes.append((*box, draw(st.sampled_from([1, -1]))))
    return boxes


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(boxes=shell_sets())
def test_the_default_fix_never_changes_the_solid(tmp_path, boxes) -> None:
    vertices, faces = box_mesh(boxes)
    source = write_obj(tmp_path / "shells.obj", vertices, faces)
    out = tmp_path / "fixed.obj"
    result = CliRunner().invoke(
        fix,
        [
            str(source),
            "-o",
            str(out),
            "--force",
            "--no-verify",
            "--keep-partial",
            "--format",
            "json",
        ],
    )
    report = json.loads(result.output)
    assert report["error"] is None, report
    rows = [line.split() for line in out.read_text().splitlines()]
    fixed_v = np.array([[float(x) for x in r[1:4]] for r in rows if r and r[0] == "v"])
    fixed_f = np.array([[int(x) - 1 for x in r[1:4]] for r in rows if r and r[0] == "f"])
    assert fixed_f.shape == faces.shape
    assert filled_volume(fixed_v, fixed_f) == pytest.approx(
        filled_volume(vertices, faces), rel=1e-9
    )
    after = {f.code: f for f in meshcheck.check_file(str(out)).findings}
    outward = next(s for s in report["steps"] if s["name"] == "outward")
    if "MC403" in after:  # only shells that may cross others are left inside out
        assert "may cross another shell" in outward["message"] + after["MC403"].message


def test_exact_crossings_replace_the_edge_tests_and_the_fallback_is_bounded() -> None:
    """With the exact self-intersection answer the plan takes crossing shells from it (a shell
    pair crossing -> both frozen, never flipped); without it the edge tests stop at a total
    budget and then assume a crossing (frozen, the safe answer)."""
    import numpy as np

    from meshcheck.core import nesting

    cube = np.array([(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    tris = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])
    inner = tris[:, ::-1] + 8  # a smaller cube wound inward, inside: a cavity
    points = np.concatenate([cube * 3, cube + 1])
    # both wound inward: winding numbers -1 and -2, all filled; flipping both keeps that fill
    outer_inward = tris[:, ::-1]
    faces = np.concatenate([outer_inward, inner])
    component = np.repeat([0, 1], 12)
    volume = np.array([-27.0, -1.0])
    solid = np.array([True, True])
    clean = nesting.plan(points, faces, component, volume, solid, crossing=np.zeros((0, 2)))
    assert clean.flip.tolist() == [True, True] and not clean.frozen.any()
    crossed = nesting.plan(points, faces, component, volume, solid, crossing=np.array([[1, 0]]))
    assert crossed.flip.tolist() == [False, False] and crossed.frozen.tolist() == [True, True]
    budget = [0]
    assert nesting._cross(points[faces[:12]], points[faces[12:]], budget) is True
    assert nesting._cross(points[faces[:12]], points[faces[12:]], [10**9]) is False
