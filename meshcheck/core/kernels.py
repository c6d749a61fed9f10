"""Compiled kernels for big meshes: the same answers as the numpy code, in single passes.

numpy has no hash table, no counting sort and no union-find, so on millions of triangles the
whole-array code pays for sorts and for many passes of random gathers. These numba kernels do
the jobs that dominate — grouping equal rows (the weld), the half-edge table, connected
components, corner fans, face measures and the locality renumbering — in one or two passes
each. A process loads them for arrays of `MIN_ELEMENTS` rows or more (importing numba and
loading the cached machine code costs ~0.5 s, more than small meshes take in all) and only
when numba imports; `preload` starts that in a thread while a big file is being read. The
results equal the numpy path's (angle sums to 1 ulp): tests/test_kernels.py compares them.
"""

from __future__ import annotations

import os
import threading
from types import ModuleType

import numpy as np

#: array length from which a process loads the kernels (importing numba and its first
#: dispatch cost ~0.5 s, about what the numpy path spends on this many elements)
MIN_ELEMENTS = 600_000
#: once loaded, kernels are faster than the numpy path from about this many elements
MIN_ELEMENTS_LOADED = 20_000
#: files from this many bytes start loading the kernels before they are read
PRELOAD_BYTES = 8_000_000

_lock = threading.Lock()
_module: ModuleType | None = None
_tried = False


def wanted(elements: int) -> bool:
    """Whether work on arrays of `elements` rows should go to the compiled kernels.

    MESHCHECK_KERNELS=numpy or =numba forces a path (tests compare the two); the default
    loads numba for big arrays only, so small files never pay for its import.
    """
    setting = os.environ.get("MESHCHECK_KERNELS", "auto")
    if setting == "numpy":
        return False
    if setting == "numba":
        return available()
    if elements >= MIN_ELEMENTS or (_module is not None and elements >= MIN_ELEMENTS_LOADED):
        return available()
    return False


def preload(file_bytes: int) -> None:
    """Load the kernels in a background thread if a file this big will likely want them.

    Reading and parsing run in numpy (which releases the GIL) while numba imports; the
    first `wanted` call then waits for the load to finish, so the path taken never depends
    on timing.
    """
    if _tried or file_bytes < PRELOAD_BYTES or os.environ.get("MESHCHECK_KERNELS") == "numpy":
        return
    threading.Thread(target=available, name="meshcheck-kernels", daemon=True).start()


def available() -> bool:
    """Whether the compiled kernels are usable in this process (loads them once)."""
    global _module, _tried
    with _lock:
        if not _tried:
            _module = _load()
            _tried = True
    return _module is not None


def _compiled() -> ModuleType:
    assert _module is not None, "kernels used before available() returned True"
    return _module


def _load() -> ModuleType | None:
    """The compiled module, or None when numba is missing or cannot compile here."""
    import warnings

    try:
        with warnings.catch_warnings():  # e.g. no writable cache folder: compile every time
            warnings.simplefilter("ignore")
            from meshcheck.core import _numba_kernels as compiled

            _warm_up(compiled)
    except Exception:  # no numba, no LLVM here, or no memory to compile: numpy still works
        return None
    return compiled


def _warm_up(compiled: ModuleType) -> None:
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


def group_rows(
    rows: np.ndarray, singles: np.ndarray | None = None, as_float: bool = False
) -> np.ndarray:
    """Ids of bit-identical 3-wide 8-byte rows, numbered by first appearance (see weld);
    `as_float`: float64 rows compared as values (-0.0 == 0.0, NaN/inf rows never group)."""
    if rows.shape[0] >= 2**31:
        raise ValueError("group_rows kernel holds row ids in 32 bits")
    bits = np.ascontiguousarray(rows).view(np.uint64).reshape(rows.shape[0], 3)
    never = np.zeros(0, dtype=np.bool_) if singles is None else np.ascontiguousarray(singles)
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


def faces_by_first_vertex(rank: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(face order, faces renumbered by `rank` in that order): see locality.spatial_order."""
    return _compiled().faces_by_first_vertex(
        np.ascontiguousarray(rank, dtype=np.int64), np.ascontiguousarray(faces, dtype=np.int64)
    )
