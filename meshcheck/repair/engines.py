"""The engines (pymeshlab, manifold3d), each call run in a child process under limits.

Why a child: both engines are C++ that can segfault, abort, loop or eat memory on hostile
input (pymeshlab's hole closing on degenerate-only meshes, its re-orientation on non-manifold
input). In the child that costs a record with a code (MC020 engine-crashed, MC021 repair-failed),
never the user's shell, and nothing is written. `run_job` starts `python -m
meshcheck.repair._child` with a memory limit (RLIMIT_AS), a CPU limit and a wall-clock timeout,
exchanges pickled arrays through files in a private temporary folder, and decodes how the child
ended. The job functions below run only inside the child: they are the one place that imports
an engine, and they pass every parameter explicitly (never pymeshlab's merge default of 1 % of
the bounding box, never a face-deleting repair nobody asked for).

Vertex and face identity survive the engines as tags: pymeshlab carries per-vertex and per-face
quality through its filters (new faces get 0), manifold3d carries an extra vertex property
channel and `face_id`. The parent maps the result back with those tags (`steps.realign`).
"""

from __future__ import annotations

import os
import pickle
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class Limits:
    """What a child may use: wall-clock seconds and bytes of address space."""

    timeout: float = 300.0
    memory: int = 4 << 30
    #: told when an engine run starts and ends (`repair.deadline.Clock`): `fix --timeout`
    #: does not count the time an engine spends under its own limit
    clock: Any = field(default=None, compare=False, repr=False)


class EngineError(Exception):
    """An engine job that did not produce a result; `code` is MC020 or MC021."""

    def __init__(self, code: str, message: str) -> None:
        super().__init__(message)
        self.code = code
        self.message = message


#: Job targets as "module:function"; module attributes so tests can point them elsewhere.
PYMESHLAB_JOB = "meshcheck.repair.engines:pymeshlab_job"
MANIFOLD_JOB = "meshcheck.repair.engines:manifold_job"
VERIFY_JOB = "meshcheck.repair.engines:verify_job"
LIBIGL_JOB = "meshcheck.repair.engines:libigl_remesh_job"
LIBIGL_UNION_JOB = "meshcheck.repair.engines:libigl_union_job"
LIBIGL_KEPT_JOB = "meshcheck.repair.engines:libigl_solid_kept_job"


def run_job(engine: str, target: str, payload: dict[str, Any], limits: Limits) -> Any:
    """Run `target(payload)` in a child process; return its result or raise EngineError."""
    return start_job(engine, target, payload, limits).result()


class Job:
    """An engine job running in its child process (`start_job`); `result()` waits for it
    within its limits. Why: a second opinion on the written file can run on the second core
    while meshcheck's own check of the same bytes runs on the first."""

    def __init__(self, engine: str, target: str, payload: dict[str, Any], limits: Limits) -> None:
        root = str(Path(__file__).resolve().parent.parent.parent)
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH", "")) if p)
        env.setdefault("QT_QPA_PLATFORM", "offscreen")
        _sweep_orphaned_folders()
        self.engine, self.limits = engine, limits
        self._folder = tempfile.TemporaryDirectory(prefix=_FOLDER_PREFIX)
        folder = self._folder.name
        try:
            with open(os.path.join(folder, _OWNER), "w") as owner:
                owner.write(str(os.getpid()))
            job_path = os.path.join(folder, "job.pickle")
            self._result_path = os.path.join(folder, "result.pickle")
            self._log_path = os.path.join(folder, "log.txt")
            job = {
                "target": target,
                "payload": payload,
                "memory": int(limits.memory),
                "timeout": float(limits.timeout),
                "sys_path": [os.path.abspath(p) for p in sys.path if p],
                "parent": os.getpid(),
            }
            with open(job_path, "wb") as handle:
                pickle.dump(job, handle, protocol=pickle.HIGHEST_PROTOCOL)
            command = [sys.executable, "-m", "meshcheck.repair._child", job_path, self._result_path]
            with open(self._log_path, "wb") as log:
                self._child = subprocess.Popen(
                    command, stdin=subprocess.DEVNULL, stdout=log, stderr=log, env=env, cwd=folder
                )
            self._started = time.monotonic()
        except BaseException:
            self._folder.cleanup()
            raise

    def result(self) -> Any:
        """The job's result (waiting for it), or EngineError; the job folder is removed."""
        limits = self.limits
        try:
            if limits.clock is not None:
                limits.clock.engine(True)
            try:
                status = _wait(self.engine, self._child, limits, self._started)
            finally:
                if limits.clock is not None:
                    limits.clock.engine(False)
            tail = _tail(self._log_path)
            if status < 0 or not os.path.exists(self._result_path):
                raise EngineError("MC020", _death(self.engine, status, limits) + tail)
            with open(self._result_path, "rb") as handle:
                outcome = pickle.load(handle)
        finally:
            self._folder.cleanup()
        if outcome.get("memory_error"):
            raise EngineError(
                "MC020", f"{self.engine} ran out of memory (limit {_size(limits.memory)})" + tail
            )
        if "error" in outcome:
            raise EngineError("MC021", f"{self.engine} failed: {outcome['error']}")
        return outcome["result"]

    def cancel(self) -> None:
        """Stop the child (an answer no longer wanted) and remove its folder."""
        if self._child.poll() is None:
            self._child.kill()
            self._child.wait()
        self._folder.cleanup()


def start_job(engine: str, target: str, payload: dict[str, Any], limits: Limits) -> Job:
    """Start `target(payload)` in a child process and return at once (`Job.result()`)."""
    return Job(engine, target, payload, limits)


def _wait(engine: str, child: subprocess.Popen, limits: Limits, started: float) -> int:
    """Wait for a started engine child within what is left of its time limit."""
    left = max(0.0, limits.timeout - (time.monotonic() - started))
    try:
        return child.wait(timeout=left)
    except subprocess.TimeoutExpired:
        child.kill()
        child.wait()
        raise EngineError(
            "MC020",
            f"{engine} did not finish within the time limit ({limits.timeout:g} s) and was stopped",
        ) from None
    except BaseException:  # interrupted: never leave an engine running behind us
        child.kill()
        child.wait()
        raise


_FOLDER_PREFIX = "meshcheck-engine-"
_OWNER = "owner.pid"


def _sweep_orphaned_folders() -> None:
    """Remove job folders whose owner process is gone (a `fix` killed with SIGKILL cannot
    clean up after itself; its child dies with it, and the next run removes the folder)."""
    import glob
    import shutil

    for folder in glob.glob(os.path.join(tempfile.gettempdir(), _FOLDER_PREFIX + "*")):
        try:
            with open(os.path.join(folder, _OWNER)) as handle:
                owner = int(handle.read().strip())
            if os.stat(folder).st_uid != os.getuid():
                continue
        except (OSError, ValueError):
            continue
        if not _alive(owner):
            shutil.rmtree(folder, ignore_errors=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _death(engine: str, status: int, limits: Limits) -> str:
    if status < 0:
        try:
            name = signal.Signals(-status).name
        except ValueError:
            name = f"signal {-status}"
        hint = {
            "SIGXCPU": f" (CPU time limit, {limits.timeout:g} s)",
            "SIGKILL": " (killed: possibly out of memory)",
            "SIGABRT": f" (aborted: possibly out of memory, limit {_size(limits.memory)})",
        }.get(name, "")
        return f"{engine} crashed: the engine process was killed by {name}{hint}"
    return f"{engine} crashed: the engine process exited with status {status} and no result"


def _tail(path: str) -> str:
    try:
        with open(path, "rb") as handle:
            text = handle.read()[-400:].decode("utf-8", "replace").strip()
    except OSError:
        return ""
    lines = [line for line in text.splitlines() if line.strip()]
    return f"; engine output: {lines[-1][:200]}" if lines else ""


def _size(n: int) -> str:
    return f"{n / (1 << 30):g} GiB" if n >= 1 << 30 else f"{n / (1 << 20):g} MiB"


# -- jobs: these run in the child only -----------------------------------------------------------


def _measures(ms: Any) -> dict[str, Any]:
    return {
        k: (v if isinstance(v, bool) else int(v)) for k, v in ms.get_topological_measures().items()
    }


def pymeshlab_job(payload: dict[str, Any]) -> dict[str, Any]:
    """Run pymeshlab filters in order on one mesh; tags in vertex/face quality survive them."""
    import numpy as np
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(
        pymeshlab.Mesh(
            vertex_matrix=np.ascontiguousarray(payload["vertices"], dtype=np.float64),
            face_matrix=np.ascontiguousarray(payload["faces"], dtype=np.int32),
            v_scalar_array=np.ascontiguousarray(payload["vertex_tags"], dtype=np.float64),
            f_scalar_array=np.ascontiguousarray(payload["face_tags"], dtype=np.float64),
        )
    )
    records = []
    for name, params in payload["ops"]:
        before = _measures(ms)
        record: dict[str, Any] = {"op": name, "before": before, "filters": []}
        skip = _pymeshlab_op(ms, pymeshlab, name, params, before, record["filters"])
        if skip:
            record["skipped"] = skip
        record["after"] = _measures(ms) if not skip else before
        records.append(record)
    mesh = ms.current_mesh()
    return {
        "vertices": np.asarray(mesh.vertex_matrix(), dtype=np.float64),
        "faces": np.asarray(mesh.face_matrix(), dtype=np.int64),
        "vertex_tags": np.asarray(mesh.vertex_scalar_array(), dtype=np.float64),
        "face_tags": np.asarray(mesh.face_scalar_array(), dtype=np.float64),
        "records": records,
    }


def _pymeshlab_op(
    ms: Any, pymeshlab: Any, name: str, params: dict, before: dict, filters: list
) -> str | None:
    """Apply one step's filters; return a reason when the step is skipped."""

    def call(filter_name: str, **kwargs: Any) -> None:
        out = getattr(ms, filter_name)(**kwargs)
        shown = {
            k: (v if isinstance(v, (int, float, str, bool)) else str(v)) for k, v in kwargs.items()
        }
        filters.append({"filter": filter_name, "params": shown, "result": out or {}})

    from meshcheck.repair.table import BY_NAME

    if before["faces_number"] == 0:
        return "the mesh has no faces"
    step = BY_NAME.get(name)
    if step is None or step.apply is None:
        raise ValueError(f"unknown pymeshlab step {name!r}")
    return step.apply(call, ms, pymeshlab, params, before)


def manifold_job(payload: dict[str, Any]) -> dict[str, Any]:
    """manifold3d's own cleanup: build a Manifold (it collapses degenerate and needle faces,
    and refuses what is not an oriented 2-manifold), and return its mesh with the tags."""
    import manifold3d
    import numpy as np

    vertices = np.asarray(payload["vertices"], dtype=np.float64)
    tags = np.asarray(payload["vertex_tags"], dtype=np.float64)[:, None]
    mesh = manifold3d.Mesh64(
        vert_properties=np.ascontiguousarray(np.hstack([vertices, tags])),
        tri_verts=np.ascontiguousarray(payload["faces"], dtype=np.uint64),
        face_id=np.ascontiguousarray(payload["face_tags"], dtype=np.uint64),
    )
    solid, status = build_manifold(manifold3d, mesh)
    if solid is None:
        return {"status": status}
    # 4.x keeps degenerate triangles on construction (3.x collapsed them): ask for the collapse
    if hasattr(solid, "remove_degenerates"):
        solid = solid.remove_degenerates()
    out = solid.to_mesh64()
    props = np.asarray(out.vert_properties, dtype=np.float64)
    return {
        "status": status,
        "vertices": np.ascontiguousarray(props[:, :3]),
        "faces": np.asarray(out.tri_verts, dtype=np.int64),
        "vertex_tags": props[:, 3].copy(),
        "face_tags": np.asarray(out.face_id, dtype=np.float64),
    }


def _libigl(module: str) -> Any:
    """A libigl module, or a clear answer naming the extra when it is missing (no traceback)."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as error:
        raise RuntimeError(
            f"libigl is not installed ({error}): pip install 'meshcheck-cli[repair]'"
        ) from error


def libigl_remesh_job(payload: dict[str, Any]) -> dict[str, Any]:
    """Cut the given faces along their mutual intersections with libigl's CGAL remesher
    (exact constructions; coplanar faces triangulated together, so an overlap becomes
    identical triangles). The input vertices come back first and unchanged; coincident new
    points are merged (its IM map), so the pieces share their cut points."""
    import numpy as np

    cgal = _libigl("igl.copyleft.cgal")
    vertices = np.ascontiguousarray(payload["vertices"], dtype=np.float64)
    faces = np.ascontiguousarray(payload["faces"], dtype=np.int64)
    out_v, out_f, _pairs, parent, merged = cgal.remesh_self_intersections(vertices, faces)
    out_f = np.asarray(merged, dtype=np.int64)[np.asarray(out_f, dtype=np.int64)]
    return {
        "vertices": np.ascontiguousarray(out_v, dtype=np.float64),
        "faces": np.ascontiguousarray(out_f),
        "parent": np.asarray(parent, dtype=np.int64),
    }


def libigl_union_job(payload: dict[str, Any]) -> dict[str, Any]:
    """libigl's exact self-union (`mesh_boolean(V, F, [], [], "union")`): the boundary of
    {w > 0}, its arrangement classified on CGAL's exact coordinates and rounded at the end.
    `parent` is the input face each output face lies in."""
    import numpy as np

    cgal = _libigl("igl.copyleft.cgal")
    vertices = np.ascontiguousarray(payload["vertices"], dtype=np.float64)
    faces = np.ascontiguousarray(payload["faces"], dtype=np.int64)
    empty_v, empty_f = np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    out_v, out_f, parent = cgal.mesh_boolean(vertices, faces, empty_v, empty_f, "union")
    return {
        "vertices": np.ascontiguousarray(out_v, dtype=np.float64),
        "faces": np.ascontiguousarray(out_f, dtype=np.int64),
        "parent": np.asarray(parent, dtype=np.int64).reshape(-1),
    }


def libigl_solid_kept_job(payload: dict[str, Any]) -> dict[str, Any]:
    """How much of the solid an open input describes a repair kept, by sampling: `samples`
    points (seed `seed`) uniform in the box of both meshes grown by 5 %; inside the open input
    where its generalized winding number (libigl's fast winding number) is beyond ±0.5,
    inside the output where its winding number is. Returns the counts."""
    import numpy as np

    igl = _libigl("igl")
    vi = np.ascontiguousarray(payload["input_vertices"], dtype=np.float64)
    fi = np.ascontiguousarray(payload["input_faces"], dtype=np.int64)
    vo = np.ascontiguousarray(payload["output_vertices"], dtype=np.float64)
    fo = np.ascontiguousarray(payload["output_faces"], dtype=np.int64)
    both = np.concatenate([vi[np.unique(fi)], vo[np.unique(fo)]])
    lo, hi = both.min(axis=0), both.max(axis=0)
    grow = 0.05 * np.maximum(hi - lo, 0.05 * float(np.linalg.norm(hi - lo)))
    rng = np.random.default_rng(int(payload["seed"]))
    points = rng.uniform(lo - grow, hi + grow, size=(int(payload["samples"]), 3))
    inside_in = np.abs(igl.fast_winding_number(vi, fi, points)) > 0.5
    inside_out = np.abs(igl.fast_winding_number(vo, fo, points)) > 0.5
    return {
        "inside_input": int(inside_in.sum()),
        "inside_output": int(inside_out.sum()),
        "lost": int((inside_in & ~inside_out).sum()),
        "added": int((inside_out & ~inside_in).sum()),
    }


def verify_job(payload: dict[str, Any]) -> dict[str, Any]:
    """Independent opinions on a written file: manifold3d's status and pymeshlab's measures."""
    import manifold3d
    import numpy as np

    from meshcheck.core.weld import weld
    from meshcheck.io import load

    path = _private_copy(payload["name"], payload["data"])
    mesh = load(path, len(payload["data"]) + 1)
    welded = weld(mesh.vertices, "exact")
    assert welded.remap is not None  # a fresh weld carries its map
    positions = np.zeros((welded.n_welded, 3))
    positions[welded.remap] = mesh.vertices
    faces = welded.remap[mesh.faces]
    solid, status = build_manifold(
        manifold3d,
        manifold3d.Mesh64(
            vert_properties=np.ascontiguousarray(positions),
            tri_verts=np.ascontiguousarray(faces, dtype=np.uint64),
        ),
    )
    opinion: dict[str, Any] = {"manifold3d": {"status": status}}
    if solid is not None:
        opinion["manifold3d"].update(
            genus=int(solid.genus()), volume=float(solid.volume()), triangles=int(solid.num_tri())
        )
    if payload.get("pymeshlab", True):
        import pymeshlab

        try:
            ms = pymeshlab.MeshSet()
            if path.endswith(".stl"):
                # an STL is a list of corners: pymeshlab's reader joins them by a slow search
                # (2.4 s for a million triangles); it is given the exactly joined triangles
                # manifold3d gets, and judges their topology itself
                ms.add_mesh(pymeshlab.Mesh(vertex_matrix=positions, face_matrix=faces))
            else:
                ms.load_new_mesh(path)
            opinion["pymeshlab"] = _measures(ms)
        except Exception as error:  # an opinion that could not be formed is still an opinion
            opinion["pymeshlab"] = {"error": f"{type(error).__name__}: {error}"}
    return opinion


def _private_copy(name: str, data: bytes) -> str:
    """The bytes to judge, as a file in the job's own folder (the child's working folder).

    An OBJ's `mtllib` lines are dropped from this copy: the engines' loaders open what they
    name (`../../etc/passwd`, `/dev/zero`), and a second opinion on the geometry needs none."""
    if name.endswith(".obj"):
        lines = data.split(b"\n")
        data = b"\n".join(line for line in lines if not line.lstrip().startswith(b"mtllib"))
    path = os.path.join(os.getcwd(), os.path.basename(name))
    with open(path, "wb") as handle:
        handle.write(data)
    return path


def build_manifold(manifold3d: Any, mesh: Any) -> tuple[Any | None, str]:
    """Build a Manifold and say whether manifold3d accepts it: (solid or None, status name).

    Why one helper: manifold3d 3.x returns an object whose `status()` names the problem, 4.x
    raises `ManifoldError` whose `code` (or message, "Not manifold") is that status. Both give
    the same answer here, so a refusal stays an opinion and never becomes a crash of the job.
    """
    error_type = getattr(manifold3d, "ManifoldError", None)
    try:
        solid = manifold3d.Manifold(mesh)
    except Exception as error:
        if error_type is None or not isinstance(error, error_type):
            raise
        return None, manifold_status_name(manifold3d, error)
    status = solid.status().name
    return (solid if status == "NoError" else None), status


def manifold_status_name(manifold3d: Any, error: BaseException) -> str:
    """The status name (`NotManifold`, …) a ManifoldError stands for, from its code or message."""
    code = getattr(error, "code", None)
    name = getattr(code, "name", None)
    if isinstance(name, str) and name:
        return name
    message = str(error).strip()
    camel = "".join(word[:1].upper() + word[1:] for word in message.replace("_", " ").split())
    known = getattr(getattr(manifold3d, "Error", None), "__members__", {})
    return camel if camel in known or not known else (message or type(error).__name__)
