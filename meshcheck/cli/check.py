"""`meshcheck check`: wiring only — flags and config into options, paths into files, a run on
supervised workers, the report out, the exit code. The work lives in `meshcheck.batch`,
`meshcheck.runner` and `meshcheck.report`."""

from __future__ import annotations

import contextlib
import os
import stat
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import click

from meshcheck.batch.work import RunPlan
from meshcheck.cli import params
from meshcheck.cli.output import (
    JsonlStream,
    exit_code,
    printable,
    refuse_writing_over_inputs,
    want_color,
    warn,
    write_atomic,
)
from meshcheck.io.registry import EXTENSIONS
from meshcheck.model import ExitCode, FileReport
from meshcheck.options import OPTION_TABLE, CheckOptions
from meshcheck.report import FORMATTERS


@dataclass(frozen=True)
class CheckArgs:
    """The command line of one `check` run, as click parsed it."""

    paths: tuple[str, ...]
    fmt: str
    output: str | None
    select: tuple[str, ...]
    ignore: tuple[str, ...]
    severity: tuple[str, ...]
    fail_on: str | None
    no_weld: bool
    weld_tolerance: float | None
    expect_genus: int | None
    expect_components: int | None
    allow_open: bool | None
    exit_zero: bool
    quiet: bool
    color: bool | None
    timings: bool
    self_intersections: bool | None
    max_file_size: int | None
    max_faces: int | None
    high_degree: int | None
    crack_tolerance: float | None
    needle_ratio: float | None
    printer: str | None
    min_wall: float | None
    unprintable_wall: float | None
    max_overhang: float | None
    build_volume: tuple[float, float, float] | None
    jobs: int | None
    timeout: float | None
    max_memory: str | None
    force_jobs: bool
    include: tuple[str, ...]
    exclude: tuple[str, ...]
    follow_symlinks: bool
    force_exclude: bool
    config_path: str | None
    isolated: bool
    baseline: str | None
    write_baseline: str | None
    cache_dir: str | None
    no_cache: bool
    executor: str
    scheduler: str | None
    thumbnails: str | None


@dataclass(frozen=True)
class RunSettings:
    """How the files are run: workers, limits, cache, cluster."""

    jobs: int
    timeout: float | None
    max_memory: int
    cache_dir: str | None
    scheduler: str | None


@click.command()
@click.argument("paths", nargs=-1, required=True, type=click.Path())
@params.report_format(list(FORMATTERS))
@click.option("-o", "--output", type=click.Path(dir_okay=False), help="Write the report here.")
@click.option("--select", multiple=True, help="Only these codes or prefixes (MC1,MC402).")
@click.option("--ignore", multiple=True, help="Skip these codes or prefixes.")
@click.option(
    "--severity",
    multiple=True,
    metavar="CODE=LEVEL",
    help="Report CODE at LEVEL (error, warning, info) instead of its own severity; repeatable "
    "(config: a [severity] table).",
)
@params.fail_on(None, "Lowest severity that makes the exit code 1  [default: error].")
@click.option("--no-weld", is_flag=True, help="Analyse the authored indices, no weld.")
@params.weld_tolerance("Merge vertices closer than DIST (instead of the exact weld).")
@params.allow_open(None)
@click.option("--exit-zero", is_flag=True, help="Report, but exit 0 whatever is found.")
@click.option("-q", "--quiet", is_flag=True, help="Only files that fail, and the summary.")
@click.option(
    "--color/--no-color", default=None, help="Colour (default: on a TTY, unless NO_COLOR)."
)
@click.option("--timings", is_flag=True, help="Add per-stage timings to the report.")
@click.option(
    "--self-intersections/--no-self-intersections",
    default=None,
    help="Run or skip the face-crossing test (MC504); skipped, the stat is null, never 0  "
    "[default: run].",
)
@params.tunables()
@params.worker_limits()
@params.file_selection()
@click.option(
    "--baseline",
    type=click.Path(dir_okay=False, exists=True),
    help="Report only findings that are new or worse than this baseline.",
)
@click.option(
    "--write-baseline",
    type=click.Path(dir_okay=False),
    help="Record today's findings as the baseline (then exit 0).",
)
@click.option(
    "--cache-dir",
    type=click.Path(file_okay=False),
    default=None,
    help="Result cache folder  [default: the user cache folder].",
)
@click.option("--no-cache", is_flag=True, help="Do not read or write the result cache.")
@click.option(
    "--executor",
    type=click.Choice(["local", "dask"]),
    default="local",
    show_default=True,
    help="Where the per-file work runs.",
)
@click.option(
    "--scheduler",
    metavar="ADDRESS",
    help="Dask scheduler address for --executor dask, e.g. tcp://HOST:8786.",
)
@click.option(
    "--thumbnails",
    type=click.Path(file_okay=False),
    metavar="DIR",
    help="Also write a PNG of each file with its defects into DIR (320×240).",
)
def check(**flags: Any) -> None:
    """Check mesh files (folders stand for the mesh files under them)."""
    args = CheckArgs(**flags)
    config = _config(args)
    unreadable = _unreadable_paths(args)
    options = _options_from(args, config.primary.values)
    files = _files(args, config, unreadable)
    refuse_writing_over_inputs([t for t in (args.output, args.write_baseline) if t], files)
    settings = _run_settings(args, config.primary.values, len(files))
    known = _known_baseline(args.baseline)
    stream_out = args.fmt == "jsonl" and not args.output and not args.write_baseline
    stream = JsonlStream(known) if stream_out else None
    with _views_kept(args.fmt) as views, _thumbnails_kept(args.thumbnails) as thumbs:
        plan = RunPlan(
            cache_dir=settings.cache_dir,
            memory_limit=settings.max_memory,
            view_dir=views,
            thumbnail_dir=thumbs,
        )
        reports = _run(files, options, config, settings, args, stream, plan)
        reports = _with_unreadable(reports, unreadable, options, stream)
        _emit(reports, options, config, args, known, stream, views)


@contextlib.contextmanager
def _thumbnails_kept(folder: str | None) -> Iterator[str | None]:
    """For `--thumbnails DIR`: the folder made; its absolute path for the run plan."""
    if not folder:
        yield None
        return
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as error:
        raise click.UsageError(f"--thumbnails {folder}: {error.strerror}") from None
    yield os.path.abspath(folder)


@contextlib.contextmanager
def _views_kept(fmt: str) -> Iterator[str | None]:
    """For `--format html`: a private folder the workers leave each file's view in (the run
    plan's `view_dir`), removed with everything in it after the report."""
    if fmt != "html":
        yield None
        return
    import shutil
    import tempfile

    folder = tempfile.mkdtemp(prefix="meshcheck-views-")
    try:
        yield folder
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _config(args: CheckArgs) -> Any:
    from meshcheck.batch.config import ConfigError, ConfigSet

    if args.no_weld and args.weld_tolerance is not None:
        raise click.UsageError("--no-weld and --weld-tolerance contradict each other")
    params.positive_tolerance(args.weld_tolerance)
    try:
        return ConfigSet.choose(list(args.paths), args.config_path, args.isolated)
    except ConfigError as error:
        raise click.UsageError(str(error)) from None


def _unreadable_paths(args: CheckArgs) -> dict[str, str]:
    """Paths asked for that exist but cannot be read (they become MC001 records); a missing
    path or one that is not a file or folder is a usage error."""
    unreadable: dict[str, str] = {}
    for path in args.paths:
        try:
            mode = os.stat(path).st_mode
        except FileNotFoundError:
            raise click.UsageError(f"{path!r} does not exist") from None
        except OSError as error:  # too long, a parent that cannot be searched…
            unreadable[path] = f"cannot read ({error.strerror or error})"
            continue
        if not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
            raise click.UsageError(f"{path!r} is not a regular file or folder")
    return unreadable


def _options_from(
    args: CheckArgs, values: dict[str, Any], primary: dict[str, Any] | None = None
) -> CheckOptions:
    """A config's values under the command line's flags (which always win), option by option
    of `meshcheck.options.OPTION_TABLE`: the flag, else the config key, else the default. A
    run-wide option (`fail-on`) comes from the primary config; `--no-weld` turns the weld
    off whatever the tolerance."""
    chosen: dict[str, Any] = {}
    for option in OPTION_TABLE:
        if option.field is None or option.kind == "weld":
            continue
        given = getattr(args, option.field) if option.flag else None
        if option.kind == "codes":
            given = params.check_codes(given or (), f"--{option.name}") or None
        source = primary if option.run_wide and primary is not None else values
        if option.kind == "severities":  # the command line's overrides win, code by code
            given = {**source.get(option.name, {}), **params.severities(given or ())}
            chosen[option.field] = tuple(sorted(given.items()))
            continue
        value = given if given is not None else source.get(option.name) if option.config else None
        if value is not None:
            chosen[option.field] = value
    if args.no_weld:
        chosen.pop("weld_tolerance", None)
    tolerance = chosen.get("weld_tolerance")
    chosen["weld"] = "none" if args.no_weld else ("tolerance" if tolerance else "exact")
    return CheckOptions(**chosen)


def _files(args: CheckArgs, config: Any, unreadable: dict[str, str]) -> list[str]:
    """The mesh files the run covers, sorted (one record per path, so jsonl can stream)."""
    from meshcheck.batch.config import ConfigError
    from meshcheck.batch.discover import Selection, discover

    conf = config.primary.values
    selection = Selection(
        include=args.include or conf.get("include", ()),
        exclude=args.exclude or conf.get("exclude", ()),
        follow_symlinks=args.follow_symlinks,
        # a config's globs are relative to the config's folder (as ruff's are), like its
        # per-file-ignores and expect globs; command-line globs to the folder walked
        include_root=None if args.include else config.primary.root_or_none,
        exclude_root=None if args.exclude else config.primary.root_or_none,
        force_exclude=args.force_exclude,
    )
    others: list[str] = []
    paths = [p for p in args.paths if p not in unreadable]
    found = discover(
        paths,
        selection,
        warn=warn,
        unreadable=unreadable.__setitem__,
        other_meshes=others.append,
    )
    files = sorted(set(found))
    if others and not args.quiet:
        kinds = sorted({os.path.splitext(p)[1].lower() for p in others})
        names = ", ".join(printable(p) for p in sorted(others)[:5])
        click.echo(
            f"meshcheck: warning: {len(others)} mesh file{'s' if len(others) != 1 else ''} "
            f"of a format meshcheck does not read ({' '.join(kinds)}) skipped: {names}"
            + (", …" if len(others) > 5 else ""),
            err=True,
        )
    if not files and not unreadable:
        warn(f"no mesh files ({' '.join(EXTENSIONS)}) found")
    try:
        for path in files:  # every file's own config, read before any work starts
            config.for_file(path)
    except ConfigError as error:
        raise click.UsageError(str(error)) from None
    out, base = args.output, args.write_baseline
    if out and base and os.path.abspath(out) == os.path.abspath(base):
        raise click.UsageError("-o and --write-baseline name the same file; one would be lost")
    return files


def _run_settings(args: CheckArgs, conf: dict[str, Any], n_files: int) -> RunSettings:
    from meshcheck.batch.run import default_jobs

    cache_dir, no_cache = args.cache_dir, args.no_cache
    if args.timings:
        cache_dir, no_cache = None, True  # a cached report has no timings to show
    if cache_dir is None and not no_cache:
        from meshcheck.batch.cache import default_dir

        cache_dir = default_dir()
    if cache_dir and not no_cache and not args.quiet:
        from meshcheck.batch.cache import refusal

        why = refusal(cache_dir)
        if why:
            warn(f"result cache not used: {why}")
    if args.executor == "dask" and not args.scheduler:
        raise click.UsageError("--executor dask needs --scheduler ADDRESS")
    jobs = args.jobs or conf.get("jobs") or default_jobs()
    if jobs > default_jobs() and not args.force_jobs:
        if not args.quiet:
            warn(
                f"-j {jobs} capped at the {default_jobs()} CPUs this process may use "
                "(--force-jobs goes over)"
            )
        jobs = default_jobs()
    max_memory = args.max_memory or str(conf.get("max-memory", "auto"))
    if args.executor == "dask" and str(max_memory).strip().lower() == "auto":
        max_memory = "0"  # the client's RAM says nothing of the cluster's workers
    return RunSettings(
        jobs=jobs,
        timeout=args.timeout or conf.get("timeout"),
        max_memory=params.memory_limit(max_memory, min(jobs, max(1, n_files))),
        cache_dir=None if no_cache else cache_dir,
        scheduler=args.scheduler if args.executor == "dask" else None,
    )


def _known_baseline(path: str | None) -> Any:
    if not path:
        return None
    from meshcheck.batch import baseline

    try:
        return baseline.load(path)
    except baseline.BaselineError as error:
        raise click.UsageError(str(error)) from None


def _cli_fixed(args: CheckArgs) -> frozenset[str]:
    """Options given on the command line, which a config's per-file values never override:
    the table's per-file options (`expect-genus`, …) whose flag was given."""
    return frozenset(
        str(o.field) for o in OPTION_TABLE if o.per_file and getattr(args, str(o.field)) is not None
    )


def _run(
    files: list[str],
    options: CheckOptions,
    config: Any,
    settings: RunSettings,
    args: CheckArgs,
    stream: JsonlStream | None,
    plan: RunPlan,
) -> list[FileReport]:
    """The files on supervised workers; Ctrl-C, SIGTERM and SIGHUP stop the run with a summary
    of what finished and exit 128+signal."""
    from meshcheck.batch.lifetime import exit_status, signal_name, terminate_as_interrupt
    from meshcheck.batch.run import Interrupted

    fixed = _cli_fixed(args)

    def rebase(values: dict[str, Any]) -> CheckOptions:
        """Another config's values as its files' base options (the flags still win)."""
        return _options_from(args, values, config.primary.values)

    def options_for(path: str) -> CheckOptions:
        return config.options_for(path, options, fixed, rebase)

    on_result = stream.add if stream else None
    try:
        with terminate_as_interrupt():
            if settings.scheduler:
                return _run_on_cluster(files, options_for, settings, on_result)
            return _run_locally(files, options_for, settings, plan, args.quiet, on_result)
    except (KeyboardInterrupt, Interrupted) as stop:
        from meshcheck.report import summarize

        done = getattr(stop, "reports", [])
        partial = summarize(done, options.fail_severity)
        click.echo(
            f"\nmeshcheck: {signal_name(stop)}; workers stopped. {partial['files']} of "
            f"{len(files)} files done: {partial['failing']} failing, {partial['errors']} "
            "unreadable",
            err=True,
        )
        sys.exit(exit_status(stop))


def _run_on_cluster(
    files: list[str],
    options_for: Callable[[str], CheckOptions],
    settings: RunSettings,
    on_result: Callable[[int, FileReport], None] | None,
) -> list[FileReport]:
    from meshcheck.batch.executors import ClusterError, ExecutorError, run_dask

    assert settings.scheduler is not None
    try:
        reports = run_dask(
            files,
            options_for,
            settings.scheduler,
            settings.timeout or 60.0,
            settings.cache_dir,
            memory_limit=settings.max_memory,
        )
    except ClusterError as error:  # the cluster failed, not the meshes: one line, exit 3
        click.echo(f"meshcheck: {printable(str(error))}", err=True)
        sys.exit(int(ExitCode.INTERNAL))
    except ExecutorError as error:
        raise click.UsageError(str(error)) from None
    for index, report in enumerate(reports):
        if on_result:
            on_result(index, report)
    return reports


def _run_locally(
    files: list[str],
    options_for: Callable[[str], CheckOptions],
    settings: RunSettings,
    plan: RunPlan,
    quiet: bool,
    on_result: Callable[[int, FileReport], None] | None,
) -> list[FileReport]:
    """Files on local supervised workers (even one: --timeout and crash isolation hold)."""
    from meshcheck.batch.run import run_batch

    if not files:
        return []
    bar: Any = None
    if sys.stderr.isatty() and not quiet and len(files) > 1:
        bar = click.progressbar(
            length=len(files), label="checking", file=sys.stderr, show_pos=True, show_eta=True
        )
        bar.__enter__()
    try:
        return run_batch(
            files,
            options_for,
            jobs=settings.jobs,
            timeout=settings.timeout or 60.0,
            plan=plan,
            progress=(lambda _report: bar.update(1)) if bar else None,
            on_result=on_result,
        )
    finally:
        if bar:
            bar.__exit__(None, None, None)


def _with_unreadable(
    reports: list[FileReport],
    unreadable: dict[str, str],
    options: CheckOptions,
    stream: JsonlStream | None,
) -> list[FileReport]:
    """Paths the user asked for that could not be read, as MC001 records in report order."""
    if not unreadable:
        return reports
    from meshcheck.runner import error_report

    extra = [
        error_report(path, "MC001", reason, options) for path, reason in sorted(unreadable.items())
    ]
    if stream:
        for k, record in enumerate(extra):
            stream.add(len(reports) + k, record)
    return sorted([*reports, *extra], key=lambda r: r.path)


def _emit(
    reports: list[FileReport],
    options: CheckOptions,
    config: Any,
    args: CheckArgs,
    known: Any,
    stream: JsonlStream | None,
    views: str | None = None,
) -> None:
    """Baseline, summary, the report to its place, and the exit code (`views`: the folder
    of the run's kept views, for the HTML page)."""
    from meshcheck.batch import baseline
    from meshcheck.report import formatter, summarize

    if args.write_baseline:
        write_atomic(args.write_baseline, baseline.dump(reports))
    hidden = None
    if known is not None:
        applied = baseline.apply(reports, known)
        hidden = baseline.suppressed(reports, applied)
        reports = applied
    summary = summarize(reports, options.fail_severity)
    if hidden is not None:
        summary["baselined"] = hidden
    exit_zero = args.exit_zero or bool(args.write_baseline)
    if stream:
        stream.finish(summary)
        sys.exit(int(exit_code(reports, options, args.exit_zero)))
    use_color = want_color(args.color, args.output)
    render = formatter(args.fmt)
    extra: dict[str, Any] = {"views": views} if views else {}
    text = render(
        reports, options, summary, color=use_color, quiet=args.quiet, configs=config.used, **extra
    )
    if args.output:
        write_atomic(args.output, text)
    else:
        click.echo(text, nl=False, color=use_color)
    if args.fmt == "github":
        _job_summary(reports, summary, options, args.thumbnails)
    sys.exit(int(exit_code(reports, options, exit_zero)))


def _job_summary(
    reports: list[FileReport], summary: dict[str, Any], options: CheckOptions, folder: str | None
) -> None:
    """With `--format github` in a GitHub Actions job: the files with findings (and their
    thumbnails) appended to the job summary, `$GITHUB_STEP_SUMMARY`."""
    target = os.environ.get("GITHUB_STEP_SUMMARY")
    if not target:
        return
    from meshcheck.report.shared import summary_sentence
    from meshcheck.report.thumbnails import THUMBNAIL_URL_ENV, step_summary

    line = summary_sentence(summary, options.fail_severity.label)
    text = step_summary(reports, line, folder, os.environ.get(THUMBNAIL_URL_ENV))
    try:
        with open(target, "a", encoding="utf-8") as out:
            out.write(text)
    except OSError as error:
        warn(f"GITHUB_STEP_SUMMARY {target}: {error.strerror}")
