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

UNDECIDED = 2


@nb.njit(**_JIT)
def _in3(x):
    a = abs(x)
    return (a == 0.0) | ((a >= O3_LO) & (a <= O3_HI))  # no branches: ~15% faster tests


@nb.njit(**_JIT)
def _in2(x):
    a = abs(x)
    return (a == 0.0) | ((a >= O2_LO) & (a <= O2_HI))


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
        & _in3(ay)
        & _in3(az)
        & _in3(bx)
        & _in3(by)
        & _in3(bz)
        & _in3(cx)
        & _in3(cy)
        & _in3(cz)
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
    px = p[0] - planes[f, 0]
    py = p[1] - planes[f, 1]
    pz = p[2] - planes[f, 2]
    if not ((planes[f, 9] != 0.0) & _in3(px) & _in3(py) & _in3(pz)):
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
    if not (_in2(ax) & _in2(ay) & _in2(bx) & _in2(by)):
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
def _pt(pos, f, i):
    """Corner i of face f as a tuple of scalars (no array view: measured a little faster)."""
    return (pos[f, i, 0], pos[f, i, 1], pos[f, i, 2])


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
        b3 = _pt(pos, fb, nb_)
        o = _o2(_pt(pos, fa, (na + 1) % 3), _pt(pos, fa, (na + 2) % 3), b3, axis[fa])
        if o != UNDECIDED and o != orient[fa]:
            return 0
        s = _plane(planes, fa, b3)
        if s != 0:
            return UNDECIDED if s == UNDECIDED else 0
        if o == UNDECIDED:
            return UNDECIDED
        return 1
    if shared == 1:
        v = _pt(pos, fa, ja)
        a1 = _pt(pos, fa, (ja + 1) % 3)
        a2 = _pt(pos, fa, (ja + 2) % 3)
        b1 = _pt(pos, fb, (jb + 1) % 3)
        b2 = _pt(pos, fb, (jb + 2) % 3)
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
    s0 = _plane(planes, fa, _pt(pos, fb, 0))
    s1 = _plane(planes, fa, _pt(pos, fb, 1))
    s2 = _plane(planes, fa, _pt(pos, fb, 2))
    if _strict_same(s0, s1, s2) == 1:
        return 0
    t0 = _plane(planes, fb, _pt(pos, fa, 0))
    t1 = _plane(planes, fb, _pt(pos, fa, 1))
    t2 = _plane(planes, fb, _pt(pos, fa, 2))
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
        ob = _o2(_pt(pos, fb, 0), _pt(pos, fb, 1), _pt(pos, fb, 2), k)
        if ob == UNDECIDED:
            ob = 0
        r = _tri_tri_2d(
            _pt(pos, fa, 0),
            _pt(pos, fa, 1),
            _pt(pos, fa, 2),
            orient[fa],
            _pt(pos, fb, 0),
            _pt(pos, fb, 1),
            _pt(pos, fb, 2),
            ob,
            k,
        )
        return 0 if r == 0 else UNDECIDED
    if s0 == 0 and s1 == 0 and s2 == 0:
        ob = _o2(_pt(pos, fb, 0), _pt(pos, fb, 1), _pt(pos, fb, 2), k)
        if ob == UNDECIDED:
            return UNDECIDED
        return _tri_tri_2d(
            _pt(pos, fa, 0),
            _pt(pos, fa, 1),
            _pt(pos, fa, 2),
            orient[fa],
            _pt(pos, fb, 0),
            _pt(pos, fb, 1),
            _pt(pos, fb, 2),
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
            b_p = _pt(pos, fb, i)
            b_q = _pt(pos, fb, (i + 1) % 3)
            r = _weak_same(
                _o3(b_p, b_q, _pt(pos, fa, 0), _pt(pos, fa, 1)),
                _o3(b_p, b_q, _pt(pos, fa, 1), _pt(pos, fa, 2)),
                _o3(b_p, b_q, _pt(pos, fa, 2), _pt(pos, fa, 0)),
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
            a_p = _pt(pos, fa, j)
            a_q = _pt(pos, fa, (j + 1) % 3)
            r = _weak_same(
                _o3(_pt(pos, fb, 0), _pt(pos, fb, 1), a_p, a_q),
                _o3(_pt(pos, fb, 1), _pt(pos, fb, 2), a_p, a_q),
                _o3(_pt(pos, fb, 2), _pt(pos, fb, 0), a_p, a_q),
            )
            if r == 1:
                return 1
            if r == UNDECIDED:
                undecided = True
    return UNDECIDED if undecided else 0


@nb.njit(**_JIT)
def _push(buf, n, a, b):
    if n == buf.shape[0]:
        grown = np.empty((2 * n, 2), dtype=np.int64)
        grown[:n] = buf
        buf = grown
    buf[n, 0] = a
    buf[n, 1] = b
    return buf


# --------------------------------------------------------------------------- preparation
#
# The per-face kernels fill preallocated arrays over a range of faces, so that the caller can
# split big meshes over a few threads (they release the GIL). numba's own `prange` was not
# used: its default threading layer is neither safe under concurrent callers nor after a fork
# of a process that has started it (the batch runner forks workers after `preload`).


@nb.njit(**_JIT)
def face_filter(Vt, Vb, F, f0, f1, box, ext, axis, orient):
    """Faces f0..f1-1: = predicates.plane_terms + self_intersections._face_axes (filter part)
    + the boxes (of Vb) and their largest extent.

    orient is left 0 with axis 0 for faces with a repeated index, and 0 with axis 3 for
    faces whose projection the filter cannot decide (the caller decides those exactly)."""
    for f in range(f0, f1):
        i0 = F[f, 0]
        i1 = F[f, 1]
        i2 = F[f, 2]
        e = 0.0
        for c in range(3):
            lo = min(min(Vb[i0, c], Vb[i1, c]), Vb[i2, c])
            hi = max(max(Vb[i0, c], Vb[i1, c]), Vb[i2, c])
            box[f, c] = lo
            box[f, 3 + c] = hi
            e = max(e, hi - lo) if c else hi - lo
        ext[f] = e
        axis[f] = 0
        orient[f] = 0
        if i0 in (i1, i2) or i1 == i2:
            continue
        bx = Vt[i1, 0] - Vt[i0, 0]
        by = Vt[i1, 1] - Vt[i0, 1]
        bz = Vt[i1, 2] - Vt[i0, 2]
        cx = Vt[i2, 0] - Vt[i0, 0]
        cy = Vt[i2, 1] - Vt[i0, 1]
        cz = Vt[i2, 2] - Vt[i0, 2]
        axis[f] = 3
        if not (_in3(bx) & _in3(by) & _in3(bz) & _in3(cx) & _in3(cy) & _in3(cz)):
            continue
        p1 = by * cz
        p2 = bz * cy
        p3 = bz * cx
        p4 = bx * cz
        p5 = bx * cy
        p6 = by * cx
        best = -1.0
        for ax in range(3):
            if ax == 0:
                n = p1 - p2
                perm = abs(p1) + abs(p2)
            elif ax == 1:
                n = p3 - p4
                perm = abs(p3) + abs(p4)
            else:
                n = p5 - p6
                perm = abs(p5) + abs(p6)
            if n != 0.0 and (abs(n) > O2_ERR * perm or perm == 0.0) and abs(n) > best:
                best = abs(n)
                axis[f] = ax
                orient[f] = 1 if n > 0.0 else -1


@nb.njit(**_JIT)
def box_stats(box, orient):
    """(number of faces with orient != 0, low corner, high corner of their boxes)."""
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    n = 0
    for f in range(box.shape[0]):
        if orient[f] == 0:
            continue
        n += 1
        for c in range(3):
            lo[c] = min(lo[c], box[f, c])
            hi[c] = max(hi[c], box[f, 3 + c])
    return n, lo, hi


@nb.njit(**_JIT)
def sort_pairs(keys, vals):
    """keys and vals reordered by keys (non-negative int64), stably: LSD radix sort."""
    n = keys.shape[0]
    if n == 0:
        return keys.copy(), vals.copy()
    top = keys.max()
    bits = 0
    while bits < 64 and (top >> bits) > 0:
        bits += 1
    passes = max(1, (bits + 10) // 11)
    digit = (bits + passes - 1) // passes
    size = 1 << digit
    mask = size - 1
    k1 = keys.copy()
    v1 = vals.copy()
    if bits == 0:
        return k1, v1
    k2 = np.empty_like(k1)
    v2 = np.empty_like(v1)
    count = np.empty(size + 1, dtype=np.int64)
    shift = 0
    for _ in range(passes):
        count[:] = 0
        for i in range(n):
            count[((k1[i] >> shift) & mask) + 1] += 1
        for d in range(size):
            count[d + 1] += count[d]
        for i in range(n):
            d = (k1[i] >> shift) & mask
            t = count[d]
            k2[t] = k1[i]
            v2[t] = v1[i]
            count[d] = t + 1
        k1, k2 = k2, k1
        v1, v2 = v2, v1
        shift += digit
    return k1, v1


@nb.njit(**_JIT)
def spatial_order(box, orient, origin, inv, dims):
    """The faces with orient != 0, ordered by the cell (of size 1 / inv, numbered as in
    `_keys`) of their box's low corner: neighbours in space get nearby numbers."""
    n = 0
    for f in range(box.shape[0]):
        if orient[f] != 0:
            n += 1
    keys = np.empty(n, dtype=np.int64)
    sel = np.empty(n, dtype=np.int64)
    t = 0
    for f in range(box.shape[0]):
        if orient[f] != 0:
            ix = np.int64(np.floor((box[f, 0] - origin[0]) * inv))
            iy = np.int64(np.floor((box[f, 1] - origin[1]) * inv))
            iz = np.int64(np.floor((box[f, 2] - origin[2]) * inv))
            keys[t] = ix + dims[0] * (iy + dims[1] * iz)
            sel[t] = f
            t += 1
    return sort_pairs(keys, sel)[1]


@nb.njit(**_JIT)
def gather_faces(
    Vt,
    F,
    g,
    box,
    ext,
    axis,
    orient,
    perm,
    cell,
    t0,
    t1,
    idx,
    pos,
    fbox,
    planes,
    fax,
    fori,
    grp,
    lvl,
):
    """Rows t0..t1-1 of the prepared mesh: face perm[t] of the input, with its plane terms
    (= predicates.plane_terms), box, axis, orientation, group and grid level."""
    for t in range(t0, t1):
        f = perm[t]
        for i in range(3):
            v = F[f, i]
            idx[t, i] = v
            for c in range(3):
                pos[t, i, c] = Vt[v, c]
        for c in range(6):
            fbox[t, c] = box[f, c]
        bx = pos[t, 1, 0] - pos[t, 0, 0]
        by = pos[t, 1, 1] - pos[t, 0, 1]
        bz = pos[t, 1, 2] - pos[t, 0, 2]
        cx = pos[t, 2, 0] - pos[t, 0, 0]
        cy = pos[t, 2, 1] - pos[t, 0, 1]
        cz = pos[t, 2, 2] - pos[t, 0, 2]
        p1 = by * cz
        p2 = bz * cy
        p3 = bz * cx
        p4 = bx * cz
        p5 = bx * cy
        p6 = by * cx
        planes[t, 0] = pos[t, 0, 0]
        planes[t, 1] = pos[t, 0, 1]
        planes[t, 2] = pos[t, 0, 2]
        planes[t, 3] = p1 - p2
        planes[t, 4] = p3 - p4
        planes[t, 5] = p5 - p6
        planes[t, 6] = abs(p1) + abs(p2)
        planes[t, 7] = abs(p3) + abs(p4)
        planes[t, 8] = abs(p5) + abs(p6)
        ok = _in3(bx) & _in3(by) & _in3(bz) & _in3(cx) & _in3(cy) & _in3(cz)
        planes[t, 9] = 1.0 if ok else 0.0
        fax[t] = axis[f]
        fori[t] = orient[f]
        grp[t] = g[f]
        r = ext[f] / cell
        lvl[t] = np.int64(np.ceil(np.log2(r))) if r > 1.0 else 0


# --------------------------------------------------------------------------- broad phase


@nb.njit(**_JIT)
def _cells(box, f, origin, inv):
    c0x = np.int64(np.floor((box[f, 0] - origin[0]) * inv))
    c0y = np.int64(np.floor((box[f, 1] - origin[1]) * inv))
    c0z = np.int64(np.floor((box[f, 2] - origin[2]) * inv))
    c1x = np.int64(np.floor((box[f, 3] - origin[0]) * inv))
    c1y = np.int64(np.floor((box[f, 4] - origin[1]) * inv))
    c1z = np.int64(np.floor((box[f, 5] - origin[2]) * inv))
    return c0x, c0y, c0z, c1x, c1y, c1z


@nb.njit(**_JIT)
def level_entries(box, level, lv, origin, inv, dims):
    """The grid of level `lv` (exact cell numbers): = self_intersections._level_entries.

    Returns (starts, face, corner, native): the entries of each bucket (cell), natives
    first, in bucket order; corner has bit c set where the entry's cell is, along axis c,
    the cell of its face's box low corner (a pair belongs to the bucket iff the OR of its two
    entries' bits is 7: the low corner of the boxes' intersection is then in this cell)."""
    n = box.shape[0]
    total = 0
    for f in range(n):
        if level[f] <= lv:
            c0x, c0y, c0z, c1x, c1y, c1z = _cells(box, f, origin, inv)
            total += (c1x - c0x + 1) * (c1y - c0y + 1) * (c1z - c0z + 1)
    keys = np.empty(total, dtype=np.int64)
    vals = np.empty(total, dtype=np.int64)
    m = 0
    for f in range(n):
        if level[f] > lv:
            continue
        finer = 1 if level[f] < lv else 0
        c0x, c0y, c0z, c1x, c1y, c1z = _cells(box, f, origin, inv)
        for iz in range(c0z, c1z + 1):
            bz = 4 if iz == c0z else 0
            for iy in range(c0y, c1y + 1):
                by = 2 if iy == c0y else 0
                for ix in range(c0x, c1x + 1):
                    bx = 1 if ix == c0x else 0
                    keys[m] = 2 * (ix + dims[0] * (iy + dims[1] * iz)) + finer
                    vals[m] = 8 * f + (bx | by | bz)
                    m += 1
    keys, vals = sort_pairs(keys, vals)
    # keep the buckets holding a native entry (sorted first)
    starts = np.empty(total + 1, dtype=np.int64)
    face = np.empty(total, dtype=np.int64)
    corner = np.empty(total, dtype=np.uint8)
    native = np.empty(total, dtype=np.bool_)
    nb_ = 0
    k = 0
    i = 0
    while i < total:
        cell = keys[i] >> 1
        j = i
        while j < total and (keys[j] >> 1) == cell:
            j += 1
        if (keys[i] & 1) == 0:
            starts[nb_] = k
            nb_ += 1
            for t in range(i, j):
                face[k] = vals[t] >> 3
                corner[k] = vals[t] & 7
                native[k] = (keys[t] & 1) == 0
                k += 1
        i = j
    starts[nb_] = k
    return starts[: nb_ + 1].copy(), face[:k].copy(), corner[:k].copy(), native[:k].copy()


@nb.njit(**_JIT)
def level_entries_dense(box, level, lv, origin, inv, dims, cnt, mark):
    """= `level_entries` by counting sort over all the cells of the level: `cnt` (int32) and
    `mark` (uint8) are zeroed arrays of one entry per cell. Returns None-like empty arrays
    and ok=False if a level has 2^31 entries or more (the caller then sorts instead)."""
    n = box.shape[0]
    total = 0
    for finer in range(2):
        for f in range(n):
            if (level[f] == lv) if finer == 0 else (level[f] < lv):
                c0x, c0y, c0z, c1x, c1y, c1z = _cells(box, f, origin, inv)
                for iz in range(c0z, c1z + 1):
                    for iy in range(c0y, c1y + 1):
                        for ix in range(c0x, c1x + 1):
                            key = ix + dims[0] * (iy + dims[1] * iz)
                            if finer == 0:
                                mark[key] = 1
                            elif mark[key] == 0:
                                continue
                            cnt[key] += 1
                            total += 1
    if total >= (1 << 31) - 1:
        e = np.empty(0, dtype=np.int64)
        return e, e, np.empty(0, dtype=np.uint8), np.empty(0, dtype=np.bool_), False
    n_buckets = 0
    for c in range(cnt.shape[0]):
        if cnt[c] > 0:
            n_buckets += 1
    starts = np.empty(n_buckets + 1, dtype=np.int64)
    b = 0
    run = 0
    for c in range(cnt.shape[0]):
        k = cnt[c]
        if k > 0:
            starts[b] = run
            b += 1
            cnt[c] = run
            run += k
    starts[n_buckets] = run
    face = np.empty(total, dtype=np.int64)
    corner = np.empty(total, dtype=np.uint8)
    native = np.empty(total, dtype=np.bool_)
    for finer in range(2):
        for f in range(n):
            if (level[f] == lv) if finer == 0 else (level[f] < lv):
                c0x, c0y, c0z, c1x, c1y, c1z = _cells(box, f, origin, inv)
                for iz in range(c0z, c1z + 1):
                    bz = 4 if iz == c0z else 0
                    for iy in range(c0y, c1y + 1):
                        by = 2 if iy == c0y else 0
                        for ix in range(c0x, c1x + 1):
                            key = ix + dims[0] * (iy + dims[1] * iz)
                            if finer == 1 and mark[key] == 0:
                                continue
                            t = cnt[key]
                            cnt[key] = t + 1
                            face[t] = f
                            corner[t] = (1 if ix == c0x else 0) | by | bz
                            native[t] = finer == 0
    return starts, face, corner, native, True


@nb.njit(**_JIT)
def level_pairs(starts, face, corner, native, box, grp, idx, pos, planes, axis, orient, b0, b1):
    """Pairs of buckets b0..b1-1 of one level: (hits, undecided), each (n, 2) face ids.

    = the numpy path's `_candidate_chunks` + `_broad_filter` + `_narrow`, in one pass."""
    hits = np.empty((1024, 2), dtype=np.int64)
    und = np.empty((64, 2), dtype=np.int64)
    nh = 0
    nu = 0
    big = 0
    for bk in range(b0, b1):
        big = max(big, starts[bk + 1] - starts[bk])
    lb = np.empty((big, 6), dtype=np.float64)
    lf = np.empty(big, dtype=np.int64)
    lg = np.empty(big, dtype=np.int64)
    lc = np.empty(big, dtype=np.uint8)
    for bk in range(b0, b1):
        s = starts[bk]
        e = starts[bk + 1]
        m = e - s
        for t in range(m):
            f = face[s + t]
            lf[t] = f
            lg[t] = grp[f]
            lc[t] = corner[s + t]
            for c in range(6):
                lb[t, c] = box[f, c]
        for i in range(m):
            if not native[s + i]:
                break
            ci = lc[i]
            gi = lg[i]
            for j in range(i + 1, m):
                if (ci | lc[j]) != 7 or gi == lg[j]:
                    continue
                if (
                    lb[i, 0] > lb[j, 3]
                    or lb[j, 0] > lb[i, 3]
                    or lb[i, 1] > lb[j, 4]
                    or lb[j, 1] > lb[i, 4]
                    or lb[i, 2] > lb[j, 5]
                    or lb[j, 2] > lb[i, 5]
                ):
                    continue
                fa = lf[i]
                fb = lf[j]
                r = _narrow(fa, fb, idx, pos, planes, axis, orient)
                if r == 1:
                    hits = _push(hits, nh, fa, fb)
                    nh += 1
                elif r == UNDECIDED:
                    und = _push(und, nu, fa, fb)
                    nu += 1
    return hits[:nh].copy(), und[:nu].copy()
