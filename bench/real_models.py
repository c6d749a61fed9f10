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
from dataclasses import asdict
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
    if source is None and out is None:  # the bench's own copy, shared with `python -m bench`
        return real_cases(CACHE, f"rocker-arm:{levels}")[0].path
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


#: the real models of `python -m bench` (`--real`): name:levels; "rocker-arm:3" is the closed
#: genus-1 model at 1.29M triangles, ":4" at 5.1M; the Stanford bunny is a scan (open, holes)
#: at 1.11M
DEFAULT_REAL = "rocker-arm:3,rocker-arm:4,stanford-bunny:2"


def real_cases(cache: Path, specs: str, log=print) -> list:
    """The real models as bench cases (binary STL, file order), each with the facts its
    construction guarantees: the float32 weld and edge count of the written soup, the
    components of the source (subdivision keeps them), genus and volume from those."""
    from bench.meshes import MeshFile, expected_for

    out = []
    for spec in (s.strip() for s in specs.split(",") if s.strip()):
        name, _, levels_text = spec.partition(":")
        levels = int(levels_text or 3)
        try:
            source = find_source(f"{name}.obj")
        except FileNotFoundError as missing:
            log(f"  skipping real model {spec}: {missing}")
            continue
        path = cache / f"{name.replace('-', '_')}_x{4**levels}.stl"
        manifest = path.with_suffix(".json")
        want = {"generator": GENERATOR_VERSION, "source": str(source), "levels": levels}
        data = json.loads(manifest.read_text()) if manifest.is_file() else {}
        if not path.is_file() or {k: data.get(k) for k in want} != want or "expected" not in data:
            log(f"  generating {name} subdivided {levels}x -> {path.name}")
            verts, faces = read_obj(source)
            components = _components(verts, faces)
            for _ in range(levels):
                verts, faces = subdivide(verts, faces)
            write_stl(path, verts, faces, f"{name} subdivided x{4**levels}, file order")
            exp = expected_for(verts, faces, components=components, kind=name)
            data = {**want, "triangles": int(faces.shape[0]), "expected": asdict(exp)}
            manifest.write_text(json.dumps(data))
        from bench.meshes import Expected

        expected = Expected(**data["expected"])
        label = f"{name} {_size(expected.triangles)}"
        out.append(MeshFile(path=path, fmt="stl", label=label, expected=expected))
    return out


def _size(n: int) -> str:
    return f"{n / 1e6:.2f}M" if n >= 1_000_000 else f"{n / 1e3:.0f}k"


def _components(verts: np.ndarray, faces: np.ndarray) -> int:
    """Edge-connected components of the float32-welded source (scipy, an implementation
    independent of meshcheck's)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    corners = verts.astype("<f4")[faces].reshape(-1, 3)
    _, ids = np.unique(corners, axis=0, return_inverse=True)
    ids = ids.reshape(-1, 3)
    n_v = int(ids.max()) + 1
    edges = np.concatenate([ids[:, [0, 1]], ids[:, [1, 2]], ids[:, [2, 0]]])
    key = np.minimum(edges[:, 0], edges[:, 1]) * n_v + np.maximum(edges[:, 0], edges[:, 1])
    _, edge_id = np.unique(key, return_inverse=True)
    f = faces.shape[0]
    face_of = np.tile(np.arange(f), 3)
    graph = coo_matrix(
        (np.ones(3 * f), (face_of, f + edge_id.reshape(-1))), shape=(f + edge_id.max() + 1,) * 2
    )
    _, labels = connected_components(graph, directed=False)
    return int(np.unique(labels[:f]).size)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(prog="python -m bench.real_models", description=__doc__)
    p.add_argument("--levels", type=int, default=3)
    p.add_argument("--source", type=Path, default=None)
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args(argv)
    print(rocker_arm(args.levels, args.source, args.out))


if __name__ == "__main__":
    main()
