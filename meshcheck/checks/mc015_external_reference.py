"""The file names other files (materials, textures) that meshcheck never opens.

What it detects:
    OBJ `mtllib`/`maplib` lines. The names are reported; the files are not read, so a mesh
    cannot make meshcheck read `/dev/zero` or `../../etc/passwd`.

Why it matters:
    A model that depends on side files travels incomplete when only the mesh is copied; for
    validation it is information, not a defect.

Example:
    `fixtures/textured_uv_seams.obj`.

How to fix:
    Nothing to fix; ship the material files with the mesh if they matter.

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context
from meshcheck.model import Diagnostic

CODE = "MC015"
NAME = "external-reference"
SEVERITY = "info"
SUMMARY = "The file names material/texture files; they are never opened."


def run(ctx: Context) -> Iterator[Diagnostic]:
    names = ctx.mesh.source.external_references
    if names:
        shown = ", ".join(repr(n) for n in names[:3])
        yield Diagnostic(len(names), f"refers to {shown} (not opened)")
