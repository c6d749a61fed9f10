"""Edges shared by three or more triangles.

What it detects:
    Distinct edges with more than two incident faces (fins, T-junction sheets, two solids
    sharing an edge, duplicated faces). The count is of edges, not of the faces on them.

Why it matters:
    Across such an edge there is no single "other side": slicers, boolean operations and
    offsetting all assume every edge separates exactly two faces.
    The 3MF Core specification requires `model` objects to be 2-manifold: a 3MF with a
    non-manifold edge does not conform.

Example:
    `fixtures/fin.obj`, `fixtures/two_cubes_sharing_edge.obj`.

How to fix:
    `meshcheck fix --repair-non-manifold split` separates the sheets along the edge;
    `--repair-non-manifold remove` deletes the offending faces. If duplicate faces cause it
    (MC103), removing them (a default step) is enough.

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context, plural
from meshcheck.model import Diagnostic

CODE = "MC102"
NAME = "non-manifold-edge"
SEVERITY = "error"
SUMMARY = "Edges shared by three or more faces."
FIXABLE = "repair-non-manifold"


def run(ctx: Context) -> Iterator[Diagnostic]:
    import numpy as np

    topo = ctx.topo
    heavy = np.flatnonzero(topo.edge_count > 2)
    if not heavy.size:
        return
    faces_on = np.isin(topo.half_edge_edge, heavy).reshape(-1, 3).any(axis=1)
    most = int(topo.edge_count[heavy].max())
    yield Diagnostic(
        int(heavy.size),
        f"{plural(int(heavy.size), 'edge')} shared by 3 or more faces (up to {most}; "
        f"{int(faces_on.sum())} faces touch them)",
        ctx.face_sample(np.flatnonzero(faces_on)),
    )
