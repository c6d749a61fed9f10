"""Self-intersection pairs: hand-derived configurations, near-degenerate inputs, and property
tests against an all-pairs exact reference in rational arithmetic written independently of
the module (interval overlap on the planes' common line and convex clipping, where the module
uses edge/face orientation tests and separating axes)."""

from __future__ import annotations

import itertools
import math
import random
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from meshcheck.core import predicates as pr
from meshcheck.core import self_intersections as si
from meshcheck.core.self_intersections import self_intersecting_pairs, self_intersection_summary

HAS_KERNELS = si._kernels() is not None


# --------------------------------------------------------------------------- reference


def _sub(p, q):
    return (p[0] - q[0], p[1] - q[1], p[2] - q[2])


def _cross(p, q):
    return (p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0])


def _dot(p, q):
    return p[0] * q[0] + p[1] * q[1] + p[2] * q[2]


def _sgn(x):
    return (x > 0) - (x < 0)


def _normal(t):
    return _cross(_sub(t[1], t[0]), _sub(t[2], t[0]))


def _plane_section(t, n, o):
    """Points spanning the closed triangle t ∩ plane {x: n.(x - o) = 0} (empty if none)."""
    d = [_dot(n, _sub(p, o)) for p in t]
    pts = [t[i] for i in range(3) if d[i] == 0]
    for i, j in ((0, 1), (1, 2), (2, 0)):
        if d[i] * d[j] < 0:
            s = d[i] / (d[i] - d[j])
            pts.append(tuple(t[i][k] + s * (t[j][k] - t[i][k]) for k in range(3)))
    return pts


def _clip(poly, a, b, inside):
    """Sutherland–Hodgman: convex polygon (2D points) ∩ closed half-plane of line ab."""

    def side(p):
        return inside * ((b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]))

    out = []
    for i in range(len(poly)):
        p, q = poly[i], poly[(i + 1) % len(poly)]
        sp, sq = side(p), side(q)
        if sp >= 0:
            out.append(p)
        if sp * sq < 0:
            s = sp / (sp - sq)
            out.append((p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1])))
    return out


def _coplanar_intersection(t1, t2, n):
    """Vertices of t1 ∩ t2 (coplanar, normal n), as 3D-indexed 2D points in a projection."""
    k = max(range(3), key=lambda i: abs(n[i]))
    keep = [i for i in range(3) if i != k]

    def pr2(p):
        return (p[keep[0]], p[keep[1]])

    poly = [pr2(p) for p in t1]
    tri = [pr2(p) for p in t2]
    orient = _sgn(
        (tri[1][0] - tri[0][0]) * (tri[2][1] - tri[0][1])
        - (tri[1][1] - tri[0][1]) * (tri[2][0] - tri[0][0])
    )
    for i in range(3):
        if not poly:
            break
        poly = _clip(poly, tri[i], tri[(i + 1) % 3], orient)
    return poly, pr2


def _meets(t1, t2, v=None):
    """Closed triangles t1, t2 meet (v given: meet at some point other than v)."""
    n1, n2 = _normal(t1), _normal(t2)
    d2 = [_dot(n1, _sub(p, t1[0])) for p in t2]
    if all(d == 0 for d in d2):
        poly, pr2 = _coplanar_intersection(t1, t2, n1)
        if v is None:
            return bool(poly)
        return any(p != pr2(v) for p in poly)
    s1 = _plane_section(t1, n2, t2[0])
    s2 = _plane_section(t2, n1, t1[0])
    if not s1 or not s2:
        return False
    direction = _cross(n1, n2)
    i1 = [_dot(direction, p) for p in s1]
    i2 = [_dot(direction, p) for p in s2]
    lo, hi = max(min(i1), min(i2)), min(max(i1), max(i2))
    return lo < hi if v is not None else lo <= hi


def reference_pairs(vertices, faces, group=None):
    """All pairs, exact rationals, the documented convention; pairs of group ids."""
    V = [tuple(Fraction(float(x)) for x in row) for row in np.asarray(vertices, dtype=float)]
    faces = [tuple(int(i) for i in f) for f in np.asarray(faces).reshape(-1, 3)]
    group = list(range(len(faces))) if group is None else [int(g) for g in group]
    live = []
    for fi, f in enumerate(faces):
        if len(set(f)) == 3 and _normal([V[i] for i in f]) != (0, 0, 0):
            live.append(fi)
    out = set()
    for fi, fj in itertools.combinations(live, 2):
        if group[fi] == group[fj]:
            continue
        a, b = faces[fi], faces[fj]
        ta, tb = [V[i] for i in a], [V[i] for i in b]
        common = set(a) & set(b)
        if len(common) == 3:
            hit = True
        elif len(common) == 2:
            u, w = (V[i] for i in common)
            pa = V[next(i for i in a if i not in common)]
            pb = V[next(i for i in b if i not in common)]
            e = _sub(w, u)
            na, nb = _cross(e, _sub(pa, u)), _cross(e, _sub(pb, u))
            coplanar = _dot(_cross(e, _sub(pa, u)), _sub(pb, u)) == 0
            hit = coplanar and _dot(na, nb) > 0
        elif len(common) == 1:
            hit = _meets(ta, tb, V[common.pop()])
        else:
            hit = _meets(ta, tb)
        if hit:
            out.add((min(group[fi], group[fj]), max(group[fi], group[fj])))
    return np.array(sorted(out), dtype=np.int64).reshape(-1, 2)


def run(vertices, faces, group=None, kernels=False):
    return self_intersecting_pairs(
        np.asarray(vertices, dtype=np.float64),
        np.asarray(faces, dtype=np.int64),
        None if group is None else np.asarray(group, dtype=np.int64),
        use_kernels=kernels,
    )


NO_KERNELS = pytest.mark.skipif(not HAS_KERNELS, reason="the C kernels are not built")
PATHS = [False, pytest.param(True, marks=NO_KERNELS)]


def count(vertices, faces, group=None, kernels=False):
    got = run(vertices, faces, group, kernels)
    np.testing.assert_array_equal(got, reference_pairs(vertices, faces, group))
    return len(got)


# --------------------------------------------------------------------------- hand-derived

# base triangle in the plane z = 0
T0 = [(0, 0, 0), (4, 0, 0), (0, 4, 0)]


@pytest.mark.parametrize("kernels", PATHS)
class TestHandDerived:
    def test_vertex_on_vertex_different_indices(self, kernels):
        # the second face's corner sits on the first's corner (0,0,0) but has its own index
        V = [*T0, (0, 0, 0), (-1, -2, 1), (-2, -1, 1)]
        assert count(V, [(0, 1, 2), (3, 4, 5)], kernels=kernels) == 1

    def test_vertex_on_face_interior(self, kernels):
        V = [*T0, (1, 1, 0), (1, 1, 3), (2, 1, 3)]
        assert count(V, [(0, 1, 2), (3, 4, 5)], kernels=kernels) == 1

    def test_vertex_just_above_face(self, kernels):
        V = [*T0, (1, 1, 1e-9), (1, 1, 3), (2, 1, 3)]
        assert count(V, [(0, 1, 2), (3, 4, 5)], kernels=kernels) == 0

    def test_vertex_on_edge(self, kernels):
        V = [*T0, (2, 0, 0), (2, -1, 3), (3, -1, 3)]
        assert count(V, [(0, 1, 2), (3, 4, 5)], kernels=kernels) == 1

    def test_piercing(self, kernels):
        V = [*T0, (1, 1, -1), (1, 1, 1), (1, 2, 1)]
        assert count(V, [(0, 1, 2), (3, 4, 5)], kernels=kernels) == 1

    def test_edge_lying_on_face(self, kernels):
        # edge (1,1,0)-(2,1,0) lies in the face; the third corner is above
        V = [*T0, (1, 1, 0), (2, 1, 0), (1, 1, 2)]
        assert count(V, [(0, 1, 2), (3, 4, 5)], kernels=kernels) == 1

    def test_coplanar_overlap(self, kernels):
        V = [*T0, (1, 1, 0), (5, 1, 0), (1, 5, 0)]
        assert count(V, [(0, 1, 2), (3, 4, 5)], kernels=kernels) == 1

    def test_coplanar_contained(self, kernels):
        V = [*T0, (1, 1, 0), (2, 1, 0), (1, 2, 0)]
        assert count(V, [(0, 1, 2), (3, 4, 5)], kernels=kernels) == 1

    def test_coplanar_disjoint(self, kernels):
        # beyond the hypotenuse x + y = 4
        V = [*T0, (3, 3, 0), (5, 3, 0), (3, 5, 0)]
        assert count(V, [(0, 1, 2), (3, 4, 5)], kernels=kernels) == 0

    def test_coplanar_touching_at_a_point(self, kernels):
        # (2, 2, 0) is on the hypotenuse
        V = [*T0, (2, 2, 0), (5, 3, 0), (3, 5, 0)]
        assert count(V, [(0, 1, 2), (3, 4, 5)], kernels=kernels) == 1

    def test_collinear_edges_overlapping(self, kernels):
        # coplanar, on opposite sides of y = 0, edges [0,4] and [2,6] along the x axis overlap
        V = [*T0, (2, 0, 0), (6, 0, 0), (3, -2, 0)]
        assert count(V, [(0, 1, 2), (3, 4, 5)], kernels=kernels) == 1
        # the same edge overlap with the second face standing up out of the plane
        V = [*T0, (2, 0, 0), (6, 0, 0), (3, 0, 2)]
        assert count(V, [(0, 1, 2), (3, 4, 5)], kernels=kernels) == 1
        # collinear edges that do not overlap: [0,4] and [5,6]
        V = [*T0, (5, 0, 0), (6, 0, 0), (5, 0, 2)]
        assert count(V, [(0, 1, 2), (3, 4, 5)], kernels=kernels) == 0

    def test_identical_faces_same_indices(self, kernels):
        assert count(T0, [(0, 1, 2), (0, 1, 2)], kernels=kernels) == 1
        assert count(T0, [(0, 1, 2), (2, 1, 0)], kernels=kernels) == 1

    def test_shared_edge_fold(self, kernels):
        # shared edge (0,0,0)-(4,0,0); both third vertices at y > 0 in the plane z = 0
        V = [*T0, (2, 1, 0)]
        assert count(V, [(0, 1, 2), (1, 0, 3)], kernels=kernels) == 1

    def test_shared_edge_open_dihedral(self, kernels):
        V = [*T0, (2, -1, 3)]
        assert count(V, [(0, 1, 2), (1, 0, 3)], kernels=kernels) == 0
        # a sharp but open fold: third vertex 1e-12 above the plane
        V = [*T0, (2, 1, 1e-12)]
        assert count(V, [(0, 1, 2), (1, 0, 3)], kernels=kernels) == 0

    def test_shared_edge_coplanar_flat(self, kernels):
        V = [*T0, (2, -3, 0)]
        assert count(V, [(0, 1, 2), (1, 0, 3)], kernels=kernels) == 0

    def test_shared_vertex_opposite_edge_pierces(self, kernels):
        # share (0,0,0); the second face's opposite edge passes through the first face
        V = [*T0, (1, 1, -1), (1, 1, 1)]
        assert count(V, [(0, 1, 2), (0, 3, 4)], kernels=kernels) == 1

    def test_shared_vertex_fan(self, kernels):
        # a fan of four faces around (0,0,0), like the corner of a pyramid: no pair counts
        V = [(0, 0, 1), (1, 0, 0), (0, 1, 0), (-1, 0, 0), (0, -1, 0)]
        F = [(0, 1, 2), (0, 2, 3), (0, 3, 4), (0, 4, 1)]
        assert count(V, F, kernels=kernels) == 0

    def test_shared_vertex_edge_along_face(self, kernels):
        # the second face's edge from the shared vertex runs inside the first face
        V = [*T0, (1, 1, 0), (1, 1, 2)]
        assert count(V, [(0, 1, 2), (0, 3, 4)], kernels=kernels) == 1

    def test_shared_vertex_coplanar(self, kernels):
        # overlapping sectors at (0,0,0) count; opposite sectors touch at the vertex only
        V = [*T0, (1, 3, 0), (3, 1, 0)]
        assert count(V, [(0, 1, 2), (0, 3, 4)], kernels=kernels) == 1
        V = [*T0, (-4, 0, 0), (0, -4, 0)]
        assert count(V, [(0, 1, 2), (0, 3, 4)], kernels=kernels) == 0
        # sectors sharing a boundary ray: they meet along a segment
        V = [*T0, (2, 0, 0), (0, -3, 0)]
        assert count(V, [(0, 1, 2), (0, 3, 4)], kernels=kernels) == 1

    def test_shared_vertex_only_touching_at_it(self, kernels):
        V = [*T0, (-1, -1, 1), (-1, -2, 2)]
        assert count(V, [(0, 1, 2), (0, 3, 4)], kernels=kernels) == 0

    def test_closed_solids(self, kernels):
        octa_v = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
        octa_f = [
            (0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4),
            (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5),
        ]  # fmt: skip
        assert count(octa_v, octa_f, kernels=kernels) == 0
        cube_v = list(itertools.product((0, 1), repeat=3))
        cube_f = [
            (0, 2, 3), (0, 3, 1), (4, 5, 7), (4, 7, 6), (0, 1, 5), (0, 5, 4),
            (2, 6, 7), (2, 7, 3), (0, 4, 6), (0, 6, 2), (1, 3, 7), (1, 7, 5),
        ]  # fmt: skip
        assert count(cube_v, cube_f, kernels=kernels) == 0

    def test_tetrahedra_interpenetrating(self, kernels):
        # B's apex pokes up through A's bottom face (z = 0) well inside it: B's three side
        # faces cross A's bottom face, nothing else meets -> 3 pairs, all with face 0
        A = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
        B = [(0.25, 0.25, 0.125), (0.125, 0.125, -0.125), (0.375, 0.125, -0.125),
             (0.25, 0.375, -0.125)]  # fmt: skip
        fa = [(0, 2, 1), (0, 1, 3), (1, 2, 3), (0, 3, 2)]
        fb = [(4, 5, 6), (4, 6, 7), (4, 7, 5), (5, 7, 6)]
        got = run(A + B, fa + fb, kernels=kernels)
        np.testing.assert_array_equal(got, [[0, 4], [0, 5], [0, 6]])
        assert count(A + B, fa + fb, kernels=kernels) == 3

    def test_groups(self, kernels):
        # a quad in z = 0 (group 7) and a quad in y = 1 crossing it (group 3): several
        # triangle pairs cross, one group pair is reported
        V = [(0, 0, 0), (2, 0, 0), (2, 2, 0), (0, 2, 0),
             (-1, 1, -1), (3, 1, -1), (3, 1, 1), (-1, 1, 1)]  # fmt: skip
        F = [(0, 1, 2), (0, 2, 3), (4, 5, 6), (4, 6, 7)]
        np.testing.assert_array_equal(run(V, F, [7, 7, 3, 3], kernels), [[3, 7]])
        assert len(run(V, F, kernels=kernels)) == 4
        # two triangles of one group folding onto each other are never paired
        V = [*T0, (2, 1, 0)]
        assert len(run(V, [(0, 1, 2), (1, 0, 3)], [5, 5], kernels)) == 0
        assert count(V, [(0, 1, 2), (1, 0, 3)], [5, 6], kernels=kernels) == 1

    def test_degenerate_faces_take_no_part(self, kernels):
        # a repeated index and an exactly collinear face, both through the base triangle
        V = [*T0, (1, 1, -1), (1, 1, 1), (1, 1, 2)]
        assert count(V, [(0, 1, 2), (3, 4, 4)], kernels=kernels) == 0
        assert count(V, [(0, 1, 2), (3, 4, 5)], kernels=kernels) == 0
        assert len(run(V, [(3, 4, 5), (5, 4, 3)], kernels=kernels)) == 0


def test_empty_and_summary():
    assert run(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)).shape == (0, 2)
    assert run(T0, [(0, 1, 2)]).shape == (0, 2)
    n, ids = self_intersection_summary(np.array([[0, 4], [0, 5], [2, 5]]), 6)
    assert n == 3
    np.testing.assert_array_equal(ids, [0, 2, 4, 5])
    with pytest.raises(ValueError):
        run(T0, [(0, 1, 3)])


# --------------------------------------------------------------------------- near-degenerate


def _offset_pair(offset, scale, dz_ulps):
    """Face a in a tilted plane z = x/2 + y/4; face b has a corner at a point of that plane
    (exact in binary), moved `dz_ulps` ulps in z, and its other corners above the plane."""
    o = np.array(offset, dtype=float)
    a = [o + scale * np.array(p) for p in ((0, 0, 0), (1, 0, 0.5), (0, 1, 0.25))]
    p = o + scale * np.array([0.25, 0.25, 0.1875])
    for _ in range(abs(dz_ulps)):
        p[2] = np.nextafter(p[2], np.inf if dz_ulps > 0 else -np.inf)
    b = [p, o + scale * np.array([0.25, 0.25, 2.0]), o + scale * np.array([0.5, 0.25, 2.0])]
    return np.array(a + b), [(0, 1, 2), (3, 4, 5)]


@pytest.mark.parametrize("kernels", PATHS)
@pytest.mark.parametrize(
    ("offset", "scale"),
    [
        ((0, 0, 0), 1.0),
        ((1e8, 1e8, 1e8), 1.0),
        ((1e8, -3e7, 5e7), 2.0**-20),
        ((0, 0, 0), 2.0**-1000),
        ((0, 0, 0), 2.0**1000),
    ],
)
def test_one_ulp_off_a_tilted_plane(kernels, offset, scale):
    # on the plane: touching (1); above: apart (0); below: crossing (1)
    for dz, expected in ((0, 1), (1, 0), (-1, 1), (3, 0), (-3, 1)):
        V, F = _offset_pair(offset, scale, dz)
        got = run(V, F, kernels=kernels)
        np.testing.assert_array_equal(got, reference_pairs(V, F))
        assert len(got) == expected


def test_exactly_on_plane_needs_the_fallback():
    """A point exactly on a tilted plane: the filter cannot decide, the fallback says 0."""
    V, F = _offset_pair((1e8, 1e8, 1e8), 1.0, 0)
    a, b, c, d = (V[i][None, :] for i in (0, 1, 2, 3))
    _, decided = pr.orient3d_filter(a, b, c, d)
    assert not decided.any()
    before = pr.FALLBACK_COUNT["orient3d"]
    assert pr.orient3d(a, b, c, d).tolist() == [0]
    assert pr.FALLBACK_COUNT["orient3d"] == before + 1
    before = pr.FALLBACK_COUNT["orient3d"]
    assert len(run(V, F)) == 1
    assert pr.FALLBACK_COUNT["orient3d"] > before


def test_tiny_and_huge_coordinates():
    # a tiny configuration (1e-300) next to a huge face (1e300): no exact power-of-two
    # scaling exists, so tiny differences fall outside the range guard -> exact fallback
    for dz, expected in ((0, 1), (1, 0), (-1, 1)):
        V, F = _offset_pair((0, 0, 0), 2.0**-997, dz)
        far = np.array([(1e300, 1e300, 1e300), (2e300, 1e300, 1e300), (1e300, 2e300, 1e300)])
        V = np.vstack([V, far])
        F = [*F, (6, 7, 8)]
        before = pr.FALLBACK_COUNT["orient3d"]
        got = run(V, F)
        np.testing.assert_array_equal(got, reference_pairs(V, F))
        assert len(got) == expected
        assert pr.FALLBACK_COUNT["orient3d"] > before
    # differences that overflow float64
    V = np.array([(-1.5e308, -1e308, 0), (1.5e308, -1e308, 0), (0, 1.5e308, 0),
                  (0, 0, -1e308), (0, 0, 1e308), (1e307, 0, 1e308), (1e-300, 0, 0)])  # fmt: skip
    F = [(0, 1, 2), (3, 4, 5)]
    assert count(V, F) == 1


def test_float32_values():
    rng = np.random.default_rng(5)
    for _ in range(20):
        V = (rng.normal(size=(9, 3)) * 100).astype(np.float32).astype(np.float64)
        V[3:6] = (V[0:3] + rng.normal(size=(3, 3)) * 1e-4).astype(np.float32)
        F = np.arange(9).reshape(3, 3)
        count(V, F)


def _fraction_orient3d(a, b, c, d):
    a, b, c, d = ([Fraction(float(x)) for x in p] for p in (a, b, c, d))
    return _sgn(_dot(_cross(_sub(b, a), _sub(c, a)), _sub(d, a)))


def _fraction_orient2d(a, b, c):
    a, b, c = ([Fraction(float(x)) for x in p] for p in (a, b, c))
    return _sgn((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))


def test_orient3d_matches_fractions_near_coplanar():
    rng = np.random.default_rng(11)
    n = 3000
    a, b, c = (rng.normal(size=(n, 3)) * 10 + 1e6 * (i == 0) for i in range(3))
    s, t = rng.random((2, n, 1))
    d = a + s * (b - a) + t * (c - a)  # on the plane up to rounding
    ulps = rng.integers(-2, 3, size=(n, 3))
    d = d + ulps * np.spacing(d)
    got = pr.orient3d(a, b, c, d)
    want = np.array([_fraction_orient3d(*row) for row in zip(a, b, c, d, strict=True)])
    np.testing.assert_array_equal(got, want)
    naive = np.sign(np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a))
    assert (naive != want).sum() > 0  # plain floating point does get these wrong
    _, decided = pr.orient3d_filter(a, b, c, d)
    assert (~decided).sum() > 0
    # the per-face form gives the same signs
    rows = pr.plane_terms(a, b, c).packed
    sign, dec = pr.plane_filter(rows, d)
    np.testing.assert_array_equal(sign[dec], want[dec])


def test_orient2d_matches_fractions_near_collinear():
    rng = np.random.default_rng(12)
    n = 3000
    a, b = rng.normal(size=(2, n, 2)) * 1e3
    c = a + rng.random((n, 1)) * (b - a) + rng.integers(-2, 3, (n, 2)) * np.spacing(a)
    got = pr.orient2d(a, b, c)
    want = np.array([_fraction_orient2d(*row) for row in zip(a, b, c, strict=True)])
    np.testing.assert_array_equal(got, want)
    # extreme magnitudes go through the fallback and stay exact
    big = np.array([[1e300, -1e300], [-1e300, 1e300], [1e-300, 3e-300]])
    tiny = big * 1e-600
    for pts in (big, tiny, np.vstack([big[:2], tiny[2:]])):
        assert pr.orient2d(*(p[None] for p in pts)).tolist() == [_fraction_orient2d(*pts)]


# --------------------------------------------------------------------------- properties

GRID = st.integers(min_value=0, max_value=3)


@st.composite
def small_meshes(draw):
    n_v = draw(st.integers(4, 9))
    V = np.array(draw(st.lists(st.tuples(GRID, GRID, GRID), min_size=n_v, max_size=n_v)), float)
    # welded: equal positions share an index
    _, first, inverse = np.unique(V, axis=0, return_index=True, return_inverse=True)
    faces = draw(st.lists(st.tuples(*[st.integers(0, n_v - 1)] * 3), min_size=1, max_size=12))
    F = np.array(first[inverse.reshape(-1)][np.array(faces)], dtype=np.int64).reshape(-1, 3)
    transform = draw(st.sampled_from(["none", "pow2", "offset", "float", "tilt"]))
    if transform == "pow2":
        V = V * 2.0 ** draw(st.integers(-600, 600))
    elif transform == "offset":
        V = V * 0.5 + 1e8
    elif transform == "float":
        V = V * 0.1 + np.array([0.3, -7.0, 1e3])
    elif transform == "tilt":
        V = V @ np.array([[1.0, 0.5, 0.25], [0.0, 1.0, 0.5], [0.0, 0.0, 1.0]])
    group = None
    if draw(st.booleans()):
        group = np.array(draw(st.lists(st.integers(0, 4), min_size=len(F), max_size=len(F))))
    return V, F, group


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_meshes())
def test_matches_reference(mesh):
    V, F, group = mesh
    ref = reference_pairs(V, F, group)
    np.testing.assert_array_equal(run(V, F, group), ref)
    if HAS_KERNELS:
        np.testing.assert_array_equal(run(V, F, group, kernels=True), ref)


def _perturbed_cluster(seed, n=60):
    """Triangles crowded in a unit box, some on shared planes, some sharing vertices."""
    rng = random.Random(seed)
    pts = [(rng.randint(0, 6) / 4, rng.randint(0, 6) / 4, rng.choice([0.0, 0.5, rng.random()]))
           for _ in range(40)]  # fmt: skip
    V = np.unique(np.array(pts), axis=0)
    F = np.array([rng.sample(range(len(V)), 3) for _ in range(n)], dtype=np.int64)
    return V, F


@pytest.mark.skipif(not HAS_KERNELS, reason="the C kernels are not built")
@pytest.mark.parametrize("seed", range(4))
def test_numpy_equals_compiled_and_reference(seed):
    V, F = _perturbed_cluster(seed)
    ref = reference_pairs(V, F)
    np.testing.assert_array_equal(run(V, F), ref)
    np.testing.assert_array_equal(run(V, F, kernels=True), ref)


def _torus(nu, nv, R=3.0, r=1.0, shift=(0.0, 0.0, 0.0)):
    u = 2 * np.pi * np.arange(nu) / nu
    v = 2 * np.pi * np.arange(nv) / nv
    U, W = np.meshgrid(u, v, indexing="ij")
    P = np.stack(
        [(R + r * np.cos(W)) * np.cos(U), (R + r * np.cos(W)) * np.sin(U), r * np.sin(W)], -1
    ).reshape(-1, 3) + np.array(shift)
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a, b = i * nv + j, (i + 1) % nu * nv + j
    c, d = (i + 1) % nu * nv + (j + 1) % nv, i * nv + (j + 1) % nv
    F = np.concatenate([np.stack([a, b, c], -1), np.stack([a, c, d], -1)]).reshape(-1, 3)
    return P, F


def test_torus_and_overlapping_tori(monkeypatch):
    P, F = _torus(40, 20)
    assert len(run(P, F)) == 0
    Q, G = _torus(40, 20, shift=(0.5, 0.25, 0.125))
    V, FF = np.vstack([P, Q]), np.vstack([F, G + len(P)])
    base = run(V, FF)
    assert len(base) > 0
    assert (base[:, 0] < len(F)).all() and (base[:, 1] >= len(F)).all()
    if HAS_KERNELS:
        np.testing.assert_array_equal(run(V, FF, kernels=True), base)
    # tiny chunks split cells' pair rows across chunks: same answer
    monkeypatch.setattr(si, "CHUNK_PAIRS", 997)
    monkeypatch.setattr(si, "CHUNK_FACES", 101)
    np.testing.assert_array_equal(run(V, FF), base)


@pytest.mark.parametrize("kernels", PATHS)
def test_giant_face_and_hashed_cells(kernels):
    # many small faces plus one giant face cutting through them (grid levels), and faces
    # ~1e7 cell sizes apart on every axis (cell numbers no longer fit: hashed buckets)
    V, F = _perturbed_cluster(7, n=40)
    giant = np.array([(-50, -50, 0.3), (60, -40, 0.3), (-40, 60, 0.3)])
    far = V[:9] + 1e7
    W = np.vstack([V, giant, far])
    FF = np.vstack([F, [[len(V), len(V) + 1, len(V) + 2]], np.arange(9).reshape(3, 3) + len(V) + 3])
    got = run(W, FF, kernels=kernels)
    np.testing.assert_array_equal(got, reference_pairs(W, FF))
    assert (got == len(F)).any()  # the giant face crosses some


def test_reference_sanity():
    """The reference itself on the configurations derived by hand above."""
    V = [*T0, (1, 1, -1), (1, 1, 1), (1, 2, 1)]
    assert len(reference_pairs(V, [(0, 1, 2), (3, 4, 5)])) == 1
    V = [*T0, (2, -1, 3)]
    assert len(reference_pairs(V, [(0, 1, 2), (1, 0, 3)])) == 0
    assert math.isclose(float(_fraction_orient3d(*T0, (0, 0, 1))), 1.0)


def _random_faces(seed, n=400):
    """Random triangles plus degenerate ones: repeated indices, exactly collinear corners,
    nearly collinear ones (left to exact arithmetic), tiny and huge coordinates."""
    rng = np.random.default_rng(seed)
    V = rng.normal(size=(3 * n, 3))
    F = np.arange(3 * n, dtype=np.int64).reshape(n, 3)
    F[:20, 2] = F[:20, 0]  # repeated index
    V[F[20:40, 2]] = 2 * V[F[20:40, 1]] - V[F[20:40, 0]]  # exactly collinear
    V[F[40:60, 2]] = V[F[40:60, 0]] + np.ldexp(1.0, -60)  # nearly coincident corners
    V[F[60:80]] *= 1e-290  # below the filters' range guard
    rng.shuffle(F)
    return V, F


@pytest.mark.skipif(not HAS_KERNELS, reason="the C kernels are not built")
@pytest.mark.parametrize("seed", range(3))
def test_compiled_prepare_equals_numpy(seed, monkeypatch):
    k = si._kernels()
    V, F = _random_faces(seed)
    g = np.arange(len(F), dtype=np.int64)
    ref = si._prepare(V, F, g)
    for threaded in (False, True):
        if threaded:  # the split over threads writes the same rows
            monkeypatch.setattr(si, "THREADED_FACES", 10)
        got = si._prepare_compiled(V, F, g, k)
        assert got is not None and ref is not None
        compact = getattr(k, "compact", False)
        if compact:  # the C path keeps the faces in place, those without area at NO_LEVEL
            assert len(got.idx) == len(F) and got.pos_ is None
            got = si._subset(got, np.flatnonzero(got.level != si.NO_LEVEL))
        order = np.argsort(got.grp)
        np.testing.assert_array_equal(got.grp[order], ref.grp)
        same = ("idx", "pos", "planes", "axis", "orient", "posflat")
        for name in same if compact else (*same, "box", "level"):
            a, b = getattr(got, name), getattr(ref, name)
            if name == "posflat":
                a, b = a.reshape(-1, 3, 3), b.reshape(-1, 3, 3)
            np.testing.assert_array_equal(a[order], b, err_msg=name)
        np.testing.assert_array_equal(got.planesT[:, order], ref.planesT)
        if compact:  # float32 boxes: the nearest floats holding the exact boxes
            box = got.box[order]
            assert box.dtype == np.float32
            lo, hi = ref.box[:, :3], ref.box[:, 3:]
            assert (box[:, :3] <= lo).all() and (box[:, 3:] >= hi).all()
            assert (np.nextafter(box[:, :3], np.float32(np.inf)) > lo).all()
            assert (np.nextafter(box[:, 3:], np.float32(-np.inf)) < hi).all()
            np.testing.assert_array_equal(got.origin, box[:, :3].min(axis=0))
            np.testing.assert_array_equal(got.upper, box[:, 3:].max(axis=0))
            continue
        np.testing.assert_array_equal(got.boxT[:, order], ref.boxT)
        np.testing.assert_array_equal(got.origin, ref.origin)
        np.testing.assert_array_equal(got.upper, ref.upper)
        assert got.cell == ref.cell
        # spatial order: the faces' low corners' cells of level 0 are sorted
        inv, dims, _ = si._grid(got, 0)
        c = si._cell_coords(got.box[:, :3], got.origin, inv)
        key = c[:, 0] + dims[0] * (c[:, 1] + dims[1] * c[:, 2])
        assert (np.diff(key) >= 0).all()


@pytest.mark.skipif(not HAS_KERNELS, reason="the C kernels are not built")
def test_compiled_prepare_degenerate_inputs():
    k = si._kernels()
    V = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]], dtype=np.float64)
    g = np.arange(3, dtype=np.int64)
    # only one face with area: nothing to pair
    F = np.array([[0, 1, 2], [0, 0, 3], [0, 1, 3]], dtype=np.int64)
    assert si._prepare_compiled(V, F, g, k) is None and si._prepare(V, F, g) is None
    # all boxes collapse to a point (the same point): cell size 1
    W = np.ldexp(np.array([[1, 1, 1], [1, 1, 1], [1, 1, 1], [1, 1, 1]], dtype=np.float64), 0)
    F = np.array([[0, 1, 2], [1, 2, 3]], dtype=np.int64)
    assert si._prepare_compiled(W, F, g[:2], k) is None  # coincident corners: no area


@pytest.mark.skipif(not HAS_KERNELS, reason="the C kernels are not built")
def test_kernel_pieces_equal_numpy():
    k = si._kernels()
    rng = np.random.default_rng(3)
    keys = rng.integers(0, 1 << 40, size=10_000) // 7
    vals = np.arange(len(keys), dtype=np.int64)
    sk, sv = k.sort_pairs(keys, vals)
    np.testing.assert_array_equal(sv, np.argsort(keys, kind="stable"))
    np.testing.assert_array_equal(sk, np.sort(keys))
    sk, sv = k.sort_pairs(np.zeros(5, dtype=np.int64), vals[:5])
    np.testing.assert_array_equal(sv, vals[:5])


def _bucket_sets(starts, face, native):
    return sorted(
        (tuple(sorted(face[a:b][native[a:b]])), tuple(sorted(face[a:b][~native[a:b]])))
        for a, b in itertools.pairwise(starts)
    )


@pytest.mark.skipif(not HAS_KERNELS, reason="the C kernels are not built")
def test_compiled_entries_equal_numpy():
    k = si._kernels()
    V, F = _perturbed_cluster(5, n=200)
    giant = np.array([(-5, -5, 0.3), (6, -4, 0.3), (-4, 6, 0.3)])
    W = np.vstack([V, giant])
    FF = np.vstack([F, [[len(V), len(V) + 1, len(V) + 2]]])
    mesh = si._prepare_compiled(W, FF, np.arange(len(FF), dtype=np.int64), k)
    assert mesh is not None
    levels = np.flatnonzero(np.bincount(mesh.level))
    assert len(levels) > 1
    for level in levels:
        ent = si._level_entries(mesh, int(level))
        ref = _bucket_sets(ent.starts, ent.face, ent.native)
        inv, dims, linear = si._grid(mesh, int(level))
        assert linear
        grid = (mesh.box, mesh.level, int(level), mesh.origin, inv, np.array(dims))
        n_cells = dims[0] * dims[1] * dims[2]
        cnt, mark = np.zeros(n_cells, np.int32), np.zeros(n_cells, np.uint8)
        dense = k.level_entries_dense(*grid, cnt, mark)
        assert dense[4]
        for starts, face, corner, native in (dense[:4], k.level_entries(*grid)):
            assert _bucket_sets(starts, face, native) == ref
            # natives first in each bucket; corner bits = cell of the box's low corner
            for a, b in itertools.pairwise(starts):
                assert native[a] and not np.any(np.diff(native[a:b].astype(int)) > 0)
            c0 = si._cell_coords(mesh.box[face, :3], mesh.origin, inv)
            bits = np.zeros(len(face), dtype=np.uint8)
            for a, b in itertools.pairwise(starts):
                cell = _common_cell(mesh, face[a:b], inv)
                for ax in range(3):
                    bits[a:b] |= ((c0[a:b, ax] == cell[ax]) << ax).astype(np.uint8)
            np.testing.assert_array_equal(corner, bits)


def _common_cell(mesh, faces, inv):
    """The one cell that all these faces' boxes cover (a bucket's cell)."""
    lo = si._cell_coords(mesh.box[faces, :3], mesh.origin, inv).max(axis=0)
    hi = si._cell_coords(mesh.box[faces, 3:], mesh.origin, inv).min(axis=0)
    assert (lo == hi).all()
    return lo


@pytest.mark.skipif(not HAS_KERNELS, reason="the C kernels are not built")
def test_compiled_fallbacks_and_threads_same_answer(monkeypatch):
    P, F = _torus(40, 20)
    Q, G = _torus(40, 20, shift=(0.5, 0.25, 0.125))
    V, FF = np.vstack([P, Q]), np.vstack([F, G + len(P)])
    base = run(V, FF)
    assert len(base) > 0
    np.testing.assert_array_equal(run(V, FF, kernels=True), base)
    monkeypatch.setattr(si, "DENSE_CELLS_PER_FACE", -(1 << 30))  # radix-sorted entries
    np.testing.assert_array_equal(run(V, FF, kernels=True), base)
    monkeypatch.setattr(si, "THREADED_FACES", 10)
    monkeypatch.setattr(si, "THREADED_ENTRIES", 10)
    monkeypatch.setattr(si, "_workers", lambda: 3)
    np.testing.assert_array_equal(run(V, FF, kernels=True), base)
    monkeypatch.setattr(si, "DENSE_CELLS_PER_FACE", 32)
    np.testing.assert_array_equal(run(V, FF, kernels=True), base)
    # shuffled faces and vertices: renumbering changes nothing
    rng = np.random.default_rng(1)
    perm = rng.permutation(len(FF))
    got = run(V, FF[perm], kernels=True)
    want = np.sort(np.argsort(perm)[base], axis=1)
    want = want[np.lexsort(want.T[::-1])]
    np.testing.assert_array_equal(got, want)


@pytest.mark.skipif(si._c_kernels() is None, reason="no C kernels")
@pytest.mark.parametrize("cells", [1 << 22, 1])
def test_c_slabs_same_answer(cells, monkeypatch):
    """The C path buckets each level one z-slab of cells at a time: many small slabs (dense
    or radix-sorted), on threads, find exactly the numpy path's pairs."""
    monkeypatch.setenv("MESHCHECK_KERNELS", "c")
    P, F = _torus(40, 20)
    Q, G = _torus(40, 20, shift=(0.5, 0.25, 0.125))
    giant = np.array([(-5, -5, 0.3), (6, -4, 0.3), (-4, 6, 0.3)])
    V = np.vstack([P, Q, giant])
    FF = np.vstack([F, G + len(P), [[len(P) + len(Q) + k for k in range(3)]]])
    base = self_intersecting_pairs(V, FF, use_kernels=False)
    assert len(base) > 0
    monkeypatch.setattr(si, "SLAB_FACES", 16)
    monkeypatch.setattr(si, "SLAB_CELLS", cells)  # 1: every slab radix-sorted
    for threads in (False, True):
        if threads:
            monkeypatch.setattr(si, "THREADED_FACES", 10)
            monkeypatch.setattr(si, "THREADED_ENTRIES", 10)
            monkeypatch.setattr(si, "_workers", lambda: 3)
        mesh = si._prepare_compiled(V, FF, np.zeros(0, np.int64), si._c_kernels())
        assert mesh is not None and mesh.pos_ is None and mesh.grp_ is None
        assert len(si._slab_cuts(mesh, 0, int((mesh.level == 0).sum()), 1)) > 2
        np.testing.assert_array_equal(self_intersecting_pairs(V, FF, use_kernels=True), base)
    # faces without area (in place, at NO_LEVEL) and groups
    FF[::7, 2] = FF[::7, 0]
    group = np.arange(len(FF), dtype=np.int64) // 2
    for grp in (None, group):
        np.testing.assert_array_equal(
            self_intersecting_pairs(V, FF, grp, use_kernels=True),
            self_intersecting_pairs(V, FF, grp, use_kernels=False),
        )
