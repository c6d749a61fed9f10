"""Tables for the terminal and for docs/benchmarks.md, plus the machine facts behind them.

A ratio without the machine it was measured on cannot be compared with the next run, so the
same facts (cores, memory, CPU model, versions, date) go with every table we publish. Text and
Markdown are rendered from the same rows so the two never disagree.
"""

from __future__ import annotations

import datetime as dt
import os
import platform
import subprocess
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from bench.compare import summary
from bench.run import Measurement

Row = Sequence[str]


def text_table(headers: Row, rows: Sequence[Row]) -> str:
    """Space-aligned table; first column left-aligned, the rest right-aligned."""
    widths = [max(len(str(x)) for x in col) for col in zip(headers, *rows, strict=True)]

    def line(cells: Row) -> str:
        out = [str(cells[0]).ljust(widths[0])]
        out += [str(c).rjust(w) for c, w in zip(cells[1:], widths[1:], strict=True)]
        return "  ".join(out).rstrip()

    rule = "  ".join("-" * w for w in widths)
    return "\n".join([line(headers), rule, *(line(r) for r in rows)])


def md_table(headers: Row, rows: Sequence[Row]) -> str:
    """GitHub-flavoured Markdown table with numeric columns right-aligned."""
    esc = [[str(c).replace("|", "\\|") for c in r] for r in [headers, *rows]]
    align = ["---"] + ["---:"] * (len(headers) - 1)
    lines = ["| " + " | ".join(r) + " |" for r in esc]
    lines.insert(1, "| " + " | ".join(align) + " |")
    return "\n".join(lines)


def _columns(ms: list[Measurement]) -> list[tuple[str, str]]:
    seen: dict[tuple[str, str], None] = {}
    for m in ms:
        seen.setdefault((m.fmt, m.case), None)
    return list(seen)


def baseline(ms: list[Measurement], fmt: str, case: str) -> tuple[str, float | None]:
    """meshcheck's best time for that column, else the floor's (named so in the table)."""
    for name in ("meshcheck", "floor"):
        for m in ms:
            if (m.fmt, m.case, m.tool) == (fmt, case, name) and m.best:
                return name, m.best
    return "none", None


def matrices(ms: list[Measurement]) -> dict[str, tuple[list[str], list[list[str]]]]:
    """'ratio' and 'rss' tables: a row per tool, a column per (format, case)."""
    cols = _columns(ms)
    tools = list(dict.fromkeys(m.tool for m in ms))
    index = {(m.fmt, m.case, m.tool): m for m in ms}
    # a torus column is named by its size; a real model by its name and size
    heads = ["tool"] + [
        f"{fmt.upper()} {case.split()[-1] if case.startswith('torus') else case}"
        for fmt, case in cols
    ]
    ratio_rows: list[list[str]] = []
    rss_rows: list[list[str]] = []
    bases = [baseline(ms, fmt, case) for fmt, case in cols]
    for tool in tools:
        r_row, m_row = [tool], [tool]
        for (fmt, case), (_, base) in zip(cols, bases, strict=True):
            m = index.get((fmt, case, tool))
            if m is None:
                r_row.append("n/a")
                m_row.append("n/a")
            elif not m.ok:
                r_row.append("failed")
                m_row.append("failed")
            else:
                mark = "" if not m.wrong else " ✗"
                r_row.append((f"{m.best / base:.2f}" if base else "?") + mark)
                m_row.append(_mib(m.rss))
        ratio_rows.append(r_row)
        rss_rows.append(m_row)
    base_row = ["= 1.00 is"] + [f"{name} {t:.3f}s" if t else "none" for name, t in bases]
    ratio_rows.append(base_row)
    return {"ratio": (heads, ratio_rows), "rss": (heads, rss_rows)}


def _mib(value: float | None) -> str:
    return "?" if value is None else f"{value:.0f}"


def detail_rows(ms: list[Measurement]) -> tuple[list[str], list[list[str]]]:
    """One row per measurement: times, ratio, RSS, what it answered and whether it was right."""
    heads = ["case", "fmt", "tool", "best s", "median s", "× base", "RSS MiB", "answers", "check"]
    rows = []
    for m in ms:
        _, base = baseline(ms, m.fmt, m.case)
        if not m.ok:
            reason = (m.error or "")[:50]
            rows.append([m.case, m.fmt, m.tool, "—", "—", "—", "—", "failed", reason])
            continue
        verdict = "ok" if not m.wrong else f"{len(m.wrong)} wrong"
        ratio = f"{m.best / base:.2f}" if base else "?"
        ans = summary(m.answers or {}) if m.files <= 1 else f"{m.files} files"
        rows.append(
            [
                m.case,
                m.fmt,
                m.tool,
                f"{m.best:.3f}",
                f"{m.median:.3f}",
                ratio,
                _mib(m.rss),
                ans,
                verdict,
            ]
        )
    return heads, rows


def batch_rows(
    ms: list[Measurement], singles: dict[str, Measurement], n_files: int
) -> tuple[list[str], list[list[str]]]:
    """Per-file cost: wall / files, and the marginal cost net of one single-file run."""
    heads = ["tool", "best s", "ms/file", "marginal ms/file", "RSS MiB", "files", "check"]
    rows = []
    for m in ms:
        if not m.ok:
            rows.append([m.tool, "—", "—", "—", "—", "—", f"failed: {(m.error or '')[:50]}"])
            continue
        one = singles.get(m.tool.split()[0])
        marginal = "—"
        if one is not None and one.ok and n_files > 1:
            marginal = f"{(m.best - one.best) * 1000 / (n_files - 1):.2f}"
        wrong = f"{len(m.wrong)} wrong" if m.wrong else "ok"
        if m.file_errors:
            wrong += f", {m.file_errors} errors"
        rows.append(
            [
                m.tool,
                f"{m.best:.2f}",
                f"{m.best * 1000 / n_files:.2f}",
                marginal,
                _mib(m.rss),
                str(m.files),
                wrong,
            ]
        )
    return heads, rows


def stage_rows(profiles: dict[str, dict[str, float]]) -> tuple[list[str], list[list[str]]]:
    """meshcheck's own stage timings per case, as shares of that run's whole-process wall."""
    heads = ["case", "stage", "seconds", "% of wall"]
    rows = []
    for case, timed in profiles.items():
        wall = timed.get("_wall")
        stages = {k: v for k, v in timed.items() if k != "_wall"}
        for stage, secs in stages.items():
            share = f"{100 * secs / wall:.0f}%" if wall else "—"
            rows.append([case, stage, f"{secs:.4f}", share])
        if wall:  # whatever the stages do not cover: interpreter, imports, report, exit
            rest = wall - sum(stages.values())
            rows.append([case, "(rest of process)", f"{rest:.4f}", f"{100 * rest / wall:.0f}%"])
    return heads, rows


def memory_rows(
    memory: dict[str, tuple[dict[str, int], int]],
) -> tuple[list[str], list[list[str]]]:
    """meshcheck's peak resident memory at the end of each stage (`--timings`' `memory`),
    what the stage added to the peak, and the peak per triangle."""
    heads = ["case", "stage", "peak MiB", "added MiB", "peak B/triangle"]
    rows = []
    for case, (peaks, triangles) in memory.items():
        before = 0
        for stage, peak in peaks.items():
            per = f"{peak / triangles:.0f}" if triangles else "—"
            rows.append([case, stage, f"{peak / 2**20:.0f}", f"{(peak - before) / 2**20:.0f}", per])
            before = peak
    return heads, rows


def disagreement_lines(ms: list[Measurement], examples: int = 3) -> list[str]:
    """'tool on case: field = X, expected Y' lines; a batch's are grouped by field."""
    out = []
    for m in ms:
        groups: dict[str, list[str]] = {}
        for name, got, want in m.wrong:
            file, _, fact = name.rpartition(":")
            what = f"{file} {got!r} (expected {want!r})" if file else f"{got!r}, expected {want!r}"
            groups.setdefault(fact, []).append(what)
        for fact, items in groups.items():
            where = f"{m.tool} on {m.fmt} {m.case}"
            if len(items) == 1 and " (expected " not in items[0]:
                out.append(f"{where}: {fact} = {items[0]}")
                continue
            shown = "; ".join(items[:examples]) + ("; …" if len(items) > examples else "")
            out.append(f"{where}: {fact} wrong in {len(items)} file(s): {shown}")
    return out


def failure_lines(ms: list[Measurement]) -> list[str]:
    """Each distinct failure once (tool, reason, stderr tail), with every case it hit."""
    groups: dict[tuple[str, str, str], list[str]] = {}
    for m in ms:
        if m.error is not None:
            key = (m.tool.split()[0], m.error, m.stderr_tail)
            groups.setdefault(key, []).append(f"{m.tool} on {m.fmt} {m.case}")
    out = []
    for (_, error, tail), where in groups.items():
        out.append(f"{', '.join(where)}: {error}")
        out += ["    " + ln for ln in tail.splitlines()]
    return out


# --------------------------------------------------------------------------------------------
# Machine facts


def _read(path: str) -> str:
    try:
        return Path(path).read_text()
    except OSError:
        return ""


def machine_facts(repo: Path) -> dict[str, Any]:
    """Cores, memory, CPU model, OS, date and the repo state the numbers belong to."""
    mem_kib = next(
        (
            int(ln.split()[1])
            for ln in _read("/proc/meminfo").splitlines()
            if ln.startswith("MemTotal")
        ),
        0,
    )
    cpu = next(
        (
            ln.split(":", 1)[1].strip()
            for ln in _read("/proc/cpuinfo").splitlines()
            if ln.startswith("model name")
        ),
        platform.processor() or "unknown",
    )
    git = subprocess.run(
        ["git", "-C", str(repo), "rev-parse", "--short", "HEAD"],
        capture_output=True,
        text=True,
        check=False,
    )
    facts: dict[str, Any] = {
        "date": dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "nproc": len(os.sched_getaffinity(0)),
        "memory": f"{mem_kib / 1024**2:.1f} GiB",
        "cpu": cpu,
        "os": f"{platform.system()} {platform.release()} {platform.machine()}",
        "commit": git.stdout.strip() if git.returncode == 0 else "no commit yet",
    }
    for var in ("OPENBLAS_CORETYPE", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"):
        if os.environ.get(var):
            facts[var] = os.environ[var]
    return facts
