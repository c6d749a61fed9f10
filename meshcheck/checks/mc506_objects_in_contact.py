"""Objects of a container whose surfaces touch or cross each other.

What it detects:
    In a 3MF or glTF file with several placed objects, the pairs of objects whose closed
    surfaces meet anywhere: across a face (parts of a multi-colour print placed against
    each other), along an edge, at a point, or crossing (volumes that overlap). Each object is
    welded and analysed on its own, so contact between objects is never a defect of either
    object (no fused vertices, no non-manifold edge, no self-intersection): it is this one
    finding about the build, naming the pairs. The test is the exact crossing test of MC504,
    run on the build with the objects' vertices kept apart.

Why it matters:
    Slicers merge overlapping volumes of one build into one solid (the colours or materials
    of the parts decide which region is which), so touching parts are usually intended: a
    multi-material model is exactly that. Parts that were meant to stand apart, or a part
    placed twice at the same spot, show up here too.

Example:
    `fixtures/touching_parts.3mf` (two 10 mm cubes placed face to face). Eight cubes in a
    2×2×2 block (`tests/io/test_objects_decide.py`) make 28 pairs: 12 touch across a face,
    12 along an edge only, 4 at a corner only.

How to fix:
    Nothing to fix when the contact is intended. Otherwise move the objects apart in the
    modelling program or the slicer; `meshcheck fix` does not move objects.

Options:
    None of its own. It is information by default; `--ignore MC506` silences it and
    `--fail-on info` makes it fail the file. It needs the self-intersection test (not run
    with that test switched off).
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from meshcheck.checks.base import Context
from meshcheck.model import Diagnostic

if TYPE_CHECKING:
    import numpy as np

    from meshcheck.core.mesh import Part

CODE = "MC506"
NAME = "objects-in-contact"
SEVERITY = "info"
SUMMARY = "Objects of a container touch or overlap each other (pairs named)."

#: how many object pairs the message names (the count says how many there are)
SHOWN_PAIRS = 50

#: a glTF primitive's place in its mesh, at the end of a part's ident: the primitives of one
#: mesh as placed by one node are one object (a mesh is split into primitives per material)
_PRIMITIVE = re.compile(r" › primitive \d+$")


@dataclass(frozen=True)
class PlacedObject:
    """One object of the build as placed once: a run of the merged mesh's parts (a 3MF mesh
    object; a glTF node's mesh with all its primitives), with its vertex and face ranges."""

    name: str
    ident: str  # where in the file: "build item 2 › object 1", "node 3 › mesh 1"
    key: str  # equal for placements of the same geometry (instances)
    transform: tuple[float, ...]
    first_part: int
    n_parts: int
    first_vertex: int
    n_vertices: int
    first_face: int
    n_faces: int


def placed_objects(parts: Sequence[Part]) -> list[PlacedObject]:
    """The merged mesh's parts (`meshcheck.core.mesh.Part`) grouped into placed objects:
    consecutive parts of one glTF mesh placement (same ident but for the primitive) are one
    object; every other part is an object of its own. A loop over parts, not elements."""
    objects: list[PlacedObject] = []
    for index, part in enumerate(parts):
        ident = _PRIMITIVE.sub("", part.ident)
        key = _PRIMITIVE.sub("", part.mesh_key or part.ident)
        last = objects[-1] if objects else None
        if (
            last is not None
            and last.ident == ident
            and last.key == key
            and last.first_part + last.n_parts == index
            and last.first_vertex + last.n_vertices == part.first_vertex
            and last.first_face + last.n_faces == part.first_face
            and ident != part.ident  # only primitives are joined
        ):
            objects[-1] = PlacedObject(
                last.name,
                ident,
                key,
                last.transform,
                last.first_part,
                last.n_parts + 1,
                last.first_vertex,
                last.n_vertices + part.n_vertices,
                last.first_face,
                last.n_faces + part.n_faces,
            )
            continue
        objects.append(
            PlacedObject(
                part.name,
                ident,
                key,
                part.transform,
                index,
                1,
                part.first_vertex,
                part.n_vertices,
                part.first_face,
                part.n_faces,
            )
        )
    return objects


def label(obj: PlacedObject) -> str:
    """How a message names a placed object: `Cube (build item 2 › object 1)`."""
    return f"{obj.name} ({obj.ident})"


def contact_pairs(ctx: Context, objects: Sequence[PlacedObject]) -> tuple[np.ndarray, int]:
    """((K, 2) int64 sorted unique pairs of object indices whose faces meet, face pairs
    between objects) from the build's crossing answer (`ctx.crossings`: measured faces of the
    merged mesh, each object welded apart, so faces of two objects share no vertex and any
    contact at all is a crossing pair)."""
    import numpy as np

    found = ctx.crossings
    none = np.zeros((0, 2), dtype=np.int64)
    if found is None or len(found.pairs) == 0 or len(objects) < 2:
        return none, 0
    pairs = np.asarray(found.pairs, dtype=np.int64)
    weight = np.asarray(found.weight, dtype=np.int64)
    valid = (pairs >= 0).all(axis=1)
    pairs, weight = pairs[valid], weight[valid]
    measured = ctx.analysed_faces if ctx.geometry_faces is None else ctx.geometry_faces
    triangles = np.asarray(measured, dtype=np.int64)[pairs]
    starts = np.array([o.first_face for o in objects], dtype=np.int64)
    owner = np.searchsorted(starts, triangles, side="right") - 1
    a, b = owner[:, 0], owner[:, 1]
    apart = a != b
    if not apart.any():
        return none, 0
    low, high = np.minimum(a, b)[apart], np.maximum(a, b)[apart]
    return np.unique(np.stack([low, high], axis=1), axis=0), int(weight[apart].sum())


def run(ctx: Context) -> Iterator[Diagnostic]:
    objects = placed_objects(ctx.mesh.parts)
    if len(objects) < 2:
        return
    pairs, face_pairs = contact_pairs(ctx, objects)
    if not len(pairs):
        return
    shown = ", ".join(
        f"{label(objects[int(i)])} – {label(objects[int(j)])}" for i, j in pairs[:SHOWN_PAIRS]
    )
    more = f", … ({len(pairs) - SHOWN_PAIRS} more)" if len(pairs) > SHOWN_PAIRS else ""
    n = len(pairs)
    yield Diagnostic(
        n,
        f"{n} pair{'s' if n != 1 else ''} of objects touch or overlap "
        f"({face_pairs} face pair{'s' if face_pairs != 1 else ''}): {shown}{more}",
    )
