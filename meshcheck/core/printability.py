"""Print readiness, measured on a closed, outward-wound triangle mesh (issue 27).

Pure functions over vertices (V,3) float64 and faces (F,3) int64, numpy only; the checks
MC601–MC605 and the printer profiles build on them.

Wall thickness
--------------
For a point p on a face with outward unit normal n, the *inscribed ball at p* is the largest
ball tangent to the face at p, centred at p − r·n, whose interior holds no point of the surface;
r(p) is its radius. The **wall thickness of a face** is 2·max r(p) over its sample points: the
centroid and the midpoints of its edges that are not convex. That is the diameter of the
largest inscribed ball touching the face, sampled:

- a flat plate's top and bottom faces read the plate thickness (the ball is bounded by the other
  side), and so do its rim faces: a rim triangle spanning the plate has an edge (the quad's
  diagonal) whose midpoint lies at half height, where the ball is bounded by top and bottom;
- the maximum, not the minimum: at a point on a convex edge r = 0 (the neighbouring face cuts
  every ball tangent there), so a minimum over sample points would read every convex edge as
  zero thickness; convex edges (recognised from the dihedral angle) are never sampled;
- a face lying entirely within a strip along a convex edge narrower than half the wall (a rim
  split into several rows across its height, a finely meshed top next to the rim) reads
  thinner than the wall, as the inscribed-ball definition says. Rims of one row, as CAD
  exporters write them, read the full wall.

r(p) is found by the shrinking-ball iteration (Ma, Bae, Choi 2012): for a ball tangent at p
with radius r, find a surface point q inside it (|c − q| < r, c = p − r·n) and replace r by the
radius of the ball through q tangent at p, r = |p − q|² / (2 n·(p − q)) — smaller than r exactly
when q is inside, so r shrinks and is an upper bound from then on; an empty ball that is an
upper bound is the answer (relative tolerance 1e-7). A ball that is only a guess and turns
out empty grows by half until something is inside: guesses start small, so the balls stay
near the surface, where the search is cheap, instead of starting from the largest ball and
passing through the middle of the part. Balls tangent at one point are nested, so a small
ball collects every face it meets once, then shrinks on those faces alone until none is
inside (every smaller ball lies inside it).

The guesses: every 16th face in space order is measured first, from the typical edge length;
every other face starts 0.1 % above the largest radius of the seeds beside it, usually found
non-empty in one round and confirmed in the next. An edge sample starts from the ball through
the point its face's centroid ball touches and stops once it cannot raise its face's radius
by more than 0.5 %: the sampled maximum is exact to 0.5 %, and smooth surfaces do not pay for
edge samples that change nothing.

Nearest points and collected faces are exact: a bounding-volume hierarchy over the triangles
(top-down median splits along each node's longest side, all nodes of a depth sorted at once;
at most four faces a leaf; a box per node, and a bounding disk per node of the lower levels —
for a tilted, nearly flat patch the box is mostly empty space, the disk is thin) is searched
breadth-first for all queries at once: a frontier of (query, node) pairs, pruned by the
distance from the query to the node's box and disk against the ball's radius (and, when only
the nearest point is wanted, against the farthest corner of any box on the frontier), and at
the leaves each face's own disk, then the exact point–triangle distance. No Python loop runs
over faces, edges or vertices: loops are over depths, rounds and bounded batches. The only
approximation is the sampling of each face (centroid and edge midpoints).

This numpy code is the reference. The C kernels (meshcheck/core/ckernels/thickness.c) run the
same rounds one sample at a time, on a few threads: the hierarchy's disks (`bvh_disks`),
its search (`bvh_frontier`) and the whole shrinking (`bvh_shrink`, a depth-first search per
ball, the nearer child first). They give the same bits: the same operations in numpy's order
(its pairwise sums, its einsum order), and of equally near points the first in leaf order,
as numpy's first minimum. The tests compare both paths.

Overhangs, build volume and cavities are exact (see each function); the build-volume search
over orientations is a finite one, so "no orientation found" is only certain when the part's
diameter exceeds the volume's diagonal (which it says).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from meshcheck.core import nesting

FloatArray = np.ndarray
IntArray = np.ndarray

_ROUNDS = 64  # shrinking-ball rounds at most
_REL_TOL = 1e-7  # a surface point closer to the centre than r·(1 − tol) is inside the ball
_FLAT = 1e-6  # |sin| of the dihedral deviation below which an edge counts as flat
_LEAF = 4  # faces per leaf of the hierarchy (at most)
_BRANCH = 2  # children per node
_DISK_LEVELS = 8  # the nodes of this many levels above the leaves get bounding disks too
_DISK_ONLY = 3  # and those of this many lowest levels are tested by their disks alone
_CHUNK = 1 << 14  # queries per breadth-first search (bounds the frontier's memory)
_SEED = 32  # every this many faces in space order is measured first
_OVERSHOOT = 0.001  # a face's first guess: this much above its nearby seeds' radii
_LOCAL = 8.0  # balls up to this many typical edges across shrink on their faces at once
_CROWD = 96  # a ball meeting more faces than this asks for its nearest point instead
_GROW = 1.5  # an empty guessed ball grows by this factor a round
_EDGE_GAIN = 5e-3  # an edge sample stops once it cannot raise its face's radius by more
_THREADED_SAMPLES = 4096  # samples from which the C shrinking runs on several threads


# --------------------------------------------------------------------------------------------
# face basics


def face_normals(V: FloatArray, F: IntArray) -> tuple[FloatArray, FloatArray]:
    """(unit outward normals (F,3), areas (F,)); a zero-area face has a zero normal."""
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    cross = np.cross(b - a, c - a)
    twice = np.linalg.norm(cross, axis=1)
    with np.errstate(all="ignore"):
        unit = np.where(twice[:, None] > 0, cross / twice[:, None], 0.0)
    return unit, 0.5 * twice


# --------------------------------------------------------------------------------------------
# overhangs


def overhang_mask(V: FloatArray, F: IntArray, max_overhang_deg: float) -> np.ndarray:
    """Faces whose outward normal is closer to −Z than 90° − max_overhang (F,) bool.

    The overhang angle of a face is measured from the vertical: a wall is 0°, a ceiling 90°.
    A face overhangs when that angle exceeds `max_overhang_deg`, i.e. when −n_z > sin(max);
    a face exactly at the limit (within 1e-9 in −n_z) is not an overhang. Faces lying on the
    bed plane — all three corners at the part's lowest z — are printed on the bed and never
    overhang; zero-area faces have no direction and never overhang."""
    F = np.asarray(F, dtype=np.int64)
    if F.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    V = np.asarray(V, dtype=np.float64)
    normal, _ = face_normals(V, F)
    limit = math.sin(math.radians(float(max_overhang_deg)))
    down = -normal[:, 2] > limit + 1e-9
    z = V[F, 2]  # (F,3)
    used_z = V[np.unique(F), 2]
    z_min = float(used_z.min())
    extent = float(used_z.max()) - z_min
    on_bed = (z <= z_min + 1e-9 * max(extent, abs(z_min), 1e-300)).all(axis=1)
    return down & ~on_bed


def overhang_area(V: FloatArray, F: IntArray, max_overhang_deg: float) -> float:
    """Total area of the `overhang_mask` faces (in the mesh's units squared)."""
    F = np.asarray(F, dtype=np.int64)
    if F.shape[0] == 0:
        return 0.0
    mask = overhang_mask(V, F, max_overhang_deg)
    _, area = face_normals(np.asarray(V, dtype=np.float64), F[mask])
    return float(area.sum())


# --------------------------------------------------------------------------------------------
# build volume


class BuildVolumeFit(NamedTuple):
    """`build_volume_fit`'s answer; unpacks as (fits_as_is, fits_in_some_orientation, R,
    impossible)."""

    fits_as_is: bool
    fits_in_some_orientation: bool
    #: a rotation R (3×3, det +1) under which `V @ R.T` fits (identity when it fits as is);
    #: None when no orientation tried fits
    orientation: np.ndarray | None
    #: proven not to fit in any orientation: the part's diameter exceeds the volume's diagonal
    #: (when False and nothing was found, an orientation outside the ones tried might fit)
    impossible: bool


_FIT_TOL = 1e-9  # relative slack on extents (a 250 mm part fits a 250 mm volume)
_TURN_DEG = 1.0  # step of the turns tried about each axis of each frame


def build_volume_fit(V: FloatArray, size_xyz: tuple[float, float, float]) -> BuildVolumeFit:
    """Whether the part (the points V) fits a build volume of `size_xyz` (x, y, z).

    As is: the axis-aligned extents are at most the size on every axis (relative slack 1e-9);
    the file's orientation is what a slicer loads, so that is the answer that matters.

    In some orientation: frames are tried in this order — the file's axes, the part's principal
    axes (PCA), then turns about each axis of either frame in 1° steps (a long part laid
    diagonally on the bed or up a face diagonal) — and each frame with every way of assigning
    its axes to the volume's axes (a fit exists for some assignment exactly when the sorted
    extents are at most the sorted sizes). The first fit found is returned as a rotation.
    Translation is free: only extents matter. When none fits, `impossible` says whether that
    is proven: the largest distance between two points of the part (a lower bound of its
    diameter, exact for boxes) exceeds the volume's space diagonal."""
    P = np.asarray(V, dtype=np.float64).reshape(-1, 3)
    size = np.asarray(size_xyz, dtype=np.float64).reshape(3)
    if P.shape[0] == 0:
        return BuildVolumeFit(True, True, np.eye(3), False)
    slack = size * (1 + _FIT_TOL) + 1e-12
    P = np.unique(P, axis=0)
    P = P - (P.min(axis=0) + P.max(axis=0)) / 2
    ext = P.max(axis=0) - P.min(axis=0)
    if (ext <= slack).all():
        return BuildVolumeFit(True, True, np.eye(3), False)
    frames = _candidate_frames(P)  # (R,3,3), rows: the frame's axes
    # a turn's second axis is another turn's first (90° on), and an extent does not change
    # with the direction's sign: the support is needed on the distinct directions only
    dirs = frames.reshape(-1, 3)
    lead = np.argmax(np.abs(dirs) > 1e-12, axis=1)
    canon = dirs * np.sign(dirs[np.arange(dirs.shape[0]), lead])[:, None]
    _, first, inverse = np.unique(
        np.round(canon, 12), axis=0, return_index=True, return_inverse=True
    )
    hi, lo, _, _ = _support(P, canon[first])
    extents = (hi - lo)[inverse.reshape(-1)].reshape(-1, 3)
    fits = (np.sort(extents, axis=1) <= np.sort(slack)).all(axis=1)
    hit = np.flatnonzero(fits)
    if hit.size:
        return BuildVolumeFit(False, True, _assign(frames[hit[0]], extents[hit[0]], slack), False)
    _, _, arg_hi, arg_lo = _support(P, canon[first], args=True)
    ends = np.unique(np.concatenate([arg_hi, arg_lo]))[:4096]
    E = P[ends]
    diameter = max(float(extents.max()), _max_distance(E))
    return BuildVolumeFit(False, False, None, diameter > float(np.linalg.norm(size)) * 1.000001)


def _support(P: FloatArray, dirs: FloatArray, args: bool = False) -> tuple[FloatArray, ...]:
    """Max and min of p·d over the points for each direction (bounded blocks of directions ×
    points, reduced along the contiguous axis); with `args`, also the points attaining them."""
    D = dirs.shape[0]
    hi, lo = np.full(D, -np.inf), np.full(D, np.inf)
    arg_hi, arg_lo = np.zeros(D, dtype=np.int64), np.zeros(D, dtype=np.int64)
    step = max(1, 4_000_000 // max(1, D))
    for start in range(0, P.shape[0], step):  # bounded blocks of points
        proj = dirs @ P[start : start + step].T  # (D, p)
        if args:
            i_hi, i_lo = proj.argmax(axis=1), proj.argmin(axis=1)
            v_hi, v_lo = proj[np.arange(D), i_hi], proj[np.arange(D), i_lo]
            up, down = v_hi > hi, v_lo < lo
            arg_hi[up], arg_lo[down] = i_hi[up] + start, i_lo[down] + start
            hi, lo = np.maximum(hi, v_hi), np.minimum(lo, v_lo)
        else:
            hi, lo = np.maximum(hi, proj.max(axis=1)), np.minimum(lo, proj.min(axis=1))
    return hi, lo, arg_hi, arg_lo


def _max_distance(E: FloatArray) -> float:
    """Largest distance between two of the points E (a few thousand at most)."""
    best = 0.0
    for start in range(0, E.shape[0], 512):  # bounded blocks of rows
        d2 = ((E[start : start + 512, None] - E[None]) ** 2).sum(axis=2)
        best = max(best, float(d2.max()))
    return math.sqrt(best)


def _assign(frame: FloatArray, extents: FloatArray, slack: FloatArray) -> FloatArray:
    """The rotation taking the frame's axes to volume axes so that each extent fits: the k-th
    smallest extent goes to the k-th smallest size; one axis reversed if needed for det +1."""
    R = np.zeros((3, 3))
    R[np.argsort(slack, kind="stable")] = frame[np.argsort(extents, kind="stable")]
    if np.linalg.det(R) < 0:
        R[2] = -R[2]
    return R


def _turns(axis: int, step_deg: float = _TURN_DEG) -> FloatArray:
    """Rotations about coordinate `axis` by 0 … 180° (exclusive) in `step_deg` steps."""
    angles = np.radians(np.arange(0.0, 180.0, step_deg))
    c, s = np.cos(angles), np.sin(angles)
    i, j = [k for k in range(3) if k != axis]
    m = np.zeros((angles.size, 3, 3))
    m[:, axis, axis] = 1.0
    m[:, i, i] = c
    m[:, i, j] = -s
    m[:, j, i] = s
    m[:, j, j] = c
    return m


def _candidate_frames(P: FloatArray) -> FloatArray:
    """The file's frame, the principal-axes frame, then each turned about its own axes."""
    cov = np.cov(P.T) if P.shape[0] > 1 else np.eye(3)
    _, vec = np.linalg.eigh(cov)
    pca = vec.T.copy()  # rows: principal axes
    if np.linalg.det(pca) < 0:
        pca[2] = -pca[2]
    frames = [np.eye(3)[None], pca[None]]
    for base in (np.eye(3), pca):
        for axis in range(3):
            frames.append(_turns(axis) @ base)  # turn about the frame's own axis
    return np.concatenate(frames)


# --------------------------------------------------------------------------------------------
# trapped cavities


class Cavity(NamedTuple):
    """A closed inner void: its faces (ids into F) and its volume (positive)."""

    faces: IntArray
    volume: float


def trapped_cavities(V: FloatArray, F: IntArray, crossing: IntArray | None = None) -> list[Cavity]:
    """Closed inner voids: shells wound inward (negative signed volume) that an outward shell
    encloses (the winding number around them is positive, so they are holes in solid
    material) and that are closed (every edge used once in each direction), so resin or powder
    cannot drain out of them. Shells are the edge-connected components of the faces; each
    cavity comes with its face ids and its volume (positive). Nesting is
    `meshcheck.core.nesting.plan` (the same nonzero-winding reasoning as MC403); shells that
    cross each other are not cavities. `crossing` (K, 2) are the shell pairs whose faces
    cross, as `nesting.plan` takes them (shell ids: the order of each shell's first face);
    by default the exact test, `self_intersecting_pairs` with the shells as groups — not
    nesting's own budgeted one, which gives up (and assumes a crossing) on shells of a few
    thousand faces."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    if F.shape[0] == 0:
        return []
    count, label = _shells(F)
    centre = (V.min(axis=0) + V.max(axis=0)) / 2
    a, b, c = (V[F[:, k]] - centre for k in range(3))
    terms = np.einsum("ij,ij->i", a, np.cross(b, c)) / 6.0
    volume = np.bincount(label, weights=terms, minlength=count)
    closed = _closed_shells(F, label, count)
    solid = closed & (volume != 0)
    if crossing is None:
        from meshcheck.core.self_intersections import self_intersecting_pairs

        crossing = self_intersecting_pairs(V, F, group=label) if count > 1 else None
    plan = nesting.plan(V, F, label, volume, solid, crossing)
    cavity = solid & (volume < 0) & (plan.winding_around > 0) & ~plan.frozen & ~plan.flip
    order = np.argsort(label, kind="stable")
    bounds = np.searchsorted(label[order], np.arange(count + 1))
    return [
        Cavity(order[bounds[k] : bounds[k + 1]], float(-volume[k])) for k in np.flatnonzero(cavity)
    ]


def _shells(F: IntArray) -> tuple[int, IntArray]:
    """Edge-connected face components: (count, label per face, 0 … count − 1 in order of
    their first face). Union–find over whole arrays: every round hooks the larger root of
    each joined pair onto the smaller, then jumps pointers to the roots; the number of rounds
    grows with the logarithm of the component size, not with the number of faces."""
    first, twin, _ = _half_edge_twins(F)
    ok = twin >= 0
    fa, fb = first[ok] // 3, twin[ok] // 3
    parent = np.arange(F.shape[0])
    for _ in range(F.shape[0] + 1):  # bounded rounds; ends long before
        ra, rb = parent[fa], parent[fb]
        differ = ra != rb
        if not differ.any():
            break
        ra, rb = ra[differ], rb[differ]
        np.minimum.at(parent, np.maximum(ra, rb), np.minimum(ra, rb))
        while True:  # pointer jumping: rounds of halving the paths
            up = parent[parent]
            if np.array_equal(up, parent):
                break
            parent = up
        fa, fb = fa[differ], fb[differ]
    roots, label = np.unique(parent, return_inverse=True)
    return int(roots.size), label.reshape(-1).astype(np.int64)


def _closed_shells(F: IntArray, label: IntArray, count: int) -> np.ndarray:
    """Per shell: every half-edge has exactly one reversed twin (closed, consistently wound)."""
    _, twin, unique = _half_edge_twins(F)
    bad_face = np.zeros(F.shape[0], dtype=bool)
    bad = (twin < 0) | ~unique
    np.logical_or.at(bad_face, np.arange(3 * F.shape[0])[bad] // 3, True)
    open_shell = np.bincount(label, weights=bad_face.astype(np.float64), minlength=count) > 0
    return ~open_shell


def _half_edge_twins(F: IntArray) -> tuple[IntArray, IntArray, np.ndarray]:
    """For half-edge h = 3·f + k (corner k → k+1 of face f): (h, twin, unique) where twin is
    the one half-edge running the other way (−1 when there is none or several) and unique says
    no other half-edge runs the same way. From the check's one edge sort (`topology`): a twin
    exists exactly on an edge of two half-edges running opposite ways."""
    from meshcheck.core import topology

    n = F.shape[0]
    table = topology.edge_table(F, int(F.max(initial=-1)) + 1)
    h_edge = table.half_edge_edge
    way = (F.reshape(-1) < F[:, [1, 2, 0]].reshape(-1)).astype(np.int64)
    per_way = np.bincount(2 * h_edge + way, minlength=2 * table.edge_count.size)
    unique = per_way[2 * h_edge + way] == 1
    twin = np.full(3 * n, -1, dtype=np.int64)
    opposite = ~table.same_way
    twin[table.h1[opposite]] = table.h2[opposite]
    twin[table.h2[opposite]] = table.h1[opposite]
    return np.arange(3 * n), twin, unique


# --------------------------------------------------------------------------------------------
# wall thickness


def wall_thickness(V: FloatArray, F: IntArray, limit: float | None = None) -> FloatArray:
    """Per face: the diameter of the largest inscribed ball touching it (F,) float64, sampled
    at the face's centroid and at the midpoints of its edges that are not convex (see the
    module docstring). NaN for zero-area faces. The mesh should be closed and wound outward;
    on an open mesh a ball can escape through a hole and reads the bounding-box scale.

    `limit`: no ball grows beyond this diameter, and faces at least that thick read `limit`
    (exact below it). A print check only asks whether walls are thinner than a minimum, and
    large balls are the slow ones: a ball filling a round solid (a ball bearing) is about
    equally near every face, so verifying it costs a pass over all of them; with a limit of a
    few millimetres no ball gets there."""
    return _wall(V, F, limit)[0]


def thin_wall_area(
    V: FloatArray, F: IntArray, min_wall: float, thickness: FloatArray | None = None
) -> float:
    """Area of the faces whose wall thickness is below `min_wall` (NaN faces not counted);
    pass `thickness` from `wall_thickness` to avoid measuring twice. Measured with the limit
    just above `min_wall`: thicker faces only need to be known to be thicker."""
    F = np.asarray(F, dtype=np.int64)
    if thickness is None:
        t = wall_thickness(V, F, limit=float(min_wall) * (1 + 1e-6))
    else:
        t = np.asarray(thickness, dtype=np.float64)
    _, area = face_normals(np.asarray(V, dtype=np.float64), F)
    with np.errstate(invalid="ignore"):
        return float(area[t < min_wall].sum())


class _Hierarchy:
    """Exact nearest points on the triangles: a bounding-volume hierarchy searched
    breadth-first for many queries at once (whole arrays, no per-query loop)."""

    def __init__(self, P: FloatArray, F: IntArray) -> None:
        self.a, self.b, self.c = (np.ascontiguousarray(P[F[:, k]]) for k in range(3))
        n = F.shape[0]
        self.centre = (self.a + self.b + self.c) / 3.0
        self.radius = np.sqrt(
            np.maximum.reduce(
                [((x - self.centre) ** 2).sum(axis=1) for x in (self.a, self.b, self.c)]
            )
        )
        self.radius *= 1.0 + 1e-9  # rounding: the disk must hold the corners
        cross = np.cross(self.b - self.a, self.c - self.a)
        twice = np.linalg.norm(cross, axis=1)
        self.unit = np.where(twice[:, None] > 0, cross / np.maximum(twice, 1e-300)[:, None], 0.0)
        # top-down median splits, all nodes of a depth at once: node j of depth d holds the
        # faces at positions [j·n/2^d, (j+1)·n/2^d) of the order, split at its middle along
        # the longest side of its centroids' box (so the ranges of a depth nest in the last)
        depth = max(0, math.ceil(math.log2(max(n / _LEAF, 1.0))))
        order = np.arange(n)
        for d in range(depth):  # bounded: the depth of the tree, one sort per depth
            begin = (np.arange(1 << d, dtype=np.int64) * n) >> d
            node = np.repeat(np.arange(1 << d), np.diff(np.r_[begin, n]))
            cc = self.centre[order]
            low = np.minimum.reduceat(cc, begin)
            side = np.maximum.reduceat(cc, begin) - low
            axis = side.argmax(axis=1)
            span = np.maximum(side[np.arange(begin.size), axis], 1e-300)
            pick = axis[node]
            # one sort: the node, then the place along its axis as a fraction in [0, 0.5]
            frac = (cc[np.arange(n), pick] - low[node, pick]) / span[node]
            order = order[np.argsort(node + 0.5 * frac, kind="stable")]
        self.order = order  # faces in space order: neighbours in the order are near
        begin = (np.arange(1 << depth, dtype=np.int64) * n) >> depth
        count = np.diff(np.r_[begin, n])
        slot = np.minimum(np.arange(_LEAF)[None, :], count[:, None] - 1)
        self.leaf_faces = order[begin[:, None] + slot]  # short leaves repeat a face
        f_lo = np.minimum(np.minimum(self.a, self.b), self.c)
        f_hi = np.maximum(np.maximum(self.a, self.b), self.c)
        lo, hi = f_lo[self.leaf_faces].min(axis=1), f_hi[self.leaf_faces].max(axis=1)
        self._order = order
        self._area_normal = np.cross(self.b - self.a, self.c - self.a)[order]
        self._proj = np.stack([self.a[order], self.b[order], self.c[order]], axis=1)
        self._proj9 = self._proj.reshape(n, 9)
        self._corner_sum = self._proj.sum(axis=1)
        self.levels = [(lo, hi, *self._disks(begin))]  # leaves first, then up to the root
        for d in range(depth - 1, -1, -1):  # bounded: the depth of the tree
            lo = lo.reshape(-1, 2, 3).min(axis=1)
            hi = hi.reshape(-1, 2, 3).max(axis=1)
            begin = (np.arange(1 << d, dtype=np.int64) * n) >> d
            if depth - d <= _DISK_LEVELS:
                self.levels.append((lo, hi, *self._disks(begin)))
            else:  # large nodes are curved, their disks thick: boxes only
                frame = np.zeros((begin.size, 6))
                self.levels.append((lo, hi, frame, np.full((begin.size, 2), np.inf)))
        del self._proj, self._proj9, self._corner_sum, self._area_normal
        self.packed = [np.concatenate([lo, hi, f, z], axis=1) for lo, hi, f, z in self.levels]
        # the same levels in one array for the C search (`_ckernels.bvh_frontier`)
        self._flat = np.ascontiguousarray(np.concatenate(self.packed))
        self._starts = np.r_[0, np.cumsum([p.shape[0] for p in self.packed])].astype(np.int64)
        self._corners: FloatArray | None = None

    def search_arrays(self) -> tuple[FloatArray | IntArray, ...]:
        """The hierarchy as the C kernels read it: levels packed, their starts, the leaves'
        faces, the faces' disks (centre, axis, radius) and corners (F, 9)."""
        if self._corners is None:
            self._corners = np.ascontiguousarray(np.concatenate([self.a, self.b, self.c], 1))
        leaves = np.ascontiguousarray(self.leaf_faces, dtype=np.int64)
        return (self._flat, self._starts, leaves, self.centre, self.unit, self.radius,
                self._corners)  # fmt: skip

    def _disks(self, begin: IntArray) -> tuple[FloatArray, FloatArray]:
        """Per node of a depth (the faces from each `begin` to the next, in space order): a
        bounding disk — centre o, unit axis n (the faces' mean normal), radius ρ across the
        axis and half-thickness τ along it — as (count, 6) [o, n] and (count, 2) [τ, ρ]. The
        box of a tilted, nearly flat patch is mostly empty space; the disk is thin, so a ball
        tangent to the surface beside the patch is pruned by it instead of searching it.
        The C kernel (`_ckernels.bvh_disks`) gives the same bits; this is its reference."""
        compiled = _c_kernel("bvh_disks")
        if compiled is not None:
            frame, size = np.empty((begin.size, 6)), np.empty((begin.size, 2))
            sums = self._corner_sum
            compiled(self._proj9, sums, self._area_normal, begin.astype(np.int64), frame, size)
            return frame, size
        total = self._order.shape[0]
        node = np.repeat(np.arange(begin.size), np.diff(np.r_[begin, total]))
        corners = np.add.reduceat(self._corner_sum, begin)
        members = np.diff(np.r_[begin, total]).astype(np.float64)
        centre = corners / (3.0 * members[:, None])
        summed = np.add.reduceat(self._area_normal, begin)
        length = np.linalg.norm(summed, axis=1)
        unit = np.where(length[:, None] > 0, summed / np.maximum(length, 1e-300)[:, None], 0.0)
        unit[length <= 0] = [0.0, 0.0, 1.0]
        rel = self._proj - centre[node][:, None, :]  # (F,3,3): corners about the centre
        axial = np.einsum("lkj,lj->lk", rel, unit[node])
        lateral2 = np.maximum((rel * rel).sum(axis=2) - axial * axial, 0.0)
        size = np.empty((begin.size, 2))
        size[:, 0] = np.maximum.reduceat(np.abs(axial).max(axis=1), begin)
        size[:, 1] = np.sqrt(np.maximum.reduceat(lateral2.max(axis=1), begin))
        size *= 1.0 + 1e-12  # rounding: the disk must hold its corners
        return np.concatenate([centre, unit], axis=1), size

    def nearest(self, C: FloatArray, within: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(closest surface points (Q,3), squared distances (Q,)) for the query points C whose
        nearest surface point is closer than `within` (Q,); inf distance (and NaN point)
        where none is."""
        q = np.full(C.shape, np.nan)
        d2 = np.full(C.shape[0], np.inf)
        for start in range(0, C.shape[0], _CHUNK):  # bounded batches of queries
            part = slice(start, start + _CHUNK)
            q[part], d2[part] = self._nearest(C[part], within[part] ** 2)
        return q, d2

    def candidates(self, C: FloatArray, within: FloatArray) -> tuple[IntArray, IntArray]:
        """(query, face) pairs, sorted by query, holding every face closer to the query point
        C[query] than `within[query]` (and some a little farther: bounding spheres)."""
        parts_q, parts_f = [], []
        for start in range(0, C.shape[0], _CHUNK // 4):  # bounded batches of queries
            part = slice(start, start + _CHUNK // 4)
            qi, faces, _ = self._frontier(C[part], within[part] ** 2, tighten=False)
            parts_q.append(qi + start)
            parts_f.append(faces)
        if not parts_q:
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        return np.concatenate(parts_q), np.concatenate(parts_f)

    def _nearest(self, C: FloatArray, limit2: FloatArray) -> tuple[FloatArray, FloatArray]:
        nq = C.shape[0]
        q = np.full(C.shape, np.nan)
        d2 = np.full(nq, np.inf)
        qi, faces, _ = self._frontier(C, limit2, tighten=True)
        if qi.size == 0:
            return q, d2
        pts = C[qi]
        x = _closest_on_triangles(pts, self.a[faces], self.b[faces], self.c[faces])
        dist = ((x - pts) ** 2).sum(axis=1)
        first = _first_minimum(qi, dist)
        first = first[dist[first] < limit2[qi[first]]]
        q[qi[first]], d2[qi[first]] = x[first], dist[first]
        return q, d2

    def _compiled_frontier(
        self, search: object, C: FloatArray, limit2: FloatArray, tighten: bool
    ) -> tuple[IntArray, IntArray]:
        """`_frontier`'s pairs from the C search (one thread: the pairs of a batch can run
        to tens of millions, and two halves joined would hold them twice)."""
        raw_q, raw_f = search(  # type: ignore[operator]
            self._flat, self._starts, np.ascontiguousarray(self.leaf_faces, dtype=np.int64),
            self.centre, self.unit, self.radius, np.ascontiguousarray(C, dtype=np.float64),
            np.ascontiguousarray(limit2, dtype=np.float64), int(tighten), _DISK_ONLY,
            _DISK_LEVELS,
        )  # fmt: skip
        return np.frombuffer(raw_q, dtype=np.int64), np.frombuffer(raw_f, dtype=np.int64)

    def _frontier(
        self, C: FloatArray, limit2: FloatArray, tighten: bool
    ) -> tuple[IntArray, IntArray, FloatArray]:
        """Breadth-first search: the (query, face) pairs, sorted by query, that may hold a
        point closer than √limit2 — and with `tighten`, closer than the nearest point: the
        bound drops to the farthest corner of any box on the frontier (every box holds a
        face, all of it that close). The C kernel (`_ckernels.bvh_frontier`) runs the same
        search query by query and gives the same pairs in the same order; this numpy search
        is its reference (and the path where no compiler was available)."""
        compiled = _c_kernel("bvh_frontier")
        if compiled is not None:
            qi, faces = self._compiled_frontier(compiled, C, limit2, tighten)
            return qi, faces, limit2
        nq = C.shape[0]
        bound = limit2.copy()  # squared upper bound of each query's answer
        top = self.levels[-1][0].shape[0]
        qi = np.repeat(np.arange(nq), top)
        node = np.tile(np.arange(top), nq)
        for depth in range(len(self.levels) - 1, -1, -1):  # top level to the leaves
            c = C[qi]
            g = self.packed[depth][node]  # one gather: box, disk centre and axis, τ, ρ
            lo, hi = g[:, 0:3], g[:, 3:6]
            if depth >= _DISK_ONLY:  # small nodes: the disk alone is nearly as tight
                near = (np.maximum(lo - c, 0.0) + np.maximum(c - hi, 0.0)) ** 2
                near2 = near.sum(axis=1)
            else:
                near2 = np.zeros(qi.size)
            if depth <= _DISK_LEVELS:
                rel = c - g[:, 6:9]
                axial = np.einsum("ij,ij->i", rel, g[:, 9:12])
                side = np.einsum("ij,ij->i", rel, rel) - axial * axial
                gap_a = np.maximum(np.abs(axial) - g[:, 12], 0.0)
                gap_l = np.maximum(np.sqrt(np.maximum(side, 0.0)) - g[:, 13], 0.0)
                near2 = np.maximum(near2, gap_a * gap_a + gap_l * gap_l)
            keep = near2 <= bound[qi]
            qi, node, c = qi[keep], node[keep], c[keep]
            if qi.size == 0:
                break
            if tighten:
                lo, hi = lo[keep], hi[keep]
                far = np.maximum(np.abs(c - lo), np.abs(c - hi))
                far2 = (far * far).sum(axis=1)  # every point of the box is this close
                starts = np.flatnonzero(np.r_[True, qi[1:] != qi[:-1]])
                owner = qi[starts]
                bound[owner] = np.minimum(bound[owner], np.minimum.reduceat(far2, starts))
                keep = near2[keep] <= bound[qi]
                qi, node = qi[keep], node[keep]
            if depth:
                qi = np.repeat(qi, _BRANCH)
                node = (node[:, None] * _BRANCH + np.arange(_BRANCH)).reshape(-1)
        if qi.size == 0:
            return qi, qi, bound
        faces = self.leaf_faces[node].reshape(-1)
        qi = np.repeat(qi, _LEAF)
        # a face is a disk of zero thickness about its centroid: one lying beyond the bound
        # (its plane too far, or the point too far beside it) cannot hold the answer
        rel = C[qi] - self.centre[faces]
        axial = np.einsum("ij,ij->i", rel, self.unit[faces])
        lateral = np.sqrt(np.maximum(np.einsum("ij,ij->i", rel, rel) - axial * axial, 0.0))
        beside = np.maximum(lateral - self.radius[faces], 0.0)
        keep = axial * axial + beside * beside <= bound[qi] * (1.0 + 1e-9)
        return qi[keep], faces[keep], bound


def _c_kernel(name: str):  # type: ignore[no-untyped-def]
    """The C kernel `name` of the hierarchy (`bvh_frontier`, `bvh_shrink`), or None on the
    numpy path (MESHCHECK_KERNELS=numpy, or no C build)."""
    from meshcheck.core import kernels

    if not kernels.wanted(kernels.MIN_ELEMENTS_C):
        return None
    import importlib

    return getattr(importlib.import_module("meshcheck.core._ckernels"), name)


def _first_minimum(group: IntArray, value: FloatArray) -> IntArray:
    """For rows sorted by `group`: the index of each group's first smallest value."""
    cut = np.r_[True, group[1:] != group[:-1]]
    starts = np.flatnonzero(cut)
    best = np.minimum.reduceat(value, starts)
    label = np.cumsum(cut) - 1
    at_best = np.flatnonzero(value == best[label])
    return at_best[np.r_[True, label[at_best][1:] != label[at_best][:-1]]]


def _closest_on_triangles(p: FloatArray, a: FloatArray, b: FloatArray, c: FloatArray) -> FloatArray:
    """Closest point of triangle (a, b, c) to p, row by row (Voronoi regions of the triangle's
    vertices, edges and interior, decided by dot products; zero-area triangles: an edge or a
    vertex)."""
    with np.errstate(all="ignore"):
        ab, ac = b - a, c - a
        ap, bp, cp = p - a, p - b, p - c
        d1 = np.einsum("ij,ij->i", ab, ap)
        d2 = np.einsum("ij,ij->i", ac, ap)
        d3 = np.einsum("ij,ij->i", ab, bp)
        d4 = np.einsum("ij,ij->i", ac, bp)
        d5 = np.einsum("ij,ij->i", ab, cp)
        d6 = np.einsum("ij,ij->i", ac, cp)
        va = d3 * d6 - d5 * d4
        vb = d5 * d2 - d1 * d6
        vc = d1 * d4 - d3 * d2
        # weights (v, w) of ab and ac, region by region; the first true condition wins
        in_a = (d1 <= 0) & (d2 <= 0)
        in_b = (d3 >= 0) & (d4 <= d3)
        in_ab = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
        in_c = (d6 >= 0) & (d5 <= d6)
        in_ac = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
        in_bc = (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0)
        t_ab = d1 / (d1 - d3)
        t_ac = d2 / (d2 - d6)
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        den = va + vb + vc
        conds = [in_a, in_b, in_ab, in_c, in_ac, in_bc]
        v = np.select(conds, [0.0, 1.0, t_ab, 0.0, 0.0, 1.0 - t_bc], vb / den)
        w = np.select(conds, [0.0, 0.0, 0.0, 1.0, t_ac, t_bc], vc / den)
        bad = ~np.isfinite(v) | ~np.isfinite(w)
        v[bad] = 0.0
        w[bad] = 0.0
        return a + v[:, None] * ab + w[:, None] * ac


def _shrink(
    surface: _Hierarchy,
    p: FloatArray,
    n: FloatArray,
    r: FloatArray,
    upper: np.ndarray,
    floor: FloatArray,
    cap: float,
    local: float,
    done: np.ndarray | None = None,
    order: IntArray | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Inscribed-ball radii at points p with outward unit normals n, starting from radii r
    that are upper bounds where `upper` says so and guesses elsewhere.

    A round looks at each ball p − r·n, radius r. A surface point inside shrinks it to the
    ball through that point (an upper bound from then on). An empty ball that is an upper
    bound is the answer; an empty guess doubles (up to `cap`, half the bounding-box diagonal,
    where it stops): starting from a guess near the answer keeps the balls small, where the
    search is cheap, instead of starting from the largest ball and passing through the middle
    of the part. A ball of radius at most `local` collects every face it meets at once and
    shrinks on those alone until none is inside — exact, since every smaller ball tangent at
    the same point lies inside it; a larger ball asks for its nearest surface point, one
    shrink a round. A sample also stops once it is an upper bound at most `floor` (it can no
    longer matter). Returns (radii, contact points: the last surface point that bounded each
    ball, NaN where none did). Samples marked `done` are returned as given (at most `cap`).

    The C kernel (`_ckernels.bvh_shrink`) runs the same rounds sample by sample, each a
    depth-first search for the nearest point inside the ball (of equally near points the
    first in the hierarchy's leaf order, as here), on a few threads for many samples; this
    numpy loop is its reference (and the path where no compiler was available). `order`, the
    samples in space order, lets the kernel's neighbouring samples share one search; it
    changes no answer (and the numpy loop, all samples at once, has no use for it)."""
    compiled = _c_kernel("bvh_shrink")
    if compiled is not None:
        if order is None:
            return _compiled_shrink(compiled, surface, p, n, r, upper, floor, cap, local, done)
        done_o = None if done is None else done[order]
        r_o, q_o = _compiled_shrink(
            compiled, surface, p[order], n[order], r[order], upper[order], floor[order], cap,
            local, done_o,
        )  # fmt: skip
        radius, contact = np.empty_like(r_o), np.empty_like(q_o)
        radius[order], contact[order] = r_o, q_o
        return radius, contact
    r = np.minimum(r, cap)
    upper = upper | (r >= cap)
    contact = np.full(p.shape, np.nan)
    finished = upper & (r <= floor)
    if done is not None:  # measured already
        finished |= done
    active = np.flatnonzero(~finished)
    for _ in range(_ROUNDS):  # bounded rounds, all active samples at once
        if active.size == 0:
            break
        small = active[r[active] <= local]
        big = active[r[active] > local]
        settled = np.zeros(0, dtype=np.int64)
        empty = np.zeros(0, dtype=np.int64)
        if small.size:
            settled, empty, crowded = _shrink_on_candidates(surface, p, n, r, contact, small)
            upper[settled] = True
            big = np.sort(np.concatenate([big, crowded]))
        if big.size:
            pa, na, ra = p[big], n[big], r[big]
            q, _ = surface.nearest(pa - ra[:, None] * na, ra * (1.0 - _REL_TOL))
            w = pa - q
            with np.errstate(all="ignore"):
                new = (w * w).sum(axis=1) / (2.0 * (na * w).sum(axis=1))
            found = np.isfinite(q[:, 0])
            shrink = found & np.isfinite(new) & (new >= 0) & (new < ra)
            idx = big[shrink]
            r[idx], contact[idx], upper[idx] = new[shrink], q[shrink], True
            empty = np.concatenate([empty, big[~found]])
            moved = idx[r[idx] > floor[idx]]  # shrunk: look again
        else:
            moved = np.zeros(0, dtype=np.int64)
        grow = empty[~upper[empty]]  # an empty upper bound is the answer; a guess grows
        r[grow] = np.minimum(_GROW * r[grow], cap)
        upper[grow[r[grow] >= cap]] = True
        active = np.sort(np.concatenate([moved, grow]))
    return r, contact


def _compiled_shrink(
    kernel: object,
    surface: _Hierarchy,
    p: FloatArray,
    n: FloatArray,
    r: FloatArray,
    upper: np.ndarray,
    floor: FloatArray,
    cap: float,
    local: float,
    done: np.ndarray | None,
) -> tuple[FloatArray, FloatArray]:
    """`_shrink` through the C kernel; the samples are independent, so big batches are cut
    into a few ranges run on threads (the kernel releases the GIL), with the same answer."""
    count = p.shape[0]
    p, n = np.ascontiguousarray(p, np.float64), np.ascontiguousarray(n, np.float64)
    r = np.ascontiguousarray(r, np.float64)
    upper = np.ascontiguousarray(upper, np.bool_)
    floor = np.ascontiguousarray(floor, np.float64)
    done = np.zeros(count, np.bool_) if done is None else np.ascontiguousarray(done, np.bool_)
    radius, contact = np.empty(count), np.empty((count, 3))
    tree = surface.search_arrays()

    def run(begin: int, end: int) -> None:
        part = slice(begin, end)
        kernel(  # type: ignore[operator]
            *tree, p[part], n[part], r[part], upper[part], floor[part], done[part], float(cap),
            _ROUNDS, _GROW, _REL_TOL, _DISK_ONLY, _DISK_LEVELS, float(local), _CROWD, radius[part],
            contact[part],
        )  # fmt: skip

    from meshcheck.core import kernels

    workers = kernels.worker_threads() if count >= _THREADED_SAMPLES else 1
    if workers == 1:
        run(0, count)
    else:
        from concurrent.futures import ThreadPoolExecutor

        # many more ranges than threads: the balls' costs differ from place to place
        cuts = np.linspace(0, count, 8 * workers + 1).astype(np.int64)
        with ThreadPoolExecutor(workers) as pool:
            list(pool.map(run, cuts[:-1], cuts[1:]))
    return radius, contact


def _shrink_on_candidates(
    surface: _Hierarchy,
    p: FloatArray,
    n: FloatArray,
    r: FloatArray,
    contact: FloatArray,
    which: IntArray,
) -> tuple[IntArray, IntArray, IntArray]:
    """Shrink the balls `which` (updating r and contact in place) on the faces each meets,
    collected once: returns (samples that shrank, now exact; samples whose ball was empty;
    crowded samples, left alone: their ball meets more than _CROWD faces — it reaches deep
    into the surface, where one nearest point shrinks it more cheaply than all of them)."""
    qi, faces = surface.candidates(p[which] - r[which][:, None] * n[which], r[which])
    crowded = np.bincount(qi, minlength=which.size) > _CROWD
    keep = ~crowded[qi]
    qi, faces = qi[keep], faces[keep]
    sample = which[qi]
    touched = np.zeros(which.size, dtype=bool)
    live = np.ones(qi.size, dtype=bool)
    for _ in range(_ROUNDS):  # bounded rounds on the fixed candidate lists
        rows = np.flatnonzero(live)
        if rows.size == 0:
            break
        s_of = sample[rows]
        centre = p[s_of] - r[s_of][:, None] * n[s_of]
        f = faces[rows]
        x = _closest_on_triangles(centre, surface.a[f], surface.b[f], surface.c[f])
        dist = ((x - centre) ** 2).sum(axis=1)
        within = dist < (r[s_of] * (1.0 - _REL_TOL)) ** 2
        # balls tangent at the same point are nested: a face outside this ball is outside
        # every smaller one, so only the faces inside are looked at again
        live[rows[~within]] = False
        rows, s_of, dist, x = rows[within], s_of[within], dist[within], x[within]
        if rows.size == 0:
            break
        best = _first_minimum(qi[rows], dist)
        s_best = s_of[best]
        inside = np.ones(best.size, dtype=bool)
        w = p[s_best] - x[best]
        with np.errstate(all="ignore"):
            new = (w * w).sum(axis=1) / (2.0 * (n[s_best] * w).sum(axis=1))
        shrink = inside & np.isfinite(new) & (new >= 0) & (new < r[s_best])
        hit = s_best[shrink]
        r[hit], contact[hit] = new[shrink], x[best][shrink]
        touched[qi[rows][best][shrink]] = True
        going = np.zeros(which.size, dtype=bool)
        going[qi[rows][best][shrink]] = True
        live &= going[qi]
    return which[touched & ~crowded], which[~touched & ~crowded], which[crowded]


def _wall(V: FloatArray, F: IntArray, limit: float | None) -> tuple[FloatArray, FloatArray]:
    """(thickness per face, contact point of each face's centroid ball)."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    nf = F.shape[0]
    if nf == 0:
        return np.zeros(0), np.zeros((0, 3))
    used = np.zeros(V.shape[0], dtype=bool)
    used[F] = True
    lo, hi = V[used].min(axis=0), V[used].max(axis=0)
    P = V - (lo + hi) / 2  # about the box centre: precision far from the origin
    cap = 0.5 * float(np.linalg.norm(hi - lo))
    if limit is not None:  # the largest radius looked for
        cap = min(cap, 0.5 * float(limit))
    normal, area = face_normals(P, F)
    good = area > 0
    surface = _Hierarchy(P, F)

    # 1. centroids: first every _SEED-th face in space order, growing a guessed ball
    # from the typical edge length; then every face from a guess a little above the largest
    # of its nearby seeds' radii: usually one round finds a point inside (an upper bound,
    # near the answer) and the next confirms the ball empty
    centroid = (surface.a + surface.b + surface.c) / 3.0
    edge = np.sqrt(((surface.b - surface.a) ** 2).sum(axis=1))
    guess = max(float(np.median(edge)), 1e-12 * cap)
    seeds = surface.order[::_SEED]
    r_seed, q_seed = _shrink(
        surface,
        centroid[seeds],
        normal[seeds],
        np.full(seeds.size, guess),
        ~good[seeds],
        np.zeros(seeds.size),
        cap,
        _LOCAL * guess,
    )
    rank = np.empty(nf, dtype=np.int64)
    rank[surface.order] = np.arange(nf)
    k = rank // _SEED
    near = np.maximum.reduce([r_seed[np.clip(k + d, 0, seeds.size - 1)] for d in (-1, 0, 1)])
    start = np.where(good, near * (1.0 + _OVERSHOOT), 0.0)
    upper = ~good
    start[seeds] = r_seed  # measured already
    upper[seeds] = True
    done = np.zeros(nf, dtype=bool)
    done[seeds] = True
    r_c, q_c = _shrink(
        surface, centroid, normal, start, upper, np.zeros(nf), cap, _LOCAL * guess, done,
        surface.order,
    )  # fmt: skip
    q_c[seeds] = q_seed
    r_c = np.where(good, r_c, 0.0)

    # 2. edge midpoints, except on strictly convex edges (r = 0 there). Instances with the
    # same edge and the same tangent plane (coplanar neighbours) share one ball.
    h, twin, _ = _half_edge_twins(F)
    f_of, k_of = h // 3, h % 3
    start = P[F[f_of, k_of]]
    has_twin = twin >= 0
    g_of = np.where(has_twin, twin // 3, f_of)
    opposite = P[F[g_of, (twin % 3 + 2) % 3]]
    rise = np.einsum("ij,ij->i", normal[f_of], opposite - start)
    reach = np.linalg.norm(opposite - start, axis=1)
    convex = has_twin & (rise < -_FLAT * reach)
    v0, v1 = F.reshape(-1), np.roll(F, -1, axis=1).reshape(-1)
    pick = np.flatnonzero(~convex & good[f_of])
    thickness_r = r_c.copy()
    if pick.size:
        face = f_of[pick]
        # a picked half-edge and its twin on a face of the same tangent plane share a ball,
        # held by the first of the two
        plane = np.round(normal * 1e6).astype(np.int64)
        partner = twin[pick]
        picked = np.zeros(3 * nf, dtype=bool)
        picked[pick] = True
        shared = partner >= 0
        shared[shared] = picked[partner[shared]] & (
            plane[face[shared]] == plane[partner[shared] // 3]
        ).all(axis=1)
        held_by = np.where(shared, np.minimum(pick, partner), pick)
        _, group = np.unique(held_by, return_inverse=True)
        group = group.reshape(-1)
        first = np.flatnonzero(held_by == pick)  # each group's holder, in group order
        ng = first.size
        ps = (P[v0[pick[first]]] + P[v1[pick[first]]]) / 2
        ns = normal[face[first]]
        # upper bound: the ball through each member face's centroid contact point
        w = ps[group] - q_c[face]
        with np.errstate(all="ignore"):
            through = (w * w).sum(axis=1) / (2.0 * (ns[group] * w).sum(axis=1))
        through = np.where(np.isfinite(through) & (through >= 0), through, np.inf)
        bound = np.full(ng, np.inf)
        np.minimum.at(bound, group, through)
        floor = np.full(ng, np.inf)
        np.minimum.at(floor, group, r_c[face])
        # a bound far above the floor would start the ball deep in the part: guess instead
        upper = bound <= 2.0 * floor
        start = np.where(upper, bound, floor)
        stop = floor * (1 + _EDGE_GAIN)
        r_s, _ = _shrink(surface, ps, ns, start, upper, stop, cap, _LOCAL * guess)
        # a sample stopped at `stop` holds only an upper bound there: it raises nothing
        r_s = np.where(r_s > stop, r_s, 0.0)
        np.maximum.at(thickness_r, face, r_s[group])
    return np.where(good, 2.0 * thickness_r, np.nan), q_c


# --------------------------------------------------------------------------------------------
# one file's print readiness, as the checks and the stats read it


#: walls are measured exactly up to this many times the minimum wall; thicker ones read it
THICKNESS_REACH = 4.0


class PrintReadiness(NamedTuple):
    """What `print_readiness` found, lengths in millimetres; a part that is not a clean solid
    (open, crossing itself, wound inconsistently) has no thickness, overhangs or cavities."""

    solid: bool
    #: per face, the wall thickness (`wall_thickness`, exact below THICKNESS_REACH · min wall)
    thickness: FloatArray | None
    #: faces thinner than the min wall, and those thinner than the unprintable wall
    thin_faces: IntArray
    unprintable_faces: IntArray
    thin_wall_area: float | None
    overhang_faces: IntArray
    overhang_area: float | None
    fit: BuildVolumeFit | None
    cavities: list[Cavity]
    #: the part's extents (x, y, z) as placed, when the build volume was judged
    extent: FloatArray | None = None

    @property
    def min_wall_thickness(self) -> float | None:
        """The thinnest wall over the faces (NaN faces, zero-area, left out)."""
        if self.thickness is None or not np.isfinite(self.thickness).any():
            return None
        return float(np.nanmin(self.thickness))


def print_readiness(V: FloatArray, F: IntArray, profile: object, solid: bool) -> PrintReadiness:
    """Hold the part (V in millimetres, F its triangles) to a `meshcheck.printers` profile.

    The build volume is judged on any part (only its points matter); thickness, overhangs
    and cavities need a clean solid (`solid`: closed, consistently wound, not crossing
    itself), since a ball escapes through a hole and a normal of a mis-wound face points
    into the part."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    none = np.zeros(0, dtype=np.int64)
    min_wall = getattr(profile, "min_wall", None)
    unprintable = getattr(profile, "unprintable_wall", None)
    max_overhang = getattr(profile, "max_overhang", None)
    volume = getattr(profile, "build_volume", None)
    fit = extent = None
    if volume is not None and len(F):
        mask = np.zeros(V.shape[0], dtype=bool)
        mask[F] = True
        used = V[mask]
        fit, extent = build_volume_fit(used, volume), used.max(axis=0) - used.min(axis=0)
    if not solid or len(F) == 0:
        return PrintReadiness(False, None, none, none, None, none, None, fit, [], extent)
    _, area = face_normals(V, F)
    thickness = None
    thin = unprintable_faces = none
    thin_area = None
    if min_wall is not None:
        thickness = wall_thickness(V, F, limit=float(min_wall) * THICKNESS_REACH)
        with np.errstate(invalid="ignore"):
            thin = np.flatnonzero(thickness < min_wall)
            if unprintable is not None:
                unprintable_faces = np.flatnonzero(thickness < unprintable)
        thin_area = float(area[thin].sum())
    overhang = none
    overhang_total = None
    if max_overhang is not None:
        overhang = np.flatnonzero(overhang_mask(V, F, max_overhang))
        overhang_total = float(area[overhang].sum())
    cavities = trapped_cavities(V, F) if getattr(profile, "trapped_cavities", False) else []
    return PrintReadiness(
        True, thickness, thin, unprintable_faces, thin_area, overhang, overhang_total, fit,
        cavities, extent,
    )  # fmt: skip
