"""Run the plan: every selected tool on every case, best of N, in one sitting.

Ratios are only meaningful when all tools are measured on the same machine in the same run, so
the harness times everything itself and interleaves repetitions (round-robin over tools within a
case) to spread slow drifts — thermal, page cache, a neighbour process — over all tools alike.
A tool that fails is not retried on that case; its reason and stderr tail are kept for the report.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bench.compare import disagreements
from bench.measure import Run, run_measured
from bench.meshes import Expected, MeshFile
from bench.tools import Answers, Tool, ToolFailed


@dataclass
class Measurement:
    """All runs of one tool (or tool variant) on one case."""

    case: str  # "torus 1M" or "batch 2000"
    fmt: str  # "stl", "ply"
    tool: str  # tool name, or a variant such as "meshcheck -j2"
    argv: list[str]
    runs: list[Run] = field(default_factory=list)
    answers: Answers | None = None
    error: str | None = None
    stderr_tail: str = ""
    wrong: list[tuple[str, Any, Any]] = field(default_factory=list)  # (field, got, expected)
    files: int = 1
    file_errors: int = 0

    @property
    def ok(self) -> bool:
        return self.error is None and bool(self.runs)

    @property
    def best(self) -> float | None:
        return min(r.wall for r in self.runs) if self.ok else None

    @property
    def median(self) -> float | None:
        return statistics.median(r.wall for r in self.runs) if self.ok else None

    @property
    def rss(self) -> float | None:
        known = [r.maxrss_mib for r in self.runs if not math.isnan(r.maxrss_mib)]
        return max(known) if self.ok and known else None

    def to_json(self) -> dict[str, Any]:
        return {
            "case": self.case,
            "format": self.fmt,
            "tool": self.tool,
            "argv": self.argv,
            "ok": self.ok,
            "best_s": self.best,
            "median_s": self.median,
            "peak_rss_mib": self.rss,
            "walls_s": [r.wall for r in self.runs],
            "answers": self.answers,
            "error": self.error,
            "stderr_tail": self.stderr_tail,
            "disagreements": [list(w) for w in self.wrong],
            "files": self.files,
            "file_errors": self.file_errors,
        }


@dataclass(frozen=True)
class Job:
    """One tool variant to time on one target path."""

    tool: Tool
    label: str
    argv: list[str]


def _record(m: Measurement, tool: Tool, run: Run, check: Callable[[Measurement, Answers], None]):
    m.runs.append(run)
    try:
        answers = tool.answers(run)
    except ToolFailed as exc:
        m.error = str(exc)
        m.stderr_tail = run.stderr_tail()
        return
    if m.answers is None:
        m.answers = answers
        check(m, answers)


def time_jobs(
    jobs: list[Job],
    *,
    case: str,
    fmt: str,
    repeat: int,
    cwd: Path,
    timeout: float,
    check: Callable[[Measurement, Answers], None],
    log: Callable[[str], None],
) -> list[Measurement]:
    """Best-of-`repeat` timing of each job, round-robin, skipping a job once it failed."""
    ms = [Measurement(case, fmt, j.label, j.argv) for j in jobs]
    for rep in range(repeat):
        for job, m in zip(jobs, ms, strict=True):
            if m.error is not None:
                continue
            run = run_measured(job.argv, cwd=cwd, timeout=timeout)
            _record(m, job.tool, run, check)
            status = "FAILED: " + m.error if m.error else f"{run.maxrss_mib:8.1f} MiB"
            head = f"    {case:<12} {fmt:<4} {job.label:<19} {rep + 1}/{repeat}"
            log(f"{head} {run.wall:8.3f} s {status}")
    return ms


def check_single(expected: Expected) -> Callable[[Measurement, Answers], None]:
    """A checker for a one-file case."""

    def check(m: Measurement, answers: Answers) -> None:
        m.wrong = disagreements(answers, expected)

    return check


def check_batch(expected: dict[str, Expected]) -> Callable[[Measurement, Answers], None]:
    """A checker for a folder: per-file disagreements, with the file name in the field."""

    def check(m: Measurement, answers: Answers) -> None:
        files = answers.get("files", {})
        m.files = len(files)
        missing = sorted(set(expected) - set(files))
        if missing:
            m.wrong.append(("files", f"{len(files)} reported", f"{len(expected)} ({missing[0]}…)"))
        for name, got in sorted(files.items()):
            if "error" in got:
                m.file_errors += 1
                continue
            if name in expected:
                m.wrong.extend(
                    (f"{name}:{f}", g, w) for f, g, w in disagreements(got, expected[name])
                )

    return check


def single_file_jobs(tools: list[Tool], mesh: MeshFile) -> list[Job]:
    return [Job(t, t.name, t.argv(mesh.path)) for t in tools if mesh.fmt in t.formats]


def batch_jobs(tools: list[Tool], folder: Path, meshcheck_jobs: tuple[str, ...]) -> list[Job]:
    """Folder jobs: meshcheck once per `-jN` variant, the in-process peers once each."""
    jobs: list[Job] = []
    for t in tools:
        if not t.batch:
            continue
        if t.name == "meshcheck":
            for j in meshcheck_jobs:
                argv = t.argv(folder)
                jobs.append(Job(t, f"meshcheck {j}", [*argv[:-1], j, argv[-1]]))
        else:
            jobs.append(Job(t, t.name, t.argv(folder)))
    return jobs
