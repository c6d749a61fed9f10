"""A real model at benchmark size, in the face order a real exporter writes (issue 17).

The parametric tori of bench/meshes.py are shuffled on purpose; a real file is not. This
takes the rocker arm of the shared test-model corpus (20k triangles, OBJ) and midpoint-
subdivides it `levels` times, each triangle's four children written in its place, so the
file keeps the model's own locality: 3 levels give 1,285,632 triangles of binary STL.

    python -m bench.real_models [--levels 3] [--source PATH] [--out PATH]

prints the path (re-used when it exists and was made from the same source and levels).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from bench.meshes import write_stl

BENCH = Path(__file__).resolve().parent
CACHE = BENCH / ".cache"
CORPUS = BENCH.parent.parent / "shared" / "corpus"
GENERATOR_VERSION = 1


def find_source(name: str = "rocker-arm.obj") -> Path:
    """The model in the shared corpus (../shared/corpus/common-3d-test-models/...)."""
    for candidate in (CORPUS / "common-3d-test-models" / name, CORPUS / name):
        if candidate.is_file():
            return candidate
    found = sorted(CORPUS.rglob(name)) if CORPUS.is_dir() else []
    if not found:
        raise FileNotFoundError(f"{name} not found under {CORPUS}")
    return found[0]


def read_obj(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (float64) and triangles (0-based) of a plain OBJ (v / f lines; f v/vt/vn ok)."""
    verts: list[list[float]] = []
    faces: list[list[int]] = []
    with path.open() as fh:
        for line in fh:
            parts = line.split()
            if not parts:
                continue
            if parts[0] == "v":
                verts.append([float(x) for x in parts[1:4]])
            elif parts[0] == "f":
                ids = [int(p.split("/")[0]) for p in parts[1:]]
                ids = [i - 1 if i > 0 else len(verts) + i for i in ids]
                faces.extend([ids[0], ids[k], ids[k + 1]] for k in range(1, len(ids) - 1))
    return np.array(verts, dtype=np.float64), np.array(faces, dtype=np.int64)


def subdivide(verts: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One midpoint subdivision: every triangle (a, b, c) becomes four, in its place:
    (a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca). Shared edges share their midpoint."""
    n = faces.shape[0]
    a, b, c = faces[:, 0], faces[:, 1], faces[:, 2]
    half = np.concatenate([np.stack([a, b], 1), np.stack([b, c], 1), np.stack([c, a], 1)])
    key = np.sort(half, axis=1)
    unique, inverse = np.unique(key, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    mids = (verts[unique[:, 0]] + verts[unique[:, 1]]) / 2
    mid_id = inverse + verts.shape[0]
    ab, bc, ca = mid_id[:n], mid_id[n : 2 * n], mid_id[2 * n :]
    children = np.stack(
        [
            np.stack([a, ab, ca], 1),
            np.stack([ab, b, bc], 1),
            np.stack([ca, bc, c], 1),
            np.stack([ab, bc, ca], 1),
        ],
        axis=1,
    ).reshape(-1, 3)
    return np.concatenate([verts, mids]), children


def rocker_arm(levels: int = 3, source: Path | None = None, out: Path | None = None) -> Path:
    """The subdivided rocker arm as binary STL (cached in bench/.cache)."""
    src = source or find_source()
    path = out or CACHE / f"rocker_arm_x{4**levels}.stl"
    manifest = path.with_suffix(".json")
    want = {"generator": GENERATOR_VERSION, "source": str(src), "levels": levels}
    if path.is_file() and manifest.is_file() and json.loads(manifest.read_text()) == want:
        return path
    verts, faces = read_obj(src)
    for _ in range(levels):
        verts, faces = subdivide(verts, faces)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_stl(path, verts, faces, f"rocker-arm subdivided x{4**levels}, file order")
    manifest.write_text(json.dumps({**want, "triangles": int(faces.shape[0])}))
    return path


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(prog="python -m bench.real_models", description=__doc__)
    p.add_argument("--levels", type=int, default=3)
    p.add_argument("--source", type=Path, default=None)
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args(argv)
    print(rocker_arm(args.levels, args.source, args.out))


if __name__ == "__main__":
    main()
