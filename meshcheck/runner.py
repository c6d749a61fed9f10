"""Per file: load → weld → topology → selected checks → FileReport; and the batch over paths.

The runner owns the severity policy (defaults, `--allow-open`) and per-file isolation: any
failure becomes an error record with a code, so one bad file never stops a run.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Collection, Iterable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from meshcheck.checks import ALL, BY_CODE
from meshcheck.checks.base import Check
from meshcheck.io import format_of
from meshcheck.model import FileReport, Finding, MeshReadError, Severity, object_label
from meshcheck.options import CheckOptions


@dataclass
class _Run:
    """How one analysis runs: the threads it may use (`threads`, from the run plan: with two
    or more the self-intersection test of a big triangle mesh runs beside the topology) and,
    when `timings`, the clock of its stages and the peak resident memory at the end of each
    (`core.resident`: since the file's read began; not measured where it cannot be)."""

    timings: bool
    threads: int = 1
    marks: dict[str, float] = field(default_factory=dict)
    peaks: dict[str, int] | None = None
    last: float = field(default_factory=time.perf_counter)

    def __post_init__(self) -> None:
        if self.timings:
            from meshcheck.core import resident

            self.peaks = {} if resident.reset_peak() else None
            self.last = time.perf_counter()

    def lap(self, stage: str) -> None:
        if self.timings:
            now = time.perf_counter()
            self.marks[stage] = round(now - self.last, 6)
            if self.peaks is not None:
                from meshcheck.core import resident

                peak = resident.peak_bytes()
                if peak is None:
                    self.peaks = None
                else:
                    self.peaks[stage] = peak
            self.last = time.perf_counter()


def severity_for(check: Check, options: CheckOptions) -> Severity:
    """The policy: the check's default, changed only by its own rule (see `Check.severity_rule`)."""
    return check.severity_under(options)


def error_report(
    path: str, code: str, message: str, options: CheckOptions | None = None
) -> FileReport:
    return FileReport(
        path=path,
        status="error",
        format=format_of(path),
        stats=None,
        findings=(),
        error={"code": code, "message": message},
        verdict=f"unreadable: {BY_CODE[code].name} ({code})" if code in BY_CODE else "unreadable",
    )


#: what a caller may do with a file's analysis before it is freed (`check_path`'s `keep`):
#: called with the report and the Context its checks read (the batch keeps the pictures of
#: the run's own analysis this way; the runner knows nothing of pictures)
Keep = Callable[[FileReport, Any], None]


def check_path(
    path: str, options: CheckOptions, keep: Keep | None = None, threads: int = 1
) -> FileReport:
    """Analyse one file; every failure becomes an error record, never an exception. `keep`
    is given the report and its analysis (a container's build, before its objects are
    analysed one by one); it must not raise. `threads`: how many the analysis may use."""
    return guarded(path, options, lambda: analyse_file(path, options, keep=keep, threads=threads))


def check_bytes(path: str, data: bytes, options: CheckOptions) -> FileReport:
    """Analyse `data` as the contents of `path` (its extension picks the reader), without
    reading or writing any file: `fix` proves the bytes it is about to write this way."""
    from meshcheck.io import reader_for

    def analyse() -> FileReport:
        reader_for(path)
        return analyse_file(path, options, data)

    return guarded(path, options, analyse)


def guarded(path: str, options: CheckOptions, analyse: Callable[[], FileReport]) -> FileReport:
    """Run one analysis; every failure becomes an error record, never an exception."""
    try:
        return analyse()
    except MeshReadError as error:
        return error_report(path, error.code, error.message, options)
    except MemoryError:
        return error_report(path, "MC008", "out of memory while analysing", options)
    except Exception as error:  # a bug in meshcheck: report it, keep the batch going
        message = f"internal error: {type(error).__name__}: {error}"[:500]
        return error_report(path, "MC090", message, options)


def analyse_file(
    path: str,
    options: CheckOptions,
    data: bytes | None = None,
    keep: Keep | None = None,
    threads: int = 1,
) -> FileReport:
    """Read (or take `data` as the contents of `path`) and analyse one file, on up to
    `threads` threads; raises MeshReadError for a file it cannot read (`guarded` turns that
    into a record)."""
    from meshcheck.io import load, load_bytes

    clock = _Run(options.timings, max(1, int(threads)))
    if data is None:
        mesh = load(path, options.max_file_size, options.max_faces)
    else:
        mesh = load_bytes(path, data, options.max_faces)
    if mesh.faces.shape[0] > options.max_faces:
        raise MeshReadError(
            "MC008", f"{mesh.faces.shape[0]} triangles, above --max-faces {options.max_faces}"
        )
    clock.lap("read")
    if keep is None:
        return _with_objects(_analyse_mesh(path, options, mesh, clock), path, options, mesh)
    ctx = _context(path, options, mesh, clock)
    report = _checked(ctx, clock)
    keep(report, ctx)
    del ctx  # a container's objects are analysed next, one at a time
    return _with_objects(report, path, options, mesh)


def _with_objects(report: FileReport, path: str, options: CheckOptions, mesh: Any) -> FileReport:
    """A container's report with one record per object, the objects deciding.

    Each placed object (3MF: a mesh object with its components resolved; glTF: a node's mesh
    with its primitives) is welded and analysed alone; placements of the same mesh (its
    instances) are analysed once, at the first placement, and listed under `instances`. With
    two objects or more, the file's findings are the objects' (each naming its object), the
    build's own (what the reader found: MC0xx; the file-wide expectations and scale: MC203,
    MC405, MC503) and the contact between objects (MC506); the verdict is the worst
    object's. `stats` stay the merged build's (`report` came from the build, each object
    welded only within itself: see `_weld`)."""
    from meshcheck.checks.mc506_objects_in_contact import placed_objects

    if len(mesh.parts) <= 1:
        return report
    placed = placed_objects(mesh.parts)
    groups: dict[str, list[Any]] = {}
    for obj in placed:
        groups.setdefault(obj.key, []).append(obj)
    analysed = [_object_analysis(path, options, mesh, objs) for objs in groups.values()]
    records = tuple(record for record, _ in analysed)
    if len(placed) < 2:  # one object (a mesh of several primitives): the build is the object
        return replace(report, objects=records)
    build = [f for f in report.findings if is_build_finding(f.code)]
    said = {f.code for f in build}
    own = [  # the formats name the object beside the message (`report.shared.object_of`)
        replace(f, object=record["id"])
        for record, findings in analysed
        for f in findings
        if not is_build_finding(f.code) and f.code not in said
    ]
    findings = tuple(sorted([*build, *own], key=_finding_order))  # stable: objects in order
    return replace(
        report,
        objects=records,
        findings=findings,
        verdict=objects_verdict(records, findings, len(placed)),
    )


#: codes the merged build answers for the whole file in a container of several objects: what
#: the reader found (0xx), the expectations the user states for the file (genus, components),
#: its scale (the unit is the file's) and the build volume (the whole plate must fit the
#: printer); MC404 and every other check is the objects'
BUILD_CODES = frozenset({"MC203", "MC405", "MC503", "MC506", "MC603"})


def is_build_finding(code: str) -> bool:
    """Whether a container of several objects takes `code` from its merged build (the file's
    own finding) rather than from its objects."""
    return code.startswith("MC0") or code in BUILD_CODES


def _object_analysis(
    path: str, options: CheckOptions, mesh: Any, instances: list[Any]
) -> tuple[dict[str, Any], tuple[Finding, ...]]:
    """One object of a container analysed on its own at its first placement (its own vertex
    and face numbers in the sample): its record — name, where in the file, transform,
    verdict, stats, findings, every placement of it (`instances`: id and transform) — and its
    findings."""
    from meshcheck.core.mesh import Mesh

    obj = instances[0]
    vertices = slice(obj.first_vertex, obj.first_vertex + obj.n_vertices)
    faces = mesh.faces[obj.first_face : obj.first_face + obj.n_faces] - obj.first_vertex
    normals = mesh.vertex_normals[vertices] if mesh.vertex_normals is not None else None
    alone = Mesh(
        vertices=mesh.vertices[vertices],
        faces=faces,
        vertex_normals=normals,
        source=replace(mesh.source, notes=(), polygons=obj.n_faces, polygon_sizes={3: obj.n_faces}),
    )
    report = _analyse_mesh(path, options, alone, _Run(False))
    record = {
        "name": obj.name,
        "id": obj.ident,
        "transform": _matrix(obj.transform),
        "verdict": report.verdict,
        "stats": report.stats,
        "findings": [f.to_dict() for f in report.findings],
        "instances": [{"id": p.ident, "transform": _matrix(p.transform)} for p in instances],
    }
    return record, report.findings


def _weld(mesh: Any, options: CheckOptions) -> Any:
    """The weld of a read Mesh; a container's objects each welded only within themselves (a
    vertex of one part never fuses with one of another that sits at the same point: contact
    between objects is MC506, not a non-manifold edge). One weld call per placed object."""
    import numpy as np

    from meshcheck.checks.mc506_objects_in_contact import placed_objects
    from meshcheck.core.weld import Weld, weld

    placed = placed_objects(mesh.parts) if len(mesh.parts) > 1 else []
    spans = [(o.first_vertex, o.n_vertices) for o in placed]
    ends = np.cumsum([0] + [n for _, n in spans])  # the parts tile the vertices, in order
    covered = bool(spans) and [s for s, _ in spans] == ends[:-1].tolist()
    covered = covered and int(ends[-1]) == mesh.vertices.shape[0]
    if len(placed) < 2 or options.weld == "none" or not covered:
        return weld(mesh.vertices, options.weld, options.weld_tolerance)
    remaps, offset, merged = [], 0, 0
    for start, count in spans:
        alone = weld(mesh.vertices[start : start + count], options.weld, options.weld_tolerance)
        assert alone.remap is not None
        remaps.append(alone.remap + offset if offset else alone.remap)
        offset += alone.n_welded
        merged += alone.merged
    remap = np.concatenate(remaps)
    return Weld(options.weld, float(options.weld_tolerance), remap, offset, merged)


def _matrix(transform: tuple[float, ...]) -> list[list[float]]:
    return [list(transform[k : k + 4]) for k in range(0, 16, 4)]


def _analyse_mesh(path: str, options: CheckOptions, mesh: Any, clock: Any) -> FileReport:
    """Weld, topology, geometry and the checks of one read Mesh."""
    return _checked(_context(path, options, mesh, clock), clock)


def _context(path: str, options: CheckOptions, mesh: Any, clock: Any) -> Any:
    """Weld, topology and geometry of one read Mesh: the Context the checks read."""
    import numpy as np

    from meshcheck.core import geometry, topology
    from meshcheck.core.weld import first_vertex_of

    welded = _weld(mesh, options)  # a container: each object only within itself
    assert welded.remap is not None  # freed only below, once applied
    # an STL's faces are its corners in order: the welded faces are the weld map itself
    faces = welded.remap.reshape(-1, 3) if mesh.corner_soup else welded.remap[mesh.faces]
    clock.lap("weld")
    if mesh.face_source is not None and any(int(n) >= 4 for n in mesh.source.polygon_sizes):
        return _polygon_context(path, options, mesh, welded, faces, clock)
    degenerate = topology.degenerate_mask(faces)
    analysed = np.flatnonzero(~degenerate)
    tri = faces if analysed.size == faces.shape[0] else faces[analysed]
    seen = np.zeros(welded.n_welded, dtype=bool)
    seen[faces.reshape(-1)] = True
    used_any = int(seen.sum())  # welded vertices used by any face, degenerate ones included
    file_vertex = first_vertex_of(welded.remap, welded.n_welded)
    del faces, seen  # big meshes: 24 bytes per triangle that nothing reads again
    welded = replace(welded, remap=None)  # applied; 8 bytes per file vertex freed
    if tri.shape[0] >= locality_min_faces():
        tri, analysed, file_vertex = _reorder(mesh, tri, analysed, file_vertex)
        clock.lap("reorder")
    points = mesh.vertices[file_vertex]  # welded positions: one copy for every pass below
    early = _early_crossings(points, tri, options, clock.threads)
    topo = topology.build(tri, welded.n_welded)
    # "earlier" means earlier in the file; `analysed` holds each face's file position
    duplicate = topology.repeated_faces(tri, topo.twin_candidates, analysed)
    clock.lap("topology")
    used = np.zeros(welded.n_welded, dtype=bool)
    used[tri.reshape(-1)] = True
    geom = geometry.measure(points, tri, used)
    zero_area = _zero_area(geom, options)
    clock.lap("geometry")
    repeats = None
    if duplicate.size:
        n = tri.shape[0]
        repeats = (tri.reshape(-1), np.full(n, 3), np.arange(0, 3 * n, 3))
    if early is not None and not duplicate.size and geom.finite:
        crossing = early.result()
    else:
        crossing = _crossings(points, tri, geom.finite, options, None, repeats)
    clock.lap("self_intersections")
    return _assemble(
        path, options, mesh, welded, clock, topo, geom, (points, tri), crossing,
        counts=(int(degenerate.sum()), int(duplicate.size), used_any),
        fields=dict(
            analysed_faces=analysed, degenerate_faces=np.flatnonzero(degenerate),
            duplicate_faces=duplicate, zero_area=zero_area, file_vertex=file_vertex,
            points=points,
        ),
    )  # fmt: skip


#: triangles from which the self-intersection test is worth a thread of its own (when the run
#: plan gives the analysis two or more)
THREADED_MIN_FACES = 100_000


def _early_crossings(points: Any, triangles: Any, options: CheckOptions, threads: int) -> Any:
    """The self-intersection test started in a second thread (its kernels and numpy release
    the GIL) while topology and geometry run, or None where it is not worth it. Its answer is
    used unless the file has repeated faces, which the count must know of first (rare): then
    the test runs again, after the topology, exactly as without the thread."""
    import numpy as np

    if threads < 2 or triangles.shape[0] < THREADED_MIN_FACES or not options.self_intersections:
        return None
    if not np.isfinite(points).all():
        return None
    from concurrent.futures import ThreadPoolExecutor

    pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="meshcheck-crossings")
    try:
        future = pool.submit(_crossings, points, triangles, True, options)
    except RuntimeError:  # no thread can start (a tight --max-memory): run it in turn
        return None
    finally:
        pool.shutdown(wait=False)
    return future


def _crossings(
    points: Any,
    triangles: Any,
    finite: bool,
    options: CheckOptions,
    unit: Any = None,
    repeats: Any = None,
) -> Any:
    """The exact self-intersection answer (`meshcheck.core.crossings`) in measured-face ids,
    or None when the test does not run (asked off, or coordinates that are not finite).

    `unit` maps each triangle to its polygon (a polygon mesh: pairs are counted per polygon,
    and a polygon is named by its first measured triangle); `repeats` is `(cycles, sizes,
    starts)` of the units when some repeat another's vertex set (counted, not listed)."""
    if not options.self_intersections or not finite:
        return None
    from dataclasses import replace

    import numpy as np

    from meshcheck.core import crossings
    from meshcheck.core.polygons import vertex_set_classes

    rep = vertex_set_classes(*repeats) if repeats is not None else None
    found = crossings.find(points, triangles, unit, rep)
    if unit is None:
        return found
    first = np.full(int(unit.max()) + 1 if unit.size else 0, -1, dtype=np.int64)
    first[unit[::-1]] = np.arange(unit.size - 1, -1, -1, dtype=np.int64)
    faces = first[found.faces]
    return replace(found, pairs=first[found.pairs], faces=faces[faces >= 0])


def _crossing_counts(found: Any) -> tuple[int, int, int] | None:
    """(pairs, faces in any pair, pairs that cross only in meshcheck's triangulation of
    non-planar polygons) for the stats."""
    return None if found is None else (found.n_pairs, found.n_faces, found.n_dependent)


def _print_readiness(
    mesh: Any, points: Any, triangles: Any, finite: bool, file_stats: dict, options: CheckOptions
) -> Any:
    """Print readiness of the measured triangles (`core.printability.print_readiness`) when a
    printer profile or a print option is given, its stats filled into `file_stats`; None when
    it is off. Lengths are in millimetres: a 3MF or glTF file's declared unit is converted,
    other formats are taken to be in millimetres already (MC503 warns of a likely other unit)."""
    profile = options.print_profile
    if profile is None or not finite:
        return None
    from meshcheck.core.printability import print_readiness
    from meshcheck.io.scene import MM_PER_UNIT

    unit = mesh.source.unit
    scale = MM_PER_UNIT.get(unit, 1.0) if unit is not None else 1.0
    solid = bool(
        file_stats["closed"]
        and file_stats["winding_consistent"]
        and file_stats["non_manifold_edges"] == 0
        and file_stats["self_intersections"] == 0  # (None: not tested, so not known)
    )
    result = print_readiness(points * scale, triangles, profile, solid)
    thinnest = result.min_wall_thickness
    file_stats.update(
        min_wall_thickness=None if thinnest is None else round(thinnest, 6),
        thin_wall_area=None if result.thin_wall_area is None else round(result.thin_wall_area, 6),
        overhang_area=None if result.overhang_area is None else round(result.overhang_area, 6),
        build_volume_fit=None if result.fit is None else bool(result.fit.fits_as_is),
    )
    return result


def _polygon_context(
    path: str, options: CheckOptions, mesh: Any, welded: Any, faces: Any, clock: Any
) -> Any:
    """A file with polygons of 4+ sides: topology on the polygons' sides (see
    `meshcheck.core.polygons`), geometry on a triangulation inside each polygon."""
    import numpy as np

    from meshcheck.core import geometry, topology
    from meshcheck.core.polygons import build, inner_triangulation
    from meshcheck.core.weld import first_vertex_of

    n_real = welded.n_welded
    file_vertex = first_vertex_of(welded.remap, n_real)
    points_real = mesh.vertices[file_vertex]
    shape = build(faces, mesh.face_source, n_real, points_real)
    # geometry on a triangulation whose diagonals stay inside each polygon, row for row
    inner = inner_triangulation(shape, faces, points_real)
    degenerate = topology.degenerate_mask(inner)  # geometry leaves these out
    geo_faces = np.flatnonzero(~degenerate)
    geo_tri = inner[geo_faces]
    seen = np.zeros(n_real, dtype=bool)
    seen[faces.reshape(-1)] = True
    used_any = int(seen.sum())
    topo = topology.build(shape.tri, n_real + shape.n_virtual)
    clock.lap("topology")
    used = np.zeros(n_real, dtype=bool)
    used[geo_tri.reshape(-1)] = True
    geom = geometry.measure(points_real, geo_tri, used)
    zero_area = _zero_area(geom, options)
    clock.lap("geometry")
    polygon_of_geo = shape.polygon_of_fan[geo_faces]
    repeats = None
    if shape.duplicate_polygons.size:
        repeats = (shape.cycles, shape.sizes, shape.starts)
    crossing = _crossings(points_real, geo_tri, geom.finite, options, polygon_of_geo, repeats)
    clock.lap("self_intersections")
    duplicate = shape.first_tri[shape.duplicate_polygons]
    duplicate = duplicate[duplicate >= 0]
    sides = shape.side_mask(topo.edges)
    tri_of_geo = shape.first_tri[polygon_of_geo]
    geo_component = np.where(tri_of_geo >= 0, topo.face_component[np.maximum(tri_of_geo, 0)], -1)
    return _assemble(
        path, options, mesh, welded, clock, topo, geom, (points_real, geo_tri), crossing,
        counts=(int(shape.degenerate_polygons.size), int(duplicate.size), used_any),
        stats_extra=dict(
            n_real=n_real, polygons=shape.n_polygons, degree=shape.degree(topo.edges[sides]),
            sides=sides,
        ),
        fields=dict(
            analysed_faces=shape.fan_of_tri,
            degenerate_faces=shape.first_fan[shape.degenerate_polygons],
            duplicate_faces=duplicate, zero_area=zero_area, file_vertex=file_vertex,
            geometry_faces=geo_faces, geometry_component=geo_component,
            points=np.concatenate([points_real, shape.virtual_points]), n_real=n_real,
            polygon_shape=shape, polygon_of_geometry=polygon_of_geo,
        ),
        cache={"sides": sides},
    )  # fmt: skip


def _assemble(
    path: str,
    options: CheckOptions,
    mesh: Any,
    welded: Any,
    clock: Any,
    topo: Any,
    geom: Any,
    measured: tuple[Any, Any],
    crossing: Any,
    counts: tuple[int, int, int],
    fields: dict[str, Any],
    stats_extra: dict[str, Any] | None = None,
    cache: dict[str, Any] | None = None,
) -> Any:
    """The one end of both builders (triangle and polygon files): the file's stats, its print
    readiness on the measured triangles (`measured`: their points and triangles) and the
    Context the checks read. `counts`: degenerate and repeated faces (or polygons) and the
    welded vertices any face uses; `fields`, `stats_extra` and `cache`: what the builder's
    kind of file adds."""
    from meshcheck.checks.base import Context
    from meshcheck.core import stats

    degenerate, duplicate, used_any = counts
    file_stats = stats.compute(
        mesh, welded, topo, geom, degenerate, duplicate, fields["zero_area"], used_any,
        crossings=_crossing_counts(crossing), **(stats_extra or {}),
    )  # fmt: skip
    points, triangles = measured
    printing = _print_readiness(mesh, points, triangles, geom.finite, file_stats, options)
    if printing is not None:
        clock.lap("print_readiness")
    return Context(
        path=path, mesh=mesh, weld=welded, topo=topo, geom=geom, options=options,
        stats=file_stats, crossings=crossing, cache={**(cache or {}), "print": printing},
        **fields,
    )  # fmt: skip


def inspect(path: str, options: CheckOptions) -> tuple[FileReport, Any]:
    """The file's report and the analysis behind it (the `Context` its checks read), for the
    views that draw the defects on the model (HTML, PNG). Raises MeshReadError like `load`."""
    from meshcheck.io import load

    mesh = load(path, options.max_file_size, options.max_faces)
    ctx = _context(path, options, mesh, _Run(False))
    report = _with_objects(_checked(ctx, _Run(False)), path, options, mesh)
    return report, ctx


def _checked(ctx: Any, clock: Any) -> FileReport:
    """Run the catalogue on a built Context and assemble the file's report."""
    findings = tuple(sorted(_run_checks(ctx, ctx.options), key=_finding_order))
    clock.lap("checks")
    return FileReport(
        path=ctx.path,
        status="ok",
        format=ctx.mesh.source.format,
        stats=ctx.stats,
        findings=findings,
        source=_source_dict(ctx.mesh),
        timings=clock.marks if ctx.options.timings else None,
        memory=clock.peaks if ctx.options.timings else None,
        verdict=verdict(
            ctx.stats,
            findings,
            int((~ctx.topo.loop_closed).sum()),
            ctx.options.is_selected,
            _unselected_defects(ctx),
        ),
    )


#: the checks a verdict's "solid" rests on (closed, manifold, oriented, outward, not
#: crossing itself), each also a phrase of the verdict when it reports
SOLID_CHECKS = ("MC101", "MC102", "MC103", "MC301", "MC401", "MC402", "MC403", "MC504")


def _unselected_defects(ctx: Any) -> frozenset[str]:
    """The checks of `SOLID_CHECKS` that --select/--ignore switched off but would report on
    this file: the verdict must not name their defects, nor call the file a solid."""
    hidden = set()
    for code in SOLID_CHECKS:  # a handful of checks, not a loop over the mesh
        run = BY_CODE[code].run
        if run is not None and not ctx.options.is_selected(code) and next(iter(run(ctx)), None):
            hidden.add(code)
    return frozenset(hidden)


def _run_checks(ctx: Any, options: CheckOptions) -> Iterator[Finding]:
    for check in ALL:
        if check.run is None or not options.is_selected(check.code):
            continue
        severity = severity_for(check, options)
        overridden = check.code in dict(options.severity)
        for diag in check.run(ctx):
            graded = severity
            if diag.severity is not None and not overridden:
                graded = Severity.parse(diag.severity)
            yield Finding(check.code, check.name, graded, diag.message, diag.count, diag.sample)


def _finding_order(finding: Finding) -> tuple[int, str]:
    return (-int(finding.severity), finding.code)


def locality_min_faces() -> int:
    """Face count from which ids are renumbered for cache locality (a test can lower it)."""
    from meshcheck.core import locality

    return locality.MIN_FACES


def _reorder(mesh: Any, tri: Any, analysed: Any, file_vertex: Any):
    """Renumber welded vertices and analysed faces along a space-filling curve.

    The maps back to the file are carried along (`analysed` → triangle, `file_vertex` →
    file vertex), so samples and stats are exactly those of the file's own numbering. The
    Weld keeps its own numbering; nothing after this point reads its remap.
    """
    import numpy as np

    from meshcheck.core.locality import spatial_order

    rank, face_order, tri = spatial_order(mesh.vertices[file_vertex], tri)
    old_of_new = np.empty(rank.size, dtype=np.int64)
    old_of_new[rank] = np.arange(rank.size, dtype=np.int64)
    return tri, analysed[face_order], file_vertex[old_of_new]


def _file_size(path: str) -> int:
    import os

    try:
        return os.stat(path).st_size
    except OSError:
        return 0  # the reader reports why the file cannot be read


def _zero_area(geom: Any, options: CheckOptions) -> Any:
    """Per measured face: doubled area at most `zero_area_ratio` × its longest edge squared
    (none when the geometry is not finite)."""
    import numpy as np

    with np.errstate(all="ignore"):
        lengths = geom.edge_length
        longest = np.maximum(np.maximum(lengths[:, 0], lengths[:, 1]), lengths[:, 2])
        zero_area = 2 * geom.face_area <= options.zero_area_ratio * longest**2
    if not geom.finite:
        zero_area[:] = False
    return zero_area


def _source_dict(mesh: Any) -> dict[str, Any]:
    source = mesh.source
    return {
        "encoding": source.encoding,
        "float_precision": source.float_precision,
        "file_vertices": int(mesh.vertices.shape[0]),
        "polygons": source.polygons,
        "polygon_sizes": {str(k): v for k, v in sorted(source.polygon_sizes.items())},
        "notes": list(source.notes),
    }


def verdict(
    stats: dict[str, Any],
    findings: Iterable[Finding],
    open_paths: int = 0,
    selected: Callable[[str], bool] | None = None,
    unselected_defects: Collection[str] = (),
) -> str:
    """One line in plain words: what the file is, or its main problems.

    `open_paths` are boundary loops that do not close (they end at a non-manifold edge).
    `selected` says which checks --select/--ignore kept: a defect whose check was switched
    off is not named (the user asked not to hear of it). `unselected_defects` are those
    switched-off checks that would have reported: a closed file with one is still no solid,
    so it is called a surface and the verdict says which test was not selected — never a
    defect the user deselected, never a "solid" that was not shown to be one.
    """
    findings = list(findings)
    chosen = selected or (lambda _code: True)
    if stats["faces"] == 0:
        return "empty: no faces"
    if stats["faces"] == stats["degenerate_faces"]:
        return "empty: every face is degenerate"
    problems = []
    counts = dict(stats, holes=stats["boundary_loops"] - open_paths, open_paths=open_paths)
    parts = [
        ("holes", "MC101", "hole", "holes"),
        ("open_paths", "MC101", "open boundary path", "open boundary paths"),
        ("non_manifold_edges", "MC102", "non-manifold edge", "non-manifold edges"),
        ("non_manifold_vertices", "MC301", "pinch vertex", "pinch vertices"),
        ("duplicate_faces", "MC103", "duplicate face", "duplicate faces"),
    ]
    for key, code, one, many in parts:
        n = counts[key]
        if n and chosen(code):
            problems.append(f"{n} {one if n == 1 else many}")
    codes = {f.code for f in findings}
    if "MC401" in codes:
        problems.append("non-orientable")
    elif not stats["winding_consistent"] and chosen("MC402"):
        flip = next((f.count for f in findings if f.code == "MC402"), None)
        faces = f"{flip} face" + ("" if flip == 1 else "s")
        if flip:
            problems.append(f"{faces} wound inconsistently")
        elif stats["orientable"]:  # (not orientable: MC401's defect, which is switched off)
            problems.append("inconsistent winding")
    if "MC403" in codes:
        problems.append("inside out")
    crossings = stats.get("self_intersections")
    # pairs that cross only in meshcheck's triangulation of non-planar polygons (MC505)
    dependent = stats.get("triangulation_dependent_crossings")
    if dependent is None:
        dependent = next((f.count for f in findings if f.code == "MC505"), 0)
    if crossings:
        crossings -= dependent
    if crossings and chosen("MC504"):  # deselected: not named, but no solid either (below)
        problems.append(f"self-intersecting ({crossings} face pair{'s' if crossings > 1 else ''})")
    said = {"MC101", "MC102", "MC103", "MC301", "MC401", "MC402", "MC403", "MC504"}
    for f in findings:  # other errors (NaN coordinates, an expectation unmet) are named too
        if f.severity == Severity.ERROR and f.code not in said:
            problems.append(f"{f.name} ({f.code})")
            said.add(f.code)
    comps = stats["components"]
    shells = f"{comps} component" + ("" if comps == 1 else "s")
    if not problems:
        genus = stats["genus"]
        oriented = " oriented" if stats["orientable"] and stats["winding_consistent"] else ""
        notes = []  # why a closed surface is not called a solid
        if stats["closed"] and stats.get("self_intersections") is None:
            notes.append("self-intersections not tested")
        hidden = sorted(set(unselected_defects))
        if hidden:
            names = " and ".join(BY_CODE[code].name for code in hidden)
            many = "s" if len(hidden) > 1 else ""
            notes.append(f"{names} test{many} ({', '.join(hidden)}) not selected")
        noun = "solid" if stats["closed"] and not notes else "surface"
        shape = "closed" if stats["closed"] else "open" if stats["boundary_edges"] else ""
        kind = f"{shape}{oriented} {noun}".strip()
        kind += f" ({'; '.join(notes)})" if notes else ""
        if dependent:
            depend = "crossing depends" if dependent == 1 else "crossings depend"
            shells += f", but {dependent} {depend} on how non-planar polygons are triangulated"
        return f"{kind}, genus {genus}, {shells}" if genus is not None else f"{kind}, {shells}"
    return ", ".join(problems) + f" ({shells})"


def objects_verdict(
    objects: Sequence[dict[str, Any]], findings: Iterable[Finding], placements: int
) -> str:
    """A container of several objects in one line: the worst objects and their verdicts (or,
    when no object has an error or a warning, what the objects are), then the file's own
    errors and the contact between objects. `objects` are the object records (each mesh
    once), `findings` the file's (objects' findings name theirs in `object`), `placements`
    how many objects the build places, instances included."""
    findings = list(findings)
    n = len(objects)
    noun = f"{n} object{'s' if n != 1 else ''}"
    if placements > n:
        noun += f" ({placements} placements)"
    worst: dict[str, Severity] = {}
    for f in findings:
        if f.object is not None:
            worst[f.object] = max(worst.get(f.object, f.severity), f.severity)
    top = max(worst.values(), default=None)
    if top is not None and top >= Severity.WARNING:
        bad = [o for o in objects if worst.get(o["id"]) == top]
        shown = "; ".join(f"{object_label(o)}: {o['verdict']}" for o in bad[:3])
        word = "errors" if top == Severity.ERROR else "warnings"
        text = f"{len(bad)} of {noun} with {word}: {shown}" + ("; …" if len(bad) > 3 else "")
    else:
        kinds = list(dict.fromkeys(o["verdict"] for o in objects))
        if len(kinds) == 1:
            text = f"{noun}, each: {kinds[0]}" if n > 1 else f"{noun}: {kinds[0]}"
        else:
            shown = "; ".join(f"{object_label(o)}: {o['verdict']}" for o in objects[:3])
            text = f"{noun}: {shown}" + ("; …" if n > 3 else "")
    extras: dict[str, None] = {}
    for f in findings:  # the file's own errors (a NaN coordinate, an expectation unmet)
        if f.object is None and f.severity == Severity.ERROR:
            extras[f"{f.name} ({f.code})"] = None
    contact = next((f for f in findings if f.code == "MC506"), None)
    if contact is not None:
        extras[f"{contact.count} pair{'s' if contact.count != 1 else ''} of objects in contact"] = (
            None
        )
    return text + "".join(f"; {extra}" for extra in extras)
