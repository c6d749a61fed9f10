"""Snapping the points an arrangement made onto their near neighbours, before rounding.

Why: an exact arrangement of crossing faces has features far below the output's precision —
two cut points a few units in the last place apart, slivers whose third corner sits a hair
off their long edge (CGAL's remesher makes many on CAD models, whose crossings run along
edges). Rounded to float32 for STL, such a sliver folds over and crosses its neighbours, and
cutting it again only makes smaller slivers: the rounding never settles. Snap rounding's
answer is to merge what the output cannot tell apart: a new point closer than `delta` to a
neighbour along an edge is moved onto it, the faces that collapse are dropped, and the result
is checked again with the exact crossing test (and cut again where a fold crossed something).

Only new points move: a vertex of the input is never moved or merged, so every face that was
not cut keeps its exact corners. A simplicial map sends a closed chain to a closed chain (a
face that collapses has no boundary left), so the surface stays closed as a chain and its
winding numbers stay defined; two faces that become the same triangle wound both ways cancel.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]


def snap_new_points(
    vertices: FloatArray, faces: IntArray, movable: BoolArray, delta: float
) -> tuple[FloatArray, IntArray, IntArray, IntArray, int]:
    """(vertices, faces, kept_faces, kept_vertices, snapped): each `movable` vertex that an
    edge shorter than `delta` joins to another vertex merged into it (an immovable neighbour
    first, the nearest one among equals), faces that lost a corner dropped, faces that became
    one triangle wound both ways cancelled, unused vertices removed. `kept_faces` and
    `kept_vertices` index the input's faces and vertices of each output row; `snapped` counts
    the merged vertices. With nothing to snap the input is returned as it is."""
    V = np.asarray(vertices, dtype=np.float64)
    F = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    n = len(V)
    all_faces = np.arange(len(F), dtype=np.int64)
    all_vertices = np.arange(n, dtype=np.int64)
    if len(F) == 0 or delta <= 0 or not np.asarray(movable).any():
        return V, F, all_faces, all_vertices, 0
    movable = np.asarray(movable, dtype=bool)
    # the faces with a new point (few: the cut region), each edge in both directions: u may
    # move onto v
    near = F[movable[F].any(axis=1)]
    u = np.concatenate([near.reshape(-1), np.roll(near, -1, axis=1).reshape(-1)])
    v = np.concatenate([np.roll(near, -1, axis=1).reshape(-1), near.reshape(-1)])
    # a new point moves onto an input vertex, or onto a new point of smaller index (so the
    # moves form a forest and cannot run in a circle)
    keep = movable[u] & (~movable[v] | (v < u)) & (u != v)
    u, v = u[keep], v[keep]
    length2 = np.einsum("ij,ij->i", V[u] - V[v], V[u] - V[v])
    candidate = length2 < delta * delta
    if not candidate.any():
        return V, F, all_faces, all_vertices, 0
    u, v, length2 = u[candidate], v[candidate], length2[candidate]
    # per moving point: an immovable target first, then the nearest, then the smallest index
    order = np.lexsort((v, length2, movable[v], u))
    u, v = u[order], v[order]
    first = np.r_[True, u[1:] != u[:-1]]
    target = all_vertices.copy()
    target[u[first]] = v[first]
    while True:  # follow chains of moves to their end (pointer jumping)
        jumped = target[target]
        if np.array_equal(jumped, target):
            break
        target = jumped
    snapped = int(np.count_nonzero(target != all_vertices))
    out_vertices, out_faces, kept, used = merge_vertices(V, F, target)
    return out_vertices, out_faces, kept, used, snapped


def weld_exact(
    vertices: FloatArray, faces: IntArray
) -> tuple[FloatArray, IntArray, IntArray, IntArray, int]:
    """(vertices, faces, kept_faces, kept_vertices, welded): vertices at exactly the same
    position joined into the first of them (what `check` and a slicer do when they read the
    file), with `merge_vertices`'s clean-up; the same returns as `snap_new_points`."""
    V = np.asarray(vertices, dtype=np.float64)
    F = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(V) == 0:
        return V, F, np.arange(len(F), dtype=np.int64), np.arange(0, dtype=np.int64), 0
    order = np.lexsort((V[:, 2], V[:, 1], V[:, 0]))
    ordered = V[order]
    new = np.r_[True, (ordered[1:] != ordered[:-1]).any(axis=1)]
    group = np.cumsum(new) - 1
    # each group's smallest index is its representative
    smallest = np.full(int(group[-1]) + 1, len(V), dtype=np.int64)
    np.minimum.at(smallest, group, order)
    target = np.empty(len(V), dtype=np.int64)
    target[order] = smallest[group]
    welded = int(np.count_nonzero(target != np.arange(len(V))))
    if not welded:
        return V, F, np.arange(len(F), dtype=np.int64), np.arange(len(V), dtype=np.int64), 0
    out_vertices, out_faces, kept, used = merge_vertices(V, F, target)
    return out_vertices, out_faces, kept, used, welded


def merge_vertices(
    vertices: FloatArray, faces: IntArray, target: IntArray
) -> tuple[FloatArray, IntArray, IntArray, IntArray]:
    """(vertices, faces, kept_faces, kept_vertices) after every vertex i is replaced by
    `target[i]` (a vertex that is its own target): faces that lost a corner dropped, faces
    that became one triangle wound both ways cancelled, unused vertices removed."""
    mapped = target[faces]
    moved = target != np.arange(len(target))
    # only a face that lost a vertex, or one through a vertex something moved onto, can
    # collapse or meet its reverse: the rest of the mesh is kept as it is, unsorted
    hub = np.zeros(len(target), dtype=bool)
    hub[target[moved]] = True
    touched = moved[faces].any(axis=1) | hub[mapped].any(axis=1)
    near = np.flatnonzero(touched)
    rows = mapped[near]
    proper = (rows[:, 0] != rows[:, 1]) & (rows[:, 1] != rows[:, 2]) & (rows[:, 2] != rows[:, 0])
    near = near[proper]
    near = near[_uncancelled(mapped[near])]
    kept = np.sort(np.concatenate([np.flatnonzero(~touched), near])).astype(np.int64)
    out_faces = mapped[kept]
    used, renumbered = np.unique(out_faces, return_inverse=True)
    return vertices[used], renumbered.reshape(-1, 3).astype(np.int64), kept, used.astype(np.int64)


def _uncancelled(faces: IntArray) -> IntArray:
    """Indices of the faces left when each pair of faces with the same corners wound opposite
    ways is removed (what the chain is: a triangle and its reverse add up to nothing)."""
    if len(faces) == 0:
        return np.zeros(0, dtype=np.int64)
    ordered = np.sort(faces, axis=1)
    lowest = np.argmin(faces, axis=1)
    after_lowest = faces[np.arange(len(faces)), (lowest + 1) % 3]
    positive = after_lowest == ordered[:, 1]  # an even permutation of the sorted corners
    order = np.lexsort((~positive, ordered[:, 2], ordered[:, 1], ordered[:, 0]))
    keys = ordered[order]
    new_group = np.r_[True, (keys[1:] != keys[:-1]).any(axis=1)]
    group = np.cumsum(new_group) - 1
    sign = positive[order]
    n_groups = int(group[-1]) + 1
    n_positive = np.bincount(group, weights=sign, minlength=n_groups).astype(np.int64)
    n_negative = np.bincount(group, minlength=n_groups) - n_positive
    # rank of each face among the faces of its group with the same sign
    start_of_group = np.flatnonzero(new_group)[group]
    rank = np.arange(len(order)) - start_of_group - np.where(sign, 0, n_positive[group])
    surplus = np.where(sign, (n_positive - n_negative)[group], (n_negative - n_positive)[group])
    return np.sort(order[rank < surplus])
