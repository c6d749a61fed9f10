"""The records every layer shares: severities, findings, a file's report, read errors, exit codes.

Kept free of numpy (and of everything but the standard library) so the catalogue commands
(`rules`, `explain`, `--version`) start fast and formatters need nothing of the analysis.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from typing import Any


class Severity(IntEnum):
    """Finding severities, ordered so that `>=` means "at least as bad"."""

    INFO = 1
    WARNING = 2
    ERROR = 3

    @classmethod
    def parse(cls, text: str) -> Severity:
        return cls[text.upper()]

    @property
    def label(self) -> str:
        return self.name.lower()


@dataclass(frozen=True)
class Diagnostic:
    """What a check's `run` yields: how many, in words, and which elements."""

    count: int
    message: str
    sample: tuple[int, ...] = ()
    #: this finding's own severity where the check grades its findings (MC601: a wall the
    #: printer cannot lay down at all is an error, a thin one a warning); None: the check's.
    #: A user's `--severity` for the code still wins.
    severity: str | None = None


@dataclass(frozen=True)
class Finding:
    """A diagnostic with its check's identity and the severity the policy gave it."""

    code: str
    name: str
    severity: Severity
    message: str
    count: int
    sample: tuple[int, ...]
    #: in a container with several objects, the id of the object this finding is about (its
    #: sample then counts in that object's own vertex and face numbers); None: the whole file
    object: str | None = None

    @classmethod
    def from_dict(cls, record: dict[str, Any]) -> Finding:
        """A finding from its JSON record (the cache's, an object record's)."""
        return cls(
            record["code"],
            record["name"],
            Severity.parse(record["severity"]),
            record["message"],
            int(record["count"]),
            tuple(int(i) for i in record["sample"]),
            record.get("object"),
        )

    def to_dict(self) -> dict:
        record: dict[str, Any] = {
            "code": self.code,
            "name": self.name,
            "severity": self.severity.label,
            "message": self.message,
            "count": self.count,
            "sample": list(self.sample),
        }
        if self.object is not None:  # absent for a file of one object (the JSON is additive)
            record["object"] = self.object
        return record


@dataclass(frozen=True)
class FileReport:
    """Everything known about one file, ready for any formatter."""

    path: str
    status: str  # "ok" (read and analysed) or "error" (could not be)
    format: str | None
    stats: dict[str, Any] | None
    findings: tuple[Finding, ...]
    error: dict[str, str] | None = None
    source: dict[str, Any] | None = None
    timings: dict[str, float] | None = None
    #: with --timings, the peak resident memory (bytes) at the end of each timed stage, since
    #: the file's read began (Linux; None where it cannot be measured)
    memory: dict[str, int] | None = None
    verdict: str = ""
    baselined_error: bool = False  # an unreadable file already recorded in the baseline
    #: a container's placed objects, each analysed alone (name, id, transform, verdict, stats,
    #: findings as JSON records); None for single-object files. With several objects they
    #: decide: `findings` are theirs (each naming its `object`) plus the file's own, while
    #: `stats` stay those of the merged build (each object welded only within itself)
    objects: tuple[dict[str, Any], ...] | None = None

    @classmethod
    def from_dict(cls, record: dict[str, Any]) -> FileReport:
        """Rebuild a report from its JSON record (the cache stores these)."""
        findings = tuple(Finding.from_dict(f) for f in record["findings"])
        return cls(
            path=record["path"],
            status=record["status"],
            format=record["format"],
            stats=record["stats"],
            findings=findings,
            error=record["error"],
            source=record["source"],
            verdict=record["verdict"],
            objects=tuple(record["objects"]) if record.get("objects") else None,
        )

    def worst(self) -> Severity | None:
        if self.status == "error":
            return None if self.baselined_error else Severity.ERROR
        return max((f.severity for f in self.findings), default=None)

    def fails(self, threshold: Severity) -> bool:
        worst = self.worst()
        return worst is not None and worst >= threshold

    def to_dict(self) -> dict[str, Any]:
        record: dict[str, Any] = {
            "path": self.path,
            "status": self.status,
            "format": self.format,
            "verdict": self.verdict,
            "stats": self.stats,
            "findings": [f.to_dict() for f in self.findings],
            "error": self.error,
            "source": self.source,
        }
        if self.objects is not None:
            record["objects"] = list(self.objects)
        if self.timings is not None:
            record["timings"] = self.timings
        if self.memory is not None:
            record["memory"] = self.memory
        return record


class MeshReadError(Exception):
    """A file that cannot be read or analysed; `code` is an MC0xx catalogue code."""

    def __init__(self, code: str, message: str) -> None:
        super().__init__(message)
        self.code = code
        self.message = message


class ExitCode(IntEnum):
    OK = 0  # nothing at or above --fail-on
    FINDINGS = 1  # such findings, or a file that could not be read
    USAGE = 2  # bad option, missing path, bad config
    INTERNAL = 3  # a bug in meshcheck


def object_label(obj: dict[str, Any]) -> str:
    """How a report names one object of a container: `Bracket (object 3)`, and for a mesh
    placed several times `Cube (node 0 › mesh 0, 3 instances)`."""
    placed = len(obj.get("instances") or ())
    more = f", {placed} instances" if placed > 1 else ""
    return f"{obj['name']} ({obj['id']}{more})"
