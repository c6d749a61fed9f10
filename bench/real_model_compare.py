"""admesh vs meshcheck on the real model of bench/real_models.py (issue 17): wall time (best
of N), peak RSS (/usr/bin/time -v) and meshcheck's own stage timings.

    python -m bench.real_model_compare [-n 3] [--python PY] [--cwd DIR] [--kernels auto]

`--python` / `--cwd` time another install or checkout (e.g. a `git archive` of an older
commit run with `--cwd` there: its `python -m meshcheck` is the one imported).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys

from bench.real_models import rocker_arm


def run(cmd: list[str], cwd: str | None, env: dict[str, str]) -> tuple[float, int, str]:
    """(wall seconds, peak RSS KiB, stdout) of one run under /usr/bin/time -v."""
    done = subprocess.run(
        ["/usr/bin/time", "-v", *cmd],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        errors="replace",
    )
    wall = re.search(r"Elapsed \(wall clock\) time.*: (?:(\d+):)?(\d+):([\d.]+)", done.stderr)
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", done.stderr)
    if wall is None or rss is None:
        raise RuntimeError(f"{cmd[0]} failed: {done.stderr[-500:]}")
    h, m, s = wall.groups()
    seconds = int(h or 0) * 3600 + int(m) * 60 + float(s)
    return seconds, int(rss.group(1)), done.stdout


def best(cmd: list[str], n: int, cwd: str | None, env: dict[str, str]) -> tuple[float, int, str]:
    runs = [run(cmd, cwd, env) for _ in range(n)]
    return min(runs, key=lambda r: r[0])


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(prog="python -m bench.real_model_compare", description=__doc__)
    p.add_argument("-n", "--repeat", type=int, default=3)
    p.add_argument("--python", default=sys.executable)
    p.add_argument("--cwd", default=None)
    p.add_argument("--kernels", default=None, help="MESHCHECK_KERNELS for meshcheck's runs")
    args = p.parse_args(argv)
    path = str(rocker_arm())
    env = dict(os.environ)
    if args.kernels:
        env["MESHCHECK_KERNELS"] = args.kernels
    rows = []
    if shutil.which("admesh"):
        rows.append(("admesh --exact", best(["admesh", "--exact", path], args.repeat, None, env)))
    check = [args.python, "-m", "meshcheck", "check", "--no-cache", "--format", "json"]
    rows.append(("meshcheck check", best([*check, path], args.repeat, args.cwd, env)))
    off = [*check, "--no-self-intersections", path]
    rows.append(("  --no-self-intersections", best(off, args.repeat, args.cwd, env)))
    print(f"{path}")
    print(f"{'tool':<28}{'wall s':>8}{'peak RSS MB':>13}")
    for name, (wall, rss, _) in rows:
        print(f"{name:<28}{wall:>8.2f}{rss / 1024:>13.0f}")
    timed = best([*check, "--timings", path], args.repeat, args.cwd, env)[2]
    print("stages:", json.loads(timed)["files"][0]["timings"])


if __name__ == "__main__":
    main()
