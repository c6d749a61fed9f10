"""`python -m bench.html_report`: what the HTML report costs (issue 16).

Two cases, each run as its own process, best of N:

- one big mesh (the 1M-triangle shuffled torus of `python -m bench`, binary STL): the check
  alone (`--format json`) against the check writing its page (`--format html -o`), the page's
  size, and how long headless Chromium takes to open it until the viewer says it is ready;
- a folder of 1,000 small files (the fixtures, cycled): the same, for the one-page file list.

Chromium runs with software WebGL, and its wall time (start to exit, `--dump-dom` after the
page's `data-meshcheck-viewer` turned "ready") is what is reported; the page's own clock is
Chromium's virtual time and says nothing.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench import meshes
from scripts.chromium import find_chromium, flags

BENCH = Path(__file__).resolve().parent
REPO = BENCH.parent
FLAGS = flags(1200, 800)


def wall(command: list[str], repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run(command, check=False, cwd=REPO, capture_output=True)
        best = min(best, time.perf_counter() - start)
    return best


def browser_open(page: Path, repeat: int) -> tuple[float, str]:
    """(best wall seconds of Chromium opening the page, the viewer status it reached)."""
    browser = find_chromium()
    if browser is None:
        return float("nan"), "no chromium"
    best, status = float("inf"), "?"
    for k in range(repeat):
        with tempfile.TemporaryDirectory() as profile:
            start = time.perf_counter()
            done = subprocess.run(
                [browser, *FLAGS, f"--user-data-dir={profile}", "--dump-dom", page.as_uri()],
                capture_output=True,
                text=True,
                timeout=300,
            )
            best = min(best, time.perf_counter() - start)
        found = 'data-meshcheck-viewer="ready"' in done.stdout
        status = "ready" if found else ("error" if 'viewer="error"' in done.stdout else "?")
        if k == 0 and not found:
            break
    return best, status


def case(label: str, paths: list[str], repeat: int, work: Path) -> str:
    check = [sys.executable, "-m", "meshcheck", "check", "--no-cache", "--exit-zero", "-q"]
    alone = wall([*check, "--format", "json", "-o", str(work / "r.json"), *paths], repeat)
    page = work / f"{label.replace(' ', '_')}.html"
    html = wall([*check, "--format", "html", "-o", str(page), *paths], repeat)
    opened, status = browser_open(page, repeat)
    size = page.stat().st_size / 1e6
    return (
        f"| {label} | {alone:.2f} | {html:.2f} | {html / alone:.2f}× | {size:.1f} | "
        f"{opened:.2f} ({status}) |"
    )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m bench.html_report", description=__doc__)
    p.add_argument("-n", "--repeat", type=int, default=3)
    p.add_argument("--files", type=int, default=1000)
    args = p.parse_args(argv)
    cache = BENCH / ".cache"
    (big,) = [m for m in meshes.torus_case(cache, 1_000_000, ("stl",)) if m.fmt == "stl"]
    fixtures = sorted(
        p for p in (REPO / "fixtures").iterdir() if p.suffix in (".stl", ".obj", ".ply", ".off")
    )
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        folder = work / "folder"
        folder.mkdir()
        for k in range(args.files):
            source = fixtures[k % len(fixtures)]
            shutil.copyfile(source, folder / f"{k:04d}_{source.name}")
        lines = [
            "| case | check (s) | check + page (s) | ratio | page (MB) | Chromium open (s) |",
            "|---|---:|---:|---:|---:|---:|",
            case("torus 1M", [str(big.path)], args.repeat, work),
            case(f"{args.files} small files", [str(folder)], args.repeat, work),
        ]
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
