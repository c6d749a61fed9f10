"""Solids that touch along an edge or at a vertex, made into separate manifold shells.

Why: the boundary of the nonzero-rule solid (`meshcheck.core.arrangement`) is closed and
outward, but where two pieces of solid meet only along an edge (two cubes edge to edge) or at
a vertex (two cones tip to tip, a pinch in the input), that edge is used by four faces or that
vertex has two fans. A slicer prints it; `meshcheck check` calls it non-manifold (MC102,
MC301), and so would any tool that needs a 2-manifold. The pieces are separated the way the
solid says: around an edge used by 2k faces, sorted by angle, each face is paired with the
neighbour across the solid sector it bounds (so each piece keeps its own copy of the edge),
and each vertex gets one copy per fan of faces joined through those pairs. The copies are then
moved a little towards their own fan's centre, so that an exact weld (what `check` and slicers
do to an STL) cannot join them again; the caller re-checks the result with the exact crossing
test.

The angular order is computed in floating point: it decides only how touching pieces are
paired, never whether a face is kept, and an order that does not alternate between the two
directions of the edge (which a solid's boundary always does) leaves that edge as it was.
"""

from __future__ import annotations

from fractions import Fraction
from itertools import pairwise

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: How far (a fraction of the way to its fan's centre) a separated vertex copy is moved
SEPARATION = 1e-3


def nudge_towards_fans(
    vertices: FloatArray, faces: IntArray, movable: np.ndarray, ratio: float = SEPARATION
) -> FloatArray:
    """`vertices` with each vertex in `movable` moved `ratio` of the way towards the mean of
    the centroids of the faces that use it (its fan's centre); others unchanged."""
    if not movable.any() or len(faces) == 0:
        return vertices
    n = len(vertices)
    centroids = vertices[faces].mean(axis=1)
    corner_vertex = faces.reshape(-1)
    corner_centroid = np.repeat(centroids, 3, axis=0)
    counts = np.bincount(corner_vertex, minlength=n)
    sums = np.stack(
        [np.bincount(corner_vertex, corner_centroid[:, k], n) for k in range(3)], axis=1
    )
    moved = vertices.copy()
    target = movable & (counts > 0)
    centre = sums[target] / counts[target, None]
    moved[target] += ratio * (centre - moved[target])
    return moved


def separate_touching(
    vertices: FloatArray, faces: IntArray, ratio: float = SEPARATION
) -> tuple[FloatArray, IntArray, IntArray, int]:
    """(vertices, faces, source, separated) for a closed, outward surface: every edge used by
    more than two faces and every vertex with more than one fan split as the solid says, the
    copies nudged apart. `source` is the input vertex each output vertex copies; `faces` keep
    their rows (only their vertex ids change); `separated` counts the vertices that were split.
    A surface with nothing to separate is returned as it is."""
    V = np.asarray(vertices, dtype=np.float64)
    F = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    n_faces = len(F)
    identity = np.arange(len(V), dtype=np.int64)
    if n_faces == 0:
        return V, F, identity, 0
    n = len(V)
    start = F.reshape(-1)  # half-edge h = 3 f + k runs F[f, k] -> F[f, (k + 1) % 3]
    end = np.roll(F, -1, axis=1).reshape(-1)
    key = np.minimum(start, end) * n + np.maximum(start, end)
    order = np.argsort(key, kind="stable")
    sorted_key = key[order]
    first = np.flatnonzero(np.r_[True, sorted_key[1:] != sorted_key[:-1]])
    count = np.diff(np.r_[first, len(order)])
    if (count % 2).any():  # not a closed surface: nothing this function can decide
        return V, F, identity, 0
    pairs_a = [order[first[count == 2]]]
    pairs_b = [order[first[count == 2] + 1]]
    crowded = np.flatnonzero(count > 2)
    for group in crowded:  # rare: one short loop per crowded edge
        halves = order[first[group] : first[group] + count[group]]
        paired = _pair_around_edge(V, F, halves)
        if paired is None:
            continue
        pairs_a.append(paired[0])
        pairs_b.append(paired[1])
    ha, hb = np.concatenate(pairs_a), np.concatenate(pairs_b)
    # corners: c = 3 f + k is vertex F[f, k]; a half-edge's start corner is h, its end corner
    # the next corner of its face
    nxt = (ha // 3) * 3 + (ha % 3 + 1) % 3
    nxt_b = (hb // 3) * 3 + (hb % 3 + 1) % 3
    same = start[ha] == start[hb]  # same direction (a mis-wound pair): starts meet
    join_a = np.concatenate([ha, nxt])
    join_b = np.concatenate([np.where(same, hb, nxt_b), np.where(same, nxt_b, hb)])
    label = _components(3 * n_faces, join_a, join_b)
    # one output vertex per corner component, numbered by first corner
    _, first_corner, new_id = np.unique(label, return_index=True, return_inverse=True)
    source = start[first_corner].astype(np.int64)
    if len(source) == n:
        return V, F, identity, 0
    new_faces = new_id.reshape(-1, 3).astype(np.int64)
    from meshcheck.core.arrangement import unbalanced_edges

    if unbalanced_edges(new_faces):  # never open what was closed
        return V, F, identity, 0
    copies = np.bincount(source, minlength=n)[source] > 1
    moved = nudge_towards_fans(V[source], new_faces, copies, ratio)
    return moved, new_faces, source, int(np.count_nonzero(np.bincount(source, minlength=n) > 1))


#: a shell whose volume is below this fraction of its area^(3/2) is flat: two sheets that
#: rounding left a hair apart (a sphere's ratio is 0.094, a 1,000:1 plate's about 1e-4)
FLAT_RATIO = 1e-9


def drop_flat_shells(
    vertices: FloatArray, faces: IntArray, thickness: float = 0.0
) -> tuple[FloatArray, IntArray, IntArray, IntArray, int]:
    """(vertices, faces, kept_faces, kept_vertices, dropped): the surface without its closed
    shells that enclose no volume (|volume| ≤ FLAT_RATIO · area^(3/2)), nor any whose mean
    thickness 2 · |volume| / area is at most `thickness` (the distance below which the output's
    precision cannot tell two sheets apart) — they bound nothing, so the solid is the same
    without them. `kept_faces` and `kept_vertices` index the input."""
    F, label, shells = _shell_labels(len(vertices), faces)
    if not shells:
        return _without_shells(vertices, F, label, np.zeros(0, dtype=bool))
    a, b, c = vertices[F[:, 0]], vertices[F[:, 1]], vertices[F[:, 2]]
    cross = np.cross(b - a, c - a)
    area = np.bincount(label, np.linalg.norm(cross, axis=1) / 2, shells)
    volume = np.bincount(label, np.einsum("ij,ij->i", a, np.cross(b, c)) / 6, shells)
    flat = (np.abs(volume) <= FLAT_RATIO * area**1.5) | (2 * np.abs(volume) <= thickness * area)
    return _without_shells(vertices, F, label, flat)


#: a shell is planar when no vertex is farther from the plane of its largest face than this
#: fraction of the shell's extent (a cone from a loop's centroid, rounded, is that close)
PLANAR_RATIO = 1e-9


def drop_planar_shells(
    vertices: FloatArray, faces: IntArray
) -> tuple[FloatArray, IntArray, IntArray, IntArray, int]:
    """(vertices, faces, kept_faces, kept_vertices, dropped): the closed surface without the
    shells that lie in one plane (every vertex within PLANAR_RATIO of the shell's extent of
    the plane of its largest face). Why: such a shell — a loose triangle closed by a cone
    from its centroid, a doubled sheet — adds nothing to the winding number anywhere off its
    plane, so the nonzero-rule solid is the same without it; left in, it only costs the
    exact remesher (which is slowest on coplanar pieces) its time. Unlike
    `drop_flat_shells`, this may run before the crossings are resolved: a shell that crosses
    itself with volumes that cancel is not planar, so it is kept."""
    F, label, shells = _shell_labels(len(vertices), faces)
    if not shells:
        return _without_shells(vertices, F, label, np.zeros(0, dtype=bool))
    a, b, c = vertices[F[:, 0]], vertices[F[:, 1]], vertices[F[:, 2]]
    cross = np.cross(b - a, c - a)
    twice = np.linalg.norm(cross, axis=1)
    # each shell's largest face: its plane
    order = np.lexsort((-twice, label))
    first = order[np.r_[True, label[order][1:] != label[order][:-1]]]
    unit = cross[first] / np.maximum(twice[first], 1e-300)[:, None]
    origin = a[first]
    corner_shell = np.repeat(label, 3)
    corners = vertices[F.reshape(-1)]
    offset = np.abs(np.einsum("ij,ij->i", corners - origin[corner_shell], unit[corner_shell]))
    farthest = np.zeros(shells)
    np.maximum.at(farthest, corner_shell, offset)
    low = np.full((shells, 3), np.inf)
    high = np.full((shells, 3), -np.inf)
    np.minimum.at(low, corner_shell, corners)
    np.maximum.at(high, corner_shell, corners)
    extent = np.linalg.norm(high - low, axis=1)
    planar = (twice[first] > 0) & (farthest <= PLANAR_RATIO * extent)
    return _without_shells(vertices, F, label, planar)


def _shell_labels(n: int, faces: IntArray) -> tuple[IntArray, IntArray, int]:
    """(faces as (F, 3) int64, the shell of each face, shell count): shells are the
    edge-connected components over `n` vertices."""
    F = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(F) == 0:
        return F, np.zeros(0, dtype=np.int64), 0
    label = _components(n, F.reshape(-1), np.roll(F, -1, axis=1).reshape(-1))[F[:, 0]]
    return F, label, int(label.max()) + 1


def _without_shells(
    vertices: FloatArray, F: IntArray, label: IntArray, drop: np.ndarray
) -> tuple[FloatArray, IntArray, IntArray, IntArray, int]:
    """The surface without the shells `drop` marks (`label`: each face's shell), as the
    drop functions return it; the input itself when nothing is dropped."""
    n = len(vertices)
    if not drop.any():
        return vertices, F, np.arange(len(F), dtype=np.int64), np.arange(n, dtype=np.int64), 0
    kept_faces = np.flatnonzero(~drop[label])
    used = np.zeros(n, dtype=bool)
    used[F[kept_faces].reshape(-1)] = True
    kept_vertices = np.flatnonzero(used)
    renumber = np.cumsum(used) - 1
    return (
        vertices[kept_vertices],
        renumber[F[kept_faces]].astype(np.int64),
        kept_faces,
        kept_vertices,
        int(np.count_nonzero(drop)),
    )


def _pair_around_edge(
    V: FloatArray, F: IntArray, halves: IntArray
) -> tuple[IntArray, IntArray] | None:
    """The half-edges of one crowded edge paired across the solid sectors between them, in
    their angular order about the edge; None when the order does not alternate."""
    faces = halves // 3
    u = F.reshape(-1)[halves[0]]
    v = np.roll(F, -1, axis=1).reshape(-1)[halves[0]]
    third = F[faces][~np.isin(F[faces], (u, v))]
    if third.size != faces.size or not np.isfinite(V[[u, v, *third]]).all():
        return None
    ring = _radial_order(V[u], V[v], V[third])
    if ring is None:
        return None
    # the sector swept counter-clockwise (about `axis`, u -> v) from a face is solid when the
    # face runs the edge v -> u: its outward normal, (v - u) x spoke for a face running
    # u -> v, then points back against the sweep (decided by the winding, not by a normal a
    # sliver face would get wrong)
    solid = F.reshape(-1)[halves[ring]] == v
    alternates = (solid[0::2].all() and not solid[1::2].any()) or (
        solid[1::2].all() and not solid[0::2].any()
    )
    if solid.size % 2 or not alternates:
        return None
    k = int(np.flatnonzero(solid)[0])
    firsts = halves[ring[k::2]]
    seconds = halves[np.roll(ring, -1)[k::2]]
    starts = F.reshape(-1)
    if (starts[firsts] == starts[seconds]).any():  # a solid sector bounded by one direction
        return None
    return firsts, seconds


def _radial_order(u: FloatArray, v: FloatArray, tips: FloatArray) -> IntArray | None:
    """The order of the half-planes from the line u -> v through each of `tips`,
    counter-clockwise about u -> v from the first, decided exactly (orient3d's exact sign,
    rational arithmetic where two half-planes are coplanar): a sliver face's normal or angle
    in floating point can be anything, its orientation predicate cannot. None when two
    half-planes coincide or a tip lies on the line (no order)."""
    from functools import cmp_to_key

    from meshcheck.core.predicates import orient3d

    k = len(tips)
    U, W = np.repeat(u[None], k, axis=0), np.repeat(v[None], k, axis=0)
    side = orient3d(U, W, np.repeat(tips[:1], k, axis=0), tips).astype(int)
    d = [Fraction(float(x)) for x in v - u]
    r = [[Fraction(float(x)) for x in t - u] for t in tips]

    def dot(a: list[Fraction], b: list[Fraction]) -> Fraction:
        return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]

    dd = dot(d, d)
    if dd == 0:
        return None
    # the component of each spoke across the line, compared with the first one's
    across = [dot(ri, r[0]) * dd - dot(ri, d) * dot(r[0], d) for ri in r]
    if dot(r[0], r[0]) * dd - dot(r[0], d) ** 2 == 0:
        return None  # the first tip is on the line
    sector = []
    for i in range(k):
        if side[i] > 0:
            sector.append(1)  # (0, pi)
        elif side[i] < 0:
            sector.append(3)  # (pi, 2 pi)
        elif across[i] > 0:
            sector.append(0)  # the first spoke's own half-plane
        elif across[i] < 0:
            sector.append(2)  # opposite it
        else:
            return None  # on the line
    if sector.count(0) > 1:
        return None  # two half-planes coincide

    def before(i: int, j: int) -> int:
        if sector[i] != sector[j]:
            return -1 if sector[i] < sector[j] else 1
        if sector[i] in (0, 2):
            return 0
        turn = int(orient3d(u[None], v[None], tips[i][None], tips[j][None])[0])
        return -turn  # j counter-clockwise from i: i first

    ring = sorted(range(k), key=cmp_to_key(before))
    for a, b in pairwise(ring):
        if before(a, b) == 0:
            return None  # coincident half-planes
    return np.asarray(ring, dtype=np.int64)


def _components(n: int, a: IntArray, b: IntArray) -> IntArray:
    """Connected-component label of each of `n` nodes joined by the pairs (a, b)."""
    from meshcheck.core.topology import components

    return components(n, a, b)[1]
