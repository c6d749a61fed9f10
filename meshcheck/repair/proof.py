"""The proof: the whole check catalogue on the input and on the written bytes, diffed per code.

A repair tool's own account of what it did is not evidence; the same checks `meshcheck check`
runs, on the file that will be installed, are. Every code found on either side is classified:
**fixed** (found before, gone after), **still failing** (found before and after, with both
counts) or **newly introduced** (found only after — a repair that made something worse says so).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from meshcheck.model import Severity
from meshcheck.runner import FileReport


@dataclass(frozen=True)
class CodeDiff:
    """One check code across the repair."""

    code: str
    name: str
    severity: str  # after the repair when still found, else before
    before: int
    after: int
    status: str  # "fixed", "still failing", "newly introduced"

    def to_dict(self) -> dict[str, Any]:
        return {
            "code": self.code,
            "name": self.name,
            "severity": self.severity,
            "before": self.before,
            "after": self.after,
            "status": self.status,
        }


@dataclass(frozen=True)
class Proof:
    before: FileReport
    after: FileReport
    codes: tuple[CodeDiff, ...]

    def _with(self, status: str) -> list[str]:
        return [c.code for c in self.codes if c.status == status]

    @property
    def fixed(self) -> list[str]:
        return self._with("fixed")

    @property
    def still_failing(self) -> list[str]:
        return self._with("still failing")

    @property
    def newly_introduced(self) -> list[str]:
        return self._with("newly introduced")

    def failing_after(self, threshold: Severity) -> list[str]:
        """Codes at or above `threshold` on the written file."""
        if self.after.status == "error" and self.after.error:
            return [self.after.error["code"]]
        return sorted({f.code for f in self.after.findings if f.severity >= threshold})

    def to_dict(self) -> dict[str, Any]:
        return {
            "fixed": self.fixed,
            "still_failing": self.still_failing,
            "newly_introduced": self.newly_introduced,
            "codes": [c.to_dict() for c in self.codes],
            "before": {"verdict": self.before.verdict, "stats": self.before.stats},
            "after": {"verdict": self.after.verdict, "stats": self.after.stats},
        }


def _found(report: FileReport) -> dict[str, tuple[str, str, int]]:
    if report.status == "error" and report.error:
        from meshcheck.checks import BY_CODE

        code = report.error["code"]
        name = BY_CODE[code].name if code in BY_CODE else "error"
        return {code: (name, "error", 1)}
    return {f.code: (f.name, f.severity.label, f.count) for f in report.findings}


def diff(before: FileReport, after: FileReport) -> Proof:
    """Classify every code found before or after."""
    old, new = _found(before), _found(after)
    codes = []
    for code in sorted(set(old) | set(new)):
        if code in old and code in new:
            status = "still failing"
        elif code in old:
            status = "fixed"
        else:
            status = "newly introduced"
        name, severity, _ = new.get(code) or old[code]
        codes.append(
            CodeDiff(
                code,
                name,
                severity,
                old[code][2] if code in old else 0,
                new[code][2] if code in new else 0,
                status,
            )
        )
    return Proof(before, after, tuple(codes))
