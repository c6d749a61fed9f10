"""Compiled kernels for big meshes: the same answers as the numpy code, in single passes.

numpy has no hash table, no counting sort and no union-find, so on millions of triangles the
whole-array code pays for sorts and for many passes of random gathers. The kernels do the jobs
that dominate — grouping equal rows (the weld), the half-edge table, connected components,
corner fans, face measures and the locality renumbering — in one or two passes each.

One compiled build, checked against the reference:

- C (`core/ckernels/*.c`, one extension `_ckernels` compiled by setuptools at install time;
  binary wheels carry it): imports
  in about a millisecond and never compiles at run time, so it serves every array of
  `MIN_ELEMENTS_C` rows or more;
- numpy, the reference the tests compare the kernels to, array for array (angle sums to
  1 ulp: numpy's SIMD atan2 and libm's), and the fallback where no compiler was available
  at install time.

MESHCHECK_KERNELS=numpy or =c forces a path (the default, auto, takes C when it was built).
A C build that imports but fails its warm-up is an error, never a silent fallback: a
broken build would otherwise turn the fast path off without a word.
"""

from __future__ import annotations

import os
import threading
from types import ModuleType, SimpleNamespace
from typing import Any

import numpy as np

#: array length from which the C kernels take the work (measured with bench/kernel_sizes.py:
#: at 100 triangles they are already 3-15× faster than the numpy path on every job but the
#: locality order, where both are ~0.1 ms; below that either takes microseconds)
MIN_ELEMENTS_C = 100

SETTINGS = ("auto", "numpy", "c")

_lock = threading.Lock()
_c_module: Any = None  # the C kernels' adapter, once imported
_c_tried = False


class KernelBuildError(RuntimeError):
    """The C extension imports but does not work: a build that does not match this
    version of meshcheck (reinstall it)."""


def worker_threads() -> int:
    """Threads a compiled pass may spread over: the CPUs this process may run on, at most 8
    (the crossing test's and the wall thickness's kernels release the GIL)."""
    allowed = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return max(1, min(allowed or 1, 8))


def _setting() -> str:
    return os.environ.get("MESHCHECK_KERNELS", "auto")


def wanted(elements: int) -> bool:
    """Whether work on arrays of `elements` rows should go to the C kernels.

    MESHCHECK_KERNELS=numpy or =c forces a path (tests compare them); the default takes the
    C kernels from `MIN_ELEMENTS_C` rows when they were built."""
    setting = _setting()
    if setting == "numpy":
        return False
    if setting == "c":
        return c_available()
    return elements >= MIN_ELEMENTS_C and c_available()


def path(elements: int) -> str:
    """The path work on `elements` rows takes: "c" or "numpy" (for reports and the bench)."""
    return "c" if wanted(elements) else "numpy"


def c_available() -> bool:
    """Whether the C kernels were built here (imported once); raises KernelBuildError for a
    build that imports but fails its warm-up."""
    global _c_module, _c_tried
    if not _c_tried:
        with _lock:
            if not _c_tried:
                try:
                    _c_module = _load_c()
                finally:
                    _c_tried = True
    return _c_module is not None


def _compiled() -> Any:
    assert _c_module is not None, "C kernels used before c_available() returned True"
    return _c_module


def _load_c() -> Any:
    """The C kernels' adapter, or None when the extension was not built."""
    import importlib

    try:
        _ckernels = importlib.import_module("meshcheck.core._ckernels")  # built by setup.py
    except ImportError:  # no compiler at install time (the extension is optional)
        return None
    backend = _c_backend(_ckernels)
    try:
        _warm_up(backend)
    except Exception as error:
        raise KernelBuildError(
            f"meshcheck's C kernels ({_ckernels.__file__}) do not work with this version of "
            f"meshcheck ({type(error).__name__}: {error}); reinstall meshcheck-cli"
        ) from error
    return backend


def _warm_up(compiled: Any) -> None:
    """Run every kernel now, on tiny inputs, so a broken build shows here rather than
    mid-analysis."""
    pair = np.array([0, 1], dtype=np.int64)
    triangle = np.array([[0, 1, 2]], dtype=np.int64)
    compiled.group_rows(np.zeros((2, 3), dtype=np.uint64), np.zeros(0, dtype=np.bool_), True)
    compiled.edge_table(triangle, 3)
    compiled.components(2, pair, pair[::-1].copy())
    compiled.corner_fans(triangle, 3)
    compiled.face_measures(np.eye(3), triangle, np.zeros(3))
    compiled.faces_by_first_vertex(np.arange(3, dtype=np.int64), triangle)


def _c_backend(c: ModuleType) -> SimpleNamespace:
    """The C functions as the callers use them: outputs of known size are allocated here, the
    others come back as bytearrays and are viewed without a copy."""

    def view(buffer: bytearray, dtype: Any) -> np.ndarray:
        return np.frombuffer(buffer, dtype=dtype)

    def group_rows(bits: np.ndarray, singles: np.ndarray, as_float: bool) -> np.ndarray:
        group = np.empty(bits.shape[0], dtype=np.int64)
        c.group_rows(bits, singles.view(np.uint8), bool(as_float), group)
        return group

    def edge_table(faces: np.ndarray, n_vertices: int) -> tuple[np.ndarray, ...]:
        raw = c.edge_table(faces, int(n_vertices))
        kinds = (np.int64,) * 9 + (np.bool_, np.bool_)
        out = [view(b, k) for b, k in zip(raw, kinds, strict=True)]
        out[4] = out[4].reshape(-1, 2)
        return tuple(out)

    def components(n: int, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, int]:
        labels = np.empty(int(n), dtype=np.int64)
        count = c.components(int(n), a, b, labels)
        return labels, count

    def corner_fans(faces: np.ndarray, n_vertices: int) -> tuple[np.ndarray, int, np.ndarray]:
        fans, count, fan_vertex = c.corner_fans(faces, int(n_vertices))
        return view(fans, np.int32), count, view(fan_vertex, np.int64)

    def face_measures(points: np.ndarray, faces: np.ndarray, centre: np.ndarray) -> tuple:
        n = faces.shape[0]
        twice_area = np.empty(n)
        lengths = np.empty((n, 3))
        angle_sum = np.empty(points.shape[0])
        normal = np.empty((n, 3))
        volume = np.empty(n)
        finite = c.face_measures(
            points, faces, centre, twice_area, lengths, angle_sum, normal, volume
        )
        return twice_area, lengths, angle_sum, normal, volume, finite

    def faces_by_first_vertex(rank: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        order = np.empty(faces.shape[0], dtype=np.int64)
        out = np.empty((faces.shape[0], 3), dtype=np.int64)
        c.faces_by_first_vertex(rank, faces, order, out)
        return order, out

    def bounding_box(points: np.ndarray, used: np.ndarray) -> tuple[bool, tuple, tuple]:
        ok, lo, hi = c.bounding_box(points, used.view(np.uint8))
        return bool(ok), lo, hi

    return SimpleNamespace(
        bounding_box=bounding_box,
        group_rows=group_rows,
        edge_table=edge_table,
        components=components,
        corner_fans=corner_fans,
        face_measures=face_measures,
        faces_by_first_vertex=faces_by_first_vertex,
    )


def group_rows(
    rows: np.ndarray, singles: np.ndarray | None = None, as_float: bool = False
) -> np.ndarray:
    """Ids of bit-identical 3-wide 8-byte rows, numbered by first appearance (see weld);
    `as_float`: float64 rows compared as values (-0.0 == 0.0, NaN/inf rows never group)."""
    if rows.shape[0] >= 2**31:
        raise ValueError("group_rows kernel holds row ids in 32 bits")
    bits = np.ascontiguousarray(rows).view(np.uint64).reshape(rows.shape[0], 3)
    never = (
        np.zeros(0, dtype=np.bool_)
        if singles is None
        else np.ascontiguousarray(singles, dtype=np.bool_)
    )
    return _compiled().group_rows(bits, never, as_float)


def edge_table(faces: np.ndarray, n_vertices: int) -> tuple[np.ndarray, ...]:
    """The fields of topology.EdgeTable, in order."""
    return _compiled().edge_table(np.ascontiguousarray(faces, dtype=np.int64), n_vertices)


def components(n: int, a: np.ndarray, b: np.ndarray) -> tuple[int, np.ndarray]:
    """Connected components, labelled densely in order of each component's smallest node."""
    labels, count = _compiled().components(
        n, np.ascontiguousarray(a, dtype=np.int64), np.ascontiguousarray(b, dtype=np.int64)
    )
    return int(count), labels


def corner_fans(faces: np.ndarray, n_vertices: int) -> tuple[np.ndarray, int, np.ndarray]:
    """(fan of each corner, fan count, vertex of each fan): the corners around each vertex
    split into the fans of faces joined across their shared edges there."""
    labels, count, fan_vertex = _compiled().corner_fans(
        np.ascontiguousarray(faces, dtype=np.int64), n_vertices
    )
    return labels, int(count), fan_vertex


def face_measures(points: np.ndarray, faces: np.ndarray, centre: np.ndarray) -> tuple:
    """(twice_area, lengths, vertex_angle_sum, normal, volume_terms, all_finite): see geometry."""
    return _compiled().face_measures(
        np.ascontiguousarray(points, dtype=np.float64),
        np.ascontiguousarray(faces, dtype=np.int64),
        np.ascontiguousarray(centre, dtype=np.float64),
    )


def bounding_box(points: np.ndarray, used: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """(min, max) of the used rows of (V, 3) points in one pass, = numpy's `min(axis=0)` and
    `max(axis=0)` of `points[used]`; None where those must decide (no C kernels, non-finite
    or no used points, a zero in a corner: its sign is the reduction order's)."""
    if _setting() == "numpy" or not c_available():
        return None
    ok, lo, hi = _compiled().bounding_box(
        np.ascontiguousarray(points, dtype=np.float64), np.ascontiguousarray(used, dtype=bool)
    )
    return (np.array(lo, dtype=np.float64), np.array(hi, dtype=np.float64)) if ok else None


def faces_by_first_vertex(rank: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(face order, faces renumbered by `rank` in that order): see locality.spatial_order."""
    return _compiled().faces_by_first_vertex(
        np.ascontiguousarray(rank, dtype=np.int64), np.ascontiguousarray(faces, dtype=np.int64)
    )
