"""Renumber vertices and faces along a space-filling curve before the topology runs.

Every topology pass gathers through vertex and face ids; when a file's faces come in random
order (a triangle soup written by a mesh library, a shuffled benchmark) each gather misses the
cache. Sorting vertices by their Morton code and faces by their first vertex makes neighbours
in the mesh neighbours in memory. Only the numbering changes: the runner maps every id back to
the file's own numbering, so stats, codes, counts and samples are the same with or without it
(floating sums such as area and volume may differ in the last digit; where MC402 has a tie
between two equal halves, which half it names can depend on the numbering).
"""

from __future__ import annotations

import numpy as np

from meshcheck.core import kernels

#: below this many faces reordering costs about what it saves (measured: break-even near 1M
#: shuffled triangles, 3 s saved of 19 s at 4M)
MIN_FACES = 1_500_000

_SPREAD = (
    (32, 0x1F00000000FFFF),
    (16, 0x1F0000FF0000FF),
    (8, 0x100F00F00F00F00F),
    (4, 0x10C30C30C30C30C3),
    (2, 0x1249249249249249),
)


def _spread_bits(values: np.ndarray) -> np.ndarray:
    """Insert two zero bits between the bits of 21-bit integers (for 3-D Morton codes)."""
    x = values.astype(np.uint64)
    for shift, mask in _SPREAD:
        x = (x | (x << np.uint64(shift))) & np.uint64(mask)
    return x


def _packed_order(keys: np.ndarray) -> np.ndarray:
    """The permutation that sorts non-negative keys, by one sort of key|index when it fits."""
    n = keys.size
    index_bits = max(1, (n - 1).bit_length())
    key_bits = max(1, int(keys.max()).bit_length()) if n else 1
    if key_bits + index_bits > 63:
        return np.argsort(keys, kind="stable")
    packed = np.sort((keys.astype(np.int64) << index_bits) | np.arange(n, dtype=np.int64))
    return packed & ((1 << index_bits) - 1)


def spatial_order(
    points: np.ndarray, faces: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(new id of each vertex, face order, faces in new ids and new order) for `points` (V,3).

    Vertices that are not finite sort first; ties keep their old order.
    """
    count = points.shape[0]
    index_bits = max(1, (count - 1).bit_length())
    axis_bits = max(1, min(21, (63 - index_bits) // 3))
    with np.errstate(all="ignore"):
        finite = np.isfinite(points).all(axis=1)
        if finite.any():
            measured = points if finite.all() else points[finite]  # no copy in the usual case
            low = measured.min(axis=0)
            span = np.maximum(measured.max(axis=0) - low, np.finfo(float).tiny)
            cells = (1 << axis_bits) - 1
            grid = np.clip((points - low) / span * cells, 0, cells)
            grid[~finite] = 0
        else:
            grid = np.zeros_like(points)
        grid = grid.astype(np.int64)
    code = _spread_bits(grid[:, 0]) | (_spread_bits(grid[:, 1]) << np.uint64(1))
    code |= _spread_bits(grid[:, 2]) << np.uint64(2)
    vertex_order = _packed_order(code.astype(np.int64))
    rank = np.empty(count, dtype=np.int64)
    rank[vertex_order] = np.arange(count, dtype=np.int64)
    if kernels.wanted(faces.shape[0]):
        order, renumbered = kernels.faces_by_first_vertex(rank, faces)
        return rank, order, renumbered
    renumbered = rank[faces]
    first = np.minimum(np.minimum(renumbered[:, 0], renumbered[:, 1]), renumbered[:, 2])
    order = _packed_order(first)
    return rank, order, np.take(renumbered, order, axis=0)
