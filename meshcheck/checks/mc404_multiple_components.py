"""The mesh has more than one edge-connected component (shell).

What it detects:
    More than one component of faces connected through shared edges, when no
    `--expect-components` is given. Two solids touching only at a vertex are two components.

Why it matters:
    Often intended (an assembly, text on a plate), sometimes not (a stray triangle, a loose
    sliver left by a boolean). Printed, every shell is a separate body.

Example:
    `fixtures/two_shells.stl`.

How to fix:
    If intended, say so with `--expect-components N`. Otherwise
    `meshcheck fix --remove-small-components FACES` or `--keep-largest`.

Options:
    `--expect-components N` replaces this with MC405.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context
from meshcheck.model import Diagnostic

CODE = "MC404"
NAME = "multiple-components"
SEVERITY = "info"
SUMMARY = "More than one edge-connected component (shell)."
OPTIONS = ("expect-components",)
FIXABLE = "remove-small-components"


def run(ctx: Context) -> Iterator[Diagnostic]:
    import numpy as np

    topo = ctx.topo
    if ctx.options.expect_components is not None or topo.n_components <= 1:
        return
    sizes = np.sort(topo.comp_faces)[::-1]
    shown = ", ".join(str(int(s)) for s in sizes[:5]) + (", …" if sizes.size > 5 else "")
    yield Diagnostic(topo.n_components, f"{topo.n_components} components (faces: {shown})")
