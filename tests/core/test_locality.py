"""Renumbering for cache locality changes no answer: same stats, codes, counts and samples."""

from __future__ import annotations

import math

import numpy as np
import pytest

import meshcheck.runner
from meshcheck import check_file
from meshcheck.core.locality import spatial_order
from meshcheck.io.registry import EXTENSIONS
from tests.conftest import FIXTURES

NAMES = sorted(p.name for p in FIXTURES.iterdir() if p.suffix in set(EXTENSIONS))


def _summary(report) -> tuple:
    findings = tuple((f.code, f.count, f.sample) for f in report.findings)
    return report.status, findings


def _close(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(map(_close, a, b))
    return a == b


@pytest.mark.parametrize("name", NAMES)
def test_reordered_analysis_gives_the_same_report(name, monkeypatch) -> None:
    plain = check_file(str(FIXTURES / name), weld="exact")
    monkeypatch.setattr(meshcheck.runner, "locality_min_faces", lambda: 0)
    reordered = check_file(str(FIXTURES / name), weld="exact")
    assert _summary(plain) == _summary(reordered)
    assert _close(plain.stats, reordered.stats)


def test_spatial_order_is_a_permutation_that_groups_neighbours() -> None:
    rng = np.random.default_rng(3)
    grid = np.stack(np.meshgrid(*[np.arange(20.0)] * 3, indexing="ij"), -1).reshape(-1, 3)
    shuffled = rng.permutation(len(grid))
    points = grid[shuffled]
    faces = rng.integers(0, len(points), size=(500, 3))
    rank, order, renumbered = spatial_order(points, faces)
    assert np.array_equal(renumbered, rank[faces][order])
    assert np.array_equal(np.sort(rank), np.arange(len(points)))
    assert np.array_equal(np.sort(order), np.arange(len(faces)))
    ordered = points[np.argsort(rank)]
    steps = np.abs(np.diff(ordered, axis=0)).sum(axis=1)
    assert np.median(steps) <= 2  # curve neighbours are grid neighbours, not random points
