"""Issue 27's constructions, with the numbers the geometry gives: plates and hollow cubes of
known wall, T shapes with known overhang areas, a lifted cube, bars against a build volume."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bench.printability import cube_sphere, hollow_sphere
from meshcheck.core import printability as pr

VOLUME = (250.0, 210.0, 220.0)

# the 12 triangles of a box as CAD exporters write them: each side a quad split on a diagonal
_CORNERS = np.array([[i & 1, (i >> 1) & 1, (i >> 2) & 1] for i in range(8)], dtype=np.float64)
_BOX_FACES = np.array(
    [
        [0, 2, 1], [1, 2, 3],  # z = lo
        [4, 5, 6], [5, 7, 6],  # z = hi
        [0, 1, 4], [1, 5, 4],  # y = lo
        [2, 6, 3], [3, 6, 7],  # y = hi
        [0, 4, 2], [2, 4, 6],  # x = lo
        [1, 3, 5], [3, 7, 5],  # x = hi
    ],
    dtype=np.int64,
)  # fmt: skip


def box(lo, hi) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    return lo + _CORNERS * (hi - lo), _BOX_FACES.copy()


def hollow_cube(size: float, wall: float):
    vo, fo = box([0, 0, 0], [size] * 3)
    vi, fi = box([wall] * 3, [size - wall] * 3)
    return np.concatenate([vo, vi]), np.concatenate([fo, fi[:, ::-1] + 8]), fo.shape[0]


def signed_volume(V, F) -> float:
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def _ear_clip(poly: np.ndarray) -> list[tuple[int, int, int]]:
    """Triangles of a simple counter-clockwise polygon (test helper; small polygons only)."""
    left = list(range(len(poly)))
    tris = []

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    while len(left) > 3:
        for k in range(len(left)):
            i, j, m = left[k - 1], left[k], left[(k + 1) % len(left)]
            if cross(poly[i], poly[j], poly[m]) <= 0:
                continue
            others = [x for x in left if x not in (i, j, m)]
            if any(
                cross(poly[i], poly[j], poly[x]) >= 0
                and cross(poly[j], poly[m], poly[x]) >= 0
                and cross(poly[m], poly[i], poly[x]) >= 0
                for x in others
            ):
                continue
            tris.append((i, j, m))
            left.pop(k)
            break
    tris.append(tuple(left))
    return tris


def extrude_xz(outline, depth: float) -> tuple[np.ndarray, np.ndarray]:
    """A closed, outward-wound prism: the (x, z) outline (counter-clockwise seen from −y)
    swept along y from 0 to `depth`."""
    poly = np.asarray(outline, dtype=np.float64)
    n = len(poly)
    front = np.column_stack([poly[:, 0], np.zeros(n), poly[:, 1]])
    back = front + np.array([0.0, depth, 0.0])
    V = np.concatenate([front, back])
    caps = np.array(_ear_clip(poly), dtype=np.int64)
    # seen from −y (looking along +y), x right and z up is counter-clockwise for the outline:
    # the front cap (y = 0) faces −y, so its triangles keep the outline's order reversed
    faces = [caps[:, ::-1], caps + n]
    for k in range(n):
        a, b = k, (k + 1) % n
        faces.append(np.array([[a, b, b + n], [a, b + n, a + n]]))
    F = np.concatenate(faces).astype(np.int64)
    if signed_volume(V, F) < 0:
        F = F[:, ::-1]
    return V, F


# T: a 10 × 10 stem 20 high, under a 30 × 10 bar 10 high; the bar overhangs 10 mm each side,
# so its flat underside outside the stem is 2 · 10 · 10 = 200 mm²
T_OUTLINE = [(0, 0), (10, 0), (10, 20), (20, 20), (20, 30), (-10, 30), (-10, 20), (0, 20)]
# the same T with each overhang chamfered at exactly 45° from the stem (a 10 × 10 triangle in
# section) up to a 5 mm vertical edge: no flat underside; each chamfer is 10 · √2 by 10 deep
CHAMFERED_T_OUTLINE = [(0, 0), (10, 0), (10, 20), (20, 30), (20, 35), (-10, 35), (-10, 30), (0, 20)]


# --------------------------------------------------------------------------------------------
# wall thickness


@pytest.mark.parametrize("thickness", [0.5, 2.0])
def test_every_face_of_a_plate_reads_the_plate_thickness(thickness: float) -> None:
    V, F = box([0, 0, 0], [20, 20, thickness])
    t = pr.wall_thickness(V, F)
    assert t.shape == (12,)
    # top and bottom (ball bounded by the other side) and the rim faces (the diagonal's
    # midpoint sits at half height): all within 2 %
    np.testing.assert_allclose(t, thickness, rtol=0.02)


def test_a_plate_with_a_fanned_rim_reads_the_plate_thickness() -> None:
    # CAD exports of a plate with holes or curves write long rims as many one-row quads;
    # here the x = 0 rim is 8 quads along y, each split on its diagonal (top and bottom fan)
    y = np.linspace(0, 20, 9)
    bottom = [(0.0, v, 0.0) for v in y] + [(20.0, 20.0, 0.0), (20.0, 0.0, 0.0)]
    V = np.array(bottom + [(x, v, 0.5) for x, v, _ in bottom])
    n = len(bottom)
    F = []
    for k in range(n):  # side quads
        a, b = k, (k + 1) % n
        F += [[a, a + n, b], [b, a + n, b + n]]
    apex = n - 1  # fans from the corner (20, 0); the outline runs clockwise seen from above
    for k in range(n - 2):
        F += [[apex, k, k + 1], [n + apex, n + k + 1, n + k]]
    F = np.array(F, dtype=np.int64)
    assert signed_volume(V, F) == pytest.approx(20 * 20 * 0.5)
    t = pr.wall_thickness(V, F)
    np.testing.assert_allclose(t, 0.5, rtol=0.02)


def test_a_convex_edge_never_reads_zero() -> None:
    # a 10 mm cube: every face is a corner-to-corner half square; the largest ball touching
    # it is the inscribed ball, diameter 10 (exactly, at the face's diagonal midpoint)
    V, F = box([0, 0, 0], [10, 10, 10])
    np.testing.assert_allclose(pr.wall_thickness(V, F), 10.0, rtol=1e-6)


@pytest.mark.parametrize("wall", [0.4, 2.0])
def test_a_hollow_cube_reads_its_wall_and_its_void_is_trapped(wall: float) -> None:
    V, F, n_outer = hollow_cube(20.0, wall)
    t = pr.wall_thickness(V, F)
    assert t.min() == pytest.approx(wall, rel=0.02)
    np.testing.assert_allclose(t, wall, rtol=0.02)  # every face, outer and inner shell
    cavities = pr.trapped_cavities(V, F)
    assert len(cavities) == 1
    assert sorted(cavities[0].faces.tolist()) == list(range(n_outer, F.shape[0]))
    assert cavities[0].volume == pytest.approx((20.0 - 2 * wall) ** 3, rel=1e-12)


def test_a_limit_caps_the_balls_and_nothing_below_it_changes() -> None:
    V, F, _ = hollow_cube(20.0, 2.0)
    np.testing.assert_allclose(pr.wall_thickness(V, F, limit=1.5), 1.5, rtol=1e-12)
    np.testing.assert_allclose(pr.wall_thickness(V, F, limit=3.0), 2.0, rtol=0.02)
    # a solid ball 20 mm across: every ball would fill it; with a limit none grows past it
    V, F = cube_sphere(24, 10.0)
    np.testing.assert_allclose(pr.wall_thickness(V, F, limit=2.0), 2.0, rtol=1e-12)


def test_thin_wall_area_counts_the_faces_below_the_minimum() -> None:
    V, F, _ = hollow_cube(20.0, 0.4)
    area = 6 * 20.0**2 + 6 * 19.2**2
    assert pr.thin_wall_area(V, F, 0.8) == pytest.approx(area, rel=1e-12)
    assert pr.thin_wall_area(V, F, 0.3) == 0.0


def test_nearest_points_are_exact_against_an_all_faces_search() -> None:
    rng = np.random.default_rng(27)
    V, F, _ = hollow_cube(20.0, 2.0)
    V = V + rng.normal(0, 0.3, V.shape)  # no symmetry to hide behind
    surface = pr._Hierarchy(V, F)
    C = rng.uniform(-5, 25, (300, 3))
    q, d2 = surface.nearest(C, np.full(300, 1e3))
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    rows = np.repeat(C, F.shape[0], axis=0)
    tri = [np.tile(x, (300, 1)) for x in (a, b, c)]
    x = pr._closest_on_triangles(rows, *tri)
    brute = ((x - rows) ** 2).sum(axis=1).reshape(300, -1).min(axis=1)
    np.testing.assert_allclose(d2, brute, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(((q - C) ** 2).sum(axis=1), d2, rtol=1e-12)


def test_both_searches_give_the_same_balls(monkeypatch) -> None:
    # balls shrink on their collected faces (small balls) or one nearest point a round
    # (large ones): both are exact, so forcing either everywhere changes nothing
    rng = np.random.default_rng(3)
    V, F = hollow_sphere(3000, 20.0, 17.0)
    V = V * (1 + rng.uniform(-0.01, 0.01, (V.shape[0], 1)))  # bumpy: no two balls alike
    monkeypatch.setattr(pr, "_LOCAL", 1e9)
    collected = pr.wall_thickness(V, F)
    monkeypatch.setattr(pr, "_LOCAL", 0.0)
    nearest = pr.wall_thickness(V, F)
    np.testing.assert_allclose(collected, nearest, rtol=1e-9)


def test_a_hollow_sphere_reads_its_wall_everywhere() -> None:
    V, F = hollow_sphere(6000, 20.0, 18.0)
    t = pr.wall_thickness(V, F)
    # the faces are chords of the spheres: within 1 % of the 2 mm wall at this resolution
    np.testing.assert_allclose(t, 2.0, rtol=0.01)
    assert len(pr.trapped_cavities(V, F)) == 1


def test_an_inward_shell_through_the_outer_wall_is_not_a_trapped_cavity() -> None:
    vo, fo = box([0, 0, 0], [20, 20, 20])
    vi, fi = box([2, 2, 2], [18, 18, 18])
    V = np.concatenate([vo, vi])
    inner = fi[:, ::-1] + 8
    assert len(pr.trapped_cavities(V, np.concatenate([fo, inner]))) == 1
    V[8:, 0] += 10.0  # the void now pokes out through the x = 20 wall: it drains
    assert pr.trapped_cavities(V, np.concatenate([fo, inner])) == []


def test_a_solid_cube_has_no_trapped_cavity() -> None:
    assert pr.trapped_cavities(*box([0, 0, 0], [10, 10, 10])) == []


def test_an_open_inner_shell_is_not_a_trapped_cavity() -> None:
    V, F, _ = hollow_cube(20.0, 2.0)
    assert pr.trapped_cavities(V, F[:-1]) == []  # a face missing: the void drains


# --------------------------------------------------------------------------------------------
# overhangs


def test_the_t_overhangs_by_its_bars_underside() -> None:
    V, F = extrude_xz(T_OUTLINE, 10.0)
    assert signed_volume(V, F) == pytest.approx(10 * 10 * 20 + 30 * 10 * 10)
    assert pr.overhang_area(V, F, 45.0) == pytest.approx(200.0, rel=1e-12)
    assert pr.overhang_area(V, F, 30.0) == pytest.approx(200.0, rel=1e-12)
    mask = pr.overhang_mask(V, F, 45.0)
    normal, _ = pr.face_normals(V, F)
    np.testing.assert_allclose(normal[mask], [[0, 0, -1]] * int(mask.sum()), atol=1e-12)
    centre_z = V[F[mask], 2].mean(axis=1)
    np.testing.assert_array_equal(centre_z, 20.0)  # the bar's underside, not the bed


def test_a_chamfer_exactly_at_the_limit_is_not_an_overhang() -> None:
    V, F = extrude_xz(CHAMFERED_T_OUTLINE, 10.0)
    assert pr.overhang_area(V, F, 45.0) == 0.0  # no flat underside, the chamfer at the limit
    assert pr.overhang_area(V, F, 30.0) == pytest.approx(200.0 * math.sqrt(2), rel=1e-12)
    assert pr.overhang_area(V, F, 44.0) == pytest.approx(200.0 * math.sqrt(2), rel=1e-12)
    assert pr.overhang_area(V, F, 46.0) == 0.0


def test_a_lifted_cube_rests_its_bottom_on_the_bed() -> None:
    V, F = box([0, 0, 5], [10, 10, 15])
    assert pr.overhang_mask(V, F, 45.0).sum() == 0
    assert pr.overhang_area(V, F, 0.0) == 0.0
    # the same cube with a second cube below it: the first one's bottom now overhangs
    V2, F2 = box([20, 0, 0], [25, 5, 5])
    both_v, both_f = np.concatenate([V, V2]), np.concatenate([F, F2 + 8])
    assert pr.overhang_area(both_v, both_f, 45.0) == pytest.approx(100.0, rel=1e-12)


# --------------------------------------------------------------------------------------------
# build volume


def _fits(V, fit) -> bool:
    R = fit.orientation
    assert R is not None and np.allclose(R @ R.T, np.eye(3)) and np.linalg.det(R) > 0
    P = V @ R.T
    return bool((P.max(axis=0) - P.min(axis=0) <= np.asarray(VOLUME) * (1 + 1e-9)).all())


def test_a_200_mm_bar_fits_as_placed() -> None:
    V, _ = box([0, 0, 0], [200, 10, 10])
    fit = pr.build_volume_fit(V, VOLUME)
    assert fit.fits_as_is and fit.fits_in_some_orientation and not fit.impossible
    np.testing.assert_array_equal(fit.orientation, np.eye(3))


def test_a_230_mm_bar_along_y_fits_only_rotated() -> None:
    V, _ = box([0, 0, 0], [10, 230, 10])  # y is 210: too long as placed
    fit = pr.build_volume_fit(V, VOLUME)
    assert not fit.fits_as_is and fit.fits_in_some_orientation and not fit.impossible
    assert _fits(V, fit)


def test_a_thin_300_mm_bar_fits_diagonally() -> None:
    # the issue says a 300 mm bar fits in no orientation; checked: the bed's diagonal is
    # √(250² + 210²) = 326.5 mm, and a 300 × 10 × 10 bar turned 36° about z spans
    # 248.6 × 184.4 × 10 — it fits. Only its axis-aligned placements do not.
    V, _ = box([0, 0, 0], [300, 10, 10])
    fit = pr.build_volume_fit(V, VOLUME)
    assert not fit.fits_as_is and fit.fits_in_some_orientation
    assert _fits(V, fit)


def test_a_300_mm_bar_wider_than_the_diagonal_allows_fits_nowhere() -> None:
    # 300 × 200 × 200: diameter √(300² + 2 · 200²) = 412.3 mm > the volume's diagonal 393.7 mm
    V, _ = box([0, 0, 0], [300, 200, 200])
    fit = pr.build_volume_fit(V, VOLUME)
    assert fit == (False, False, None, True)
    # and a 300 mm bar that is merely not found a place (no proof) says so
    V, _ = box([0, 0, 0], [300, 150, 150])  # diameter 367.4 mm < 393.7 mm
    fit = pr.build_volume_fit(V, VOLUME)
    assert not fit.fits_as_is and not fit.impossible


# --------------------------------------------------------------------------------------------
# the C hierarchy search against its numpy reference


def _c_search():
    from meshcheck.core import kernels

    if not kernels.c_available():
        pytest.skip("the C kernels are not installed")
    from meshcheck.core import _ckernels

    return _ckernels.bvh_frontier


@pytest.mark.parametrize("tighten", [False, True])
def test_the_c_search_gives_the_numpy_searchs_pairs_in_its_order(monkeypatch, tighten) -> None:
    """`_frontier` through the C kernel and through numpy: the same (query, face) pairs, in
    the same order, on a bumpy hollow sphere with queries inside, outside and on it."""
    _c_search()
    rng = np.random.default_rng(27)
    V, F = hollow_sphere(4000, 20.0, 17.0)
    V = V * (1 + rng.uniform(-0.02, 0.02, (V.shape[0], 1)))
    tree = pr._Hierarchy(V, F)
    C = rng.uniform(-25, 25, (6000, 3))
    limit2 = rng.uniform(0.0, 40.0, 6000) ** 2
    monkeypatch.setenv("MESHCHECK_KERNELS", "numpy")
    q_np, f_np, _ = tree._frontier(C, limit2, tighten)
    monkeypatch.setenv("MESHCHECK_KERNELS", "auto")
    q_c, f_c, _ = tree._frontier(C, limit2, tighten)
    assert len(q_np) > 10_000  # the search found a lot to compare
    assert np.array_equal(q_np, q_c) and np.array_equal(f_np, f_c)


def test_wall_thickness_is_the_same_on_both_paths(monkeypatch) -> None:
    _c_search()
    rng = np.random.default_rng(5)
    V, F = hollow_sphere(3000, 20.0, 17.0)
    V = V * (1 + rng.uniform(-0.01, 0.01, (V.shape[0], 1)))  # bumpy: no two balls alike
    compiled = pr.wall_thickness(V, F, limit=8.0)
    monkeypatch.setenv("MESHCHECK_KERNELS", "numpy")
    reference = pr.wall_thickness(V, F, limit=8.0)
    assert np.isfinite(reference).all() and reference.min() < 3.0
    assert np.array_equal(compiled, reference)  # bit for bit: the same search


def test_the_c_search_refuses_bad_arguments() -> None:
    """Shapes, element types and indices are checked at the boundary: a TypeError or
    ValueError, never a read out of bounds."""
    search = _c_search()
    V, F = box((0, 0, 0), (1, 1, 1))
    tree = pr._Hierarchy(V, F)
    leaves = np.ascontiguousarray(tree.leaf_faces, dtype=np.int64)
    C = np.zeros((2, 3))
    limit2 = np.ones(2)
    good = [tree._flat, tree._starts, leaves, tree.centre, tree.unit, tree.radius, C, limit2]

    def call(*replace: tuple[int, object]) -> None:
        args = list(good)
        for k, value in replace:
            args[k] = value
        search(*args, 0, pr._DISK_ONLY, pr._DISK_LEVELS)

    call()  # the good call runs
    with pytest.raises(TypeError):
        call((6, C.astype(np.float32)))  # queries of another type
    with pytest.raises(ValueError):
        call((7, np.ones(3)))  # one limit too many
    with pytest.raises(ValueError):
        call((1, tree._starts[:-1]))  # levels that do not cover the nodes
    bad_leaves = leaves.copy()
    bad_leaves[0, 0] = len(F)
    with pytest.raises(ValueError, match="out of range"):
        call((2, bad_leaves))
    with pytest.raises(ValueError):
        call((0, tree._flat[:, :13].copy()))  # rows of the wrong width
