"""The file holds no triangles.

What it detects:
    A file of 0 bytes, or a well-formed file with no faces (a point cloud PLY, an OBJ of
    only `v` lines, a binary STL with a count of 0) — or one whose every triangle is
    degenerate after the weld (e.g. a `--weld-tolerance` larger than the faces).

Why it matters:
    An empty export is almost always a mistake upstream (wrong object selected, export of a
    hidden layer); a CI gate should stop it.

Example:
    An empty `.stl` file; `trimesh/empty.stl` in the shared corpus.

How to fix:
    Export again with the solid selected. Nothing for `meshcheck fix` to do.

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context
from meshcheck.model import Diagnostic

CODE = "MC002"
NAME = "empty-mesh"
SEVERITY = "error"
SUMMARY = "The file holds no triangles."


def run(ctx: Context) -> Iterator[Diagnostic]:
    triangles = ctx.mesh.faces.shape[0]
    if triangles == 0:
        vertices = ctx.mesh.vertices.shape[0]
        yield Diagnostic(1, f"no faces: the file holds {vertices} vertices and no triangles")
    elif ctx.topo.n_faces == 0:
        yield Diagnostic(
            1,
            f"no surface: all {triangles} triangles use a vertex twice (after the weld), so "
            "nothing is left to analyse",
        )
