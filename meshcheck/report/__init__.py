"""Report formatters, one module each, all rendering the same finished FileReports.

`FORMATTERS` maps a `--format` name to (module, function); the CLI's choices come from it.
A formatter receives the reports, the options and a summary and returns the text to write.
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:
    from meshcheck.model import FileReport, Severity
    from meshcheck.options import CheckOptions


class Formatter(Protocol):
    """A report format: finished reports in, the whole text to write out (it computes nothing)."""

    def __call__(
        self,
        reports: Sequence[FileReport],
        options: CheckOptions,
        summary: dict[str, Any],
        *,
        color: bool = False,
        quiet: bool = False,
        configs: Sequence[str] = (),
    ) -> str: ...


FORMATTERS: dict[str, tuple[str, str]] = {
    "text": ("meshcheck.report.text", "render"),
    "json": ("meshcheck.report.json_report", "render"),
    "jsonl": ("meshcheck.report.jsonl", "render"),
    "csv": ("meshcheck.report.csv_report", "render"),
    "sarif": ("meshcheck.report.sarif", "render"),
    "junit": ("meshcheck.report.junit", "render"),
    "github": ("meshcheck.report.github", "render"),
    "html": ("meshcheck.report.html", "render"),
}


def formatter(name: str) -> Formatter:
    """The render function of `--format name` (its module is imported now)."""
    module, function = FORMATTERS[name]
    render: Formatter = getattr(importlib.import_module(module), function)
    return render


def summarize(reports: Sequence[FileReport], fail_on: Severity) -> dict[str, Any]:
    """Counts over files and findings (the JSON `summary`, the text's last line)."""
    by_code: dict[str, int] = {}
    by_severity = {"error": 0, "warning": 0, "info": 0}
    for report in reports:
        for finding in report.findings:
            by_code[finding.code] = by_code.get(finding.code, 0) + 1
            by_severity[finding.severity.label] += 1
        if report.error:
            by_code[report.error["code"]] = by_code.get(report.error["code"], 0) + 1
    ok = [r for r in reports if r.status == "ok"]
    return {
        "files": len(reports),
        "analysed": len(ok),
        "errors": len(reports) - len(ok),
        "clean": sum(1 for r in ok if not r.findings),
        "failing": sum(1 for r in reports if r.fails(fail_on)),
        "findings_by_severity": by_severity,
        "files_by_code": dict(sorted(by_code.items())),
    }
