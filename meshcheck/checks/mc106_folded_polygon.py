"""Polygons whose outline folds over itself: no triangulation lies in their own plane.

What it detects:
    Polygons of 4+ sides whose corners, seen in the polygon's own plane (Newell's normal),
    make an outline that crosses or folds over itself — a twisted "bowtie" quad — or that
    encloses no area. Their interior angles do not sum to (n − 2)π. Concave polygons and
    keyholes are fine; so are slightly non-planar quads.

Why it matters:
    Such a polygon has no inside: every tool triangulates it differently, so area, volume,
    normals and what a slicer fills depend on the tool; meshcheck's own triangles of it
    overlap.

Example:
    `fixtures/folded_quad.obj`: a quad whose corners are written in the order (0,0,0),
    (1,1,0), (1,0,0), (0,1,0).

How to fix:
    Reorder the polygon's corners, or split it into triangles, in the modelling tool.

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context, plural
from meshcheck.model import Diagnostic

CODE = "MC106"
NAME = "folded-polygon"
SEVERITY = "warning"
SUMMARY = "Polygons whose outline folds over itself in their own plane (a twisted quad)."


def run(ctx: Context) -> Iterator[Diagnostic]:
    shape, fan_polygon = ctx.polygon_shape, ctx.polygon_of_geometry
    if shape is None or fan_polygon is None or not ctx.geom.finite or ctx.geometry_faces is None:
        return
    from meshcheck.core.polygons import folded_polygons

    folded = folded_polygons(
        shape, ctx.positions()[: ctx.real_vertices], fan_polygon, ctx.geom.cross
    )
    if folded.size:
        import numpy as np

        source = ctx.mesh.face_source
        assert source is not None  # a polygon mesh came from polygon records
        records = np.unique(source[shape.first_fan[folded]])
        n = int(folded.size)
        one = n == 1
        yield Diagnostic(
            n,
            f"{plural(n, 'polygon')} {'folds' if one else 'fold'} over "
            f"{'itself' if one else 'themselves'} in {'its' if one else 'their'} own plane (no "
            "triangulation lies in it): area, volume and normals there depend on the tool",
            tuple(int(r) for r in records[: ctx.options.sample_size]),
        )
