"""Boundary vertices within float noise of another boundary vertex: cracks the exact weld left.

What it detects:
    Pairs of distinct boundary vertices closer than the crack tolerance (default 1e-6 × the
    bounding-box diagonal). The message gives what the weld that reaches every pair does — run
    exactly as `--weld-tolerance` runs it, on the whole mesh, chained — to the boundary edges,
    boundary loops, non-manifold edges, pinch vertices and degenerate faces. It recommends that
    weld only when it closes boundary edges and makes none of the others worse.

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
from meshcheck.model import Diagnostic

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
    from scipy.spatial import cKDTree  # imported only when there is a boundary to search

    distance = ctx.options.crack_tolerance * geom.diagonal
    ends = np.unique(topo.edges[boundary].reshape(-1))
    welded_points = _welded_points(ctx)
    pairs = cKDTree(welded_points[ends]).query_pairs(distance, output_type="ndarray")
    if not pairs.size:
        return
    a, b = ends[pairs[:, 0]], ends[pairs[:, 1]]
    crack_vertices = np.unique(np.concatenate([a, b]))
    gap = float(np.sqrt(((welded_points[a] - welded_points[b]) ** 2).sum(axis=1)).max())
    suggest = _round_up(gap)
    before = _measures(ctx.topo, int(ctx.stats.get("degenerate_faces") or 0))  # same units
    after = _weld_effects(ctx, suggest)
    names = (
        ("boundary edges", 0),
        ("boundary loops", 1),
        ("non-manifold edges", 2),
        ("pinch vertices", 3),
        ("degenerate faces", 4),
    )
    effects = ", ".join(f"{name} {before[k]} → {after[k]}" for name, k in names)
    worse = [f"{name} {before[k]} → {after[k]}" for name, k in names[2:] if after[k] > before[k]]
    worse += [f"boundary loops {before[1]} → {after[1]}"] if after[1] > before[1] else []
    head = (
        f"{plural(int(crack_vertices.size), 'boundary vertex', 'boundary vertices')} lie within "
        f"{gap:.3g} of another; the whole-mesh weld at --weld-tolerance {suggest:g} (as check "
        f"and fix run it) gives {effects}"
    )
    if worse:
        advice = (
            f"; not recommended: it makes the mesh worse ({', '.join(worse)}) — close these "
            "seams in the modelling tool"
        )
    elif after[0] < before[0]:
        advice = f"; use --weld-tolerance {suggest:g}"
    else:
        advice = "; it closes nothing: not recommended"
    yield Diagnostic(int(crack_vertices.size), head + advice, ctx.vertex_sample(crack_vertices))


def _measures(topo, degenerate: int) -> tuple[int, int, int, int, int]:
    """(boundary edges, boundary loops, non-manifold edges, pinch vertices, degenerate faces)."""
    pinch = int(topo.pinch_vertices.sum())
    return (
        int((topo.edge_count == 1).sum()),
        int(topo.loop_sizes.size),
        int((topo.edge_count > 2).sum()),
        pinch,
        degenerate,
    )


def _weld_effects(ctx: Context, distance: float) -> tuple[int, int, int, int, int]:
    """The measures after exactly the weld `--weld-tolerance distance` runs: every vertex of
    the file, chained within `distance` (a k-d tree), then the topology rebuilt."""
    from meshcheck.core import topology
    from meshcheck.core.weld import first_vertex_of, weld

    welded = weld(ctx.mesh.vertices, "tolerance", distance)
    assert welded.remap is not None  # a fresh weld carries its map
    soup = ctx.mesh.corner_soup  # an STL's faces are its corners in order
    faces = welded.remap.reshape(-1, 3) if soup else welded.remap[ctx.mesh.faces]
    if ctx.polygon_shape is not None:  # a polygon mesh: its sides, as `check` counts them
        from meshcheck.core.polygons import build

        source = ctx.mesh.face_source
        assert source is not None  # a polygon mesh came from polygon records
        points = ctx.mesh.vertices[first_vertex_of(welded.remap, welded.n_welded)]
        shape = build(faces, source, welded.n_welded, points)
        rebuilt = topology.build(shape.tri, welded.n_welded + shape.n_virtual)
        return _measures(rebuilt, int(shape.degenerate_polygons.size))
    degenerate = topology.degenerate_mask(faces)
    rebuilt = topology.build(faces[~degenerate], welded.n_welded)
    return _measures(rebuilt, int(degenerate.sum()))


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
