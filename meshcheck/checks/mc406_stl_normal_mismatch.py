"""Stored STL facet normals that contradict the winding.

What it detects:
    STL facets whose stored normal points against the normal given by the vertex order
    (right-hand rule): a negative dot product. Zero normals (allowed by the format) and
    zero-area faces are not judged.

Why it matters:
    Some slicers and viewers trust the stored normal, others the winding; when they disagree
    so do the tools, and shading or inside/outside tests flip.

Example:
    `fixtures/wrong_normals.stl`.

How to fix:
    `meshcheck fix` writes normals computed from the (corrected) winding.

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context, plural
from meshcheck.model import Diagnostic

CODE = "MC406"
NAME = "stl-normal-mismatch"
SEVERITY = "warning"
SUMMARY = "Stored STL facet normals point against the winding."
FIXABLE = "rewrite"


def run(ctx: Context) -> Iterator[Diagnostic]:
    import numpy as np

    stored = ctx.mesh.stored_normals
    if stored is None or not ctx.geom.finite or ctx.topo.n_faces == 0:
        return
    normals = np.take(stored, ctx.analysed_faces, axis=0)
    n0, n1, n2 = (normals[:, k] for k in range(3))
    cross = ctx.geom.cross
    with np.errstate(all="ignore"):
        dot = n0 * cross[:, 0] + n1 * cross[:, 1] + n2 * cross[:, 2]
        judged = (np.abs(n0) + np.abs(n1) + np.abs(n2) > 0) & ~ctx.zero_area
    against = np.flatnonzero(judged & (dot < 0))
    if against.size:
        yield Diagnostic(
            int(against.size),
            f"{plural(int(against.size), 'stored facet normal')} point against the winding "
            f"(of {int(judged.sum())} non-zero normals)",
            ctx.face_sample(against),
        )
