"""A deliberately simple pure-Python reference for the topology stats (tests only).

Dicts, sets and a union-find, one element at a time: slow and obvious, so that the vectorised
core can be compared with it for exact equality.
"""

from __future__ import annotations

import itertools
from collections import defaultdict


class UnionFind:
    def __init__(self) -> None:
        self.parent: dict = {}

    def find(self, x):
        self.parent.setdefault(x, x)
        root = x
        while self.parent[root] != root:
            root = self.parent[root]
        while self.parent[x] != root:
            self.parent[x], x = root, self.parent[x]
        return root

    def union(self, a, b) -> None:
        self.parent[self.find(a)] = self.find(b)


def reference_stats(faces: list[tuple[int, int, int]], n_file_vertices: int) -> dict:
    """Stats for triangles over vertex ids (no weld), by the definitions in the core issue."""
    used_any = {v for f in faces for v in f}
    good = [f for f in faces if len(set(f)) == 3]
    degenerate = len(faces) - len(good)
    seen, duplicates = set(), 0
    for f in good:
        key = frozenset(f)
        if key in seen:
            duplicates += 1
        seen.add(key)
    edge_faces: dict = defaultdict(list)  # undirected edge -> [(face, directed (a, b))]
    for i, (a, b, c) in enumerate(good):
        for u, v in ((a, b), (b, c), (c, a)):
            edge_faces[frozenset((u, v))].append((i, (u, v)))
    boundary = [e for e, fs in edge_faces.items() if len(fs) == 1]
    non_manifold = [e for e, fs in edge_faces.items() if len(fs) > 2]
    faces_uf = UnionFind()
    for i in range(len(good)):
        faces_uf.find(i)
    for fs in edge_faces.values():
        for (i, _), (j, _) in itertools.pairwise(fs):
            faces_uf.union(i, j)
    comp_roots = sorted({faces_uf.find(i) for i in range(len(good))})
    comp_of = {r: k for k, r in enumerate(comp_roots)}
    inconsistent = 0
    orient_uf = UnionFind()  # nodes (face, parity)
    for fs in edge_faces.values():
        if len(fs) != 2:
            continue
        (i, d1), (j, d2) = fs
        same = d1 == d2
        inconsistent += same
        orient_uf.union((i, 0), (j, 1 if same else 0))
        orient_uf.union((i, 1), (j, 0 if same else 1))
    nonorientable_comps = {
        comp_of[faces_uf.find(i)]
        for i in range(len(good))
        if orient_uf.find((i, 0)) == orient_uf.find((i, 1))
    }
    # corner fans: corners (face, vertex) joined across manifold edges
    corner_uf = UnionFind()
    for i, f in enumerate(good):
        for v in f:
            corner_uf.find((i, v))
    for e, fs in edge_faces.items():
        if len(fs) == 2:
            (i, _), (j, _) = fs
            for v in e:
                corner_uf.union((i, v), (j, v))
    fans = defaultdict(set)
    for i, f in enumerate(good):
        for v in f:
            fans[v].add(corner_uf.find((i, v)))
    on_nm = {v for e in non_manifold for v in e}
    pinch = [v for v, s in fans.items() if len(s) > 1 and v not in on_nm]
    # boundary loops: boundary edges joined at their end fans
    loop_uf = UnionFind()
    for e in boundary:
        ((i, (u, v)),) = edge_faces[e]
        loop_uf.union(corner_uf.find((i, u)), corner_uf.find((i, v)))
    loops = {loop_uf.find(corner_uf.find((edge_faces[e][0][0], next(iter(e))))) for e in boundary}
    used = {v for f in good for v in f}
    chi = len(used) - len(edge_faces) + len(good)
    # per component genus
    comp_v, comp_e, comp_f, comp_b, comp_pinch = (defaultdict(int) for _ in range(5))
    comp_nm = defaultdict(int)
    for i in range(len(good)):
        comp_f[comp_of[faces_uf.find(i)]] += 1
    for c_v in {(comp_of[faces_uf.find(i)], v) for i, f in enumerate(good) for v in f}:
        comp_v[c_v[0]] += 1
    for fs in edge_faces.values():
        c = comp_of[faces_uf.find(fs[0][0])]
        comp_e[c] += 1
        comp_nm[c] += len(fs) > 2
    for loop in loops:
        # the component of a loop: of any boundary edge in it
        for e in boundary:
            ((i, (u, _)),) = edge_faces[e]
            if loop_uf.find(corner_uf.find((i, u))) == loop:
                comp_b[comp_of[faces_uf.find(i)]] += 1
                break
    comp_fans = defaultdict(set)
    for i, f in enumerate(good):
        c = comp_of[faces_uf.find(i)]
        for v in f:
            comp_fans[(c, v)].add(corner_uf.find((i, v)))
    for (c, _), s in comp_fans.items():
        if len(s) > 1:
            comp_pinch[c] = 1
    genus = 0
    for c in range(len(comp_roots)):
        if c in nonorientable_comps or comp_nm[c] or comp_pinch[c]:
            genus = None
            break
        twice = 2 - (comp_v[c] - comp_e[c] + comp_f[c]) - comp_b[c]
        if twice % 2 or twice < 0:
            genus = None
            break
        genus += twice // 2
    if not comp_roots:
        genus = None
    degree = defaultdict(int)
    for e in edge_faces:
        for v in e:
            degree[v] += 1
    return {
        "vertices": len(used_any),
        "unreferenced_vertices": n_file_vertices - len(used_any),
        "faces": len(faces),
        "edges": len(edge_faces),
        "boundary_edges": len(boundary),
        "non_manifold_edges": len(non_manifold),
        "boundary_loops": len(loops),
        "euler_characteristic": chi,
        "components": len(comp_roots),
        "genus": genus,
        "closed": bool(good) and all(len(fs) == 2 for fs in edge_faces.values()),
        "orientable": not nonorientable_comps,
        "winding_consistent": inconsistent == 0,
        "non_manifold_vertices": len(pinch),
        "duplicate_faces": duplicates,
        "degenerate_faces": degenerate,
        "degree_min": min(degree.values()) if degree else None,
        "degree_max": max(degree.values()) if degree else None,
    }
