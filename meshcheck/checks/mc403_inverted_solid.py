"""Closed, consistently wound components whose normals point inward (negative volume).

What it detects:
    Components that are closed and consistently wound but enclose a negative signed volume:
    every face is wound clockwise seen from outside. A component nested inside another (a
    cavity) is expected to be inward and is still reported, as the sample shows which one.

Why it matters:
    Slicers and boolean tools take the winding as the side the material is on: an inverted
    part prints as nothing, or as the space around it.

Example:
    `fixtures/inverted_cube.obj`.

How to fix:
    `meshcheck fix` flips such components outward (default step `outward`).

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import plural
from meshcheck.findings import Diagnostic

CODE = "MC403"
NAME = "inverted-solid"
SEVERITY = "error"
SUMMARY = "Closed consistently wound components with negative volume (inside out)."
FIXABLE = "outward"


def run(ctx) -> Iterator[Diagnostic]:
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
    inverted = np.flatnonzero(solid & (volume < 0))
    if inverted.size:
        faces = np.flatnonzero(np.isin(topo.face_component, inverted))
        yield Diagnostic(
            int(inverted.size),
            f"{plural(int(inverted.size), 'closed component')} face inward (volume "
            f"{float(volume[inverted].sum()):.6g})",
            ctx.face_sample(faces),
        )
