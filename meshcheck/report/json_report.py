"""The JSON report (`meshcheck/report/v1`): deterministic, schema-described, for CI scripts.

Files are sorted by path and findings by severity then code; no timestamps or timings unless
`--timings`. The JSON Schema beside this module describes it and the tests validate against it.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

from meshcheck._version import __version__

SCHEMA_ID = "meshcheck/report/v1"


def document(reports: Sequence[Any], options: Any, summary: dict[str, Any]) -> dict[str, Any]:
    return {
        "schema": SCHEMA_ID,
        "meshcheck_version": __version__,
        "options": options.as_report_dict(),
        "files": [r.to_dict() for r in sorted(reports, key=lambda r: r.path)],
        "summary": summary,
    }


def render(reports: Sequence[Any], options: Any, summary: dict[str, Any], **_: Any) -> str:
    text = json.dumps(
        document(reports, options, summary), indent=2, ensure_ascii=True, allow_nan=False
    )
    return text + "\n"


def schema_path() -> str:
    import os

    return os.path.join(os.path.dirname(__file__), "report-v1.schema.json")
