"""Repairing a 3MF into a 3MF: each mesh object on its own, the rest of the archive untouched.

The analysis reads a 3MF's build merged into one mesh; a repair into 3MF must not write it
that way, or the objects, their names, components, transforms, materials and the slicer's
project would be lost. So each `<object>` holding a `<mesh>` that the build places is
repaired alone, in its own object coordinates, by the same steps (`pipeline.repair`) any mesh
gets — once, however many build items or components place it (they share its mesh). An
object the repair did not change keeps its bytes; a changed one gets new `<vertices>` and
`<triangles>` lists spliced in where the old ones were (`meshcheck.io.threemf_write`), and
every other member of the zip is copied as it was.

A triangle's other attributes (`pid`, `p1`–`p3`, slicer paint data) index what meshcheck
does not model: they are kept when the repair kept the object's faces one-to-one (flips
included: `p2`/`p3` move with their corners) and dropped, by name, in the report otherwise.
An object whose `<mesh>` holds more than the two lists (a beam lattice, triangle sets: they
refer to vertex and triangle numbers) is left as written when the repair would renumber them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from meshcheck.core.mesh import Mesh, SourceFacts
from meshcheck.io import threemf, threemf_write
from meshcheck.repair.steps import StepRecord, _plural

#: the slicer file that names each PrusaSlicer volume by a range of triangle numbers
_PRUSA_VOLUMES = "metadata/slic3r_pe_model.config"


@dataclass(frozen=True)
class ObjectFix:
    """One mesh object of a container across the repair."""

    part: str  # the model part it lives in
    object_id: str
    name: str
    root: bool  # whether it lives in the root model part
    placements: int  # how many times the build places it (repaired once)
    status: str  # "repaired", "no change", "left as written" (see `summary`)
    summary: str  # "flipped 12 faces, closed 1 hole"
    steps: tuple[StepRecord, ...]

    @property
    def label(self) -> str:
        """How the report names it: "object 3 Bracket" (and its part, when not the root)."""
        return _label(self.object_id, self.name, None if self.root else self.part)

    def to_dict(self) -> dict[str, Any]:
        return {
            "part": self.part,
            "id": self.object_id,
            "name": self.name,
            "placements": self.placements,
            "status": self.status,
            "summary": self.summary,
            "steps": [s.to_dict() for s in self.steps],
        }


@dataclass(frozen=True)
class _Outcome:
    """One object's repair: its record, its new lists (None: unchanged), what it dropped."""

    fix: ObjectFix
    lists: threemf_write.Lists | None
    dropped: tuple[tuple[str, str], ...]
    notes: tuple[str, ...]
    blocked: str | None
    renumbered: bool  # faces added, removed or reordered (triangle numbers moved)
    faces: int  # triangles written


def repair_3mf(data: bytes, options: Any, steps: list[StepRecord]) -> tuple[Any, Any, Any]:
    """Repair every mesh object of the 3MF `data`; append the steps (merged over the objects)
    and the rewrite record to `steps`. Returns the encoded archive, the reason the repair is
    blocked (or None) and the per-object records."""
    from meshcheck.repair.writers import Encoded

    container = threemf.mesh_objects(data, options.check_options().max_faces)
    outcomes = [_repair_object(container, obj, options) for obj in container.objects]
    steps.extend(_merged_steps([o.fix for o in outcomes]))
    lists = {(o.fix.part, o.fix.object_id): o.lists for o in outcomes if o.lists is not None}
    written, changed_parts = threemf_write.splice(container, lists)
    members = len(container.archive.zip.infolist())
    notes = [n for o in outcomes for n in o.notes]
    renumbered = any(o.renumbered for o in outcomes if o.lists is not None)
    if renumbered and _PRUSA_VOLUMES in container.archive.names:
        notes.append(
            "Metadata/Slic3r_PE_model.config names volumes by triangle ranges, copied as "
            "it was: faces were added or removed, so check the volumes in PrusaSlicer"
        )
    if lists:
        message = (
            f"3MF: {_plural(len(lists), 'object')} of {len(outcomes)} rewritten in "
            f"{', '.join(changed_parts)} (their <vertices> and <triangles> only, every other "
            f"byte of the part as it was); the other "
            f"{_plural(members - len(changed_parts), 'member')} of the archive copied as they were"
        )
    else:
        message = (
            f"3MF: no object changed; the {_plural(members, 'member')} of the archive copied "
            "as they were"
        )
    if notes:
        message += "; " + "; ".join(notes)
    steps.append(
        StepRecord(
            "rewrite",
            "meshcheck",
            "applied",
            message,
            {"objects_rewritten": len(lists), "parts_rewritten": len(changed_parts)},
        )
    )
    faces = sum(o.faces for o in outcomes)
    kept = ("3MF container: every member but the repaired lists, byte for byte",)
    dropped = tuple(d for o in outcomes for d in o.dropped)
    encoded = Encoded(written, "3mf", faces, 0, tuple(notes), kept, dropped)
    blocked = [f"{o.fix.label}: {o.blocked}" for o in outcomes if o.blocked]
    return encoded, "; ".join(blocked) or None, tuple(o.fix for o in outcomes)


def _state(obj: threemf.MeshObject) -> Any:
    from meshcheck.repair.attributes import plain_state

    facts = SourceFacts(format="3mf", encoding="zip", float_precision="float64")
    return plain_state(Mesh(vertices=obj.vertices, faces=obj.triangles, source=facts))


def _repair_object(container: threemf.Container, obj: threemf.MeshObject, options: Any) -> _Outcome:
    from meshcheck.repair.pipeline import repair

    records: list[StepRecord] = []
    state, blocked = repair(_state(obj), options, records)
    n_in = int(obj.triangles.shape[0])
    origin = state.per_face["polygon"]
    same_vertices = state.n_vertices == obj.vertices.shape[0] and np.array_equal(
        state.vertices, obj.vertices, equal_nan=True
    )
    unchanged = same_vertices and np.array_equal(state.faces, obj.triangles)
    # every face written is one input face, each once (flips and reordering allowed)
    one_to_one = (
        state.n_faces == n_in and bool((origin >= 0).all()) and np.unique(origin).size == n_in
    )
    renumbered = not (state.n_faces == n_in and np.array_equal(origin, np.arange(n_in)))

    def outcome(status: str, summary: str, lists: Any = None, **more: Any) -> _Outcome:
        fix = ObjectFix(
            obj.part,
            obj.object_id,
            obj.name,
            obj.part == container.root,
            obj.placements,
            status,
            summary,
            tuple(records),
        )
        dropped, notes = more.get("dropped", ()), more.get("notes", ())
        faces = state.n_faces if lists is not None else n_in
        return _Outcome(fix, lists, dropped, notes, blocked, renumbered, faces)

    if unchanged:
        return outcome("no change", "no change (written as it was)")
    summary = _summary(records)
    if blocked:
        return outcome("left as written", f"{summary}; not written: {blocked}")
    if obj.other_children and not (same_vertices and one_to_one):
        others = ", ".join(f"<{c}>" for c in obj.other_children)
        return outcome(
            "left as written",
            f"left as written: its {others} refer to vertex and triangle numbers the repair "
            f"({summary}) would change",
        )
    text = container.parts[obj.part]
    old_vertices = _body(text, obj.vertex_span)
    old_triangles = _body(text, obj.triangle_span)
    label = _label(obj.object_id, obj.name, None if obj.part == container.root else obj.part)
    rests, dropped, notes = _carried(state, old_triangles, n_in, one_to_one, label)
    vertices = (
        None
        if same_vertices
        else threemf_write.vertices_list(state.vertices, obj.vertex_span, old_vertices)
    )
    triangles = threemf_write.triangles_list(state.faces, rests, obj.triangle_span, old_triangles)
    lists = threemf_write.Lists(vertices, triangles)
    return outcome("repaired", summary, lists, dropped=dropped, notes=notes)


def _carried(
    state: Any, old_triangles: bytes, n_in: int, one_to_one: bool, label: str
) -> tuple[Any, tuple[tuple[str, str], ...], tuple[str, ...]]:
    """The other attributes of each written triangle (None: none), what is dropped, notes."""
    extras = threemf_write.triangle_extras(old_triangles, n_in)
    if extras is None:
        if not old_triangles.strip():
            return None, (), ()
        why = "the <triangles> list could not be cut per triangle, so only v1/v2/v3 are written"
        return None, ((f"{label}: triangle attributes", why),), ()
    carried, names = extras
    if not any(carried.tolist()):
        return None, (), ()
    if not one_to_one:
        why = (
            "the repair added or removed faces, so they cannot be matched to the triangles "
            "written; every triangle takes the object's own properties"
        )
        return None, ((f"{label}: triangle attributes ({', '.join(names)})", why),), ()
    origin, flipped = state.per_face["polygon"], state.per_face["flipped"]
    rests = carried[origin]
    rests[flipped] = threemf_write.swap_corner_properties(rests[flipped])
    other = [n for n in names if n not in ("pid", "p1", "p2", "p3")]
    notes: tuple[str, ...] = ()
    if other and flipped.any():
        notes = (
            f"{label}: {_plural(int(flipped.sum()), 'flipped triangle')} keep their "
            f"{', '.join(other)} as written (meshcheck cannot tell whether they depend on the "
            "corner order)",
        )
    return rests, (), notes


def _label(object_id: str, name: str, part: str | None) -> str:
    label = f"object {object_id}" + (f" {name}" if name else "")
    return f"{label} ({part})" if part else label


def _body(text: bytes, span: threemf.Span | None) -> bytes:
    return b"" if span is None else text[span.body_start : span.body_end]


_PHRASES = {
    "weld": lambda c: f"merged {_plural(c['vertices_merged'], 'vertex', 'vertices')}",
    "weld-tolerance": lambda c: (
        f"merged {_plural(c['vertices_merged'], 'close vertex', 'close vertices')}"
    ),
    "remove-duplicate-faces": lambda c: f"removed {_plural(c['faces_removed'], 'duplicate face')}",
    "remove-degenerate-faces": lambda c: (
        f"removed {_plural(c['faces_removed'], 'degenerate face')}"
    ),
    "remove-unreferenced": lambda c: (
        f"removed {_plural(c['vertices_removed'], 'unreferenced vertex', 'unreferenced vertices')}"
    ),
    "orient": lambda c: f"flipped {_plural(c['faces_flipped'], 'face')}",
    "outward": lambda c: f"turned {_plural(c['components_flipped'], 'inside-out shell')} outward",
    "close-holes": lambda c: (
        f"closed {_plural(c['holes_closed'], 'hole')} ({_plural(c['faces_added'], 'face')} added)"
    ),
    "remove-small-components": lambda c: (
        f"removed {_plural(c['faces_removed'], 'face')} of small components"
    ),
    "keep-largest": lambda c: (
        f"kept the largest component ({_plural(c['faces_removed'], 'face')} removed)"
    ),
}


#: the words of a skipped step that had nothing to do (left out of an object's summary)
_NOTHING_TO_DO = {"no holes", "no faces left"}


def _summary(records: list[StepRecord]) -> str:
    """An object's applied steps in a few words: "flipped 12 faces, closed 1 hole"."""
    said = []
    for record in records:
        if record.status == "no change" or record.message in _NOTHING_TO_DO:
            continue
        phrase = _PHRASES.get(record.name)
        try:
            text = phrase(record.changes) if phrase and record.status == "applied" else None
        except KeyError:
            text = None
        said.append(text or f"{record.name} {record.status}: {record.message}")
    return ", ".join(said) or "no change"


def _merged_steps(fixes: list[ObjectFix]) -> list[StepRecord]:
    """The steps as the report's table shows them: one row per step over all the objects
    (applied where any object changed, with each changed object named; counts summed)."""
    order: list[str] = []
    by_name: dict[str, list[tuple[ObjectFix, StepRecord]]] = {}
    for fix in fixes:
        for record in fix.steps:
            if record.name not in by_name:
                order.append(record.name)
                by_name[record.name] = []
            by_name[record.name].append((fix, record))
    merged = []
    for name in order:
        rows = by_name[name]
        for status in ("applied", "refused", "skipped", "no change"):
            picked = [(f, r) for f, r in rows if r.status == status]
            if picked:
                break
        engine = picked[0][1].engine
        if status == "no change":
            messages = {r.message for _, r in rows}
            message = (
                messages.pop() if len(messages) == 1 else "no change in any object"
            ) + f" ({_plural(len(rows), 'object')})"
        else:
            message = "; ".join(f"{f.label}: {r.message}" for f, r in picked)
        changes: dict[str, int] = {}
        for _, record in rows:
            for key, value in record.changes.items():
                if isinstance(value, int | np.integer):
                    changes[key] = changes.get(key, 0) + int(value)
        merged.append(StepRecord(name, engine, status, message, changes))
    return merged
