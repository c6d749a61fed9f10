"""The weld: exact equality (with -0.0 == 0.0, NaN never), hash collisions, tolerance chains."""

from __future__ import annotations

import numpy as np
import pytest

from meshcheck.core import weld as weld_module
from meshcheck.core.weld import exact_groups, weld

POINTS = np.array(
    [[0, 0, 0], [1, 0, 0], [0, 0, 0], [-0.0, 0, 0], [1, 0, 0], [np.nan, 0, 0], [np.nan, 0, 0],
     [2, 2, 2], [1, 1e-300, 0], [np.inf, 0, 0]],
    dtype=float,
)  # fmt: skip
EXPECTED = [0, 1, 0, 0, 1, 2, 3, 4, 5, 6]


def test_exact_groups_in_first_use_order() -> None:
    assert exact_groups(POINTS).tolist() == EXPECTED


def test_hash_collisions_are_resolved_by_coordinates(monkeypatch) -> None:
    monkeypatch.setattr(weld_module, "_fmix", lambda z: z & np.uint64(1))  # everything collides
    assert exact_groups(POINTS).tolist() == EXPECTED


def test_random_points_match_a_dictionary_weld() -> None:
    rng = np.random.default_rng(7)
    base = rng.integers(0, 40, size=(3000, 3)).astype(float) / 8
    groups = exact_groups(base)
    seen: dict = {}
    want = [seen.setdefault(tuple(p), len(seen)) for p in base.tolist()]
    assert groups.tolist() == want


def test_modes() -> None:
    result = weld(POINTS, "none")
    assert (result.n_welded, result.merged) == (10, 0)
    result = weld(POINTS, "exact")
    assert (result.n_welded, result.merged) == (7, 3)
    near = np.array([[0, 0, 0], [0, 0, 1e-7], [0, 0, 2e-7], [5, 5, 5]], dtype=float)
    chained = weld(near, "tolerance", 1.5e-7)
    assert chained.remap.tolist() == [0, 0, 0, 1]  # chains: 0-1 and 1-2 are within 1.5e-7
    with pytest.raises(ValueError):
        weld(near, "bogus")
