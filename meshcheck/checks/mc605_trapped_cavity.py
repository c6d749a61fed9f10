"""A closed hollow that traps resin or powder.

What it detects:
    A closed inner void — a shell wound inward, enclosed by the solid, with no opening — in
    a part held to a resin or powder-bed profile (`--printer resin` or `sls`, or config
    `[printer] trapped-cavities = true`). Reported with each void's volume. Runs only on a
    closed, consistently wound solid that does not cross itself.

Why it matters:
    Uncured resin stays trapped in the hollow (it leaks or cracks the part later, and the
    closed cavity makes suction forces during peeling); in SLS the unsintered powder cannot
    be removed. Printing services reject such parts or add drain holes themselves.

Example:
    `fixtures/hollow_cube.obj` under `--printer resin` (a 3 mm cube with a 1 mm void).

How to fix:
    Add at least one drain hole (two for resin, so air can enter: 2–3 mm across) from each
    void to the outside, or make the part solid.

Options:
    `--printer`.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context, plural
from meshcheck.model import Diagnostic

CODE = "MC605"
NAME = "trapped-cavity"
SEVERITY = "warning"
SUMMARY = "A closed inner void would trap resin or powder (no drain hole)."
OPTIONS = ("printer",)


def run(ctx: Context) -> Iterator[Diagnostic]:
    import numpy as np

    printing = ctx.cache.get("print")
    if printing is None or not printing.cavities:
        return
    volumes = ", ".join(f"{c.volume:.4g}" for c in printing.cavities[:5])
    more = "…" if len(printing.cavities) > 5 else ""
    faces = np.concatenate([c.faces for c in printing.cavities])
    yield Diagnostic(
        len(printing.cavities),
        f"{plural(len(printing.cavities), 'closed inner void')} with no opening "
        f"({volumes}{more} mm³): resin or powder stays trapped — add drain holes",
        ctx.geometry_sample(faces),
    )
