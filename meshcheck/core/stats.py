"""The `stats` block of a file record: measurements, with the exact names users parse.

Every number here is derived from the Topology and Geometry already computed; nothing is
re-sorted. Meanings (faces are triangles after fan triangulation, counts after the weld):
`vertices` are distinct vertices used by a face, `euler_characteristic` is V − E + F over the
analysed (non-degenerate) faces, `genus` is the sum over components of (2 − χᵢ − bᵢ)/2 and null
when a component is non-orientable or not a manifold.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from meshcheck.core.geometry import Geometry
from meshcheck.core.mesh import Mesh
from meshcheck.core.topology import Topology
from meshcheck.core.weld import Weld

STAT_NAMES = (
    "vertices",
    "unreferenced_vertices",
    "duplicate_vertices",
    "faces",
    "polygons",
    "edges",
    "boundary_edges",
    "non_manifold_edges",
    "boundary_loops",
    "euler_characteristic",
    "components",
    "genus",
    "closed",
    "orientable",
    "winding_consistent",
    "non_manifold_vertices",
    "duplicate_faces",
    "degenerate_faces",
    "zero_area_faces",
    "self_intersections",
    "self_intersecting_faces",
    "triangulation_dependent_crossings",
    "volume",
    "area",
    "bbox",
    "degree_min",
    "degree_max",
    "degree_mean",
    "degree_histogram",
    # print readiness (`--printer`, issue 27), in millimetres; null when it did not run
    "min_wall_thickness",
    "thin_wall_area",
    "overhang_area",
    "build_volume_fit",
)

#: the print-readiness stats, which `compute` leaves null (the runner fills them in)
PRINT_STATS = STAT_NAMES[-4:]


def compute(
    mesh: Mesh,
    weld: Weld,
    topo: Topology,
    geom: Geometry,
    n_degenerate: int,
    n_duplicate: int,
    zero_area: np.ndarray,
    vertices_used: int,
    n_real: int | None = None,
    polygons: int | None = None,
    degree: np.ndarray | None = None,
    sides: np.ndarray | None = None,
    crossings: tuple[int, int, int] | None = None,
) -> dict[str, Any]:
    """Assemble the stats dict in STAT_NAMES order (`vertices_used`: welded, by any face).

    For a polygon mesh (`meshcheck.core.polygons`) the topology holds virtual vertices from
    `n_real` on: edges to them are not edges of the file, `degree` is the real vertices'
    degree, and `polygons` the polygon count."""
    file_used = np.zeros(mesh.vertices.shape[0], dtype=bool)
    if mesh.corner_soup:
        file_used[:] = True
    else:
        file_used[mesh.faces.reshape(-1)] = True
    analysed_used = np.zeros(topo.n_vertices, dtype=bool)
    analysed_used[topo.faces.reshape(-1)] = True
    v_analysed = int(analysed_used.sum())
    chi = v_analysed - topo.n_edges + topo.n_faces
    closed = bool(topo.n_faces) and bool((topo.edge_count == 2).all())
    orientable = bool(topo.comp_orientable.all())
    consistent = topo.inconsistent_edges.size == 0
    n_edges = topo.n_edges
    if n_real is None:
        degree = topo.vertex_degree[analysed_used]
    else:
        # sides only: no unique fan diagonal, no virtual spoke
        n_edges = int(sides.sum()) if sides is not None else int((topo.edges[:, 1] < n_real).sum())
        degree = degree[analysed_used[:n_real]] if degree is not None else degree
    pinch = int(topo.pinch_vertices.sum())
    return {
        "vertices": int(vertices_used),
        "unreferenced_vertices": int((~file_used).sum()),
        "duplicate_vertices": int(weld.merged),
        "faces": int(mesh.faces.shape[0]),
        "polygons": int(mesh.faces.shape[0]) if polygons is None else int(polygons),
        "edges": n_edges,
        "boundary_edges": int((topo.edge_count == 1).sum()),
        "non_manifold_edges": int((topo.edge_count > 2).sum()),
        "boundary_loops": int(topo.loop_sizes.size),
        "euler_characteristic": int(chi),
        "components": topo.n_components,
        "genus": _genus(topo),
        "closed": closed,
        "orientable": orientable,
        "winding_consistent": bool(consistent),
        "non_manifold_vertices": pinch,
        "duplicate_faces": n_duplicate,
        "degenerate_faces": n_degenerate,
        "zero_area_faces": int(zero_area.sum()),
        # (pairs, faces) of the exact crossing test; None when it did not run
        "self_intersections": None if crossings is None else crossings[0],
        "self_intersecting_faces": None if crossings is None else crossings[1],
        "triangulation_dependent_crossings": None if crossings is None else crossings[2],
        "volume": _volume(topo, geom, closed and consistent and orientable),
        "area": _finite(float(geom.face_area.sum())) if geom.finite else None,
        "bbox": _bbox(geom) if geom.finite and v_analysed else None,
        "degree_min": int(degree.min()) if degree is not None and degree.size else None,
        "degree_max": int(degree.max()) if degree is not None and degree.size else None,
        "degree_mean": (
            _finite(round(float(degree.mean()), 6)) if degree is not None and degree.size else None
        ),
        "degree_histogram": _histogram(degree) if degree is not None else {},
        **dict.fromkeys(PRINT_STATS),
    }


def _genus(topo: Topology) -> int | None:
    if topo.n_components == 0:
        return None
    if not (topo.comp_orientable & topo.comp_manifold).all():
        return None
    twice = 2 - topo.comp_chi - topo.comp_loops
    if (twice % 2 != 0).any() or (twice < 0).any():
        return None
    return int((twice // 2).sum())


def _volume(topo: Topology, geom: Geometry, solid: bool) -> float | None:
    if not solid or not geom.finite:
        return None
    return _finite(float(geom.signed_volume_terms.sum()))


def _finite(value: float) -> float | None:
    return value if np.isfinite(value) else None


def _bbox(geom: Geometry) -> list[list[float]]:
    return [[float(x) for x in geom.bbox_min], [float(x) for x in geom.bbox_max]]


def _histogram(degree: np.ndarray) -> dict[str, int]:
    if not degree.size:
        return {}
    counts = np.bincount(degree)
    present = np.flatnonzero(counts)
    return {str(int(d)): int(counts[d]) for d in present}
