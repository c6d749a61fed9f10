"""`meshcheck fix`: the click command. Parses and validates options, runs the pipeline, exits.

Only click and the standard library are imported at module level, so registering this command
in `meshcheck.cli` costs `meshcheck --version` nothing; numpy, the readers and the pipeline are
imported when `fix` runs, and the engines only inside their child processes. Usage errors — an
existing OUT without --force, OUT naming the input, a format no writer has — exit 2 before a
single byte is read or written.
"""

from __future__ import annotations

import os
import re
import sys

import click

_SIZE = re.compile(r"^\s*(\d+(?:\.\d+)?)\s*([KMGT]i?B?|B)?\s*$", re.IGNORECASE)
_UNITS = {"": 1, "B": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}
_FORMATS = {".stl": "stl", ".obj": "obj", ".ply": "ply", ".off": "off"}


def _size(ctx: click.Context, param: click.Parameter, value: str) -> int:
    match = _SIZE.match(str(value))
    if not match:
        raise click.BadParameter(f"{value!r} is not a size (e.g. 4GiB, 500M)")
    return int(float(match.group(1)) * _UNITS[(match.group(2) or "").upper()[:1]])


def _format_of(path: str, what: str) -> str:
    fmt = _FORMATS.get(os.path.splitext(path)[1].lower())
    if fmt is None:
        known = ", ".join(_FORMATS)
        raise click.UsageError(f"{what} {path!r}: unknown mesh format (use {known})")
    return fmt


@click.command()
@click.argument("input_path", metavar="IN", type=click.Path(exists=True, dir_okay=False))
@click.option("-o", "--output", type=click.Path(dir_okay=False), help="Write the result here.")
@click.option("--in-place", is_flag=True, help="Replace IN (after writing IN.orig).")
@click.option("--no-backup", is_flag=True, help="With --in-place: no IN.orig.")
@click.option("--force", is_flag=True, help="Replace an existing OUT (or IN.orig).")
@click.option("--dry-run", is_flag=True, help="Report what would be done; write nothing.")
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["text", "json"]),
    default="text",
    show_default=True,
    help="Report format.",
)
@click.option(
    "--close-holes",
    type=click.IntRange(min=1),
    metavar="MAX_EDGES",
    help="Close holes with at most MAX_EDGES boundary edges (pymeshlab; adds faces).",
)
@click.option(
    "--repair-non-manifold",
    type=click.Choice(["split", "remove"]),
    help="Split non-manifold edges/vertices, or remove the offending faces (pymeshlab).",
)
@click.option(
    "--remove-small-components",
    type=click.IntRange(min=1),
    metavar="FACES",
    help="Remove components with fewer than FACES faces (pymeshlab).",
)
@click.option("--keep-largest", is_flag=True, help="Keep only the largest component(s).")
@click.option(
    "--weld-tolerance",
    type=float,
    metavar="DIST",
    help="Also merge vertices closer than DIST, an absolute distance (pymeshlab).",
)
@click.option(
    "--engine",
    type=click.Choice(["pymeshlab", "manifold"]),
    default="pymeshlab",
    show_default=True,
    help="manifold: finish with manifold3d's own cleanup.",
)
@click.option(
    "--fail-on",
    type=click.Choice(["error", "warning", "info"]),
    default="error",
    show_default=True,
    help="Lowest severity that may not remain.",
)
@click.option("--allow-open", is_flag=True, help="Open surfaces are intended: holes are info.")
@click.option("--keep-partial", is_flag=True, help="Write the improved file even if it fails.")
@click.option("--verify/--no-verify", default=True, help="manifold3d/pymeshlab second opinions.")
@click.option(
    "--engine-timeout",
    type=click.FloatRange(min=1),
    default=300.0,
    show_default=True,
    metavar="SECONDS",
    help="Time limit per engine run.",
)
@click.option(
    "--engine-memory",
    default="4GiB",
    show_default=True,
    callback=_size,
    metavar="SIZE",
    help="Memory limit per engine run.",
)
def fix(
    input_path: str,
    output: str | None,
    in_place: bool,
    no_backup: bool,
    force: bool,
    dry_run: bool,
    fmt: str,
    close_holes: int | None,
    repair_non_manifold: str | None,
    remove_small_components: int | None,
    keep_largest: bool,
    weld_tolerance: float | None,
    engine: str,
    fail_on: str,
    allow_open: bool,
    keep_partial: bool,
    verify: bool,
    engine_timeout: float,
    engine_memory: int,
) -> None:
    """Repair IN into OUT: weld, remove duplicate/degenerate faces and unreferenced vertices,
    orient, make solids outward (plus the opt-in steps), then prove it by re-checking OUT."""
    in_format = _format_of(input_path, "IN")
    if in_place and output:
        raise click.UsageError("give -o OUT or --in-place, not both")
    if no_backup and not in_place:
        raise click.UsageError("--no-backup only applies to --in-place")
    if not (output or in_place or dry_run):
        raise click.UsageError("say where to write: -o OUT, --in-place, or --dry-run")
    if weld_tolerance is not None and not weld_tolerance > 0:
        raise click.BadParameter("must be > 0", param_hint="--weld-tolerance")
    target = input_path if in_place else output
    out_format = _format_of(target, "OUT") if target else in_format
    if in_place and out_format != in_format:
        raise click.UsageError("--in-place keeps the input's format")
    if output and os.path.exists(output):
        if os.path.samefile(output, input_path):
            raise click.UsageError(
                "OUT is the input file: meshcheck never writes over its input "
                "(use --in-place, which keeps IN.orig)"
            )
        if not os.path.isfile(output):
            raise click.UsageError(f"OUT {output!r} exists and is not a regular file")
        if not force and not dry_run:
            raise click.UsageError(
                f"OUT {output!r} exists; it was not touched (--force replaces it)"
            )
    if in_place and not no_backup and os.path.exists(input_path + ".orig") and not force:
        raise click.UsageError(
            f"{input_path + '.orig'!r} exists; it was not touched (--force replaces it)"
        )

    _require_engines(
        verify=verify,
        pymeshlab_steps=bool(
            close_holes or repair_non_manifold or remove_small_components or keep_largest
        )
        or weld_tolerance is not None,
        manifold_steps=engine == "manifold",
    )
    from meshcheck.repair.engines import Limits
    from meshcheck.repair.pipeline import FixOptions, FixRequest, run_fix
    from meshcheck.repair.render import to_json, to_text

    options = FixOptions(
        close_holes=close_holes,
        repair_non_manifold=repair_non_manifold,
        remove_small_components=remove_small_components,
        keep_largest=keep_largest,
        weld_tolerance=weld_tolerance,
        engine=engine,
        fail_on=fail_on,
        allow_open=allow_open,
        verify=verify,
        limits=Limits(timeout=engine_timeout, memory=engine_memory),
    )
    request = FixRequest(
        input=input_path,
        output=target,
        output_format=out_format,
        options=options,
        dry_run=dry_run,
        keep_partial=keep_partial,
        in_place=in_place,
        backup=not no_backup,
    )
    from meshcheck.lifetime import exit_status, signal_name, terminate_as_interrupt

    try:
        with terminate_as_interrupt():
            report = run_fix(request)
    except KeyboardInterrupt as stop:  # Ctrl-C, SIGTERM, SIGHUP: engines stopped, temp removed
        click.echo(f"meshcheck fix: {signal_name(stop)}; nothing written", err=True)
        sys.exit(exit_status(stop))
    except Exception as error:  # a bug in meshcheck: a record with MC090, exit 3
        from meshcheck.repair.pipeline import error_report

        report = error_report(request, "MC090", f"internal error: {type(error).__name__}: {error}")
    click.echo(to_json(report) if fmt == "json" else to_text(report), nl=False)
    sys.exit(report.exit_code)


def _require_engines(verify: bool, pymeshlab_steps: bool, manifold_steps: bool) -> None:
    """Exit 2 with the install command when a step or the second opinions need an engine that
    is not installed (the engines are the `repair` extra; the default steps need none)."""
    import importlib.util

    def missing(name: str) -> bool:
        return importlib.util.find_spec(name) is None

    needed = []
    if (pymeshlab_steps or verify) and missing("pymeshlab"):
        needed.append("pymeshlab")
    if (manifold_steps or verify) and missing("manifold3d"):
        needed.append("manifold3d")
    if needed:
        hint = "" if pymeshlab_steps or manifold_steps else " (or --no-verify: default steps only)"
        raise click.UsageError(
            f"the repair engines are not installed ({', '.join(needed)}): "
            f"pip install 'meshcheck-cli[repair]'{hint}"
        )
