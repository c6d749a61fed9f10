"""Vertices with very many edges (above the `high_degree` threshold, default 32).

What it detects:
    Vertices of degree above the threshold. On a closed triangulation Σ(6 − deg) = 6χ, so the
    mean degree is just under 6 and a surface of χ < 0 must have a vertex of degree ≥ 7; a
    degree far above that is a fan of slivers (cylinder caps from CAD exporters, collapsed
    edges), reported for information with the degree statistics.

Why it matters:
    High-degree fans mean long thin triangles: poor for simulation (FEM), shading artefacts
    in rendering, and fragile under boolean operations.

Example:
    `fixtures/high_degree_bipyramid.obj` (two apexes of degree 40).

How to fix:
    Remesh the region; nothing for `meshcheck fix` to do.

Options:
    `high_degree` (default 32).
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context, plural
from meshcheck.model import Diagnostic

CODE = "MC302"
NAME = "high-degree-vertex"
SEVERITY = "info"
SUMMARY = "Vertices with more edges than the high-degree threshold."
OPTIONS = ("high-degree",)


def run(ctx: Context) -> Iterator[Diagnostic]:
    import numpy as np

    degree = ctx.topo.vertex_degree
    if ctx.polygon_shape is not None:  # a polygon mesh: only its sides are edges of the file
        degree = ctx.polygon_shape.degree(ctx.topo.edges[ctx.polygon_sides()])
    limit = ctx.options.high_degree
    high = np.flatnonzero(degree > limit)
    if high.size:
        yield Diagnostic(
            int(high.size),
            f"{plural(int(high.size), 'vertex', 'vertices')} of degree above {limit} "
            f"(max {int(degree.max())})",
            ctx.vertex_sample(high),
        )
