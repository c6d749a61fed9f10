"""Option types and option groups that `check` and `fix` share (one size parser, one code
parser, one spelling of each shared flag)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

import click

from meshcheck.options import TUNABLES, Option, parse_size

#: Below this a worker cannot even import numpy (measured: 64 MiB fails, 128 MiB starts).
MIN_WORKER_MEMORY = 128 << 20

F = TypeVar("F", bound=Callable[..., Any])


__all__ = ["parse_size"]  # re-exported: the one size parser lives in meshcheck.options


class ByteSize(click.ParamType):
    """Sizes like 4GiB, 500M, 1024."""

    name = "size"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> int:
        size = parse_size(value)
        if size is None:
            self.fail(f"{value!r} is not a size (e.g. 4GiB, 500M, 1024)", param, ctx)
        return size


class TunableValue(click.ParamType):
    """A check tunable from the command line, held to the same rule as its config key."""

    def __init__(self, tunable: Option) -> None:
        self.tunable = tunable
        self.name = {
            "number": "float",
            "whole": "integer",
            "size": "size",
            "box": "box",
            "printer": "profile",
        }[tunable.kind]

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        parsed = value
        if isinstance(value, str) and self.tunable.kind in ("number", "whole"):
            try:
                parsed = float(value) if self.tunable.kind == "number" else int(value)
            except ValueError:
                self.fail(f"{value!r} is not {self.tunable.rule}", param, ctx)
        try:
            return self.tunable.check(parsed)
        except ValueError:
            self.fail(f"{value!r} is not {self.tunable.rule}", param, ctx)


def _shown_default(tunable: Option) -> str:
    """The default as --help shows it: 1e-06, 32, 4GiB; empty when there is none."""
    value = tunable.default
    if value is None:
        return ""
    if tunable.kind == "size":
        for unit, shift in (("TiB", 40), ("GiB", 30), ("MiB", 20), ("KiB", 10)):
            if value and value % (1 << shift) == 0:
                return f"{value >> shift}{unit}"
    return f"{value:g}" if isinstance(value, float) else str(value)


#: how --help shows each kind of tunable's value
_METAVARS = {"whole": "N", "number": "X", "size": "SIZE", "box": "XxYxZ", "printer": "PROFILE"}


def tunables() -> Callable[[F], F]:
    """One flag per entry of `meshcheck.options.TUNABLES` (`--needle-ratio`, …); None when not
    given, so a config value can stand in (the command line still wins)."""

    def option(tunable: Option) -> Callable[[F], F]:
        shown = _shown_default(tunable)
        return click.option(
            f"--{tunable.name}",
            str(tunable.field),
            type=TunableValue(tunable),
            default=None,
            metavar={
                "whole": "N",
                "number": "X",
                "size": "SIZE",
                "box": "XxYxZ",
                "printer": "PROFILE",
            }[tunable.kind],
            help=tunable.help + (f"  [default: {shown}]" if shown else ""),
        )

    return _stack(*(option(t) for t in TUNABLES))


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


def severities(values: tuple[str, ...]) -> dict[str, str]:
    """--severity CODE=LEVEL pairs (also comma-separated); a code no check has, or a level
    that is not error/warning/info, is a usage error."""
    from meshcheck.checks import BY_CODE, nearest

    chosen: dict[str, str] = {}
    for value in values:
        for part in value.split(","):
            code, sep, level = part.strip().partition("=")
            code, level = code.strip().upper(), level.strip().lower()
            if not sep or level not in ("error", "warning", "info"):
                raise click.BadParameter(
                    f"{part.strip()!r} is not CODE=LEVEL with LEVEL error, warning or info",
                    param_hint="--severity",
                )
            if code not in BY_CODE:
                hint = ", ".join(nearest(code)) or "see `meshcheck rules`"
                raise click.BadParameter(
                    f"no check has the code {code!r} (nearest: {hint})", param_hint="--severity"
                )
            chosen[code] = level
    return chosen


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
            default=None,
            help="Address-space limit per worker, e.g. 8GiB; auto: 80% of RAM shared by the "
            "workers (at least 512MiB); 0: none  [default: auto].",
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
