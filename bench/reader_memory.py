"""`python -m bench.reader_memory`: peak memory of each reader per byte of input file.

Why: a reader that needs many bytes per input byte turns a big upload into an OOM kill. For
each format and layout a torus grid of about `--triangles` triangles is written (numpy only),
then read by `meshcheck.io.load` in a fresh interpreter; the reported number is that child's
peak resident set (VmHWM, Linux) less the same interpreter's peak after importing the reader,
divided by the file size. The target is at most 20 bytes per input byte for every reader.
Prints a Markdown table (machine and date included) for docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

TARGET = 20.0

PROBE = """
import sys
from meshcheck.io import load
import meshcheck.io.{module}

def high_water():  # VmHWM, not ru_maxrss: that one keeps the parent's peak across exec
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1])

before = high_water()
mesh = load(sys.argv[1])
print(before, high_water())
"""


def torus(triangles: int) -> tuple[np.ndarray, np.ndarray]:
    n = max(8, int((triangles / 2) ** 0.5))
    u, v = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    theta, phi = 2 * np.pi * u / n, 2 * np.pi * v / n
    ring = 3 + np.cos(phi)
    points = np.stack([ring * np.cos(theta), ring * np.sin(theta), np.sin(phi)], -1)

    def at(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return (a % n) * n + (b % n)

    a, b, c, d = at(u, v), at(u + 1, v), at(u + 1, v + 1), at(u, v + 1)
    faces = np.concatenate([np.stack([a, b, c], -1), np.stack([a, c, d], -1)]).reshape(-1, 3)
    return points.reshape(-1, 3), faces


def write_all(folder: Path, triangles: int) -> dict[str, Path]:
    v, f = torus(triangles)
    out: dict[str, Path] = {}
    tri = v[f].astype("<f4")
    records = np.zeros(len(f), dtype=[("n", "<f4", 3), ("c", "<f4", (3, 3)), ("a", "<u2")])
    records["c"] = tri
    path = folder / "binary.stl"
    path.write_bytes(b"\0" * 80 + struct.pack("<I", len(f)) + records.tobytes())
    out["STL binary"] = path
    lines = ["solid t"]
    for t in tri.astype(float):
        lines += ["facet normal 0 0 0", "outer loop"]
        lines += [f"vertex {x:.7g} {y:.7g} {z:.7g}" for x, y, z in t]
        lines += ["endloop", "endfacet"]
    path = folder / "ascii.stl"
    path.write_text("\n".join([*lines, "endsolid t"]) + "\n")
    out["STL ascii"] = path
    vtext = "".join(f"v {x:.9g} {y:.9g} {z:.9g}\n" for x, y, z in v)
    path = folder / "plain.obj"
    path.write_text(vtext + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in f))
    out["OBJ v + f"] = path
    path = folder / "textured.obj"
    extra = "".join("vt 0.25 0.5\nvn 0 0 1\n" for _ in range(len(v)))
    faces = "".join(
        f"f {a + 1}/{a + 1}/{a + 1} {b + 1}/{b + 1}/{b + 1} {c + 1}/{c + 1}/{c + 1}\n"
        for a, b, c in f
    )
    path.write_text(vtext + extra + faces)
    out["OBJ v/vt/vn"] = path
    head = f"ply\nformat {{}} 1.0\nelement vertex {len(v)}\nproperty float x\nproperty float y\n"
    head += f"property float z\nelement face {len(f)}\nproperty list uchar int vertex_indices\n"
    head += "end_header\n"
    path = folder / "ascii.ply"
    body = "".join(f"{x:.7g} {y:.7g} {z:.7g}\n" for x, y, z in v)
    body += "".join(f"3 {a} {b} {c}\n" for a, b, c in f)
    path.write_text(head.format("ascii") + body)
    out["PLY ascii"] = path
    path = folder / "binary.ply"
    rec = np.zeros(len(f), dtype=[("n", "u1"), ("i", "<i4", 3)])
    rec["n"], rec["i"] = 3, f
    data = head.format("binary_little_endian").encode() + v.astype("<f4").tobytes() + rec.tobytes()
    path.write_bytes(data)
    out["PLY binary"] = path
    path = folder / "mesh.off"
    body = f"OFF\n{len(v)} {len(f)} 0\n" + "".join(f"{x:.9g} {y:.9g} {z:.9g}\n" for x, y, z in v)
    path.write_text(body + "".join(f"3 {a} {b} {c}\n" for a, b, c in f))
    out["OFF"] = path
    return out


def peak(path: Path, module: str) -> int:
    """Bytes the reader added to the child's peak resident set."""
    script = PROBE.format(module=module)
    result = subprocess.run(
        [sys.executable, "-c", script, str(path)], capture_output=True, text=True, check=True
    )
    before, after = (int(x) for x in result.stdout.split())
    return (after - before) * 1024  # VmHWM is in KiB


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--triangles", type=int, default=1_000_000)
    args = parser.parse_args(argv)
    modules = {"STL": "stl", "OBJ": "obj", "PLY": "ply", "OFF": "off"}
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for name, path in write_all(Path(folder), args.triangles).items():
            size = path.stat().st_size
            extra = peak(path, modules[name.split()[0]])
            rows.append((name, size, extra, extra / size))
    today = datetime.date.today().isoformat()
    print(
        f"Reader peak memory per input byte ({args.triangles:,} triangles; {today}; "
        f"{platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()})\n"
    )
    print("| reader | file | peak added | bytes per input byte |")
    print("|---|---:|---:|---:|")
    for name, size, extra, ratio in rows:
        print(f"| {name} | {size / 2**20:.1f} MiB | {extra / 2**20:.1f} MiB | {ratio:.1f} |")
    worst = max(r[3] for r in rows)
    print(f"\nworst {worst:.1f} bytes per input byte (target ≤ {TARGET:g})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
