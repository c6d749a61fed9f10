"""Faces wound against their neighbours.

What it detects:
    Manifold edges whose two faces traverse them in the same direction. In every orientable
    patch the faces split into two groups that agree among themselves; the smaller group is
    reported as the faces to flip (the sample lists them).

Why it matters:
    Normals point in and out at random: slicers fill the wrong side, renderers cull visible
    faces, the signed volume is wrong.
    The 3MF Core specification requires `model` objects to be consistently oriented
    (counter-clockwise seen from outside), as glTF requires of its front faces.

Example:
    `fixtures/flipped_face.obj`.

How to fix:
    `meshcheck fix` flips exactly these faces (default step `orient`).

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context, plural
from meshcheck.model import Diagnostic

CODE = "MC402"
NAME = "inconsistent-winding"
SEVERITY = "error"
SUMMARY = "Faces wound against their neighbours (the faces to flip are listed)."
FIXABLE = "orient"


def run(ctx: Context) -> Iterator[Diagnostic]:
    import numpy as np

    topo = ctx.topo
    flip = np.flatnonzero(topo.face_flip)
    if not flip.size:  # inconsistency inside non-orientable components is MC401's
        return
    faces_of = topo.half_edge_edge.reshape(-1, 3)
    on_bad = np.isin(faces_of, topo.inconsistent_edges) & ~topo.face_in_nonorientable[:, None]
    edges = int(np.unique(faces_of[on_bad]).size)
    count = int(flip.size)
    if ctx.polygon_shape is not None:  # whole polygons flip: count them, and only sides
        count = int(np.unique(ctx.polygon_shape.polygon_of_tri[flip]).size)
        sides = np.flatnonzero(ctx.polygon_sides())
        edges = int(np.isin(np.unique(faces_of[on_bad]), sides).sum())
    yield Diagnostic(
        count,
        f"{plural(edges, 'edge')} traversed twice the same way; flipping "
        f"{plural(count, 'face')} makes the winding consistent",
        ctx.face_sample(flip),
    )
