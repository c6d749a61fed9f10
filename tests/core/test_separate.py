"""`meshcheck.core.separate`: pieces of a solid that touch along an edge or at a vertex become
separate manifold shells, split as the solid says and nudged apart, nothing else changed."""

from __future__ import annotations

import numpy as np

from meshcheck.core.self_intersections import self_intersecting_pairs
from meshcheck.core.separate import SEPARATION, separate_touching
from meshcheck.core.topology import build

CORNERS = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
QUADS = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]


def box(lo, hi) -> tuple[np.ndarray, np.ndarray]:
    """An axis-aligned box, wound outward, as 12 triangles."""
    verts = np.asarray(lo, float) + CORNERS * (np.asarray(hi, float) - np.asarray(lo, float))
    faces = [t for a, b, c, d in QUADS for t in ((a, b, c), (a, c, d))]
    return verts, np.array(faces, dtype=np.int64)


def welded(*parts) -> tuple[np.ndarray, np.ndarray]:
    verts = np.concatenate([v for v, _ in parts])
    offsets = np.cumsum([0] + [len(v) for v, _ in parts[:-1]])
    faces = np.concatenate([f + o for (_, f), o in zip(parts, offsets, strict=True)])
    unique, inverse = np.unique(verts, axis=0, return_inverse=True)
    return unique, inverse.reshape(-1)[faces]


def volume(verts, faces) -> float:
    a, b, c = verts[faces[:, 0]], verts[faces[:, 1]], verts[faces[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6)


def shells(verts, faces) -> int:
    return int(build(faces, len(verts)).n_components)


def test_two_cubes_edge_to_edge_become_two_manifold_shells() -> None:
    verts, faces = welded(box((0, 0, 0), (1, 1, 1)), box((1, 1, 0), (2, 2, 1)))
    assert (len(verts), shells(verts, faces)) == (14, 1)
    out_v, out_f, source, split = separate_touching(verts, faces)
    assert (len(out_v), split, shells(out_v, out_f)) == (16, 2, 2)
    topo = build(out_f, len(out_v))
    assert not topo.comp_nonmanifold_edges.any() and not topo.pinch_vertices.any()
    alone = np.bincount(source)[source] == 1  # vertices that were not split do not move
    assert np.array_equal(out_v[alone], verts[source[alone]])
    assert len(self_intersecting_pairs(out_v, out_f)) == 0
    # each copy moved SEPARATION of the way into its own faces: a sliver of volume is lost
    assert 2 - 2e-3 < volume(out_v, out_f) < 2


def test_two_cubes_corner_to_corner_split_at_the_corner_only() -> None:
    verts, faces = welded(box((0, 0, 0), (1, 1, 1)), box((1, 1, 1), (2, 2, 2)))
    out_v, out_f, source, split = separate_touching(verts, faces)
    assert (len(verts), len(out_v), split, shells(out_v, out_f)) == (15, 16, 1, 2)
    moved = np.flatnonzero(np.bincount(source)[source] > 1)
    assert sorted(map(tuple, out_v[moved].round(12))) != [(1.0, 1.0, 1.0)] * 2
    assert np.allclose(out_v[moved], 1, atol=SEPARATION)


def test_a_manifold_solid_is_returned_as_it_is() -> None:
    verts, faces = box((0, 0, 0), (1, 1, 1))
    out_v, out_f, source, split = separate_touching(verts, faces)
    assert split == 0 and np.array_equal(out_v, verts)
    assert np.array_equal(out_f, faces) and np.array_equal(source, np.arange(8))


def test_a_flat_shell_is_dropped_and_a_thin_one_kept() -> None:
    from meshcheck.core.separate import drop_flat_shells

    cube = box((0, 0, 0), (1, 1, 1))
    plate = box((3, 0, 0), (4, 1, 1e-3))  # thin, 1,000:1, a real part
    sheet = box((6, 0, 0), (7, 1, 1e-14))  # two sheets a hair apart
    verts = np.concatenate([cube[0], plate[0], sheet[0]])
    faces = np.concatenate([cube[1], plate[1] + 8, sheet[1] + 16])
    out_v, out_f, kept_faces, kept_vertices, dropped = drop_flat_shells(verts, faces)
    assert dropped == 1
    assert np.array_equal(kept_faces, np.arange(24)) and np.array_equal(
        kept_vertices, np.arange(16)
    )
    assert np.array_equal(out_f, faces[:24]) and np.array_equal(out_v, verts[:16])
    assert abs(volume(out_v, out_f) - (1 + 1e-3)) < 1e-12


def test_close_by_cones_balances_every_open_edge() -> None:
    from meshcheck.core.arrangement import unbalanced_edges
    from meshcheck.repair.solid import close_by_cones

    verts, faces = box((0, 0, 0), (1, 1, 1))
    open_box = faces[2:]  # the x = 0 square (two triangles) removed: one hole of 4 edges
    loose = np.array([[8, 9, 10]])  # a loose triangle: a hole of its own
    verts = np.concatenate([verts, [[3, 0, 0], [4, 0, 0], [3, 1, 0]]])
    out_v, out_f, (holes, edges) = close_by_cones(verts, np.concatenate([open_box, loose]))
    assert (holes, edges) == (2, 7)
    assert unbalanced_edges(out_f) == 0
    assert len(out_v) == len(verts) + 2 and len(out_f) == 10 + 1 + 7
    # the apexes are the holes' centroids: the square's centre (in its plane) and the triangle's
    assert np.allclose(out_v[-2:], [[0, 0.5, 0.5], [10 / 3, 1 / 3, 0]])
    assert abs(volume(out_v, out_f) - 1) < 1e-12  # the box; both cones are flat


def test_the_radial_order_about_an_edge_is_exact() -> None:
    from meshcheck.core.separate import _radial_order

    u, v = np.array([0.0, 0, 0]), np.array([0.0, 0, 1])
    # about +z, counter-clockwise from the first tip: +x, then +y, -x, -y
    tips = np.array([[1.0, 0, 0.5], [-1, 0, 0.2], [0, -1, 0.9], [0, 1, 0.1]])
    assert _radial_order(u, v, tips).tolist() == [0, 3, 1, 2]
    # a sliver's tip a hair off the line still has its exact place: just past +x
    sliver = np.array([[1.0, 0, 0.5], [0, 1, 0.5], [1e-300, 1e-310, 0.5]])
    assert _radial_order(u, v, sliver).tolist() == [0, 2, 1]
    # two tips in one half-plane, or a tip on the line: no order
    assert _radial_order(u, v, np.array([[1.0, 0, 0], [2, 0, 1]])) is None
    assert _radial_order(u, v, np.array([[1.0, 0, 0], [0, 0, 3]])) is None


def test_planar_shells_are_dropped_and_a_crossing_shell_is_kept() -> None:
    """A loose triangle closed by a cone from its centroid is a closed shell in one plane: it
    bounds nothing and is dropped before the remesher sees it; a box beside it is kept, and
    so is a shell whose signed volumes cancel but which is not planar."""
    from meshcheck.core.separate import drop_planar_shells

    tri = np.array([[0.0, 0, 0], [3.0, 0.3, 0], [0.4, 2.9, 0]])
    apex = tri.mean(axis=0)  # rounded: not exactly in the plane, far within PLANAR_RATIO
    cone_v = np.concatenate([tri, apex[None]])
    cone_f = np.array([[0, 1, 2], [1, 0, 3], [2, 1, 3], [0, 2, 3]], dtype=np.int64)
    bv, bf = box((5, 5, 5), (6, 6, 6))
    verts = np.concatenate([cone_v, bv])
    faces = np.concatenate([cone_f, bf + 4])
    out_v, out_f, kept_faces, kept_vertices, dropped = drop_planar_shells(verts, faces)
    assert dropped == 1 and np.array_equal(kept_faces, np.arange(4, 16))
    assert np.array_equal(kept_vertices, np.arange(4, 12)) and volume(out_v, out_f) == 1.0
    # an outward box and an inward one: their signed volumes cancel, yet neither shell is
    # planar, so nothing is dropped (a volume test alone would drop both)
    iv, inward = box((0.5, 0, 0), (1.5, 1, 1))
    both_v = np.concatenate([bv, iv])
    both_f = np.concatenate([bf, inward[:, ::-1] + 8])
    assert abs(volume(both_v, both_f)) < 1e-12
    assert drop_planar_shells(both_v, both_f)[4] == 0
