"""`--timings`' peak memory: the kernel's high-water mark, reset per file (Linux)."""

from __future__ import annotations

import itertools
import json
import os
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from meshcheck import runner
from meshcheck.core import resident
from meshcheck.options import CheckOptions
from meshcheck.report.json_report import schema_path
from tests.conftest import FIXTURES

pytestmark = pytest.mark.skipif(
    not os.access("/proc/self/clear_refs", os.W_OK), reason="needs Linux's /proc/self/clear_refs"
)


def test_the_peak_rises_by_what_is_touched_and_falls_back_when_reset() -> None:
    assert resident.reset_peak()
    before = resident.peak_bytes()
    assert before is not None
    block = np.ones(256 << 20, dtype=np.uint8)  # 256 MiB, every page touched
    touched = resident.peak_bytes()
    assert touched is not None and touched - before >= 250 << 20
    del block
    assert resident.reset_peak()
    after = resident.peak_bytes()
    assert after is not None and after < touched - (200 << 20)


def test_a_timed_report_gives_each_stage_its_peak(monkeypatch) -> None:
    """One peak per timed stage, never falling (a high-water mark), and a stage that holds
    256 MiB more raises it by that much; the record fits the schema."""
    real = runner._checked

    def heavy(ctx, clock):
        ctx.cache["ballast"] = np.ones(256 << 20, dtype=np.uint8)  # held through the checks
        return real(ctx, clock)

    monkeypatch.setattr(runner, "_checked", heavy)
    report = runner.check_path(str(FIXTURES / "torus.obj"), CheckOptions(timings=True))
    assert report.memory is not None and list(report.memory) == list(report.timings or {})
    peaks = list(report.memory.values())
    assert all(a <= b for a, b in itertools.pairwise(peaks))
    assert report.memory["checks"] - report.memory["self_intersections"] >= 250 << 20
    record = {"files": [report.to_dict()]}
    schema = json.loads(Path(schema_path()).read_text())
    file_schema = schema["properties"]["files"]["items"]
    jsonschema.validate(record["files"][0], {**file_schema, "$defs": schema.get("$defs", {})})


def test_an_untimed_report_measures_nothing() -> None:
    report = runner.check_path(str(FIXTURES / "torus.obj"), CheckOptions())
    assert report.memory is None and "memory" not in report.to_dict()
