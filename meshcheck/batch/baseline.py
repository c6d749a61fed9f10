"""Baselines: record today's findings so that only new or worse ones fail a build.

A baseline maps each path (relative to the working folder) and code to a count. Applying it
drops a file's findings of a code whose count is not above the recorded one; an error record
is dropped when its code was recorded. The file is sorted JSON, stable under reordering and -j.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

SCHEMA = "meshcheck/baseline/v1"


class BaselineError(Exception):
    """A baseline file that cannot be read."""


def _key(path: str) -> str:
    return os.path.relpath(os.path.abspath(path)).replace(os.sep, "/")


def entries(reports: Sequence[Any]) -> dict[str, dict[str, int]]:
    table: dict[str, dict[str, int]] = {}
    for report in reports:
        codes: dict[str, int] = {}
        if report.error:
            codes[report.error["code"]] = 1
        for finding in report.findings:
            codes[finding.code] = codes.get(finding.code, 0) + finding.count
        if codes:
            table[_key(report.path)] = dict(sorted(codes.items()))
    return dict(sorted(table.items()))


def dump(reports: Sequence[Any]) -> str:
    return (
        json.dumps({"schema": SCHEMA, "files": entries(reports)}, indent=2, sort_keys=True) + "\n"
    )


MAX_BASELINE_BYTES = 256 << 20


def load(path: str) -> dict[str, dict[str, int]]:
    from meshcheck.batch.config import SmallFileError, read_small_file

    try:
        data = json.loads(read_small_file(path, MAX_BASELINE_BYTES).decode("utf-8"))
    except SmallFileError as error:
        raise BaselineError(f"cannot read baseline: {error}") from None
    except ValueError as error:
        raise BaselineError(f"{path}: cannot read baseline: {error}") from None
    if (
        not isinstance(data, dict)
        or data.get("schema") != SCHEMA
        or not isinstance(data.get("files"), dict)
    ):
        raise BaselineError(f"{path}: not a meshcheck baseline ({SCHEMA})")
    return data["files"]


def apply(reports: Sequence[Any], baseline: dict[str, dict[str, int]]) -> list[Any]:
    """Reports with baselined findings removed (new codes and higher counts stay)."""
    out = []
    for report in reports:
        known = baseline.get(_key(report.path), {})
        if not known:
            out.append(report)
            continue
        totals: dict[str, int] = {}
        for finding in report.findings:
            totals[finding.code] = totals.get(finding.code, 0) + finding.count
        kept = tuple(f for f in report.findings if totals[f.code] > known.get(f.code, 0))
        hidden = len(report.findings) - len(kept)
        # the verdict describes the mesh; say that what it names is known, not new
        verdict = report.verdict + (
            f" — {hidden} known finding{'s' if hidden != 1 else ''} in the baseline"
            if hidden
            else ""
        )
        if report.error and report.error["code"] in known:
            out.append(replace(report, findings=kept, baselined_error=True, verdict=verdict))
        else:
            out.append(replace(report, findings=kept, verdict=verdict))
    return out


def suppressed(before: Sequence[Any], after: Sequence[Any]) -> int:
    """How many findings (and unreadable-file errors) a baseline took out of a run."""
    count = sum(len(r.findings) for r in before) - sum(len(r.findings) for r in after)
    return count + sum(1 for r in after if getattr(r, "baselined_error", False))
