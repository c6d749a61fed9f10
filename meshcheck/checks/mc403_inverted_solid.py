"""Closed, consistently wound shells wound inside out for where they sit.

What it detects:
    Closed, consistently wound components whose signed volume has the wrong sign for their
    nesting: a shell enclosed by an even number of other shells (an outer surface, or a solid
    inside a cavity) must enclose positive volume; a shell enclosed by an odd number (a
    cavity) must be wound inward, negative. Nesting is decided by ray parity from a point of
    each shell against the shells whose bounding boxes contain it. A correctly built hollow
    part (outer shell outward, cavity inward) passes.

Why it matters:
    Slicers and boolean tools take the winding as the side the material is on: an inverted
    part prints as nothing, or as the space around it.

Example:
    `fixtures/inverted_cube.obj` (inside out). The fixture hollow_cube.obj (a correct hollow
    part) passes.

How to fix:
    `meshcheck fix` flips such components to the sign their nesting needs (default step
    `outward`).

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context, plural
from meshcheck.findings import Diagnostic

CODE = "MC403"
NAME = "inverted-solid"
SEVERITY = "error"
SUMMARY = "Closed shells wound inside out for their nesting (outer inward, or cavity outward)."
FIXABLE = "outward"


def run(ctx: Context) -> Iterator[Diagnostic]:
    import numpy as np

    topo, geom = ctx.topo, ctx.geom
    if topo.n_faces == 0 or not geom.finite:
        return
    volume = np.bincount(
        topo.face_component, weights=geom.signed_volume_terms, minlength=topo.n_components
    )
    flips = np.bincount(topo.face_component, weights=topo.face_flip, minlength=topo.n_components)
    inconsistent = flips > 0
    solid = topo.comp_closed & topo.comp_orientable & ~inconsistent
    if not (solid & (volume < 0)).any() and solid.sum() < 2:
        return  # one outward shell (the common case): nothing can be nested wrongly
    from meshcheck.nesting import wrong_orientation

    points = ctx.mesh.vertices[ctx.file_vertex]
    wrong = wrong_orientation(points, topo.faces, topo.face_component, volume, solid)
    inverted = np.flatnonzero(wrong)
    if inverted.size:
        faces = np.flatnonzero(np.isin(topo.face_component, inverted))
        outer = int((volume[inverted] < 0).sum())
        cavities = int(inverted.size) - outer
        parts = []
        if outer:
            parts.append(f"{plural(outer, 'shell')} enclosing material face inward")
        if cavities:
            parts.append(f"{plural(cavities, 'cavity shell')} face outward")
        yield Diagnostic(
            int(inverted.size),
            "; ".join(parts) + " (outer shells need positive volume, cavities negative)",
            ctx.face_sample(faces),
        )
