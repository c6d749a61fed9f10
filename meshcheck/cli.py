"""The command line: parse options with click, build CheckOptions, run, render, exit.

Nothing is computed here. `--version`, `rules` and `explain` never import numpy: the analysis
stack is imported only when `check` runs.
"""

from __future__ import annotations

import os
import re
import stat
import sys
import tempfile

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
@click.argument("paths", nargs=-1, required=True, type=click.Path(exists=True))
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
    default="error",
    show_default=True,
    help="Lowest severity that makes the exit code 1.",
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
@click.option("--allow-open", is_flag=True, help="Open surfaces are intended: holes are info.")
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
) -> None:
    """Check mesh files (folders stand for the mesh files under them)."""
    from meshcheck.options import CheckOptions

    if no_weld and weld_tolerance is not None:
        raise click.UsageError("--no-weld and --weld-tolerance contradict each other")
    if weld_tolerance is not None and not weld_tolerance > 0:
        raise click.BadParameter("must be > 0", param_hint="--weld-tolerance")
    for path in paths:
        mode = os.stat(path).st_mode
        if not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
            raise click.UsageError(f"{path!r} is not a regular file or folder")
    if output and any(
        os.path.exists(p) and os.path.samefile(p, output) for p in paths if os.path.exists(output)
    ):
        raise click.UsageError("--output names an input file; meshcheck never writes over input")
    options = CheckOptions(
        weld="none" if no_weld else ("tolerance" if weld_tolerance else "exact"),
        weld_tolerance=weld_tolerance or 0.0,
        select=_codes(select, "--select"),
        ignore=_codes(ignore, "--ignore"),
        fail_on=fail_on,
        expect_genus=expect_genus,
        expect_components=expect_components,
        allow_open=allow_open,
        timings=timings,
        max_file_size=max_file_size,
        max_faces=max_faces,
        high_degree=high_degree,
        crack_tolerance=crack_tolerance,
    )
    from meshcheck.report import formatter, summarize
    from meshcheck.runner import check_paths

    reports = check_paths(paths, options)
    summary = summarize(reports, options.fail_severity)
    use_color = _want_color(color, output)
    text = formatter(fmt)(reports, options, summary, color=use_color, quiet=quiet)
    if output:
        _write_atomic(output, text)
    else:
        click.echo(text, nl=False, color=use_color)
    sys.exit(int(exit_code(reports, options, exit_zero)))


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
    """Write through a temporary file in the same folder and a rename: never half a report."""
    folder = os.path.dirname(os.path.abspath(path))
    fd, temp = tempfile.mkstemp(prefix=".meshcheck-", dir=folder)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temp, path)
    except BaseException:
        if os.path.exists(temp):
            os.unlink(temp)
        raise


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
