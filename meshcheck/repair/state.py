"""The mesh a repair works on: vertices, triangles, and the data that must travel with them.

Steps never edit arrays in place: each returns a new `MeshState`. Per-corner data (OBJ texture
coordinate and normal indices) live in `(F,3)` arrays aligned with `faces`, so removing a face
removes its corners and flipping a face (swapping corners 1 and 2) moves its corner data with
its corners. Per-face data (source polygon, fan position, winding flag, OBJ group, STL attribute
bytes) and per-vertex records (PLY properties) follow the same rule. State vertices may
coincide in position when their attributes differ (a PLY UV seam): topology is always computed
on the position-welded ids (`topo_ids`), exactly as `meshcheck check` welds.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from meshcheck.weld import exact_groups


@dataclass(frozen=True)
class Extras:
    """File-level data a writer needs to reproduce what it can of the input."""

    source_format: str
    float_precision: str = "float64"
    polygon_sizes: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    uv_lines: tuple[bytes, ...] = ()  # OBJ `vt` values as written
    normal_lines: tuple[bytes, ...] = ()  # OBJ `vn` values as written
    groups: tuple[tuple[bytes, ...], ...] = ()  # OBJ (o, g, usemtl, s) statements per state id
    mtllib: tuple[bytes, ...] = ()  # OBJ `mtllib` lines as written
    kept: tuple[str, ...] = ()  # attributes carried from the input, in words
    dropped: tuple[tuple[str, str], ...] = ()  # (attribute, why) the repair cannot carry
    notes: tuple[str, ...] = ()  # what rewriting the file changes by itself


@dataclass(frozen=True)
class MeshState:
    """A triangle mesh plus its attributes; `corners`/`per_face` rows align with `faces`."""

    vertices: np.ndarray  # (V,3) float64
    faces: np.ndarray  # (F,3) int64
    corners: dict[str, np.ndarray]  # name -> (F,3) int64 index into a value table, -1 = none
    per_face: dict[str, np.ndarray]  # name -> (F,) ; always "polygon", "fan", "flipped"
    vertex_data: np.ndarray | None  # structured (V,) extra vertex properties, or None
    extras: Extras

    @property
    def n_faces(self) -> int:
        return int(self.faces.shape[0])

    @property
    def n_vertices(self) -> int:
        return int(self.vertices.shape[0])

    def take(self, index: Any) -> MeshState:
        """Keep the faces selected by `index` (a bool mask or ids), with their data."""
        return replace(
            self,
            faces=self.faces[index],
            corners={k: v[index] for k, v in self.corners.items()},
            per_face={k: v[index] for k, v in self.per_face.items()},
        )

    def flip(self, mask: np.ndarray) -> MeshState:
        """Reverse the winding of the faces in `mask`; corner data move with their corners."""
        if not mask.any():
            return self

        def swapped(array: np.ndarray) -> np.ndarray:
            out = array.copy()
            out[mask, 1], out[mask, 2] = array[mask, 2], array[mask, 1]
            return out

        per_face = dict(self.per_face)
        per_face["flipped"] = self.per_face["flipped"] ^ mask
        return replace(
            self,
            faces=swapped(self.faces),
            corners={k: swapped(v) for k, v in self.corners.items()},
            per_face=per_face,
        )

    def renumber(self, remap: np.ndarray, keep: np.ndarray) -> MeshState:
        """Map face vertex ids through `remap`; the new vertex k is old vertex `keep[k]`."""
        data = self.vertex_data[keep] if self.vertex_data is not None else None
        return replace(
            self, vertices=self.vertices[keep], faces=remap[self.faces], vertex_data=data
        )

    def topo_ids(self) -> tuple[np.ndarray, int]:
        """Position-welded vertex ids (what `meshcheck check` sees) and their count."""
        if self.n_vertices == 0:
            return np.zeros(0, dtype=np.int64), 0
        groups = exact_groups(self.vertices)
        return groups, int(groups.max()) + 1

    def topo_faces(self) -> tuple[np.ndarray, int, np.ndarray]:
        """Faces in position-welded ids, the id count, and the id of every state vertex."""
        groups, count = self.topo_ids()
        return groups[self.faces] if self.n_faces else self.faces.copy(), count, groups

    def compact(self) -> tuple[MeshState, int]:
        """Drop vertices no face uses; return the new state and how many were dropped."""
        used = np.zeros(self.n_vertices, dtype=bool)
        used[self.faces.reshape(-1)] = True
        dropped = int((~used).sum())
        if not dropped:
            return self, 0
        keep = np.flatnonzero(used)
        remap = np.full(self.n_vertices, -1, dtype=np.int64)
        remap[keep] = np.arange(keep.size, dtype=np.int64)
        return self.renumber(remap, keep), dropped


def degenerate_mask(topo_faces: np.ndarray) -> np.ndarray:
    """Faces that repeat a vertex (in position-welded ids): the check's own rule."""
    from meshcheck.topology import degenerate_mask as check_rule

    return check_rule(topo_faces)


def duplicate_mask(topo_faces: np.ndarray, candidates: np.ndarray) -> np.ndarray:
    """Among `candidates` (bool), faces whose vertex set repeats an earlier candidate's."""
    from meshcheck.topology import repeated_faces

    out = np.zeros(topo_faces.shape[0], dtype=bool)
    ids = np.flatnonzero(candidates)
    out[ids[repeated_faces(topo_faces[ids])]] = True
    return out
