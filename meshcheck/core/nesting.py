"""How closed shells combine into a solid: the nonzero winding rule, as slicers fill them.

A point is solid when the winding number of the shells around it is not zero (PrusaSlicer's
regular slicing, Cura's union of volumes). Each closed, consistently wound shell adds its sign
(+1 wound outward, positive volume; −1 inward) to the winding number of everything it
encloses. So a cavity is a shell wound inward inside another shell; an outward shell inside an
outward shell is simply more solid (the winding number is 2 there); and a shell is wrongly
wound only where it makes the winding number negative — an inverted outer shell, or any shell
inside such a region.

`plan` finds which shell encloses which (bounding boxes; an edge-triangle crossing test; then
the ray parity of one point),
and chooses for each shell the sign that makes every winding number non-negative while
leaving the solid unchanged: with w the winding number around a shell (the sum of the signs
of the shells enclosing it) and s its sign, the new sign is s when w > 0, +1 when w = 0 and
−s when w < 0. Then every region's new winding number is the absolute value of its old one,
so the nonzero rule fills exactly what it filled before. Shells that may cross each other (an
edge of one through a face of the other) are never flipped, nor is anything nested with them:
flipping there could change the solid.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# an arbitrary direction, so rays almost surely miss edges and vertices
_RAY = np.array([0.8497596, 0.4172531, 0.3223917])
_MAX_PAIRS = 2_000_000  # bounding-box pairs examined before giving up on nesting


@dataclass(frozen=True)
class Plan:
    """Per component: what the winding rule says of each closed shell."""

    flip: np.ndarray  # wound against the rule (makes a winding number negative): flip it
    frozen: np.ndarray  # wound against the rule, but nested with crossing shells: leave it
    doubled: np.ndarray  # outward inside solid material: filled as solid, not a cavity
    winding_around: np.ndarray  # winding number of the region around the shell (int)


def plan(
    points: np.ndarray,
    faces: np.ndarray,
    face_component: np.ndarray,
    volume: np.ndarray,
    solid: np.ndarray,
    crossing: np.ndarray | None = None,
) -> Plan:
    """The orientation plan for the `solid` components (closed, orientable, consistently
    wound); other components are never flagged.

    `crossing` (K, 2) lists the component pairs whose faces cross, from the exact
    self-intersection test (a == b: a shell crossing itself); without it, crossings between
    shells are looked for by edge–triangle tests under a total budget."""
    count = volume.size
    flip = np.zeros(count, dtype=bool)
    frozen = np.zeros(count, dtype=bool)
    doubled = np.zeros(count, dtype=bool)
    around = np.zeros(count, dtype=np.int64)
    ids = np.flatnonzero(solid)
    sign = np.where(volume > 0, 1, -1).astype(np.int64)
    if ids.size == 0:
        return Plan(flip, frozen, doubled, around)
    if ids.size == 1 or ids.size * ids.size > _MAX_PAIRS:
        flip[ids] = volume[ids] < 0  # nothing to nest in (or too many shells: sign alone)
        return Plan(flip, frozen, doubled, around)
    corners = points[faces]  # (F,3,3)
    low = np.full((count, 3), np.inf)
    high = np.full((count, 3), -np.inf)
    np.minimum.at(low, face_component, corners.min(axis=1))
    np.maximum.at(high, face_component, corners.max(axis=1))
    encloses, tangled = _relations(corners, face_component, ids, low, high, crossing)
    # encloses[a, b]: shell ids[a] lies inside shell ids[b]
    s = sign[ids]
    around_ids = encloses.astype(np.int64) @ s
    new = np.where(around_ids > 0, s, np.where(around_ids == 0, 1, -s))
    wants = new != s
    # a shell nested with a crossing pair (or crossing itself) keeps its winding
    related = encloses | encloses.T | np.eye(ids.size, dtype=bool)
    uncertain = (related.astype(np.int64) @ tangled.astype(np.int64)) > 0
    flip[ids] = wants & ~uncertain
    frozen[ids] = wants & uncertain
    # after the plan every winding number is the absolute value of the old one
    doubled[ids] = (np.abs(around_ids + s) >= 2) & (new > 0)
    around[ids] = around_ids
    return Plan(flip, frozen, doubled, around)


def wrong_orientation(
    points: np.ndarray,
    faces: np.ndarray,
    face_component: np.ndarray,
    volume: np.ndarray,
    solid: np.ndarray,
) -> np.ndarray:
    """Per component: True where a shell is wound against the winding rule (flippable or not)."""
    p = plan(points, faces, face_component, volume, solid)
    return p.flip | p.frozen


def _relations(
    corners: np.ndarray,
    face_component: np.ndarray,
    ids: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    crossing: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(encloses, tangled) over the solid shells `ids`: encloses[a, b] when shell a lies inside
    shell b; tangled[a] when shell a may cross another shell (an edge of one passes through a
    face of the other, or the pair is too big to test)."""
    n = ids.size
    encloses = np.zeros((n, n), dtype=bool)
    tangled = np.zeros(n, dtype=bool)
    lo, hi = low[ids], high[ids]
    overlap = (lo[:, None, :] <= hi[None, :, :]).all(axis=2) & (
        hi[:, None, :] >= lo[None, :, :]
    ).all(axis=2)
    np.fill_diagonal(overlap, False)
    shells = {int(k): corners[face_component == ids[k]] for k in np.flatnonzero(overlap.any(1))}
    crossed: set[tuple[int, int]] = set()
    if crossing is not None and len(crossing):
        pairs = np.sort(np.asarray(crossing, dtype=np.int64).reshape(-1, 2), axis=1)
        crossed = {(int(x), int(y)) for x, y in np.unique(pairs, axis=0)}  # shells, not faces
        tangled |= np.isin(ids, pairs[pairs[:, 0] == pairs[:, 1], 0])  # crossing itself
    budget = [_MAX_TOTAL_TESTS]
    for a, b in zip(*np.nonzero(np.triu(overlap)), strict=True):
        if crossing is not None:
            cross = (min(int(ids[a]), int(ids[b])), max(int(ids[a]), int(ids[b]))) in crossed
        else:
            cross = _cross(shells[a], shells[b], budget) or _cross(shells[b], shells[a], budget)
        if cross:
            tangled[a] = tangled[b] = True
            continue
        # two closed surfaces that do not cross are nested or apart: one point decides
        if _inside(shells[a][0].mean(axis=0), shells[b]):
            encloses[a, b] = True
        elif _inside(shells[b][0].mean(axis=0), shells[a]):
            encloses[b, a] = True
    return encloses, tangled


_MAX_TESTS = 20_000_000  # segment-triangle tests for one pair of shells before assuming a cross
_MAX_TOTAL_TESTS = 100_000_000  # and for all pairs of one file (many gear teeth, many pairs)


def _cross(edges_of: np.ndarray, faces_of: np.ndarray, budget: list[int]) -> bool:
    """Whether an edge of the first shell's triangles passes through a triangle of the second
    (True too when the pair is too large to test, or the file's budget is spent: then it may)."""
    p = edges_of.reshape(-1, 3)
    q = np.roll(edges_of, -1, axis=1).reshape(-1, 3)
    tests = p.shape[0] * faces_of.shape[0]
    if tests > _MAX_TESTS or tests > budget[0]:
        return True
    budget[0] -= tests
    step = max(1, _MAX_TESTS // 20 // max(1, faces_of.shape[0]))
    for start in range(0, p.shape[0], step):  # chunks bound the (segments, triangles) arrays
        if _segments_hit(p[start : start + step], q[start : start + step], faces_of):
            return True
    return False


def _segments_hit(p: np.ndarray, q: np.ndarray, triangles: np.ndarray) -> bool:
    """Any segment p→q meeting any triangle (Möller–Trumbore, all pairs at once)."""
    with np.errstate(all="ignore"):
        v0 = triangles[:, 0]
        e1, e2 = triangles[:, 1] - v0, triangles[:, 2] - v0
        d = (q - p)[:, None, :]
        h = np.cross(d, e2[None])
        a = np.einsum("ijk,jk->ij", h, e1)
        f = 1.0 / a
        s = p[:, None, :] - v0[None]
        u = f * np.einsum("ijk,ijk->ij", s, h)
        qv = np.cross(s, e1[None])
        v = f * np.einsum("ijk,ijk->ij", d, qv)
        t = f * np.einsum("ijk,jk->ij", qv, e2)
        hit = (np.abs(a) > 1e-300) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= 1)
    return bool(hit.any())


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
