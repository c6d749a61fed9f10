"""`python -m bench.containers`: reading 3MF and GLB against trimesh, and against the STL check
of the same mesh.

One 1M-triangle torus written three ways (binary STL, a one-object 3MF, a GLB). Each run is
its own process, best of N, interleaved: `meshcheck check --format json` on each file (whole
check, and its `read` stage from `--timings`), and trimesh's loader (`trimesh.load(...,
process=False)`, load only). Results go to `bench/.cache/containers-results.json`.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from bench import meshes
from bench.measure import run_measured

BENCH = Path(__file__).resolve().parent
REPO = BENCH.parent
CACHE = BENCH / ".cache" / "containers"

TRIMESH = r"""
import sys, time, json
import trimesh
t0 = time.perf_counter()
loaded = trimesh.load(sys.argv[1], process=False, force="mesh")
print(json.dumps({"seconds": time.perf_counter() - t0, "faces": int(len(loaded.faces))}))
"""

#: lib3mf (the 3MF Consortium's reference reader) reading the file and handing over the
#: vertex and triangle lists, as a checker needs them
LIB3MF = r"""
import sys, time, json
import lib3mf
t0 = time.perf_counter()
model = lib3mf.get_wrapper().CreateModel()
model.QueryReader("3mf").ReadFromFile(sys.argv[1])
meshes = model.GetMeshObjects()
faces = 0
while meshes.MoveNext():
    mesh = meshes.GetCurrentMeshObject()
    vertices, triangles = mesh.GetVertices(), mesh.GetTriangleIndices()
    faces += len(triangles)
print(json.dumps({"seconds": time.perf_counter() - t0, "faces": faces}))
"""


def build(triangles: int) -> dict[str, Path]:

    sys.path.insert(0, str(REPO))
    from scripts.make_fixtures import glb_bytes, threemf_bytes

    CACHE.mkdir(parents=True, exist_ok=True)
    v, f = meshes.torus(*meshes.torus_grid_shape(triangles))
    paths = {k: CACHE / f"torus_{triangles}.{k}" for k in ("stl", "3mf", "glb")}
    if not paths["stl"].exists():
        meshes.write_stl(paths["stl"], v, f, "torus")
    if not paths["3mf"].exists():
        ns = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"
        verts = "".join(f'<vertex x="{x:.6f}" y="{y:.6f}" z="{z:.6f}"/>' for x, y, z in v.tolist())
        tris = "".join(f'<triangle v1="{a}" v2="{b}" v3="{c}"/>' for a, b, c in f.tolist())
        model = (
            f'<model unit="millimeter" xmlns="{ns}"><resources><object id="1" type="model">'
            f"<mesh><vertices>{verts}</vertices><triangles>{tris}</triangles></mesh></object>"
            '</resources><build><item objectid="1"/></build></model>'
        )
        paths["3mf"].write_bytes(threemf_bytes(model))
    if not paths["glb"].exists():
        pos, idx = v.astype("<f4"), f.astype("<u4").reshape(-1)
        blob = pos.tobytes() + idx.tobytes()
        doc = {
            "asset": {"version": "2.0"},
            "scenes": [{"nodes": [0]}],
            "nodes": [{"mesh": 0}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
            "accessors": [
                {"bufferView": 0, "componentType": 5126, "count": len(pos), "type": "VEC3"},
                {"bufferView": 1, "componentType": 5125, "count": len(idx), "type": "SCALAR"},
            ],
            "bufferViews": [
                {"buffer": 0, "byteOffset": 0, "byteLength": pos.nbytes},
                {"buffer": 0, "byteOffset": pos.nbytes, "byteLength": idx.nbytes},
            ],
            "buffers": [{"byteLength": len(blob)}],
        }
        paths["glb"].write_bytes(glb_bytes(doc, blob))
    return paths


def meshcheck_run(path: Path) -> dict:
    argv = [sys.executable, "-m", "meshcheck", "check", "--no-cache", "--timings"]
    run = run_measured([*argv, "--format", "json", "--exit-zero", str(path)], cwd=REPO, timeout=600)
    if run.returncode != 0:
        return {"error": run.stderr[-300:]}
    record = json.loads(run.stdout)["files"][0]
    return {"wall": run.wall, "rss": run.maxrss_mib, "read": record["timings"]["read"]}


def trimesh_run(path: Path, script: str = TRIMESH) -> dict:
    run = run_measured([sys.executable, "-c", script, str(path)], cwd=REPO, timeout=600)
    if run.returncode != 0:
        return {"error": run.stderr[-300:]}
    found = json.loads(run.stdout.strip().splitlines()[-1])
    return {"wall": run.wall, "rss": run.maxrss_mib, "read": found["seconds"]}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m bench.containers")
    p.add_argument("--triangles", type=int, default=1_000_000)
    p.add_argument("-n", "--repeat", type=int, default=3)
    args = p.parse_args(argv)
    paths = build(args.triangles)
    runs: dict[str, list[dict]] = {}
    for _ in range(args.repeat):
        for kind, path in paths.items():
            runs.setdefault(f"meshcheck {kind}", []).append(meshcheck_run(path))
            if kind != "stl":
                runs.setdefault(f"trimesh {kind}", []).append(trimesh_run(path))
            if kind == "3mf":
                runs.setdefault("lib3mf 3mf", []).append(trimesh_run(path, LIB3MF))
    best = {
        k: min((r for r in v if "error" not in r), key=lambda r: r["wall"], default=v[-1])
        for k, v in runs.items()
    }
    lines = [f"## Containers, {args.triangles:,} triangles (best of {args.repeat}; s, MiB)", ""]
    lines += ["| run | read | process | peak RSS |", "|---|---:|---:|---:|"]
    for name, r in best.items():
        if "error" in r:
            lines.append(f"| {name} | — | — | {r['error'][:50]} |")
        else:
            lines.append(f"| {name} | {r['read']:.2f} | {r['wall']:.2f} | {r['rss']:.0f} |")
    stl = best.get("meshcheck stl", {}).get("wall")
    for kind in ("3mf", "glb"):
        mine, theirs = best.get(f"meshcheck {kind}", {}), best.get(f"trimesh {kind}", {})
        if "read" in mine and "read" in theirs and stl:
            lines.append(
                f"| {kind} ratios | read vs trimesh {mine['read'] / theirs['read']:.2f}× | "
                f"check vs STL check {mine['wall'] / stl:.2f}× | |"
            )
    mine, ref = best.get("meshcheck 3mf", {}), best.get("lib3mf 3mf", {})
    if "read" in mine and "read" in ref:
        lines.append(f"| 3mf vs lib3mf | read {mine['read'] / ref['read']:.2f}× | | |")
    print("\n".join(lines))
    (BENCH / ".cache" / "containers-results.json").write_text(json.dumps(best, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
