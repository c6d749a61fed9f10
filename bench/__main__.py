"""`python -m bench`: generate the meshes, time every tool, print (and optionally publish) tables.

One command so that anyone can reproduce the published numbers on their own machine, and so a
smoke test (`python -m bench --quick --no-peers`) can keep the harness itself from rotting.
The harness never fails because a tool failed: that is a result. It exits non-zero only on its
own errors, or with `--strict` when some tool contradicted the construction.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bench import measure, meshes, report, targets
from bench.run import (
    Job,
    Measurement,
    batch_jobs,
    check_batch,
    check_single,
    single_file_jobs,
    time_jobs,
)
from bench.tools import available as tool_available
from bench.tools import make_tools, meshcheck_cold_args, versions

BENCH = Path(__file__).resolve().parent
REPO = BENCH.parent
DEFAULT_SIZES = "10k,100k,1M"
PEERS = ("admesh", "trimesh", "pymeshlab", "open3d")


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog="python -m bench",
        description="Time meshcheck against its peers on meshes of known topology.",
    )
    p.add_argument("--sizes", default=DEFAULT_SIZES, help="torus sizes, e.g. 10k,100k,1M,4M,10M")
    p.add_argument("--formats", default="stl,ply", help="file formats of the torus cases")
    p.add_argument(
        "--real",
        default=None,
        help="real models in file order, name:subdivision levels (default: "
        "rocker-arm:3,rocker-arm:4,stanford-bunny:2; 'none' for none)",
    )
    p.add_argument("-n", "--repeat", type=int, default=3, help="runs per tool and case (best of N)")
    p.add_argument(
        "--repeat-large",
        type=int,
        default=None,
        help="runs per tool for cases from --large-from triangles (default: --repeat)",
    )
    p.add_argument(
        "--large-from", default="10M", help="triangle count where --repeat-large applies"
    )
    p.add_argument(
        "--tools",
        default=None,
        help="comma list from floor,meshcheck,admesh,trimesh,pymeshlab,open3d (default: all)",
    )
    p.add_argument("--no-peers", action="store_true", help="only floor and meshcheck")
    p.add_argument("--batch-files", type=int, default=2000, help="files in the batch folder")
    p.add_argument("--no-batch", action="store_true", help="skip the batch-folder case")
    p.add_argument(
        "--jobs",
        default="-j1,-j2",
        help="meshcheck parallelism flags for the batch case (comma list)",
    )
    p.add_argument("--quick", action="store_true", help="smoke test: 10k only, N=1, no batch")
    p.add_argument("--python", default=sys.executable, help="interpreter for meshcheck")
    p.add_argument(
        "--meshcheck-args",
        dest="meshcheck_args_text",
        default="",
        help="extra flags for `meshcheck check` (the harness adds --no-cache and --timeout)",
    )
    p.add_argument(
        "--peer-python", default=None, help="interpreter for floor/trimesh/... (default --python)"
    )
    p.add_argument("--cache", type=Path, default=BENCH / ".cache", help="where meshes go")
    p.add_argument("--timeout", type=float, default=900.0, help="seconds before a run is killed")
    p.add_argument("--json", type=Path, default=None, help="raw results (default CACHE/last.json)")
    p.add_argument(
        "--rss",
        choices=("auto", "gnu-time", "launcher"),
        default="auto",
        help="how peak RSS is read (see bench/measure.py)",
    )
    p.add_argument("--write-docs", action="store_true", help="write docs/benchmarks.md")
    p.add_argument(
        "--strict",
        action="store_true",
        help="exit 1 if meshcheck failed on a single-file case or any tool answered wrongly",
    )
    args = p.parse_args(argv)
    if args.real is None:
        from bench.real_models import DEFAULT_REAL

        args.real = "none" if args.quick else DEFAULT_REAL
    if args.quick:
        args.sizes, args.repeat = "10k", 1
        if "--batch-files" not in (argv if argv is not None else sys.argv[1:]):
            args.no_batch = True
    args.peer_python = args.peer_python or args.python
    args.cache = args.cache.resolve()  # children run from the repo root
    if args.repeat < 1:
        p.error("--repeat must be at least 1")
    if args.repeat_large is None:
        args.repeat_large = args.repeat
    if args.repeat_large < 1:
        p.error("--repeat-large must be at least 1")
    return args


def _large_note(args: argparse.Namespace, large_from: int) -> str:
    """How many runs the largest cases got, when that differs from --repeat."""
    if args.repeat_large == args.repeat:
        return ""
    return f" (best of {args.repeat_large} from {args.large_from} triangles)"


def select_tools(args: argparse.Namespace, log) -> list:
    """The tools that were asked for and can run here; say why others are skipped."""
    tools = make_tools(args.python, args.peer_python, args.meshcheck_args)
    names = [t.name for t in tools]
    if args.tools:
        wanted = [w.strip() for w in args.tools.split(",") if w.strip()]
        unknown = set(wanted) - set(names)
        if unknown:
            raise SystemExit(f"unknown tool(s): {', '.join(sorted(unknown))}; known: {names}")
    else:
        wanted = names
    if args.no_peers:
        wanted = [w for w in wanted if w not in PEERS]
    chosen = []
    for t in tools:
        if t.name not in wanted:
            continue
        ok, why = tool_available(t, args.peer_python)
        if ok:
            chosen.append(t)
        else:
            log(f"  skipping {t.name}: {why}")
    return chosen


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)

    def log(msg: str) -> None:
        print(msg, flush=True)

    t_start = time.perf_counter()
    measure.force_rss_method(args.rss)
    facts = report.machine_facts(REPO)
    facts["peak RSS via"] = measure.rss_method()
    load_start = os.getloadavg()[0]
    log(
        f"meshcheck bench — {facts['date']}, {facts['nproc']} cpu, {facts['memory']}, "
        f"{facts['cpu']}"
    )
    extra = shlex.split(args.meshcheck_args_text or "")
    args.meshcheck_args = (*meshcheck_cold_args(args.python, REPO, args.timeout), *extra)
    facts["meshcheck flags added"] = " ".join(args.meshcheck_args) or "none"
    tools = select_tools(args, log)
    log("  tools: " + ", ".join(t.name for t in tools))
    log(f"  meshcheck flags added: {facts['meshcheck flags added']}")
    vers = versions(args.peer_python, args.python, REPO)
    log("  versions: " + ", ".join(f"{k} {v}" for k, v in vers.items()))

    sizes = [meshes.parse_size(s) for s in args.sizes.split(",") if s.strip()]
    formats = tuple(f.strip().lower() for f in args.formats.split(",") if f.strip())
    bad = set(formats) - {"stl", "ply"}
    if bad:
        raise SystemExit(f"unknown format(s): {', '.join(sorted(bad))}")

    log(f"\n== meshes (cache: {args.cache})")
    cases = [m for n in sizes for m in meshes.torus_case(args.cache, n, formats, log=log)]
    if args.real != "none":
        from bench.real_models import real_cases

        cases += real_cases(args.cache, args.real, log=log)
    batch = None
    if not args.no_batch and args.batch_files > 0:
        batch = meshes.batch_case(args.cache, args.batch_files, log=log)

    large_from = meshes.parse_size(args.large_from)
    log(f"\n== single files, best of {args.repeat}{_large_note(args, large_from)}")
    single: list[Measurement] = []
    profiles: dict[str, dict[str, float]] = {}
    timings_supported = True
    memory: dict[str, tuple[dict[str, int], int]] = {}  # case -> (stage peaks, triangles)
    mc_tool = next((t for t in tools if t.name == "meshcheck"), None)
    for mesh in cases:
        got = time_jobs(
            single_file_jobs(tools, mesh),
            case=mesh.label,
            fmt=mesh.fmt,
            repeat=args.repeat if mesh.expected.triangles < large_from else args.repeat_large,
            cwd=REPO,
            timeout=args.timeout,
            check=check_single(mesh.expected),
            log=log,
        )
        single += got
        mc = next((m for m in got if m.tool == "meshcheck"), None)
        if mc_tool and mc and mc.ok and timings_supported:
            argv = mc_tool.argv(mesh.path)
            job = Job(mc_tool, "meshcheck --timings", [*argv[:-1], "--timings", argv[-1]])
            (prof,) = time_jobs(
                [job],
                case=mesh.label,
                fmt=mesh.fmt,
                repeat=1,
                cwd=REPO,
                timeout=args.timeout,
                check=lambda m, a: None,
                log=log,
            )
            stages = (prof.answers or {}).get("timings")
            if prof.ok and stages:
                # the same process's wall, so the stages and the rest add up to it
                profiles[f"{mesh.fmt} {mesh.label}"] = {**stages, "_wall": prof.runs[0].wall}
                peaks = (prof.answers or {}).get("memory")
                if peaks:
                    memory[f"{mesh.fmt} {mesh.label}"] = (peaks, mesh.expected.triangles)
            else:
                timings_supported = False
                log("    (no `timings` object from meshcheck --timings; skipping stage profiles)")

    batch_ms: list[Measurement] = []
    batch_single: dict[str, Measurement] = {}
    if batch is not None:
        folder, expected = batch
        label = f"batch {len(expected)}"
        log(f"\n== batch folder {folder.name}: {len(expected)} files, best of {args.repeat}")
        flags = tuple(j.strip() for j in args.jobs.split(",") if j.strip())
        batch_ms = time_jobs(
            batch_jobs(tools, folder, flags),
            case=label,
            fmt="stl",
            repeat=args.repeat,
            cwd=REPO,
            timeout=args.timeout,
            check=check_batch(expected),
            log=log,
        )
        mc_batch = [m for m in batch_ms if m.tool.startswith("meshcheck")]
        if mc_batch and not any(m.ok for m in mc_batch) and mc_tool:
            log("    meshcheck failed with every -j flag; trying without one")
            batch_ms += time_jobs(
                [Job(mc_tool, "meshcheck", mc_tool.argv(folder))],
                case=label,
                fmt="stl",
                repeat=args.repeat,
                cwd=REPO,
                timeout=args.timeout,
                check=check_batch(expected),
                log=log,
            )
        first = sorted(expected)[0]
        one = meshes.MeshFile(folder / first, "stl", "1 small file", expected[first])
        batch_tools = [t for t in tools if t.batch]
        for m in time_jobs(
            single_file_jobs(batch_tools, one),
            case="1 small file",
            fmt="stl",
            repeat=args.repeat,
            cwd=REPO,
            timeout=args.timeout,
            check=check_single(one.expected),
            log=log,
        ):
            batch_single[m.tool] = m

    facts["load average (start, end)"] = f"{load_start:.2f}, {os.getloadavg()[0]:.2f}"
    outcome = Outcome(
        facts=facts,
        versions=vers,
        tool_notes={t.name: t.note for t in tools},
        single=single,
        profiles=profiles,
        batch=batch_ms,
        batch_single=batch_single,
        batch_files=len(batch[1]) if batch else 0,
        memory=memory,
    )
    results = render(args, outcome, log)
    results["elapsed_s"] = time.perf_counter() - t_start
    out = args.json or args.cache / "last.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=1, default=str))
    log(f"\nraw results: {out}  ({results['elapsed_s']:.0f} s in all)")
    wrong = any(m.wrong for m in [*single, *batch_ms])
    mc_failed = any(m.tool == "meshcheck" and not m.ok for m in single)
    return 1 if (args.strict and (wrong or mc_failed)) else 0


@dataclass
class Outcome:
    """Everything one sitting measured, for the tables, the docs and the raw JSON."""

    facts: dict[str, Any]
    versions: dict[str, str]
    tool_notes: dict[str, str]
    single: list[Measurement]
    profiles: dict[str, dict[str, float]]
    batch: list[Measurement]
    batch_single: dict[str, Measurement]
    batch_files: int
    #: case -> (meshcheck's peak resident bytes at the end of each stage, triangles)
    memory: dict[str, tuple[dict[str, int], int]] = field(default_factory=dict)


def render(args: argparse.Namespace, o: Outcome, log: Callable[[str], None]) -> dict[str, Any]:
    """Print the tables, write docs if asked, and return the raw results document."""
    md: list[str] = []
    base_note = (
        "ratio of best wall time to meshcheck's (= 1.00; the floor's where meshcheck failed); "
        "✗ = a wrong answer"
    )
    if o.single:
        mats = report.matrices(o.single)
        heads, rows = mats["ratio"]
        runs = f"{args.repeat}{_large_note(args, meshes.parse_size(args.large_from))}"
        title = f"wall time, best of {runs}: {base_note}"
        log(f"\n== {title}\n" + report.text_table(heads, rows))
        md += [f"### Wall time (best of {runs})", "", base_note + ".", ""]
        md += [report.md_table(heads, rows), ""]
        heads, rows = mats["rss"]
        log("\n== peak RSS, MiB (largest of the runs)\n" + report.text_table(heads, rows))
        md += ["### Peak RSS (MiB)", "", report.md_table(heads, rows), ""]
        heads, rows = report.detail_rows(o.single)
        log("\n== details\n" + report.text_table(heads, rows))
        md += ["### Details", "", report.md_table(heads, rows), ""]
    if o.profiles:
        heads, rows = report.stage_rows(o.profiles)
        log("\n== meshcheck stage profile (--timings)\n" + report.text_table(heads, rows))
        md += ["### meshcheck stage profile (`--timings`)", "", report.md_table(heads, rows), ""]
    if o.memory:
        heads, rows = report.memory_rows(o.memory)
        log("\n== meshcheck peak memory by stage (--timings)\n" + report.text_table(heads, rows))
        md += ["### meshcheck peak memory by stage (`--timings`)", "", report.md_table(heads, rows)]
        md += [""]
    if o.batch:
        n = o.batch_files
        heads, rows = report.batch_rows(o.batch, o.batch_single, n)
        title = f"batch of {n} small STLs (marginal = (batch - one file) / (files - 1))"
        log(f"\n== {title}\n" + report.text_table(heads, rows))
        md += [f"### {title[0].upper()}{title[1:]}", "", report.md_table(heads, rows), ""]
    everything = [*o.single, *o.batch, *o.batch_single.values()]
    wrong = report.disagreement_lines(everything)
    log("\n== disagreements with the construction")
    log("\n".join(wrong) if wrong else "none")
    fails = report.failure_lines(everything)
    if fails:
        log("\n== failures\n" + "\n".join(fails))
    raw = {
        "machine": o.facts,
        "versions": o.versions,
        "args": {k: str(v) for k, v in vars(args).items()},
        "single": [m.to_json() for m in o.single],
        "stage_profiles": o.profiles,
        "stage_memory": {case: peaks for case, (peaks, _) in o.memory.items()},
        "batch": [m.to_json() for m in o.batch],
        "batch_single_file": [m.to_json() for m in o.batch_single.values()],
    }
    judged = targets.target_lines(raw)
    if judged:
        log("\n== targets\n" + "\n".join(judged[6:]))
    if args.write_docs:
        write_docs(o, judged + md, wrong, fails)
    return raw


def write_docs(o: Outcome, md: list[str], wrong: list[str], fails: list[str]) -> None:
    """docs/benchmarks.md: method, machine, versions, the tables, and what went wrong."""
    path = REPO / "docs" / "benchmarks.md"
    path.parent.mkdir(parents=True, exist_ok=True)
    cmd = " ".join(["python -m bench", *(a for a in sys.argv[1:] if a != "--write-docs")])
    lines = [
        "# Benchmarks",
        "",
        "Generated by `python -m bench --write-docs` (see `bench/`); re-run rather than edit.",
        "",
        "- Each tool runs as a fresh process on the same file, best of N runs interleaved",
        "  round-robin. Wall time is the whole process: interpreter start, imports, load,",
        "  analysis, exit. Peak RSS is the child's `ru_maxrss` read through a small",
        "  intermediary (GNU time, or a `python -S` launcher), never the harness itself, whose",
        "  own peak Linux would otherwise fold in (see `bench/measure.py`).",
        "- Inputs are written by `bench/meshes.py` with numpy: grid tori with shuffled faces",
        "  (genus 1, so χ = 0, one component, closed) as binary STL and binary little-endian",
        "  PLY, and a folder of small (≤ 1k triangles) spheres and tori, some with holes and",
        "  some with two bodies. Every answer is checked against that construction.",
        "- Files sit in the page cache (warm): reading costs memory bandwidth, not disk.",
        "",
        f"Command: `{cmd}`",
        "",
        "## Machine",
        "",
        *(f"- {k}: {v}" for k, v in o.facts.items()),
        "",
        "## Software",
        "",
        *(f"- {k}: {v}" for k, v in o.versions.items()),
        "",
        "## Tools",
        "",
        *(f"- **{k}**: {v}" for k, v in o.tool_notes.items()),
        "",
        "## Results",
        "",
        *md,
        "## Disagreements with the construction",
        "",
        *([f"- {w}" for w in wrong] or ["None."]),
        "",
    ]
    if fails:
        lines += ["## Failures", "", "```", *fails, "```", ""]
    path.write_text("\n".join(lines))
    print(f"\nwrote {path}", flush=True)


if __name__ == "__main__":
    sys.exit(main())
