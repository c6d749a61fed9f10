"""The edge-key sort: packed single pass, two-digit radix, and the argsort fallback agree."""

from __future__ import annotations

import numpy as np
import pytest

from meshcheck.core.topology import _sort_keys


@pytest.mark.parametrize("top", [1, 10, 2**40, 2**50, 2**62])
def test_sort_keys_matches_argsort(top) -> None:
    rng = np.random.default_rng(top % 97)
    keys = rng.integers(0, top, 50_000, dtype=np.int64, endpoint=True)
    keys[::7] = keys[0]  # many equal keys
    got, order = _sort_keys(keys)
    assert np.array_equal(got, np.sort(keys))
    assert np.array_equal(keys[order], got)
    assert np.array_equal(np.sort(order), np.arange(keys.size))
    equal_runs = got[1:] == got[:-1]
    assert (order[1:][equal_runs] > order[:-1][equal_runs]).all()  # stable
