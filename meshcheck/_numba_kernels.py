"""numba bodies of `meshcheck.kernels` (imported only through it; compiled once, then cached).

Every loop here runs over array elements in compiled code; each function states the numpy
function whose answer it must equal.
"""

from __future__ import annotations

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

_JIT = {"cache": True, "nogil": True}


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


@nb.njit(**_JIT)
def group_rows(bits, singles):
    """= weld.row_groups: open addressing on the rows' bits, ids in order of first use."""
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
        if has_singles and singles[i]:
            group[i] = next_id
            next_id += 1
            continue
        x, y, z = bits[i, 0], bits[i, 1], bits[i, 2]
        slot = _hash3(x, y, z) & mask
        while True:
            j = table[slot]
            if j < 0:
                table[slot] = i
                group[i] = next_id
                next_id += 1
                break
            if bits[j, 0] == x and bits[j, 1] == y and bits[j, 2] == z:
                group[i] = group[j]
                break
            slot = (slot + np.uint64(1)) & mask
    return group


@nb.njit(**_JIT)
def edge_table(lo, hi, n_vertices):
    """= topology._edge_table on the numpy path: half-edges in stable (lo, hi) order, and
    per unique edge its first sorted position, multiplicity, first half-edge and (lo, hi).

    A counting sort by `lo` (stable) that carries `hi` along, then each bucket — about six
    half-edges on a mesh — sorted by `hi` by insertion (a stable merge sort for a vertex with
    many edges); runs of equal `hi` in a bucket are the edges.
    """
    n = lo.size
    start = np.zeros(n_vertices + 1, dtype=np.int64)
    for i in range(n):
        start[lo[i] + 1] += 1
    for v in range(n_vertices):
        start[v + 1] += start[v]
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    key = np.empty(n, dtype=np.int64)
    for i in range(n):
        v = lo[i]
        order[fill[v]] = i
        key[fill[v]] = hi[i]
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
    return order, starts, edge_count, half_edge_edge, edges, first_half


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
def rotation_fans(n, h1, h2):
    """= topology._rotation_fans + _dense_labels: fan ids of corners, by walking each cycle
    or path of the rotation successor once (cycles labelled by their smallest corner, paths
    by their end corner, then numbered densely in the order of those labels)."""
    partner = np.full(n, -1, dtype=np.int64)
    for i in range(h1.size):
        partner[h1[i]] = h2[i]
        partner[h2[i]] = h1[i]
    succ = np.empty(n, dtype=np.int64)
    for c in range(n):
        p = partner[c]
        if p < 0:
            succ[c] = c
        elif p % 3 == 2:
            succ[c] = p - 2
        else:
            succ[c] = p + 1
    label = np.full(n, -1, dtype=np.int64)
    stack = np.empty(n, dtype=np.int64)
    for c in range(n):
        if label[c] >= 0:
            continue
        top = 0
        v = c
        found = -1
        while True:
            if label[v] >= 0:
                found = label[v]
                break
            if label[v] == -2:  # back on this walk: a cycle; its label is its smallest corner
                found = v
                for k in range(top):
                    found = min(found, stack[k])
                break
            stack[top] = v
            top += 1
            if succ[v] == v:  # the end of an open fan
                found = v
                break
            label[v] = -2
            v = succ[v]
        for k in range(top):
            label[stack[k]] = found
    present = np.zeros(n + 1, dtype=np.int64)
    for c in range(n):
        present[label[c]] = 1
    count = 0
    for c in range(n + 1):
        if present[c]:
            present[c] = count
            count += 1
    for c in range(n):
        label[c] = present[label[c]]
    return label, count


@nb.njit(**_JIT)
def face_measures(points, faces, centre):
    """= geometry.measure's face arrays, the same operations in the same order per face:
    (twice_area, edge lengths, corner angles, normal e0 × −e2, volume terms, all finite).
    Bit-identical but for the angles: numpy's vectorised atan2 and libm's differ by ≤ 1 ulp."""
    n = faces.shape[0]
    twice_area = np.empty(n)
    lengths = np.empty((n, 3))
    angles = np.empty((n, 3))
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
        angles[f, 0] = np.arctan2(area2, d0)
        angles[f, 1] = np.arctan2(area2, d1)
        angles[f, 2] = np.arctan2(area2, d2)
        normal[f, 0], normal[f, 1], normal[f, 2] = nx, ny, nz
        volume[f] = vol
        ok = np.isfinite(area2) and np.isfinite(vol)
        if not (ok and np.isfinite(l0) and np.isfinite(l1) and np.isfinite(l2)):
            finite = False
    return twice_area, lengths, angles, normal, volume, finite
