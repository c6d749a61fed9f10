"""The in-memory mesh every reader produces: the file as written, nothing cleaned.

Readers fill `Mesh`; weld and topology work on it; checks read its source facts (declared
counts, stored normals, short faces) to report what the file itself claimed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class SourceFacts:
    """What the file said about itself, for findings and the report's `source` facts."""

    format: str
    encoding: str  # "ascii" or "binary" (or "binary_big_endian" / "binary_little_endian")
    float_precision: str = "float64"  # precision of stored coordinates: float32 or float64
    polygons: int = 0  # polygon records read (before fan triangulation)
    polygon_sizes: dict[int, int] = field(default_factory=dict)  # sides -> count
    declared: dict[str, int] = field(default_factory=dict)  # e.g. {"faces": 12} from a header
    found: dict[str, int] = field(default_factory=dict)  # what the body really held
    short_faces: int = 0  # face records with fewer than 3 indices (not triangulated)
    short_face_records: tuple[int, ...] = ()  # 0-based record numbers of those faces
    external_references: tuple[str, ...] = ()  # mtllib / texture names, never opened
    trailing_bytes: int = 0
    notes: tuple[str, ...] = ()  # other reader remarks (salvage, tolerated oddities)
    unit: str | None = None  # the length unit the file declares (3MF), None: not said


@dataclass(frozen=True)
class Part:
    """One placed object of a container file (3MF build item, glTF node's primitive): where
    its vertices and faces sit in the merged Mesh, and how it was placed."""

    name: str
    ident: str  # the object's id or path inside the file ("object 3", "node 2 › mesh 0")
    transform: tuple[float, ...]  # 16 numbers, row-major 4×4, column vectors
    first_vertex: int
    n_vertices: int
    first_face: int
    n_faces: int
    mesh_key: str = ""  # equal for placements of one mesh (instances); "" : its own


@dataclass(frozen=True)
class Mesh:
    """Vertices float64 (V,3) and triangle faces int64 (F,3) in the file's own numbering.

    `face_source` maps each triangle to the polygon record it came from (fan triangulation),
    `stored_normals` holds STL facet normals (F,3) when the format carries them (binary STL:
    float32, as stored).
    """

    vertices: np.ndarray
    faces: np.ndarray
    source: SourceFacts
    face_source: np.ndarray | None = None
    stored_normals: np.ndarray | None = None
    corner_soup: bool = False  # faces[f] == (3f, 3f+1, 3f+2): STL, every corner its own vertex
    parts: tuple[Part, ...] = ()  # a container's placed objects (3MF, glTF); () for the rest
    #: stored per-vertex normals (V,3) where the format carries them (glTF NORMAL), else None;
    #: NaN rows for vertices whose primitive had none
    vertex_normals: np.ndarray | None = None
