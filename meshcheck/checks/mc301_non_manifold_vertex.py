"""Pinch (bowtie) vertices: the faces around a vertex form more than one fan.

What it detects:
    Vertices whose incident faces, connected across shared edges, fall into two or more
    separate fans — cones touching at a tip, two solids meeting at a corner, a boundary that
    touches itself. Endpoints of non-manifold edges are reported by MC102, not here.

Why it matters:
    The surface is not locally a disc there: slicers and offsetting produce zero-width walls,
    half-edge data structures cannot be built, and "is this point inside" becomes ambiguous.

Example:
    `fixtures/bowtie.obj`, `fixtures/tetrahedra_sharing_vertex.obj`.

How to fix:
    `meshcheck fix --repair-non-manifold split` gives each fan its own copy of the vertex.

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context, plural
from meshcheck.model import Diagnostic

CODE = "MC301"
NAME = "non-manifold-vertex"
SEVERITY = "error"
SUMMARY = "Pinch/bowtie vertices whose faces form more than one fan."
FIXABLE = "repair-non-manifold"


def run(ctx: Context) -> Iterator[Diagnostic]:
    import numpy as np

    topo = ctx.topo
    pinch = np.flatnonzero(topo.pinch_vertices)
    if pinch.size:
        most = int(topo.vertex_fans[pinch].max())
        yield Diagnostic(
            int(pinch.size),
            f"{plural(int(pinch.size), 'vertex', 'vertices')} where the faces form "
            f"more than one fan (up to {most})",
            ctx.vertex_sample(pinch),
        )
