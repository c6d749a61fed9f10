"""Σ|f| = 2E does not hold (3F = 2E for triangles): the edge incidences say where it is open.

What it detects:
    On a closed surface every edge has two faces, so the polygons' sides add up to twice the
    edges: Σ|f| = 2E, which for triangles is 3F = 2E. Otherwise 2E − Σ|f| = B − X, where B is
    the number of boundary edges and X the excess incidences on non-manifold edges (Σ(m − 2)
    over edges of multiplicity m ≥ 3). An edge is a side of a polygon as written: diagonals a
    triangulation would add are not edges. The message gives all four numbers, so a reader
    sees at once whether holes or over-used edges unbalance the count.

Why it matters:
    It is the one-line proof that a mesh is not a closed surface, and the numbers let a user
    cross-check meshcheck against any other tool's V, E, F.

Example:
    `fixtures/open_box.obj` (5 quads): Σ|f| = 20, E = 12, 2E − Σ|f| = 4 = 4 boundary edges −
    0 excess.

How to fix:
    Fix the holes (MC101) and non-manifold edges (MC102) it points to.

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context
from meshcheck.model import Diagnostic

CODE = "MC201"
NAME = "edge-face-identity"
SEVERITY = "info"
SUMMARY = "Σ|f| = 2E (3F = 2E) fails; the difference is boundary edges less excess incidences."


def run(ctx: Context) -> Iterator[Diagnostic]:
    topo = ctx.topo
    counts = topo.edge_count
    boundary = int((counts == 1).sum())
    excess = int((counts[counts > 2] - 2).sum())
    if ctx.polygon_shape is not None:
        # Σ|f| = 2E over the polygons' sides (the virtual edges inside polygons are not edges)
        sides = ctx.polygon_sides()
        incidences, edges = int(counts[sides].sum()), int(sides.sum())
        if topo.n_faces == 0 or incidences == 2 * edges:
            return
        yield Diagnostic(
            abs(2 * edges - incidences),
            f"Σ|f| = 2E fails: Σ|f| = {incidences} polygon sides, E = {edges}, 2E − Σ|f| = "
            f"{2 * edges - incidences} = {boundary} boundary edges − {excess} excess "
            "incidences on non-manifold edges",
        )
        return
    faces, edges = topo.n_faces, topo.n_edges
    if faces == 0 or 3 * faces == 2 * edges:
        return
    yield Diagnostic(
        abs(2 * edges - 3 * faces),
        f"3F = 2E fails: F = {faces}, E = {edges}, 2E − 3F = {2 * edges - 3 * faces} = "
        f"{boundary} boundary edges − {excess} excess incidences on non-manifold edges",
    )
