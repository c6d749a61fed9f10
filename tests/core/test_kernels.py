"""The compiled kernels give exactly the numpy path's answers (meshcheck.core.kernels).

Each test computes the same thing twice, with MESHCHECK_KERNELS=numpy and with the compiled
path (=c, the C extension), and compares every array bit for bit. Where the extension is not
built the tests are skipped — except where MESHCHECK_REQUIRE_C=1 (CI with a compiler), so a
broken build cannot pass as "skipped".
"""

from __future__ import annotations

import dataclasses
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

from meshcheck import check_file
from meshcheck.core import geometry, kernels, topology, weld
from meshcheck.io.registry import EXTENSIONS
from tests.conftest import FIXTURES
from tests.core.test_property import damaged_surface, torus

PATHS = ("c",)


def _path_available(name: str) -> bool:
    return kernels.c_available()


@pytest.fixture(params=PATHS)
def compiled_path(request, monkeypatch) -> str:
    """Each compiled path in turn (skipped where it is not installed)."""
    name = request.param
    if not _path_available(name):
        if name == "c" and os.environ.get("MESHCHECK_REQUIRE_C") == "1":
            pytest.fail("MESHCHECK_REQUIRE_C=1 but the C kernels do not import")
        pytest.skip(f"the {name} kernels are not installed")
    return name


def _both(monkeypatch, compiled_path, compute):
    monkeypatch.setenv("MESHCHECK_KERNELS", "numpy")
    plain = compute()
    monkeypatch.setenv("MESHCHECK_KERNELS", compiled_path)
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
def test_topology_is_identical(monkeypatch, compiled_path, surface) -> None:
    """Boundaries, non-manifold edges, pinches, flips and duplicates: every field equal."""
    _, faces = surface
    good = faces[~topology.degenerate_mask(faces)]
    n = int(faces.max()) + 1 if faces.size else 0
    plain, compiled = _both(monkeypatch, compiled_path, lambda: topology.build(good, n))
    _assert_same_topology(plain, compiled)
    dup_plain, dup_compiled = _both(
        monkeypatch, compiled_path, lambda: topology.repeated_faces(good, plain.twin_candidates)
    )
    np.testing.assert_array_equal(dup_plain, dup_compiled)
    np.testing.assert_array_equal(dup_plain, topology.repeated_faces(good))


def test_fans_and_components_on_a_big_vertex_fan(monkeypatch, compiled_path) -> None:
    """A cone of 200 triangles: one vertex with a bucket above the insertion-sort size."""
    k = 200
    faces = np.array([[0, 1 + i, 1 + (i + 1) % k] for i in range(k)])
    faces = np.concatenate([faces, [[1 + (i + 1) % k, 1 + i, k + 1] for i in range(k)]])
    faces = faces[np.random.default_rng(3).permutation(len(faces))]
    plain, compiled = _both(monkeypatch, compiled_path, lambda: topology.build(faces, k + 2))
    _assert_same_topology(plain, compiled)
    assert compiled.n_components == 1 and compiled.vertex_degree[0] == k
    assert int(compiled.vertex_fans.sum()) == k + 2  # closed sphere: one fan per vertex


def test_weld_groups_are_identical(monkeypatch, compiled_path) -> None:
    rng = np.random.default_rng(7)
    points = rng.integers(0, 50, size=(5000, 3)).astype(np.float64)
    points[rng.integers(0, 5000, 40)] = np.nan
    points[rng.integers(0, 5000, 40), 1] = -0.0
    points[rng.integers(0, 5000, 40), 2] = np.inf
    plain, compiled = _both(monkeypatch, compiled_path, lambda: weld.exact_groups(points))
    np.testing.assert_array_equal(plain, compiled)
    finite = np.isfinite(points).all(axis=1)
    assert np.unique(compiled[~finite]).size == int((~finite).sum())  # never welded
    rows = np.where(np.isfinite(points), points, 7.0) + 0.0  # bit rows, some forced single
    plain_rows, compiled_rows = _both(
        monkeypatch, compiled_path, lambda: weld.row_groups(rows, ~finite)
    )
    np.testing.assert_array_equal(plain_rows, compiled_rows)
    np.testing.assert_array_equal(plain_rows, plain)  # same groups as the float weld


def test_face_measures_are_identical(monkeypatch, compiled_path) -> None:
    verts, faces = torus(40, 30)
    verts = verts * 1e3 + 12345.678
    used = np.ones(len(verts), dtype=bool)
    plain, compiled = _both(
        monkeypatch, compiled_path, lambda: geometry.measure(verts, faces, used)
    )
    for field in dataclasses.fields(geometry.Geometry):
        x, y = getattr(plain, field.name), getattr(compiled, field.name)
        if field.name == "vertex_angle_sum":  # numpy's SIMD atan2 and libm's: 1 ulp apart
            np.testing.assert_allclose(x, y, rtol=1e-14, atol=0)
        elif isinstance(x, np.ndarray):
            np.testing.assert_array_equal(x, y, err_msg=field.name)
        else:
            assert x == y, field.name


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(damaged_surface())
def test_self_intersections_are_identical(monkeypatch, compiled_path, surface) -> None:
    """The exact pair lists of the compiled broad + narrow phases equal the numpy path's, on
    damaged surfaces crumpled so that faces cross, touch and lie coplanar."""
    from meshcheck.core.self_intersections import self_intersecting_pairs

    verts, faces = surface
    rng = np.random.default_rng(len(faces))
    bent = np.round(verts * 4 + rng.integers(-2, 3, size=verts.shape), 0) / 4  # ties, coplanars
    plain, compiled = _both(
        monkeypatch, compiled_path, lambda: self_intersecting_pairs(bent, faces)
    )
    np.testing.assert_array_equal(plain, compiled)


def test_self_intersections_of_a_soup_are_identical(monkeypatch, compiled_path) -> None:
    """Random small triangles on an integer grid (many exact ties) and a few big ones across
    them: several grid levels, shared vertices, coplanar overlaps, undecided filters."""
    from meshcheck.core.self_intersections import self_intersecting_pairs

    rng = np.random.default_rng(11)
    corners = rng.integers(0, 12, size=(1500, 3)).astype(np.float64)
    small = corners[:, None, :] + rng.integers(-1, 2, size=(1500, 3, 3))
    big = rng.integers(0, 12, size=(6, 3, 3)).astype(np.float64)
    tris = np.concatenate([small, big]).reshape(-1, 3)
    verts, faces = np.unique(tris, axis=0, return_inverse=True)
    faces = faces.reshape(-1, 3)
    plain, compiled = _both(
        monkeypatch, compiled_path, lambda: self_intersecting_pairs(verts, faces)
    )
    assert len(plain) > 100
    np.testing.assert_array_equal(plain, compiled)


def test_every_fixture_report_is_identical(monkeypatch, compiled_path) -> None:

    fixtures = sorted(p for p in FIXTURES.iterdir() if p.is_file())
    meshes = [p for p in fixtures if p.suffix.lower() in set(EXTENSIONS)]
    assert len(meshes) >= 30
    for path in meshes:
        plain, compiled = _both(
            monkeypatch, compiled_path, lambda p=path: check_file(str(p)).to_dict()
        )
        assert plain == compiled, path.name


def test_spatial_order_is_identical(monkeypatch, compiled_path) -> None:
    from meshcheck.core.locality import spatial_order

    verts, faces = torus(30, 20)
    faces = faces[np.random.default_rng(5).permutation(len(faces))]
    plain, compiled = _both(monkeypatch, compiled_path, lambda: spatial_order(verts, faces))
    for x, y in zip(plain, compiled, strict=True):
        np.testing.assert_array_equal(x, y)


def test_without_c_the_numpy_path_runs(monkeypatch) -> None:
    """No C build (no compiler at install): the same answers, from numpy; =c then means
    numpy too."""
    verts, faces = torus(20, 10)
    expected = topology.build(faces, len(verts))
    monkeypatch.setattr(kernels, "_c_module", None)
    monkeypatch.setattr(kernels, "_c_tried", True)
    monkeypatch.setenv("MESHCHECK_KERNELS", "auto")
    assert kernels.path(10**9) == "numpy"
    monkeypatch.setenv("MESHCHECK_KERNELS", "c")
    assert not kernels.wanted(10**9)
    _assert_same_topology(expected, topology.build(faces, len(verts)))


def test_a_broken_c_build_is_an_error_not_a_silent_fallback(monkeypatch) -> None:
    """An extension that imports but fails its warm-up would turn the fast path off without a
    word: it raises KernelBuildError, naming the file and what to do."""
    if not kernels.c_available():
        pytest.skip("the C kernels are not installed")

    def broken(backend) -> None:
        raise ValueError("a kernel of another version")

    monkeypatch.setattr(kernels, "_c_module", None)
    monkeypatch.setattr(kernels, "_c_tried", False)
    monkeypatch.setattr(kernels, "_warm_up", broken)
    with pytest.raises(kernels.KernelBuildError, match="reinstall meshcheck-cli"):
        kernels.c_available()


def test_c_kernels_with_other_filter_constants_are_refused(monkeypatch) -> None:
    from meshcheck.core import predicates, self_intersections

    if self_intersections._c_kernels() is None:
        pytest.skip("the C kernels are not installed")
    monkeypatch.setattr(self_intersections, "_c_tried", False)
    monkeypatch.setattr(self_intersections, "_c_module", None)
    monkeypatch.setattr(predicates, "O3_ERR", predicates.O3_ERR * 2)
    with pytest.raises(kernels.KernelBuildError, match="error-filter constants"):
        self_intersections._c_kernels()


def test_c_kernels_are_the_default_from_small_arrays(monkeypatch) -> None:
    if not kernels.c_available():
        pytest.skip("the C kernels are not installed")
    monkeypatch.setenv("MESHCHECK_KERNELS", "auto")
    assert kernels.path(kernels.MIN_ELEMENTS_C) == "c"
    assert kernels.path(kernels.MIN_ELEMENTS_C - 1) == "numpy"
    monkeypatch.setenv("MESHCHECK_KERNELS", "c")
    assert kernels.path(1) == "c"
    monkeypatch.setenv("MESHCHECK_KERNELS", "numpy")
    assert kernels.path(10**9) == "numpy"


def test_c_kernels_reject_bad_input() -> None:
    """Sizes and indices are checked before any loop: a ValueError, never a stray write."""
    if not kernels.c_available():
        pytest.skip("the C kernels are not installed")
    from meshcheck.core import _ckernels as c

    faces = np.array([[0, 1, 5]], dtype=np.int64)
    with pytest.raises(ValueError, match="out of range"):
        c.edge_table(faces, 3)
    with pytest.raises(ValueError, match="out of range"):
        c.corner_fans(faces, 3)
    with pytest.raises(ValueError, match="out of range"):
        c.components(2, np.array([0, 2]), np.array([1, 0]), np.empty(2, dtype=np.int64))
    out = np.empty(3)
    with pytest.raises(ValueError, match="expected"):
        c.face_measures(np.eye(3), faces, np.zeros(3), out, out, out, out, out)
    with pytest.raises(ValueError):
        c.group_rows(np.zeros((2, 3)), b"", False, np.empty(1, dtype=np.int64))
    read_only = np.empty(2, dtype=np.int64)
    read_only.flags.writeable = False
    with pytest.raises((BufferError, TypeError)):  # outputs must be writable
        c.group_rows(np.zeros((2, 3)), b"", False, read_only)
    shared = np.zeros((4, 3))
    shared[1] = shared[3] = 1.0
    group = np.empty(4, dtype=np.int64)
    assert c.group_rows(shared, b"", True, group) == 2
    assert group.tolist() == [0, 1, 0, 1]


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


@pytest.mark.parametrize("case", ["unused", "zero corner", "nan", "inf", "signed zeros"])
def test_bounding_box_is_identical(monkeypatch, compiled_path, case) -> None:
    """The fused bounding-box pass (C) gives numpy's corners and finiteness, unused vertices
    left out; where numpy's reduction must decide (a zero corner, NaN, inf) it does."""
    verts, faces = torus(30, 20)
    verts = verts * 3.0 + 7.0
    extra = np.array([[1e9, -1e9, 1e9], [-1e9, 1e9, -1e9]])  # unused: no face uses them
    verts = np.vstack([verts, extra])
    if case == "zero corner":
        verts[:-2, 2] -= verts[:-2, 2].min()
    elif case == "signed zeros":
        verts[:-2, 0] -= verts[:-2, 0].min()
        verts[faces[0, 0], 0] = -0.0
    elif case == "nan":
        verts[faces[3, 1], 1] = np.nan
    elif case == "inf":
        verts[faces[3, 1], 2] = -np.inf
    used = np.zeros(len(verts), dtype=bool)
    used[faces.reshape(-1)] = True
    plain, compiled = _both(
        monkeypatch, compiled_path, lambda: geometry.measure(verts, faces, used)
    )
    for name in ("bbox_min", "bbox_max"):
        x, y = getattr(plain, name), getattr(compiled, name)
        np.testing.assert_array_equal(x, y, err_msg=name)
        np.testing.assert_array_equal(np.signbit(x), np.signbit(y), err_msg=name)
    assert plain.finite == compiled.finite
    assert plain.diagonal == compiled.diagonal or (
        np.isnan(plain.diagonal) and np.isnan(compiled.diagonal)
    )
    if case == "unused":
        assert kernels.bounding_box(verts, used) is not None or compiled_path != "c"
