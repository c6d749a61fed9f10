"""What several formatters write the same way: a finding's sample, the run's summary sentence."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any


def sample_suffix(sample: Sequence[int]) -> str:
    """ " [3, 17, 42]" after a message (element ids in the file's own numbering), or ""."""
    return f" [{', '.join(str(i) for i in sample)}]" if sample else ""


def summary_sentence(summary: dict[str, Any], fail_on: str) -> str:
    """The run in one sentence (text's last line, GitHub's notice)."""
    n = summary["files"]
    sev = summary["findings_by_severity"]
    defective = summary["analysed"] - summary["clean"]
    known = (
        f"; {summary['baselined']} known findings suppressed by the baseline"
        if summary.get("baselined")
        else ""
    )
    return (
        f"{n} file{'s' if n != 1 else ''}: {summary['clean']} clean, {defective} with findings, "
        f"{summary['errors']} unreadable; {sev['error']} errors, {sev['warning']} warnings, "
        f"{sev['info']} info; {summary['failing']} failing at --fail-on {fail_on}" + known
    )


def object_label(obj: dict[str, Any]) -> str:
    """How a report names one object of a container: `Bracket (object 3)`, and for a mesh
    placed several times `Cube (node 0 › mesh 0, 3 instances)`."""
    placed = len(obj.get("instances") or ())
    more = f", {placed} instances" if placed > 1 else ""
    return f"{obj['name']} ({obj['id']}{more})"


def findings_of(obj: dict[str, Any]) -> list[Any]:
    """An object record's findings as Finding records."""
    from meshcheck.model import Finding

    return [Finding.from_dict(f) for f in obj["findings"]]


def object_findings(report: Any) -> list[tuple[str, Any]]:
    """(object label, Finding) for every finding of every object of a container file."""
    return [(object_label(obj), f) for obj in report.objects or () for f in findings_of(obj)]
