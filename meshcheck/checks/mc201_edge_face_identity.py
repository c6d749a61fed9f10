"""3F = 2E does not hold: the edge incidences say where the surface is not closed.

What it detects:
    On a closed triangulated surface every edge has two faces, so 3F = 2E exactly. Otherwise
    2E − 3F = B − X, where B is the number of boundary edges and X the excess incidences on
    non-manifold edges (Σ(m − 2) over edges of multiplicity m ≥ 3). The message gives all four
    numbers, so a reader sees at once whether holes or over-used edges unbalance the count.

Why it matters:
    It is the one-line proof that a mesh is not a closed surface, and the numbers let a user
    cross-check meshcheck against any other tool's V, E, F.

Example:
    `fixtures/open_box.obj`: F = 10, E = 17, 2E − 3F = 4 = 4 boundary edges − 0 excess.

How to fix:
    Fix the holes (MC101) and non-manifold edges (MC102) it points to.

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context
from meshcheck.findings import Diagnostic

CODE = "MC201"
NAME = "edge-face-identity"
SEVERITY = "info"
SUMMARY = "3F = 2E fails; 2E − 3F is decomposed into boundary edges and excess incidences."


def run(ctx: Context) -> Iterator[Diagnostic]:
    topo = ctx.topo
    faces, edges = topo.n_faces, topo.n_edges
    if faces == 0 or 3 * faces == 2 * edges:
        return
    counts = topo.edge_count
    boundary = int((counts == 1).sum())
    excess = int((counts[counts > 2] - 2).sum())
    yield Diagnostic(
        abs(2 * edges - 3 * faces),
        f"3F = 2E fails: F = {faces}, E = {edges}, 2E − 3F = {2 * edges - 3 * faces} = "
        f"{boundary} boundary edges − {excess} excess incidences on non-manifold edges",
    )
