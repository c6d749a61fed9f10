"""numba bodies of `meshcheck.core.kernels` (imported only through it; compiled once, then cached).

Every loop here runs over array elements in compiled code; each function states the numpy
function whose answer it must equal.
"""

from __future__ import annotations

from typing import Any

import numba as nb
import numpy as np

_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_M3 = np.uint64(0x9E3779B97F4A7C15)
_S21 = np.uint64(21)
_S43 = np.uint64(43)
_S42 = np.uint64(42)
_S22 = np.uint64(22)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)

_JIT: dict[str, Any] = {"cache": True, "nogil": True}


@nb.njit(**_JIT)
def _hash3(x, y, z):
    h = x * _M1
    t = y * _M2
    h += (t << _S21) | (t >> _S43)
    t = z * _M3
    h += (t << _S42) | (t >> _S22)
    h = (h ^ (h >> _S30)) * _M1
    h = (h ^ (h >> _S27)) * _M2
    return h ^ (h >> _S31)


_SIGN = np.uint64(0x8000000000000000)
_EXPONENT = np.uint64(0x7FF0000000000000)


@nb.njit(**_JIT)
def group_rows(bits, singles, as_float):
    """= weld.row_groups: open addressing on the rows' bits, ids in order of first use.

    With `as_float` the rows are float64 bit patterns and get weld.exact_groups' rules
    without a cleaned copy: -0.0 equals 0.0, and a row with NaN or ±inf is its own group.
    """
    n = bits.shape[0]
    size = 1
    while size < 2 * n:
        size <<= 1
    mask = np.uint64(size - 1)
    table = np.full(size, -1, dtype=np.int32)  # callers keep n below 2**31
    group = np.empty(n, dtype=np.int64)
    has_singles = singles.size > 0
    next_id = 0
    for i in range(n):
        x, y, z = bits[i, 0], bits[i, 1], bits[i, 2]
        single = has_singles and singles[i]
        if as_float:
            single = single or (x & _EXPONENT) == _EXPONENT or (y & _EXPONENT) == _EXPONENT
            single = single or (z & _EXPONENT) == _EXPONENT
            x = np.uint64(0) if x == _SIGN else x
            y = np.uint64(0) if y == _SIGN else y
            z = np.uint64(0) if z == _SIGN else z
        if single:
            group[i] = next_id
            next_id += 1
            continue
        slot = _hash3(x, y, z) & mask
        while True:
            j = table[slot]
            if j < 0:
                table[slot] = i
                group[i] = next_id
                next_id += 1
                break
            u, v, w = bits[j, 0], bits[j, 1], bits[j, 2]
            if as_float:
                u = np.uint64(0) if u == _SIGN else u
                v = np.uint64(0) if v == _SIGN else v
                w = np.uint64(0) if w == _SIGN else w
            if u == x and v == y and w == z:
                group[i] = group[j]
                break
            slot = (slot + np.uint64(1)) & mask
    return group


@nb.njit(**_JIT)
def edge_table(faces, n_vertices):
    """= topology._edge_table on the numpy path: half-edges in stable (lo, hi) order, and
    per unique edge its first sorted position, multiplicity, first half-edge and (lo, hi).

    Half-edge 3f+k runs from corner k to k+1 of face f. A counting sort by `lo` (stable)
    that carries `hi` along, then each bucket — about six half-edges on a mesh — sorted by
    `hi` by insertion (a stable merge sort for a vertex with many edges); runs of equal
    `hi` in a bucket are the edges. No (lo, hi) arrays are built: 16 bytes per half-edge.
    """
    n = faces.shape[0] * 3
    start = np.zeros(n_vertices + 1, dtype=np.int64)
    for f in range(faces.shape[0]):
        a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
        start[min(a, b) + 1] += 1
        start[min(b, c) + 1] += 1
        start[min(c, a) + 1] += 1
    for v in range(n_vertices):
        start[v + 1] += start[v]
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    key = np.empty(n, dtype=np.int64)
    for i in range(n):
        f, k = i // 3, i % 3
        a, b = faces[f, k], faces[f, (k + 1) % 3]
        v = min(a, b)
        order[fill[v]] = i
        key[fill[v]] = max(a, b)
        fill[v] += 1
    n_edges = 0
    for v in range(n_vertices):
        s, e = start[v], start[v + 1]
        if e - s > 32:
            perm = np.argsort(key[s:e], kind="mergesort")
            chunk_order = order[s:e].copy()
            chunk_key = key[s:e].copy()
            for j in range(e - s):
                order[s + j] = chunk_order[perm[j]]
                key[s + j] = chunk_key[perm[j]]
        else:
            for j in range(s + 1, e):
                item, k = order[j], key[j]
                m = j - 1
                while m >= s and key[m] > k:
                    order[m + 1] = order[m]
                    key[m + 1] = key[m]
                    m -= 1
                order[m + 1] = item
                key[m + 1] = k
        for j in range(s, e):
            if j == s or key[j] != key[j - 1]:
                n_edges += 1
    starts = np.empty(n_edges, dtype=np.int64)
    edges = np.empty((n_edges, 2), dtype=np.int64)
    half_edge_edge = np.empty(n, dtype=np.int64)
    edge = -1
    for v in range(n_vertices):
        for j in range(start[v], start[v + 1]):
            if j == start[v] or key[j] != key[j - 1]:
                edge += 1
                starts[edge] = j
                edges[edge, 0] = v
                edges[edge, 1] = key[j]
            half_edge_edge[order[j]] = edge
    edge_count = np.empty(n_edges, dtype=np.int64)
    first_half = np.empty(n_edges, dtype=np.int64)
    for edge in range(n_edges):
        stop = starts[edge + 1] if edge + 1 < n_edges else n
        edge_count[edge] = stop - starts[edge]
        first_half[edge] = order[starts[edge]]
    # manifold edges: their two half-edges, whether both run the same way (inconsistent
    # winding) and whether the faces share their third vertex too (a pillow: twin faces)
    n_manifold = 0
    for edge in range(n_edges):
        if edge_count[edge] == 2:
            n_manifold += 1
    manifold_edges = np.empty(n_manifold, dtype=np.int64)
    h1 = np.empty(n_manifold, dtype=np.int64)
    h2 = np.empty(n_manifold, dtype=np.int64)
    same_way = np.empty(n_manifold, dtype=np.bool_)
    pillow = np.empty(n_manifold, dtype=np.bool_)
    i = 0
    for edge in range(n_edges):
        if edge_count[edge] == 2:
            a, b = order[starts[edge]], order[starts[edge] + 1]
            fa, ka, fb, kb = a // 3, a % 3, b // 3, b % 3
            manifold_edges[i] = edge
            h1[i] = a
            h2[i] = b
            same_way[i] = faces[fa, ka] == faces[fb, kb]
            pillow[i] = faces[fa, (ka + 2) % 3] == faces[fb, (kb + 2) % 3]
            i += 1
    return (
        order,
        starts,
        edge_count,
        half_edge_edge,
        edges,
        first_half,
        manifold_edges,
        h1,
        h2,
        same_way,
        pillow,
    )


@nb.njit(**_JIT)
def _root(parent, v):
    while parent[v] != v:
        parent[v] = parent[parent[v]]  # path halving
        v = parent[v]
    return v


@nb.njit(**_JIT)
def components(n, a, b):
    """= topology._components: union-find, the smaller root always wins, so every root is
    its component's smallest node and labels come out in order of that node."""
    parent = np.arange(n, dtype=np.int64)
    for i in range(a.size):
        ra = _root(parent, a[i])
        rb = _root(parent, b[i])
        if ra < rb:
            parent[rb] = ra
        elif rb < ra:
            parent[ra] = rb
    labels = np.empty(n, dtype=np.int64)
    count = 0
    for v in range(n):
        r = _root(parent, v)
        if r == v:
            labels[v] = count
            count += 1
        else:
            labels[v] = labels[r]
    return labels, count


@nb.njit(**_JIT)
def face_measures(points, faces, centre):
    """= geometry.measure's face arrays, the same operations in the same order per face:
    (twice_area, edge lengths, angle sum per vertex, normal e0 × −e2, volume terms, all
    finite); the angle sums add corners in the order bincount does. Bit-identical but for
    the angles: numpy's vectorised atan2 and libm's differ by ≤ 1 ulp."""
    n = faces.shape[0]
    twice_area = np.empty(n)
    lengths = np.empty((n, 3))
    angle_sum = np.zeros(points.shape[0])
    normal = np.empty((n, 3))
    volume = np.empty(n)
    finite = True
    cx, cy, cz = centre[0], centre[1], centre[2]
    for f in range(n):
        a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
        ax, ay, az = points[a, 0] - cx, points[a, 1] - cy, points[a, 2] - cz
        bx, by, bz = points[b, 0] - cx, points[b, 1] - cy, points[b, 2] - cz
        qx, qy, qz = points[c, 0] - cx, points[c, 1] - cy, points[c, 2] - cz
        e0x, e0y, e0z = bx - ax, by - ay, bz - az
        e1x, e1y, e1z = qx - bx, qy - by, qz - bz
        e2x, e2y, e2z = ax - qx, ay - qy, az - qz
        mx, my, mz = -e2x, -e2y, -e2z
        nx = e0y * mz - e0z * my
        ny = e0z * mx - e0x * mz
        nz = e0x * my - e0y * mx
        area2 = np.sqrt(nx**2 + ny**2 + nz**2)
        l0 = np.sqrt(e0x * e0x + e0y * e0y + e0z * e0z)
        l1 = np.sqrt(e1x * e1x + e1y * e1y + e1z * e1z)
        l2 = np.sqrt(e2x * e2x + e2y * e2y + e2z * e2z)
        d0 = -(e0x * e2x + e0y * e2y + e0z * e2z)
        d1 = -(e1x * e0x + e1y * e0y + e1z * e0z)
        d2 = -(e2x * e1x + e2y * e1y + e2z * e1z)
        vol = (ax * nx + ay * ny + az * nz) / 6.0
        twice_area[f] = area2
        lengths[f, 0], lengths[f, 1], lengths[f, 2] = l0, l1, l2
        angle_sum[a] += np.arctan2(area2, d0)
        angle_sum[b] += np.arctan2(area2, d1)
        angle_sum[c] += np.arctan2(area2, d2)
        normal[f, 0], normal[f, 1], normal[f, 2] = nx, ny, nz
        volume[f] = vol
        ok = np.isfinite(area2) and np.isfinite(vol)
        if not (ok and np.isfinite(l0) and np.isfinite(l1) and np.isfinite(l2)):
            finite = False
    return twice_area, lengths, angle_sum, normal, volume, finite


@nb.njit(**_JIT)
def faces_by_first_vertex(rank, faces):
    """= locality's (stable argsort of each renumbered face's smallest id, faces renumbered
    and put in that order), by one counting sort instead of a gather, a sort and a take."""
    n = faces.shape[0]
    count = np.zeros(rank.size + 1, dtype=np.int64)
    first = np.empty(n, dtype=np.int64)
    for f in range(n):
        m = min(rank[faces[f, 0]], rank[faces[f, 1]], rank[faces[f, 2]])
        first[f] = m
        count[m + 1] += 1
    for v in range(rank.size):
        count[v + 1] += count[v]
    order = np.empty(n, dtype=np.int64)
    out = np.empty((n, 3), dtype=np.int64)
    for f in range(n):
        pos = count[first[f]]
        count[first[f]] += 1
        order[pos] = f
        out[pos, 0] = rank[faces[f, 0]]
        out[pos, 1] = rank[faces[f, 1]]
        out[pos, 2] = rank[faces[f, 2]]
    return order, out


@nb.njit(**_JIT)
def corner_fans(faces, n_vertices):
    """Fan id of every corner: the corners at one vertex joined across its manifold edges.

    Corner 3f+k sits at vertex faces[f,k], between its neighbours faces[f,k+1] and
    faces[f,k+2]. Among the corners at a vertex v, every face on edge {v, w} has a corner
    naming w as one of those two neighbours, so edge {v, w} is manifold exactly when two
    corners at v name w, and then those two corners are in one fan — whatever the faces'
    winding. Corners are bucketed by vertex (a counting sort) and each bucket is solved on
    its own, in cache: no walk across the mesh, no global graph. Fans are numbered by
    vertex, then by their first corner (fan numbers are internal: only counts and
    memberships leave the topology). Returns (fan of each corner (int32), fan count,
    vertex of each fan).
    """
    n = faces.shape[0] * 3
    start = np.zeros(n_vertices + 1, dtype=np.int64)
    for f in range(faces.shape[0]):
        for k in range(3):
            start[faces[f, k] + 1] += 1
    largest = 0
    for v in range(n_vertices):
        largest = max(largest, start[v + 1])
        start[v + 1] += start[v]
    fill = start[:-1].copy()
    corners = np.empty(n, dtype=np.int32)  # callers keep n below 2**31
    after = np.empty(n, dtype=np.int32)  # the corner's two neighbours, in bucket order
    before = np.empty(n, dtype=np.int32)
    for f in range(faces.shape[0]):
        a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
        for k in range(3):
            v = a if k == 0 else (b if k == 1 else c)
            pos = fill[v]
            fill[v] += 1
            corners[pos] = 3 * f + k
            after[pos] = b if k == 0 else (c if k == 1 else a)
            before[pos] = c if k == 0 else (a if k == 1 else b)
    keys = np.empty(2 * largest, dtype=np.int64)
    slots = np.empty(2 * largest, dtype=np.int64)
    parent = np.empty(largest, dtype=np.int64)
    fan_of_corner = np.empty(n, dtype=np.int32)
    fan_vertex = np.empty(n_vertices + 16, dtype=np.int32)  # grown if vertices have several
    n_fans = 0
    for v in range(n_vertices):
        s, e = start[v], start[v + 1]
        d = e - s
        for t in range(d):
            keys[2 * t] = after[s + t]
            keys[2 * t + 1] = before[s + t]
            slots[2 * t] = t
            slots[2 * t + 1] = t
            parent[t] = t
        m = 2 * d
        if m > 64:
            perm = np.argsort(keys[:m], kind="mergesort")
            sorted_keys = keys[:m][perm]
            sorted_slots = slots[:m][perm]
            keys[:m] = sorted_keys
            slots[:m] = sorted_slots
        else:
            for j in range(1, m):
                key, slot = keys[j], slots[j]
                i = j - 1
                while i >= 0 and keys[i] > key:
                    keys[i + 1] = keys[i]
                    slots[i + 1] = slots[i]
                    i -= 1
                keys[i + 1] = key
                slots[i + 1] = slot
        j = 0
        while j < m:
            run = j + 1
            while run < m and keys[run] == keys[j]:
                run += 1
            if run - j == 2:  # a manifold edge: its two corners at v share a fan
                a = _root(parent, slots[j])
                b = _root(parent, slots[j + 1])
                if a < b:
                    parent[b] = a
                elif b < a:
                    parent[a] = b
            j = run
        for t in range(d):
            r = _root(parent, t)
            if r == t:
                if n_fans == fan_vertex.size:
                    grown = np.empty(2 * fan_vertex.size, dtype=np.int32)
                    grown[:n_fans] = fan_vertex
                    fan_vertex = grown
                fan_vertex[n_fans] = v
                slots[t] = n_fans
                n_fans += 1
            else:
                slots[t] = slots[r]
            fan_of_corner[corners[s + t]] = slots[t]
    return fan_of_corner, n_fans, fan_vertex[:n_fans].astype(np.int64)
