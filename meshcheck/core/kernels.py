"""Compiled kernels for big meshes: the same answers as the numpy code, in single passes.

numpy has no hash table, no counting sort and no union-find, so on millions of triangles the
whole-array code pays for sorts and for many passes of random gathers. The kernels do the jobs
that dominate — grouping equal rows (the weld), the half-edge table, connected components,
corner fans, face measures and the locality renumbering — in one or two passes each.

Two builds of them, one answer:

- C (`_ckernels.c`, compiled by setuptools at install time, optional): imports in about a
  millisecond and never compiles at run time, so it serves every array of `MIN_ELEMENTS_C`
  rows or more;
- numba (`_numba_kernels.py`, the `fast` extra), for installs without a C compiler: importing
  numba and loading its cached machine code costs ~0.5 s (and ~10 s of JIT compile after an
  install), so it is loaded only for arrays of `MIN_ELEMENTS` rows or more, and `preload`
  starts that in a thread while a big file is being read.

The numpy path is the reference: MESHCHECK_KERNELS=numpy, =c or =numba forces a path (the
default, auto, prefers C, then numba, then numpy), and tests/core/test_kernels.py compares each
compiled path to it, array for array (angle sums to 1 ulp: numpy's SIMD atan2 and libm's).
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
#: array length from which a process loads the numba kernels (importing numba and its first
#: dispatch cost ~0.5 s, about what the numpy path spends on this many elements)
MIN_ELEMENTS = 600_000
#: once loaded, numba's kernels are faster than the numpy path from about this many elements
MIN_ELEMENTS_LOADED = 20_000
#: files from this many bytes start loading numba before they are read (when C is missing)
PRELOAD_BYTES = 8_000_000

SETTINGS = ("auto", "numpy", "c", "numba")

_lock = threading.Lock()
_module: ModuleType | None = None  # numba's kernels, once loaded
_tried = False
_c_module: Any = None  # the C kernels' adapter, once imported
_c_tried = False


def _setting() -> str:
    return os.environ.get("MESHCHECK_KERNELS", "auto")


def wanted(elements: int) -> bool:
    """Whether work on arrays of `elements` rows should go to the compiled kernels.

    MESHCHECK_KERNELS=numpy, =c or =numba forces a path (tests compare them); the default
    takes the C kernels from `MIN_ELEMENTS_C` rows, else loads numba for big arrays only, so
    small files never pay for its import.
    """
    setting = _setting()
    if setting == "numpy":
        return False
    if setting == "c":
        return c_available()
    if setting == "numba":
        return available()
    if c_available():
        return elements >= MIN_ELEMENTS_C
    if elements >= MIN_ELEMENTS or (_module is not None and elements >= MIN_ELEMENTS_LOADED):
        return available()
    return False


def path(elements: int) -> str:
    """The path work on `elements` rows takes: "c", "numba" or "numpy" (for reports/bench)."""
    if not wanted(elements):
        return "numpy"
    return "c" if _use_c() else "numba"


def preload(file_bytes: int) -> None:
    """Load numba's kernels in a background thread if a file this big will likely want them
    (only when the C kernels are missing: those import in a millisecond).

    Reading and parsing run in numpy (which releases the GIL) while numba imports; the
    first `wanted` call then waits for the load to finish, so the path taken never depends
    on timing.
    """
    setting = _setting()
    if _tried or file_bytes < PRELOAD_BYTES or setting in ("numpy", "c"):
        return
    if setting == "auto" and c_available():
        return
    threading.Thread(target=available, name="meshcheck-kernels", daemon=True).start()


def c_available() -> bool:
    """Whether the C kernels were built and import here (imported once)."""
    global _c_module, _c_tried
    if not _c_tried:
        with _lock:
            if not _c_tried:
                _c_module = _load_c()
                _c_tried = True
    return _c_module is not None


def available() -> bool:
    """Whether numba's compiled kernels are usable in this process (loads them once)."""
    global _module, _tried
    with _lock:
        if not _tried:
            _module = _load()
            _tried = True
    return _module is not None


def _use_c() -> bool:
    setting = _setting()
    return setting == "c" or (setting == "auto" and c_available())


def _compiled() -> Any:
    if _use_c():
        assert _c_module is not None, "C kernels used before c_available() returned True"
        return _c_module
    assert _module is not None, "kernels used before available() returned True"
    return _module


def _load() -> ModuleType | None:
    """numba's compiled module, or None when numba is missing or cannot compile here."""
    import warnings

    try:
        with warnings.catch_warnings():  # e.g. no writable cache folder: compile every time
            warnings.simplefilter("ignore")
            from meshcheck.core import _numba_kernels as compiled

            _warm_up(compiled)
    except Exception:  # no numba, no LLVM here, or no memory to compile: numpy still works
        return None
    return compiled


def _load_c() -> Any:
    """The C kernels behind numba's signatures, or None when the extension was not built."""
    import importlib

    try:
        _ckernels = importlib.import_module("meshcheck.core._ckernels")  # built by setup.py
    except ImportError:  # no compiler at install time (the extension is optional)
        return None
    backend = _c_backend(_ckernels)
    try:
        _warm_up(backend)
    except Exception:  # a broken build: numba or numpy still give the answers
        return None
    return backend


def _warm_up(compiled: Any) -> None:
    """Load (or compile, the first time) every kernel now, on tiny inputs, so a failure to
    compile shows here — and the numpy path takes over — rather than mid-analysis."""
    pair = np.array([0, 1], dtype=np.int64)
    triangle = np.array([[0, 1, 2]], dtype=np.int64)
    compiled.group_rows(np.zeros((2, 3), dtype=np.uint64), np.zeros(0, dtype=np.bool_), True)
    compiled.edge_table(triangle, 3)
    compiled.components(2, pair, pair[::-1].copy())
    compiled.corner_fans(triangle, 3)
    compiled.face_measures(np.eye(3), triangle, np.zeros(3))
    compiled.faces_by_first_vertex(np.arange(3, dtype=np.int64), triangle)


def _c_backend(c: ModuleType) -> SimpleNamespace:
    """The C functions with _numba_kernels' signatures and results: outputs of known size are
    allocated here, the others come back as bytearrays and are viewed without a copy."""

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
    """(fan of each corner, fan count, vertex of each fan): see _numba_kernels.corner_fans."""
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
    if not (_use_c() and c_available()):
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
