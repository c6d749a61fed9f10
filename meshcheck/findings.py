"""Severities and the finished Finding record the reports render.

Kept free of numpy so the catalogue commands (`rules`, `explain`) start fast.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum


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


@dataclass(frozen=True)
class Finding:
    """A diagnostic with its check's identity and the severity the policy gave it."""

    code: str
    name: str
    severity: Severity
    message: str
    count: int
    sample: tuple[int, ...]

    def to_dict(self) -> dict:
        return {
            "code": self.code,
            "name": self.name,
            "severity": self.severity.label,
            "message": self.message,
            "count": self.count,
            "sample": list(self.sample),
        }
