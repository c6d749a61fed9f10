"""Overhangs that need supports.

What it detects:
    Faces whose outward normal points down more steeply than the profile allows: the face's
    angle from the vertical exceeds the maximum overhang (`--max-overhang`, or `--printer`'s;
    45° for FDM), i.e. the normal is closer to −Z than 90° − max overhang. A face exactly at
    the limit is not an overhang, and faces on the bed (at the part's lowest z) never are.
    Reported with their total area, in the file's own orientation. Runs only with print
    readiness on, on a closed, consistently wound solid that does not cross itself.

Why it matters:
    Unsupported overhangs sag, curl or fail; the slicer adds supports, which cost material,
    time and surface finish where they touch. Knowing the area tells whether to reorient.

Example:
    `fixtures/t_overhang.stl` (a T whose arms overhang 200 mm² under `--printer fdm-0.4`).

How to fix:
    Reorient the part (a flat side down), add chamfers of at most the maximum overhang under
    the overhang, or enable supports in the slicer.

Options:
    `--printer`, `--max-overhang`.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context, plural
from meshcheck.model import Diagnostic

CODE = "MC602"
NAME = "overhang"
SEVERITY = "info"
SUMMARY = "Faces overhang past the printer profile's angle and need supports."
OPTIONS = ("printer", "max-overhang")


def run(ctx: Context) -> Iterator[Diagnostic]:
    printing = ctx.cache.get("print")
    if printing is None or printing.overhang_area is None or not printing.overhang_faces.size:
        return
    limit = ctx.options.print_profile.max_overhang
    faces = printing.overhang_faces
    yield Diagnostic(
        int(faces.size),
        f"{plural(int(faces.size), 'face')} ({printing.overhang_area:.4g} mm²) overhang more "
        f"than {limit:g}° from the vertical: they need supports in this orientation",
        ctx.geometry_sample(faces),
    )
