"""CSV: one row per file (path, status, verdict, main stats, finding codes) for spreadsheets.

The columns are fixed (`COLUMNS`) and the first row names them; rows are sorted by path.
Missing values (the stats of an unreadable file, a genus or volume that is undefined) are empty
cells; booleans are `true`/`false` as in JSON; `codes` lists the file's finding codes separated
by spaces, in the report's order (by severity, then code); an unreadable file has its code in
`error_code`. Quoting is RFC 4180's (the csv module's minimal quoting), so commas and quotes
in a file name stay inside their quoted cell; rows end in `\\n` (a cell never holds a line
break, see below, and a text-mode stream adds the CR where the platform wants it).

Like the text report, every string from a path or a file goes through `printable`: control
characters (newline included) and undecodable name bytes appear as `\\x1b`, `\\x0a`,
`\\udcff`, so each row is one physical line (grep, sort and `wc -l` work), printing the CSV on
a terminal is safe, and the output is valid UTF-8. Names without control characters — commas,
quotes, `%`, spaces, any Unicode — are written exactly as they are, so a script can open them.
A text cell that a spreadsheet would evaluate as a formula — one starting with `=`, `+`, `-`,
`@`, a tab or a carriage return — is prefixed with `'` (OWASP's advice on CSV injection): a
file named `=HYPERLINK(…).stl` stays a name. Numbers are never prefixed (`-1.5` is a volume).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from typing import Any

from meshcheck.report.text import printable

STAT_COLUMNS = (
    "vertices",
    "faces",
    "edges",
    "boundary_edges",
    "non_manifold_edges",
    "components",
    "genus",
    "closed",
    "winding_consistent",
    "volume",
)
COLUMNS = ("path", "status", "verdict", "format", *STAT_COLUMNS, "error_code", "codes")


def cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, int):
        return str(value)
    text = printable(str(value))
    return "'" + text if text[:1] in _FORMULA_STARTS else text


_FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")


def row(report: Any) -> dict[str, str]:
    stats = report.stats or {}
    values: dict[str, Any] = {
        "path": report.path,
        "status": report.status,
        "verdict": report.verdict,
        "format": report.format,
        **{name: stats.get(name) for name in STAT_COLUMNS},
        "error_code": report.error["code"] if report.error else None,
        "codes": " ".join(f.code for f in report.findings),
    }
    return {name: cell(values[name]) for name in COLUMNS}


def render(reports: Sequence[Any], options: Any, summary: dict[str, Any], **_: Any) -> str:
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    for report in sorted(reports, key=lambda r: r.path):
        writer.writerow(row(report))
    return out.getvalue()
