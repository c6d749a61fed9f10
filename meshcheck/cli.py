"""The command line: parse options with click, build CheckOptions, run, render, exit.

Nothing is computed here. `--version`, `rules` and `explain` never import numpy: the analysis
stack is imported only when `check` runs.
"""

from __future__ import annotations

import os
import re
import stat
import sys

import click

from meshcheck._version import __version__
from meshcheck.exitcodes import ExitCode
from meshcheck.report import FORMATTERS

_SIZE = re.compile(r"^\s*(\d+(?:\.\d+)?)\s*([KMGT]i?B?|B)?\s*$", re.IGNORECASE)
_UNITS = {"": 1, "B": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}


class ByteSize(click.ParamType):
    """Sizes like 4GiB, 500M, 1024."""

    name = "size"

    def convert(self, value, param, ctx):  # type: ignore[override]
        if isinstance(value, int):
            return value
        match = _SIZE.match(str(value))
        if not match:
            self.fail(f"{value!r} is not a size (e.g. 4GiB, 500M, 1024)", param, ctx)
        unit = (match.group(2) or "").upper()[:1]
        return int(float(match.group(1)) * _UNITS[unit])


#: Below this a worker cannot even import numpy (measured: 64 MiB fails, 128 MiB starts).
MIN_WORKER_MEMORY = 128 << 20


def _memory_limit(value: str, workers: int) -> int:
    """--max-memory in bytes: "auto" shares 80 % of RAM among the workers, 0 is no limit, and
    a limit no worker could start under is a usage error (it would turn every file into MC090)."""
    from meshcheck.batch import memory_share

    if str(value).strip().lower() == "auto":
        return memory_share(workers)
    size = ByteSize().convert(value, None, None)
    if size and size < MIN_WORKER_MEMORY:
        raise click.BadParameter(
            f"{value!r} is below the {MIN_WORKER_MEMORY >> 20} MiB a worker needs to start "
            "(0: no limit)",
            param_hint="--max-memory",
        )
    return size


def _codes(values: tuple[str, ...], option: str) -> tuple[str, ...]:
    from meshcheck.checks import ALL, nearest

    codes: list[str] = []
    for value in values:
        for part in value.split(","):
            part = part.strip().upper()
            if not part:
                continue
            if not any(c.code.startswith(part) for c in ALL):
                hint = ", ".join(nearest(part)) or "see `meshcheck rules`"
                raise click.BadParameter(
                    f"no check code matches {part!r} (nearest: {hint})", param_hint=option
                )
            codes.append(part)
    return tuple(codes)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, "-V", "--version", prog_name="meshcheck")
def main() -> None:
    """Validate triangle meshes (STL, OBJ, PLY, OFF): holes, non-manifold edges, orientation,
    genus — with stable check codes, JSON reports and exact exit codes for CI."""


@main.command()
@click.argument("paths", nargs=-1, required=True, type=click.Path())
@click.option(
    "--format",
    "fmt",
    type=click.Choice(list(FORMATTERS)),
    default="text",
    show_default=True,
    help="Report format.",
)
@click.option("-o", "--output", type=click.Path(dir_okay=False), help="Write the report here.")
@click.option("--select", multiple=True, help="Only these codes or prefixes (MC1,MC402).")
@click.option("--ignore", multiple=True, help="Skip these codes or prefixes.")
@click.option(
    "--fail-on",
    type=click.Choice(["error", "warning", "info"]),
    default=None,
    help="Lowest severity that makes the exit code 1  [default: error].",
)
@click.option("--no-weld", is_flag=True, help="Analyse the authored indices, no weld.")
@click.option(
    "--weld-tolerance",
    type=float,
    metavar="DIST",
    help="Merge vertices closer than DIST (instead of the exact weld).",
)
@click.option("--expect-genus", type=click.IntRange(min=0), metavar="N")
@click.option("--expect-components", type=click.IntRange(min=0), metavar="N")
@click.option(
    "--allow-open", is_flag=True, default=None, help="Open surfaces are intended: holes are info."
)
@click.option("--exit-zero", is_flag=True, help="Report, but exit 0 whatever is found.")
@click.option("-q", "--quiet", is_flag=True, help="Only files that fail, and the summary.")
@click.option(
    "--color/--no-color", default=None, help="Colour (default: on a TTY, unless NO_COLOR)."
)
@click.option("--timings", is_flag=True, help="Add per-stage timings to the report.")
@click.option("--max-file-size", type=ByteSize(), default="4GiB", show_default=True)
@click.option("--max-faces", type=click.IntRange(min=1), default=200_000_000, show_default=True)
@click.option(
    "--high-degree",
    type=click.IntRange(min=3),
    default=32,
    show_default=True,
    help="Vertex degree above which MC302 reports.",
)
@click.option(
    "--crack-tolerance",
    type=click.FloatRange(min=0),
    default=1e-6,
    show_default=True,
    help="Hairline-crack distance as a fraction of the bounding-box diagonal.",
)
@click.option(
    "-j",
    "--jobs",
    type=click.IntRange(min=1),
    default=None,
    help="Worker processes  [default: the CPU count].",
)
@click.option(
    "--timeout",
    type=click.FloatRange(min=0, min_open=True),
    default=None,
    help="Seconds per file before its worker is stopped (MC010)  [default: 60].",
)
@click.option(
    "--max-memory",
    type=str,
    default="auto",
    help="Address-space limit per worker, e.g. 8GiB; auto: 80% of RAM shared by the workers "
    "(at least 512MiB); 0: none.",
)
@click.option(
    "--force-jobs",
    is_flag=True,
    help="Allow -j above the CPU count (otherwise capped at it).",
)
@click.option("--include", multiple=True, help="Only files matching these gitignore-style globs.")
@click.option("--exclude", multiple=True, help="Skip files matching these gitignore-style globs.")
@click.option("--follow-symlinks", is_flag=True, help="Follow symlinks when walking folders.")
@click.option(
    "--force-exclude",
    is_flag=True,
    help="Apply exclude to files named on the command line too (for pre-commit and editors).",
)
@click.option(
    "--config",
    "config_path",
    type=click.Path(dir_okay=False, exists=True),
    help="Config file (default: meshcheck.toml or pyproject.toml, searched upward).",
)
@click.option("--isolated", is_flag=True, help="Ignore config files.")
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
def check(
    paths,
    fmt,
    output,
    select,
    ignore,
    fail_on,
    no_weld,
    weld_tolerance,
    expect_genus,
    expect_components,
    allow_open,
    exit_zero,
    quiet,
    color,
    timings,
    max_file_size,
    max_faces,
    high_degree,
    crack_tolerance,
    jobs,
    timeout,
    max_memory,
    force_jobs,
    include,
    exclude,
    follow_symlinks,
    force_exclude,
    config_path,
    isolated,
    baseline,
    write_baseline,
    cache_dir,
    no_cache,
    executor,
    scheduler,
) -> None:
    """Check mesh files (folders stand for the mesh files under them)."""
    from meshcheck.batch import default_jobs
    from meshcheck.config import ConfigError, ConfigSet
    from meshcheck.options import CheckOptions

    try:
        config = ConfigSet.choose(list(paths), config_path, isolated)
    except ConfigError as error:
        raise click.UsageError(str(error)) from None
    conf = config.primary.values
    if no_weld and weld_tolerance is not None:
        raise click.UsageError("--no-weld and --weld-tolerance contradict each other")
    if weld_tolerance is not None and not weld_tolerance > 0:
        raise click.BadParameter("must be > 0", param_hint="--weld-tolerance")
    unreadable_paths: dict[str, str] = {}  # paths asked for that cannot be read: records
    for path in paths:
        try:
            mode = os.stat(path).st_mode
        except FileNotFoundError:
            raise click.UsageError(f"{path!r} does not exist") from None
        except OSError as error:  # too long, a parent that cannot be searched…
            unreadable_paths[path] = f"cannot read ({error.strerror or error})"
            continue
        if not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
            raise click.UsageError(f"{path!r} is not a regular file or folder")
    paths = tuple(p for p in paths if p not in unreadable_paths)

    def options_from(values: dict) -> CheckOptions:
        """A config's values under the command line's flags (which always win)."""
        tolerance = weld_tolerance
        if tolerance is None and not no_weld:
            tolerance = values.get("weld-tolerance")
        return CheckOptions(
            weld="none" if no_weld else ("tolerance" if tolerance else "exact"),
            weld_tolerance=tolerance or 0.0,
            select=_codes(select, "--select") or values.get("select", ()),
            ignore=_codes(ignore, "--ignore") or values.get("ignore", ()),
            fail_on=fail_on or conf.get("fail-on", "error"),  # a run setting: the primary's
            expect_genus=expect_genus,
            expect_components=expect_components,
            allow_open=values.get("allow-open", False) if allow_open is None else allow_open,
            timings=timings,
            max_file_size=max_file_size,
            max_faces=max_faces,
            high_degree=high_degree,
            crack_tolerance=crack_tolerance,
        )

    options = options_from(conf)
    config.rebase = options_from
    from meshcheck.discover import Selection, discover

    selection = Selection(
        include=tuple(include) or conf.get("include", ()),
        exclude=tuple(exclude) or conf.get("exclude", ()),
        follow_symlinks=follow_symlinks,
        # a config's globs are relative to the config's folder (as ruff's are), like its
        # per-file-ignores and expect globs; command-line globs to the folder walked
        include_root=None if include else config.primary.root_or_none,
        exclude_root=None if exclude else config.primary.root_or_none,
        force_exclude=force_exclude,
    )
    others: list[str] = []
    files = sorted(  # one record per path, in report order (so jsonl can stream in it)
        set(
            discover(
                paths,
                selection,
                warn=lambda m: click.echo(f"meshcheck: warning: {_printable(m)}", err=True),
                unreadable=unreadable_paths.__setitem__,
                other_meshes=others.append,
            )
        )
    )
    if others and not quiet:
        kinds = sorted({os.path.splitext(p)[1].lower() for p in others})
        names = ", ".join(_printable(p) for p in sorted(others)[:5])
        click.echo(
            f"meshcheck: warning: {len(others)} mesh file{'s' if len(others) != 1 else ''} "
            f"of a format meshcheck does not read ({' '.join(kinds)}) skipped: {names}"
            + (", …" if len(others) > 5 else ""),
            err=True,
        )
    if not files and not unreadable_paths:
        click.echo("meshcheck: warning: no mesh files (.stl .obj .ply .off) found", err=True)
    try:
        for path in files:  # every file's own config, read before any work starts
            config.for_file(path)
    except ConfigError as error:
        raise click.UsageError(str(error)) from None
    if output and write_baseline and os.path.abspath(output) == os.path.abspath(write_baseline):
        raise click.UsageError("-o and --write-baseline name the same file; one would be lost")
    _refuse_writing_over_inputs([t for t in (output, write_baseline) if t], files)
    if timings:
        cache_dir, no_cache = None, True  # a cached report has no timings to show
    if cache_dir is None and not no_cache:
        from meshcheck.cache import default_dir

        cache_dir = default_dir()
    if cache_dir and not no_cache and not quiet:
        from meshcheck.cache import refusal

        why = refusal(cache_dir)
        if why:
            click.echo(f"meshcheck: warning: result cache not used: {_printable(why)}", err=True)
    if executor == "dask" and not scheduler:
        raise click.UsageError("--executor dask needs --scheduler ADDRESS")
    jobs = jobs or conf.get("jobs") or default_jobs()
    if jobs > default_jobs() and not force_jobs:
        if not quiet:
            click.echo(
                f"meshcheck: warning: -j {jobs} capped at the {default_jobs()} CPUs this "
                "process may use (--force-jobs goes over)",
                err=True,
            )
        jobs = default_jobs()
    if executor == "dask" and str(max_memory).strip().lower() == "auto":
        max_memory = "0"  # the client's RAM says nothing of the cluster's workers
    max_memory = _memory_limit(max_memory, min(jobs, max(1, len(files))))
    from meshcheck import baseline as baseline_module
    from meshcheck.report import formatter, summarize

    known = None
    if baseline:
        try:
            known = baseline_module.load(baseline)
        except baseline_module.BaselineError as error:
            raise click.UsageError(str(error)) from None
    stream = _JsonlStream(known) if fmt == "jsonl" and not output and not write_baseline else None
    try:
        reports = _run(
            files,
            options,
            config,
            jobs,
            timeout or conf.get("timeout"),
            max_memory,
            None if no_cache else cache_dir,
            quiet,
            scheduler if executor == "dask" else None,
            on_result=stream.add if stream else None,
            cli_fixed=frozenset(
                name
                for name, given in (
                    ("expect_genus", expect_genus is not None),
                    ("expect_components", expect_components is not None),
                    ("allow_open", allow_open is not None),
                )
                if given
            ),
        )
    except KeyboardInterrupt as stop:
        from meshcheck.lifetime import exit_status, signal_name

        done = getattr(stop, "reports", [])
        partial = summarize(done, options.fail_severity)
        click.echo(
            f"\nmeshcheck: {signal_name(stop)}; workers stopped. {partial['files']} of "
            f"{len(files)} files done: {partial['failing']} failing, {partial['errors']} "
            "unreadable",
            err=True,
        )
        sys.exit(exit_status(stop))

    if unreadable_paths:  # folders the user asked for that could not be read: records
        from meshcheck.runner import error_report

        extra = [
            error_report(folder, "MC001", reason, options)
            for folder, reason in sorted(unreadable_paths.items())
        ]
        if stream:
            for k, record in enumerate(extra):
                stream.add(len(reports) + k, record)
        reports = sorted([*reports, *extra], key=lambda r: r.path)
    if write_baseline:
        _write_atomic(write_baseline, baseline_module.dump(reports))
    hidden = None
    if known is not None:
        applied = baseline_module.apply(reports, known)
        hidden = baseline_module.suppressed(reports, applied)
        reports = applied
    summary = summarize(reports, options.fail_severity)
    if hidden is not None:
        summary["baselined"] = hidden
    use_color = _want_color(color, output)
    if stream:
        stream.finish(summary)
        sys.exit(int(exit_code(reports, options, exit_zero)))
    configs = config.used
    text = formatter(fmt)(reports, options, summary, color=use_color, quiet=quiet, configs=configs)
    if output:
        _write_atomic(output, text)
    else:
        click.echo(text, nl=False, color=use_color)
    sys.exit(int(exit_code(reports, options, exit_zero or bool(write_baseline))))


def _refuse_writing_over_inputs(targets: list[str], files: list[str]) -> None:
    """A report or baseline path that is one of the files being checked is a usage error."""
    for target in targets:
        if not os.path.exists(target):
            continue

        for path in files:
            try:
                same = os.path.samefile(path, target)
            except OSError:
                continue
            if same:
                raise click.UsageError(
                    f"{target!r} is an input file; meshcheck never writes over input"
                )


def _printable(text: str) -> str:
    from meshcheck.report.text import printable

    return printable(text)


class _JsonlStream:
    """Writes jsonl records to stdout as files finish, in report order (a prefix at a time)."""

    def __init__(self, known) -> None:
        self.known = known
        self.waiting: dict[int, object] = {}
        self.next = 0

    def add(self, index: int, report) -> None:
        from meshcheck import baseline as baseline_module
        from meshcheck.report.jsonl import record_line

        self.waiting[index] = report
        while self.next in self.waiting:
            ready = self.waiting.pop(self.next)
            if self.known is not None:
                ready = baseline_module.apply([ready], self.known)[0]
            click.echo(record_line(ready), nl=False)
            self.next += 1

    def finish(self, summary) -> None:
        from meshcheck.report.jsonl import summary_line

        click.echo(summary_line(summary), nl=False)


def _run(*args, **kwargs):
    """`_run_files` with SIGTERM and SIGHUP stopping the run as Ctrl-C does."""
    from meshcheck.lifetime import terminate_as_interrupt

    with terminate_as_interrupt():
        return _run_files(*args, **kwargs)


def _run_files(
    files,
    options,
    config,
    jobs,
    timeout,
    max_memory,
    cache_dir,
    quiet,
    scheduler,
    on_result=None,
    cli_fixed=frozenset(),
):
    """Files on supervised workers (even one: --timeout and crash isolation hold for it too).

    Ctrl-C raises KeyboardInterrupt with `.reports`, the reports that had finished.
    """
    from meshcheck.batch import Interrupted, default_jobs, run_batch

    options_for = lambda path: config.options_for(path, options, cli_fixed)  # noqa: E731
    if scheduler:
        from meshcheck.executors import ClusterError, ExecutorError, run_dask

        try:
            reports = run_dask(
                files, options_for, scheduler, timeout or 60.0, cache_dir, memory_limit=max_memory
            )
        except ClusterError as error:  # the cluster failed, not the meshes: one line, exit 3
            click.echo(f"meshcheck: {_printable(str(error))}", err=True)
            sys.exit(int(ExitCode.INTERNAL))
        except ExecutorError as error:
            raise click.UsageError(str(error)) from None
        for index, report in enumerate(reports):
            if on_result:
                on_result(index, report)
        return reports
    if not files:
        return []
    bar = None
    if sys.stderr.isatty() and not quiet and len(files) > 1:
        bar = click.progressbar(
            length=len(files), label="checking", file=sys.stderr, show_pos=True, show_eta=True
        )
        bar.__enter__()
    try:
        return run_batch(
            files,
            options_for,
            jobs=jobs or default_jobs(),
            timeout=timeout or 60.0,
            memory_limit=max_memory,
            cache_dir=cache_dir,
            progress=(lambda _report: bar.update(1)) if bar else None,
            on_result=on_result,
        )
    except Interrupted as stop:
        interrupt = KeyboardInterrupt()
        interrupt.reports = stop.reports  # type: ignore[attr-defined]
        interrupt.signum = stop.signum  # type: ignore[attr-defined]
        raise interrupt from None
    finally:
        if bar:
            bar.__exit__(None, None, None)


def exit_code(reports, options, exit_zero: bool) -> ExitCode:
    """Internal errors win (3), then failing files (1) unless --exit-zero, else 0."""
    if any(r.error and r.error["code"] == "MC090" for r in reports):
        return ExitCode.INTERNAL
    if exit_zero:
        return ExitCode.OK
    threshold = options.fail_severity
    return ExitCode.FINDINGS if any(r.fails(threshold) for r in reports) else ExitCode.OK


def _want_color(flag: bool | None, output: str | None) -> bool:
    if flag is not None:
        return flag
    if output or os.environ.get("NO_COLOR"):
        return False
    return sys.stdout.isatty()


def _write_atomic(path: str, text: str) -> None:
    """Write a report or baseline by the rules of `meshcheck.safe_write` (atomic for a file,
    straight into a device or FIFO, through a symlink); an unwritable target is exit 2."""
    from meshcheck import safe_write

    try:
        safe_write.write(path, text.encode("utf-8"))
    except OSError as error:
        raise click.UsageError(f"cannot write {path!r}: {error.strerror or error}") from None


@main.command()
@click.option(
    "--format", "fmt", type=click.Choice(["text", "json"]), default="text", show_default=True
)
def rules(fmt: str) -> None:
    """List the check catalogue: code, name, default severity, summary."""
    from meshcheck.checks import ALL

    if fmt == "json":
        import json

        data = [
            {
                "code": c.code,
                "name": c.name,
                "severity": c.severity.label,
                "summary": c.summary,
                "fixable": c.fixable or None,
                "options": list(c.options),
            }
            for c in ALL
        ]
        click.echo(json.dumps(data, indent=2, ensure_ascii=False))
        return
    for c in ALL:
        click.echo(f"{c.code}  {c.name:<24} {c.severity.label:<8} {c.summary}")


@main.command()
@click.argument("code")
def explain(code: str) -> None:
    """Print the full documentation of one check (by code or name)."""
    from meshcheck.checks import lookup, nearest

    found = lookup(code)
    if found is None:
        hint = ", ".join(nearest(code)) or "see `meshcheck rules`"
        click.echo(f"meshcheck: unknown check {code!r}; nearest: {hint}", err=True)
        sys.exit(int(ExitCode.USAGE))
    click.echo(f"{found.code} {found.name} (default severity: {found.severity.label})\n")
    click.echo(found.doc)
    if found.fixable:
        click.echo(f"\nmeshcheck fix step: {found.fixable}")


from meshcheck.repair.command import fix  # noqa: E402  (click + stdlib only at import)

main.add_command(fix)


def run() -> None:
    """The console entry point: the CLI, with any unexpected failure as exit 3, not a traceback."""
    try:
        main(standalone_mode=True)
    except SystemExit:
        raise
    except Exception as error:  # a bug in meshcheck: say so plainly
        click.echo(f"meshcheck: internal error: {type(error).__name__}: {error}", err=True)
        click.echo("meshcheck: please report this with the command and the file", err=True)
        sys.exit(int(ExitCode.INTERNAL))
