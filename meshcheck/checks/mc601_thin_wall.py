"""Walls thinner than the printer can lay down.

What it detects:
    Faces whose wall thickness — the diameter of the largest ball inside the solid that
    touches the face (the inscribed-ball definition: exact for a flat plate, its rim faces
    included, and never zero at a convex edge) — is below the profile's minimum wall
    (`--min-wall`, or `--printer`'s). Runs only with print readiness on, on a closed,
    consistently wound solid that does not cross itself (anything else is reported first).

Why it matters:
    A slicer drops walls thinner than its extrusion width without a word (PrusaSlicer #2684,
    #7447; Cura #15219 asks for this warning): the part prints with the wall missing.
    Thinner than the profile's unprintable wall (a single nozzle width for FDM), the wall
    cannot be printed at all, and the finding is an error.

Example:
    `fixtures/thin_plate.stl` (a 0.5 mm plate against `--printer fdm-0.4`'s 0.8 mm).

How to fix:
    Thicken the wall in the CAD model to at least the minimum wall, or print with a smaller
    nozzle (`--printer fdm-0.4` instead of `fdm-0.6`) or another process.

Options:
    `--printer`, `--min-wall`, `--unprintable-wall`.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context, plural
from meshcheck.model import Diagnostic

CODE = "MC601"
NAME = "thin-wall"
SEVERITY = "warning"
SUMMARY = "Walls are thinner than the printer profile's minimum wall."
OPTIONS = ("printer", "min-wall", "unprintable-wall")


def run(ctx: Context) -> Iterator[Diagnostic]:
    printing = ctx.cache.get("print")
    if printing is None or printing.thickness is None or not printing.thin_faces.size:
        return
    profile = ctx.options.print_profile
    thinnest = printing.min_wall_thickness
    area = printing.thin_wall_area
    faces = printing.thin_faces
    unprintable = printing.unprintable_faces
    words = (
        f"{plural(int(faces.size), 'face')} ({area:.4g} mm²) on walls thinner than "
        f"{profile.min_wall:g} mm, the thinnest {thinnest:.3g} mm"
    )
    if unprintable.size:
        yield Diagnostic(
            int(faces.size),
            words + f": {int(unprintable.size)} below {profile.unprintable_wall:g} mm, which "
            f"{profile.name if profile.name != 'custom' else 'the printer'} cannot print at all",
            ctx.geometry_sample(unprintable),
            severity="error",
        )
    else:
        yield Diagnostic(
            int(faces.size), words + " (the slicer may leave them out)", ctx.geometry_sample(faces)
        )
