"""CSV: one row per file (path, status, verdict, main stats, finding codes) for spreadsheets.

The columns are fixed (`COLUMNS`) and the first row names them; rows are sorted by path. A
container with several objects (3MF, glTF) has, after its file row, one row per object: the
same path, the object's verdict, stats and codes, and its name in the last column, `object`
(`Bracket (build item 2 › object 2)`; empty on file rows: filter on it to get one row per file).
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
COLUMNS = ("path", "status", "verdict", "format", *STAT_COLUMNS, "error_code", "codes", "object")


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
        "object": None,
    }
    return {name: cell(values[name]) for name in COLUMNS}


def object_rows(report: Any) -> list[dict[str, str]]:
    """One row per object of a container file (none for other files)."""
    from meshcheck.report.shared import object_label

    rows = []
    for obj in report.objects or ():
        stats = obj["stats"] or {}
        values: dict[str, Any] = {
            "path": report.path,
            "status": report.status,
            "verdict": obj["verdict"],
            "format": report.format,
            **{name: stats.get(name) for name in STAT_COLUMNS},
            "error_code": None,
            "codes": " ".join(f["code"] for f in obj["findings"]),
            "object": object_label(obj),
        }
        rows.append({name: cell(values[name]) for name in COLUMNS})
    return rows


def render(reports: Sequence[Any], options: Any, summary: dict[str, Any], **_: Any) -> str:
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    for report in sorted(reports, key=lambda r: r.path):
        writer.writerow(row(report))
        writer.writerows(object_rows(report))
    return out.getvalue()
