"""Boundary vertices within float noise of another boundary vertex: cracks the exact weld left.

What it detects:
    Pairs of distinct boundary vertices closer than the crack tolerance (default 1e-6 × the
    bounding-box diagonal). The message says how many boundary edges and holes a weld at that
    distance would close. Only boundary vertices are indexed, so the check is cheap.

Why it matters:
    Exporters that write each patch separately round shared coordinates differently; the part
    looks closed but is not. Tools that weld within a tolerance by default (trimesh) hide this,
    and slicers then disagree with them.

Example:
    `fixtures/hairline_crack.stl`.

How to fix:
    `meshcheck check --weld-tolerance DIST` analyses with that weld;
    `meshcheck fix --weld-tolerance DIST` writes the welded mesh.

Options:
    `crack_tolerance` (relative to the bounding-box diagonal, default 1e-6).
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context, plural
from meshcheck.findings import Diagnostic

CODE = "MC105"
NAME = "hairline-crack"
SEVERITY = "warning"
SUMMARY = "Boundary vertices within float noise of each other: cracks a tolerance weld closes."
OPTIONS = ("crack-tolerance",)
FIXABLE = "weld-tolerance"


def run(ctx: Context) -> Iterator[Diagnostic]:
    topo, geom = ctx.topo, ctx.geom
    boundary = topo.edge_count == 1
    if not boundary.any() or not geom.finite or not geom.diagonal > 0:
        return
    import numpy as np
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree  # imported only when there is a boundary to search

    distance = ctx.options.crack_tolerance * geom.diagonal
    ends = np.unique(topo.edges[boundary].reshape(-1))
    welded_points = _welded_points(ctx)
    pairs = cKDTree(welded_points[ends]).query_pairs(distance, output_type="ndarray")
    if not pairs.size:
        return
    n = topo.n_vertices
    a, b = ends[pairs[:, 0]], ends[pairs[:, 1]]
    graph = coo_matrix((np.ones(a.size, dtype=np.int8), (a, b)), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    moved = topo.faces if label is None else label[topo.faces]
    keep = (
        (moved[:, 0] != moved[:, 1]) & (moved[:, 1] != moved[:, 2]) & (moved[:, 0] != moved[:, 2])
    )
    moved = moved[keep]
    lo = np.minimum(moved, np.roll(moved, -1, axis=1)).reshape(-1)
    hi = np.maximum(moved, np.roll(moved, -1, axis=1)).reshape(-1)
    keys, counts = np.unique(lo * n + hi, return_counts=True)
    open_keys = keys[counts == 1]
    after = int(open_keys.size)
    before = int(boundary.sum())
    holes_after = _loops(open_keys // n, open_keys % n, n)
    holes_before = int(topo.loop_sizes.size)
    crack_vertices = np.unique(np.concatenate([a, b]))
    gap = float(np.sqrt(((welded_points[a] - welded_points[b]) ** 2).sum(axis=1)).max())
    suggest = _round_up(gap)
    yield Diagnostic(
        int(crack_vertices.size),
        f"{plural(int(crack_vertices.size), 'boundary vertex', 'boundary vertices')} lie within "
        f"{gap:.3g} of another; welding them closes {before - after} of {before} boundary "
        f"edges (boundary loops {holes_before} → {holes_after}); "
        f"use --weld-tolerance {suggest:g}",
        ctx.vertex_sample(crack_vertices),
    )


def _round_up(value: float) -> float:
    """`value` rounded up to two significant digits, so the suggested weld reaches every pair."""
    import math

    if value <= 0:
        return 0.0
    scale = 10.0 ** (math.floor(math.log10(value)) - 1)
    return math.ceil(value / scale * (1 + 1e-12)) * scale


def _welded_points(ctx):
    """Coordinates of each welded vertex (its first file vertex)."""
    return ctx.mesh.vertices[ctx.file_vertex]


def _loops(a, b, n: int) -> int:
    """Connected pieces of the boundary-edge graph left after the weld."""
    import numpy as np
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    if not a.size:
        return 0
    ends = np.unique(np.concatenate([a, b]))
    ia, ib = np.searchsorted(ends, a), np.searchsorted(ends, b)
    graph = coo_matrix((np.ones(a.size, dtype=np.int8), (ia, ib)), shape=(ends.size, ends.size))
    return int(connected_components(graph, directed=False)[0])
