"""Closed shells wound outward inside solid material: more solid, not a cavity.

What it detects:
    Closed, consistently wound shells that lie inside another shell's material and are wound
    outward too, so the winding number inside them is 2 or more. Slicers fill by the nonzero
    rule, so such a shell is simply more solid (an embedded part, an overlapping body of an
    assembly) and the printed part is the same with or without it.

Why it matters:
    If the shell was meant as a cavity (a hollow, a channel), it is wound the wrong way for
    one: the part prints solid there. If it was meant as an embedded solid, nothing is wrong.
    meshcheck cannot know which was meant, so it says so and never flips it.

Example:
    `fixtures/embedded_blocks.obj` (two blocks inside a block, all wound outward); the same
    as `hollow_cube.obj` with its cavity reversed.

How to fix:
    Nothing, if the shell is meant as solid. For a cavity, reverse that shell's winding in
    the modelling tool; `meshcheck fix` never does it by default (it would change the part).

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context, plural
from meshcheck.model import Diagnostic

CODE = "MC407"
NAME = "nested-solid"
SEVERITY = "warning"
SUMMARY = "Closed shells wound outward inside solid material (filled as solid, not cavities)."


def run(ctx: Context) -> Iterator[Diagnostic]:
    import numpy as np

    from meshcheck.checks.mc403_inverted_solid import shell_plan

    found = shell_plan(ctx)
    if found is None:
        return
    nested = np.flatnonzero(found.doubled & ~found.flip & ~found.frozen)
    if not nested.size:
        return
    faces = np.flatnonzero(np.isin(ctx.topo.face_component, nested))
    yield Diagnostic(
        int(nested.size),
        f"{plural(int(nested.size), 'shell')} inside solid material wound outward: slicers "
        "fill them as solid (winding number 2); a cavity there would be wound inward",
        ctx.face_sample(faces),
    )
