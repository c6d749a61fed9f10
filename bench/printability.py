"""`python -m bench.printability`: issue 27's wall-thickness speed, side by side with peers.

The case is a hollow sphere: two concentric cube-spheres (a subdivided cube pushed onto the
sphere, so the triangles are nearly uniform), the outer one of radius `--outer` wound outward
and the inner one of radius `--inner` wound inward, `--faces` triangles in all (default 200k).
The wall is outer − inner everywhere, so every face's thickness is known; the table gives the
largest relative error over the faces as well as the time.

Rows:

- `meshcheck check --no-cache` on the mesh written as binary STL (the plain check, a child
  process), and the same with `--printer fdm-0.4` (the issue's budget: ≤ 2× the plain check;
  its error is that of the report's `min_wall_thickness`);
- `meshcheck.core.printability.wall_thickness` in this process (the mesh already in memory);
- `thin_wall_area` with a minimum wall of 1.5× the wall (every face is thinner: the error is
  that of the area found against the whole area), the print check's question, which lets no
  ball grow past the minimum;
- trimesh's `proximity.thickness(method="max_sphere")` at the face centroids, when trimesh and
  its spatial index (rtree) import — else the row says why it did not run. It holds gigabytes
  per ten thousand points, so it is timed on 2,000 centroids and scaled to all faces;
- MeshLib's `computeInSphereThicknessAtVertices`, when `meshlib` is installed.

    python -m bench.printability [--faces 200000] [--outer 20] [--inner 18] [--timeout 600]
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bench.meshes import write_stl


def cube_sphere(n: int, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """A closed sphere of 12·n² triangles, wound outward: each cube face an n×n grid, welded
    along the cube's edges, pushed onto the sphere along the grid's tangent (even spacing)."""
    t = np.tan(np.linspace(-math.pi / 4, math.pi / 4, n + 1))  # equal-angle grid
    u, v = np.meshgrid(t, t, indexing="ij")
    points, tris = [], []
    base = 0
    for axis in range(3):
        for sign in (-1.0, 1.0):
            i, j = [k for k in range(3) if k != axis]
            p = np.zeros((n + 1, n + 1, 3))
            p[..., axis] = sign
            p[..., i] = u
            p[..., j] = v
            idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1) + base
            a, b = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
            c, d = idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
            quad = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
            if np.cross(np.eye(3)[i], np.eye(3)[j])[axis] * sign < 0:
                quad = quad[:, ::-1]
            points.append(p.reshape(-1, 3))
            tris.append(quad)
            base += (n + 1) ** 2
    pts = np.concatenate(points)
    pts /= np.linalg.norm(pts, axis=1, keepdims=True)
    _, first, inverse = np.unique(np.round(pts, 12), axis=0, return_index=True, return_inverse=True)
    faces = inverse.reshape(-1)[np.concatenate(tris)]
    return pts[first] * radius, faces.astype(np.int64)


def hollow_sphere(faces: int, outer: float, inner: float) -> tuple[np.ndarray, np.ndarray]:
    n = max(2, round(math.sqrt(faces / 24)))
    vo, fo = cube_sphere(n, outer)
    vi, fi = cube_sphere(n, inner)
    return np.concatenate([vo, vi]), np.concatenate([fo, fi[:, ::-1] + len(vo)])


def _timed(fn):
    start = time.perf_counter()
    out = fn()
    return time.perf_counter() - start, out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--faces", type=int, default=200_000)
    ap.add_argument("--outer", type=float, default=20.0)
    ap.add_argument("--inner", type=float, default=18.0)
    ap.add_argument("--timeout", type=float, default=600.0)
    args = ap.parse_args(argv)
    from meshcheck.core import printability

    V, F = hollow_sphere(args.faces, args.outer, args.inner)
    wall = args.outer - args.inner
    print(f"hollow sphere: {len(F)} triangles, {len(V)} vertices, wall {wall:g}")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        stl = Path(tmp) / "hollow_sphere.stl"
        write_stl(stl, V, F, "hollow sphere for bench.printability")
        cmd = [sys.executable, "-m", "meshcheck", "check", "--no-cache", str(stl)]
        start = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, timeout=args.timeout, check=False)
        plain = time.perf_counter() - start
        rows.append(("meshcheck check (child process)", plain, None, f"exit {proc.returncode}"))
        start = time.perf_counter()
        proc = subprocess.run(
            [*cmd, "--printer", "fdm-0.4", "--format", "json"],
            capture_output=True, timeout=args.timeout, check=False,
        )  # fmt: skip
        printed = time.perf_counter() - start
        error = _reported_error(proc.stdout, wall)
        rows.append(
            (
                "meshcheck check --printer fdm-0.4 (child process)",
                printed,
                error,
                f"{printed / plain:.2f}× the check; min_wall_thickness",
            )
        )
    seconds, t = _timed(lambda: printability.wall_thickness(V, F))
    err = float(np.nanmax(np.abs(t - wall)) / wall)
    rows.append(("meshcheck wall_thickness", seconds, err, f"{seconds / plain:.2f}× the check"))
    seconds, area = _timed(lambda: printability.thin_wall_area(V, F, 1.5 * wall))
    total = float(printability.face_normals(V, F)[1].sum())
    rows.append(
        (
            "meshcheck thin_wall_area (min 1.5× wall)",
            seconds,
            abs(area - total) / total,
            f"{seconds / plain:.2f}× the check",
        )
    )
    rows.append(_trimesh_row(V, F, wall))
    rows.append(_meshlib_row(V, F, wall))
    width = max(len(r[0]) for r in rows)
    for name, sec, error, note in rows:
        s = "—" if sec is None else f"{sec:8.2f} s"
        e = "—" if error is None else f"{100 * error:.3f} %"
        print(f"{name:<{width}}  {s:>10}  max error {e:>9}  {note}")
    return 0


def _reported_error(stdout: bytes, wall: float) -> float | None:
    """The relative error of the report's min_wall_thickness against the known wall."""
    import json

    try:
        value = json.loads(stdout)["files"][0]["stats"]["min_wall_thickness"]
    except (ValueError, KeyError, IndexError, TypeError):
        return None
    return None if value is None else abs(value - wall) / wall


#: trimesh's max_sphere thickness holds gigabytes per ten thousand points (8.7 GB at 20k):
#: it is timed on this many face centroids (every k-th face) and scaled to all faces
TRIMESH_POINTS = 2000


def _trimesh_row(V: np.ndarray, F: np.ndarray, wall: float) -> tuple:
    name = "trimesh proximity.thickness (max_sphere)"
    try:
        import trimesh

        mesh = trimesh.Trimesh(V, F, process=False)
        step = max(1, len(F) // TRIMESH_POINTS)
        points = mesh.triangles_center[::step]
        normals = mesh.face_normals[::step]
        _ = mesh.triangles_tree  # needs rtree
    except Exception as exc:  # an absent peer or its index: a row, not a failure
        return (name, None, None, f"did not run: {type(exc).__name__}: {exc}")
    seconds, t = _timed(
        lambda: trimesh.proximity.thickness(
            mesh, points, exterior=False, normals=normals, method="max_sphere"
        )
    )
    err = float(np.nanmax(np.abs(np.asarray(t) - wall)) / wall)
    scaled = seconds * len(F) / len(points)
    return (name, scaled, err, f"at face centroids: {len(points)} timed, scaled to {len(F)}")


def _meshlib_row(V: np.ndarray, F: np.ndarray, wall: float) -> tuple:
    name = "MeshLib computeInSphereThicknessAtVertices"
    try:
        import meshlib.mrmeshnumpy as mn
        import meshlib.mrmeshpy as mm
    except Exception as exc:
        return (name, None, None, f"did not run: {type(exc).__name__}: {exc}")
    mesh = mn.meshFromFacesVerts(F.astype(np.int32), V.astype(np.float32))
    settings = mm.InSphereSearchSettings()

    def run():
        values = mm.computeInSphereThicknessAtVertices(mesh, settings)
        return np.array([values.vec[i] for i in range(values.size())])

    try:
        seconds, t = _timed(run)
    except Exception as exc:
        return (name, None, None, f"did not run: {type(exc).__name__}: {exc}")
    err = float(np.nanmax(np.abs(t - wall)) / wall)
    return (name, seconds, err, "at vertices")


if __name__ == "__main__":
    sys.exit(main())
