"""What several formatters write the same way: a finding's sample, the run's summary sentence."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from meshcheck.model import object_label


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


def object_of(report: Any, finding: Any) -> str:
    """The label of the object a file finding is about (`Finding.object`: a container of
    several objects, whose findings are its objects'), or "" for a finding of the file."""
    if finding.object is None:
        return ""
    for obj in report.objects or ():
        if obj["id"] == finding.object:
            return object_label(obj)
    return finding.object


def labelled(report: Any, finding: Any) -> str:
    """A finding's message, after the label of its object when it is about one."""
    label = object_of(report, finding)
    return f"{label}: {finding.message}" if label else finding.message


def findings_of(obj: dict[str, Any]) -> list[Any]:
    """An object record's findings as Finding records."""
    from meshcheck.model import Finding

    return [Finding.from_dict(f) for f in obj["findings"]]


def object_findings(report: Any) -> list[tuple[str, Any]]:
    """(object label, Finding) for every finding of a file: a container's objects decide, so
    their findings are the file's (`Finding.object` names each one's object); "" labels a
    finding of the file itself."""
    return [(object_of(report, f), f) for f in report.findings]
