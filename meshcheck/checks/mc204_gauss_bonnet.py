"""The angle defects do not sum to 2πχ (discrete Gauss–Bonnet).

What it detects:
    For a triangulated surface the angle defects — 2π minus the angles around an interior
    vertex, π minus them at a boundary vertex — sum exactly to 2πχ. This is checked within a
    tolerance scaled to the face count. Since every triangle's angles sum to π, the identity
    reduces to counting: it fails exactly when the boundary vertices do not match the
    boundary edges minus the excess incidences — a pinch vertex on a boundary, duplicated
    faces, non-manifold fans — or when a triangle has two coincident corners (its angles are
    undefined). The message gives both sums in units of π.

Why it matters:
    It is an independent geometric cross-check of the counting: when it fails on real data,
    the input is corrupt — no theorem broke — and curvature-based processing (smoothing,
    remeshing, simulation) will misbehave there.

Example:
    `fixtures/bowtie.obj` (a pinch on the boundary), `fixtures/duplicate_face.obj`.

How to fix:
    Fix the degenerate geometry (MC501) or the non-manifold configuration (MC102, MC301).

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context
from meshcheck.model import Diagnostic

CODE = "MC204"
NAME = "gauss-bonnet"
SEVERITY = "warning"
SUMMARY = "Σ angle defects ≠ 2πχ: corrupt geometry or a non-manifold configuration."


def run(ctx: Context) -> Iterator[Diagnostic]:
    import numpy as np

    topo, geom = ctx.topo, ctx.geom
    if topo.n_faces == 0 or not geom.finite:
        return
    n = ctx.real_vertices  # a polygon mesh's virtual vertices carry no angles
    angle_sum = geom.vertex_angle_sum[:n]
    corners = topo.faces.reshape(-1)
    used = np.zeros(n, dtype=bool)
    used[corners[corners < n]] = True
    on_boundary = np.zeros(n, dtype=bool)
    on_boundary[topo.edges[topo.edge_count == 1].reshape(-1)] = True  # sides: real vertices
    full = np.where(on_boundary, np.pi, 2 * np.pi)
    defect = float((full - angle_sum)[used].sum())
    chi = ctx.stats["euler_characteristic"]
    expected = 2 * np.pi * chi
    tolerance = 1e-9 * (3 * topo.n_faces) + 1e-9
    failed = not np.isfinite(defect) or abs(defect - expected) > tolerance
    if failed and ctx.polygon_shape is not None:
        # the fan's angles fold in a concave or keyhole polygon: judge each polygon's own
        from meshcheck.core.polygons import corner_angle_sums

        angle_sum = corner_angle_sums(ctx.polygon_shape, ctx.positions()[:n])
        defect = float((full - angle_sum)[used].sum())
        failed = not np.isfinite(defect) or abs(defect - expected) > tolerance
    if failed:
        # shown to the tolerance: digits below it are rounding noise, not information
        places = max(0, int(-np.floor(np.log10(tolerance / np.pi))))
        shown = round(defect / np.pi, places) + 0.0  # + 0.0 turns -0.0 into 0.0
        yield Diagnostic(
            1,
            f"Σ angle defects = {shown:.{min(places, 12)}g}π but 2πχ = {2 * chi}π (χ = {chi}): the "
            "input is not a clean surface (zero-area faces or non-manifold fans)",
        )
