"""The one place that sorts edges: everything combinatorial about a triangle mesh, computed once.

One sort of the 3F half-edge keys gives the unique edges and their multiplicities (1 boundary,
2 manifold, 3+ non-manifold) and, from the two half-edges of every manifold edge, the winding
consistency. Two graph passes finish the job: the orientation double cover (2F nodes) yields
the orientation classes, the faces to flip and — joined across non-manifold edges — the
edge-connected components; the corner graph (3F nodes) yields the vertex fans, hence pinch
vertices and boundary loops. Checks only read the result; nothing here decides what is a problem.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from meshcheck.core import kernels
from meshcheck.core.weld import renumber_by_first_use


@dataclass(frozen=True)
class Topology:
    """Arrays over faces F, edges E, vertices V (welded ids), components C and loops L."""

    n_vertices: int  # welded vertex id space (referenced or not)
    faces: np.ndarray  # (F,3) welded vertex ids of the analysed (non-degenerate) faces
    edges: np.ndarray  # (E,2) unique undirected edges, lo < hi
    edge_count: np.ndarray  # (E,) how many faces use each edge
    half_edge_edge: np.ndarray  # (3F,) edge id of half-edge 3f+k (from corner k to k+1)
    inconsistent_edges: np.ndarray  # ids of manifold edges traversed twice the same way
    face_component: np.ndarray  # (F,) edge-connected component id, 0..C-1 by first face
    n_components: int
    face_flip: np.ndarray  # (F,) bool: flip these to make each orientable patch consistent
    face_in_nonorientable: np.ndarray  # (F,) bool
    vertex_degree: np.ndarray  # (V,) number of distinct edges at each vertex
    vertex_fans: np.ndarray  # (V,) number of corner fans (0 for unused vertices)
    vertex_on_nonmanifold_edge: np.ndarray  # (V,) bool
    boundary_loop_of_edge: np.ndarray  # (E,) loop id for boundary edges, -1 otherwise
    loop_sizes: np.ndarray  # (L,) boundary edges per loop
    loop_component: np.ndarray  # (L,) component of each loop
    loop_closed: np.ndarray  # (L,) bool: a cycle (a hole), not a path ending at a non-manifold edge
    comp_faces: np.ndarray  # (C,)
    comp_edges: np.ndarray  # (C,)
    comp_vertices: np.ndarray  # (C,)
    comp_boundary_edges: np.ndarray  # (C,)
    comp_nonmanifold_edges: np.ndarray  # (C,)
    comp_loops: np.ndarray  # (C,)
    comp_orientable: np.ndarray  # (C,) bool
    comp_pinched: np.ndarray  # (C,) bool: some vertex has more than one fan within it
    twin_candidates: np.ndarray  # face ids that could repeat another's vertex set (see build)

    @property
    def n_faces(self) -> int:
        return int(self.faces.shape[0])

    @property
    def n_edges(self) -> int:
        return int(self.edges.shape[0])

    @property
    def pinch_vertices(self) -> np.ndarray:
        """(V,) bool: vertices whose faces form more than one fan, not on a non-manifold edge."""
        return (self.vertex_fans > 1) & ~self.vertex_on_nonmanifold_edge

    @property
    def comp_chi(self) -> np.ndarray:
        return self.comp_vertices - self.comp_edges + self.comp_faces

    @property
    def comp_closed(self) -> np.ndarray:
        return (self.comp_boundary_edges == 0) & (self.comp_nonmanifold_edges == 0)

    @property
    def comp_manifold(self) -> np.ndarray:
        return (self.comp_nonmanifold_edges == 0) & ~self.comp_pinched


def _components(n: int, a: np.ndarray, b: np.ndarray) -> tuple[int, np.ndarray]:
    """Connected components of the undirected graph with edges (a[i], b[i]) over n nodes.

    Hook-and-shortcut in whole arrays (after Shiloach–Vishkin): every root joined by an edge
    to a smaller root is hooked under the smallest such root, then every pointer jumps to its
    root; edges inside one tree drop out. A few rounds for mesh graphs, no graph library (and
    no scipy import, which would cost more than the work on small meshes).
    """
    if kernels.wanted(max(n, len(a))):
        return kernels.components(n, a, b)
    parent = np.arange(n, dtype=np.int64)
    a = np.asarray(a, dtype=np.int64)
    b = np.asarray(b, dtype=np.int64)
    while a.size:
        ra, rb = parent[a], parent[b]
        apart = ra != rb
        if not apart.any():
            break
        a, b, ra, rb = a[apart], b[apart], ra[apart], rb[apart]
        np.minimum.at(parent, np.maximum(ra, rb), np.minimum(ra, rb))
        while True:  # pointer jumping until every node points at its root
            grand = parent[parent]
            if np.array_equal(grand, parent):
                break
            parent = grand
    labels, count = _dense_labels(parent, n)
    return count, labels


def components(n: int, a: np.ndarray, b: np.ndarray) -> tuple[int, np.ndarray]:
    """(count, label) of the connected components of the undirected graph with edges
    (a[i], b[i]) over n nodes, labels numbered in the order of each component's smallest
    node — the one graph search every part of meshcheck uses (C kernel, numpy otherwise)."""
    return _components(n, np.asarray(a, dtype=np.int64), np.asarray(b, dtype=np.int64))


def degenerate_mask(faces: np.ndarray) -> np.ndarray:
    """Triangles that use a vertex twice (they have no edges of their own to sort)."""
    return (
        (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 0] == faces[:, 2])
    )


def repeated_faces(
    faces: np.ndarray, candidates: np.ndarray | None = None, file_rank: np.ndarray | None = None
) -> np.ndarray:
    """Ids of triangles on the same vertex set as an earlier one (any winding), ascending.

    `candidates` (a Topology's `twin_candidates`) limits the search to faces that can have
    a twin; "earlier" follows `file_rank` (each face's position in the file) when given.
    """
    from meshcheck.core.weld import row_groups

    if candidates is not None:
        if file_rank is not None:
            candidates = candidates[np.argsort(file_rank[candidates], kind="stable")]
        return np.sort(candidates[repeated_faces(faces[candidates])])
    if faces.shape[0] < 2:
        return np.zeros(0, dtype=np.int64)
    a, b, c = faces[:, 0], faces[:, 1], faces[:, 2]
    lo = np.minimum(np.minimum(a, b), c)
    hi = np.maximum(np.maximum(a, b), c)
    group = row_groups(np.stack([lo, a + b + c - lo - hi, hi], axis=1))
    # groups are numbered by first use, so a repeat's group id was already seen before it
    seen = np.maximum.accumulate(group)
    repeat = np.zeros(group.size, dtype=bool)
    repeat[1:] = group[1:] <= seen[:-1]
    return np.flatnonzero(repeat)


def _dense_labels(labels: np.ndarray, bound: int) -> tuple[np.ndarray, int]:
    """Renumber labels in 0..bound-1 to 0..k-1 keeping their order (no sort needed)."""
    present = np.zeros(bound + 1, dtype=bool)
    present[labels] = True
    rank = np.cumsum(present) - 1
    return rank[labels], int(present.sum())


def _vertices_per_component(
    corner_vertex: np.ndarray, corner_comp: np.ndarray | None, n_vertices: int, n_comp: int
) -> np.ndarray:
    """Distinct vertices of each component; a vertex shared by components counts in each."""
    if n_comp <= 1:
        used = np.zeros(n_vertices, dtype=bool)
        used[corner_vertex] = True
        return np.array([int(used.sum())] * n_comp, dtype=np.int64)
    assert corner_comp is not None  # None only with a single component, handled above
    first_comp = np.full(n_vertices, -1, dtype=np.int64)
    first_comp[corner_vertex[::-1]] = corner_comp[::-1]
    counts = np.bincount(first_comp[first_comp >= 0], minlength=n_comp)
    other = corner_comp != first_comp[corner_vertex]  # the rare corners in a second component
    if other.any():
        extra = np.unique(corner_vertex[other] * n_comp + corner_comp[other])
        counts = counts + np.bincount(extra % n_comp, minlength=n_comp)
    return counts


def _sort_keys(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sorted non-negative int64 keys and the permutation that sorts them.

    `np.sort` of a key with the position packed into its low bits is several times faster
    than `argsort`. When key and position do not fit in 63 bits together, two such sorts make
    a least-significant-digit radix sort: by the key's low half, then stably by its high half.
    """
    n = keys.size
    if n == 0:
        return keys, np.zeros(0, dtype=np.int64)
    index_bits = max(1, (n - 1).bit_length())
    key_bits = max(1, int(keys.max()).bit_length())
    positions = np.arange(n, dtype=np.int64)
    if key_bits + index_bits <= 63:
        packed = np.sort((keys << index_bits) | positions)
        return packed >> index_bits, packed & ((1 << index_bits) - 1)
    digit = (key_bits + 1) // 2
    if digit + index_bits > 63:  # beyond any mesh we can hold in memory; keep it correct
        order = np.argsort(keys, kind="stable")
        return keys[order], order
    mask = (1 << index_bits) - 1
    low = np.sort(((keys & ((1 << digit) - 1)) << index_bits) | positions)
    order = low & mask
    high = np.sort(((np.take(keys, order) >> digit) << index_bits) | positions)
    order = np.take(order, high & mask)
    return np.take(keys, order), order


class EdgeTable(NamedTuple):
    """The one edge sort. Half-edge 3f+k runs from corner k to corner k+1 of face f."""

    order: np.ndarray  # (3F,) half-edges in stable (lo, hi) order
    starts: np.ndarray  # (E,) first sorted position of each unique edge
    edge_count: np.ndarray  # (E,) multiplicity
    half_edge_edge: np.ndarray  # (3F,) edge of each half-edge
    edges: np.ndarray  # (E,2) (lo, hi)
    first_half: np.ndarray  # (E,) first half-edge of each edge
    manifold_edges: np.ndarray  # (M,) edges used twice
    h1: np.ndarray  # (M,) their two half-edges
    h2: np.ndarray
    same_way: np.ndarray  # (M,) both run the same way: inconsistent winding
    pillow: np.ndarray  # (M,) the two faces also share their third vertex


def edge_table(faces: np.ndarray, n_vertices: int) -> EdgeTable:
    """Sort the half-edges of `faces` once (compiled kernel for big meshes, else numpy)."""
    if kernels.wanted(faces.size):
        return EdgeTable(*kernels.edge_table(faces, n_vertices))
    src = faces.reshape(-1)
    dst = faces[:, [1, 2, 0]].reshape(-1)
    lo = np.minimum(src, dst)
    hi = np.maximum(src, dst)
    del dst  # big meshes: every 3F-long temporary costs 24 bytes per triangle
    sorted_keys, order = _sort_keys(lo * max(n_vertices, 1) + hi)
    run_start = np.ones(sorted_keys.size, dtype=bool)
    run_start[1:] = sorted_keys[1:] != sorted_keys[:-1]
    del sorted_keys
    starts = np.flatnonzero(run_start)
    edge_count = np.diff(np.append(starts, order.size))
    half_edge_edge = np.empty(order.size, dtype=np.int64)
    half_edge_edge[order] = np.cumsum(run_start) - 1
    first_half = order[starts]
    edges = np.stack([lo[first_half], hi[first_half]], axis=1)
    del lo, hi
    manifold_edges = np.flatnonzero(edge_count == 2)
    h1, h2 = order[starts[manifold_edges]], order[starts[manifold_edges] + 1]
    same_way = src[h1] == src[h2]
    pillow = src[_opposite(h1)] == src[_opposite(h2)]
    return EdgeTable(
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


def _opposite(h: np.ndarray) -> np.ndarray:
    """The corner opposite half-edge h = 3f+k (corner k+2 of the same face)."""
    return h + np.where(h % 3 == 0, 2, -1)


def _later_in_runs(starts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Sorted positions of the 2nd, 3rd, … half-edge of the runs beginning at `starts`."""
    extra = counts - 1
    offsets = np.arange(int(extra.sum()), dtype=np.int64)
    offsets -= np.repeat(np.cumsum(extra) - extra, extra)
    return np.repeat(starts, extra) + 1 + offsets


def build(faces: np.ndarray, n_vertices: int) -> Topology:
    """Compute the topology of triangles `faces` (F,3) over vertex ids 0..n_vertices-1."""
    faces = np.ascontiguousarray(faces, dtype=np.int64)
    n_faces = faces.shape[0]
    src = faces.reshape(-1)
    table = edge_table(faces, n_vertices)
    order, starts, edge_count = table.order, table.starts, table.edge_count
    half_edge_edge, edges, first_half = table.half_edge_edge, table.edges, table.first_half
    h1, h2, same_way, pillow = table.h1, table.h2, table.same_way, table.pillow
    inconsistent_edges = table.manifold_edges[same_way]

    # two faces on one vertex set share all three edges: across a manifold edge they have
    # the same opposite vertex (a pillow); otherwise their edges are non-manifold
    heavy = edge_count > 2
    heavy_pos = _later_in_runs(starts[heavy], edge_count[heavy]) if heavy.any() else starts[:0]
    twin_candidates = np.unique(
        np.concatenate([h1[pillow], h2[pillow], order[starts[heavy]], order[heavy_pos]]) // 3
    )
    del pillow, table

    # orientation double cover: node f = face kept, node f+F = face flipped
    f1, f2 = h1 // 3, h2 // 3
    if same_way.any():
        other = np.where(same_way, f2 + n_faces, f2)
        other_flipped = np.where(same_way, f2, f2 + n_faces)
        _, cover = _components(
            2 * n_faces,
            np.concatenate([f1, f1 + n_faces]),
            np.concatenate([other, other_flipped]),
        )
        kept, flipped = cover[:n_faces], cover[n_faces:]
        face_in_nonorientable = kept == flipped
        patch, n_patches = _dense_labels(np.minimum(kept, flipped), 2 * n_faces)
        in_second = (kept > flipped) & ~face_in_nonorientable
        second_count = np.bincount(patch, weights=in_second, minlength=n_patches)
        patch_size = np.bincount(patch, minlength=n_patches)
        flip_second = second_count * 2 <= patch_size  # flip the minority (ties: the second)
        face_flip = np.where(flip_second[patch], in_second, ~in_second & ~face_in_nonorientable)
    else:  # consistent winding: the cover is two copies of the face graph, label one
        n_patches, patch = _components(n_faces, f1, f2)
        face_in_nonorientable = np.zeros(n_faces, dtype=bool)
        face_flip = np.zeros(n_faces, dtype=bool)
    del f1, f2

    # components: patches joined across non-manifold edges (consecutive half-edges of a run)
    if heavy.any():
        pa = patch[order[heavy_pos - 1] // 3]
        pb = patch[order[heavy_pos] // 3]
    else:
        pa = pb = np.zeros(0, dtype=np.int64)
    n_comp, patch_comp = _components(n_patches, pa, pb)
    face_component = patch_comp[patch]
    face_component = renumber_by_first_use(face_component, n_comp) if n_faces else face_component

    boundary_halves = order[starts[edge_count == 1]]
    del order, starts  # big meshes: the fans need the memory
    if _fans_in_c(src.size, n_vertices):  # they read none of the manifold pairs: free them
        h1 = h2 = np.zeros(0, dtype=np.int64)
        same_way = np.zeros(0, dtype=bool)
    fans, loops = _fans_and_loops(
        src, boundary_halves, edge_count, h1, h2, same_way, half_edge_edge, n_vertices
    )
    vertex_fans, fan_vertex, fan_of_corner = fans
    loop_of_edge, loop_sizes, loop_first_half, loop_closed = loops

    degree = np.bincount(edges.reshape(-1), minlength=n_vertices)
    on_nm = np.zeros(n_vertices, dtype=bool)
    on_nm[edges[edge_count > 2].reshape(-1)] = True

    del h1, h2, same_way  # big meshes: what follows needs the memory
    if n_comp == 1:  # the common case, without per-corner component arrays (16 B a corner)
        one = np.ones(1, dtype=np.int64)
        comp_faces = one * n_faces
        comp_edges = one * edge_count.size
        comp_boundary = one * int((edge_count == 1).sum())
        comp_nm = one * int((edge_count > 2).sum())
        comp_vertices = _vertices_per_component(src, None, n_vertices, 1)
        comp_pinched = np.array([bool((vertex_fans > 1).any())])
        loop_component = np.zeros(loop_sizes.size, dtype=np.int64)
        comp_loops = one * loop_sizes.size
        nonorientable_comp = one * int(face_in_nonorientable.sum())
    else:
        comp_of_edge = face_component[first_half // 3]
        comp_faces = np.bincount(face_component, minlength=n_comp)
        comp_edges = np.bincount(comp_of_edge, minlength=n_comp)
        comp_boundary = np.bincount(comp_of_edge[edge_count == 1], minlength=n_comp)
        comp_nm = np.bincount(comp_of_edge[edge_count > 2], minlength=n_comp)
        corner_comp = np.repeat(face_component, 3)
        comp_vertices = _vertices_per_component(src, corner_comp, n_vertices, n_comp)
        fan_comp = np.zeros(fan_vertex.size, dtype=np.int64)
        fan_comp[fan_of_corner] = corner_comp
        multi = vertex_fans[fan_vertex] > 1  # only fans at vertices with several can pinch
        fan_keys = fan_vertex[multi] * n_comp + fan_comp[multi]
        keys, fans_per_pair = np.unique(fan_keys, return_counts=True)
        pair_comp = keys % max(n_comp, 1)
        comp_pinched = np.bincount(pair_comp[fans_per_pair > 1], minlength=n_comp) > 0
        loop_component = face_component[loop_first_half // 3]
        comp_loops = np.bincount(loop_component, minlength=n_comp)
        nonorientable_comp = np.bincount(face_component[face_in_nonorientable], minlength=n_comp)

    return Topology(
        n_vertices=n_vertices,
        faces=faces,
        edges=edges,
        edge_count=edge_count,
        half_edge_edge=half_edge_edge,
        inconsistent_edges=inconsistent_edges,
        face_component=face_component,
        n_components=n_comp,
        face_flip=face_flip,
        face_in_nonorientable=face_in_nonorientable,
        vertex_degree=degree,
        vertex_fans=vertex_fans,
        vertex_on_nonmanifold_edge=on_nm,
        boundary_loop_of_edge=loop_of_edge,
        loop_sizes=loop_sizes,
        loop_component=loop_component,
        loop_closed=loop_closed,
        comp_faces=comp_faces,
        comp_edges=comp_edges,
        comp_vertices=comp_vertices,
        comp_boundary_edges=comp_boundary,
        comp_nonmanifold_edges=comp_nm,
        comp_loops=comp_loops,
        comp_orientable=nonorientable_comp == 0,
        comp_pinched=comp_pinched,
        twin_candidates=twin_candidates,
    )


def _rotation_fans(
    n: int, h1: np.ndarray, h2: np.ndarray, next_corner, largest_fan: int
) -> np.ndarray | None:
    """Fan labels by pointer doubling, for consistently wound meshes (else None).

    With consistent winding, the corner after corner c around its vertex is the corner that
    ends the partner half-edge of c: a permutation whose cycles are closed fans and whose
    paths (ending where the outgoing edge is a boundary or non-manifold) are open fans.
    Doubling the successor k times, with 2^k above the largest fan, labels a cycle by its
    smallest corner and a path by its end, with a few whole-array gathers and no graph.
    """
    corners = np.arange(n, dtype=np.int64)
    partner = np.full(n, -1, dtype=np.int64)
    partner[h1] = h2
    partner[h2] = h1
    succ = np.where(partner >= 0, next_corner(np.maximum(partner, 0)), corners)
    terminal = succ == corners
    steps = max(1, int(np.ceil(np.log2(max(2, largest_fan)))))
    if steps > 14:  # a fan of more than 16k faces: the graph library is cheaper
        return None
    label = corners.copy()
    for _ in range(steps):
        np.minimum(label, label[succ], out=label)
        succ = succ[succ]
    return np.where(terminal[succ], succ, label)


def _fans_in_c(n_corners: int, n_vertices: int) -> bool:
    """Whether `_fans_and_loops` finds the fans by the C kernel (from the faces alone)."""
    return 0 < n_corners < 2**31 and n_vertices < 2**31 and kernels.wanted(n_corners)


def _fans_and_loops(
    src: np.ndarray,
    bh: np.ndarray,
    edge_count: np.ndarray,
    h1: np.ndarray,
    h2: np.ndarray,
    same_way: np.ndarray,
    half_edge_edge: np.ndarray,
    n_vertices: int,
) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
    """Corner fans per vertex, and boundary loops traced through fans (not bare vertices).

    Corner 3f+k sits at vertex faces[f,k]; half-edge 3f+k starts at corner 3f+k and ends at
    corner next(3f+k). Across a manifold edge the corners at each end vertex are joined.
    A boundary loop links the two end fans of each boundary edge, so two holes touching at a
    pinch vertex stay two loops. `bh` holds the half-edge of each boundary edge, in edge order.
    """

    def next_corner(h: np.ndarray) -> np.ndarray:
        return h + np.where(h % 3 == 2, -2, 1)

    fan_label, n_fans, fan_vertex = None, None, None
    if _fans_in_c(src.size, n_vertices):
        fan_label, n_fans, fan_vertex = kernels.corner_fans(src.reshape(-1, 3), n_vertices)
    elif src.size and not same_way.any():
        largest = int(np.bincount(src).max())  # corners at one vertex bound any fan's length
        fan_label = _rotation_fans(src.size, h1, h2, next_corner, largest)
    if fan_label is None:
        a = np.concatenate([h1, next_corner(h1)])
        b = np.concatenate(
            [np.where(same_way, h2, next_corner(h2)), np.where(same_way, next_corner(h2), h2)]
        )
        n_fans, fan_label = _components(src.size, a, b)
    elif n_fans is None:
        fan_label, n_fans = _dense_labels(fan_label, src.size)
    if fan_vertex is None:
        fan_vertex = np.zeros(n_fans, dtype=np.int64)
        fan_vertex[fan_label] = src
    fan_of_corner = fan_label
    vertex_fans = (
        np.bincount(fan_vertex, minlength=n_vertices)
        if n_fans
        else np.zeros(n_vertices, dtype=np.int64)
    )

    start_fan = fan_label[bh]
    end_fan = fan_label[next_corner(bh)]
    n_edges = edge_count.size
    loop_of_edge = np.full(n_edges, -1, dtype=np.int64)
    if bh.size:
        used = np.unique(np.concatenate([start_fan, end_fan]))
        a_id = np.searchsorted(used, start_fan)
        b_id = np.searchsorted(used, end_fan)
        n_loops, node_loop = _components(used.size, a_id, b_id)
        raw_loop = node_loop[a_id]
        nodes = np.bincount(node_loop, minlength=n_loops)
        closes = nodes == np.bincount(raw_loop, minlength=n_loops)  # a cycle: as many ends as edges
        edge_loop = renumber_by_first_use(raw_loop, n_loops)
        loop_closed = np.zeros(n_loops, dtype=bool)
        loop_closed[edge_loop] = closes[raw_loop]
        boundary_edge_ids = half_edge_edge[bh]
        loop_of_edge[boundary_edge_ids] = edge_loop
        loop_sizes = np.bincount(edge_loop, minlength=n_loops)
        loop_first_half = np.zeros(n_loops, dtype=np.int64)
        loop_first_half[edge_loop[::-1]] = bh[::-1]
    else:
        loop_sizes = np.zeros(0, dtype=np.int64)
        loop_first_half = np.zeros(0, dtype=np.int64)
        loop_closed = np.zeros(0, dtype=bool)
    loops = (loop_of_edge, loop_sizes, loop_first_half, loop_closed)
    return (vertex_fans, fan_vertex, fan_of_corner), loops
