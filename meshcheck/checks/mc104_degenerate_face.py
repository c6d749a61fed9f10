"""Triangles that use the same vertex twice (after the weld).

What it detects:
    Faces with a repeated vertex index — as written, or because the weld merged two of their
    corners. They have no area and no orientation and are left out of the topology (edges,
    components, Euler characteristic), which this finding states.

Why it matters:
    They carry no surface but confuse adjacency: many tools count them as boundary or
    non-manifold, others drop them on import, so counts differ between tools.

Example:
    `fixtures/degenerate_face.obj`.

How to fix:
    `meshcheck fix` removes them (default step `remove-degenerate-faces`).

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context
from meshcheck.model import Diagnostic

CODE = "MC104"
NAME = "degenerate-face"
SEVERITY = "warning"
SUMMARY = "Faces with a repeated vertex (after the weld); left out of the topology."
FIXABLE = "remove-degenerate-faces"


def run(ctx: Context) -> Iterator[Diagnostic]:
    bad = ctx.degenerate_faces
    if bad.size:
        yield Diagnostic(
            int(bad.size),
            f"{int(bad.size)} face(s) use a vertex twice and are left out of the topology",
            ctx.triangle_sample(bad),
        )
