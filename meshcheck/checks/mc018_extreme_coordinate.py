"""Finite coordinates outside the range where float geometry is exact: huge or subnormal.

What it detects:
    Vertices with a coordinate of magnitude 1e100 or more (products of three such numbers,
    as in a volume, overflow float64 at 1.8e308; squares overflow from 1.3e154), and vertices
    with a subnormal coordinate: non-zero but below the smallest normal number of the
    precision the file stores (1.18e-38 for float32, 2.2e-308 for float64). NaN and ±inf are
    MC004. Area and volume that overflow are reported as null, never as inf.
    With `--weld-tolerance`, such coordinates make the file an MC018 error record: the
    distances the weld needs cannot be computed.

Why it matters:
    No real part is 1e100 millimetres across or 1e-40 thin: such numbers are almost always
    binary data read at the wrong offset or with the wrong type, or a unit error by many
    orders of magnitude. Downstream tools that compute in float32 (most slicers and GPUs)
    overflow already near 1.8e19 (squared) and flush subnormals to zero, which welds or
    collapses vertices silently.

Example:
    `fixtures/hostile/obj_huge_coordinates.obj`, `fixtures/hostile/stl_float32_subnormal.stl`.

How to fix:
    Re-export with the right unit, or find the exporter step that wrote garbage. `meshcheck
    fix` does not invent coordinates.

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context, plural
from meshcheck.model import Diagnostic

CODE = "MC018"
NAME = "extreme-coordinate"
SEVERITY = "warning"
SUMMARY = "Finite coordinates so large that products overflow, or subnormal (misread data)."

HUGE = 1e100


def run(ctx: Context) -> Iterator[Diagnostic]:
    import numpy as np

    vertices = ctx.mesh.vertices
    if not vertices.size:
        return
    precision = ctx.mesh.source.float_precision
    tiny = float(np.finfo(np.float32 if precision == "float32" else np.float64).tiny)
    if ctx.weld.mode == "exact":  # each file vertex has the coordinates of a welded vertex
        chunks = np.array_split(ctx.file_vertex, max(1, ctx.file_vertex.size // 2**18))
        if not any(_any_extreme(vertices[ids], tiny) for ids in chunks):
            return
    magnitude = np.abs(vertices)
    finite_mask = np.isfinite(magnitude)
    finite = magnitude.reshape(-1) if finite_mask.all() else magnitude[finite_mask]
    if not finite.size:
        return
    smallest = np.where(finite > 0, finite, np.inf).min()
    if finite.max() < HUGE and smallest >= tiny:
        return  # the common case: one pass, nothing to report
    magnitude = np.where(np.isfinite(magnitude), magnitude, 0.0)
    huge = np.flatnonzero((magnitude >= HUGE).any(axis=1))
    if huge.size:
        null = [k for k in ("area", "volume") if ctx.stats.get(k) is None]
        consequence = f"; {' and '.join(null)} reported as null" if null else ""
        yield Diagnostic(
            int(huge.size),
            f"{plural(int(huge.size), 'vertex', 'vertices')} with coordinates of magnitude "
            f"≥ {HUGE:g} (largest {float(magnitude.max()):.3g}): lengths, areas and volumes "
            f"overflow float arithmetic{consequence}",
            tuple(int(i) for i in huge[: ctx.options.sample_size]),
        )
    subnormal = np.flatnonzero(((magnitude > 0) & (magnitude < tiny)).any(axis=1))
    if subnormal.size:
        yield Diagnostic(
            int(subnormal.size),
            f"{plural(int(subnormal.size), 'vertex', 'vertices')} with subnormal coordinates "
            f"(non-zero, below {tiny:.3g}, the smallest normal {precision}): precision is lost; "
            "usually misread binary data",
            tuple(int(i) for i in subnormal[: ctx.options.sample_size]),
        )


def _any_extreme(vertices, tiny: float) -> bool:
    """Whether some coordinate may be huge or subnormal (True also for NaN/inf: look closer)."""
    import numpy as np

    magnitude = np.abs(vertices)
    largest = magnitude.max(initial=0.0)
    if not largest < HUGE:  # also NaN and inf, which the full pass sets aside
        return True
    small = magnitude < tiny
    return bool(small.any() and (magnitude[small] > 0).any())
