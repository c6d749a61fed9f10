"""Self-intersections: face pairs whose closed triangles meet other than along what they share.

The convention is the one of CGAL's self-intersection test (the one behind Thingi10K's
published counts). For an unordered pair of faces:

- sharing no vertex index: counted if the closed triangles meet at all (touching counts);
- sharing one vertex index v: counted if they meet anywhere but v;
- sharing an edge (two indices): counted iff coplanar with the third vertices strictly on the
  same side of the shared edge (the faces fold onto each other);
- the same three indices: counted.

"Sharing" is by vertex index (positions are welded upstream). Every decision uses exact
predicates (`meshcheck.core.predicates`), so no count depends on rounding.

Broad phase: a hierarchy of uniform grids over the faces' bounding boxes. A face lives on the
level whose cells are about as big as its box (it covers at most ~8 cells there); a pair is
looked for on the coarser level of its two faces, in the one cell holding the low corner of the
intersection of their boxes, so it is seen once without any global de-duplication. Candidate
pairs are generated and tested in bounded chunks (numpy) or never stored at all (C), so
memory stays bounded however the faces overlap — a giant face or all faces in one cell are
slow (the pairs are real candidates) but never blow up memory.

Narrow phase: two closed non-degenerate triangles meet iff an edge of one meets the other;
the tests below are specialised per number of shared indices (see `_narrow`).
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from meshcheck.core import predicates as pr
from meshcheck.core.kernels import worker_threads

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: candidate pairs generated and tested at once on the numpy path (bounds its memory)
CHUNK_PAIRS = 1 << 20
#: faces whose cell entries are generated at once
CHUNK_FACES = 1 << 18
#: base cell size: this quantile of the faces' largest box extents
CELL_QUANTILE = 0.9
#: the finest cells are at least this fraction of the mesh's extent (keeps cell ids in int64)
MIN_CELL_FRACTION = 2.0**-40
#: coordinates up to 2^this in magnitude (and not below 2^-this) are used as they are, not
#: scaled to [1/2, 1) (see `_scaled`)
SCALE_FREE_EXPONENT = 64
#: the level of the faces that take no part (above any: boxes span at most 2^40 cells)
NO_LEVEL = 63

_H1 = np.uint64(0x9E3779B97F4A7C15)
_H2 = np.uint64(0xC2B2AE3D27D4EB4F)
_H3 = np.uint64(0x165667B19E3779F9)
_KEY_MASK = np.uint64((1 << 62) - 1)


def self_intersecting_pairs(
    vertices: NDArray[Any],
    faces: NDArray[Any],
    group: NDArray[Any] | None = None,
    use_kernels: bool | None = None,
) -> IntArray:
    """(P, 2) int64 array of unordered pairs (i < j), sorted lexicographically, unique.

    `vertices` (V, 3) finite floats, `faces` (F, 3) vertex indices (welded). With `group`
    (F,) each triangle belongs to a polygon: triangles of one group are never paired and the
    pairs are of group ids; without it group = face id. Faces with a repeated index and faces
    whose three points are exactly collinear take no part: zero-area faces are reported by
    another check and bound no area. `use_kernels` picks the C path (None: wherever it was
    built, unless MESHCHECK_KERNELS=numpy); both paths give the same answer.
    """
    V = np.ascontiguousarray(np.asarray(vertices, dtype=np.float64).reshape(-1, 3))
    F = np.ascontiguousarray(np.asarray(faces, dtype=np.int64).reshape(-1, 3))
    n_faces = len(F)
    kernels = _kernels() if _want_kernels(n_faces, use_kernels) else None
    if group is None:
        # the C kernels read no group as the face ids themselves (8 bytes a face fewer)
        g = np.arange(0 if kernels is not None else n_faces, dtype=np.int64)
    else:
        g = np.ascontiguousarray(np.asarray(group, dtype=np.int64).reshape(-1))
        if len(g) != n_faces:
            raise ValueError(f"group has {len(g)} entries for {n_faces} faces")
    if n_faces and (F.min() < 0 or F.max() >= len(V)):
        raise ValueError("face index out of range")
    empty = np.zeros((0, 2), dtype=np.int64)
    mesh = _prepare(V, F, g) if kernels is None else _prepare_compiled(V, F, g, kernels)
    if mesh is None:
        return empty
    found: list[IntArray] = []
    numpy_levels: list[int] = []
    kernel_levels: list[int] = []
    for level in np.flatnonzero(np.bincount(mesh.level)[:NO_LEVEL]):
        if kernels is not None and _grid(mesh, int(level))[2]:
            kernel_levels.append(int(level))
        else:
            numpy_levels.append(int(level))
    if kernel_levels:
        assert kernels is not None
        found.extend(_slab_pairs(kernels, mesh, kernel_levels))
    found.extend(_numpy_levels(mesh, numpy_levels))
    pairs = np.concatenate(found) if found else empty
    if mesh.grp_ is None:
        return _group_pairs(pairs[:, 0], pairs[:, 1])
    return _group_pairs(mesh.grp_[pairs[:, 0]], mesh.grp_[pairs[:, 1]])


def _numpy_levels(mesh: _Mesh, levels: list[int]) -> Iterator[IntArray]:
    """The pairs found on these grid levels by the numpy broad and narrow phases; the
    candidates of several levels are decided together (up to `CHUNK_PAIRS` at a time), which
    matters for small meshes, where the narrow phase's cost is its number of numpy calls."""
    fas: list[IntArray] = []
    fbs: list[IntArray] = []
    held = 0

    def decide() -> IntArray:
        fa, fb = np.concatenate(fas), np.concatenate(fbs)
        fas.clear()
        fbs.clear()
        hit = _narrow(mesh, fa, fb)
        return np.stack([fa[hit], fb[hit]], axis=1)

    for level in levels:
        ent = _level_entries(mesh, level)
        for rows, partners in _candidate_chunks(ent):
            fa = ent.face[rows]
            fb = ent.face[partners]
            keep = _broad_filter(mesh, ent, fa, fb, ent.key[rows])
            fas.append(fa[keep])
            fbs.append(fb[keep])
            held += len(keep)
            if held >= CHUNK_PAIRS:
                yield decide()
                held = 0
    if fas:
        yield decide()


def self_intersection_summary(pairs: NDArray[Any], n_groups: int) -> tuple[int, IntArray]:
    """(number of pairs, sorted unique ids appearing in any pair) for a report."""
    p = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    ids = np.unique(p)
    if len(ids) and (ids[0] < 0 or ids[-1] >= n_groups):
        raise ValueError("pair id out of range")
    return len(p), ids


# --------------------------------------------------------------------------- preparation


@dataclass
class _Mesh:
    """The faces that take part (renumbered 0..K-1) and what the tests need of them.

    The C path keeps the faces in place (those without area at level NO_LEVEL) and no
    per-face corners or plane terms (152 bytes a face): its kernels compute them from `vt`
    per candidate pair, and `pos` / `planes` are computed on first use (`_subset` gives the
    exact fallback the few faces it needs)."""

    idx: IntArray  # (K, 3) vertex indices
    box: NDArray[Any]  # (K, 6) lo xyz, hi xyz (C path: float32, rounded outwards)
    boxT: NDArray[Any]  # (6, K) the same, one row per coordinate (for whole-array gathers)
    axis: NDArray[np.int8]  # (K,) axis dropped by the face's exact 2D projection
    orient: NDArray[np.int8]  # (K,) exact sign of the face's orientation in that projection
    grp_: IntArray | None  # (K,) group id (None: the face ids themselves)
    level: NDArray[Any]  # (K,) grid level (NO_LEVEL: takes no part; C path: int8)
    origin: FloatArray  # (3,) low corner of all boxes
    upper: FloatArray  # (3,) high corner of all boxes
    cell: float  # cell size of level 0
    vt: FloatArray  # (V, 3) the vertices the tests use (power-of-two scaled, exact)
    pos_: FloatArray | None = None  # (K, 3, 3) vt[idx], when kept
    planes_: FloatArray | None = None  # (K, 10) predicates.plane_terms of pos, when kept
    planesT_: FloatArray | None = None  # (10, K) planes_.T made contiguous, when kept

    @property
    def grp(self) -> IntArray:
        """(K,) group id."""
        if self.grp_ is None:
            self.grp_ = np.arange(len(self.idx), dtype=np.int64)
        return self.grp_

    @property
    def pos(self) -> FloatArray:
        """(K, 3, 3) vertex positions."""
        if self.pos_ is None:
            self.pos_ = np.ascontiguousarray(self.vt[self.idx])
        return self.pos_

    @property
    def posflat(self) -> FloatArray:
        """(3K, 3) pos, row 3f + i = corner i of face f."""
        return self.pos.reshape(-1, 3)

    @property
    def planes(self) -> FloatArray:
        """(K, 10) predicates.plane_terms (the C kernels compute the same doubles)."""
        if self.planes_ is None:
            P = self.pos
            self.planes_ = np.ascontiguousarray(pr.plane_terms(P[:, 0], P[:, 1], P[:, 2]).packed)
        return self.planes_

    @property
    def planesT(self) -> FloatArray:
        """(10, K) the plane terms, one row per term."""
        return self.planes.T if self.planesT_ is None else self.planesT_


def _subset(mesh: _Mesh, faces: IntArray) -> _Mesh:
    """The mesh of these faces only (renumbered 0..len-1), for the exact narrow phase."""
    box = np.ascontiguousarray(mesh.box[faces])
    return _Mesh(
        idx=np.ascontiguousarray(mesh.idx[faces]),
        box=box,
        boxT=box.T,
        axis=mesh.axis[faces],
        orient=mesh.orient[faces],
        grp_=faces if mesh.grp_ is None else mesh.grp_[faces],
        level=mesh.level[faces],
        origin=mesh.origin,
        upper=mesh.upper,
        cell=mesh.cell,
        vt=mesh.vt,
        pos_=None if mesh.pos_ is None else mesh.pos_[faces],
        planes_=None if mesh.planes_ is None else mesh.planes_[faces],
    )


def _narrow_pairs(mesh: _Mesh, pairs: IntArray) -> IntArray:
    """The rows of (n, 2) face pairs that count, by the exact numpy narrow phase (on the
    faces involved only when the mesh keeps no corners)."""
    fa, fb = pairs[:, 0], pairs[:, 1]
    if mesh.pos_ is not None and mesh.planes_ is not None:
        return pairs[_narrow(mesh, fa, fb)]
    faces, inv = np.unique(pairs.reshape(-1), return_inverse=True)
    inv = inv.reshape(-1, 2)
    return pairs[_narrow(_subset(mesh, faces), inv[:, 0], inv[:, 1])]


def _scaled(V: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(V for the tests, V for the boxes), both V times 2^-e with max |V| in [2^(e-1), 2^e).

    Orientation signs are invariant under an exact power-of-two scaling, which keeps
    ordinary meshes of any unit well inside the filters' range guard; where the scaling
    would round (coordinates spanning ~600 orders of magnitude) the tests keep V as is. The
    boxes only need a monotone image of V (overlapping boxes stay overlapping), so they are
    always scaled: the grid arithmetic then never overflows. Coordinates of magnitude
    2^-SCALE_FREE_EXPONENT to 2^SCALE_FREE_EXPONENT are used as they are (no copy).

    A vertex no face uses may be NaN or ±inf (the runner passes every welded vertex): the
    scale comes from the finite coordinates only, or a NaN maximum would leave coordinates
    of 1e39 unscaled and overflow the float32 boxes to inf (NaN grid sizes, issue 23)."""
    if V.size == 0:
        return V, V
    m = float(np.abs(V).max())
    if not np.isfinite(m):  # rare: only faces that use finite vertices reach this test
        finite = np.abs(V[np.isfinite(V)])
        m = float(finite.max()) if finite.size else 0.0
    if m == 0.0:
        return V, V
    e = int(np.frexp(m)[1])
    if -SCALE_FREE_EXPONENT <= e <= SCALE_FREE_EXPONENT:
        # as good as scaled: the same exact signs and cell numbers (the grid arithmetic is
        # exact up to the power of two), far inside the filters' range guards: no copy
        return V, V
    with np.errstate(all="ignore"):
        S = np.ldexp(V, -e)
        exact = np.array_equal(np.ldexp(S, e), V, equal_nan=True)
    return (S if exact else V), S


def _proj_cols(axis: NDArray[Any]) -> IntArray:
    """Coordinates kept when dropping `axis`: (axis + 1, axis + 2) mod 3, which makes the
    projected orient2d equal to component `axis` of the normal (b - a) x (c - a)."""
    return (np.asarray(axis, dtype=np.int64)[:, None] + np.array([1, 2])) % 3


def _face_axes(P: FloatArray, planes: FloatArray) -> tuple[NDArray[np.int8], NDArray[np.int8]]:
    """Per face: the axis to drop and the exact sign of the normal along it (0 = degenerate).

    The projected orient2d dropping axis k is computed by exactly the floating-point
    operations that gave n~_k in `plane_terms` (same differences, same products), with
    permanent perm_k, and the plane guard is stricter than orient2d's: so the orient2d filter
    verdict is read off the plane terms for free. The axis is the best conditioned one the
    filter decides; faces it cannot decide (collinear or nearly so) go to exact arithmetic."""
    n = planes[:, 3:6]
    perm = planes[:, 6:9]
    decided = (planes[:, 9:10] != 0.0) & ((np.abs(n) > pr.O2_ERR * perm) | (perm == 0.0))
    score = np.where(decided & (n != 0.0), np.abs(n), -1.0)
    axis = np.argmax(score, axis=1)
    rows = np.arange(len(P))
    best = n[rows, axis]
    orient = ((best > 0.0).view(np.int8) - (best < 0.0).view(np.int8)).astype(np.int8)
    orient[score[rows, axis] < 0.0] = 0
    axis = axis.astype(np.int8)
    _exact_axes(P, axis, orient)
    return axis, orient


def _exact_axes(P: FloatArray, axis: NDArray[np.int8], orient: NDArray[np.int8]) -> None:
    """Decide exactly the faces whose `orient` is still 0 (in place; stays 0 if degenerate)."""
    todo = np.flatnonzero(orient == 0)
    if len(todo):
        ex = np.zeros((len(todo), 3), dtype=np.int8)
        Q = P[todo]
        for ax in range(3):
            c = [(ax + 1) % 3, (ax + 2) % 3]
            ex[:, ax] = pr.orient2d(Q[:, 0][:, c], Q[:, 1][:, c], Q[:, 2][:, c])
        first = np.argmax(ex != 0, axis=1)
        axis[todo] = first
        orient[todo] = ex[np.arange(len(todo)), first]  # 0 where all three are 0


def _min3(P: FloatArray) -> FloatArray:
    return np.minimum(np.minimum(P[:, 0], P[:, 1]), P[:, 2])


def _max3(P: FloatArray) -> FloatArray:
    return np.maximum(np.maximum(P[:, 0], P[:, 1]), P[:, 2])


def _cell_size(ext: FloatArray, span: float) -> float:
    """Cell size of level 0 from the faces' largest box extents and the boxes' span."""
    k = int(CELL_QUANTILE * (len(ext) - 1))  # the lower quantile: np.quantile costs ~0.1 ms
    cell = float(np.partition(ext, k)[k])
    cell = max(cell, span * MIN_CELL_FRACTION)
    if not cell > 0.0:  # every box collapsed to a point by the (monotone) box scaling
        cell = 1.0
    return cell


def _prepare(V: FloatArray, F: IntArray, g: IntArray) -> _Mesh | None:
    V, Vbox = _scaled(V)
    distinct = (F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 0] != F[:, 2])
    if not distinct.all():
        F, g = F[distinct], g[distinct]
    P = V[F]
    Pbox = P if Vbox is V else Vbox[F]
    planes = pr.plane_terms(P[:, 0], P[:, 1], P[:, 2]).packed
    axis, orient = _face_axes(P, planes)
    box = np.empty((len(F), 6), dtype=np.float64)
    box[:, 0:3] = _min3(Pbox)
    box[:, 3:6] = _max3(Pbox)
    ok = orient != 0
    if ok.sum() < 2:
        return None
    if not ok.all():
        F, g, P, planes, axis, orient, box = (x[ok] for x in (F, g, P, planes, axis, orient, box))
    lo, hi = box[:, 0:3], box[:, 3:6]
    ext = _max3(hi - lo)
    origin = lo.min(axis=0)
    upper = hi.max(axis=0)
    cell = _cell_size(ext, float((upper - origin).max()))
    with np.errstate(divide="ignore"):
        level = np.maximum(np.ceil(np.log2(ext / cell)), 0.0).astype(np.int64)
    return _Mesh(
        idx=np.ascontiguousarray(F),
        box=np.ascontiguousarray(box),
        boxT=np.ascontiguousarray(box.T),
        axis=np.ascontiguousarray(axis),
        orient=np.ascontiguousarray(orient),
        grp_=np.ascontiguousarray(g),
        level=level,
        origin=origin,
        upper=upper,
        cell=cell,
        vt=V,
        pos_=np.ascontiguousarray(P),
        planes_=np.ascontiguousarray(planes),
        planesT_=np.ascontiguousarray(planes.T),
    )


def _prepare_compiled(V: FloatArray, F: IntArray, g: IntArray, kernels: Any) -> _Mesh | None:
    """= `_prepare` through the C kernels: the faces as given, in place (big meshes' faces
    come in spatial order from the runner), with float32 boxes rounded outwards (they only pick
    candidates; 24 bytes a face fewer) and the filter's signs (see `_Mesh`).

    Big meshes are split over a few threads. The exact axes of the faces the filter cannot
    decide are computed as in `_prepare`."""
    Vt, Vb = _scaled(V)
    n = len(F)
    box = np.empty((n, 6), dtype=np.float32)
    ext = np.empty(n, dtype=np.float64)
    axis = np.empty(n, dtype=np.int8)
    orient = np.empty(n, dtype=np.int8)
    _in_ranges(n, lambda a, b: kernels.face_filter(Vt, Vb, F, a, b, box, ext, axis, orient))
    todo = np.flatnonzero(axis == 3)
    if len(todo):
        ax = np.zeros(len(todo), dtype=np.int8)
        ori = np.zeros(len(todo), dtype=np.int8)
        _exact_axes(Vt[F[todo]], ax, ori)
        axis[todo], orient[todo] = ax, ori
    n_ok, origin, upper = kernels.box_stats(box, orient)
    if n_ok < 2:
        return None
    cell = _cell_size(ext if n_ok == n else ext[orient != 0], float((upper - origin).max()))
    # the faces without area take no level
    level = np.empty(n, dtype=np.int8)
    kernels.face_levels(ext, orient, cell, NO_LEVEL, level)
    return _Mesh(
        idx=F,
        box=box,
        boxT=box.T,  # a view: only the numpy broad phase reads it
        axis=axis,
        orient=orient,
        grp_=g if len(g) else None,
        level=level,
        origin=origin,
        upper=upper,
        cell=cell,
        vt=Vt,
    )


# --------------------------------------------------------------------------- broad phase


@dataclass
class _Entries:
    """(cell, face) entries of one grid level, sorted by cell, natives first in each cell."""

    key: IntArray
    face: IntArray
    native: BoolArray
    starts: IntArray  # bucket (cell) start offsets, plus len(key) at the end
    inv: float  # 1 / cell size of this level
    dims: tuple[int, int, int]
    linear: bool  # keys are exact cell numbers (else hashed: buckets may merge cells)
    origin: FloatArray


def _cell_coords(x: FloatArray, origin: FloatArray, inv: float) -> IntArray:
    """Cell coordinates: monotone in x, so a box's cells are those between its corners'."""
    return np.floor((x - origin) * inv).astype(np.int64)


def _keys(c: IntArray, dims: tuple[int, int, int], linear: bool) -> IntArray:
    ix, iy, iz = c[..., 0], c[..., 1], c[..., 2]
    if linear:
        return ix + dims[0] * (iy + dims[1] * iz)
    h = (ix.astype(np.uint64) * _H1) ^ (iy.astype(np.uint64) * _H2) ^ (iz.astype(np.uint64) * _H3)
    h ^= h >> np.uint64(29)
    h *= _H2
    h ^= h >> np.uint64(32)
    return (h & _KEY_MASK).astype(np.int64)


def _face_entries(
    box: FloatArray,
    sel: IntArray,
    origin: FloatArray,
    inv: float,
    dims: tuple[int, int, int],
    linear: bool,
) -> tuple[IntArray, IntArray]:
    """(keys, faces) of every cell that the boxes of faces `sel` cover."""
    c0 = _cell_coords(box[sel, 0:3], origin, inv)
    c1 = _cell_coords(box[sel, 3:6], origin, inv)
    span = c1 - c0 + 1
    cnt = span.prod(axis=1)
    face = np.repeat(sel, cnt)
    first = np.repeat(np.cumsum(cnt) - cnt, cnt)
    local = np.arange(len(face), dtype=np.int64) - first
    sx = np.repeat(span[:, 0], cnt)
    sy = np.repeat(span[:, 1], cnt)
    c = np.repeat(c0, cnt, axis=0)
    c[:, 0] += local % sx
    c[:, 1] += (local // sx) % sy
    c[:, 2] += local // (sx * sy)
    return _keys(c, dims, linear), face


def _grid_of(
    origin: FloatArray, upper: FloatArray, cell: float
) -> tuple[float, tuple[int, int, int], bool]:
    """(1 / cell size, cells per axis, whether cell numbers fit in int64) of one grid."""
    inv = 1.0 / cell
    top = _cell_coords(upper[None, :], origin, inv)[0] + 1
    dims = (int(top[0]), int(top[1]), int(top[2]))
    return inv, dims, dims[0] * dims[1] * dims[2] < (1 << 62)


def _grid(mesh: _Mesh, level: int) -> tuple[float, tuple[int, int, int], bool]:
    return _grid_of(mesh.origin, mesh.upper, mesh.cell * 2.0**level)


def _level_entries(mesh: _Mesh, level: int) -> _Entries:
    """Entries of the faces native to `level`, plus those of finer faces in the same cells."""
    inv, dims, linear = _grid(mesh, level)
    native_faces = np.flatnonzero(mesh.level == level)
    finer_faces = np.flatnonzero(mesh.level < level)
    keys: list[IntArray] = []
    faces: list[IntArray] = []

    def entries(sel: IntArray) -> tuple[IntArray, IntArray]:
        return _face_entries(mesh.box, sel, mesh.origin, inv, dims, linear)

    for s in range(0, len(native_faces), CHUNK_FACES):
        k, f = entries(native_faces[s : s + CHUNK_FACES])
        keys.append(k)
        faces.append(f)
    n_native = sum(len(k) for k in keys)
    if len(finer_faces):
        occupied = np.unique(np.concatenate(keys))
        for s in range(0, len(finer_faces), CHUNK_FACES):
            k, f = entries(finer_faces[s : s + CHUNK_FACES])
            pos = np.minimum(np.searchsorted(occupied, k), len(occupied) - 1)
            hit = occupied[pos] == k
            keys.append(k[hit])
            faces.append(f[hit])
    key = np.concatenate(keys)
    face = np.concatenate(faces)
    finer = np.ones(len(key), dtype=np.int64)
    finer[:n_native] = 0
    if linear:
        order = np.argsort(key * 2 + finer)
    else:
        # merged cells: a face may cover two cells of one bucket; keep one entry per bucket
        order = np.lexsort((face, finer, key))
        k2, f2 = key[order], face[order]
        dup = np.zeros(len(order), dtype=bool)
        dup[1:] = (k2[1:] == k2[:-1]) & (f2[1:] == f2[:-1])
        order = order[~dup]
    key, face, finer = key[order], face[order], finer[order]
    starts = np.flatnonzero(np.diff(key)) + 1
    starts = np.concatenate([[0], starts, [len(key)]]).astype(np.int64)
    return _Entries(key, face, finer == 0, starts, inv, dims, linear, mesh.origin)


def _candidate_chunks(ent: _Entries) -> Iterator[tuple[IntArray, IntArray]]:
    """(row, partner) entry positions of the same bucket, row native and partner after it,
    at most `CHUNK_PAIRS` at a time."""
    sizes = np.diff(ent.starts)
    end = np.repeat(ent.starts[1:], sizes)
    counts = np.where(ent.native, end - np.arange(len(end)) - 1, 0)
    cum = np.cumsum(counts)
    total = int(cum[-1]) if len(cum) else 0
    for t0 in range(0, total, CHUNK_PAIRS):
        t1 = min(total, t0 + CHUNK_PAIRS)
        r0 = int(np.searchsorted(cum, t0, side="right"))
        r1 = int(np.searchsorted(cum, t1 - 1, side="right"))
        rows = np.arange(r0, r1 + 1)
        start = cum[rows] - counts[rows]
        lo = np.maximum(start, t0)
        n = np.minimum(cum[rows], t1) - lo
        rr = np.repeat(rows, n)
        off = np.arange(t1 - t0) - np.repeat(np.cumsum(n) - n, n) + np.repeat(lo - start, n)
        yield rr, rr + 1 + off


def _broad_filter(
    mesh: _Mesh, ent: _Entries, fa: IntArray, fb: IntArray, bucket: IntArray
) -> IntArray:
    """Positions of the pairs with closed boxes overlapping, different groups, and whose
    bucket holds the low corner of the boxes' intersection (so each is tested exactly once)."""
    A = mesh.boxT[:, fa]  # not np.take(axis=1): that copies a non-contiguous boxT whole
    B = mesh.boxT[:, fb]
    keep = (A[0] <= B[3]) & (B[0] <= A[3])
    keep &= (A[1] <= B[4]) & (B[1] <= A[4])
    keep &= (A[2] <= B[5]) & (B[2] <= A[5])
    sel = np.flatnonzero(keep)
    A, B = A[:, sel], B[:, sel]
    corner = np.maximum(A[0:3], B[0:3]).T
    ok = mesh.grp[fa[sel]] != mesh.grp[fb[sel]]
    ok &= _keys(_cell_coords(corner, ent.origin, ent.inv), ent.dims, ent.linear) == bucket[sel]
    return sel[ok]


# --------------------------------------------------------------------------- narrow phase
#
# Signs are int8 arrays; the filter-only helpers (`_plane_f`, `_o2_f`) return UNDECIDED (2)
# where the filter cannot decide. Each class first looks for a *certificate* that the pair
# does not count using decided filter signs only — one face strictly on one side of the
# other's plane, or the two faces disjoint in a 2D projection (a common point would project
# to a common point) — and only the rest is decided with exact signs. The certificates matter:
# the two triangles of a planar quad are coplanar up to rounding, so their neighbours see
# many near-zero orientations that need no exact value.

UNDECIDED = 2


def _rows(mesh: _Mesh, f: IntArray) -> FloatArray:
    """Plane terms of faces f as an (n, 10) array with contiguous columns."""
    return mesh.planesT[:, f].T  # not np.take(axis=1): it would copy a planes.T view whole


def _plane_f(mesh: _Mesh, f: NDArray[Any], p: FloatArray) -> NDArray[np.int8]:
    """Filtered orient3d(face f, p): -1, 0, 1 or UNDECIDED (f: face ids or their `_rows`)."""
    rows = _rows(mesh, f) if f.ndim == 1 else f
    sign, decided = pr.plane_filter(rows, p)
    sign[~decided] = UNDECIDED
    return sign


def _plane_exact(
    mesh: _Mesh, f: IntArray, p: FloatArray, s: NDArray[np.int8] | None = None
) -> NDArray[np.int8]:
    """Exact orient3d(face f, p), reusing the decided entries of filtered signs `s`."""
    s = _plane_f(mesh, f, p) if s is None else s.copy()
    todo = np.flatnonzero(s == UNDECIDED)
    if len(todo):
        pr.FALLBACK_COUNT["orient3d"] += len(todo)
        q = mesh.pos[f[todo]]
        s[todo] = pr.orient3d_exact(q[:, 0], q[:, 1], q[:, 2], p[todo])
    return s


def _project(x: FloatArray, cols: IntArray) -> FloatArray:
    return np.take_along_axis(x, cols, axis=1)


def _o2(a: FloatArray, b: FloatArray, c: FloatArray, cols: IntArray) -> NDArray[np.int8]:
    """Exact orient2d of 3D points projected on coordinates `cols` (n, 2)."""
    return pr.orient2d(_project(a, cols), _project(b, cols), _project(c, cols))


def _o2_f(a: FloatArray, b: FloatArray, c: FloatArray, cols: IntArray) -> NDArray[np.int8]:
    """Filtered orient2d of projected points: -1, 0, 1 or UNDECIDED."""
    sign, decided = pr.orient2d_filter(_project(a, cols), _project(b, cols), _project(c, cols))
    sign[~decided] = UNDECIDED
    return sign


def _weak_same(x: NDArray[np.int8], y: NDArray[np.int8], z: NDArray[np.int8]) -> BoolArray:
    return ((x >= 0) & (y >= 0) & (z >= 0)) | ((x <= 0) & (y <= 0) & (z <= 0))


def _strict_same(*s: NDArray[np.int8]) -> BoolArray:
    """All equal to 1 or all equal to -1 (UNDECIDED entries never qualify)."""
    pos = s[0] == 1
    neg = s[0] == -1
    for x in s[1:]:
        pos &= x == 1
        neg &= x == -1
    return pos | neg


def _outside(o: NDArray[np.int8], s: NDArray[np.int8]) -> BoolArray:
    """Decided and strictly outside an edge of a face of orientation o."""
    return (s != UNDECIDED) & (o * s < 0)


def _seg_tri_2d(
    p: FloatArray,
    q: FloatArray,
    t: list[FloatArray],
    o: NDArray[np.int8],
    cols: IntArray,
    o2: Any = None,
) -> BoolArray:
    """Closed segment pq meets closed triangle t in the projection `cols` (o = the
    triangle's orientation there). With filtered signs (o2=_o2_f) True means "maybe".

    Separating axes of a segment and a triangle are the triangle's edge normals and the
    segment's normal: disjoint iff both endpoints are strictly outside one edge, or the
    three corners are strictly on one side of the segment's line. (With o = 0, a triangle
    degenerate in the projection, edges never separate: the answer stays a sound "maybe".)"""
    o2 = _o2 if o2 is None else o2
    sep = np.zeros(len(p), dtype=bool)
    for i in range(3):
        u, w = t[i], t[(i + 1) % 3]
        sep |= _outside(o, o2(u, w, p, cols)) & _outside(o, o2(u, w, q, cols))
    sep |= _strict_same(o2(p, q, t[0], cols), o2(p, q, t[1], cols), o2(p, q, t[2], cols))
    return ~sep


def _tri_tri_2d(
    A: list[FloatArray],
    oa: NDArray[np.int8],
    B: list[FloatArray],
    ob: NDArray[np.int8],
    cols: IntArray,
    o2: Any = None,
) -> BoolArray:
    """Closed triangles meet in the projection: no edge of either has the other strictly
    outside (separating axes of two triangles are their edge normals)."""
    o2 = _o2 if o2 is None else o2
    sep = np.zeros(len(oa), dtype=bool)
    for S, o, T in ((A, oa, B), (B, ob, A)):
        for i in range(3):
            u, w = S[i], S[(i + 1) % 3]
            out = np.ones(len(oa), dtype=bool)
            for x in T:
                out &= _outside(o, o2(u, w, x, cols))
            sep |= out
    return ~sep


def _narrow(mesh: _Mesh, fa: IntArray, fb: IntArray) -> BoolArray:
    """Which candidate pairs (boxes overlap, groups differ) count as intersecting."""
    n = len(fa)
    hit = np.zeros(n, dtype=bool)
    if n == 0:
        return hit
    ia = np.take(mesh.idx, fa, axis=0)
    ib = np.take(mesh.idx, fb, axis=0)
    # in_b[i]: vertex i of a is a vertex of b; in_a[j]: vertex j of b is one of a
    in_b = [
        (ia[:, i] == ib[:, 0]) | (ia[:, i] == ib[:, 1]) | (ia[:, i] == ib[:, 2]) for i in range(3)
    ]
    in_a = [
        (ib[:, j] == ia[:, 0]) | (ib[:, j] == ia[:, 1]) | (ib[:, j] == ia[:, 2]) for j in range(3)
    ]
    shared = in_b[0].view(np.int8) + in_b[1].view(np.int8) + in_b[2].view(np.int8)
    hit[shared == 3] = True
    for k, fn in ((2, _narrow_edge), (1, _narrow_vertex), (0, _narrow_apart)):
        sel = np.flatnonzero(shared == k)
        if len(sel):
            # position in a (in b) of the vertex the other face lacks (edge) / has (vertex)
            want = k == 1
            ja = np.where(in_b[0][sel] == want, 0, np.where(in_b[1][sel] == want, 1, 2))
            jb = np.where(in_a[0][sel] == want, 0, np.where(in_a[1][sel] == want, 1, 2))
            hit[sel] = fn(mesh, fa[sel], fb[sel], ja, jb)
    return hit


def _corner(mesh: _Mesh, f: IntArray, j: IntArray | int) -> FloatArray:
    """Corner j (mod 3) of faces f, (n, 3)."""
    return np.take(mesh.posflat, 3 * f + np.remainder(j, 3), axis=0)


def _narrow_edge(mesh: _Mesh, fa: IntArray, fb: IntArray, na: IntArray, nb: IntArray) -> BoolArray:
    """Shared edge uw, a's third vertex a3 (position na), b's b3: counted iff coplanar and a3,
    b3 strictly on one side of uw. (Not coplanar: the planes meet along uw only; coplanar
    on opposite sides: the faces meet along uw only.)

    Certificate: in a's projection, b3 not on a3's side of uw (decided) — then either the
    faces are not coplanar or they are and lie on opposite sides."""
    u = _corner(mesh, fa, na + 1)
    w = _corner(mesh, fa, na + 2)  # (u, w, a3) is a rotation of a: orientation orient[fa]
    b3 = _corner(mesh, fb, nb)
    cols = _proj_cols(mesh.axis[fa])
    side = _o2_f(u, w, b3, cols)
    hit = np.zeros(len(fa), dtype=bool)
    todo = np.flatnonzero((side == UNDECIDED) | (side == mesh.orient[fa]))
    if len(todo):
        f = fa[todo]
        cop = np.flatnonzero(_plane_exact(mesh, f, b3[todo]) == 0)
        if len(cop):
            t = todo[cop]
            hit[t] = _o2(u[t], w[t], b3[t], cols[t]) == mesh.orient[fa[t]]
    return hit


def _narrow_vertex(
    mesh: _Mesh, fa: IntArray, fb: IntArray, ja: IntArray, jb: IntArray
) -> BoolArray:
    """Shared vertex v, faces (v, a1, a2) and (v, b1, b2): counted iff a1a2 meets face b or
    b1b2 meets face a. (The two faces' intersection is convex and contains v; a point of it
    other than v lies on a ray from v, and the nearer of the two faces' exit points along
    that ray — on a1a2 or on b1b2 — lies in the other face.)"""
    n = len(fa)
    v = _corner(mesh, fa, ja)
    a1, a2 = _corner(mesh, fa, ja + 1), _corner(mesh, fa, ja + 2)
    b1, b2 = _corner(mesh, fb, jb + 1), _corner(mesh, fb, jb + 2)
    hit = np.zeros(n, dtype=bool)
    # a1, a2 strictly on one side of plane b: face a meets plane b at v only (and vice versa)
    rows_a, rows_b = _rows(mesh, fa), _rows(mesh, fb)
    sa1, sa2 = _plane_f(mesh, rows_b, a1), _plane_f(mesh, rows_b, a2)
    sb1, sb2 = _plane_f(mesh, rows_a, b1), _plane_f(mesh, rows_a, b2)
    rest = np.flatnonzero(~(_strict_same(sa1, sa2) | _strict_same(sb1, sb2)))
    if len(rest) == 0:
        return hit
    unsure = (sa1[rest] == UNDECIDED) | (sa2[rest] == UNDECIDED)
    unsure |= (sb1[rest] == UNDECIDED) | (sb2[rest] == UNDECIDED)
    u = rest[unsure]
    if len(u):
        # certificate: disjoint but for v in face a's projection
        cols = _proj_cols(mesh.axis[fa[u]])
        ob = _o2_f(v[u], b1[u], b2[u], cols)
        ob[ob == UNDECIDED] = 0
        maybe = _seg_tri_2d(a1[u], a2[u], [v[u], b1[u], b2[u]], ob, cols, _o2_f)
        maybe |= _seg_tri_2d(b1[u], b2[u], [v[u], a1[u], a2[u]], mesh.orient[fa[u]], cols, _o2_f)
        rest = np.concatenate([rest[~unsure], u[maybe]])
        rest.sort()
    if len(rest) == 0:
        return hit
    f, g = fa[rest], fb[rest]
    sa1 = _plane_exact(mesh, g, a1[rest], sa1[rest])
    sa2 = _plane_exact(mesh, g, a2[rest], sa2[rest])
    sb1 = _plane_exact(mesh, f, b1[rest], sb1[rest])
    sb2 = _plane_exact(mesh, f, b2[rest], sb2[rest])
    keep = ~(_strict_same(sa1, sa2) | _strict_same(sb1, sb2))
    rest, sa1, sa2 = rest[keep], sa1[keep], sa2[keep]
    cop = rest[(sa1 == 0) & (sa2 == 0)]
    cross = rest[(sa1 != 0) | (sa2 != 0)]
    if len(cross):
        # both opposite edges cross the other plane at one point: is it inside the face?
        V, A1, A2, B1, B2 = v[cross], a1[cross], a2[cross], b1[cross], b2[cross]
        w2 = pr.orient3d(A1, A2, B1, B2)
        h = _weak_same(pr.orient3d(A1, A2, V, B1), w2, pr.orient3d(A1, A2, B2, V))
        t = np.flatnonzero(~h)
        if len(t):
            h[t] = _weak_same(
                pr.orient3d(B1[t], B2[t], V[t], A1[t]),
                w2[t],
                pr.orient3d(B1[t], B2[t], A2[t], V[t]),
            )
        hit[cross] = h
    if len(cop):
        f = fa[cop]
        cols = _proj_cols(mesh.axis[f])
        V, A1, A2, B1, B2 = v[cop], a1[cop], a2[cop], b1[cop], b2[cop]
        ob = _o2(V, B1, B2, cols)  # orientation of face b in face a's projection
        h = _seg_tri_2d(A1, A2, [V, B1, B2], ob, cols)
        t = np.flatnonzero(~h)
        if len(t):
            h[t] = _seg_tri_2d(B1[t], B2[t], [V[t], A1[t], A2[t]], mesh.orient[f[t]], cols[t])
        hit[cop] = h
    return hit


def _narrow_apart(mesh: _Mesh, fa: IntArray, fb: IntArray, ja: IntArray, jb: IntArray) -> BoolArray:
    """No shared vertex: counted iff the closed triangles meet.

    Not coplanar: the faces meet iff an edge of one that crosses the other's plane at a single
    point crosses it inside the other face (an edge lying in the other plane needs no test: its
    endpoints are met by the adjacent edges). Coplanar: 2D separating axes."""
    n = len(fa)
    hit = np.zeros(n, dtype=bool)
    A = [_corner(mesh, fa, i) for i in range(3)]
    B = [_corner(mesh, fb, i) for i in range(3)]
    rows = _rows(mesh, fa)
    s2 = [_plane_f(mesh, rows, B[j]) for j in range(3)]  # b's corners vs plane a
    rest = np.flatnonzero(~_strict_same(*s2))
    if len(rest) == 0:
        return hit
    s2 = [s[rest] for s in s2]
    rows = _rows(mesh, fb[rest])
    s1 = [_plane_f(mesh, rows, A[i][rest]) for i in range(3)]  # a's corners vs plane b
    keep = ~_strict_same(*s1)
    rest, s1, s2 = rest[keep], [s[keep] for s in s1], [s[keep] for s in s2]
    unsure = np.zeros(len(rest), dtype=bool)
    for s in (*s1, *s2):
        unsure |= s == UNDECIDED
    if unsure.any():
        # certificate: disjoint in face a's projection
        u = rest[unsure]
        cols = _proj_cols(mesh.axis[fa[u]])
        a = [x[u] for x in A]
        b = [x[u] for x in B]
        ob = _o2_f(b[0], b[1], b[2], cols)
        ob[ob == UNDECIDED] = 0
        drop = unsure.copy()
        drop[unsure] = ~_tri_tri_2d(a, mesh.orient[fa[u]], b, ob, cols, _o2_f)
        rest, s1, s2 = rest[~drop], [s[~drop] for s in s1], [s[~drop] for s in s2]
    if len(rest) == 0:
        return hit
    s2 = [_plane_exact(mesh, fa[rest], B[j][rest], s2[j]) for j in range(3)]
    s1 = [_plane_exact(mesh, fb[rest], A[i][rest], s1[i]) for i in range(3)]
    keep = ~(_strict_same(*s1) | _strict_same(*s2))
    rest, s1, s2 = rest[keep], [s[keep] for s in s1], [s[keep] for s in s2]
    cop_mask = (s2[0] == 0) & (s2[1] == 0) & (s2[2] == 0)
    cross = rest[~cop_mask]
    if len(cross):
        c1 = [s[~cop_mask] for s in s1]
        c2 = [s[~cop_mask] for s in s2]
        a = [x[cross] for x in A]
        b = [x[cross] for x in B]
        # W[i][j] = orient3d(edge i of b, edge j of a)  (= orient3d(edge j of a, edge i of b))
        W = [
            [pr.orient3d(b[i], b[(i + 1) % 3], a[j], a[(j + 1) % 3]) for j in range(3)]
            for i in range(3)
        ]
        h = np.zeros(len(cross), dtype=bool)
        for i in range(3):
            p, q = c2[i], c2[(i + 1) % 3]
            transversal = (p * q <= 0) & ((p != 0) | (q != 0))
            h |= transversal & _weak_same(W[i][0], W[i][1], W[i][2])
            p, q = c1[i], c1[(i + 1) % 3]
            transversal = (p * q <= 0) & ((p != 0) | (q != 0))
            h |= transversal & _weak_same(W[0][i], W[1][i], W[2][i])
        hit[cross] = h
    cop = rest[cop_mask]
    if len(cop):
        f = fa[cop]
        cols = _proj_cols(mesh.axis[f])
        a = [x[cop] for x in A]
        b = [x[cop] for x in B]
        ob = _o2(b[0], b[1], b[2], cols)
        hit[cop] = _tri_tri_2d(a, mesh.orient[f], b, ob, cols)
    return hit


# --------------------------------------------------------------------------- output


def _group_pairs(ga: IntArray, gb: IntArray) -> IntArray:
    lo = np.minimum(ga, gb)
    hi = np.maximum(ga, gb)
    if len(lo) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    if lo.min() >= 0 and hi.max() < (1 << 31):
        key = np.unique(lo * (1 << 31) + hi)
        return np.stack([key >> 31, key & ((1 << 31) - 1)], axis=1).astype(np.int64)
    return np.unique(np.stack([lo, hi], axis=1), axis=0).astype(np.int64)


# --------------------------------------------------------------------------- compiled path


def _want_kernels(n_faces: int, use_kernels: bool | None) -> bool:
    """The compiled path: the C kernels for any mesh (they import in a millisecond and are
    ~10× faster than the numpy path even on 1k triangles) where they were built;
    MESHCHECK_KERNELS=numpy forces the reference path, as for the other kernels."""
    if use_kernels is not None:
        return use_kernels
    if os.environ.get("MESHCHECK_KERNELS", "auto") == "numpy":
        return False
    return _c_kernels() is not None


def kernels_cached() -> bool:
    """Whether the compiled kernels load at once (the C build is there)."""
    return _c_kernels() is not None


def preload() -> bool:
    """Load (and warm) the kernels now, e.g. in a batch supervisor before it forks workers,
    so every worker inherits them loaded."""
    if os.environ.get("MESHCHECK_KERNELS") == "numpy" or _kernels() is None:
        return False
    tetrahedron = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=np.float64)
    faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], dtype=np.int64)
    self_intersecting_pairs(tetrahedron, faces, use_kernels=True)
    return True


def _kernels() -> Any:
    """The compiled kernels (C), or None where the extension was not built."""
    return _c_kernels()


_c_module: Any = None
_c_tried = False


def _c_kernels() -> Any:
    """The C kernels (meshcheck/core/ckernels/crossings.c), or None when the extension was
    not built; a build whose filter constants are not predicates.py's is an error
    (KernelBuildError), never a silent fallback to the numpy path."""
    global _c_module, _c_tried
    if _c_tried:
        return _c_module
    _c_tried = True
    import importlib

    try:
        c = importlib.import_module("meshcheck.core._ckernels")
    except ImportError:  # no compiler at install time: the numpy path
        return None
    constants = (pr.O3_ERR, pr.O2_ERR, pr.O3_LO, pr.O3_HI, pr.O2_LO, pr.O2_HI)
    if tuple(c.SI_CONSTANTS) != constants:
        from meshcheck.core.kernels import KernelBuildError

        raise KernelBuildError(
            f"meshcheck's C kernels ({c.__file__}) were built with other error-filter "
            "constants than meshcheck/core/predicates.py's; reinstall meshcheck-cli"
        )
    _c_module = _c_adapter(c)
    return _c_module


def _c_adapter(c: ModuleType) -> Any:
    from types import SimpleNamespace

    def entries(raw: tuple[Any, ...]) -> tuple[Any, ...]:
        starts, face, corner, native = raw[:4]
        return (
            np.frombuffer(starts, dtype=np.int64),
            np.frombuffer(face, dtype=np.int64),
            np.frombuffer(corner, dtype=np.uint8),
            np.frombuffer(native, dtype=np.bool_),
        )

    def box_stats(
        box: NDArray[Any], orient: NDArray[np.int8]
    ) -> tuple[int, FloatArray, FloatArray]:
        n, lo, hi = c.si_box_stats(box, orient)
        return n, np.array(lo, dtype=np.float64), np.array(hi, dtype=np.float64)

    def sort_pairs(keys: IntArray, vals: IntArray) -> tuple[IntArray, IntArray]:
        k, v = c.si_sort_pairs(np.ascontiguousarray(keys, np.int64), np.ascontiguousarray(vals))
        return np.frombuffer(k, dtype=np.int64), np.frombuffer(v, dtype=np.int64)

    def slab_faces(
        box: Any, level: Any, lv: int, origin: Any, inv: float, dims: Any, cuts: Any
    ) -> tuple[IntArray, IntArray]:
        raw = c.si_slab_faces(box, level, int(lv), origin, float(inv), dims, cuts)
        return np.frombuffer(raw[0], dtype=np.int64), np.frombuffer(raw[1], dtype=np.int32)

    def face_levels(ext: FloatArray, orient: Any, cell: float, none: int, out: Any) -> None:
        c.si_face_levels(ext, orient, float(cell), int(none), out)

    def level_entries(
        box: Any, level: Any, lv: int, origin: Any, inv: float, dims: Any, *slab: int
    ) -> Any:
        return entries(c.si_level_entries(box, level, int(lv), origin, float(inv), dims, *slab))

    def level_entries_dense(
        box: Any,
        level: Any,
        lv: int,
        origin: Any,
        inv: float,
        dims: Any,
        cnt: Any,
        mark: Any,
        *slab: int,
    ) -> Any:
        raw = c.si_level_entries_dense(
            box, level, int(lv), origin, float(inv), dims, cnt, mark, *slab
        )
        return (*entries(raw), raw[4])

    def level_pairs(*args: Any) -> tuple[IntArray, IntArray]:
        hits, undecided = c.si_level_pairs(*args)
        return (
            np.frombuffer(hits, dtype=np.int64).reshape(-1, 2),
            np.frombuffer(undecided, dtype=np.int64).reshape(-1, 2),
        )

    return SimpleNamespace(
        compact=True,  # faces in place, no corners kept: level_pairs reads Vt
        face_filter=c.si_face_filter,
        box_stats=box_stats,
        sort_pairs=sort_pairs,
        face_levels=face_levels,
        slab_faces=slab_faces,
        level_entries=level_entries,
        level_entries_dense=level_entries_dense,
        level_pairs=level_pairs,
    )


#: grid entries of a level from which its pairs are searched on several threads
THREADED_ENTRIES = 200_000
#: a level's entries are bucketed by a counting sort over all its cells up to this many
#: cells per face (4 + 1 bytes per cell), else by a radix sort of the entries
DENSE_CELLS_PER_FACE = 32
#: faces from which the preparation runs on several threads
THREADED_FACES = 100_000


#: threads allowed (a module name of its own, so that a test can set it)
_workers = worker_threads


def _in_ranges(n: int, fn: Any) -> None:
    """fn(a, b) over a split of range(n): on a few threads for big n (the kernels release the
    GIL and write disjoint rows), else at once."""
    workers = _workers() if n >= THREADED_FACES else 1
    if workers == 1:
        fn(0, n)
        return
    cuts = [n * k // workers for k in range(workers + 1)]

    def threaded() -> None:
        with ThreadPoolExecutor(workers) as pool:
            list(pool.map(lambda k: fn(cuts[k], cuts[k + 1]), range(workers)))

    _threads_or_serial(threaded, lambda: fn(0, n))  # fn writes disjoint rows: a rerun is safe


def _threads_or_serial(threaded: Any, serial: Any) -> Any:
    """threaded(), or serial() where no thread can start (an address-space limit such as
    --max-memory reserves each thread's stack up front): the same answer, one core. Both
    only compute, so a partial threaded run is simply redone."""
    try:
        return threaded()
    except RuntimeError as error:
        if "thread" not in str(error):
            raise
    return serial()


def _undecided_pairs(mesh: _Mesh, undecided: IntArray) -> list[IntArray]:
    """The pairs the filters left undecided that count, decided exactly (numpy)."""
    return [
        _narrow_pairs(mesh, undecided[s : s + CHUNK_PAIRS])
        for s in range(0, len(undecided), CHUNK_PAIRS)
    ]


#: native faces per slab of cells (the C path's grid is bucketed one z-slab at a time)
SLAB_FACES = 1 << 18
#: cells per slab bucketed by a counting sort (4 + 1 bytes a cell), else by a radix sort
SLAB_CELLS = 1 << 20
#: levels with this many native faces are cut into at least this many slabs per thread
SLABS_PER_WORKER = 4


def _slab_cuts(mesh: _Mesh, level: int, n_native: int, workers: int) -> IntArray:
    """z cuts of the slabs of one level: slab s holds the cells cuts[s] <= iz < cuts[s + 1]."""
    _, dims, _ = _grid(mesh, level)
    n_slabs = max(-(-n_native // SLAB_FACES), -(-dims[0] * dims[1] * dims[2] // SLAB_CELLS))
    if workers > 1 and n_native >= THREADED_ENTRIES // 4:
        n_slabs = max(n_slabs, SLABS_PER_WORKER * workers)
    n_slabs = max(1, min(n_slabs, dims[2]))
    return np.array([dims[2] * k // n_slabs for k in range(n_slabs + 1)], dtype=np.int64)


def _slab_pairs(kernels: Any, mesh: _Mesh, levels: list[int]) -> list[IntArray]:
    """Pairs of these levels through the C kernels, one z-slab of cells at a time (a pair is
    looked for in one cell, so in one slab): only a few slabs' buckets are held at once,
    however big the mesh. Each slab reads the faces that reach it (`slab_faces`, one level
    at a time); a level's slabs run on a few threads, the biggest first."""
    workers = _workers() if len(mesh.box) >= THREADED_FACES else 1
    counts = np.bincount(mesh.level)
    grp = _EMPTY if mesh.grp_ is None else mesh.grp_
    tail = (mesh.box, grp, mesh.idx, mesh.vt, mesh.axis, mesh.orient)

    def run(lv: int, z0: int, z1: int, sel: Any) -> tuple[IntArray, IntArray]:
        inv, dims, _ = _grid(mesh, lv)
        grid = (mesh.box, mesh.level, lv, mesh.origin, inv, np.array(dims, dtype=np.int64))
        extra = (z0, z1) if sel is None else (z0, z1, sel)
        n_cells = dims[0] * dims[1] * (z1 - z0)
        ok = False
        if n_cells <= SLAB_CELLS:
            cnt = np.zeros(n_cells, dtype=np.int32)
            mark = np.zeros(n_cells, dtype=np.uint8)
            raw = kernels.level_entries_dense(*grid, cnt, mark, *extra)
            del cnt, mark
            starts, face, corner, native, ok = raw
        if not ok:
            starts, face, corner, native = kernels.level_entries(*grid, *extra)
        n_buckets = len(starts) - 1
        if n_buckets <= 0:
            return _EMPTY, _EMPTY
        return kernels.level_pairs(starts, face, corner, native, *tail, 0, n_buckets)

    def level_tasks(lv: int) -> list[tuple[Any, ...]]:
        cuts = _slab_cuts(mesh, lv, int(counts[lv]), workers)
        if len(cuts) == 2 or len(mesh.box) >= 1 << 31:  # (slab lists: int32 face ids)
            return [(lv, int(a), int(b), None) for a, b in itertools.pairwise(cuts.tolist())]
        inv, dims, _ = _grid(mesh, lv)
        grid = (mesh.box, mesh.level, lv, mesh.origin, inv, np.array(dims, dtype=np.int64))
        starts, faces = kernels.slab_faces(*grid, cuts)
        tasks = [
            (lv, int(cuts[k]), int(cuts[k + 1]), faces[starts[k] : starts[k + 1]])
            for k in range(len(cuts) - 1)
            if starts[k + 1] > starts[k]
        ]
        return sorted(tasks, key=lambda t: -len(t[3]))

    def serial() -> list[tuple[IntArray, IntArray]]:
        return [run(*t) for lv in levels for t in level_tasks(lv)]

    def threaded() -> list[tuple[IntArray, IntArray]]:
        out: list[tuple[IntArray, IntArray]] = []
        with ThreadPoolExecutor(workers) as pool:
            for lv in levels:
                out.extend(pool.map(lambda t: run(*t), level_tasks(lv)))
        return out

    results = _threads_or_serial(threaded, serial) if workers > 1 else serial()
    out: list[IntArray] = []
    for hits, undecided in results:
        out.append(hits)
        out.extend(_undecided_pairs(mesh, undecided))
    return out


_EMPTY = np.zeros((0, 2), dtype=np.int64)
