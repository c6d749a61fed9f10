"""Exact orientation predicates for float64 points, evaluated whole-array.

Each predicate is a floating-point filter with a proven error bound (below) followed by exact
integer arithmetic for the entries the filter leaves undecided, so no answer ever depends on
rounding. The filter decides almost every entry of a real mesh; the exact fallback runs only
on (near-)degenerate entries — points exactly or almost exactly coplanar/collinear — and on
entries whose differences are so tiny or so huge that the filter's error model (no underflow,
no overflow) could fail.

Conventions
-----------
``orient3d(a, b, c, d) = det[b - a; c - a; d - a] = ((b - a) x (c - a)) . (d - a)``: positive
when ``d`` lies on the side the normal of ``abc`` (right-hand rule) points to.
``orient2d(a, b, c) = det[b - a; c - a]``: positive when ``abc`` turns counter-clockwise.

Error bound (why the filter is sound)
-------------------------------------
Let u = 2^-53. For finite floats, ``fl(x ± y) = (x ± y)(1 + δ)`` with |δ| <= u, also when the
result is subnormal (such a sum is exact); ``fl(x * y) = xy(1 + δ)`` when the product is normal
or exactly zero. The *range guard* below makes every product normal or zero.

orient3d. With A = b - a, B = c - a, C = d - a the determinant is a signed sum of six monomials
±A_i B_j C_k. It is evaluated as ``Ax(ByCz - BzCy) + Ay(BzCx - BxCz) + Az(BxCy - ByCx)``, so
each monomial goes through at most 8 roundings: three differences (one per factor), the inner
product, the inner difference, the outer product and at most two of the final additions.
Hence the computed D~ = Σ ±M_t(1 + θ_t) with |θ_t| <= γ8 = 8u / (1 - 8u), and
|D~ - D| <= γ8 P where P = Σ |M_t| is the permanent. The permanent computed the same way
(absolute values, same order) picks up the same 8 roundings, all on non-negative terms, so
P~ >= (1 - u)^8 P >= (1 - 8u) P. Therefore

    |D~ - D| <= 8u / (1 - 8u)^2 * P~ < 16u * P~ = 2^-49 * P~,

and 2^-49 * P~ is computed exactly (a power-of-two scaling of a normal number). So
``|D~| > 2^-49 P~`` proves sign(D) = sign(D~). If P~ = 0 every computed monomial is 0; with
no underflow a computed product is 0 only if a factor is 0, and a computed difference is 0
only if the operands are equal, so every exact monomial is 0 and D = 0 exactly.

The per-face form ``orient3d(a, b, c, p) = n . (p - a)`` with n = (b - a) x (c - a) computed
once per face (see `plane_terms`) is the same polynomial with the same count: two
differences and the product and difference inside n, the difference p - a, the outer product
and at most two additions: 8 roundings, the same bound 2^-49.

orient2d. Two monomials, each through 4 roundings (two differences, the product, the final
difference): |D~ - D| <= γ4 / (1 - 4u) P~ = 4u / (1 - 4u)^2 P~ < 8u P~ = 2^-50 P~.

Range guard (underflow and overflow). For orient3d every computed difference must be 0 or
have magnitude in [2^-250, 2^250]: then a product of two differences is 0 or in
[2^-500, 2^500]; two such products are multiples of 2^-552, so their difference is 0 or in
[2^-552, 2^501]; times a difference that is in [2^-802, 2^751]: every product is normal and
nothing overflows, P~ is 0 or >= 2^-750, and 2^-49 P~ stays normal. For orient2d the range is
[2^-480, 2^480] (products in [2^-960, 2^960], 2^-50 P~ >= 2^-1010 normal). Entries outside
the guard (tiny coordinates around 1e-300, huge ones around 1e300 whose differences may
overflow) are simply left undecided and go to the exact fallback.

Exact fallback and the precision it needs
-----------------------------------------
Every float64 is m * 2^e with an integer |m| < 2^53. The fallback scales the points of one
entry by the power of two 2^-emin (emin = the smallest e among its nonzero coordinates),
which turns each coordinate into a Python integer of at most 53 + s bits, s being the spread
of exponents within the entry (s <= 2097 for float64, s ~ 24 for nearby float32 values). A
power-of-two scaling is positive and exact, so signs are unchanged. orient2d is a degree-2
polynomial of those integers (needs about 2(54 + s) + 1 bits), orient3d a degree-3 one (about
3(54 + s) + 3 bits — ~165 bits for points of similar magnitude, ~6.5 kbit in the worst case);
Python integers are unbounded, so the evaluation is exact whatever the magnitudes. The
fallback runs vectorised over numpy object arrays of Python ints, only on undecided entries.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

#: error bound factors of the filters (see the module docstring for the derivation)
O3_ERR = 2.0**-49
O2_ERR = 2.0**-50
#: range guard: a computed difference must be 0 or have magnitude in [LO, HI]
O3_LO, O3_HI = 2.0**-250, 2.0**250
O2_LO, O2_HI = 2.0**-480, 2.0**480

#: number of entries each predicate has sent to exact arithmetic (diagnostics and tests)
FALLBACK_COUNT: dict[str, int] = {"orient2d": 0, "orient3d": 0}

FloatArray = NDArray[np.float64]
SignArray = NDArray[np.int8]
BoolArray = NDArray[np.bool_]


def _in_range(x: FloatArray, lo: float, hi: float) -> BoolArray:
    ax = np.abs(x)
    return (ax == 0.0) | ((ax >= lo) & (ax <= hi))


def _rows_in_range(X: FloatArray, lo: float, hi: float) -> BoolArray:
    """Rows of an (n, k) array whose entries all pass the range guard."""
    ok = _in_range(X[:, 0], lo, hi)
    for j in range(1, X.shape[1]):
        ok &= _in_range(X[:, j], lo, hi)
    return ok


def _sign(x: FloatArray) -> SignArray:
    return (x > 0.0).view(np.int8) - (x < 0.0).view(np.int8)  # NaN (never decided) -> 0


def orient3d_filter(
    a: FloatArray, b: FloatArray, c: FloatArray, d: FloatArray
) -> tuple[SignArray, BoolArray]:
    """Filtered sign of orient3d for (n, 3) arrays: (sign, decided); sign is valid where decided."""
    with np.errstate(all="ignore"):
        A = b - a
        B = c - a
        C = d - a
        ax, ay, az = A[:, 0], A[:, 1], A[:, 2]
        bx, by, bz = B[:, 0], B[:, 1], B[:, 2]
        cx, cy, cz = C[:, 0], C[:, 1], C[:, 2]
        p1, p2 = by * cz, bz * cy
        p3, p4 = bz * cx, bx * cz
        p5, p6 = bx * cy, by * cx
        det = ax * (p1 - p2) + ay * (p3 - p4) + az * (p5 - p6)
        perm = (
            np.abs(ax) * (np.abs(p1) + np.abs(p2))
            + np.abs(ay) * (np.abs(p3) + np.abs(p4))
            + np.abs(az) * (np.abs(p5) + np.abs(p6))
        )
        ok = (
            _rows_in_range(A, O3_LO, O3_HI)
            & _rows_in_range(B, O3_LO, O3_HI)
            & _rows_in_range(C, O3_LO, O3_HI)
        )
        decided = ok & ((np.abs(det) > O3_ERR * perm) | (perm == 0.0))
    return _sign(det), decided


def orient2d_filter(a: FloatArray, b: FloatArray, c: FloatArray) -> tuple[SignArray, BoolArray]:
    """Filtered sign of orient2d for (n, 2) arrays: (sign, decided)."""
    with np.errstate(all="ignore"):
        A = b - a
        B = c - a
        p1 = A[:, 0] * B[:, 1]
        p2 = A[:, 1] * B[:, 0]
        det = p1 - p2
        perm = np.abs(p1) + np.abs(p2)
        ok = _rows_in_range(A, O2_LO, O2_HI) & _rows_in_range(B, O2_LO, O2_HI)
        decided = ok & ((np.abs(det) > O2_ERR * perm) | (perm == 0.0))
    return _sign(det), decided


def _int_rows(x: FloatArray) -> NDArray[Any]:
    """Rows of float64 values as Python ints, each row scaled by its own power of two (exact)."""
    m, e = np.frexp(x)
    mant = (m * 2.0**53).astype(np.int64)  # exact: |m| in [0.5, 1) has 53 significant bits
    exp = e.astype(np.int64)
    nonzero = mant != 0
    big = np.iinfo(np.int64).max
    emin = np.where(nonzero, exp, big).min(axis=1, keepdims=True)
    shift = np.where(nonzero, exp - np.where(emin == big, 0, emin), 0)
    return mant.astype(object) << shift.astype(object)


def _obj_sign(v: NDArray[Any]) -> SignArray:
    return (v > 0).astype(np.int8) - (v < 0).astype(np.int8)


def orient3d_exact(a: FloatArray, b: FloatArray, c: FloatArray, d: FloatArray) -> SignArray:
    """Exact sign of orient3d for (n, 3) arrays, in Python integer arithmetic."""
    n = len(a)
    if n == 0:
        return np.zeros(0, dtype=np.int8)
    X = _int_rows(np.hstack([a, b, c, d]).astype(np.float64, copy=False).reshape(n, 12))
    ax, ay, az = X[:, 3] - X[:, 0], X[:, 4] - X[:, 1], X[:, 5] - X[:, 2]
    bx, by, bz = X[:, 6] - X[:, 0], X[:, 7] - X[:, 1], X[:, 8] - X[:, 2]
    cx, cy, cz = X[:, 9] - X[:, 0], X[:, 10] - X[:, 1], X[:, 11] - X[:, 2]
    det = ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)
    return _obj_sign(det)


def orient2d_exact(a: FloatArray, b: FloatArray, c: FloatArray) -> SignArray:
    """Exact sign of orient2d for (n, 2) arrays, in Python integer arithmetic."""
    n = len(a)
    if n == 0:
        return np.zeros(0, dtype=np.int8)
    X = _int_rows(np.hstack([a, b, c]).astype(np.float64, copy=False).reshape(n, 6))
    det = (X[:, 2] - X[:, 0]) * (X[:, 5] - X[:, 1]) - (X[:, 3] - X[:, 1]) * (X[:, 4] - X[:, 0])
    return _obj_sign(det)


def _as_points(x: Any, dim: int) -> FloatArray:
    arr = np.asarray(x, dtype=np.float64)
    return np.ascontiguousarray(arr.reshape(-1, dim))


def orient3d(a: Any, b: Any, c: Any, d: Any) -> SignArray:
    """Exact sign (-1, 0, 1) of orient3d for (n, 3) arrays: filter, then exact fallback."""
    a, b, c, d = (_as_points(x, 3) for x in (a, b, c, d))
    sign, decided = orient3d_filter(a, b, c, d)
    if not decided.all():
        todo = np.flatnonzero(~decided)
        FALLBACK_COUNT["orient3d"] += len(todo)
        sign[todo] = orient3d_exact(a[todo], b[todo], c[todo], d[todo])
    return sign


def orient2d(a: Any, b: Any, c: Any) -> SignArray:
    """Exact sign (-1, 0, 1) of orient2d for (n, 2) arrays: filter, then exact fallback."""
    a, b, c = (_as_points(x, 2) for x in (a, b, c))
    sign, decided = orient2d_filter(a, b, c)
    if not decided.all():
        todo = np.flatnonzero(~decided)
        FALLBACK_COUNT["orient2d"] += len(todo)
        sign[todo] = orient2d_exact(a[todo], b[todo], c[todo])
    return sign


class PlaneTerms(NamedTuple):
    """Per-face pieces of orient3d(a, b, c, ·) packed in one (n, 10) float64 array per row:
    anchor a (3), computed normal n~ (3), its absolute-value terms (3), guard flag (1)."""

    packed: FloatArray


def plane_terms(a: FloatArray, b: FloatArray, c: FloatArray) -> PlaneTerms:
    """Precompute n~ = fl((b - a) x (c - a)) and its permanent terms for each face.

    The flag is 1.0 where both edge differences pass the orient3d range guard; faces without
    it leave every query undecided (the exact fallback then answers)."""
    with np.errstate(all="ignore"):
        B = b - a
        C = c - a
        p1, p2 = B[:, 1] * C[:, 2], B[:, 2] * C[:, 1]
        p3, p4 = B[:, 2] * C[:, 0], B[:, 0] * C[:, 2]
        p5, p6 = B[:, 0] * C[:, 1], B[:, 1] * C[:, 0]
        out = np.empty((len(a), 10), dtype=np.float64)
        out[:, 0:3] = a
        out[:, 3] = p1 - p2
        out[:, 4] = p3 - p4
        out[:, 5] = p5 - p6
        out[:, 6] = np.abs(p1) + np.abs(p2)
        out[:, 7] = np.abs(p3) + np.abs(p4)
        out[:, 8] = np.abs(p5) + np.abs(p6)
        ok = _rows_in_range(B, O3_LO, O3_HI) & _rows_in_range(C, O3_LO, O3_HI)
        out[:, 9] = ok
    return PlaneTerms(out)


def plane_filter(rows: FloatArray, p: FloatArray) -> tuple[SignArray, BoolArray]:
    """Filtered orient3d(a, b, c, p) from packed `plane_terms` rows (n, 10) and points (n, 3).

    Same polynomial and the same bound (2^-49) as `orient3d_filter`, for about a third of
    the work: the face's normal is computed once, not once per query."""
    with np.errstate(all="ignore"):
        px = p[:, 0] - rows[:, 0]
        py = p[:, 1] - rows[:, 1]
        pz = p[:, 2] - rows[:, 2]
        det = rows[:, 3] * px + rows[:, 4] * py + rows[:, 5] * pz
        perm = rows[:, 6] * np.abs(px) + rows[:, 7] * np.abs(py) + rows[:, 8] * np.abs(pz)
        ok = (
            (rows[:, 9] != 0.0)
            & _in_range(px, O3_LO, O3_HI)
            & _in_range(py, O3_LO, O3_HI)
            & _in_range(pz, O3_LO, O3_HI)
        )
        decided = ok & ((np.abs(det) > O3_ERR * perm) | (perm == 0.0))
    return _sign(det), decided
