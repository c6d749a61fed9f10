"""Random closed surfaces, randomly damaged, against the pure-Python reference: exact equality.

Surfaces: subdivided octahedra (genus 0) and torus grids (genus 1), in shuffled face order;
damage: face deletions, flips, duplications and vertex splits. Analysed without a weld so the
topology is exactly the one generated.
"""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from meshcheck import check_file
from tests.conftest import write_obj
from tests.reference import reference_stats

KEYS = (
    "vertices", "unreferenced_vertices", "faces", "edges", "boundary_edges",
    "non_manifold_edges", "boundary_loops", "euler_characteristic", "components", "genus",
    "closed", "orientable", "winding_consistent", "non_manifold_vertices", "duplicate_faces",
    "degenerate_faces", "degree_min", "degree_max",
)  # fmt: skip


def torus(m: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    i, j = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    u, v = 2 * np.pi * i / m, 2 * np.pi * j / n
    verts = np.stack([(3 + np.cos(v)) * np.cos(u), (3 + np.cos(v)) * np.sin(u), np.sin(v)], -1)
    a = (i * n + j).ravel()
    b = (((i + 1) % m) * n + j).ravel()
    c = (((i + 1) % m) * n + (j + 1) % n).ravel()
    d = (i * n + (j + 1) % n).ravel()
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return verts.reshape(-1, 3), faces


def sphere(levels: int) -> tuple[np.ndarray, np.ndarray]:
    verts = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
    faces = [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)]
    verts = [np.array(v, dtype=float) for v in verts]
    for _ in range(levels):
        cache: dict = {}

        def mid(a: int, b: int, cache: dict = cache) -> int:
            key = (min(a, b), max(a, b))
            if key not in cache:
                p = verts[a] + verts[b]
                verts.append(p / np.linalg.norm(p))
                cache[key] = len(verts) - 1
            return cache[key]

        new = []
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new += [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)]
        faces = new
    return np.array(verts), np.array(faces)


@st.composite
def damaged_surface(draw):
    if draw(st.booleans()):
        verts, faces = torus(draw(st.integers(3, 7)), draw(st.integers(3, 7)))
    else:
        verts, faces = sphere(draw(st.integers(0, 2)))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    faces = faces[rng.permutation(len(faces))].copy()
    verts = list(verts)
    for _ in range(draw(st.integers(0, 4))):
        kind = draw(st.sampled_from(["delete", "flip", "duplicate", "split", "extra", "pinch"]))
        if len(faces) == 0:
            break
        k = int(rng.integers(len(faces)))
        if kind == "delete":
            faces = np.delete(faces, k, axis=0)
        elif kind == "flip":
            faces[k] = faces[k][::-1]
        elif kind == "duplicate":
            copy = faces[k : k + 1][:, ::-1] if rng.random() < 0.5 else faces[k : k + 1]
            faces = np.concatenate([faces, copy])
        elif kind == "split":  # give one corner a fresh copy of its vertex
            corner = int(rng.integers(3))
            verts.append(np.array(verts[faces[k][corner]]) + 1e-3)
            faces[k][corner] = len(verts) - 1
        elif kind == "pinch":  # identify two vertices: pinches, fins or degenerate faces
            a, b = (int(x) for x in rng.integers(len(verts), size=2))
            faces[faces == b] = a
        else:  # an unused vertex
            verts.append(np.array([9.0, 9.0, 9.0]))
    return np.array(verts), faces


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(damaged_surface())
def test_core_equals_reference(tmp_path, surface) -> None:
    verts, faces = surface
    path = write_obj(tmp_path / "mesh.obj", verts, faces)
    report = check_file(str(path), weld="none")
    assert report.status == "ok", report.error
    want = reference_stats([tuple(int(x) for x in f) for f in faces], len(verts))
    got = {k: report.stats[k] for k in KEYS}
    assert got == {k: want[k] for k in KEYS}


def test_torus_grid_counts_are_exact(tmp_path) -> None:
    verts, faces = torus(9, 5)
    report = check_file(str(write_obj(tmp_path / "t.obj", verts, faces)))
    s = report.stats
    assert (s["vertices"], s["edges"], s["faces"]) == (45, 135, 90)
    assert (s["euler_characteristic"], s["genus"], s["closed"]) == (0, 1, True)
    # Σ(6 − deg) = 6χ on a closed triangulation; handshaking Σdeg = 2E
    hist = {int(k): v for k, v in s["degree_histogram"].items()}
    assert sum((6 - d) * c for d, c in hist.items()) == 6 * s["euler_characteristic"]
    assert sum(d * c for d, c in hist.items()) == 2 * s["edges"]
    assert report.findings == ()


def test_sphere_degree_identity_and_volume_sign(tmp_path) -> None:
    verts, faces = sphere(3)
    s = check_file(str(write_obj(tmp_path / "s.obj", verts, faces))).stats
    hist = {int(k): v for k, v in s["degree_histogram"].items()}
    assert sum((6 - d) * c for d, c in hist.items()) == 12  # 6χ, χ = 2
    assert hist == {4: 6, 6: s["vertices"] - 6}
    assert 4.0 < s["volume"] < 4 * np.pi / 3
