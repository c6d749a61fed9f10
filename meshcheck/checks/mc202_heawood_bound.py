"""A closed component has too few vertices for its Euler characteristic (Heawood bound).

What it detects:
    A closed triangulated surface with Euler characteristic χ needs
    V ≥ (7 + √(49 − 24χ)) / 2 vertices (equivalently E ≤ C(V, 2) with E = 3(V − χ)), and χ ≤ 2.
    A closed component that breaks this is not a surface but corrupt data, typically
    duplicated or oppositely doubled faces (two triangles on the same three vertices).

Why it matters:
    No mathematics broke: the input is not the surface it claims to be, and any tool's
    volume or inside test on it is meaningless.

Example:
    `fixtures/pillow.obj` (2 faces on 3 vertices: χ = 2 needs V ≥ 4).

How to fix:
    Remove duplicate faces (`meshcheck fix` does it by default) and check again.

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context
from meshcheck.model import Diagnostic

CODE = "MC202"
NAME = "heawood-bound"
SEVERITY = "error"
SUMMARY = "A closed component has fewer vertices than any surface with its χ allows."


def run(ctx: Context) -> Iterator[Diagnostic]:
    import numpy as np

    topo = ctx.topo
    closed = np.flatnonzero(topo.comp_closed)
    if not closed.size:
        return
    chi = topo.comp_chi[closed]
    v = topo.comp_vertices[closed]
    e = topo.comp_edges[closed]
    with np.errstate(invalid="ignore"):
        need = (7 + np.sqrt(np.maximum(49 - 24 * chi, 0))) / 2
    bad = (chi > 2) | (v < need - 1e-9) | (e > v * (v - 1) // 2)
    if not bad.any():
        return
    k = int(np.flatnonzero(bad)[0])
    comp = int(closed[k])
    faces = np.flatnonzero(topo.face_component == comp)
    yield Diagnostic(
        int(bad.sum()),
        f"{int(bad.sum())} closed component(s) violate the Heawood bound, e.g. component {comp}: "
        f"V = {int(v[k])}, E = {int(e[k])}, χ = {int(chi[k])} needs V ≥ {need[k]:.3g} and "
        f"E ≤ C(V,2) = {int(v[k]) * (int(v[k]) - 1) // 2}: corrupt input (duplicate faces?)",
        ctx.face_sample(faces),
    )
