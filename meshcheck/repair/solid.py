"""The `resolve-self-intersections` step (alone, or in the `--make-solid` preset): the solid
the nonzero winding rule fills, as a closed, outward, non-crossing surface.

The geometry is `meshcheck.core.arrangement`: faces that cross or touch (meshcheck's exact
crossing test) are cut into an arrangement, every patch's winding number is counted exactly,
and the boundary of {w ≠ 0} is kept. The cutting runs in libigl's exact CGAL remesher in a
limited child process (`engines.libigl_remesh_job`): it sees only the cut faces, never the
whole mesh. Attributes follow their faces (`steps.realign`): a face cut in pieces gives each
piece its own data, a new vertex has none.

Rounding (snap rounding): the cut points come back as float64 and are written in the
output's precision (float32 for STL). An exact arrangement has slivers far below that precision
(CAD models, which cross along edges, are full of them); rounded as they are, they fold and
cross again, and cutting them again only makes smaller slivers. So each round first merges
every cut point closer to a neighbour than `snap_distance` into it (`core.snap`: input
vertices never move), then rounds, welds points that rounded to one position, separates
touching pieces and drops shells flatter than the output can hold. The result is tested again
with the exact crossing test in the output's precision; a round that still crosses is cut
again from the rounded coordinates with a larger snap distance (up to `ROUNDS` times), a round
that merged points into an edge of more than two faces is classified again (a merged sheet
can end up inside the solid), and a result that still crosses is reported, so the proof
refuses to call it a solid.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from meshcheck.core.separate import SEPARATION
from meshcheck.repair.steps import StepRecord, engine_input, realign

#: times the rounded result is cut again when rounding made a new crossing
ROUNDS = 8
STEP = "resolve-self-intersections"
FILLS_NOTHING = (
    "the nonzero winding rule fills nothing here: every shell cancels another, bounds no "
    "volume or is flat (a doubled surface, two sheets a hair apart), so there is no solid to "
    "keep; the mesh is left as the other steps made it"
)
ENGINE = "libigl (CGAL) + meshcheck"


def resolve_step(state: Any, options: Any, progress: Any) -> Any:
    """Run the step on `state`; append its record to `progress.records`."""
    from meshcheck.core.arrangement import (
        ArrangementError,
        NotClosedError,
        make_solid,
        unbalanced_edges,
    )
    from meshcheck.core.self_intersections import self_intersecting_pairs
    from meshcheck.core.separate import drop_flat_shells, drop_planar_shells, separate_touching
    from meshcheck.core.snap import snap_new_points, weld_exact

    records = progress.records
    if state.n_faces == 0:
        records.append(StepRecord(STEP, ENGINE, "skipped", "no faces left"))
        return state
    payload, groups, n_topo = engine_input(state)
    V = np.asarray(payload["vertices"], dtype=np.float64)
    F = np.asarray(payload["faces"], dtype=np.int64)
    open_edges = unbalanced_edges(F)
    coned = (0, 0)
    n_input_faces, n_input_vertices = len(F), len(V)
    if open_edges and options.make_solid:
        # the preset: holes the hole closing left are closed by cones, and the nonzero rule
        # then decides what they bound (a flat or doubled patch cancels, bounding nothing)
        V, F, coned = close_by_cones(V, F)
        open_edges = unbalanced_edges(F)
    if open_edges:
        records.append(
            StepRecord(
                STEP,
                ENGINE,
                "refused",
                f"the surface is open ({open_edges} edges are not matched by an edge running "
                "the other way): an open surface bounds no volume, so there is no solid to keep"
                " — close its holes first (--close-holes, or --make-solid does)",
                {"open_edges": open_edges},
            )
        )
        return state
    volume_before = _signed_volume(V, F)
    remesh = _remesher(options)
    float32 = options.float32_output
    total_pairs = 0
    separated = 0
    flat_shells = 0
    snapped = 0
    rounds = 0
    vertices, faces = V, F
    # a cone's faces and apex are new: no parent, no source
    face_parent = np.where(np.arange(len(F)) < n_input_faces, np.arange(len(F)), -1)
    vertex_source = np.where(np.arange(len(V)) < n_input_vertices, np.arange(len(V)), -1)
    # shells lying in one plane (a loose triangle closed by its cone) bound nothing
    vertices, faces, kept_faces, kept_vertices, planar = drop_planar_shells(vertices, faces)
    face_parent, vertex_source = face_parent[kept_faces], vertex_source[kept_vertices]
    flat_shells += planar
    if len(faces) == 0:
        records.append(StepRecord(STEP, ENGINE, "refused", FILLS_NOTHING, {"crossing_pairs": 0}))
        return state
    first: Any = None
    fallback = ""
    crossed_rounds = 0  # rounds whose input crossed itself: each one snaps farther
    relabel = False
    while True:
        pairs = self_intersecting_pairs(vertices, faces)
        if rounds and len(pairs) == 0 and not relabel:
            break
        # (a round without crossings after a snap classifies the patches again: merging
        # points can leave a sheet inside the solid, which the nonzero rule then drops)
        try:
            solid = make_solid(vertices, faces, pairs, remesh)
        except NotClosedError as error:  # not reached for a closed input; said if it is
            records.append(StepRecord(STEP, ENGINE, "refused", str(error)))
            return state
        except ArrangementError as error:
            # the cut points rounded to float64 leave an arrangement whose winding numbers
            # disagree: libigl classifies on CGAL's exact points instead (the boundary of
            # {w > 0}; the outward step has turned shells that made w negative)
            solid = _self_union(vertices, faces, options)
            if solid is None:
                records.append(StepRecord(STEP, ENGINE, "refused", str(error)))
                return state
            fallback = str(error)
        if first is None:
            first, total_pairs = solid, len(pairs)
        rounds += 1
        # map this round's result back to the input of the step
        face_parent = face_parent[solid.parent]
        vertex_source = np.where(
            solid.source_vertex >= 0,
            vertex_source[np.maximum(solid.source_vertex, 0)],
            -1,
        )
        vertices, faces = solid.vertices, solid.faces
        # what the output's precision cannot tell apart is merged before it is rounded
        snap = snap_distance(vertices, float32, crossed_rounds)
        crossed_rounds += bool(len(pairs))
        vertices, faces, kept_faces, kept_vertices, merged = snap_new_points(
            vertices, faces, vertex_source < 0, snap
        )
        face_parent, vertex_source = face_parent[kept_faces], vertex_source[kept_vertices]
        snapped += merged
        if float32:
            # points that round to one position are one vertex to every reader of the file
            vertices = vertices.astype(np.float32).astype(np.float64)
            vertices, faces, kept_faces, kept_vertices, welded = weld_exact(vertices, faces)
            face_parent, vertex_source = face_parent[kept_faces], vertex_source[kept_vertices]
            snapped += welded
            merged += welded
        # pieces of the solid that touch along an edge or at a vertex: separate shells
        vertices, faces, copy_of, split = separate_touching(vertices, faces)
        vertex_source = vertex_source[copy_of]
        separated += split
        # shells the rounding left as two sheets a hair apart bound nothing: not kept
        vertices, faces, kept_faces, kept_vertices, flat = drop_flat_shells(
            vertices, faces, snap_distance(vertices, float32, 0)
        )
        face_parent, vertex_source = face_parent[kept_faces], vertex_source[kept_vertices]
        flat_shells += flat
        if len(faces) == 0:  # (separation and the flat-shell filter pass an empty solid on)
            records.append(
                StepRecord(STEP, ENGINE, "refused", FILLS_NOTHING, {"crossing_pairs": len(pairs)})
            )
            return state
        # merged points that left an edge on more than two faces (a sheet inside the solid,
        # which separation cannot pair) need the winding numbers again
        relabel = bool(merged) and _has_non_manifold_edges(faces)
        if float32 and split:  # the separated copies moved: round them too
            vertices = vertices.astype(np.float32).astype(np.float64)
        if rounds > ROUNDS:
            break
    remaining = len(self_intersecting_pairs(vertices, faces)) if rounds > ROUNDS else 0
    if rounds == 1 and total_pairs == 0 and len(faces) == len(F) and not coned[0]:
        unchanged = np.array_equal(np.sort(np.sort(faces, 1), 0), np.sort(np.sort(F, 1), 0))
        if unchanged:
            records.append(
                StepRecord(
                    STEP,
                    ENGINE,
                    "no change",
                    "no crossings, and every shell is on the boundary"
                    " of the solid the nonzero rule fills, wound outward",
                )
            )
            return state
    # a vertex the remesher kept keeps its tag (topo id + 1); a new one has none (0)
    vertex_tags = np.where(vertex_source >= 0, vertex_source + 1, 0).astype(np.float64)
    result = {
        "vertices": vertices,
        "faces": faces,
        "vertex_tags": vertex_tags,
        "face_tags": (face_parent + 1).astype(np.float64),
    }
    # (a polygon some of whose triangles were cut or dropped is written as triangles: the
    # writer rejoins only polygons whose fan is whole)
    new_state, _ = realign(state, groups, n_topo, result)
    volume_after = _signed_volume(vertices, faces)
    shells_before = _shells(F)
    shells_after = _shells(faces)
    message = _message(total_pairs, shells_before, shells_after, volume_before, volume_after)
    if separated:
        message += (
            f"; {separated} vertices where pieces of the solid touch (along an edge or at a "
            f"point) split, each copy moved {100 * SEPARATION:g} % of the way to its own "
            "faces' centre so the pieces are separate shells"
        )
    if coned[0]:
        message = (
            f"{coned[0]} hole{'s' if coned[0] != 1 else ''} the hole closing left "
            f"({coned[1]} boundary edges) closed by a cone from each hole's centroid; "
        ) + message
    if flat_shells:
        message += (
            f"; {flat_shells} flat shell{'s' if flat_shells != 1 else ''} (two sheets a hair "
            "apart, enclosing no volume) not kept: they bound nothing"
        )
    if snapped:
        message += (
            f"; {snapped} cut point{'s' if snapped != 1 else ''} closer to a neighbour than "
            f"{'float32' if float32 else 'float64'} output can tell apart merged into it "
            "before rounding"
        )
    if fallback:
        message += (
            f"; where {fallback.replace('the ', '', 1)}, libigl's exact self-union (CGAL) "
            "classified the pieces on exact coordinates"
        )
    if remaining:
        message += (
            f"; {remaining} crossing pairs remain after rounding the cut points to "
            f"{'float32' if float32 else 'float64'} {ROUNDS} times"
        )
    changes = {
        "crossing_pairs_resolved": total_pairs,
        "faces_cut": int(first.cut_faces) if first is not None else 0,
        "faces_before": len(F),
        "faces_after": len(faces),
        "shells_before": shells_before,
        "shells_after": shells_after,
        "rounding_rounds": rounds - 1,
        "crossing_pairs_left": remaining,
        "touching_vertices_separated": separated,
        "flat_shells_dropped": flat_shells,
        "holes_coned": coned[0],
        "points_snapped": snapped,
    }
    details = {
        "nonzero_volume_before": volume_before,
        "nonzero_volume_after": volume_after,
        "patches": int(first.patches) if first is not None else 0,
        "patches_kept": int(first.kept_patches) if first is not None else 0,
    }
    records.append(StepRecord(STEP, ENGINE, "applied", message, changes, details))
    return new_state


#: the first round snaps points closer than this many units in the last place of the output
SNAP_ULPS = 16.0
#: and each further round whose input still crossed this many times farther
SNAP_GROWTH = 4.0
#: but never farther than this fraction of the mesh's bounding-box diagonal (for a 100 mm
#: part, 10 µm: far below what a printer lays down)
SNAP_LIMIT = 1e-4


def snap_distance(vertices: np.ndarray, float32: bool, round_index: int) -> float:
    """How close two points must be to be merged in a round that follows `round_index` rounds
    whose input crossed itself: `SNAP_ULPS` units in the last place of the output's precision
    at the mesh's largest coordinate, times `SNAP_GROWTH` for each such round, at most
    `SNAP_LIMIT` of the bounding-box diagonal."""
    if len(vertices) == 0:
        return 0.0
    largest = float(np.abs(vertices).max())
    ulp = float(np.spacing(np.float32(largest))) if float32 else float(np.spacing(largest))
    diagonal = float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0)))
    return min(ulp * SNAP_ULPS * SNAP_GROWTH**round_index, SNAP_LIMIT * diagonal)


def close_by_cones(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray, tuple[int, int]]:
    """(vertices, faces, (holes, edges)): every edge used more often one way than the other
    given the triangles that balance it, each to a new apex at the centroid of its boundary
    component's vertices. The result is closed as a chain (every edge balanced: at a boundary
    vertex as many unmatched edges leave as arrive, so the apex edges cancel too)."""
    from meshcheck.core.arrangement import edge_balance
    from meshcheck.core.topology import components

    n = len(V)
    keys, net = edge_balance(F, n)
    open_keys, open_net = keys[net != 0], net[net != 0]
    if not open_keys.size:
        return V, F, (0, 0)
    lo, hi = open_keys // n, open_keys % n
    # the balancing edge runs against the surplus: hi -> lo where lo -> hi is in excess
    tail = np.repeat(np.where(open_net > 0, hi, lo), np.abs(open_net))
    head = np.repeat(np.where(open_net > 0, lo, hi), np.abs(open_net))
    _, label = components(n, lo, hi)
    on_boundary = np.unique(np.concatenate([lo, hi]))
    holes, hole_of = np.unique(label[on_boundary], return_inverse=True)
    count = np.bincount(hole_of, minlength=holes.size)
    apex = np.stack(
        [np.bincount(hole_of, V[on_boundary, k], holes.size) / count for k in range(3)], axis=1
    )
    apex_id = np.full(n, -1, dtype=np.int64)
    apex_id[on_boundary] = n + hole_of
    cones = np.stack([tail, head, apex_id[tail]], axis=1)
    return (
        np.concatenate([V, apex]),
        np.concatenate([F, cones]).astype(np.int64),
        (int(holes.size), int(open_keys.size)),
    )


def _message(pairs: int, shells_before: int, shells_after: int, before: float, after: float) -> str:
    """What the step did, in the user's words: crossings resolved, shells merged, and the
    volume of the solid kept beside the shells' summed volume (which counts an overlap twice
    and a cavity or an inverted shell negatively)."""
    merged = (
        f"{shells_before} shell{'s' if shells_before != 1 else ''} merged into {shells_after}"
        if shells_after < shells_before
        else f"{shells_before} shell{'s' if shells_before != 1 else ''} became {shells_after}"
        if shells_after != shells_before
        else f"{shells_after} shell{'s' if shells_after != 1 else ''}"
    )
    return (
        f"{pairs} crossing pair{'s' if pairs != 1 else ''} of triangles resolved: {merged}; the "
        f"solid the nonzero winding rule fills (what a slicer prints) kept, outward: volume "
        f"{after:.6g} "
        f"(the shells' signed volumes summed to {before:.6g})"
    )


def _has_non_manifold_edges(faces: np.ndarray) -> bool:
    """Whether some edge of `faces` is used by more than two faces."""
    from meshcheck.core.arrangement import _edge_keys

    if len(faces) == 0:
        return False
    keys = np.sort(_edge_keys(faces, int(faces.max()) + 1).reshape(-1))
    return bool(len(keys) > 2 and (keys[2:] == keys[:-2]).any())


def _signed_volume(V: np.ndarray, F: np.ndarray) -> float:
    if len(F) == 0:
        return 0.0
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def _shells(F: np.ndarray) -> int:
    """Shells: faces joined through shared vertices (components of the vertex graph)."""
    from meshcheck.core.topology import components

    if len(F) == 0:
        return 0
    n = int(F.max()) + 1
    _, label = components(n, F.reshape(-1), np.roll(F, -1, axis=1).reshape(-1))
    return len(np.unique(label[F[:, 0]]))


def _self_union(vertices: np.ndarray, faces: np.ndarray, options: Any) -> Any:
    """libigl's exact self-union of the mesh as an `arrangement.Solid` (None if it fails)."""
    from meshcheck.core.arrangement import Solid, _unique_rows
    from meshcheck.repair import engines

    payload = {"vertices": vertices, "faces": faces}
    try:
        result = engines.run_job("libigl", engines.LIBIGL_UNION_JOB, payload, options.limits)
    except engines.EngineError:
        return None
    out_v = np.asarray(result["vertices"], dtype=np.float64).reshape(-1, 3)
    out_f = np.asarray(result["faces"], dtype=np.int64).reshape(-1, 3)
    parent = np.asarray(result["parent"], dtype=np.int64)
    if len(out_f) == 0 or len(parent) != len(out_f) or (parent >= len(faces)).any():
        return None
    # an output vertex at an input vertex's exact position is that vertex
    _, first, member = _unique_rows(np.concatenate([vertices, out_v]))
    source = first[member[len(vertices) :]]
    source = np.where(source < len(vertices), source, -1).astype(np.int64)
    return Solid(
        vertices=out_v,
        faces=out_f,
        parent=parent,
        source_vertex=source,
        cut_faces=len(faces),
        patches=0,
        kept_patches=0,
    )


def _remesher(options: Any) -> Any:
    """The `Remesh` callable: libigl's exact remesher in a limited child process."""
    from meshcheck.repair import engines

    def remesh(vertices: np.ndarray, faces: np.ndarray) -> tuple[Any, Any, Any]:
        payload = {"vertices": vertices, "faces": faces}
        result = engines.run_job("libigl", engines.LIBIGL_JOB, payload, options.limits)
        return result["vertices"], result["faces"], result["parent"]

    return remesh
