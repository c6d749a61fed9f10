"""The human report: a verdict line per file, its findings by severity, a stats line, a summary.

Every string that came from a file or a path goes through `printable`, so a hostile name or
solid name can never put terminal escape sequences on the user's screen.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from meshcheck.report.shared import labelled

_STYLE = {"error": "red", "warning": "yellow", "info": "cyan"}


#: Bidirectional controls: a name holding U+202E shows its end first ("gpj.lts" tricks);
#: printed escaped, like control characters (Trojan Source, CVE-2021-42574).
_BIDI = frozenset((0x061C, 0x200E, 0x200F, *range(0x202A, 0x202F), *range(0x2066, 0x206A)))


def printable(text: str) -> str:
    """Escape control characters, bidirectional controls and lone surrogates (from
    undecodable names) for a terminal."""
    out = []
    for ch in text:
        code = ord(ch)
        if (
            code < 32
            or code == 127
            or 0x80 <= code < 0xA0
            or 0xD800 <= code <= 0xDFFF
            or code in _BIDI
        ):
            out.append(f"\\x{code:02x}" if code < 256 else f"\\u{code:04x}")
        else:
            out.append(ch)
    return "".join(out)


def _paint(text: str, colour: str | None, enabled: bool, bold: bool = False) -> str:
    if not enabled or colour is None:
        return text
    import click

    return click.style(text, fg=colour, bold=bold)


def _faces_in_chi(stats: dict[str, Any]) -> str:
    """Which F χ = V − E + F uses, when it is not F itself: the polygons of a polygon mesh
    (its edges are their sides), or the non-degenerate triangles."""
    polygons = stats.get("polygons", stats["faces"])
    if polygons != stats["faces"]:
        counted = polygons - stats["degenerate_faces"]
        return f" ({counted} polygon{'s' if counted != 1 else ''} in χ)"
    if stats.get("degenerate_faces"):
        return f" ({stats['faces'] - stats['degenerate_faces']} in χ)"
    return ""


def _stats_line(stats: dict[str, Any]) -> str:
    volume = stats["volume"]
    parts = [
        f"V={stats['vertices']}",
        f"E={stats['edges']}",
        f"F={stats['faces']}" + _faces_in_chi(stats),
        f"χ={stats['euler_characteristic']}",
        f"genus={'—' if stats['genus'] is None else stats['genus']}",
        f"components={stats['components']}",
        f"volume={'—' if volume is None else format(volume, '.6g')}",
        f"area={'—' if stats['area'] is None else format(stats['area'], '.6g')}",
        f"degree {stats['degree_min']}–{stats['degree_max']}" if stats["degree_min"] else "",
    ]
    if stats["duplicate_vertices"]:
        parts.append(f"welded {stats['duplicate_vertices']} duplicate vertices")
    return "  ".join(p for p in parts if p)


def render(
    reports: Sequence[Any],
    options: Any,
    summary: dict[str, Any],
    *,
    color: bool = False,
    quiet: bool = False,
    configs: Sequence[str] = (),
    **_: Any,
) -> str:
    lines: list[str] = []
    threshold = options.fail_severity
    for report in sorted(reports, key=lambda r: r.path):
        if quiet and not report.fails(threshold):
            continue
        name = printable(report.path)
        if report.status == "error":
            err = report.error
            lines.append(
                f"{_paint(name, None, color, True)}: "
                f"{_paint('unreadable', 'red', color, True)} — {printable(err['code'])} "
                f"{printable(err['message'])}"
            )
            continue
        colour = "red" if report.fails(threshold) else ("yellow" if report.findings else "green")
        verdict = printable(report.verdict)  # escaped too: it may come from a cache entry
        lines.append(f"{_paint(name, None, color, True)}: {_paint(verdict, colour, color)}")
        for f in report.findings:
            label = f"{f.severity.label:<7}"
            where = ""
            if f.sample:
                shown = ", ".join(str(i) for i in f.sample)
                more = ", …" if f.count > len(f.sample) and len(f.sample) > 1 else ""
                where = f"  [{shown}{more}]"
            lines.append(
                f"  {_paint(label, _STYLE[f.severity.label], color)} {printable(f.code)} "
                f"{printable(f.name)}: "
                f"{printable(labelled(report, f))}{_paint(where, 'bright_black', color)}"
            )
        if not quiet:
            lines.append("  " + _paint(_stats_line(report.stats), "bright_black", color))
        lines.extend(_object_lines(report, quiet, color))
    if len(reports) > 1:
        lines.extend(_summary_table(reports, summary))
    lines.append(_summary_line(summary, options))
    if configs:
        lines.append(f"config: {', '.join(printable(c) for c in configs)}")
    return "\n".join(lines) + "\n"


def _object_lines(report: Any, quiet: bool, color: bool) -> list[str]:
    """A container's objects under its file: `  › Bracket (object 3): verdict`. Their
    findings are the file's, listed above it, each naming its object (sample ids are the
    object's own vertex and face numbers)."""
    from meshcheck.report.shared import object_label

    lines = []
    named = {f.object for f in report.findings}
    for obj in report.objects or ():
        if quiet and obj["id"] not in named:
            continue
        label = printable(object_label(obj))
        lines.append(f"  › {_paint(label, None, color, True)}: {printable(obj['verdict'])}")
    return lines


def _summary_table(reports: Sequence[Any], summary: dict[str, Any]) -> list[str]:
    """Files per code (and the slowest files when timings were measured)."""
    from meshcheck.checks import BY_CODE

    rows = ["", "files by check:"]
    for code, files in summary["files_by_code"].items():
        name = BY_CODE[code].name if code in BY_CODE else ""
        rows.append(f"  {code} {name:<24} {files:>6}")
    if len(rows) == 2:
        rows.append("  (none)")
    timed = [r for r in reports if r.timings]
    if timed:
        rows.append("slowest files:")
        for r in sorted(timed, key=lambda r: -sum(r.timings.values()))[:5]:
            peak = f"  peak {max(r.memory.values()) / 2**20:7.1f} MiB" if r.memory else ""
            rows.append(f"  {sum(r.timings.values()):8.3f} s{peak}  {printable(r.path)}")
    return rows


def _summary_line(summary: dict[str, Any], options: Any) -> str:
    from meshcheck.report.shared import summary_sentence

    return summary_sentence(summary, options.fail_on)
