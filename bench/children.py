"""Peer pipelines run as child processes, each printing one JSON line of answers.

Each peer runs in its own fresh interpreter so that the harness measures whole-process wall time
and peak RSS exactly as a user calling that library from a script would pay them (interpreter
start, imports, load, analysis). The script is run by path (`python bench/children.py TOOL PATH`)
and imports nothing from `bench`, so it works with any interpreter that has the peer installed.

PATH may be a file or a folder; for a folder every `*.stl` in it is analysed in one process and
the answers are keyed by file name. The last stdout line is the JSON document; `_t` holds the
child's own split of its time (import, then load+analysis) in seconds.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

Answers = dict[str, Any]


def trimesh_pipeline() -> Callable[[str], Answers]:
    """trimesh as most scripts use it: load with processing (merges vertices), then ask."""
    import trimesh

    def run(path: str) -> Answers:
        mesh = trimesh.load(path, process=True)
        return {
            "closed": bool(mesh.is_watertight),
            "winding_consistent": bool(mesh.is_winding_consistent),
            "euler": int(mesh.euler_number),
            "components": int(mesh.body_count),
            "volume": float(mesh.volume),
            "triangles": len(mesh.faces),
            "vertices": len(mesh.vertices),
        }

    return run


def pymeshlab_pipeline() -> Callable[[str], Answers]:
    """MeshLab's topological measures after welding exact duplicate vertices."""
    import pymeshlab

    def run(path: str) -> Answers:
        ms = pymeshlab.MeshSet()
        ms.load_new_mesh(path)
        ms.meshing_remove_duplicate_vertices()
        m = ms.get_topological_measures()
        v = int(m["vertices_number"]) - int(m["unreferenced_vertices"])
        return {
            "closed": bool(m["boundary_edges"] == 0 and m["is_mesh_two_manifold"]),
            "euler": v - int(m["edges_number"]) + int(m["faces_number"]),
            "components": int(m["connected_components_number"]),
            "genus": int(m["genus"]),
            "holes": int(m["number_holes"]),
            "triangles": int(m["faces_number"]),
            "vertices": v,
        }

    return run


def open3d_pipeline() -> Callable[[str], Answers]:
    """Open3D's mesh queries after merging duplicated vertices."""
    import numpy as np
    import open3d as o3d

    def run(path: str) -> Answers:
        mesh = o3d.io.read_triangle_mesh(path)
        mesh.remove_duplicated_vertices()
        mesh.remove_unreferenced_vertices()
        clusters, _, _ = mesh.cluster_connected_triangles()
        return {
            "closed": bool(mesh.is_watertight()),
            "euler": int(mesh.euler_poincare_characteristic()),
            "components": len(np.unique(np.asarray(clusters))),
            "volume": float(mesh.get_volume()) if mesh.is_watertight() else None,
            "triangles": len(mesh.triangles),
            "vertices": len(mesh.vertices),
        }

    return run


PIPELINES: dict[str, Callable[[], Callable[[str], Answers]]] = {
    "trimesh": trimesh_pipeline,
    "pymeshlab": pymeshlab_pipeline,
    "open3d": open3d_pipeline,
}


def main(argv: list[str]) -> int:
    if len(argv) != 2 or argv[0] not in PIPELINES:
        print(f"usage: children.py {{{','.join(PIPELINES)}}} PATH", file=sys.stderr)
        return 2
    name, target = argv
    t0 = time.perf_counter()
    run = PIPELINES[name]()
    t1 = time.perf_counter()
    root = Path(target)
    if root.is_dir():
        files: dict[str, Answers] = {}
        for p in sorted(root.glob("*.stl")):
            try:
                files[p.name] = run(str(p))
            except Exception as exc:  # one bad file must not hide the others
                files[p.name] = {"error": f"{type(exc).__name__}: {exc}"}
        out: Answers = {"files": files}
    else:
        out = run(target)
    out["_t"] = {"import": t1 - t0, "work": time.perf_counter() - t1}
    sys.stdout.write("\n" + json.dumps(out) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
