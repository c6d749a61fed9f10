"""Which closed shells lie inside which: the orientation a solid's shells should have.

A part with a cavity is two closed shells, the outer one wound outward (positive volume) and
the cavity wound inward (negative volume), so a negative volume alone does not mean "inside
out". A shell's correct sign follows from how many other shells enclose it: even → outward,
odd → inward. Enclosure is decided by ray parity from a point of the shell against each shell
whose bounding box contains it, vectorised over that shell's triangles.
"""

from __future__ import annotations

import numpy as np

# an arbitrary direction, so rays almost surely miss edges and vertices
_RAY = np.array([0.8497596, 0.4172531, 0.3223917])
_MAX_PAIRS = 2_000_000  # bounding-box pairs examined before giving up on nesting


def wrong_orientation(
    points: np.ndarray,
    faces: np.ndarray,
    face_component: np.ndarray,
    volume: np.ndarray,
    solid: np.ndarray,
) -> np.ndarray:
    """Per component: True where a solid shell's volume sign contradicts its nesting depth.

    `solid` marks closed, orientable, consistently wound components; others are never flagged.
    """
    count = volume.size
    wrong = np.zeros(count, dtype=bool)
    ids = np.flatnonzero(solid)
    if ids.size == 0:
        return wrong
    if ids.size == 1 or ids.size * ids.size > _MAX_PAIRS:
        wrong[ids] = volume[ids] < 0  # nothing to nest in (or too many shells: sign alone)
        return wrong
    corners = points[faces]  # (F,3,3)
    low = np.full((count, 3), np.inf)
    high = np.full((count, 3), -np.inf)
    np.minimum.at(low, face_component, corners.min(axis=1))
    np.maximum.at(high, face_component, corners.max(axis=1))
    first_face = np.full(count, faces.shape[0], dtype=np.int64)
    np.minimum.at(first_face, face_component, np.arange(faces.shape[0]))
    depth = np.zeros(count, dtype=np.int64)
    inside_box = (
        (low[ids][:, None, :] >= low[ids][None, :, :]).all(axis=2)
        & (high[ids][:, None, :] <= high[ids][None, :, :]).all(axis=2)
        & (ids[:, None] != ids[None, :])
    )  # [i, j]: shell ids[i] lies in the box of shell ids[j]
    for i, j in zip(*np.nonzero(inside_box), strict=True):
        inner, outer = ids[i], ids[j]
        probe = corners[first_face[inner]].mean(axis=0)
        if _inside(probe, corners[face_component == outer]):
            depth[inner] += 1
    expected_positive = depth[ids] % 2 == 0
    wrong[ids] = (volume[ids] > 0) != expected_positive
    return wrong


def _inside(point: np.ndarray, triangles: np.ndarray) -> bool:
    """Ray parity (Möller–Trumbore over all triangles at once)."""
    with np.errstate(all="ignore"):
        v0, v1, v2 = triangles[:, 0], triangles[:, 1], triangles[:, 2]
        e1, e2 = v1 - v0, v2 - v0
        h = np.cross(_RAY, e2)
        a = np.einsum("ij,ij->i", e1, h)
        f = 1.0 / a
        s = point - v0
        u = f * np.einsum("ij,ij->i", s, h)
        q = np.cross(s, e1)
        v = f * (q @ _RAY)
        t = f * np.einsum("ij,ij->i", e2, q)
        hit = (np.abs(a) > 1e-300) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
    return bool(int(hit.sum()) % 2)
