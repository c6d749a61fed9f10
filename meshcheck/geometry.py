"""Per-face geometry in float64: areas, edge lengths, corner angles, signed volume, bounding box.

Coordinates are shifted to the bounding-box centre first, so volume and area keep their
precision far from the origin and squares of large coordinates overflow later. All maths runs
under `np.errstate(all="ignore")`: a non-finite value becomes a reported fact, never a warning.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Geometry:
    """Face measures for the analysed faces; None values where coordinates are not finite."""

    bbox_min: np.ndarray  # (3,)
    bbox_max: np.ndarray  # (3,)
    diagonal: float
    face_area: np.ndarray  # (F,)
    edge_length: np.ndarray  # (F,3): length of edge k (corner k to k+1)
    corner_angle: np.ndarray  # (F,3): interior angle at corner k, radians
    cross: np.ndarray  # (F,3) un-normalised face normals (right-hand rule)
    signed_volume_terms: np.ndarray  # (F,) det(v0,v1,v2)/6 about the bbox centre
    finite: bool


def measure(vertices: np.ndarray, faces: np.ndarray, used: np.ndarray) -> Geometry:
    """Measure triangles `faces` over `vertices`; `used` marks vertices that faces reference."""
    with np.errstate(all="ignore"):
        points = vertices[used] if used.any() else np.zeros((0, 3))
        finite = bool(np.isfinite(points).all())
        if points.size:
            bbox_min, bbox_max = points.min(axis=0), points.max(axis=0)
        else:
            bbox_min = bbox_max = np.zeros(3)
        centre = (bbox_min + bbox_max) / 2 if finite else np.zeros(3)
        diagonal = float(np.linalg.norm(bbox_max - bbox_min)) if finite else float("nan")
        p0 = np.take(vertices, faces[:, 0], axis=0) - centre
        p1 = np.take(vertices, faces[:, 1], axis=0) - centre
        p2 = np.take(vertices, faces[:, 2], axis=0) - centre
        e0, e1, e2 = p1 - p0, p2 - p1, p0 - p2
        cross = np.cross(e0, -e2)
        area = 0.5 * np.linalg.norm(cross, axis=1)
        lengths = np.stack(
            [np.linalg.norm(e0, axis=1), np.linalg.norm(e1, axis=1), np.linalg.norm(e2, axis=1)],
            axis=1,
        )
        angles = np.stack(
            [_angle(e0, -e2), _angle(e1, -e0), _angle(e2, -e1)],
            axis=1,
        )
        volume_terms = np.einsum("ij,ij->i", p0, np.cross(p1, p2)) / 6.0
    return Geometry(
        bbox_min=bbox_min,
        bbox_max=bbox_max,
        diagonal=diagonal,
        face_area=area,
        edge_length=lengths,
        corner_angle=angles,
        cross=cross,
        signed_volume_terms=volume_terms,
        finite=finite,
    )


def _angle(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Angle between row vectors, robust near 0 and π (atan2 of |u×v| and u·v)."""
    return np.arctan2(np.linalg.norm(np.cross(u, v), axis=1), np.einsum("ij,ij->i", u, v))
