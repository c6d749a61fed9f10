"""Stored vertex normals that contradict the winding of their faces.

What it detects:
    Faces whose three stored vertex normals (glTF `NORMAL`) all point against the face's
    normal from its vertex order (right-hand rule, counter-clockwise front faces as glTF
    defines them): every corner's dot product is negative. Vertices without a stored normal,
    zero normals and zero-area faces are not judged; a smooth normal that merely leans (one
    or two corners against) is not reported.

Why it matters:
    Renderers light and cull by these: a face whose normals disagree with its winding is shaded
    as if seen from behind, or culled, and a game engine or web viewer shows holes or dark
    patches. It also says which of the two is wrong — usually the winding was flipped on export
    while the normals were kept.

Example:
    `fixtures/flipped_normals.gltf`.

How to fix:
    Recompute normals in the modelling tool, or flip the faces (`meshcheck fix` orients the
    winding consistently; it does not write glTF yet).

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context, plural
from meshcheck.model import Diagnostic

CODE = "MC408"
NAME = "vertex-normal-mismatch"
SEVERITY = "warning"
SUMMARY = "Stored vertex normals all point against their face's winding."


def run(ctx: Context) -> Iterator[Diagnostic]:
    import numpy as np

    stored = ctx.mesh.vertex_normals
    if stored is None or not ctx.geom.finite or ctx.topo.n_faces == 0:
        return
    if ctx.geometry_faces is not None:  # polygon meshes carry no vertex normals here
        return
    corners = ctx.mesh.faces[ctx.analysed_faces]  # file vertex ids, one row per measured face
    cross = ctx.geom.cross
    with np.errstate(all="ignore"):
        dots = np.einsum("fkj,fj->fk", stored[corners], cross)
        length = np.abs(stored[corners]).sum(axis=2)
    judged = np.all(np.isfinite(dots) & (length > 0), axis=1) & ~ctx.zero_area
    against = np.flatnonzero(judged & np.all(dots < 0, axis=1))
    if against.size:
        yield Diagnostic(
            int(against.size),
            f"{plural(int(against.size), 'face')} whose stored vertex normals all point against "
            f"the winding (of {int(judged.sum())} faces with normals)",
            ctx.face_sample(against),
        )
