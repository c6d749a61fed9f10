"""numba bodies of `meshcheck.core.self_intersections` (imported lazily, only through it).

`level_pairs` walks the buckets of one grid level, applies the same broad-phase filters as
the numpy path and decides each candidate pair with the same filtered predicates (same
formulas, same evaluation order, hence the same proven bounds; no fastmath). A pair any of
whose needed predicates the filter leaves undecided is returned apart, and the caller decides
it exactly with the numpy narrow phase: the answers of both paths are therefore identical.
Candidate pairs are never stored, only hits and undecided pairs.
"""

from __future__ import annotations

from typing import Any

import numba as nb
import numpy as np

from meshcheck.core.predicates import O2_ERR, O2_HI, O2_LO, O3_ERR, O3_HI, O3_LO

_JIT: dict[str, Any] = {"cache": True, "nogil": True}

_H1 = np.uint64(0x9E3779B97F4A7C15)
_H2 = np.uint64(0xC2B2AE3D27D4EB4F)
_H3 = np.uint64(0x165667B19E3779F9)
_KEY_MASK = np.uint64((1 << 62) - 1)
_S29 = np.uint64(29)
_S32 = np.uint64(32)

UNDECIDED = 2


@nb.njit(**_JIT)
def _in3(x):
    a = abs(x)
    return a == 0.0 or (a >= O3_LO and a <= O3_HI)


@nb.njit(**_JIT)
def _in2(x):
    a = abs(x)
    return a == 0.0 or (a >= O2_LO and a <= O2_HI)


@nb.njit(**_JIT)
def _o3(a, b, c, d):
    """= predicates.orient3d_filter: -1, 0, 1, or UNDECIDED."""
    ax = b[0] - a[0]
    ay = b[1] - a[1]
    az = b[2] - a[2]
    bx = c[0] - a[0]
    by = c[1] - a[1]
    bz = c[2] - a[2]
    cx = d[0] - a[0]
    cy = d[1] - a[1]
    cz = d[2] - a[2]
    if not (
        _in3(ax)
        and _in3(ay)
        and _in3(az)
        and _in3(bx)
        and _in3(by)
        and _in3(bz)
        and _in3(cx)
        and _in3(cy)
        and _in3(cz)
    ):
        return UNDECIDED
    p1 = by * cz
    p2 = bz * cy
    p3 = bz * cx
    p4 = bx * cz
    p5 = bx * cy
    p6 = by * cx
    det = ax * (p1 - p2) + ay * (p3 - p4) + az * (p5 - p6)
    perm = (
        abs(ax) * (abs(p1) + abs(p2))
        + abs(ay) * (abs(p3) + abs(p4))
        + abs(az) * (abs(p5) + abs(p6))
    )
    if abs(det) > O3_ERR * perm:
        return 1 if det > 0.0 else -1
    if perm == 0.0:
        return 0
    return UNDECIDED


@nb.njit(**_JIT)
def _plane(planes, f, p):
    """= predicates.plane_filter: orient3d(face f, p) from the face's packed terms."""
    if planes[f, 9] == 0.0:
        return UNDECIDED
    px = p[0] - planes[f, 0]
    py = p[1] - planes[f, 1]
    pz = p[2] - planes[f, 2]
    if not (_in3(px) and _in3(py) and _in3(pz)):
        return UNDECIDED
    det = planes[f, 3] * px + planes[f, 4] * py + planes[f, 5] * pz
    perm = planes[f, 6] * abs(px) + planes[f, 7] * abs(py) + planes[f, 8] * abs(pz)
    if abs(det) > O3_ERR * perm:
        return 1 if det > 0.0 else -1
    if perm == 0.0:
        return 0
    return UNDECIDED


@nb.njit(**_JIT)
def _o2(a, b, c, k):
    """= predicates.orient2d_filter on coordinates ((k + 1) % 3, (k + 2) % 3)."""
    i = (k + 1) % 3
    j = (k + 2) % 3
    ax = b[i] - a[i]
    ay = b[j] - a[j]
    bx = c[i] - a[i]
    by = c[j] - a[j]
    if not (_in2(ax) and _in2(ay) and _in2(bx) and _in2(by)):
        return UNDECIDED
    p1 = ax * by
    p2 = ay * bx
    det = p1 - p2
    perm = abs(p1) + abs(p2)
    if abs(det) > O2_ERR * perm:
        return 1 if det > 0.0 else -1
    if perm == 0.0:
        return 0
    return UNDECIDED


@nb.njit(**_JIT)
def _weak_same(x, y, z):
    """1 if all >= 0 or all <= 0, 0 if not, UNDECIDED if any is."""
    if x == UNDECIDED or y == UNDECIDED or z == UNDECIDED:
        return UNDECIDED
    if (x >= 0 and y >= 0 and z >= 0) or (x <= 0 and y <= 0 and z <= 0):
        return 1
    return 0


@nb.njit(**_JIT)
def _strict_same(x, y, z):
    if x == UNDECIDED or y == UNDECIDED or z == UNDECIDED:
        return UNDECIDED
    if (x > 0 and y > 0 and z > 0) or (x < 0 and y < 0 and z < 0):
        return 1
    return 0


@nb.njit(**_JIT)
def _outside(o, s):
    """= self_intersections._outside: decided and strictly outside."""
    return s != UNDECIDED and o * s < 0


@nb.njit(**_JIT)
def _seg_tri_2d(p, q, t0, t1, t2, o, k):
    """= self_intersections._seg_tri_2d for one pair: 1 meets, 0 apart (proven by decided
    signs), UNDECIDED."""
    unsure = False
    for e in range(3):
        if e == 0:
            u, w = t0, t1
        elif e == 1:
            u, w = t1, t2
        else:
            u, w = t2, t0
        s1 = _o2(u, w, p, k)
        s2 = _o2(u, w, q, k)
        if _outside(o, s1) and _outside(o, s2):
            return 0
        if s1 == UNDECIDED or s2 == UNDECIDED:
            unsure = True
    r = _strict_same(_o2(p, q, t0, k), _o2(p, q, t1, k), _o2(p, q, t2, k))
    if r == 1:
        return 0
    if unsure or r == UNDECIDED:
        return UNDECIDED
    return 1


@nb.njit(**_JIT)
def _outside_all(u, w, o, x0, x1, x2, k):
    """1 if x0, x1, x2 are all strictly outside edge uw of a face of orientation o (decided),
    0 if not, UNDECIDED if that depends on undecided signs."""
    s0 = _o2(u, w, x0, k)
    s1 = _o2(u, w, x1, k)
    s2 = _o2(u, w, x2, k)
    if _outside(o, s0) and _outside(o, s1) and _outside(o, s2):
        return 1
    if s0 == UNDECIDED or s1 == UNDECIDED or s2 == UNDECIDED:
        return UNDECIDED
    return 0


@nb.njit(**_JIT)
def _tri_tri_2d(a0, a1, a2, oa, b0, b1, b2, ob, k):
    """= self_intersections._tri_tri_2d for one pair: 1 meets, 0 apart, UNDECIDED."""
    unsure = False
    for e in range(6):
        if e == 0:
            r = _outside_all(a0, a1, oa, b0, b1, b2, k)
        elif e == 1:
            r = _outside_all(a1, a2, oa, b0, b1, b2, k)
        elif e == 2:
            r = _outside_all(a2, a0, oa, b0, b1, b2, k)
        elif e == 3:
            r = _outside_all(b0, b1, ob, a0, a1, a2, k)
        elif e == 4:
            r = _outside_all(b1, b2, ob, a0, a1, a2, k)
        else:
            r = _outside_all(b2, b0, ob, a0, a1, a2, k)
        if r == 1:
            return 0
        if r == UNDECIDED:
            unsure = True
    return UNDECIDED if unsure else 1


@nb.njit(**_JIT)
def _transversal(p, q):
    return p * q <= 0 and (p != 0 or q != 0)


@nb.njit(**_JIT)
def _narrow(fa, fb, idx, pos, planes, axis, orient):
    """= self_intersections._narrow for one candidate pair: 1 counts, 0 not, UNDECIDED."""
    shared = 0
    ja = -1  # a vertex of a that b has (the shared one for one shared vertex)
    na = -1  # a vertex of a that b lacks
    jb = -1
    nb_ = -1
    for i in range(3):
        found = False
        for j in range(3):
            if idx[fa, i] == idx[fb, j]:
                found = True
        if found:
            shared += 1
            ja = i
        else:
            na = i
    for j in range(3):
        found = False
        for i in range(3):
            if idx[fa, i] == idx[fb, j]:
                found = True
        if found:
            jb = j
        else:
            nb_ = j
    if shared == 3:
        return 1
    if shared == 2:
        # certificate: b3 not on a3's side of uw in a's projection (see _narrow_edge)
        b3 = pos[fb, nb_]
        o = _o2(pos[fa, (na + 1) % 3], pos[fa, (na + 2) % 3], b3, axis[fa])
        if o != UNDECIDED and o != orient[fa]:
            return 0
        s = _plane(planes, fa, b3)
        if s != 0:
            return UNDECIDED if s == UNDECIDED else 0
        if o == UNDECIDED:
            return UNDECIDED
        return 1
    if shared == 1:
        v = pos[fa, ja]
        a1 = pos[fa, (ja + 1) % 3]
        a2 = pos[fa, (ja + 2) % 3]
        b1 = pos[fb, (jb + 1) % 3]
        b2 = pos[fb, (jb + 2) % 3]
        sa1 = _plane(planes, fb, a1)
        sa2 = _plane(planes, fb, a2)
        if _strict_same(sa1, sa2, sa1) == 1:
            return 0
        sb1 = _plane(planes, fa, b1)
        sb2 = _plane(planes, fa, b2)
        if _strict_same(sb1, sb2, sb1) == 1:
            return 0
        k = axis[fa]
        if sa1 == UNDECIDED or sa2 == UNDECIDED or sb1 == UNDECIDED or sb2 == UNDECIDED:
            # certificate: disjoint but for v in a's projection
            ob = _o2(v, b1, b2, k)
            if ob == UNDECIDED:
                ob = 0
            if (
                _seg_tri_2d(a1, a2, v, b1, b2, ob, k) == 0
                and _seg_tri_2d(b1, b2, v, a1, a2, orient[fa], k) == 0
            ):
                return 0
            return UNDECIDED
        if sa1 == 0 and sa2 == 0:
            ob = _o2(v, b1, b2, k)
            if ob == UNDECIDED:
                return UNDECIDED
            r = _seg_tri_2d(a1, a2, v, b1, b2, ob, k)
            if r != 0:
                return r
            return _seg_tri_2d(b1, b2, v, a1, a2, orient[fa], k)
        w2 = _o3(a1, a2, b1, b2)
        r = _weak_same(_o3(a1, a2, v, b1), w2, _o3(a1, a2, b2, v))
        if r != 0:
            return r
        return _weak_same(_o3(b1, b2, v, a1), w2, _o3(b1, b2, a2, v))
    # no shared vertex
    s0 = _plane(planes, fa, pos[fb, 0])
    s1 = _plane(planes, fa, pos[fb, 1])
    s2 = _plane(planes, fa, pos[fb, 2])
    if _strict_same(s0, s1, s2) == 1:
        return 0
    t0 = _plane(planes, fb, pos[fa, 0])
    t1 = _plane(planes, fb, pos[fa, 1])
    t2 = _plane(planes, fb, pos[fa, 2])
    if _strict_same(t0, t1, t2) == 1:
        return 0
    k = axis[fa]
    if (
        s0 == UNDECIDED
        or s1 == UNDECIDED
        or s2 == UNDECIDED
        or t0 == UNDECIDED
        or t1 == UNDECIDED
        or t2 == UNDECIDED
    ):
        # certificate: disjoint in a's projection
        ob = _o2(pos[fb, 0], pos[fb, 1], pos[fb, 2], k)
        if ob == UNDECIDED:
            ob = 0
        r = _tri_tri_2d(
            pos[fa, 0],
            pos[fa, 1],
            pos[fa, 2],
            orient[fa],
            pos[fb, 0],
            pos[fb, 1],
            pos[fb, 2],
            ob,
            k,
        )
        return 0 if r == 0 else UNDECIDED
    if s0 == 0 and s1 == 0 and s2 == 0:
        ob = _o2(pos[fb, 0], pos[fb, 1], pos[fb, 2], k)
        if ob == UNDECIDED:
            return UNDECIDED
        return _tri_tri_2d(
            pos[fa, 0],
            pos[fa, 1],
            pos[fa, 2],
            orient[fa],
            pos[fb, 0],
            pos[fb, 1],
            pos[fb, 2],
            ob,
            k,
        )
    undecided = False
    for i in range(3):
        if i == 0:
            p, q = s0, s1
        elif i == 1:
            p, q = s1, s2
        else:
            p, q = s2, s0
        if _transversal(p, q):
            b_p = pos[fb, i]
            b_q = pos[fb, (i + 1) % 3]
            r = _weak_same(
                _o3(b_p, b_q, pos[fa, 0], pos[fa, 1]),
                _o3(b_p, b_q, pos[fa, 1], pos[fa, 2]),
                _o3(b_p, b_q, pos[fa, 2], pos[fa, 0]),
            )
            if r == 1:
                return 1
            if r == UNDECIDED:
                undecided = True
    for j in range(3):
        if j == 0:
            p, q = t0, t1
        elif j == 1:
            p, q = t1, t2
        else:
            p, q = t2, t0
        if _transversal(p, q):
            a_p = pos[fa, j]
            a_q = pos[fa, (j + 1) % 3]
            r = _weak_same(
                _o3(pos[fb, 0], pos[fb, 1], a_p, a_q),
                _o3(pos[fb, 1], pos[fb, 2], a_p, a_q),
                _o3(pos[fb, 2], pos[fb, 0], a_p, a_q),
            )
            if r == 1:
                return 1
            if r == UNDECIDED:
                undecided = True
    return UNDECIDED if undecided else 0


@nb.njit(**_JIT)
def _key(ix, iy, iz, dims, linear):
    """= self_intersections._keys for one cell."""
    if linear:
        return ix + dims[0] * (iy + dims[1] * iz)
    h = (np.uint64(ix) * _H1) ^ (np.uint64(iy) * _H2) ^ (np.uint64(iz) * _H3)
    h ^= h >> _S29
    h *= _H2
    h ^= h >> _S32
    return np.int64(h & _KEY_MASK)


@nb.njit(**_JIT)
def _push(buf, n, a, b):
    if n == buf.shape[0]:
        grown = np.empty((2 * n, 2), dtype=np.int64)
        grown[:n] = buf
        buf = grown
    buf[n, 0] = a
    buf[n, 1] = b
    return buf


@nb.njit(**_JIT)
def level_pairs(
    starts,
    key,
    face,
    native,
    box,
    grp,
    idx,
    pos,
    planes,
    axis,
    orient,
    origin,
    inv,
    dims,
    linear,
    b0,
    b1,
):
    """Pairs of buckets b0..b1-1 of one level: (hits, undecided), each (n, 2) face ids.

    = the numpy path's `_candidate_chunks` + `_broad_filter` + `_narrow`, in one pass."""
    hits = np.empty((1024, 2), dtype=np.int64)
    und = np.empty((64, 2), dtype=np.int64)
    nh = 0
    nu = 0
    for bk in range(b0, b1):
        s = starts[bk]
        e = starts[bk + 1]
        bkey = key[s]
        for i in range(s, e):
            if not native[i]:
                break
            fa = face[i]
            for j in range(i + 1, e):
                fb = face[j]
                if grp[fa] == grp[fb]:
                    continue
                if (
                    box[fa, 0] > box[fb, 3]
                    or box[fb, 0] > box[fa, 3]
                    or box[fa, 1] > box[fb, 4]
                    or box[fb, 1] > box[fa, 4]
                    or box[fa, 2] > box[fb, 5]
                    or box[fb, 2] > box[fa, 5]
                ):
                    continue
                ix = np.int64(np.floor((max(box[fa, 0], box[fb, 0]) - origin[0]) * inv))
                iy = np.int64(np.floor((max(box[fa, 1], box[fb, 1]) - origin[1]) * inv))
                iz = np.int64(np.floor((max(box[fa, 2], box[fb, 2]) - origin[2]) * inv))
                if _key(ix, iy, iz, dims, linear) != bkey:
                    continue
                r = _narrow(fa, fb, idx, pos, planes, axis, orient)
                if r == 1:
                    hits = _push(hits, nh, fa, fb)
                    nh += 1
                elif r == UNDECIDED:
                    und = _push(und, nu, fa, fb)
                    nu += 1
    return hits[:nh].copy(), und[:nu].copy()


@nb.njit(**_JIT)
def face_terms(P, Pbox):
    """= predicates.plane_terms + self_intersections._face_axes (filter part) + the boxes.

    Returns planes (K, 10), axis (K,) int8, orient (K,) int8 (0 where the filter cannot
    decide any projection: the caller decides those exactly), box (K, 6)."""
    k = P.shape[0]
    planes = np.empty((k, 10), dtype=np.float64)
    axis = np.zeros(k, dtype=np.int8)
    orient = np.zeros(k, dtype=np.int8)
    box = np.empty((k, 6), dtype=np.float64)
    for f in range(k):
        bx = P[f, 1, 0] - P[f, 0, 0]
        by = P[f, 1, 1] - P[f, 0, 1]
        bz = P[f, 1, 2] - P[f, 0, 2]
        cx = P[f, 2, 0] - P[f, 0, 0]
        cy = P[f, 2, 1] - P[f, 0, 1]
        cz = P[f, 2, 2] - P[f, 0, 2]
        p1 = by * cz
        p2 = bz * cy
        p3 = bz * cx
        p4 = bx * cz
        p5 = bx * cy
        p6 = by * cx
        planes[f, 0] = P[f, 0, 0]
        planes[f, 1] = P[f, 0, 1]
        planes[f, 2] = P[f, 0, 2]
        planes[f, 3] = p1 - p2
        planes[f, 4] = p3 - p4
        planes[f, 5] = p5 - p6
        planes[f, 6] = abs(p1) + abs(p2)
        planes[f, 7] = abs(p3) + abs(p4)
        planes[f, 8] = abs(p5) + abs(p6)
        ok = _in3(bx) and _in3(by) and _in3(bz) and _in3(cx) and _in3(cy) and _in3(cz)
        planes[f, 9] = 1.0 if ok else 0.0
        if ok:
            best = -1.0
            for ax in range(3):
                n = planes[f, 3 + ax]
                perm = planes[f, 6 + ax]
                if n != 0.0 and (abs(n) > O2_ERR * perm or perm == 0.0) and abs(n) > best:
                    best = abs(n)
                    axis[f] = ax
                    orient[f] = 1 if n > 0.0 else -1
        for c in range(3):
            lo = min(min(Pbox[f, 0, c], Pbox[f, 1, c]), Pbox[f, 2, c])
            hi = max(max(Pbox[f, 0, c], Pbox[f, 1, c]), Pbox[f, 2, c])
            box[f, c] = lo
            box[f, 3 + c] = hi
    return planes, axis, orient, box


@nb.njit(**_JIT)
def cell_entries(box, sel, origin, inv, dims, linear):
    """= self_intersections._face_entries: (keys, faces) of the cells the boxes cover."""
    n = sel.shape[0]
    c0 = np.empty((n, 3), dtype=np.int64)
    c1 = np.empty((n, 3), dtype=np.int64)
    total = 0
    for t in range(n):
        f = sel[t]
        cnt = 1
        for c in range(3):
            c0[t, c] = np.int64(np.floor((box[f, c] - origin[c]) * inv))
            c1[t, c] = np.int64(np.floor((box[f, 3 + c] - origin[c]) * inv))
            cnt *= c1[t, c] - c0[t, c] + 1
        total += cnt
    keys = np.empty(total, dtype=np.int64)
    faces = np.empty(total, dtype=np.int64)
    m = 0
    for t in range(n):
        f = sel[t]
        for iz in range(c0[t, 2], c1[t, 2] + 1):
            for iy in range(c0[t, 1], c1[t, 1] + 1):
                for ix in range(c0[t, 0], c1[t, 0] + 1):
                    keys[m] = _key(ix, iy, iz, dims, linear)
                    faces[m] = f
                    m += 1
    return keys, faces


@nb.njit(**_JIT)
def radix_order(sortkey):
    """A stable argsort of non-negative int64 keys (LSD radix, 16-bit digits)."""
    n = sortkey.shape[0]
    order = np.arange(n)
    if n == 0:
        return order
    top = sortkey.max()
    tmp = np.empty(n, dtype=np.int64)
    shift = 0
    while shift < 64 and (top >> shift) > 0:
        count = np.zeros(65537, dtype=np.int64)
        for i in range(n):
            count[((sortkey[order[i]] >> shift) & 0xFFFF) + 1] += 1
        for d in range(65536):
            count[d + 1] += count[d]
        for i in range(n):
            d = (sortkey[order[i]] >> shift) & 0xFFFF
            tmp[count[d]] = order[i]
            count[d] += 1
        order, tmp = tmp, order
        shift += 16
    return order
