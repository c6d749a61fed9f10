"""Self-intersections as the report states them: exact pairs of the file's faces.

`self_intersections.self_intersecting_pairs` decides pairs exactly; this module turns its answer
into counts over the file's faces (triangles, or polygons of a polygon mesh) without ever
listing all pairs of repeated faces. Faces on the same vertex set as another (a duplicate, any
winding) are one class: the test runs on one face per class, and a class of k faces adds
k(k−1)/2 pairs (same three vertices always count), a crossing between classes of k and m
faces k·m pairs. A file of 100,000 copies of one triangle is then one test, not 5·10⁹ pairs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Crossings:
    """Exact crossing counts of one mesh's faces ("units": triangles or polygons)."""

    pairs: np.ndarray  # (P, 2) unit ids: one representative pair per crossing class pair
    weight: np.ndarray  # (P,) how many face pairs each row stands for
    faces: np.ndarray  # ids of the representative units in any pair
    n_pairs: int  # face pairs in all (the stat `self_intersections`)
    n_faces: int  # faces in at least one pair (the stat `self_intersecting_faces`)


def find(
    points: np.ndarray, triangles: np.ndarray, unit: np.ndarray | None, rep: np.ndarray | None
) -> Crossings:
    """Crossings among units: `unit` maps each triangle to its unit (None: each triangle is
    one), `rep` each unit to its class representative (None: no repeated units)."""
    from meshcheck.core.self_intersections import self_intersecting_pairs

    n_units = triangles.shape[0] if unit is None else (int(unit.max()) + 1 if unit.size else 0)
    if unit is None and rep is None:  # each triangle its own unit: no per-unit arrays needed
        pairs = self_intersecting_pairs(points, triangles, None)
        faces = np.unique(pairs)
        return Crossings(
            pairs=pairs,
            weight=np.ones(len(pairs), dtype=np.int64),
            faces=faces,
            n_pairs=len(pairs),
            n_faces=len(faces),
        )
    if rep is None:
        rep = np.arange(n_units, dtype=np.int64)
    unit_of = np.arange(triangles.shape[0], dtype=np.int64) if unit is None else unit
    kept = rep[unit_of] == unit_of  # triangles of representative units only
    group = None if unit is None and kept.all() else unit_of[kept]
    pairs = self_intersecting_pairs(points, triangles[kept], group)  # (P, 2) unit ids
    size = np.bincount(rep, minlength=n_units)
    weight = size[pairs[:, 0]] * size[pairs[:, 1]]
    # a class of repeated faces counts only if its face has area (zero-area faces take no part)
    has_area = np.zeros(n_units, dtype=bool)
    tested = kept & (size >= 2)[unit_of]
    has_area[unit_of[tested][~_collinear(points, triangles[tested])]] = True
    repeated = np.flatnonzero((size >= 2) & has_area)
    others = np.full(n_units, -1, dtype=np.int64)  # a second member of each repeated class
    members = np.flatnonzero(rep != np.arange(n_units))
    others[rep[members[::-1]]] = members[::-1]
    self_pairs = np.stack([repeated, others[repeated]], axis=1)
    self_weight = size[repeated] * (size[repeated] - 1) // 2
    involved = np.zeros(n_units, dtype=bool)
    involved[pairs.reshape(-1)] = True
    involved[repeated] = True
    n_faces = int(size[involved].sum())
    involved[others[repeated]] = True  # named in the sample too
    return Crossings(
        pairs=np.concatenate([pairs, self_pairs]),
        weight=np.concatenate([weight, self_weight]).astype(np.int64),
        faces=np.flatnonzero(involved),
        n_pairs=int(weight.sum() + self_weight.sum()),
        n_faces=n_faces,
    )


def _collinear(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Triangles whose three points are exactly collinear (every axis projection has zero
    orientation, decided exactly)."""
    from meshcheck.core.predicates import orient2d

    a, b, c = (points[triangles[:, k]] for k in range(3))
    flat = np.ones(triangles.shape[0], dtype=bool)
    for cols in ((0, 1), (1, 2), (2, 0)):
        flat &= orient2d(a[:, cols], b[:, cols], c[:, cols]) == 0
    return flat
