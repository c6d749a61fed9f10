"""The benchmark harness runs end to end on its 10k case (timings are not asserted)."""

from __future__ import annotations

import json
import subprocess
import sys

from tests.conftest import ROOT


def test_bench_quick_runs_and_every_answer_is_right(tmp_path) -> None:
    out = tmp_path / "bench.json"
    result = subprocess.run(
        [sys.executable, "-m", "bench", "--quick", "--no-peers", "--strict",
         "--cache", str(tmp_path / "cache"), "--json", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )  # fmt: skip
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    assert "meshcheck" in result.stdout
    assert out.is_file() and json.loads(out.read_text())
