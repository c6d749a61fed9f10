"""Vertices that no face uses.

What it detects:
    Entries of the vertex list that no face refers to (counted in the file's own numbering,
    before the weld). They are kept out of V in the Euler characteristic.

Why it matters:
    Harmless for printing, but they inflate files, distort vertex counts and bounding boxes in
    tools that include them (Open3D's Euler characteristic counts them), and often are the
    leftovers of a face deletion that went wrong.

Example:
    `fixtures/unreferenced_vertices.obj`.

How to fix:
    `meshcheck fix` removes them (step `remove-unreferenced`).

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context
from meshcheck.model import Diagnostic

CODE = "MC006"
NAME = "unreferenced-vertex"
SEVERITY = "warning"
SUMMARY = "Vertices that no face uses."
FIXABLE = "remove-unreferenced"


def run(ctx: Context) -> Iterator[Diagnostic]:
    import numpy as np

    if not ctx.stats["unreferenced_vertices"]:
        return  # the stats counted them already
    n = ctx.mesh.vertices.shape[0]
    used = np.zeros(n, dtype=bool)
    used[ctx.mesh.faces.reshape(-1)] = True
    unused = np.flatnonzero(~used)
    if unused.size and ctx.mesh.faces.size:
        sample = tuple(int(i) for i in unused[: ctx.options.sample_size])
        yield Diagnostic(
            int(unused.size), f"{unused.size} of {n} vertices are used by no face", sample
        )
