"""Golden reports: every fixture's JSON report equals its reviewed golden file and the schema."""

from __future__ import annotations

import json
import math
from pathlib import Path

import jsonschema
import pytest

from meshcheck.io.registry import EXTENSIONS
from meshcheck.report.json_report import schema_path
from scripts.make_golden import golden_for
from tests.conftest import FIXTURES, ROOT

GOLDEN = sorted((FIXTURES / "golden").glob("*.json"))
SCHEMA = json.loads(Path(schema_path()).read_text())


def _close(a, b) -> bool:
    if isinstance(a, float) or isinstance(b, float):
        return (
            isinstance(a, (int, float))
            and isinstance(b, (int, float))
            and math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)
        )
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_close(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(map(_close, a, b))
    return a == b


def test_there_is_a_golden_report_per_fixture() -> None:
    suffixes = set(EXTENSIONS)
    meshes = {p.name for p in FIXTURES.iterdir() if p.suffix.lower() in suffixes}
    assert {g.name[: -len(".json")] for g in GOLDEN} == meshes


@pytest.mark.parametrize("golden", GOLDEN, ids=lambda p: p.name)
def test_report_matches_golden(golden, monkeypatch) -> None:
    monkeypatch.chdir(ROOT)
    want = json.loads(golden.read_text())
    got = json.loads(json.dumps(golden_for(FIXTURES / golden.name[: -len(".json")], ROOT)))
    jsonschema.Draft202012Validator(SCHEMA).validate(got)
    assert _close(got, want), f"run scripts/make_golden.py and review the diff for {golden.name}"


def test_schema_rejects_a_record_without_stats_name() -> None:
    bad = json.loads(GOLDEN[0].read_text())
    del bad["files"][0]["stats"]["genus"]
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.Draft202012Validator(SCHEMA).validate(bad)
