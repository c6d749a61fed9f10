"""Vertex welding: exact (equal coordinates) by default, within a distance on request.

STL stores every triangle's corners separately, so topology needs the weld; for indexed formats
it is what slicers do. The weld is explicit and reported (`duplicate_vertices`); `--no-weld`
analyses the authored indices. -0.0 and 0.0 weld together; non-finite vertices never weld.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Weld:
    """A map from file vertex ids to welded ids (`remap`), and what it merged."""

    mode: str  # "exact", "tolerance" or "none"
    tolerance: float
    remap: np.ndarray  # (V_file,) int64 -> welded id
    n_welded: int  # welded vertex count
    merged: int  # file vertices merged into another (V_file - n_welded)


def weld(vertices: np.ndarray, mode: str = "exact", tolerance: float = 0.0) -> Weld:
    """Weld `vertices` (float64 (V,3)) and return the id map."""
    count = vertices.shape[0]
    if mode == "none" or count == 0:
        return Weld(mode, 0.0, np.arange(count, dtype=np.int64), count, 0)
    if mode == "exact":
        remap = exact_groups(vertices)
    elif mode == "tolerance":
        remap = tolerance_groups(vertices, tolerance)
    else:
        raise ValueError(f"unknown weld mode {mode!r}")
    n_welded = int(remap.max()) + 1 if count else 0
    return Weld(mode, float(tolerance), remap, n_welded, count - n_welded)


def exact_groups(vertices: np.ndarray) -> np.ndarray:
    """Group ids for bit-identical coordinates, numbered in order of first appearance."""
    clean = vertices + 0.0  # -0.0 + 0.0 == +0.0: one key for both zeros
    keys = np.ascontiguousarray(clean).view(np.dtype((np.void, 24))).ravel()
    finite = np.isfinite(vertices).all(axis=1)
    order = np.argsort(keys, kind="stable")
    sorted_keys = keys[order]
    new_group = np.ones(order.size, dtype=bool)
    new_group[1:] = sorted_keys[1:] != sorted_keys[:-1]
    new_group |= ~finite[order]  # NaN/inf rows stay single
    group_sorted = np.cumsum(new_group) - 1
    group = np.empty(order.size, dtype=np.int64)
    group[order] = group_sorted
    return _renumber_by_first_use(group)


def tolerance_groups(vertices: np.ndarray, tolerance: float) -> np.ndarray:
    """Group ids for vertices chained within `tolerance` (cKDTree pairs + components)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    base = exact_groups(vertices)
    n_base = int(base.max()) + 1
    first = np.full(n_base, -1, dtype=np.int64)
    first[base[::-1]] = np.arange(base.size - 1, -1, -1)
    points = vertices[first]
    finite = np.isfinite(points).all(axis=1)
    finite_ids = np.flatnonzero(finite)
    pairs = cKDTree(points[finite]).query_pairs(tolerance, output_type="ndarray")
    a = finite_ids[pairs[:, 0]] if pairs.size else np.zeros(0, dtype=np.int64)
    b = finite_ids[pairs[:, 1]] if pairs.size else np.zeros(0, dtype=np.int64)
    graph = coo_matrix((np.ones(a.size, dtype=np.int8), (a, b)), shape=(n_base, n_base))
    _, labels = connected_components(graph, directed=False)
    return _renumber_by_first_use(labels[base].astype(np.int64))


def _renumber_by_first_use(group: np.ndarray) -> np.ndarray:
    """Relabel groups 0..k-1 in order of their first vertex, so ids follow the file."""
    if group.size == 0:
        return group
    n = int(group.max()) + 1
    first = np.full(n, group.size, dtype=np.int64)
    np.minimum.at(first, group, np.arange(group.size, dtype=np.int64))
    rank = np.empty(n, dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(n, dtype=np.int64)
    return rank[group]
