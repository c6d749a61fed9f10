"""Faces that repeat an earlier face's three vertices.

What it detects:
    Triangles on the same vertex set as an earlier triangle, whatever their winding (after
    the weld). The count is of the repeats, beyond the first of each set.

Why it matters:
    A duplicated face makes its three edges non-manifold and z-fights in renderers; two
    oppositely wound copies are an invisible zero-thickness sheet that some engines (manifold3d)
    silently cancel, so tools disagree on the shape.

Example:
    `fixtures/duplicate_face.obj`.

How to fix:
    `meshcheck fix` removes them (default step `remove-duplicate-faces`).

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context
from meshcheck.model import Diagnostic

CODE = "MC103"
NAME = "duplicate-face"
SEVERITY = "error"
SUMMARY = "Faces that repeat an earlier face's vertices."
FIXABLE = "remove-duplicate-faces"


def run(ctx: Context) -> Iterator[Diagnostic]:
    dup = ctx.duplicate_faces
    if dup.size:
        yield Diagnostic(
            int(dup.size),
            f"{int(dup.size)} face(s) on the same vertices as an earlier face",
            ctx.face_sample(dup),
        )
