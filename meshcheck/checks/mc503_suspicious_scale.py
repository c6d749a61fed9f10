"""The bounding box suggests the wrong unit.

What it detects:
    A part whose largest extent is below 1 or above 10,000 units. Most mesh formats carry no
    unit and printers assume millimetres: a part 0.05 wide is probably in metres or inches,
    one 50,000 wide in micrometres or the wrong unit altogether.

Why it matters:
    The slicer shows a speck or a part larger than the build plate; nobody notices until
    printing.

Example:
    `fixtures/tiny_cube_in_metres.stl`.

How to fix:
    Scale on export (or in the slicer) by 1000 (m → mm) or 25.4 (in → mm).

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context
from meshcheck.model import Diagnostic

CODE = "MC503"
NAME = "suspicious-scale"
SEVERITY = "info"
SUMMARY = "The bounding box is so small or large that the unit is probably wrong."


def run(ctx: Context) -> Iterator[Diagnostic]:
    geom = ctx.geom
    if not geom.finite or ctx.topo.n_faces == 0:
        return
    extent = float((geom.bbox_max - geom.bbox_min).max())
    unit = ctx.mesh.source.unit
    if unit is not None:  # the file says its unit (3MF, glTF): judge the size in millimetres
        from meshcheck.io.scene import MM_PER_UNIT

        extent *= MM_PER_UNIT.get(unit, 1.0)
        if 1 <= extent <= 10_000:
            return
        yield Diagnostic(
            1,
            f"the part is {extent:.3g} mm across (the file's unit is {unit}): "
            + ("smaller than a printer can make" if extent < 1 else "larger than any build volume"),
        )
        return
    if 0 < extent < 1:
        yield Diagnostic(
            1,
            f"the part is {extent:.3g} units across: in millimetres that is "
            "tiny — metres (×1000) or inches (×25.4)?",
        )
    elif extent > 10_000:
        yield Diagnostic(
            1,
            f"the part is {extent:.3g} units across: larger than any build "
            "volume in millimetres — micrometres, or a wrong unit?",
        )
