"""The compiled kernels give exactly the numpy path's answers (meshcheck.core.kernels).

Each test computes the same thing twice, with MESHCHECK_KERNELS=numpy and =numba, and
compares every array bit for bit. Skipped when numba is not installed.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

from meshcheck import check_file
from meshcheck.core import geometry, kernels, topology, weld
from meshcheck.io.registry import EXTENSIONS
from tests.conftest import FIXTURES
from tests.core.test_property import damaged_surface, torus

pytestmark = pytest.mark.skipif(not kernels.available(), reason="numba is not installed")


def _both(monkeypatch, compute):
    monkeypatch.setenv("MESHCHECK_KERNELS", "numpy")
    plain = compute()
    monkeypatch.setenv("MESHCHECK_KERNELS", "numba")
    compiled = compute()
    return plain, compiled


def _assert_same_topology(a: topology.Topology, b: topology.Topology) -> None:
    for field in dataclasses.fields(topology.Topology):
        x, y = getattr(a, field.name), getattr(b, field.name)
        if isinstance(x, np.ndarray):
            assert x.dtype.kind == y.dtype.kind, field.name
            np.testing.assert_array_equal(x, y, err_msg=field.name)
        else:
            assert x == y, field.name


@settings(
    max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(damaged_surface())
def test_topology_is_identical(monkeypatch, surface) -> None:
    """Boundaries, non-manifold edges, pinches, flips and duplicates: every field equal."""
    _, faces = surface
    good = faces[~topology.degenerate_mask(faces)]
    n = int(faces.max()) + 1 if faces.size else 0
    plain, compiled = _both(monkeypatch, lambda: topology.build(good, n))
    _assert_same_topology(plain, compiled)
    dup_plain, dup_compiled = _both(
        monkeypatch, lambda: topology.repeated_faces(good, plain.twin_candidates)
    )
    np.testing.assert_array_equal(dup_plain, dup_compiled)
    np.testing.assert_array_equal(dup_plain, topology.repeated_faces(good))


def test_fans_and_components_on_a_big_vertex_fan(monkeypatch) -> None:
    """A cone of 200 triangles: one vertex with a bucket above the insertion-sort size."""
    k = 200
    faces = np.array([[0, 1 + i, 1 + (i + 1) % k] for i in range(k)])
    faces = np.concatenate([faces, [[1 + (i + 1) % k, 1 + i, k + 1] for i in range(k)]])
    faces = faces[np.random.default_rng(3).permutation(len(faces))]
    plain, compiled = _both(monkeypatch, lambda: topology.build(faces, k + 2))
    _assert_same_topology(plain, compiled)
    assert compiled.n_components == 1 and compiled.vertex_degree[0] == k
    assert int(compiled.vertex_fans.sum()) == k + 2  # closed sphere: one fan per vertex


def test_weld_groups_are_identical(monkeypatch) -> None:
    rng = np.random.default_rng(7)
    points = rng.integers(0, 50, size=(5000, 3)).astype(np.float64)
    points[rng.integers(0, 5000, 40)] = np.nan
    points[rng.integers(0, 5000, 40), 1] = -0.0
    points[rng.integers(0, 5000, 40), 2] = np.inf
    plain, compiled = _both(monkeypatch, lambda: weld.exact_groups(points))
    np.testing.assert_array_equal(plain, compiled)
    finite = np.isfinite(points).all(axis=1)
    assert np.unique(compiled[~finite]).size == int((~finite).sum())  # never welded
    rows = np.where(np.isfinite(points), points, 7.0) + 0.0  # bit rows, some forced single
    plain_rows, compiled_rows = _both(monkeypatch, lambda: weld.row_groups(rows, ~finite))
    np.testing.assert_array_equal(plain_rows, compiled_rows)
    np.testing.assert_array_equal(plain_rows, plain)  # same groups as the float weld


def test_face_measures_are_identical(monkeypatch) -> None:
    verts, faces = torus(40, 30)
    verts = verts * 1e3 + 12345.678
    used = np.ones(len(verts), dtype=bool)
    plain, compiled = _both(monkeypatch, lambda: geometry.measure(verts, faces, used))
    for field in dataclasses.fields(geometry.Geometry):
        x, y = getattr(plain, field.name), getattr(compiled, field.name)
        if field.name == "vertex_angle_sum":  # numpy's SIMD atan2 and libm's: 1 ulp apart
            np.testing.assert_allclose(x, y, rtol=1e-14, atol=0)
        elif isinstance(x, np.ndarray):
            np.testing.assert_array_equal(x, y, err_msg=field.name)
        else:
            assert x == y, field.name


def test_every_fixture_report_is_identical(monkeypatch) -> None:

    fixtures = sorted(p for p in FIXTURES.iterdir() if p.is_file())
    meshes = [p for p in fixtures if p.suffix.lower() in set(EXTENSIONS)]
    assert len(meshes) >= 30
    for path in meshes:
        plain, compiled = _both(monkeypatch, lambda p=path: check_file(str(p)).to_dict())
        assert plain == compiled, path.name


def test_spatial_order_is_identical(monkeypatch) -> None:
    from meshcheck.core.locality import spatial_order

    verts, faces = torus(30, 20)
    faces = faces[np.random.default_rng(5).permutation(len(faces))]
    plain, compiled = _both(monkeypatch, lambda: spatial_order(verts, faces))
    for x, y in zip(plain, compiled, strict=True):
        np.testing.assert_array_equal(x, y)


def test_without_numba_the_numpy_path_runs(monkeypatch) -> None:
    """No numba (or no LLVM, or no memory to compile): the same answers, from numpy."""
    verts, faces = torus(20, 10)
    expected = topology.build(faces, len(verts))
    monkeypatch.setattr(kernels, "_module", None)
    monkeypatch.setattr(kernels, "_tried", True)
    monkeypatch.setenv("MESHCHECK_KERNELS", "numba")
    assert not kernels.available() and not kernels.wanted(10**9)
    _assert_same_topology(expected, topology.build(faces, len(verts)))


def test_preload_loads_in_a_thread_and_settings_are_honoured(monkeypatch) -> None:
    import threading

    monkeypatch.setattr(kernels, "_tried", False)
    monkeypatch.setattr(kernels, "_module", None)
    monkeypatch.setenv("MESHCHECK_KERNELS", "numpy")
    kernels.preload(10**9)  # forced numpy: nothing is loaded
    assert not kernels.wanted(10**9) and not kernels._tried
    monkeypatch.setenv("MESHCHECK_KERNELS", "auto")
    kernels.preload(kernels.PRELOAD_BYTES - 1)  # a small file: nothing is loaded
    assert not kernels._tried
    assert not kernels.wanted(kernels.MIN_ELEMENTS - 1)  # small arrays never load numba
    assert not kernels._tried
    kernels.preload(kernels.PRELOAD_BYTES)
    for loader in threading.enumerate():
        if loader.name == "meshcheck-kernels":  # still loading (else it already finished)
            loader.join(timeout=120)
    assert kernels._tried and kernels._module is not None
    assert kernels.wanted(kernels.MIN_ELEMENTS_LOADED)  # once loaded, from 20k rows


def test_a_big_file_under_a_memory_limit_fails_cleanly(tmp_path) -> None:
    """The kernels' libraries start no thread pools in a worker: no noise, a coded record."""
    import subprocess
    import sys

    from bench.meshes import torus as bench_torus
    from bench.meshes import write_stl

    verts, faces = bench_torus(500, 250)  # 250k triangles: the kernels are loaded
    path = tmp_path / "big.stl"
    write_stl(path, verts, faces, "test")
    ok = subprocess.run(
        [sys.executable, "-m", "meshcheck", "check", "--no-cache", "--format", "json", str(path)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert ok.returncode == 0, ok.stderr
    assert '"genus": 1' in ok.stdout
    tight = subprocess.run(
        [
            sys.executable,
            "-m",
            "meshcheck",
            "check",
            "--no-cache",
            "--max-memory",
            "150MiB",
            str(path),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert tight.returncode == 1 and "MC008" in tight.stdout, tight.stdout + tight.stderr
    assert "OpenBLAS" not in tight.stderr and "Traceback" not in tight.stderr, tight.stderr
