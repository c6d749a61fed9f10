"""Where a command's results go: the report file or stdout, colour, streamed jsonl, the exit
code. Writes follow `meshcheck.io.safe_write` (atomic for files; never over an input)."""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from typing import Any

import click

from meshcheck.model import ExitCode, FileReport
from meshcheck.options import CheckOptions


def printable(text: str) -> str:
    """`text` with control and bidi characters escaped (paths come from the user's disk)."""
    from meshcheck.report.text import printable as escape

    return escape(text)


def warn(message: str) -> None:
    click.echo(f"meshcheck: warning: {printable(message)}", err=True)


def want_color(flag: bool | None, output: str | None) -> bool:
    if flag is not None:
        return flag
    if output or os.environ.get("NO_COLOR"):
        return False
    return sys.stdout.isatty()


def write_atomic(path: str, text: str) -> None:
    """Write a report or baseline by the rules of `meshcheck.io.safe_write` (atomic for a file,
    straight into a device or FIFO, through a symlink); an unwritable target is exit 2."""
    from meshcheck.io import safe_write

    try:
        safe_write.write(path, text.encode("utf-8"))
    except OSError as error:
        raise click.UsageError(f"cannot write {path!r}: {error.strerror or error}") from None


def refuse_writing_over_inputs(targets: Sequence[str], files: Sequence[str]) -> None:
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


def exit_code(reports: Sequence[FileReport], options: CheckOptions, exit_zero: bool) -> ExitCode:
    """Internal errors win (3), then failing files (1) unless --exit-zero, else 0."""
    if any(r.error and r.error["code"] == "MC090" for r in reports):
        return ExitCode.INTERNAL
    if exit_zero:
        return ExitCode.OK
    threshold = options.fail_severity
    return ExitCode.FINDINGS if any(r.fails(threshold) for r in reports) else ExitCode.OK


class JsonlStream:
    """Writes jsonl records to stdout as files finish, in report order (a prefix at a time)."""

    def __init__(self, known: Any) -> None:
        self.known = known
        self.waiting: dict[int, FileReport] = {}
        self.next = 0

    def add(self, index: int, report: FileReport) -> None:
        from meshcheck.batch import baseline
        from meshcheck.report.jsonl import record_line

        self.waiting[index] = report
        while self.next in self.waiting:
            ready = self.waiting.pop(self.next)
            if self.known is not None:
                ready = baseline.apply([ready], self.known)[0]
            click.echo(record_line(ready), nl=False)
            self.next += 1

    def finish(self, summary: dict[str, Any]) -> None:
        from meshcheck.report.jsonl import summary_line

        click.echo(summary_line(summary), nl=False)
