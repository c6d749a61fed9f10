"""Edges used by only one triangle: the surface has holes.

What it detects:
    Edges with exactly one incident face, grouped into boundary loops (holes). The message
    gives the number of holes and the sizes of the largest, the sample the faces on them.

Why it matters:
    A solid for printing must be closed: a slicer cannot tell inside from outside across a
    hole and fills, skips or bridges layers unpredictably. For simulation, an open surface
    encloses no volume.
    A 3MF model object must be closed: the 3MF Core specification requires every `model`
    object to be a closed, consistently oriented 2-manifold, so a hole makes the file non-
    conforming, not only hard to print.

Example:
    `fixtures/open_box.obj` (one 4-edge hole).

How to fix:
    `meshcheck fix --close-holes MAX_EDGES` fills holes up to that boundary length. If the
    holes are hairline cracks (see MC105), `--weld-tolerance` closes them without new faces.
    When the open surface is the intent (a terrain tile), use `--allow-open`: boundary edges
    are then reported as info.

Options:
    `--allow-open` lowers the severity to info.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context, plural
from meshcheck.model import Diagnostic
from meshcheck.options import CheckOptions

CODE = "MC101"
NAME = "boundary-edge"
SEVERITY = "error"
SUMMARY = "Edges used by one face only: the surface has holes."
OPTIONS = ("allow-open",)
FIXABLE = "close-holes"


def severity(options: CheckOptions) -> str:
    """Holes are intended on an open surface (`--allow-open`): then they are info."""
    return "info" if options.allow_open else SEVERITY


def run(ctx: Context) -> Iterator[Diagnostic]:
    import numpy as np

    topo = ctx.topo
    boundary = np.flatnonzero(topo.edge_count == 1)
    if not boundary.size:
        return
    sizes = np.sort(topo.loop_sizes[topo.loop_closed])[::-1]
    paths = int((~topo.loop_closed).sum())
    on_boundary = np.isin(topo.half_edge_edge, boundary).reshape(-1, 3).any(axis=1)
    parts = []
    if sizes.size:
        shown = ", ".join(str(int(s)) for s in sizes[:5]) + (", …" if sizes.size > 5 else "")
        parts.append(f"{plural(int(sizes.size), 'hole')} (loop sizes {shown})")
    if paths:
        parts.append(
            f"{plural(paths, 'open boundary path')} ending at non-manifold edges or vertices"
        )
    yield Diagnostic(
        int(boundary.size),
        f"{'; '.join(parts)}; {plural(int(boundary.size), 'boundary edge')} in all",
        ctx.face_sample(np.flatnonzero(on_boundary)),
    )
