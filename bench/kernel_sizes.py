"""Where the compiled kernels beat the numpy path: each job timed on tori of growing size.

    python -m bench.kernel_sizes [--paths numpy,c] [--sizes 100,300,1k,...]

prints, per job and triangle count, the best-of-N time of each path in microseconds; the size
from which a compiled path wins every job is what `meshcheck.core.kernels.MIN_ELEMENTS_C`
is set from (the weld is timed per corner row, the others per triangle).
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

import numpy as np

from bench.meshes import parse_size, torus
from meshcheck.core import geometry, kernels, topology, weld
from meshcheck.core.locality import spatial_order


def _best(fn: Callable[[], object], repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def jobs(triangles: int) -> dict[str, Callable[[], object]]:
    """The kernel-backed jobs on a torus of about `triangles` triangles (shuffled)."""
    m = max(3, int(np.sqrt(triangles / 2)))
    verts, faces = torus(m, max(3, triangles // (2 * m)))
    faces = faces[np.random.default_rng(1).permutation(len(faces))]
    soup = verts[faces.reshape(-1)]  # an STL's corners
    used = np.ones(len(verts), dtype=bool)
    edges = topology._edge_table(faces, len(verts))
    a, b = edges.h1 // 3, edges.h2 // 3
    return {
        "weld": lambda: weld.exact_groups(soup),
        "edge_table": lambda: topology._edge_table(faces, len(verts)),
        "components": lambda: topology._components(len(faces), a, b),
        "topology": lambda: topology.build(faces, len(verts)),
        "geometry": lambda: geometry.measure(verts, faces, used),
        "spatial_order": lambda: spatial_order(verts, faces),
    }


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(prog="python -m bench.kernel_sizes", description=__doc__)
    p.add_argument("--paths", default="numpy,c")
    p.add_argument("--sizes", default="100,300,1k,3k,10k,30k,100k,1M")
    p.add_argument("-n", "--repeat", type=int, default=5)
    args = p.parse_args(argv)
    paths = [x for x in args.paths.split(",") if x]
    saved = os.environ.get("MESHCHECK_KERNELS")
    try:
        print(f"{'job':<14}{'triangles':>10}" + "".join(f"{x + ' µs':>14}" for x in paths))
        for size in (parse_size(s) for s in args.sizes.split(",")):
            for name, job in jobs(size).items():
                row = []
                for path in paths:
                    os.environ["MESHCHECK_KERNELS"] = path
                    if path != "numpy" and not kernels.wanted(1):
                        row.append(float("nan"))
                        continue
                    job()  # warm: first calls load or compile
                    row.append(_best(job, args.repeat) * 1e6)
                print(f"{name:<14}{size:>10}" + "".join(f"{t:>14.0f}" for t in row))
    finally:
        if saved is None:
            os.environ.pop("MESHCHECK_KERNELS", None)
        else:
            os.environ["MESHCHECK_KERNELS"] = saved


if __name__ == "__main__":
    main()
