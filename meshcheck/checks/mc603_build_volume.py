"""The part does not fit the build volume.

What it detects:
    A part whose extents in the file's own orientation exceed the profile's build volume
    (`--build-volume XxYxZ` in mm, or `--printer`'s). The message says whether it would fit
    in another orientation (the principal axes, and turns about each axis in 1° steps: a long
    bar laid diagonally), or that no orientation can fit (the part is longer than the
    volume's diagonal). Runs on any part with print readiness on; a 3MF or glTF file of
    several objects is judged as its whole plate (the build as placed), not object by
    object.

Why it matters:
    A slicer refuses or clips a part larger than its bed, and a print farm finds out when the
    job fails to slice; a part that fits rotated only needs to be turned before slicing.

Example:
    `fixtures/long_bar.stl` (300 mm long against `--printer fdm-0.4`'s 250 × 210 × 220 mm).

How to fix:
    Rotate it as the message says, scale it, or split it into parts that are joined after
    printing.

Options:
    `--printer`, `--build-volume`.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context
from meshcheck.model import Diagnostic

CODE = "MC603"
NAME = "build-volume"
SEVERITY = "error"
SUMMARY = "The part does not fit the printer profile's build volume as it is oriented."
OPTIONS = ("printer", "build-volume")


def run(ctx: Context) -> Iterator[Diagnostic]:
    printing = ctx.cache.get("print")
    if printing is None or printing.fit is None or printing.fit.fits_as_is:
        return
    box = ctx.options.print_profile.build_volume
    size = " × ".join(f"{e:.4g}" for e in printing.extent)  # millimetres, as judged
    volume = " × ".join(f"{v:g}" for v in box)
    if printing.fit.fits_in_some_orientation:
        how = "it fits when rotated (laid along another axis or diagonally)"
    elif printing.fit.impossible:
        how = "no orientation fits: it is longer than the volume's diagonal"
    else:
        how = "no orientation tried fits"
    yield Diagnostic(1, f"the part is {size} mm, the build volume {volume} mm: {how}")
