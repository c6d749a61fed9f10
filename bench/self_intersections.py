"""`python -m bench.self_intersections`: the exact self-intersection pass against its peers.

Two 1M-triangle binary STLs: the benchmark's closed torus (no crossings, faces shuffled as in
the main benchmark) and two such tori of 500k triangles overlapping (many crossings). Each tool
runs as its own process, best of N, interleaved, wall time and peak RSS measured as in
`bench.measure`:

- meshcheck's pass alone (`meshcheck check --timings`, the `self_intersections` stage) and the
  whole default check (`--format json`);
- MeshLib's `findSelfCollidingTrianglesBS` (pip `meshlib`), timed around the call;
- pymeshlab's `compute_selection_by_self_intersections_per_face`, timed around the call;
- `admesh --exact` (whole run) when it is installed, for the whole-check ratio.

Counts are printed beside the times (meshcheck's pairs and faces, MeshLib's pairs, pymeshlab's
selected faces) so a fast wrong answer is visible. Results go to `bench/.cache/si-results.json`.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

import numpy as np

from bench import meshes
from bench.measure import run_measured

BENCH = Path(__file__).resolve().parent
REPO = BENCH.parent
CACHE = BENCH / ".cache" / "self-intersections"

PEER_SCRIPT = r"""
import sys, time, json
tool, path = sys.argv[1], sys.argv[2]
if tool == "meshlib":
    import meshlib.mrmeshpy as mr
    mesh = mr.loadMesh(path)
    t0 = time.perf_counter()
    faces = mr.findSelfCollidingTrianglesBS(mr.MeshPart(mesh))
    t = time.perf_counter() - t0
    pairs = mr.findSelfCollidingTriangles(mr.MeshPart(mesh))  # the count, untimed
    print(json.dumps({"seconds": t, "faces": faces.count(), "pairs": len(pairs)}))
elif tool == "pymeshlab":
    import pymeshlab
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(path)
    t0 = time.perf_counter()
    ms.compute_selection_by_self_intersections_per_face()
    t = time.perf_counter() - t0
    print(json.dumps({"seconds": t, "faces": ms.current_mesh().selected_face_number()}))
"""


def build(cache: Path, triangles: int) -> dict[str, Path]:
    """The two meshes (cached by size)."""
    cache.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(20261217)
    out = {}
    nu, nv = meshes.torus_grid_shape(triangles)
    path = cache / f"torus_{triangles}.stl"
    if not path.exists():
        verts, faces = meshes.torus(nu, nv)
        meshes.write_stl(path, verts, meshes.shuffle_faces(faces, rng), "torus, no crossings")
    out["torus (0 crossings)"] = path
    path = cache / f"two_tori_{triangles}.stl"
    if not path.exists():
        nu2, nv2 = meshes.torus_grid_shape(triangles // 2)
        v1, f1 = meshes.torus(nu2, nv2)
        v2 = v1 + np.array([2.5, 0.7, 0.3])  # the second torus cuts through the first
        verts = np.concatenate([v1, v2])
        faces = np.concatenate([f1, f1 + v1.shape[0]])
        meshes.write_stl(path, verts, meshes.shuffle_faces(faces, rng), "two overlapping tori")
    out["two overlapping tori"] = path
    return out


def meshcheck_pass(path: Path, timeout: float) -> dict:
    argv = [sys.executable, "-m", "meshcheck", "check", "--no-cache", "--timings"]
    argv += ["--format", "json", "--exit-zero", str(path)]
    run = run_measured(argv, cwd=REPO, timeout=timeout)
    if run.returncode != 0:
        return {"error": run.stderr[-300:]}
    record = json.loads(run.stdout)["files"][0]
    stats, timings = record["stats"], record.get("timings") or {}
    return {
        "wall": run.wall,
        "rss": run.maxrss_mib,
        "pass": timings.get("self_intersections"),
        "pairs": stats["self_intersections"],
        "faces": stats["self_intersecting_faces"],
    }


def meshcheck_whole(path: Path, timeout: float) -> dict:
    argv = [sys.executable, "-m", "meshcheck", "check", "--no-cache", "--format", "json"]
    argv += ["--exit-zero", str(path)]
    run = run_measured(argv, cwd=REPO, timeout=timeout)
    return _timed(run)


def peer(tool: str, path: Path, timeout: float) -> dict:
    argv = [sys.executable, "-c", PEER_SCRIPT, tool, str(path)]
    run = run_measured(argv, cwd=REPO, timeout=timeout)
    if run.returncode != 0 or run.timed_out:
        return {"error": (run.stderr or "timed out")[-300:]}
    found = json.loads(run.stdout.strip().splitlines()[-1])
    return {"wall": run.wall, "rss": run.maxrss_mib, "pass": found["seconds"], **found}


def admesh(path: Path, timeout: float) -> dict:
    if not shutil.which("admesh"):
        return {"error": "not installed"}
    run = run_measured(["admesh", "--exact", str(path)], cwd=REPO, timeout=timeout)
    return _timed(run)


def _timed(run: object) -> dict:
    if getattr(run, "returncode", None) != 0:
        return {"error": str(getattr(run, "stderr", ""))[-300:]}
    return {"wall": run.wall, "rss": run.maxrss_mib}  # type: ignore[attr-defined]


def best(runs: list[dict], key: str) -> dict:
    good = [r for r in runs if "error" not in r and r.get(key) is not None]
    return min(good, key=lambda r: r[key]) if good else (runs[-1] if runs else {"error": "no run"})


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m bench.self_intersections")
    p.add_argument("--triangles", type=int, default=1_000_000)
    p.add_argument("-n", "--repeat", type=int, default=3)
    p.add_argument("--pymeshlab-repeat", type=int, default=1, help="it takes ~20 s per run")
    p.add_argument("--timeout", type=float, default=600)
    args = p.parse_args(argv)
    cases = build(CACHE, args.triangles)
    results: dict[str, dict[str, dict]] = {}
    for name, path in cases.items():
        runs: dict[str, list[dict]] = {k: [] for k in ("mc", "whole", "meshlib", "pml", "admesh")}
        for k in range(args.repeat):  # interleaved, so load changes hit every tool alike
            runs["mc"].append(meshcheck_pass(path, args.timeout))
            runs["whole"].append(meshcheck_whole(path, args.timeout))
            runs["meshlib"].append(peer("meshlib", path, args.timeout))
            runs["admesh"].append(admesh(path, args.timeout))
            if k < args.pymeshlab_repeat:
                runs["pml"].append(peer("pymeshlab", path, args.timeout))
        results[name] = {
            "meshcheck pass": best(runs["mc"], "pass"),
            "meshcheck whole check": best(runs["whole"], "wall"),
            "MeshLib findSelfCollidingTrianglesBS": best(runs["meshlib"], "pass"),
            "pymeshlab self-intersection filter": best(runs["pml"], "pass"),
            "admesh --exact": best(runs["admesh"], "wall"),
        }
    print(render(results, args.triangles))
    (BENCH / ".cache").mkdir(exist_ok=True)
    (BENCH / ".cache" / "si-results.json").write_text(json.dumps(results, indent=2))
    return 0


def render(results: dict[str, dict[str, dict]], triangles: int) -> str:
    lines = [f"## Self-intersections, {triangles:,} triangles (best of N; seconds, MiB)", ""]
    lines += ["| mesh | tool | pass | process | peak RSS | answer |"]
    lines += ["|---|---|---:|---:|---:|---|"]
    for mesh, tools in results.items():
        for tool, r in tools.items():
            if "error" in r:
                lines.append(f"| {mesh} | {tool} | — | — | — | {r['error'][:60]} |")
                continue
            answer = ", ".join(f"{k} {r[k]:,}" for k in ("pairs", "faces") if k in r)
            passed = f"{r['pass']:.2f}" if r.get("pass") is not None else "—"
            rss = f"{r['rss']:.0f}" if r.get("rss") else "—"
            lines.append(f"| {mesh} | {tool} | {passed} | {r['wall']:.2f} | {rss} | {answer} |")
        mc, ml = tools["meshcheck pass"], tools["MeshLib findSelfCollidingTrianglesBS"]
        pml, whole, ad = (
            tools["pymeshlab self-intersection filter"],
            tools["meshcheck whole check"],
            tools["admesh --exact"],
        )
        ratios = []
        if mc.get("pass") and ml.get("pass"):
            ratios.append(f"pass vs MeshLib {mc['pass'] / ml['pass']:.2f}×")
        if mc.get("pass") and pml.get("pass"):
            ratios.append(f"pass vs pymeshlab {mc['pass'] / pml['pass']:.3f}×")
        if whole.get("wall") and ad.get("wall"):
            ratios.append(f"whole check vs admesh {whole['wall'] / ad['wall']:.2f}×")
        lines.append(f"| {mesh} | ratios | {'; '.join(ratios)} | | | |")
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
