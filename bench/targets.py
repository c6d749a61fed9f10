"""The performance issue's targets, judged from one run's raw results (met / missed and why).

`python -m bench` puts this section in docs/benchmarks.md; `python -m bench.targets RAW.json
[--write-docs]` renders it again from a saved run (e.g. after the targets change).
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path
from typing import Any

from bench import meshes

HEADING = "### Against the targets of the performance issue"
MIB = 1024 * 1024


def _best(single: list[dict[str, Any]], case: str, fmt: str, tool: str) -> dict | None:
    for m in single:
        if m["case"] == case and m["format"] == fmt and m["tool"] == tool and m["ok"]:
            return m
    return None


def _dominant(profiles: dict[str, dict[str, float]], fmt: str, case: str) -> str:
    stages = {k: v for k, v in profiles.get(f"{fmt} {case}", {}).items() if not k.startswith("_")}
    if not stages:
        return ""
    total = sum(stages.values())
    top = sorted(stages.items(), key=lambda kv: -kv[1])[:3]
    return ", ".join(f"{k} {v / total:.0%}" for k, v in top)


def target_lines(raw: dict[str, Any]) -> list[str]:
    """Markdown: one row per target with the measured value and met/missed."""
    single, profiles = raw.get("single", []), raw.get("stage_profiles", {})
    rows: list[tuple[str, str, str, str]] = []

    def ratio(case: str, fmt: str, peer: str, limit: float, label: str) -> None:
        mc, other = _best(single, case, fmt, "meshcheck"), _best(single, case, fmt, peer)
        if mc is None or other is None:
            return
        r = mc["best_s"] / other["best_s"]
        why = "" if r <= limit else _dominant(profiles, fmt, case)
        rows.append((label, f"≤ {limit:g}×", f"{r:.3f}×", _verdict(r <= limit, why)))

    def memory(case: str, fmt: str, limit_bytes: float, per_triangle: bool) -> None:
        mc = _best(single, case, fmt, "meshcheck")
        if mc is None:
            return
        rss = mc["peak_rss_mib"] * MIB
        if per_triangle:
            value = rss / meshes.parse_size(case.split()[-1])
            rows.append(
                (
                    f"{fmt.upper()} {case.split()[-1]}: peak RSS per triangle",
                    f"≤ {limit_bytes:g} B",
                    f"{value:.0f} B",
                    _verdict(value <= limit_bytes, ""),
                )
            )
        else:
            rows.append(
                (
                    f"{fmt.upper()} {case}: peak RSS",
                    f"≤ {limit_bytes / MIB / 1024:g} GiB",
                    f"{rss / MIB:.0f} MiB",
                    _verdict(rss <= limit_bytes, ""),
                )
            )

    # issue 17: real models in file order (bench/real_models.py)
    ratio("rocker-arm 1.29M", "stl", "admesh", 1.0, "rocker-arm 1.29M: time vs ADMesh --exact")
    ratio("rocker-arm 1.29M", "stl", "trimesh", 0.25, "rocker-arm 1.29M: time vs trimesh")
    memory("rocker-arm 1.29M", "stl", 1.5 * 1024 * MIB, per_triangle=False)
    ratio("rocker-arm 5.14M", "stl", "admesh", 0.5, "rocker-arm 5.14M: time vs ADMesh --exact")
    ratio("stanford-bunny 1.11M", "stl", "admesh", 1.0, "bunny scan 1.11M: time vs ADMesh")
    ratio("torus 1M", "stl", "admesh", 1.0, "STL 1M: time vs ADMesh --exact")
    ratio("torus 1M", "stl", "trimesh", 0.25, "STL 1M: time vs trimesh")
    memory("torus 1M", "stl", 1.5 * 1024 * MIB, per_triangle=False)
    for case in ("torus 4M", "torus 10M"):
        for fmt in ("stl", "ply"):
            ratio(case, fmt, "trimesh", 0.25, f"{fmt.upper()} {case.split()[1]}: time vs trimesh")
            if fmt == "stl":
                ratio(case, fmt, "admesh", 0.2, f"STL {case.split()[1]}: time vs ADMesh --exact")
            memory(case, fmt, 400, per_triangle=True)
    batch = {m["tool"]: m for m in raw.get("batch", []) if m["ok"]}
    one, two = batch.get("meshcheck -j1"), batch.get("meshcheck -j2")
    if one:
        per_file = one["best_s"] / max(1, one["files"]) * 1000
        rows.append(
            (
                "batch: time per small file, -j1",
                "≤ 5 ms",
                f"{per_file:.2f} ms",
                _verdict(per_file <= 5, ""),
            )
        )
    if one and two:
        speedup = one["best_s"] / two["best_s"]
        rows.append(
            (
                "batch: -j2 speed-up over -j1",
                "≥ 1.7×",
                f"{speedup:.2f}×",
                _verdict(speedup >= 1.7, ""),
            )
        )
    if not rows:
        return []
    table = ["| target | goal | measured | |", "| --- | ---: | ---: | --- |"]
    table += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows]
    return [
        HEADING,
        "",
        "Ratios are meshcheck's best wall time over the peer's, in this run. For a missed time",
        "target the largest stages of meshcheck's `--timings` profile are named (shares of the",
        "measured stages).",
        "",
        *table,
        "",
    ]


def _verdict(met: bool, why: str) -> str:
    if met:
        return "met"
    return f"missed ({why})" if why else "missed"


def replace_section(text: str, lines: list[str]) -> str:
    """`text` with the targets section replaced (or put first under ## Results)."""
    block = "\n".join(lines)
    pattern = re.compile(re.escape(HEADING) + r".*?(?=\n### |\n## |\Z)", re.S)
    if pattern.search(text):
        return pattern.sub(block.rstrip("\n") + "\n", text, count=1)
    return text.replace("## Results\n\n", "## Results\n\n" + block + "\n", 1)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m bench.targets", description=__doc__)
    p.add_argument("raw", type=Path, help="raw results of a run (python -m bench --json)")
    p.add_argument("--write-docs", action="store_true", help="update docs/benchmarks.md")
    args = p.parse_args(argv)
    lines = target_lines(json.loads(args.raw.read_text()))
    print("\n".join(lines))
    if args.write_docs:
        docs = Path(__file__).resolve().parent.parent / "docs" / "benchmarks.md"
        docs.write_text(replace_section(docs.read_text(), lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
