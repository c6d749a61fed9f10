"""Triangles with (numerically) zero area: three distinct but collinear vertices.

What it detects:
    Faces with distinct vertices whose doubled area is at most `zero_area_ratio` (1e-12)
    times the square of their longest edge — the height is below a millionth of the length.
    (Faces that repeat a vertex are MC104.)

Why it matters:
    Their normal is undefined: slicers and boolean tools divide by zero, renderers shade
    garbage, FEM solvers get singular elements.

Example:
    `fixtures/zero_area_face.obj`.

How to fix:
    Collapse them (edge collapse in a mesh editor); `meshcheck fix` does not move vertices.

Options:
    `zero_area_ratio`.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context, plural
from meshcheck.model import Diagnostic

CODE = "MC501"
NAME = "zero-area-face"
SEVERITY = "warning"
SUMMARY = "Faces with three distinct but collinear vertices (no area)."


def run(ctx: Context) -> Iterator[Diagnostic]:
    import numpy as np

    if not ctx.geom.finite:
        return
    bad = np.flatnonzero(ctx.zero_area)
    if bad.size:
        yield Diagnostic(
            int(bad.size),
            f"{plural(int(bad.size), 'face')} with zero area",
            ctx.geometry_sample(bad),
        )
