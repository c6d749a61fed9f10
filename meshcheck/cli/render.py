"""`meshcheck render`: a PNG picture of a mesh and its defects (headless, no GPU).

Wiring only: the analysis is `meshcheck.report.view.defect_view`, the picture
`meshcheck.report.raster.render_png`. Only click and the standard library load at import, so
registering the command costs `meshcheck --version` nothing.

Exit codes follow `ExitCode`: 0 once the picture is written (whatever the mesh's findings — the
verdict is `check`'s job), 1 for a file that cannot be read (its MC0xx code on stderr, as
`check` reports it), 2 for a usage error (a missing input, -o naming the input or a folder, an
unwritable target). The picture is written atomically (`meshcheck.io.safe_write`); `-o -`
writes it to stdout.
"""

from __future__ import annotations

import os
import sys

import click

from meshcheck.cli.output import printable
from meshcheck.model import ExitCode
from meshcheck.printers import PROFILES

#: the camera directions of meshcheck.report.raster.VIEWS (spelt here so --help loads no numpy)
VIEW_NAMES = ("iso", "front", "back", "left", "right", "top", "bottom")


@click.command()
@click.argument(
    "input_path", metavar="MESH", type=click.Path(exists=True, dir_okay=False, readable=False)
)
@click.option(
    "-o",
    "--output",
    required=True,
    type=click.Path(dir_okay=False, allow_dash=True),
    help="Write the PNG here ('-' for stdout).",
)
@click.option("--width", type=click.IntRange(32, 4096), default=800, show_default=True)
@click.option("--height", type=click.IntRange(32, 4096), default=600, show_default=True)
@click.option(
    "--view",
    "direction",
    type=click.Choice(VIEW_NAMES),
    default="iso",
    show_default=True,
    help="Where the camera looks from (z is up).",
)
@click.option(
    "--timeout",
    type=click.FloatRange(min=0, min_open=True),
    default=60.0,
    show_default=True,
    metavar="SECONDS",
    help="Seconds reading, analysing and drawing MESH may take before it is stopped with "
    "nothing written (MC010, as check --timeout).",
)
@click.option(
    "--printer",
    type=click.Choice(tuple(PROFILES)),
    default=None,
    metavar="PROFILE",
    help="Also draw print readiness for this printer profile: faces on walls thinner than its "
    "minimum striped green (MC601), overhangs banded violet (MC602); `meshcheck printers`.",
)
def render(
    input_path: str,
    output: str,
    width: int,
    height: int,
    direction: str,
    timeout: float,
    printer: str | None,
) -> None:
    """Draw MESH and its defects as a PNG: shells in their colours, hole boundaries red,
    non-manifold edges dashed orange, pinch vertices as diamonds, faces to flip hatched,
    self-intersecting faces dotted, with a legend of what is present."""
    if output != "-":
        _refuse_input_as_output(input_path, output)
    from meshcheck.model import MeshReadError
    from meshcheck.repair.deadline import ChildDied, TimedOut, run_within

    try:
        data = run_within(timeout, _picture, input_path, width, height, direction, printer)
    except (TimedOut, ChildDied) as error:
        code = "MC010" if isinstance(error, TimedOut) else "MC014"
        click.echo(
            f"meshcheck: {printable(input_path)}: unreadable — {code} {error.message}", err=True
        )
        sys.exit(int(ExitCode.FINDINGS))
    except MeshReadError as error:
        click.echo(
            f"meshcheck: {printable(input_path)}: unreadable — {error.code} "
            f"{printable(error.message)}",
            err=True,
        )
        sys.exit(int(ExitCode.FINDINGS))
    except MemoryError:
        click.echo(
            f"meshcheck: {printable(input_path)}: unreadable — MC008 out of memory while analysing",
            err=True,
        )
        sys.exit(int(ExitCode.FINDINGS))
    if output == "-":
        sys.stdout.flush()
        sys.stdout.buffer.write(data)
        sys.stdout.buffer.flush()
    else:
        _write(output, data)
    sys.exit(int(ExitCode.OK))


def _picture(
    input_path: str, width: int, height: int, direction: str, printer: str | None = None
) -> bytes:
    """The PNG (run in the child `--timeout` stops: reading and drawing are the slow part)."""
    from meshcheck.options import CheckOptions
    from meshcheck.report.raster import render_png
    from meshcheck.report.view import defect_view

    options = CheckOptions(printer=printer)
    return render_png(defect_view(input_path, options), width, height, direction)


def _refuse_input_as_output(input_path: str, output: str) -> None:
    """-o naming the input (by any path: a link, another spelling) is a usage error."""
    same = os.path.realpath(output) == os.path.realpath(input_path)
    if not same and os.path.exists(output):
        try:
            same = os.path.samefile(output, input_path)
        except OSError:
            same = False
    if same:
        raise click.UsageError(f"{output!r} is the input file; meshcheck never writes over input")


def _write(path: str, data: bytes) -> None:
    from meshcheck.io import safe_write

    try:
        safe_write.write(path, data)
    except OSError as error:
        raise click.UsageError(f"cannot write {path!r}: {error.strerror or error}") from None
