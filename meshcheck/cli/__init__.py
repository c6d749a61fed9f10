"""The command line (click wiring only): `check`, `fix`, `render`, `rules`, `explain`.

`meshcheck.cli:run` is the console entry point; `main` is the click group. Only click and the
standard library load here, so `--version`, `rules` and `explain` never import numpy.
"""

from __future__ import annotations

import sys

import click

from meshcheck._version import __version__
from meshcheck.cli.catalogue import explain, printers, rules
from meshcheck.cli.check import check
from meshcheck.cli.fix import fix
from meshcheck.cli.render import render
from meshcheck.model import ExitCode

__all__ = ["main", "run"]


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, "-V", "--version", prog_name="meshcheck")
def main() -> None:
    """Validate meshes (STL, OBJ, PLY, OFF, 3MF, glTF): holes, non-manifold edges, orientation,
    genus, self-intersections — with stable check codes, JSON reports and exact exit codes."""


_COMMANDS: tuple[click.Command, ...] = (check, fix, render, rules, explain, printers)
for _command in _COMMANDS:
    main.add_command(_command)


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
