"""Closed shells wound against the nonzero winding rule: they make the winding number negative.

What it detects:
    Closed, consistently wound components that make the winding number of the space they
    enclose negative — the one way a shell can be wound wrongly when shells combine as slicers
    fill them (the nonzero rule: solid wherever the winding number is not zero). Each shell
    adds +1 (wound outward, positive volume) or −1 (inward) to the winding number of what it
    encloses; enclosure is decided by ray parity of sample points against each shell whose
    bounding box contains them. So an outer shell wound inward is reported, and so is every
    shell inside it that is wound along with it (an inside-out hollow part: both shells). A
    cavity (an inward shell inside an outward one) passes; an outward shell inside an outward
    shell is more solid, not an error (MC407 says so). Shells that may cross each other are
    judged, but `fix` does not flip them.

Why it matters:
    Slicers and boolean tools take the winding as the side the material is on: an inverted
    part prints as nothing, or as the space around it.

Example:
    `fixtures/inverted_cube.obj` (inside out). The fixture hollow_cube.obj (a correct hollow
    part) passes.

How to fix:
    `meshcheck fix` (default step `outward`) gives each reported shell the sign that makes
    every winding number non-negative while the nonzero rule fills exactly what it filled
    before: the printed part never changes.

Options:
    None.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING

from meshcheck.checks.base import Context, plural
from meshcheck.model import Diagnostic

if TYPE_CHECKING:
    from meshcheck.core.nesting import Plan

CODE = "MC403"
NAME = "inverted-solid"
SEVERITY = "error"
SUMMARY = "Closed shells that make the winding number negative (an outer shell wound inward)."
FIXABLE = "outward"


def shell_plan(ctx: Context) -> Plan | None:
    """The winding-rule plan of the file's closed shells (computed once per file), or None."""
    if "shell_plan" in ctx.cache:
        return ctx.cache["shell_plan"]
    import numpy as np

    topo, geom = ctx.topo, ctx.geom
    found = None
    if topo.n_faces and geom.finite:
        component = ctx.measured_component()  # geometry faces may be a polygon mesh's fans
        inside = component >= 0
        volume = np.bincount(
            component[inside],
            weights=geom.signed_volume_terms[inside],
            minlength=topo.n_components,
        )
        flips = np.bincount(
            topo.face_component, weights=topo.face_flip, minlength=topo.n_components
        )
        solid = topo.comp_closed & topo.comp_orientable & ~(flips > 0)
        if (solid & (volume < 0)).any() or solid.sum() >= 2:
            from meshcheck.core.nesting import plan

            crossing = None
            if ctx.crossings is not None:  # the exact answer: which shells cross which
                c = ctx.measured_component()[ctx.crossings.pairs]
                crossing = c[(c >= 0).all(axis=1)]
            found = plan(ctx.positions(), topo.faces, topo.face_component, volume, solid, crossing)
    ctx.cache["shell_plan"] = found
    return found


def run(ctx: Context) -> Iterator[Diagnostic]:
    import numpy as np

    found = shell_plan(ctx)
    if found is None:
        return  # one outward shell (the common case): nothing can be wound wrongly
    wrong = found.flip | found.frozen
    inverted = np.flatnonzero(wrong)
    if not inverted.size:
        return
    faces = np.flatnonzero(np.isin(ctx.topo.face_component, inverted))
    outer = int((found.winding_around[inverted] == 0).sum())
    inside = int(inverted.size) - outer
    parts = []
    if outer:
        parts.append(f"{plural(outer, 'shell')} wound inside out (inward, with nothing around)")
    if inside:
        parts.append(f"{plural(inside, 'shell')} inside an inside-out shell, wound along with it")
    frozen = int(found.frozen.sum())
    note = (
        f"; {plural(frozen, 'shell')} may cross another shell: `fix` leaves "
        f"{'it' if frozen == 1 else 'them'} as wound"
        if frozen
        else ""
    )
    yield Diagnostic(
        int(inverted.size),
        "; ".join(parts) + " (the winding number is negative inside; the nonzero rule needs "
        "it ≥ 0)" + note,
        ctx.face_sample(faces),
    )
