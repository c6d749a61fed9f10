"""Per-face geometry in float64: areas, edge lengths, angle sums, signed volume, bounding box.

Coordinates are shifted to the bounding-box centre first, so volume and area keep their
precision far from the origin and squares of large coordinates overflow later. The arithmetic
works on coordinate columns (structure of arrays), and reuses the face normal N = e0 × −e2
for everything: |N| = 2·area, every corner angle is atan2(|N|, dot of its two edges), and the
signed volume term is p0 · N / 6. All maths runs under `np.errstate(all="ignore")`: a
non-finite value becomes a reported fact, never a warning.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from meshcheck.core import kernels


@dataclass(frozen=True)
class Geometry:
    """Face measures for the analysed faces."""

    bbox_min: np.ndarray  # (3,)
    bbox_max: np.ndarray  # (3,)
    diagonal: float
    face_area: np.ndarray  # (F,)
    edge_length: np.ndarray  # (F,3): length of edge k (corner k to k+1)
    vertex_angle_sum: np.ndarray  # (V,): interior angles of the faces at each vertex, radians
    cross: np.ndarray  # (F,3) un-normalised face normals (right-hand rule), |cross| = 2·area
    signed_volume_terms: np.ndarray  # (F,) det(v0,v1,v2)/6 about the bbox centre
    finite: bool  # coordinates finite and measures representable (no overflow or underflow)


def measure(vertices: np.ndarray, faces: np.ndarray, used: np.ndarray) -> Geometry:
    """Measure triangles `faces` over `vertices`; `used` marks vertices that faces reference."""
    with np.errstate(all="ignore"):
        # one C pass over the used vertices where it gives numpy's answer, else numpy's
        box = kernels.bounding_box(vertices, used) if kernels.wanted(faces.shape[0]) else None
        if box is not None:
            (bbox_min, bbox_max), finite = box, True
            n_points = 1
        else:
            points = vertices[used] if not used.all() else vertices
            finite = bool(np.isfinite(points).all())
            n_points = points.size
            if points.size:
                bbox_min, bbox_max = points.min(axis=0), points.max(axis=0)
            else:
                bbox_min = bbox_max = np.zeros(3)
        centre = (bbox_min + bbox_max) / 2 if finite else np.zeros(3)
        diagonal = float(np.linalg.norm(bbox_max - bbox_min)) if finite else float("nan")
        extent = float((bbox_max - bbox_min).max()) if finite and n_points else 0.0
        tiny_extent = extent != 0.0 and extent < 2.0**-500  # squared edges would underflow
        if kernels.wanted(faces.shape[0]):
            twice_area, lengths, angle_sum, cross, volume_terms, all_finite = kernels.face_measures(
                vertices, faces, centre
            )
        else:
            twice_area, lengths, angle_sum, cross, volume_terms, all_finite = _face_measures(
                vertices, faces, centre
            )
    return Geometry(
        bbox_min=bbox_min,
        bbox_max=bbox_max,
        diagonal=diagonal,
        face_area=0.5 * twice_area,
        edge_length=lengths,
        vertex_angle_sum=angle_sum,
        cross=cross,
        signed_volume_terms=volume_terms,
        finite=finite and all_finite and not tiny_extent,
    )


def _face_measures(vertices: np.ndarray, faces: np.ndarray, centre: np.ndarray) -> tuple:
    """(twice_area, lengths, vertex angle sums, normals, volume terms, all finite), by columns."""
    columns = [np.ascontiguousarray(vertices[:, axis]) - centre[axis] for axis in range(3)]
    f0, f1, f2 = (np.ascontiguousarray(faces[:, k]) for k in range(3))
    p0 = [np.take(c, f0) for c in columns]
    p1 = [np.take(c, f1) for c in columns]
    p2 = [np.take(c, f2) for c in columns]
    e0 = [b - a for a, b in zip(p0, p1, strict=True)]  # corner 0 -> 1
    e1 = [b - a for a, b in zip(p1, p2, strict=True)]  # corner 1 -> 2
    e2 = [b - a for a, b in zip(p2, p0, strict=True)]  # corner 2 -> 0
    normal = _cross(e0, [-c for c in e2])
    twice_area = np.sqrt(normal[0] ** 2 + normal[1] ** 2 + normal[2] ** 2)
    lengths = np.stack([_norm(e0), _norm(e1), _norm(e2)], axis=1)
    dots = (-_dot(e0, e2), -_dot(e1, e0), -_dot(e2, e1))
    angles = np.stack([np.arctan2(twice_area, d) for d in dots], axis=1).reshape(-1)
    angle_sum = np.bincount(faces.reshape(-1), weights=angles, minlength=vertices.shape[0])
    del angles  # big meshes: 24 bytes per face
    volume_terms = _dot(p0, normal) / 6.0
    all_finite = bool(np.isfinite(twice_area).all() and np.isfinite(lengths).all()) and bool(
        np.isfinite(volume_terms).all()
    )
    return twice_area, lengths, angle_sum, np.stack(normal, axis=1), volume_terms, all_finite


def _cross(u: list[np.ndarray], v: list[np.ndarray]) -> list[np.ndarray]:
    return [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]


def _dot(u: list[np.ndarray], v: list[np.ndarray]) -> np.ndarray:
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def _norm(u: list[np.ndarray]) -> np.ndarray:
    return np.sqrt(_dot(u, u))
