"""The repair steps: each takes a MeshState and returns a new one plus a record of what it did.

Default steps apply the exact answers meshcheck's own core already holds (engine "meshcheck"):
the exact weld (`meshcheck.core.weld`), duplicate and degenerate faces (the same keys `meshcheck
check` uses), unreferenced vertices, the faces to flip per orientable patch (the orientation
double cover in `meshcheck.core.topology`) and the sign of each closed component's volume. That is
safer than an engine's heuristics: what check reports is exactly what is changed.

Opt-in steps that add or remove geometry go to pymeshlab in a child process (`engines`), and
`realign` maps the engine's result back onto the state through the vertex/face tags, so corner
attributes stay with their corners and a face the engine re-wound is re-wound with its data.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from meshcheck.core.attributed import MeshState, degenerate_mask, duplicate_mask
from meshcheck.core.weld import exact_groups, renumber_by_first_use

#: How far (as a fraction of the way to its fan's centre) a split vertex copy is moved, so that
#: an exact weld (what `meshcheck check` and slicers do) cannot join the copies again.
SPLIT_OFFSET = 1e-3
#: More boundary loops than this are loose triangles, not holes: close-holes refuses them.
MAX_HOLES = 100_000

_PERMS = np.array([[0, 1, 2], [1, 2, 0], [2, 0, 1], [0, 2, 1], [2, 1, 0], [1, 0, 2]])
_FACE_DEFAULTS: dict[str, Any] = {
    "polygon": -1,
    "fan": 0,
    "flipped": False,
    "group": -1,
    "stl_attribute": 0,
    "stl_solid": -1,  # an added face: the STL writer gives it a neighbour's solid
}


@dataclass(frozen=True)
class StepRecord:
    """One step as the report shows it."""

    name: str
    engine: str  # "meshcheck", "pymeshlab", "manifold3d", "pymeshlab + meshcheck"
    status: str  # "applied", "no change", "skipped", "refused"
    message: str
    changes: dict[str, int] = field(default_factory=dict)
    details: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "engine": self.engine,
            "status": self.status,
            "message": self.message,
            "changes": dict(self.changes),
            "details": self.details,
        }


def _plural(n: int, word: str, many: str | None = None) -> str:
    return f"{n} {word if n == 1 else (many or word + 's')}"


# -- default steps (engine: meshcheck) ---------------------------------------------------------


def weld(state: MeshState) -> tuple[MeshState, StepRecord]:
    """Merge vertices at identical coordinates (and identical carried vertex properties)."""
    n = state.n_vertices
    if n == 0:
        return state, StepRecord("weld", "meshcheck", "no change", "no vertices")
    position = exact_groups(state.vertices)
    if state.vertex_data is not None:
        data = np.ascontiguousarray(state.vertex_data)
        record = data.view(np.dtype((np.void, data.dtype.itemsize))).ravel()
        _, attr = np.unique(record, return_inverse=True)
        pairs = np.stack([position, attr.reshape(-1)], axis=1)
        _, label = np.unique(pairs, axis=0, return_inverse=True)
        label = renumber_by_first_use(label.reshape(-1))
    else:
        label = position
    n_new = int(label.max()) + 1
    n_positions = int(position.max()) + 1
    if n_new == n:
        return state, StepRecord("weld", "meshcheck", "no change", "no two vertices coincide")
    keep = np.full(n_new, n, dtype=np.int64)
    np.minimum.at(keep, label, np.arange(n, dtype=np.int64))
    apart = n_new - n_positions
    message = f"merged {_plural(n - n_new, 'vertex', 'vertices')} at identical coordinates"
    if apart:
        message += (
            f"; {_plural(apart, 'coincident vertex', 'coincident vertices')} kept apart because "
            "their carried properties differ (one vertex to the topology)"
        )
    return state.renumber(label, keep), StepRecord(
        "weld",
        "meshcheck",
        "applied",
        message,
        {"vertices_merged": n - n_new, "vertices_kept_apart": apart},
    )


def remove_duplicate_faces(state: MeshState) -> tuple[MeshState, StepRecord]:
    """Remove faces on the same vertices as an earlier face (any winding). A polygon of the
    input is one face here: its fan triangles go only when the whole polygon repeats an
    earlier one (two fans may share a diagonal triangle without any polygon repeating)."""
    topo, _, _ = state.topo_faces()
    if not state.n_faces:
        dup = np.zeros(0, dtype=bool)
    elif _has_polygons(state):
        dup = _duplicate_polygons(state, topo)
    else:
        dup = duplicate_mask(topo, ~degenerate_mask(topo))
    count = int(dup.sum())
    if not count:
        return state, StepRecord("remove-duplicate-faces", "meshcheck", "no change", "none found")
    return state.take(~dup), StepRecord(
        "remove-duplicate-faces",
        "meshcheck",
        "applied",
        f"removed {_plural(count, 'face')} repeating an earlier face's vertices (kept the first)",
        {"faces_removed": count},
    )


def _fan_artifacts(state: MeshState, topo: np.ndarray) -> np.ndarray:
    """Fan triangles (p0, p_k+1, p_k+2) whose repeated vertex is no zero-length side of their
    polygon: only a diagonal of the fan runs between the repeated corners."""
    poly, fan, flipped = state.per_face["polygon"], state.per_face["fan"], state.per_face["flipped"]
    sizes = state.extras.polygon_sizes
    known = (poly >= 0) & (poly < sizes.size)
    n = np.where(known, sizes[np.clip(poly, 0, max(sizes.size - 1, 0))], 3)
    corner = topo.copy()
    corner[flipped] = corner[flipped][:, [0, 2, 1]]  # as the fan was written
    apex, first, second = corner[:, 0], corner[:, 1], corner[:, 2]
    side = first == second  # p_k+1 → p_k+2 is always a side
    side |= (fan == 0) & (apex == first)  # p0 → p1
    side |= (fan == n - 3) & (apex == second)  # p_n-1 → p0
    return known & (n >= 4) & ~side


def _has_polygons(state: MeshState) -> bool:
    """Whether some input polygon (4+ sides) is still here as several fan triangles."""
    poly = state.per_face["polygon"]
    valid = poly[poly >= 0]
    return bool(valid.size) and bool((np.bincount(valid) > 1).any())


def _duplicate_polygons(state: MeshState, topo: np.ndarray) -> np.ndarray:
    """Faces of units (an input polygon's triangles, or a lone triangle) whose vertex set
    repeats an earlier unit's."""
    from meshcheck.core.polygons import repeated_vertex_sets

    poly = state.per_face["polygon"]
    count = np.bincount(poly[poly >= 0]) if (poly >= 0).any() else np.zeros(0, dtype=np.int64)
    grouped = (poly >= 0) & (count[np.maximum(poly, 0)] > 1 if count.size else False)
    unit = np.where(grouped, poly, count.size + np.arange(poly.size))
    # units numbered by their first face, so "earlier" means earlier in the state
    first = np.full(int(unit.max()) + 1, poly.size, dtype=np.int64)
    np.minimum.at(first, unit, np.arange(poly.size))
    rank = np.empty_like(first)
    rank[np.argsort(first, kind="stable")] = np.arange(first.size)
    unit = rank[unit]
    pairs = np.unique(np.stack([np.repeat(unit, 3), topo.reshape(-1)], axis=1), axis=0)
    sizes = np.bincount(pairs[:, 0], minlength=first.size)
    present = sizes > 0
    starts = np.concatenate(([0], np.cumsum(sizes)[:-1]))
    repeated = repeated_vertex_sets(pairs[:, 1], sizes[present], starts[present])
    bad = np.zeros(first.size, dtype=bool)
    bad[np.flatnonzero(present)[repeated]] = True
    return bad[unit]


def remove_degenerate_faces(state: MeshState) -> tuple[MeshState, StepRecord]:
    """Remove faces that use a vertex twice (after the weld). A fan triangle of an input
    polygon goes only when that is a zero-length side of the polygon: a keyhole's fan
    revisits its apex without the polygon being degenerate, and is written back whole."""
    topo, _, _ = state.topo_faces()
    bad = degenerate_mask(topo) if state.n_faces else np.zeros(0, dtype=bool)
    if bad.any() and _has_polygons(state):
        bad &= ~_fan_artifacts(state, topo)
    count = int(bad.sum())
    if not count:
        return state, StepRecord("remove-degenerate-faces", "meshcheck", "no change", "none found")
    return state.take(~bad), StepRecord(
        "remove-degenerate-faces",
        "meshcheck",
        "applied",
        f"removed {_plural(count, 'face')} using a vertex twice",
        {"faces_removed": count},
    )


def remove_unreferenced(state: MeshState) -> tuple[MeshState, StepRecord]:
    """Drop vertices that no face uses."""
    new, dropped = state.compact()
    if not dropped:
        return state, StepRecord("remove-unreferenced", "meshcheck", "no change", "none found")
    return new, StepRecord(
        "remove-unreferenced",
        "meshcheck",
        "applied",
        f"removed {_plural(dropped, 'vertex', 'vertices')} that no face uses",
        {"vertices_removed": dropped},
    )


#: the last state's `_topology` (a weak reference to the state, and the answer): steps that
#: leave the mesh as it was hand the same state on, and the next step reads its topology
#: again (on a million triangles each build costs a quarter of a second)
_LAST_TOPOLOGY: list[tuple[Any, Any]] = []


def _topology(state: MeshState) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray]:
    """Topology of the non-degenerate faces; also their ids, the topo faces and positions
    (read-only: the answer is shared with the next step that is given the same state)."""
    import weakref

    if _LAST_TOPOLOGY and _LAST_TOPOLOGY[0][0]() is state:
        return _LAST_TOPOLOGY[0][1]
    result = _build_topology(state)
    _LAST_TOPOLOGY[:] = [(weakref.ref(state), result)]
    return result


def _build_topology(state: MeshState) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray]:
    from meshcheck.core.topology import build

    topo_faces, count, groups = state.topo_faces()
    analysed = np.flatnonzero(~degenerate_mask(topo_faces)) if state.n_faces else topo_faces[:0, 0]
    positions = np.zeros((count, 3))
    positions[groups] = state.vertices
    if state.n_faces and _has_polygons(state):
        return _polygon_topology(state, topo_faces, analysed, count, positions)
    return build(topo_faces[analysed], count), analysed, topo_faces, positions


def _polygon_topology(
    state: MeshState, topo_faces: np.ndarray, analysed: np.ndarray, count: int, positions: Any
) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray]:
    """The topology of a state that still holds input polygons, judged by their sides (as
    `check` judges them, see meshcheck.core.polygons), expressed per analysed fan face: a face
    takes its polygon's component and flip. Polygons that lost a fan triangle are judged as
    their remaining triangles."""
    from dataclasses import replace

    from meshcheck.core.polygons import build as polygon_build
    from meshcheck.core.topology import build

    poly, fan = state.per_face["polygon"], state.per_face["fan"]
    n = poly.size
    known = poly >= 0
    per_poly = np.bincount(poly[known]) if known.any() else np.zeros(0, dtype=np.int64)
    sides = state.extras.polygon_sizes
    full = np.zeros(per_poly.size, dtype=bool)
    if sides.size >= per_poly.size:
        full = per_poly == np.maximum(sides[: per_poly.size] - 2, 0)
    flipped = state.per_face["flipped"]
    if per_poly.size:  # a polygon flipped in part is judged as its triangles
        turned = np.bincount(poly[known], weights=flipped[known], minlength=per_poly.size)
        full &= (turned == 0) | (turned == per_poly)
    intact = known & full[np.maximum(poly, 0)] if per_poly.size else known & False
    unit = np.where(intact, poly, per_poly.size + np.arange(n))
    order = np.lexsort((np.where(intact, fan, 0), unit))
    # an intact flipped polygon: read its fan as written, then turn its triangles back over
    as_written = topo_faces.copy()
    undo = intact & flipped
    as_written[undo] = as_written[undo][:, [0, 2, 1]]
    shape = polygon_build(as_written[order], unit[order], count, positions)
    lead_sorted = np.ones(n, dtype=bool)
    lead_sorted[1:] = unit[order][1:] != unit[order][:-1]
    unit_turned = undo[order][lead_sorted]  # per unit, in sorted order
    tri = shape.tri.copy()
    back = unit_turned[shape.polygon_of_tri]
    tri[back] = tri[back][:, [0, 2, 1]]
    topo = build(tri, count + shape.n_virtual)
    # each analysed face: its unit's first topology triangle
    rank = np.empty(n, dtype=np.int64)
    rank[order] = np.arange(n)
    unit_index = np.cumsum(lead_sorted) - 1  # per sorted face: its unit's index among units
    tri_of_face = shape.first_tri[unit_index[rank[analysed]]]
    has = tri_of_face >= 0
    pick = np.maximum(tri_of_face, 0)
    per_face = replace(
        topo,
        faces=topo_faces[analysed],
        face_component=np.where(has, topo.face_component[pick], 0),
        face_flip=has & topo.face_flip[pick],
        face_in_nonorientable=has & topo.face_in_nonorientable[pick],
    )
    return per_face, analysed, topo_faces, positions


def orient(state: MeshState, again: bool = False) -> tuple[MeshState, StepRecord, int]:
    """Flip the faces meshcheck's orientation double cover names, patch by patch.

    Returns the state, the record and the number of non-orientable components (which no
    flipping can fix: the caller refuses to write)."""
    if state.n_faces == 0:
        return state, StepRecord("orient", "meshcheck", "no change", "no faces"), 0
    topo, analysed, _, _ = _topology(state)
    flip = np.zeros(state.n_faces, dtype=bool)
    flip[analysed] = topo.face_flip
    bad = np.unique(topo.face_component[topo.face_in_nonorientable])
    flipped = int(flip.sum())
    comps = int(np.unique(topo.face_component[topo.face_flip]).size)
    note = " (again, after the engine steps)" if again else ""
    parts = []
    if flipped:
        parts.append(
            f"flipped {_plural(flipped, 'face')} in {_plural(comps, 'component')} to agree with "
            "their neighbours (meshcheck's orientation double cover)"
        )
    if bad.size:
        parts.append(
            f"{_plural(int(bad.size), 'component')} "
            f"{'is' if bad.size == 1 else 'are'} non-orientable (one-sided, like a Möbius strip "
            "or a Klein bottle): no choice of windings is consistent, so it cannot be oriented"
        )
    status = "refused" if bad.size else ("applied" if flipped else "no change")
    message = "; ".join(parts) or "the winding is already consistent"
    record = StepRecord(
        "orient",
        "meshcheck",
        status,
        message + note,
        {"faces_flipped": flipped, "non_orientable_components": int(bad.size)},
    )
    return state.flip(flip), record, int(bad.size)


def outward(state: MeshState) -> tuple[MeshState, StepRecord]:
    """Flip closed, consistently wound components wound against their nesting (MC403)."""
    if state.n_faces == 0:
        return state, StepRecord("outward", "meshcheck", "no change", "no faces")
    from meshcheck.core.geometry import measure

    topo, analysed, _, positions = _topology(state)
    used = np.zeros(positions.shape[0], dtype=bool)
    used[topo.faces.reshape(-1)] = True
    geom = measure(positions, topo.faces, used)
    if not geom.finite:
        return state, StepRecord(
            "outward", "meshcheck", "skipped", "non-finite coordinates: no volume to judge by"
        )
    comps = topo.n_components
    volume = np.bincount(topo.face_component, weights=geom.signed_volume_terms, minlength=comps)
    pending = np.bincount(topo.face_component, weights=topo.face_flip, minlength=comps) > 0
    solid = topo.comp_closed & topo.comp_orientable & ~pending
    open_comps = int((~topo.comp_closed).sum())
    tail = (
        f"; {_plural(open_comps, 'open component')} left as wound (no inside to point away from)"
        if open_comps
        else ""
    )
    from meshcheck.core.nesting import plan

    # the nonzero winding rule decides (cavities inward, embedded solids outward), and the
    # flips it asks for leave the solid a slicer fills unchanged; crossing shells are left
    shells = plan(positions, topo.faces, topo.face_component, volume, solid)
    inverted = shells.flip
    frozen = int(shells.frozen.sum())
    if frozen:
        tail += (
            f"; {_plural(frozen, 'inside-out shell')} that may cross another shell left as "
            "wound (flipping could change the solid)"
        )
    flip = np.zeros(state.n_faces, dtype=bool)
    flip[analysed] = inverted[topo.face_component]
    n_inv = int(inverted.sum())
    if not n_inv:
        return state, StepRecord(
            "outward", "meshcheck", "no change", "closed components already face outward" + tail
        )
    return state.flip(flip), StepRecord(
        "outward",
        "meshcheck",
        "applied",
        f"flipped {_plural(n_inv, 'inside-out closed component')} "
        f"({_plural(int(flip.sum()), 'face')}) so no winding number is negative (the solid a "
        "slicer fills is unchanged)" + tail,
        {"components_flipped": n_inv, "faces_flipped": int(flip.sum())},
    )


# -- engine steps --------------------------------------------------------------------------------


def engine_input(state: MeshState) -> tuple[dict[str, Any], np.ndarray, int]:
    """The position-welded mesh an engine sees, tagged with topo ids and state face ids (+1)."""
    topo_faces, count, groups = state.topo_faces()
    positions = np.zeros((count, 3))
    positions[groups] = state.vertices
    payload = {
        "vertices": positions,
        "faces": topo_faces,
        "vertex_tags": np.arange(1, count + 1, dtype=np.float64),
        "face_tags": np.arange(1, state.n_faces + 1, dtype=np.float64),
    }
    return payload, groups, count


def realign(
    old: MeshState, groups: np.ndarray, n_topo: int, result: dict[str, Any]
) -> tuple[MeshState, np.ndarray]:
    """Map an engine's result back onto the state through its tags.

    A face whose tag names an old face takes that face's corner data, its corners aligned by
    vertex tag (the engine may rotate or reverse the corner order); old state vertices are kept
    where the engine kept the vertex, so attribute-split vertices stay split. A face without a
    tag is new (no corner data). Returns the state and a mask of its vertices that are copies of
    a vertex the engine split (same tag, another output vertex)."""
    out_v = np.asarray(result["vertices"], dtype=np.float64).reshape(-1, 3)
    out_f = np.asarray(result["faces"], dtype=np.int64).reshape(-1, 3)
    vtag = np.rint(np.asarray(result["vertex_tags"], dtype=np.float64)).astype(np.int64) - 1
    ftag = np.rint(np.asarray(result["face_tags"], dtype=np.float64)).astype(np.int64) - 1
    valid_v = (vtag >= 0) & (vtag < n_topo)
    vtag = np.where(valid_v, vtag, 0)
    valid_f = (ftag >= 0) & (ftag < old.n_faces)
    origin = np.where(valid_f, ftag, 0)

    topo_pos = np.zeros((n_topo, 3))
    topo_pos[groups] = old.vertices
    used = np.zeros(out_v.shape[0], dtype=bool)
    used[out_f.reshape(-1)] = True
    primary = np.zeros(out_v.shape[0], dtype=bool)
    candidates = np.flatnonzero(used & valid_v)
    if candidates.size:
        _, first = np.unique(vtag[candidates], return_index=True)
        ids = candidates[first]
        same = (out_v[ids] == topo_pos[vtag[ids]]).all(axis=1)
        primary[ids[same]] = True
    rep = np.full(n_topo, -1, dtype=np.int64)
    rep[groups[::-1]] = np.arange(old.n_vertices - 1, -1, -1, dtype=np.int64)
    fresh = np.flatnonzero(used & ~primary)
    out_to_state = np.full(out_v.shape[0], -1, dtype=np.int64)
    out_to_state[primary] = rep[vtag[primary]]
    out_to_state[fresh] = old.n_vertices + np.arange(fresh.size, dtype=np.int64)
    vertices = np.concatenate([old.vertices, out_v[fresh]])
    copies = np.zeros(vertices.shape[0], dtype=bool)
    copies[old.n_vertices :] = valid_v[fresh] & (out_v[fresh] == topo_pos[vtag[fresh]]).all(axis=1)
    vertex_data = old.vertex_data
    if vertex_data is not None:
        source = np.where(valid_v[fresh], rep[vtag[fresh]], -1)
        added = np.zeros(fresh.size, dtype=vertex_data.dtype)
        added[source >= 0] = vertex_data[source[source >= 0]]
        vertex_data = np.concatenate([vertex_data, added])

    old_topo = groups[old.faces[origin]] if old.n_faces else np.zeros_like(out_f)
    corner_tags = vtag[out_f]
    scores = np.stack([(corner_tags[:, p] == old_topo).sum(axis=1) for p in _PERMS], axis=1)
    best = np.argmax(scores, axis=1) if out_f.shape[0] else np.zeros(0, dtype=np.int64)
    aligned = np.take_along_axis(out_f, _PERMS[best], axis=1)
    keep_old = (vtag[aligned] == old_topo) & primary[aligned] & valid_v[aligned] & valid_f[:, None]
    faces = np.where(keep_old, old.faces[origin] if old.n_faces else 0, out_to_state[aligned])
    faces = np.where(valid_f[:, None], faces, out_to_state[out_f])
    corners = {
        name: np.where(valid_f[:, None], values[origin], -1) for name, values in old.corners.items()
    }
    per_face = {
        name: np.where(valid_f, values[origin], _FACE_DEFAULTS.get(name, 0)).astype(values.dtype)
        for name, values in old.per_face.items()
    }
    state = replace(
        old,
        vertices=vertices,
        faces=faces.astype(np.int64),
        corners=corners,
        per_face=per_face,
        vertex_data=vertex_data,
    )
    state = state.flip((best >= 3) & valid_f)
    used_state = np.zeros(state.n_vertices, dtype=bool)
    used_state[state.faces.reshape(-1)] = True
    compacted, _ = state.compact()
    return compacted, copies[used_state]


def offset_copies(state: MeshState, copies: np.ndarray, ratio: float = SPLIT_OFFSET) -> MeshState:
    """Move each split copy a little towards the centre of its own fan of faces."""
    from meshcheck.core.separate import nudge_towards_fans

    if not copies.any():
        return state
    return replace(state, vertices=nudge_towards_fans(state.vertices, state.faces, copies, ratio))


def pymeshlab_changes(record: dict[str, Any]) -> dict[str, int]:
    """Counts a pymeshlab step changed, from its topological measures before and after."""
    before, after = record["before"], record["after"]
    keys = {
        "faces": "faces_number",
        "vertices": "vertices_number",
        "holes": "number_holes",
        "boundary_edges": "boundary_edges",
        "non_manifold_edges": "non_two_manifold_edges",
        "non_manifold_vertices": "non_two_manifold_vertices",
        "components": "connected_components_number",
    }
    changes = {}
    for name, key in keys.items():
        if key in before and key in after and before[key] != after[key]:
            changes[f"{name}_before"] = int(before[key])
            changes[f"{name}_after"] = int(after[key])
    return changes
