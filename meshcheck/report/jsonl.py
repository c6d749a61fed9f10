"""JSON Lines: one file record per line, then one summary line — for tools that stream.

Each record is exactly the JSON report's `files[i]` (same keys, same order, same values), so a
consumer can `grep`, `jq -c` or read line by line without holding a whole document; the last
line is `{"summary": {...}}`, the JSON report's summary. A record line always has a `path` key
and the summary line never does. Lines are sorted by path like the JSON report; on stdout the
CLI streams them as files finish, in that same order (a line as soon as every earlier path is
done).
`ensure_ascii` keeps every line pure ASCII: control characters and undecodable name bytes
(surrogate escapes) are `\\u` escapes, so no line can be split or forged by a hostile name.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any


def _line(data: Any) -> str:
    return json.dumps(data, ensure_ascii=True, allow_nan=False, separators=(",", ":"))


def record_line(report: Any) -> str:
    """One file's line (for streaming)."""
    return _line(report.to_dict()) + "\n"


def summary_line(summary: dict[str, Any]) -> str:
    return _line({"summary": summary}) + "\n"


def render(reports: Sequence[Any], options: Any, summary: dict[str, Any], **_: Any) -> str:
    lines = [_line(r.to_dict()) for r in sorted(reports, key=lambda r: r.path)]
    lines.append(_line({"summary": summary}))
    return "\n".join(lines) + "\n"
