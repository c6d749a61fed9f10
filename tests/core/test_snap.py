"""`meshcheck.core.snap`: new points closer than the snap distance are merged into their
neighbours (input vertices never move), collapsed faces are dropped, a triangle and its
reverse cancel, and exact coincidences are welded — the chain stays closed."""

from __future__ import annotations

import numpy as np
import pytest

from meshcheck.core.arrangement import unbalanced_edges
from meshcheck.core.snap import _uncancelled, merge_vertices, snap_new_points, weld_exact
from meshcheck.repair.solid import SNAP_GROWTH, SNAP_LIMIT, SNAP_ULPS, snap_distance

CORNERS = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
QUADS = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
BOX = np.array([t for a, b, c, d in QUADS for t in ((a, b, c), (a, c, d))], dtype=np.int64)


def volume(verts: np.ndarray, faces: np.ndarray) -> float:
    a, b, c = verts[faces[:, 0]], verts[faces[:, 1]], verts[faces[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6)


def box_with_a_split_face(offset: float) -> tuple[np.ndarray, np.ndarray]:
    """The unit box whose first triangle (0, 1, 3) is split into three by a new point at
    `offset` from corner 0 inside that face (x = 0 plane)."""
    point = CORNERS[0] + offset * (CORNERS[1] + CORNERS[3] - 2 * CORNERS[0]) / 2
    verts = np.concatenate([CORNERS, point[None]])
    a, b, c = BOX[0]
    faces = np.concatenate([[[a, b, 8], [b, c, 8], [c, a, 8]], BOX[1:]]).astype(np.int64)
    return verts, faces


def test_a_new_point_next_to_a_corner_is_merged_into_it() -> None:
    verts, faces = box_with_a_split_face(1e-9)
    assert unbalanced_edges(faces) == 0 and len(faces) == 14
    movable = np.arange(9) == 8
    out_v, out_f, kept_faces, kept_vertices, snapped = snap_new_points(verts, faces, movable, 1e-6)
    assert snapped == 1
    assert np.array_equal(out_v, CORNERS) and np.array_equal(kept_vertices, np.arange(8))
    # the two faces through the collapsed edge (rows 0 and 2) are gone; row 1 is the box's own
    assert np.array_equal(kept_faces, np.r_[1, 3:14])
    assert sorted(map(tuple, np.sort(out_f, axis=1))) == sorted(map(tuple, np.sort(BOX, axis=1)))
    assert unbalanced_edges(out_f) == 0
    assert volume(out_v, out_f) == 1.0


def test_a_point_farther_than_the_distance_stays() -> None:
    verts, faces = box_with_a_split_face(1e-3)
    out = snap_new_points(verts, faces, np.arange(9) == 8, 1e-6)
    assert out[4] == 0 and np.array_equal(out[1], faces) and np.array_equal(out[0], verts)


def test_input_vertices_never_move_even_when_close() -> None:
    verts = CORNERS.copy()
    verts[1] = verts[0] + [0, 0, 1e-9]  # two input vertices a hair apart (a flat box)
    out = snap_new_points(verts, BOX, np.zeros(8, dtype=bool), 1.0)
    assert out[4] == 0 and np.array_equal(out[1], BOX)


def test_a_chain_of_new_points_ends_on_the_input_vertex() -> None:
    # corner 0, then new point 9 a hair away, then new point 8 a hair beyond it
    verts = np.concatenate([CORNERS, [[0, 2e-9, 0], [0, 1e-9, 0]]])
    faces = np.concatenate([BOX, [[0, 9, 8]]]).astype(np.int64)
    movable = np.arange(10) >= 8
    out_v, out_f, kept_faces, kept_vertices, snapped = snap_new_points(verts, faces, movable, 1e-6)
    assert snapped == 2 and np.array_equal(kept_vertices, np.arange(8))
    assert np.array_equal(kept_faces, np.arange(12))  # the sliver collapsed to a point
    assert np.array_equal(out_v, CORNERS) and np.array_equal(out_f, BOX)


def test_an_input_neighbour_wins_over_a_nearer_new_one() -> None:
    verts = np.concatenate([CORNERS, [[0, 0, 3e-9], [0, 0, 1e-9]]])
    faces = np.concatenate([BOX, [[8, 9, 0], [8, 0, 9]]]).astype(np.int64)
    target_rows = snap_new_points(verts, faces, np.arange(10) >= 8, 1e-6)
    # point 9 is 2e-9 from point 8 and 1e-9 from corner 0: it goes to corner 0; so does 8
    assert target_rows[4] == 2 and np.array_equal(target_rows[3], np.arange(8))


def test_a_triangle_and_its_reverse_cancel_and_a_surplus_copy_stays() -> None:
    faces = np.array([[0, 1, 2], [0, 2, 1], [1, 2, 0], [3, 4, 5]], dtype=np.int64)
    # (0,1,2) and (1,2,0) are the same triangle wound the same way; (0,2,1) is its reverse:
    # it cancels one of them, and the first copy stays
    assert _uncancelled(faces).tolist() == [0, 3]
    assert _uncancelled(faces[[0, 1]]).tolist() == []


def test_merging_keeps_a_closed_chain_closed() -> None:
    verts, faces = box_with_a_split_face(0.3)
    target = np.arange(9)
    target[8] = 3  # move the new point onto corner 3, wherever it is
    out_v, out_f, kept, used = merge_vertices(verts, faces, target)
    assert unbalanced_edges(out_f) == 0 and len(out_f) == 12 and len(out_v) == 8
    # (0, 1, 8) -> (0, 1, 3) stays; (1, 3, 8) and (3, 0, 8) lose a corner
    assert np.array_equal(kept, np.r_[0, 3:14]) and np.array_equal(used, np.arange(8))


def test_exact_coincidences_are_welded_into_the_first_copy() -> None:
    verts = np.concatenate([CORNERS, CORNERS[[7]]])  # vertex 8 is a copy of vertex 7
    faces = BOX.copy()
    faces[faces == 7] = np.array([7, 8] * 10)[: int((faces == 7).sum())]
    assert unbalanced_edges(faces) > 0  # as indices the copy opens the box
    out_v, out_f, kept, used, welded = weld_exact(verts, faces)
    assert welded == 1 and np.array_equal(out_v, CORNERS) and np.array_equal(out_f, BOX)
    assert np.array_equal(kept, np.arange(12)) and np.array_equal(used, np.arange(8))
    same = weld_exact(CORNERS, BOX)
    assert same[4] == 0 and np.array_equal(same[1], BOX)


@pytest.mark.parametrize(
    ("float32", "round_index", "expected"),
    [
        (True, 0, SNAP_ULPS * 2.0**-23),
        (True, 2, SNAP_ULPS * SNAP_GROWTH**2 * 2.0**-23),
        (False, 0, SNAP_ULPS * 2.0**-52),
        (True, 40, SNAP_LIMIT * np.sqrt(3)),
    ],
)
def test_the_snap_distance_is_units_in_the_last_place_of_the_output(
    float32: bool, round_index: int, expected: float
) -> None:
    # the unit box: its largest coordinate is 1, whose float32 spacing is 2^-23
    assert snap_distance(CORNERS, float32, round_index) == pytest.approx(expected, rel=1e-15)
