"""The fix pipeline: check the input, run the steps, stage the output, prove it, then decide.

Order of events, and why: the input is checked first (an unreadable file stops here); the steps
run on an in-memory state; the result is encoded and staged as a temporary file in OUT's folder;
the full check runs on those staged bytes (so the proof is about the file that will exist, float32
rounding and all) and manifold3d/pymeshlab give their opinion on them; only when nothing at or
above --fail-on remains (or --keep-partial asked) is the staged file renamed over OUT — after
IN.orig is written and fsynced for --in-place. Every other path removes the staged file. The
input is opened for reading only.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

from meshcheck.checks import BY_CODE
from meshcheck.model import MeshReadError, Severity
from meshcheck.options import CheckOptions
from meshcheck.repair.engines import EngineError, Limits
from meshcheck.repair.proof import Proof
from meshcheck.repair.steps import StepRecord

#: `--make-solid` closes holes of any size: the largest boundary a hole may have
MAKE_SOLID_HOLE_EDGES = 1 << 30


@dataclass(frozen=True)
class FixOptions:
    """What the user asked the repair to do."""

    close_holes: int | None = None  # holes with at most this many boundary edges
    repair_non_manifold: str | None = None  # "split" or "remove"
    remove_small_components: int | None = None  # components with fewer faces than this
    keep_largest: bool = False
    #: cut crossings and keep the boundary of {w != 0} (`repair.solid`)
    resolve_self_intersections: bool = False
    #: the --make-solid preset asked for (close every hole, then resolve)
    make_solid: bool = False
    #: the output holds float32 coordinates (STL): the resolve step checks them rounded so
    float32_output: bool = False
    weld_tolerance: float | None = None
    engine: str = "pymeshlab"  # "manifold": add manifold3d's own cleanup
    fail_on: str = "error"
    allow_open: bool = False
    verify: bool = True
    limits: Limits = field(default_factory=Limits)
    #: seconds the whole fix may take, engine runs not counted (`check --timeout`'s MC010)
    timeout: float | None = None

    def check_options(self) -> CheckOptions:
        return CheckOptions(fail_on=self.fail_on, allow_open=self.allow_open)

    def to_dict(self) -> dict[str, Any]:
        return {
            "close_holes": self.close_holes,
            "repair_non_manifold": self.repair_non_manifold,
            "remove_small_components": self.remove_small_components,
            "keep_largest": self.keep_largest,
            "resolve_self_intersections": self.resolve_self_intersections,
            "make_solid": self.make_solid,
            "weld_tolerance": self.weld_tolerance,
            "engine": self.engine,
            "fail_on": self.fail_on,
            "allow_open": self.allow_open,
            "verify": self.verify,
            "engine_timeout": self.limits.timeout,
            "engine_memory": self.limits.memory,
            "timeout": self.timeout,
        }


@dataclass(frozen=True)
class FixRequest:
    input: str
    output: str | None  # None: dry run without -o
    output_format: str
    options: FixOptions
    dry_run: bool = False
    keep_partial: bool = False
    in_place: bool = False
    backup: bool = True


@dataclass(frozen=True)
class FixReport:
    """Everything about one fix, ready to render."""

    input: str
    output: str | None
    output_format: str
    dry_run: bool
    written: bool
    backup: str | None
    steps: tuple[StepRecord, ...]
    proof: Proof | None
    verifier: dict[str, Any] | None
    kept: tuple[str, ...]
    dropped: tuple[tuple[str, str], ...]
    error: dict[str, str] | None
    blocked: str | None
    verdict: str
    exit_code: int
    options: dict[str, Any]
    #: a container repaired object by object (3MF into 3MF): what happened to each
    objects: tuple[Any, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        from meshcheck._version import __version__

        return {
            "schema": "meshcheck/fix/v1",
            "meshcheck_version": __version__,
            "input": self.input,
            "output": self.output,
            "output_format": self.output_format,
            "dry_run": self.dry_run,
            "written": self.written,
            "backup": self.backup,
            "verdict": self.verdict,
            "exit_code": self.exit_code,
            "options": self.options,
            "steps": [s.to_dict() for s in self.steps],
            "objects": [o.to_dict() for o in self.objects],
            "proof": self.proof.to_dict() if self.proof else None,
            "verifier": self.verifier,
            "attributes": {
                "kept": list(self.kept),
                "dropped": [{"attribute": a, "why": w} for a, w in self.dropped],
            },
            "blocked": self.blocked,
            "error": self.error,
        }


def error_report(request: FixRequest, code: str, message: str, steps=()) -> FixReport:
    """A report for a fix that stopped: the code, the reason, the steps so far, exit 1 (3)."""
    name = BY_CODE[code].name if code in BY_CODE else "error"
    exit_code = 3 if code == "MC090" else 1
    return FixReport(
        input=request.input,
        output=request.output,
        output_format=request.output_format,
        dry_run=request.dry_run,
        written=False,
        backup=None,
        steps=tuple(steps),
        proof=None,
        verifier=None,
        kept=(),
        dropped=(),
        error={"code": code, "message": message},
        blocked=None,
        verdict=f"{name} ({code}): {message}; nothing written",
        exit_code=exit_code,
        options=request.options.to_dict(),
    )


def run_fix_within(request: FixRequest) -> FixReport:
    """`run_fix` under `request.options.timeout`, as `check` holds a file to `--timeout`: in
    a child process that is stopped when the time is up (MC010, nothing written)."""
    from meshcheck.repair import deadline

    try:
        return deadline.run_within(request.options.timeout, run_fix, request, clock=True)
    except deadline.TimedOut as error:
        from meshcheck.repair.engines import _sweep_orphaned_folders

        _sweep_orphaned_folders()  # the stopped child's engine folder, if it had one
        return error_report(request, "MC010", error.message)
    except deadline.ChildDied as error:
        return error_report(request, "MC014", error.message)


def run_fix(request: FixRequest, clock: Any = None) -> FixReport:
    """Run one fix; every failure becomes a report with a code, never a half-written file.
    `clock` (a `deadline.Clock`) is told of engine runs and asked before anything is written."""
    from dataclasses import replace

    from meshcheck.runner import check_path

    if clock is not None:
        limits = replace(request.options.limits, clock=clock)
        request = replace(request, options=replace(request.options, limits=limits))

    check_options = request.options.check_options()
    before = check_path(request.input, check_options)
    if before.status == "error" and before.error:
        return error_report(request, before.error["code"], before.error["message"])
    steps: list[StepRecord] = []
    try:
        from meshcheck.io import read_bytes, reader_for
        from meshcheck.repair.attributes import load_state

        size = min(os.path.getsize(request.input), check_options.max_file_size)
        data = read_bytes(request.input, size)  # read(n) allocates n: ask for what is there
        if request.output_format == "3mf" and before.format == "3mf":
            from meshcheck.repair.container import repair_3mf

            encoded, blocked, objects = repair_3mf(data, request.options, steps)
            return prove_and_install(
                request, encoded, steps, blocked, before, objects=objects, clock=clock
            )
        # read again for the attributes: bounded like the check's read
        mesh = reader_for(request.input)(data, max_faces=check_options.max_faces)
        state = load_state(mesh, data)
        given = (state.vertices, state.faces)
        state, blocked = repair(state, request.options, steps)
        if blocked is None and _closed_an_open_input(request.options, before, state):
            blocked = _solid_not_kept(given, state, request.options)
    except MeshReadError as error:
        return error_report(request, error.code, error.message, steps)
    except EngineError as error:
        return error_report(request, error.code, error.message, steps)
    return _write_and_prove(request, state, steps, blocked, before, clock)


def repair(state: Any, options: FixOptions, steps: list[StepRecord]) -> tuple[Any, str | None]:
    """Run the table's steps in order, appending their records; return the state and the reason
    engine steps were blocked, if any. Consecutive pymeshlab steps share one engine run."""
    from meshcheck.repair.table import STEPS, Progress

    progress = Progress(records=steps)
    pending: list[tuple[str, dict[str, Any]]] = []
    for step in STEPS:
        params = step.params(options)
        if params is None:
            continue
        if step.engine == "pymeshlab":
            pending.append((step.name, params))
            continue
        state = _engine_group(state, pending, options, progress)
        pending = []
        assert step.run is not None
        state = step.run(state, options, progress)
    state = _engine_group(state, pending, options, progress)
    return state, progress.blocked


def _engine_group(state: Any, ops: list, options: FixOptions, progress: Any) -> Any:
    """Consecutive pymeshlab steps in one engine run; after orientation, orient again."""
    from meshcheck.repair import steps as s

    if not ops:
        return state
    if progress.blocked:
        for name, _ in ops:
            progress.records.append(
                StepRecord(name, "pymeshlab", "skipped", "the mesh cannot be oriented")
            )
        return state
    if options.make_solid and _nothing_for_pymeshlab(state, ops):
        # the preset asks for these steps on every mesh; a closed 2-manifold needs neither,
        # and meshcheck's own exact topology says so without a child process
        for name, _ in ops:
            progress.records.append(
                StepRecord(
                    name,
                    "meshcheck",
                    "no change",
                    "nothing to do: no boundary edge, non-manifold edge or pinch vertex "
                    "(meshcheck's topology), so pymeshlab was not run",
                )
            )
        return state
    state = _pymeshlab(state, ops, options, progress.records)
    if progress.oriented and state.n_faces:
        again, record, spoiled = s.orient(state, again=True)
        if record.status != "no change":
            state = again
            progress.records.append(record)
        if spoiled:
            progress.blocked = (
                f"the engine steps left {spoiled} non-orientable component"
                f"{'s' if spoiled > 1 else ''} (one-sided): no winding makes "
                f"{'them' if spoiled > 1 else 'it'} consistent"
            )
    return state


#: the share of an open input's inside (|generalized winding number| > 0.5, sampled) a
#: make-solid repair may lose, and the share of it the result may add, before it is refused as
#: not the solid the input describes (issue 25's criterion)
KEPT_LOST = 0.01
KEPT_ADDED = 0.05
KEPT_SAMPLES = 40_000


def _closed_an_open_input(options: FixOptions, before: Any, state: Any) -> bool:
    stats = before.stats or {}
    return bool(options.make_solid and stats.get("boundary_edges") and state.n_faces)


def _solid_not_kept(given: tuple[Any, Any], state: Any, options: FixOptions) -> str | None:
    """Why the repaired solid is not the one the open input describes, or None.

    An open surface has no exact inside; its generalized winding number (Jacobson et al.
    2013) says where it wraps around a point more than halfway. Sampled, with a fixed seed:
    a result whose inside differs from the input's by more than KEPT_LOST / KEPT_ADDED of it
    was invented by the hole patches (a bent sheet closed into a tetrahedron), and an input
    with no inside bounds no volume: neither is written."""
    from meshcheck.repair import engines

    payload = {
        "input_vertices": given[0],
        "input_faces": given[1],
        "output_vertices": state.vertices,
        "output_faces": state.faces,
        "samples": KEPT_SAMPLES,
        "seed": 25,
    }
    try:
        found = engines.run_job("libigl", engines.LIBIGL_KEPT_JOB, payload, options.limits)
    except EngineError:
        return None  # no second measure could be made: the exact proof alone decides
    inside = found["inside_input"]
    if inside == 0:
        return (
            "the input is open and wraps no volume (its generalized winding number never "
            "exceeds 0.5 at any of "
            f"{KEPT_SAMPLES:,} sample points): closing its holes would invent a solid"
        )
    lost, added = found["lost"] / inside, found["added"] / inside
    if lost > KEPT_LOST or added > KEPT_ADDED:
        return (
            "the solid made from this open input is not the one it describes: of the points "
            "its generalized winding number puts inside, "
            f"{100 * lost:.1f} % are lost and {100 * added:.1f} % more are added (sampled at "
            f"{KEPT_SAMPLES:,} points; at most {100 * KEPT_LOST:g} % and {100 * KEPT_ADDED:g} % "
            "are allowed): the hole patches would change the shape"
        )
    return None


def _nothing_for_pymeshlab(state: Any, ops: list) -> bool:
    """True when every op is one that only changes a surface with a boundary edge, a
    non-manifold edge or a pinch vertex, and the mesh has none of them."""
    from meshcheck.repair import steps as s

    if not state.n_faces or any(
        name not in ("repair-non-manifold", "close-holes") for name, _ in ops
    ):
        return False
    topo = s._topology(state)[0]
    return bool(
        not topo.comp_boundary_edges.any()
        and not topo.comp_nonmanifold_edges.any()
        and not topo.pinch_vertices.any()
    )


def _pymeshlab(state: Any, ops: list, options: FixOptions, steps: list[StepRecord]) -> Any:
    from meshcheck.repair import engines
    from meshcheck.repair import steps as s

    if state.n_faces == 0:
        for name, _ in ops:
            steps.append(StepRecord(name, "pymeshlab", "skipped", "no faces left"))
        return state
    payload, groups, n_topo = s.engine_input(state)
    payload["ops"] = ops
    result = engines.run_job("pymeshlab", engines.PYMESHLAB_JOB, payload, options.limits)
    state, copies = s.realign(state, groups, n_topo, result)
    split = options.repair_non_manifold == "split" and copies.any()
    if split:
        state = s.offset_copies(state, copies)
    for (name, params), record in zip(ops, result["records"], strict=True):
        steps.append(_pymeshlab_record(name, params, record, bool(split), int(copies.sum())))
    return state


def _pymeshlab_record(name, params, record, split: bool, n_copies: int) -> StepRecord:
    from meshcheck.repair.steps import SPLIT_OFFSET, pymeshlab_changes
    from meshcheck.repair.table import BY_NAME

    filters = [f["filter"] for f in record["filters"]]
    details = {"filters": record["filters"]}
    if record.get("skipped"):
        return StepRecord(name, "pymeshlab", "skipped", record["skipped"], {}, details)
    changes = pymeshlab_changes(record)
    b, a = record["before"], record["after"]
    engine = "pymeshlab"
    describe = BY_NAME[name].describe
    assert describe is not None
    parts = describe(params, b, a, changes)
    if name == "repair-non-manifold" and params["method"] == "split" and split:
        engine = "pymeshlab + meshcheck"
        changes["vertex_copies"] = n_copies
        parts.append(
            f"{n_copies} split vertex copies moved {100 * SPLIT_OFFSET:g} % of the way to "
            "their own fan's centre (meshcheck), so an exact weld cannot join them again"
        )
    status = "applied" if changes and any(v for v in changes.values()) else "no change"
    if b == a:
        status = "no change"
    message = "; ".join(parts) + f" [{', '.join(filters)}]"
    return StepRecord(name, engine, status, message, changes, details)


def manifold_cleanup(state: Any, options: FixOptions, steps: list[StepRecord]) -> Any:
    import numpy as np

    from meshcheck.repair import engines
    from meshcheck.repair import steps as s

    if state.n_faces == 0:
        steps.append(StepRecord("manifold-cleanup", "manifold3d", "skipped", "no faces left"))
        return state
    payload, groups, n_topo = s.engine_input(state)
    result = engines.run_job("manifold3d", engines.MANIFOLD_JOB, payload, options.limits)
    if result["status"] != "NoError":
        steps.append(
            StepRecord(
                "manifold-cleanup",
                "manifold3d",
                "refused",
                f"manifold3d rejects the mesh ({result['status']}): it only accepts an oriented "
                "2-manifold; the mesh is left as the other steps made it",
            )
        )
        return state
    before_faces, before_vertices = state.n_faces, int(payload["vertices"].shape[0])
    before_triples = _vertex_sets(state.faces)
    state, _ = s.realign(state, groups, n_topo, result)
    removed = before_faces - state.n_faces
    merged = before_vertices - int(result["vertices"].shape[0])
    rewired = int((~np.isin(_vertex_sets(state.faces), before_triples)).sum())
    changes = {"faces_removed": removed, "vertices_removed": merged, "faces_rewired": rewired}
    steps.append(
        StepRecord(
            "manifold-cleanup",
            "manifold3d",
            "applied" if removed or merged or rewired else "no change",
            f"manifold3d accepted the mesh; its degenerate-face cleanup removed {removed} "
            f"faces and {merged} vertices and rewired {rewired} faces (edge swaps)",
            changes,
        )
    )
    return state


def _vertex_sets(faces: Any) -> Any:
    """One structured key per face: its sorted vertex ids, so faces compare as sets."""
    import numpy as np

    rows = np.ascontiguousarray(np.sort(faces.astype(np.int64), axis=1))
    return rows.view(np.dtype((np.void, rows.dtype.itemsize * 3))).ravel()


def _write_and_prove(
    request: FixRequest,
    state: Any,
    steps: list[StepRecord],
    blocked: str | None,
    before: Any,
    clock: Any = None,
) -> FixReport:
    from meshcheck.repair import writers

    encoded = writers.encode(state, request.output_format)
    steps.append(
        StepRecord(
            "rewrite",
            "meshcheck",
            "applied",
            f"{request.output_format.upper()}: {encoded.polygons} records"
            + (f"; {'; '.join(encoded.notes)}" if encoded.notes else ""),
            {"records": encoded.polygons, "polygons_rejoined": encoded.rejoined},
        )
    )
    suffix = writers.EXTENSIONS[request.output_format]
    target = request.output or (os.path.splitext(request.input)[0] + suffix)
    notes = _material_notes(state, request, target)
    return prove_and_install(request, encoded, steps, blocked, before, notes, clock=clock)


def prove_and_install(
    request: FixRequest,
    encoded: Any,
    steps: list[StepRecord],
    blocked: str | None,
    before: Any,
    kept_notes: tuple[str, ...] = (),
    objects: tuple[Any, ...] = (),
    clock: Any = None,
) -> FixReport:
    """Prove the encoded bytes by re-checking them, ask for second opinions, and install them
    over OUT (atomically, IN.orig first for --in-place) when the proof passes; `clock`'s
    permission first (past the time limit it never comes: the process is stopped instead)."""
    from meshcheck.repair import engines, writers
    from meshcheck.repair.proof import diff
    from meshcheck.runner import check_bytes

    options = request.options
    suffix = writers.EXTENSIONS[request.output_format]
    target = request.output or (os.path.splitext(request.input)[0] + suffix)
    temp = None
    written = False
    backup_path = None
    verifier = None
    # the second opinions start first, on the other core, while our own check reads the bytes
    second: Any = None
    if options.verify:
        payload: dict[str, Any] = {"data": encoded.data, "name": "written" + suffix}
        if suffix == ".3mf":  # its loader reads objects where they are, not the build
            payload["pymeshlab"] = False
        try:
            second = engines.start_job("verifier", engines.VERIFY_JOB, payload, options.limits)
        except OSError as error:
            verifier = {"error": {"code": "MC020", "message": f"verifier: {error.strerror}"}}
    try:
        # the proof is of the exact bytes to be written, before anything touches the disk
        reader_name = os.path.splitext(target)[0] + suffix
        after = _renamed(check_bytes(reader_name, encoded.data, options.check_options()), target)
        proof = diff(before, after)
        if second is not None and after.status == "ok" and after.stats and after.stats["faces"]:
            job, second = second, None
            try:
                verifier = job.result()
                if suffix == ".3mf":
                    verifier["pymeshlab"] = {
                        "error": "not asked: its 3MF loader does not place the build's objects"
                    }
            except EngineError as error:
                # a second opinion that could not be formed is reported, never the repair's fate
                verifier = {"error": {"code": error.code, "message": error.message}}
        failing = proof.failing_after(Severity.parse(options.fail_on))
        ok = not failing and blocked is None
        if not request.dry_run and (ok or (request.keep_partial and blocked is None)):
            if clock is not None:
                clock.permit()
            if request.in_place and request.backup:
                backup_path = request.input + ".orig"
                writers.backup(request.input, backup_path)
            temp = writers.stage(target, encoded.data)
            writers.install(temp, target)
            temp = None
            written = True
    except OSError as error:
        where = error.filename or target
        return error_report(request, "MC021", f"could not write {where}: {error.strerror}", steps)
    finally:
        writers.discard(temp)
        if second is not None:  # not wanted after all (nothing to judge): stopped
            second.cancel()
    verdict = _verdict(request, proof, failing, blocked, written, target)
    return FixReport(
        input=request.input,
        output=target if not request.dry_run or request.output else request.output,
        output_format=request.output_format,
        dry_run=request.dry_run,
        written=written,
        backup=backup_path,
        steps=tuple(steps),
        proof=proof,
        verifier=verifier,
        kept=encoded.kept + kept_notes,
        dropped=encoded.dropped,
        error=None,
        blocked=blocked,
        verdict=verdict,
        exit_code=0 if ok else 1,
        options=options.to_dict(),
        objects=objects,
    )


def _renamed(report: Any, path: str) -> Any:
    from dataclasses import replace

    return replace(report, path=path)


def _verdict(
    request: FixRequest,
    proof: Proof,
    failing: list[str],
    blocked: str | None,
    written: bool,
    target: str,
) -> str:
    threshold = Severity.parse(request.options.fail_on)
    remaining = [c for c in proof.codes if c.status == "still failing"]
    above = sum(1 for c in remaining if Severity.parse(c.severity) >= threshold)
    below = len(remaining) - above
    counts = (
        f"{len(proof.fixed)} fixed, {above} still failing"
        + (f", {below} still present below --fail-on" if below else "")
        + f", {len(proof.newly_introduced)} newly introduced"
    )
    where = f"wrote {target}" if written else "nothing written"
    if blocked:
        return f"cannot be repaired: {blocked}; {where}"
    if failing:
        fail_on = request.options.fail_on
        hint = "" if written or request.dry_run else " (--keep-partial writes the improved file)"
        if "MC504" in failing and not request.options.resolve_self_intersections:
            hint += (
                "; self-intersections remain: `meshcheck fix --make-solid` (or "
                "--resolve-self-intersections) cuts them and keeps the solid a slicer fills"
            )
        elif "MC504" in failing:
            hint += "; self-intersections remain: see the resolve-self-intersections step"
        return (
            f"not repaired: {', '.join(failing)} remain at --fail-on {fail_on} ({counts}); "
            f"{where}{hint}"
        )
    if request.dry_run:
        return f"dry run: the repair would pass ({counts}); nothing written"
    if not proof.fixed:
        return f"nothing to repair: the output passes ({counts}); {where}"
    return f"repaired: {counts}; {where}"


def _material_notes(state: Any, request: FixRequest, target: str) -> tuple[str, ...]:
    """What OUT's `mtllib` lines need beside it: a material file the input's folder has and
    OUT's folder lacks is named (fix never copies files the mesh only refers to)."""
    mtllib = state.extras.mtllib
    if not mtllib or request.output_format != "obj":
        return ()
    source = os.path.dirname(os.path.abspath(request.input))
    out = os.path.dirname(os.path.abspath(target))
    notes = []
    for line in mtllib:
        for name in line.split()[1:]:
            text = name.decode("utf-8", "replace")
            if os.path.isabs(text) or source == out:
                continue
            if os.path.isfile(os.path.join(source, text)) and not os.path.exists(
                os.path.join(out, text)
            ):
                notes.append(f"mtllib {text}: copy it from {source} beside OUT (fix does not)")
    return tuple(notes)
