"""What the pictures draw: a file's model and its defects as exact geometry (HTML viewer, PNG).

The findings name elements by number; a picture needs them as positions. `defect_view` runs the
analysis once (`meshcheck.runner.inspect`) and turns its Context into arrays a viewer draws
without computing anything: the model's triangles with their shell, and one overlay per defect
class — boundary edges (holes), non-manifold edges, pinch vertices, faces to flip (inconsistent
patches and inverted shells), self-intersecting faces and, with print readiness on, faces on
walls thinner than the minimum wall and faces that overhang. Overlays carry their own coordinates,
so they stay exact when a big model is shown reduced (`reduce_for_display`, a numpy vertex
clustering to at most `DISPLAY_TRIANGLES`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from meshcheck.model import FileReport
from meshcheck.options import CheckOptions

#: a larger model is drawn reduced (the overlays stay exact); the page says so
DISPLAY_TRIANGLES = 300_000
#: overlay elements kept per class (the count drawn is said when it is less than the count found)
MAX_OVERLAY = 2_000_000

#: overlay classes in drawing order, with the check codes whose elements they are
OVERLAY_CODES: dict[str, tuple[str, ...]] = {
    "boundary": ("MC101",),
    "nonmanifold": ("MC102",),
    "pinch": ("MC301",),
    "flip": ("MC401", "MC402", "MC403"),
    "crossing": ("MC504", "MC505"),  # every crossing pair found; MC505 names the dependent ones
    "thin": ("MC601",),  # print readiness: faces on walls below the minimum wall
    "overhang": ("MC602",),  # print readiness: faces that need supports
    "changed": (),  # faces `fix` changed (its HTML page); no check code
}


@dataclass(frozen=True)
class Overlay:
    """One defect class drawn exactly: `kind` "lines" (n, 2, 3), "points" (n, 3) or
    "triangles" (n, 3, 3) float32 coordinates; `found` is the count before any cap. `shade`,
    for thin walls, is each triangle's wall thickness as a fraction of the minimum wall (n,)
    float32 in [0, 1]: the pictures draw thinner walls darker."""

    name: str
    kind: str
    coordinates: np.ndarray
    found: int
    shade: np.ndarray | None = None


@dataclass(frozen=True)
class DefectView:
    """A model and its defects, ready to draw (all coordinates float32, in the file's units)."""

    report: FileReport
    points: np.ndarray  # (V, 3) display vertices
    triangles: np.ndarray  # (F, 3) uint32 display triangles
    shell: np.ndarray  # (F,) uint32 shell (edge-connected component) of each display triangle
    n_shells: int
    full_triangles: int  # triangles of the analysed model (the display may hold fewer)
    overlays: tuple[Overlay, ...] = field(default=())

    @property
    def reduced(self) -> bool:
        return int(self.triangles.shape[0]) < self.full_triangles

    def overlay(self, name: str) -> Overlay | None:
        return next((o for o in self.overlays if o.name == name), None)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) corners of the model's box (of the overlays when there is no model)."""
        parts = [self.points.reshape(-1, 3)] + [o.coordinates.reshape(-1, 3) for o in self.overlays]
        lows, highs = [], []
        with np.errstate(invalid="ignore"):
            for part in parts:  # per array: no copy of millions of overlay points
                if part.size:
                    lows.append(np.fmin.reduce(part, axis=0))
                    highs.append(np.fmax.reduce(part, axis=0))
        if not lows:
            return np.zeros(3, np.float32), np.zeros(3, np.float32)
        low = np.fmin.reduce(np.array(lows), axis=0)  # fmin/fmax skip NaN
        high = np.fmax.reduce(np.array(highs), axis=0)
        finite = np.isfinite(low) & np.isfinite(high)
        return np.where(finite, low, 0).astype(np.float32), np.where(finite, high, 0).astype(
            np.float32
        )


def defect_view(
    path: str, options: CheckOptions, display_triangles: int = DISPLAY_TRIANGLES
) -> DefectView:
    """Analyse `path` and return what to draw. Raises MeshReadError for an unreadable file."""
    from meshcheck.runner import inspect

    report, ctx = inspect(path, options)
    return view_of(report, ctx, display_triangles)


def view_of(report: FileReport, ctx: Any, display_triangles: int = DISPLAY_TRIANGLES) -> DefectView:
    """The view of an analysis already made (a report and its Context)."""
    topo = ctx.topo
    points = np.asarray(ctx.positions(), dtype=np.float64)
    faces = np.asarray(topo.faces, dtype=np.int64).reshape(-1, 3)
    shell = np.asarray(topo.face_component, dtype=np.int64)
    overlays = (
        _lines("boundary", points, topo.edges[topo.edge_count == 1]),
        _lines("nonmanifold", points, topo.edges[topo.edge_count >= 3]),
        _points("pinch", points[np.flatnonzero(topo.pinch_vertices)]),
        _triangles("flip", points, faces[_faces_to_flip(ctx)]),
        _triangles("crossing", *_crossing_triangles(ctx, points, faces)),
        _triangles("thin", *_print_triangles(ctx, points, faces, "thin_faces"), _thin_shade(ctx)),
        _triangles("overhang", *_print_triangles(ctx, points, faces, "overhang_faces")),
    )
    full = int(faces.shape[0])
    display_points, display_faces, display_shell = points, faces, shell
    if full > display_triangles:
        display_points, display_faces, keep = reduce_for_display(points, faces, display_triangles)
        display_shell = shell[keep]
    return DefectView(
        report=report,
        points=display_points.astype(np.float32),
        triangles=display_faces.astype(np.uint32),
        shell=display_shell.astype(np.uint32),
        n_shells=int(topo.n_components),
        full_triangles=full,
        overlays=tuple(o for o in overlays if o.found),
    )


def _faces_to_flip(ctx: Any) -> np.ndarray:
    """Analysed faces `fix` would flip: the minority side of inconsistent patches (MC402),
    faces of non-orientable parts (MC401) and every face of an inverted shell (MC403)."""
    from meshcheck.checks.mc403_inverted_solid import shell_plan

    topo = ctx.topo
    flip = np.asarray(topo.face_flip, dtype=bool) | np.asarray(topo.face_in_nonorientable, bool)
    plan = shell_plan(ctx) if ctx.options.is_selected("MC403") else None
    if plan is not None:
        wrong = np.flatnonzero(plan.flip | plan.frozen)
        if wrong.size:
            flip |= np.isin(topo.face_component, wrong)
    return np.flatnonzero(flip)


def _crossing_triangles(ctx: Any, points: np.ndarray, faces: np.ndarray) -> tuple[Any, Any]:
    """(points, triangles) of every face in a self-intersecting pair (all triangles of a
    crossing polygon, in a polygon mesh)."""
    found = ctx.crossings
    if found is None or not found.n_pairs:
        return points, faces[:0]
    if ctx.polygon_of_geometry is None:
        return points, faces[np.unique(found.pairs.reshape(-1))]
    polygons = np.unique(ctx.polygon_of_geometry[found.pairs.reshape(-1)])
    measured = np.flatnonzero(np.isin(ctx.polygon_of_geometry, polygons))
    triangles = np.asarray(ctx.mesh.faces)[ctx.geometry_faces[measured]]
    return np.asarray(ctx.mesh.vertices, dtype=np.float64), triangles


def _print_triangles(
    ctx: Any, points: np.ndarray, faces: np.ndarray, which: str
) -> tuple[np.ndarray, np.ndarray]:
    """(points, triangles) of the measured faces print readiness found (`which`: the
    `PrintReadiness` field, thin or overhanging faces); none when it did not run."""
    printing = (ctx.cache or {}).get("print")
    if printing is None or not len(getattr(printing, which)):
        return points, faces[:0]
    ids = np.asarray(getattr(printing, which), dtype=np.int64)
    if ctx.polygon_of_geometry is None:  # measured faces are the topology's triangles
        return points, faces[ids]
    triangles = np.asarray(ctx.mesh.faces)[ctx.geometry_faces[ids]]
    return np.asarray(ctx.mesh.vertices, dtype=np.float64), triangles


def _thin_shade(ctx: Any) -> np.ndarray | None:
    """Each thin face's wall thickness as a fraction of the minimum wall, one per triangle
    of `_print_triangles(…, "thin_faces")`, in its order."""
    printing = (ctx.cache or {}).get("print")
    profile = ctx.options.print_profile
    min_wall = getattr(profile, "min_wall", None)
    if printing is None or printing.thickness is None or not min_wall:
        return None
    ids = np.asarray(printing.thin_faces, dtype=np.int64)
    fraction = np.clip(np.nan_to_num(printing.thickness[ids] / min_wall), 0.0, 1.0)
    return fraction.astype(np.float32)


def _lines(name: str, points: np.ndarray, edges: np.ndarray) -> Overlay:
    kept = edges[:MAX_OVERLAY]
    return Overlay(name, "lines", points[kept].astype(np.float32), int(edges.shape[0]))


def _points(name: str, at: np.ndarray) -> Overlay:
    return Overlay(name, "points", at[:MAX_OVERLAY].astype(np.float32), int(at.shape[0]))


def _triangles(
    name: str, points: np.ndarray, triangles: np.ndarray, shade: np.ndarray | None = None
) -> Overlay:
    kept = triangles[:MAX_OVERLAY]
    return Overlay(
        name, "triangles", points[kept].astype(np.float32), int(triangles.shape[0]),
        None if shade is None else shade[:MAX_OVERLAY],
    )  # fmt: skip


def reduce_for_display(
    points: np.ndarray, faces: np.ndarray, target: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A vertex-clustering reduction to at most `target` triangles: (points, triangles, kept)
    where `kept` are the source faces the display triangles come from.

    Vertices are snapped to a grid and each cell's vertices merged at their mean; triangles
    whose corners fall in fewer than three cells vanish. The grid starts where a closed
    surface would keep about `target` triangles and coarsens until the count fits.
    """
    finite = np.isfinite(points).all(axis=1)
    low = points[finite].min(axis=0) if finite.any() else np.zeros(3)
    high = points[finite].max(axis=0) if finite.any() else np.ones(3)
    extent = float((high - low).max()) or 1.0
    cells = max(8, int(np.sqrt(target / 2.0)))
    safe = np.where(finite[:, None], points, low)
    while True:
        size = extent / cells
        grid = np.floor((safe - low) / size).astype(np.int64)
        key = (grid[:, 0] * (cells + 1) + grid[:, 1]) * (cells + 1) + grid[:, 2]
        unique, cluster = np.unique(key, return_inverse=True)
        clustered = cluster.reshape(-1)[faces]
        alive = (
            (clustered[:, 0] != clustered[:, 1])
            & (clustered[:, 1] != clustered[:, 2])
            & (clustered[:, 0] != clustered[:, 2])
        )
        if int(alive.sum()) <= target or cells <= 8:
            break
        cells = max(8, int(cells * 0.7))
    kept = np.flatnonzero(alive)
    if kept.size > target:
        kept = kept[:target]
    counts = np.bincount(cluster, minlength=unique.size).astype(np.float64)
    centres = (
        np.stack(
            [np.bincount(cluster, weights=safe[:, k], minlength=unique.size) for k in range(3)],
            axis=1,
        )
        / np.maximum(counts, 1.0)[:, None]
    )
    return centres, clustered[kept], kept
