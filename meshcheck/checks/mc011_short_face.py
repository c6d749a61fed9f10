"""Face records with fewer than three vertices.

What it detects:
    OBJ `f` lines, PLY face lists or OFF face records with 0, 1 or 2 indices. They make no
    triangle; meshcheck counts them here instead of dropping them silently.

Why it matters:
    A face of two indices is a writer bug; readers disagree on whether it is an error, a line
    or nothing, so the same file means different things in different tools.

Example:
    `fixtures/hostile/obj_short_faces.obj`; `trimesh/notenoughindices.obj` in the corpus.

How to fix:
    Delete those records (`meshcheck fix` writes only the triangles it analysed).

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context
from meshcheck.model import Diagnostic

CODE = "MC011"
NAME = "short-face"
SEVERITY = "warning"
SUMMARY = "Face records with fewer than three vertex indices."
FIXABLE = "rewrite"


def run(ctx: Context) -> Iterator[Diagnostic]:
    source = ctx.mesh.source
    if source.short_faces:
        yield Diagnostic(
            source.short_faces,
            f"{source.short_faces} face records have fewer than 3 indices and make no triangle",
            source.short_face_records[: ctx.options.sample_size],
        )
