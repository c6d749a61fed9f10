"""Option types and option groups that `check` and `fix` share (one size parser, one code
parser, one spelling of each shared flag)."""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any, TypeVar

import click

_SIZE = re.compile(r"^\s*(\d+(?:\.\d+)?)\s*([KMGT]i?B?|B)?\s*$", re.IGNORECASE)
_UNITS = {"": 1, "B": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}

#: Below this a worker cannot even import numpy (measured: 64 MiB fails, 128 MiB starts).
MIN_WORKER_MEMORY = 128 << 20

F = TypeVar("F", bound=Callable[..., Any])


def parse_size(value: str | int) -> int | None:
    """Bytes in a size like 4GiB, 500M, 1024; None when it is not a size."""
    if isinstance(value, int):
        return value
    match = _SIZE.match(str(value))
    if not match:
        return None
    return int(float(match.group(1)) * _UNITS[(match.group(2) or "").upper()[:1]])


class ByteSize(click.ParamType):
    """Sizes like 4GiB, 500M, 1024."""

    name = "size"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> int:
        size = parse_size(value)
        if size is None:
            self.fail(f"{value!r} is not a size (e.g. 4GiB, 500M, 1024)", param, ctx)
        return size


def memory_limit(value: str, workers: int) -> int:
    """--max-memory in bytes: "auto" shares 80 % of RAM among the workers, 0 is no limit, and
    a limit no worker could start under is a usage error (it would turn every file into MC090)."""
    from meshcheck.batch.run import memory_share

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


def check_codes(values: tuple[str, ...], option: str) -> tuple[str, ...]:
    """Codes or prefixes from --select/--ignore; an unknown one is a usage error with hints."""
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


def positive_tolerance(value: float | None) -> None:
    """--weld-tolerance must be a distance > 0 (both commands)."""
    if value is not None and not value > 0:
        raise click.BadParameter("must be > 0", param_hint="--weld-tolerance")


def _stack(*decorators: Callable[[F], F]) -> Callable[[F], F]:
    def apply(function: F) -> F:
        for decorator in reversed(decorators):
            function = decorator(function)
        return function

    return apply


def report_format(choices: list[str]) -> Callable[[F], F]:
    """--format with the command's own choices (text first, the default)."""
    return click.option(
        "--format",
        "fmt",
        type=click.Choice(choices),
        default="text",
        show_default=True,
        help="Report format.",
    )


def fail_on(default: str | None, help_text: str) -> Callable[[F], F]:
    return click.option(
        "--fail-on",
        type=click.Choice(["error", "warning", "info"]),
        default=default,
        show_default=default is not None,
        help=help_text,
    )


def allow_open(default: bool | None) -> Callable[[F], F]:
    return click.option(
        "--allow-open",
        is_flag=True,
        default=default,
        help="Open surfaces are intended: holes are info.",
    )


def weld_tolerance(help_text: str) -> Callable[[F], F]:
    return click.option("--weld-tolerance", type=float, metavar="DIST", help=help_text)


def worker_limits() -> Callable[[F], F]:
    """How the per-file work runs: -j, --timeout, --max-memory, --force-jobs."""
    return _stack(
        click.option(
            "-j",
            "--jobs",
            type=click.IntRange(min=1),
            default=None,
            help="Worker processes; for one file, threads within it  [default: the CPU count].",
        ),
        click.option(
            "--timeout",
            type=click.FloatRange(min=0, min_open=True),
            default=None,
            help="Seconds per file before its worker is stopped (MC010)  [default: 60].",
        ),
        click.option(
            "--max-memory",
            type=str,
            default="auto",
            help="Address-space limit per worker, e.g. 8GiB; auto: 80% of RAM shared by the "
            "workers (at least 512MiB); 0: none.",
        ),
        click.option(
            "--force-jobs",
            is_flag=True,
            help="Allow -j above the CPU count (otherwise capped at it).",
        ),
    )


def file_selection() -> Callable[[F], F]:
    """Which files a run covers: globs, symlinks, config files."""
    return _stack(
        click.option(
            "--include", multiple=True, help="Only files matching these gitignore-style globs."
        ),
        click.option(
            "--exclude", multiple=True, help="Skip files matching these gitignore-style globs."
        ),
        click.option(
            "--follow-symlinks", is_flag=True, help="Follow symlinks when walking folders."
        ),
        click.option(
            "--force-exclude",
            is_flag=True,
            help="Apply exclude to files named on the command line too (for pre-commit and "
            "editors).",
        ),
        click.option(
            "--config",
            "config_path",
            type=click.Path(dir_okay=False, exists=True),
            help="Config file (default: meshcheck.toml or pyproject.toml, searched upward).",
        ),
        click.option("--isolated", is_flag=True, help="Ignore config files."),
    )
