"""Attribute-aware loading: the readers' Mesh plus what a repair must not lose.

`meshcheck.io` readers deliberately carry positions and faces only (a validator needs no more).
A repair that writes a file must keep what the input had: OBJ texture coordinates and normals
per corner, OBJ groups, objects, materials and smoothing groups, PLY vertex properties (colours,
texture coordinates, quality…) and binary STL attribute bytes. Each format's
`read_attributes` (in `meshcheck.io.<format>`) re-reads those from the same bytes, aligned with
the reader's triangles (the same fan triangulation), and states plainly what it cannot carry.
When its view of the file disagrees with the reader's (a record count differs), it carries
nothing and says so, rather than attach data to the wrong corners.
"""

from __future__ import annotations

import numpy as np

from meshcheck.core.attributed import Extras, MeshState
from meshcheck.core.mesh import Mesh
from meshcheck.io.registry import BY_NAME


def load_state(mesh: Mesh, data: bytes) -> MeshState:
    """Build the repair state for `mesh`, read from `data`, with the attributes it can carry."""
    state = plain_state(mesh)
    found = BY_NAME.get(mesh.source.format)
    return found.read_attributes(state, mesh, data) if found else state


def plain_state(mesh: Mesh) -> MeshState:
    """The repair state of `mesh` alone: positions, faces, their polygons; no attributes."""
    fmt = mesh.source.format
    faces = np.ascontiguousarray(mesh.faces, dtype=np.int64)
    n_faces = faces.shape[0]
    polygon = (
        mesh.face_source.astype(np.int64)
        if mesh.face_source is not None
        else np.arange(n_faces, dtype=np.int64)
    )
    n_poly = int(polygon.max()) + 1 if n_faces else 0
    counts = np.bincount(polygon, minlength=n_poly)
    first = np.concatenate(([0], np.cumsum(counts)[:-1])) if n_poly else counts
    per_face = {
        "polygon": polygon,
        "fan": np.arange(n_faces, dtype=np.int64) - first[polygon] if n_faces else polygon,
        "flipped": np.zeros(n_faces, dtype=bool),
    }
    notes = []
    if mesh.source.short_faces:
        notes.append(f"{mesh.source.short_faces} face records with fewer than 3 indices left out")
    extras = Extras(
        source_format=fmt,
        float_precision=mesh.source.float_precision,
        polygon_sizes=counts + 2,
        notes=tuple(notes),
    )
    return MeshState(
        vertices=np.ascontiguousarray(mesh.vertices, dtype=np.float64),
        faces=faces,
        corners={},
        per_face=per_face,
        vertex_data=None,
        extras=extras,
    )
