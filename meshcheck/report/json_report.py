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


def document(
    reports: Sequence[Any], options: Any, summary: dict[str, Any], configs: Sequence[str] = ()
) -> dict[str, Any]:
    """The report; `config` is the config file of the run (null: none), `other_configs` the
    configs nearer to some files that governed those files (only when there are any)."""
    doc: dict[str, Any] = {
        "schema": SCHEMA_ID,
        "meshcheck_version": __version__,
        "config": configs[0] if configs else None,
        "options": options.as_report_dict(),
        "files": [r.to_dict() for r in sorted(reports, key=lambda r: r.path)],
        "summary": summary,
    }
    if len(configs) > 1:
        doc["other_configs"] = list(configs[1:])
    return doc


def render(
    reports: Sequence[Any],
    options: Any,
    summary: dict[str, Any],
    configs: Sequence[str] = (),
    **_: Any,
) -> str:
    text = json.dumps(
        document(reports, options, summary, configs), indent=2, ensure_ascii=True, allow_nan=False
    )
    return text + "\n"


def schema_path() -> str:
    import os

    return os.path.join(os.path.dirname(__file__), "report-v1.schema.json")
