"""Deterministic benchmark meshes whose topology is known by construction.

A benchmark of a validator is only useful if we know the right answer: every mesh here is built
from a parametric grid (torus, UV sphere), so its Euler characteristic, component count and
closedness are known without trusting any tool. Faces are shuffled with a fixed seed so that no
tool profits from the grid's memory locality, the way real exported files do not either.

Files are written with plain numpy (one structured array, one `tofile`), never with trimesh, so
the inputs do not depend on any peer under test. A small JSON manifest beside each file records
what the construction guarantees; a file is regenerated when it or its manifest is missing or was
written by another generator version.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

GENERATOR_VERSION = 2
SEED = 20240611
TORUS_MAJOR = 3.0
TORUS_MINOR = 1.0

# Binary STL: 80-byte header, uint32 count, then 50-byte records (normal, 3 vertices, attribute).
STL_RECORD = np.dtype([("normal", "<f4", (3,)), ("vertices", "<f4", (3, 3)), ("attr", "<u2")])
# Binary PLY face record for `property list uchar int vertex_indices` with triangles only.
PLY_FACE = np.dtype([("count", "u1"), ("indices", "<i4", (3,))])
assert STL_RECORD.itemsize == 50 and PLY_FACE.itemsize == 13

SIZE_SUFFIXES = {"k": 1_000, "m": 1_000_000}


@dataclass(frozen=True)
class Expected:
    """What the construction guarantees about a mesh file (after an exact weld for STL)."""

    triangles: int
    vertices: int
    edges: int
    euler: int
    components: int
    closed: bool
    genus: int | None  # total genus of a closed mesh; None when open
    volume: float | None  # enclosed volume (float64 sum over the float32 coordinates as written)
    kind: str


@dataclass(frozen=True)
class MeshFile:
    """A generated file on disk and what it must be found to be."""

    path: Path
    fmt: str  # "stl" or "ply"
    label: str  # e.g. "torus 1M"
    expected: Expected


def parse_size(text: str) -> int:
    """'10k' -> 10000, '1M' -> 1000000, '2500' -> 2500."""
    text = text.strip().lower().replace("_", "")
    mult = SIZE_SUFFIXES.get(text[-1:], 1)
    digits = text[:-1] if text[-1:] in SIZE_SUFFIXES else text
    return int(float(digits) * mult)


def size_label(n: int) -> str:
    """10000 -> '10k', 1000000 -> '1M' (inverse of parse_size for round numbers)."""
    if n % 1_000_000 == 0:
        return f"{n // 1_000_000}M"
    if n % 1_000 == 0:
        return f"{n // 1_000}k"
    return str(n)


# --------------------------------------------------------------------------------------------
# Construction


def torus_grid_shape(triangles: int) -> tuple[int, int]:
    """Grid (nu around the major circle, nv around the tube) with 2*nu*nv == triangles.

    With R/r = 3 quads are roughly square when nu ≈ 3 nv; among the exact factorisations we take
    the tube count nearest to that, so 10k, 100k, 1M, 4M and 10M are all hit exactly.
    """
    if triangles % 2 or triangles < 18:
        raise ValueError(f"a torus grid needs an even triangle count >= 18, got {triangles}")
    quads = triangles // 2
    target = math.sqrt(quads / 3)
    best: tuple[float, int] | None = None
    for nv in range(3, math.isqrt(quads) + 1):
        if quads % nv == 0 and quads // nv >= 3:
            score = abs(math.log(nv / target))
            if best is None or score < best[0]:
                best = (score, nv)
    if best is None:
        raise ValueError(f"no torus grid with {triangles} triangles")
    nv = best[1]
    return quads // nv, nv


def torus(nu: int, nv: int, major: float = TORUS_MAJOR, minor: float = TORUS_MINOR):
    """Closed genus-1 grid torus: nu*nv vertices, 2*nu*nv outward-facing triangles."""
    u = np.arange(nu) * (2 * np.pi / nu)
    v = np.arange(nv) * (2 * np.pi / nv)
    cu, su = np.cos(u)[:, None], np.sin(u)[:, None]
    cv, sv = np.cos(v)[None, :], np.sin(v)[None, :]
    ring = major + minor * cv
    verts = np.stack(
        np.broadcast_arrays(ring * cu, ring * su, minor * sv * np.ones_like(cu)), axis=-1
    ).reshape(-1, 3)
    i = np.arange(nu)[:, None]
    j = np.arange(nv)[None, :]
    i1, j1 = (i + 1) % nu, (j + 1) % nv
    a, b, c, d = i * nv + j, i1 * nv + j, i1 * nv + j1, i * nv + j1
    # (a, b, c): d/du x d/dv points away from the tube axis, so these face outward.
    faces = np.concatenate(
        [np.stack(np.broadcast_arrays(a, b, c), -1), np.stack(np.broadcast_arrays(a, c, d), -1)],
        axis=0,
    ).reshape(-1, 3)
    return verts, faces.astype(np.int64)


def uv_sphere(nlon: int, nlat: int, radius: float = 1.0):
    """Closed genus-0 UV sphere: 2 poles + (nlat-1) rings; 2*nlon*(nlat-1) triangles."""
    theta = np.arange(1, nlat) * (np.pi / nlat)
    phi = np.arange(nlon) * (2 * np.pi / nlon)
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    ring = np.stack(
        np.broadcast_arrays(st * np.cos(phi), st * np.sin(phi), ct * np.ones_like(phi)), -1
    ).reshape(-1, 3)
    verts = np.concatenate([[[0.0, 0.0, 1.0]], ring, [[0.0, 0.0, -1.0]]]) * radius
    south = len(verts) - 1
    k = np.arange(nlon)
    k1 = (k + 1) % nlon
    top = np.stack([np.zeros_like(k), 1 + k, 1 + k1], -1)
    r = np.arange(nlat - 2)[:, None]
    p, q = 1 + r * nlon + k, 1 + r * nlon + k1
    p2, q2 = p + nlon, q + nlon
    mid = np.concatenate(
        [np.stack(np.broadcast_arrays(p, p2, q2), -1), np.stack(np.broadcast_arrays(p, q2, q), -1)]
    ).reshape(-1, 3)
    last = 1 + (nlat - 2) * nlon
    bottom = np.stack([np.full_like(k, south), last + k1, last + k], -1)
    faces = np.concatenate([top, mid, bottom]).astype(np.int64)
    return orient_outward(verts, faces)


def signed_volume(verts: np.ndarray, faces: np.ndarray) -> float:
    """Enclosed volume by the divergence theorem (positive for outward-facing triangles)."""
    v = verts.astype(np.float64)[faces]
    return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)


def orient_outward(verts: np.ndarray, faces: np.ndarray):
    """Flip every face if the closed surface came out inward-facing."""
    if signed_volume(verts, faces) < 0:
        faces = faces[:, ::-1].copy()
    return verts, faces


def combinatorics(verts: np.ndarray, faces: np.ndarray) -> tuple[int, int, bool]:
    """(V, E, closed) of the soup after an exact float32 weld, as a validator must see it."""
    corners = verts.astype("<f4")[faces].reshape(-1, 3)
    _, ids = np.unique(corners, axis=0, return_inverse=True)
    ids = ids.reshape(-1, 3).astype(np.int64)
    n_v = int(ids.max()) + 1
    half = np.stack([ids, np.roll(ids, -1, axis=1)], -1).reshape(-1, 2)
    keys = np.minimum(half[:, 0], half[:, 1]) * n_v + np.maximum(half[:, 0], half[:, 1])
    _, mult = np.unique(keys, return_counts=True)
    return n_v, int(mult.size), bool(np.all(mult == 2))


def expected_for(verts, faces, *, components: int, kind: str, count: bool = True) -> Expected:
    """Expected facts; `count=False` trusts the construction (used for the big tori)."""
    f = len(faces)
    if count:
        n_v, n_e, closed = combinatorics(verts, faces)
    else:  # a closed triangulation: 3F = 2E, V from the grid
        n_v, n_e, closed = len(verts), 3 * f // 2, True
    chi = n_v - n_e + f
    genus = (2 * components - chi) // 2 if closed else None
    vol = signed_volume(verts.astype("<f4"), faces) if closed else None
    return Expected(f, n_v, n_e, chi, components, closed, genus, vol, kind)


def shuffle_faces(faces: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Random face order and a random rotation of each triangle's corners (winding kept)."""
    faces = faces[rng.permutation(len(faces))]
    shift = rng.integers(0, 3, size=len(faces))
    cols = (np.arange(3)[None, :] + shift[:, None]) % 3
    return np.take_along_axis(faces, cols, axis=1)


# --------------------------------------------------------------------------------------------
# Writers


def write_stl(path: Path, verts: np.ndarray, faces: np.ndarray, header: str) -> None:
    """Binary STL with unit facet normals, written as one 50-byte-record array."""
    rec = np.zeros(len(faces), dtype=STL_RECORD)
    tri = verts.astype("<f4")[faces]
    rec["vertices"] = tri
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]).astype(np.float64)
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    rec["normal"] = np.divide(n, norm, out=np.zeros_like(n), where=norm > 0)
    head = header.encode("ascii")[:80].ljust(80, b" ")
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("wb") as fh:
        fh.write(head)
        fh.write(np.uint32(len(faces)).astype("<u4").tobytes())
        rec.tofile(fh)
    tmp.replace(path)


def write_ply(path: Path, verts: np.ndarray, faces: np.ndarray, comment: str) -> None:
    """Binary little-endian PLY: float32 x,y,z and `list uchar int` triangles."""
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        f"comment {comment}\n"
        f"element vertex {len(verts)}\n"
        "property float x\nproperty float y\nproperty float z\n"
        f"element face {len(faces)}\n"
        "property list uchar int vertex_indices\nend_header\n"
    )
    frec = np.empty(len(faces), dtype=PLY_FACE)
    frec["count"] = 3
    frec["indices"] = faces
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("wb") as fh:
        fh.write(header.encode("ascii"))
        np.ascontiguousarray(verts, dtype="<f4").tofile(fh)
        frec.tofile(fh)
    tmp.replace(path)


def _manifest_ok(manifest: Path, files: list[Path]) -> dict | None:
    if not manifest.is_file() or not all(f.is_file() for f in files):
        return None
    try:
        data = json.loads(manifest.read_text())
    except (OSError, ValueError):
        return None
    if data.get("generator") != GENERATOR_VERSION:
        return None
    sizes = data.get("sizes", {})
    if any(sizes.get(f.name) != f.stat().st_size for f in files):
        return None
    return data


# --------------------------------------------------------------------------------------------
# Cases


def torus_case(cache: Path, triangles: int, formats: tuple[str, ...], log=print) -> list[MeshFile]:
    """The shuffled grid torus with `triangles` faces, in each requested format."""
    cache.mkdir(parents=True, exist_ok=True)
    label = size_label(triangles)
    stem = cache / f"torus_{label}"
    files = [stem.with_suffix(f".{fmt}") for fmt in formats]
    manifest = stem.with_suffix(".json")
    data = _manifest_ok(manifest, files)
    if data is None:
        nu, nv = torus_grid_shape(triangles)
        log(f"  generating torus {label} ({nu}x{nv} grid) -> {stem.name}.{{{','.join(formats)}}}")
        verts, faces = torus(nu, nv)
        faces = shuffle_faces(faces, np.random.default_rng([SEED, triangles]))
        exp = expected_for(verts, faces, components=1, kind="torus", count=triangles <= 10_000)
        if exp.euler != 0 or not exp.closed:  # guards the construction on the small case
            raise AssertionError(f"torus construction broken: {exp}")
        header = f"meshcheck bench torus {label} genus 1 seed {SEED}"
        for fmt, path in zip(formats, files, strict=True):
            (write_stl if fmt == "stl" else write_ply)(path, verts, faces, header)
        data = {
            "generator": GENERATOR_VERSION,
            "grid": [nu, nv],
            "expected": asdict(exp),
            "sizes": {f.name: f.stat().st_size for f in files},
        }
        manifest.write_text(json.dumps(data, indent=1))
    exp = Expected(**data["expected"])
    return [
        MeshFile(path, fmt, f"torus {label}", exp) for fmt, path in zip(formats, files, strict=True)
    ]


def _small_meshes(count: int, rng: np.random.Generator) -> Iterator[tuple[str, Expected, tuple]]:
    """(name stem, expected, (verts, faces)) for the batch folder; every mesh ≤ 1000 triangles."""
    kinds = ["sphere", "torus", "sphere-cap-hole", "torus-holes", "sphere+torus"]
    weights = [0.30, 0.30, 0.15, 0.15, 0.10]
    for idx in range(count):
        kind = kinds[int(rng.choice(len(kinds), p=weights))]
        if kind.startswith("sphere"):
            while True:
                nlon, nlat = int(rng.integers(6, 33)), int(rng.integers(4, 21))
                if 2 * nlon * (nlat - 1) <= (500 if kind == "sphere+torus" else 1000):
                    break
            verts, faces = uv_sphere(nlon, nlat, radius=float(rng.uniform(0.5, 2.0)))
        if kind in ("torus", "torus-holes", "sphere+torus"):
            while True:
                nu, nv = int(rng.integers(9, 41)), int(rng.integers(3, 17))
                if 2 * nu * nv <= (480 if kind == "sphere+torus" else 1000):
                    break
            tv, tf = torus(nu, nv, major=float(rng.uniform(2.0, 4.0)), minor=1.0)
            if kind == "sphere+torus":  # two bodies, far apart
                tf = tf + len(verts)
                verts = np.concatenate([verts, tv + np.array([10.0, 0.0, 0.0])])
                faces = np.concatenate([faces, tf])
            else:
                verts, faces = tv, tf
        components = 2 if kind == "sphere+torus" else 1
        if kind == "sphere-cap-hole":  # drop the north-pole fan: one hole
            faces = faces[~np.any(faces == 0, axis=1)]
        elif kind == "torus-holes":  # drop 1-3 separated quads: that many holes
            holes = int(rng.integers(1, 4))
            quads = [(h * (nu // 3)) * nv for h in range(holes)]  # quad (i, j=0), i spread out
            drop = np.zeros(len(faces), dtype=bool)
            for q in quads:
                drop[q] = drop[nu * nv + q] = True  # both triangles of that quad
            faces = faces[~drop]
        faces = shuffle_faces(faces, rng)
        exp = expected_for(verts, faces, components=components, kind=kind)
        yield f"{idx:04d}_{kind.replace('+', '_')}", exp, (verts, faces)


def batch_case(cache: Path, count: int, log=print) -> tuple[Path, dict[str, Expected]]:
    """A folder of `count` small binary STLs (closed spheres/tori, open ones, two-body files)."""
    folder = cache / f"batch_{count}"
    manifest = cache / f"batch_{count}.json"
    data = None
    if manifest.is_file():
        try:
            data = json.loads(manifest.read_text())
        except ValueError:
            data = None
    if (
        data is None
        or data.get("generator") != GENERATOR_VERSION
        or not folder.is_dir()
        or sorted(p.name for p in folder.iterdir()) != sorted(data["files"])
    ):
        log(f"  generating {count} small meshes -> {folder.name}/")
        folder.mkdir(parents=True, exist_ok=True)
        for old in folder.iterdir():
            old.unlink()
        files: dict[str, dict] = {}
        for stem, exp, (verts, faces) in _small_meshes(count, np.random.default_rng([SEED, 7])):
            name = f"{stem}.stl"
            write_stl(folder / name, verts, faces, f"meshcheck bench {exp.kind}")
            files[name] = asdict(exp)
        data = {"generator": GENERATOR_VERSION, "files": files}
        manifest.write_text(json.dumps(data, indent=0))
    return folder, {name: Expected(**e) for name, e in data["files"].items()}
