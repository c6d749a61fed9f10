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

from meshcheck.core.weld import exact_groups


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
    from meshcheck.core.topology import degenerate_mask as check_rule

    return check_rule(topo_faces)


def duplicate_mask(topo_faces: np.ndarray, candidates: np.ndarray) -> np.ndarray:
    """Among `candidates` (bool), faces whose vertex set repeats an earlier candidate's."""
    from meshcheck.core.topology import repeated_faces

    out = np.zeros(topo_faces.shape[0], dtype=bool)
    ids = np.flatnonzero(candidates)
    out[ids[repeated_faces(topo_faces[ids])]] = True
    return out


def with_changes(state: MeshState, **changes) -> MeshState:
    from dataclasses import replace

    extras = changes.pop("extras", {})
    return replace(state, extras=replace(state.extras, **extras), **changes)


def polygon_records(state: MeshState) -> tuple[np.ndarray, np.ndarray, int]:
    """Records to write: (sizes, flat corner positions into `faces.reshape(-1)`, rejoined).

    Corner position 3f+k is corner k of face f, so the same index reads vertex ids and every
    per-corner attribute. Records are ordered by their first face."""
    n = state.n_faces
    flipped = state.per_face["flipped"]
    sizes_in = state.extras.polygon_sizes
    n_poly = sizes_in.size
    poly = state.per_face["polygon"]
    valid = (poly >= 0) & (poly < n_poly)
    poly = np.where(valid, poly, n_poly)  # n_poly: "no polygon"
    need = np.append(sizes_in - 2, 0)[poly]
    # positions of the corners in the unflipped frame: the order the input's fan wrote them
    col = np.where(flipped[:, None], np.array([0, 2, 1]), np.array([0, 1, 2]))
    pos = 3 * np.arange(n, dtype=np.int64)[:, None] + col
    unflipped = state.faces.reshape(-1)[pos]

    order = np.lexsort((state.per_face["fan"], poly))
    p_s = poly[order]
    counts = np.bincount(p_s, minlength=n_poly + 1)
    rank = np.arange(n, dtype=np.int64) - (np.cumsum(counts) - counts)[p_s]
    good = (
        (need[order] >= 2) & (counts[p_s] == need[order]) & (state.per_face["fan"][order] == rank)
    )
    bad = np.zeros(n_poly + 1, dtype=bool)
    np.logical_or.at(bad, p_s, ~good)
    flip_count = np.bincount(p_s, weights=flipped[order], minlength=n_poly + 1)
    bad |= (flip_count != 0) & (flip_count != counts)
    u_s = unflipped[order]
    same = p_s[1:] == p_s[:-1]
    broken = same & ((u_s[1:, 1] != u_s[:-1, 2]) | (u_s[1:, 0] != u_s[:-1, 0]))
    bad[p_s[1:][broken]] = True
    bad[n_poly] = True
    joined = ~bad[p_s]

    lone_ids = np.sort(order[~joined])
    j_faces = order[joined]
    j_poly = p_s[joined]
    j_first = rank[joined] == 0
    # a joined polygon: its first face gives corners 0, 1, 2, every later face its corner 2
    per_face_take = np.where(j_first, 3, 1)
    j_corner = np.repeat(pos[j_faces], per_face_take, axis=0)
    within_face = np.arange(j_corner.shape[0]) - np.repeat(
        np.cumsum(per_face_take) - per_face_take, per_face_take
    )
    column = np.where(np.repeat(j_first, per_face_take), within_face, 2)
    j_flat = j_corner[np.arange(j_corner.shape[0]), column]
    poly_ids, j_sizes = np.unique(j_poly, return_counts=True)
    j_sizes = j_sizes + 2
    j_start = np.cumsum(j_sizes) - j_sizes
    # a flipped polygon is the reversed cycle from the same first corner
    within = np.arange(j_flat.size) - np.repeat(j_start, j_sizes)
    size_rep = np.repeat(j_sizes, j_sizes)
    j_flip = np.repeat(flipped[j_faces[j_first]], j_sizes)
    reverse = (size_rep - within) % size_rep
    j_flat = j_flat[np.repeat(j_start, j_sizes) + np.where(j_flip, reverse, within)]
    j_key = np.full(n_poly + 1, n, dtype=np.int64)
    np.minimum.at(j_key, j_poly, j_faces)

    sizes = np.concatenate([np.full(lone_ids.size, 3, dtype=np.int64), j_sizes])
    keys = np.concatenate([lone_ids, j_key[poly_ids]])
    lone_start = 3 * np.arange(lone_ids.size, dtype=np.int64)
    rec_start = np.concatenate([lone_start, 3 * lone_ids.size + j_start])
    corners = np.concatenate([(3 * lone_ids[:, None] + np.arange(3)).reshape(-1), j_flat])
    rec_order = np.argsort(keys, kind="stable")
    sizes = sizes[rec_order]
    offsets = np.arange(int(sizes.sum())) - np.repeat(np.cumsum(sizes) - sizes, sizes)
    flat = corners[np.repeat(rec_start[rec_order], sizes) + offsets]
    return sizes, flat.astype(np.int64), int(poly_ids.size)


def record_of_corner(sizes: np.ndarray) -> np.ndarray:
    return np.repeat(np.arange(sizes.size), sizes)
