"""Vertex welding: exact (equal coordinates) by default, within a distance on request.

STL stores every triangle's corners separately, so topology needs the weld; for indexed formats
it is what slicers do. The weld is explicit and reported (`duplicate_vertices`); `--no-weld`
analyses the authored indices. -0.0 and 0.0 weld together; non-finite vertices never weld.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from meshcheck.core import kernels


@dataclass(frozen=True)
class Weld:
    """A map from file vertex ids to welded ids (`remap`), and what it merged."""

    mode: str  # "exact", "tolerance" or "none"
    tolerance: float
    remap: np.ndarray | None  # (V_file,) int64 -> welded id; None once the runner applied it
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
    """Group ids for equal coordinates (-0.0 == 0.0; NaN/inf rows never group), by first use."""
    count = vertices.shape[0]
    if 0 < count < 2**31 and vertices.dtype == np.float64 and kernels.wanted(count):
        return kernels.group_rows(vertices, as_float=True)  # no cleaned copy of the vertices
    if np.isfinite(vertices).all():
        return row_groups(vertices + 0.0)
    return row_groups(vertices + 0.0, singles=~np.isfinite(vertices).all(axis=1))


def row_groups(rows: np.ndarray, singles: np.ndarray | None = None) -> np.ndarray:
    """Group ids for bit-identical rows of 3 eight-byte values, numbered by first appearance.

    One sort of 64-bit keys: a hash of the three coordinates' bit patterns in the high bits and
    the vertex index in the low bits, so equal positions end up adjacent and in file order.
    Equal hashes of different positions (rare) are resolved by a full sort of just those runs.
    """
    count = rows.shape[0]
    if count == 0:
        return np.zeros(0, dtype=np.int64)
    if count < 2**31 and kernels.wanted(count):
        return kernels.group_rows(rows, singles)
    bits = np.ascontiguousarray(rows).view(np.uint64).reshape(count, 3)
    index_bits = max(1, (count - 1).bit_length())
    mask = np.uint64((1 << index_bits) - 1)
    with np.errstate(over="ignore"):
        mixed = bits[:, 0] * _M1
        mixed += _rotl(bits[:, 1] * _M2, 21)
        mixed += _rotl(bits[:, 2] * _M3, 42)
        mixed = _fmix(mixed)
    mixed &= ~mask
    mixed |= np.arange(count, dtype=np.uint64)
    mixed.sort()  # in place: big meshes keep one 8-byte-per-vertex key array, not three
    packed = mixed
    order = (packed & mask).astype(np.int64)
    packed >>= np.uint64(index_bits)
    run_key = packed
    ordered_bits = np.take(bits, order, axis=0)
    same_key = run_key[1:] == run_key[:-1]
    same_point = same_key & _rows_equal(ordered_bits[1:], ordered_bits[:-1])
    if (same_key & ~same_point).any():
        order, ordered_bits = _resolve_collisions(
            order, ordered_bits, run_key, same_key, same_point
        )
        same_point = (run_key[1:] == run_key[:-1]) & _rows_equal(
            ordered_bits[1:], ordered_bits[:-1]
        )
    del ordered_bits, run_key, same_key
    new_group = np.concatenate(([True], ~same_point))
    if singles is not None:
        new_group |= singles[order]  # rows that must never group (NaN/inf coordinates)
    starts = np.flatnonzero(new_group)
    rank = np.empty(starts.size, dtype=np.int64)
    rank[np.argsort(order[starts], kind="stable")] = np.arange(starts.size, dtype=np.int64)
    group = np.empty(count, dtype=np.int64)
    group[order] = rank[np.cumsum(new_group) - 1]
    return group


_M1, _M2 = np.uint64(0xBF58476D1CE4E5B9), np.uint64(0x94D049BB133111EB)


_M3 = np.uint64(0x9E3779B97F4A7C15)


def _rotl(z: np.ndarray, k: int) -> np.ndarray:
    return (z << np.uint64(k)) | (z >> np.uint64(64 - k))


def _fmix(z: np.ndarray) -> np.ndarray:
    """SplitMix64's finaliser: every input bit affects every output bit."""
    z = (z ^ (z >> np.uint64(30))) * _M1
    z = (z ^ (z >> np.uint64(27))) * _M2
    return z ^ (z >> np.uint64(31))


def _rows_equal(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise equality of (N,3) arrays, column by column (much faster than all(axis=1))."""
    return (a[:, 0] == b[:, 0]) & (a[:, 1] == b[:, 1]) & (a[:, 2] == b[:, 2])


def _resolve_collisions(order, ordered_bits, run_key, same_key, same_point):
    """Sort the runs whose hash collides by the coordinates themselves (then by index)."""
    run_id = np.cumsum(np.concatenate(([True], ~same_key))) - 1
    bad_runs = np.unique(run_id[1:][same_key & ~same_point])
    where = np.flatnonzero(np.isin(run_id, bad_runs))
    sub_bits = ordered_bits[where]
    perm = np.lexsort((order[where], sub_bits[:, 2], sub_bits[:, 1], sub_bits[:, 0], run_id[where]))
    order = order.copy()
    ordered_bits = ordered_bits.copy()
    order[where] = order[where][perm]
    ordered_bits[where] = sub_bits[perm]
    return order, ordered_bits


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
    try:
        with np.errstate(all="raise"):
            pairs = cKDTree(points[finite]).query_pairs(tolerance, output_type="ndarray")
    except (ValueError, OverflowError, FloatingPointError):
        from meshcheck.model import MeshReadError

        largest = float(np.abs(points[finite]).max())
        raise MeshReadError(
            "MC018",
            f"--weld-tolerance cannot be applied: coordinates up to {largest:.3g} overflow "
            "distance computations",
        ) from None
    a = finite_ids[pairs[:, 0]] if pairs.size else np.zeros(0, dtype=np.int64)
    b = finite_ids[pairs[:, 1]] if pairs.size else np.zeros(0, dtype=np.int64)
    graph = coo_matrix((np.ones(a.size, dtype=np.int8), (a, b)), shape=(n_base, n_base))
    _, labels = connected_components(graph, directed=False)
    return renumber_by_first_use(labels[base].astype(np.int64))


def renumber_by_first_use(labels: np.ndarray, count: int | None = None) -> np.ndarray:
    """Relabel dense labels 0..count-1 so ids increase with the first element carrying them
    (welded vertices, components and loops then follow the file's own order).

    Only the starts of runs of equal labels can be first uses, so only those are scattered."""
    if labels.size == 0:
        return labels.astype(np.int64)
    n = int(labels.max()) + 1 if count is None else count
    first = np.full(n, labels.size, dtype=np.int64)
    starts = np.flatnonzero(np.concatenate(([True], labels[1:] != labels[:-1])))
    np.minimum.at(first, labels[starts], starts)
    rank = np.empty(n, dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(n, dtype=np.int64)
    return rank[labels]


def first_vertex_of(remap: np.ndarray, n_welded: int) -> np.ndarray:
    """The first file vertex of each welded vertex (the one whose position stands for it)."""
    first = np.empty(n_welded, dtype=np.int64)
    first[remap[::-1]] = np.arange(remap.size - 1, -1, -1, dtype=np.int64)
    return first
