"""The commands under test, and how to read each one's answers from what it printed.

Every tool is an external command so all of them are measured the same way (a fresh process).
Each tool turns its output into the same small vocabulary of answers — `closed`, `euler`,
`components`, `volume`, `triangles` — or None where it does not say, so the harness can check
them against the construction. A tool that exits badly or prints nothing readable raises
`ToolFailed`; the harness records that and moves on.

Facts are looked up by the names in `_ALIASES` (meshcheck's `meshcheck/report/v1` stat name
first, then the spellings other tools print), so one lookup serves every tool's JSON.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bench.measure import Run

Answers = dict[str, Any]
CHILDREN = Path(__file__).with_name("children.py")

# The read-only floor: interpreter start, numpy import and reading every byte of the input.
FLOOR_SRC = """\
import json, sys
from pathlib import Path
import numpy as np
rec = np.dtype([("n", "<f4", (3,)), ("v", "<f4", (3, 3)), ("a", "<u2")])
def read(p):
    if p.suffix.lower() == ".stl":
        return {"triangles": int(np.fromfile(p, dtype=rec, offset=84).shape[0])}
    return {"bytes": int(np.fromfile(p, dtype=np.uint8).size)}
root = Path(sys.argv[1])
if root.is_dir():
    out = {"files": {p.name: read(p) for p in sorted(root.glob("*.stl"))}}
else:
    out = read(root)
print(json.dumps(out))
"""


class ToolFailed(Exception):
    """The tool ran but gave no usable answer (bad exit, crash, unparsable output)."""


@dataclass(frozen=True)
class Tool:
    """A command under test: how to call it on a path and how to read its answers."""

    name: str
    formats: frozenset[str]
    build: Callable[[Path], list[str]]
    parse: Callable[[Run], Answers]
    batch: bool = False  # accepts a folder and reports per file
    ok_codes: frozenset[int] = frozenset({0})
    note: str = ""

    def argv(self, path: Path) -> list[str]:
        return self.build(path)

    def answers(self, run: Run) -> Answers:
        """Parsed answers of a run, or ToolFailed with the reason."""
        if run.timed_out:
            raise ToolFailed(f"timed out after {run.wall:.0f} s")
        if run.returncode is None:
            raise ToolFailed(run.stderr.strip())
        if run.returncode not in self.ok_codes:
            raise ToolFailed(f"exit code {run.returncode}")
        if not run.stdout.strip():
            raise ToolFailed(f"exit code {run.returncode} and nothing on stdout")
        try:
            return self.parse(run)
        except ToolFailed:
            raise
        except Exception as exc:
            raise ToolFailed(f"unreadable output ({type(exc).__name__}: {exc})") from exc


# --------------------------------------------------------------------------------------------
# Output readers


def last_json_line(run: Run) -> Answers:
    """The last stdout line that is a JSON object (libraries may print banners before it)."""
    for line in reversed(run.stdout.splitlines()):
        line = line.strip()
        if line.startswith("{"):
            return json.loads(line)
    raise ToolFailed("no JSON line on stdout")


_ADMESH_INT = {
    "facets": r"Number of facets\s*:\s*(\d+)\s+(\d+)",
    "disconnected": r"Total disconnected facets\s*:\s*(\d+)\s+(\d+)",
    "parts": r"Number of parts\s*:\s*(\d+)",
    "degenerate": r"Degenerate facets\s*:\s*(\d+)",
    "edges_fixed": r"Edges fixed\s*:\s*(\d+)",
    "facets_removed": r"Facets removed\s*:\s*(\d+)",
    "facets_added": r"Facets added\s*:\s*(\d+)",
    "facets_reversed": r"Facets reversed\s*:\s*(\d+)",
    "backwards_edges": r"Backwards edges\s*:\s*(\d+)",
    "normals_fixed": r"Normals fixed\s*:\s*(\d+)",
}


def parse_admesh(run: Run) -> Answers:
    """ADMesh's results block. With --exact it matches edges but does not count parts (0)."""
    text = run.stdout
    if "Number of facets" not in text:
        raise ToolFailed("no results block in admesh output")
    raw: Answers = {}
    for key, pattern in _ADMESH_INT.items():
        m = re.search(pattern, text)
        if m:
            raw[key] = int(m.group(m.lastindex or 1))  # the "Final" column when there are two
    vol = re.search(r"Volume\s*:\s*([-+0-9.eE]+)", text)
    parts = raw.get("parts", 0)
    return {
        "closed": raw.get("disconnected") == 0 if "disconnected" in raw else None,
        "euler": None,
        "components": parts if parts > 0 else None,  # 0 means "not computed" here
        "volume": float(vol.group(1)) if vol else None,
        "triangles": raw.get("facets"),
        "admesh": raw,
    }


# Names meshcheck's report may use for each fact, most likely first.
_ALIASES: dict[str, tuple[str, ...]] = {
    "euler": ("euler", "euler_characteristic", "chi", "χ", "euler_number"),
    "components": ("components", "component_count", "n_components", "connected_components"),
    "closed": ("closed", "is_closed", "watertight", "is_watertight"),
    "volume": ("volume",),
    "genus": ("genus", "total_genus"),
    "triangles": ("faces", "triangles", "F", "n_faces", "face_count"),
    "vertices": ("vertices", "V", "n_vertices", "vertex_count"),
    "boundary_edges": ("boundary_edges", "n_boundary_edges", "boundary_edge_count"),
    "nonmanifold_edges": ("non_manifold_edges", "nonmanifold_edges", "non_manifold_edge_count"),
}


def _walk(obj: Any, depth: int = 0) -> Iterator[tuple[str, Any]]:
    """(key, value) pairs of nested dicts, shallow ones first."""
    if not isinstance(obj, dict) or depth > 3:
        return
    yield from obj.items()
    for value in obj.values():
        yield from _walk(value, depth + 1)


def _scalar(value: Any, fact: str) -> Any:
    """A number from a value that may be wrapped ({"count": n}) or listed per component."""
    if isinstance(value, dict):
        for key in ("count", "value", "total", "n"):
            if key in value:
                return _scalar(value[key], fact)
        return None
    if isinstance(value, list):
        if fact == "components":
            return len(value)
        if fact == "genus" and all(isinstance(v, int) for v in value):
            return sum(value)
        return None
    return value


def _lookup(obj: Any, fact: str) -> Any:
    wanted = {n.lower() for n in _ALIASES[fact]}
    for key, value in _walk(obj):
        if key.lower() in wanted:
            got = _scalar(value, fact)
            if got is not None:
                return got
    return None


def file_records(doc: Any) -> list[dict]:
    """The per-file records of a meshcheck report, whatever the container is called."""
    if isinstance(doc, list):
        return [r for r in doc if isinstance(r, dict)]
    if not isinstance(doc, dict):
        return []
    for key in ("files", "reports", "results", "records"):
        if isinstance(doc.get(key), list):
            return [r for r in doc[key] if isinstance(r, dict)]
    return [doc] if ("stats" in doc or "path" in doc) else []


def record_answers(rec: dict) -> Answers:
    """Answers from one meshcheck file record (its `stats`, else the record itself)."""
    if rec.get("status") not in (None, "ok"):
        err = rec.get("error")
        raise ToolFailed(f"status {rec.get('status')}: {err}")
    stats = rec.get("stats", rec)
    got = {fact: _lookup(stats, fact) for fact in _ALIASES}
    if got["closed"] is None and got["boundary_edges"] is not None:
        got["closed"] = got["boundary_edges"] == 0 and not got["nonmanifold_edges"]
        got["closed_inferred"] = True
    if isinstance(got["closed"], str):
        got["closed"] = got["closed"].lower() in ("true", "yes", "closed")
    timings = rec.get("timings")
    if isinstance(timings, dict):
        got["timings"] = {
            str(k): float(v) for k, v in _flatten(timings) if isinstance(v, int | float)
        }
    memory = rec.get("memory")
    if isinstance(memory, dict):  # peak resident bytes at the end of each stage (Linux)
        got["memory"] = {str(k): int(v) for k, v in memory.items() if isinstance(v, int)}
    codes = [f.get("code") for f in rec.get("findings", []) if isinstance(f, dict)]
    if codes:
        got["findings"] = sorted({c for c in codes if c})
    return got


def _flatten(obj: dict, prefix: str = "") -> Iterator[tuple[str, Any]]:
    for key, value in obj.items():
        if isinstance(value, dict):
            yield from _flatten(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value


def parse_meshcheck(run: Run) -> Answers:
    """meshcheck --format json: one file gives its answers; a folder gives them per file."""
    try:
        doc = json.loads(run.stdout)
    except ValueError as exc:
        raise ToolFailed(f"stdout is not JSON ({exc})") from exc
    records = file_records(doc)
    if not records:
        raise ToolFailed("no file records in the JSON report")
    if not Path(run.argv[-1]).is_dir():
        rec = records[0]
        if isinstance(doc, dict) and "timings" not in rec and isinstance(doc.get("timings"), dict):
            rec = dict(rec, timings=doc["timings"])
        out = record_answers(rec)
        if isinstance(doc, dict) and "schema" in doc:
            out["schema"] = doc["schema"]
        return out
    files: dict[str, Answers] = {}
    for rec in records:
        name = Path(str(rec.get("path") or rec.get("file") or "?")).name
        try:
            files[name] = record_answers(rec)
        except ToolFailed as exc:
            files[name] = {"error": str(exc)}
    return {"files": files}


# --------------------------------------------------------------------------------------------
# The catalogue


def make_tools(python: str, peer_python: str, meshcheck_args: tuple[str, ...] = ()) -> list[Tool]:
    """Every known tool, in table order; `available()` says which can run here."""
    mc = [python, "-m", "meshcheck", "check", "--format", "json", *meshcheck_args]
    both = frozenset({"stl", "ply"})
    return [
        Tool(
            "floor",
            both,
            lambda p: [peer_python, "-c", FLOOR_SRC, str(p)],
            last_json_line,
            batch=True,
            note="python + numpy import + np.fromfile of the input (no analysis)",
        ),
        Tool(
            "meshcheck",
            both,
            lambda p: [*mc, str(p)],
            parse_meshcheck,
            batch=True,
            ok_codes=frozenset({0, 1}),  # 1 = findings, still a full report
            note="python -m meshcheck check --format json",
        ),
        Tool(
            "admesh",
            frozenset({"stl"}),
            lambda p: ["admesh", "--exact", str(p)],
            parse_admesh,
            note="ADMesh --exact (C); STL only; parts are not counted in this mode",
        ),
        Tool(
            "trimesh",
            both,
            lambda p: [peer_python, str(CHILDREN), "trimesh", str(p)],
            last_json_line,
            batch=True,
            note="trimesh.load(process=True); is_watertight, euler_number, body_count, volume",
        ),
        Tool(
            "pymeshlab",
            both,
            lambda p: [peer_python, str(CHILDREN), "pymeshlab", str(p)],
            last_json_line,
            batch=True,
            note="load, meshing_remove_duplicate_vertices, get_topological_measures",
        ),
        Tool(
            "open3d",
            both,
            lambda p: [peer_python, str(CHILDREN), "open3d", str(p)],
            last_json_line,
            batch=True,
            note="read_triangle_mesh, remove_duplicated_vertices, is_watertight, Euler",
        ),
    ]


_IMPORTS = {"floor": "numpy", "trimesh": "trimesh", "pymeshlab": "pymeshlab", "open3d": "open3d"}


def available(tool: Tool, peer_python: str) -> tuple[bool, str]:
    """(can run, why not). meshcheck is always attempted: its failure is a result to report."""
    if tool.name == "admesh":
        return (shutil.which("admesh") is not None, "admesh not on PATH")
    module = _IMPORTS.get(tool.name)
    if module is None:
        return True, ""
    probe = subprocess.run(
        [peer_python, "-c", f"import {module}"], capture_output=True, text=True, check=False
    )
    if probe.returncode != 0:
        return False, f"`import {module}` fails in {peer_python}"
    return True, ""


def meshcheck_cold_args(python: str, cwd: Path, timeout: float) -> tuple[str, ...]:
    """Flags that make meshcheck analyse every time, as far as its `check --help` offers them.

    A benchmark of analysis must not hit meshcheck's result cache (a warm hit only reads and
    hashes), and its per-file worker timeout must not cut a big case short; both are policies
    for users, not part of what we time.
    """
    res = subprocess.run(
        [python, "-m", "meshcheck", "check", "--help"],
        capture_output=True,
        text=True,
        cwd=cwd,
        check=False,
    )
    text = res.stdout if res.returncode == 0 else ""
    out: list[str] = []
    if re.search(r"--no-cache\b", text):
        out.append("--no-cache")
    if re.search(r"--timeout\b", text):
        out += ["--timeout", f"{timeout:g}"]
    return tuple(out)


def versions(peer_python: str, python: str, cwd: Path) -> dict[str, str]:
    """Versions of the interpreters, the peer libraries, admesh and meshcheck."""
    out: dict[str, str] = {"harness python": sys.version.split()[0]}
    src = (
        "import importlib.metadata as m, json, sys\n"
        "d = {'python': sys.version.split()[0]}\n"
        "for p in ('numpy', 'scipy', 'numba', 'trimesh', 'pymeshlab', 'manifold3d', 'open3d'):\n"
        "    try: d[p] = m.version(p)\n"
        "    except m.PackageNotFoundError: pass\n"
        "print(json.dumps(d))"
    )
    res = subprocess.run([peer_python, "-c", src], capture_output=True, text=True, check=False)
    if res.returncode == 0:
        out.update(json.loads(res.stdout))
    res = subprocess.run(
        [python, "-c", "import meshcheck; print(meshcheck.__version__)"],
        capture_output=True,
        text=True,
        cwd=cwd,
        check=False,
    )
    out["meshcheck"] = res.stdout.strip() if res.returncode == 0 else "not importable"
    if shutil.which("admesh"):
        res = subprocess.run(["admesh", "--version"], capture_output=True, text=True, check=False)
        out["admesh"] = (res.stdout.strip().split() or ["?"])[-1]
    return out
