"""Every fixture's stats equal the values that follow from its construction (expected.json).

expected.json is written by scripts/make_fixtures.py from the construction parameters (a torus
of m×n quads has V = mn, E = 3mn, F = 2mn), not by running any topology code.
"""

from __future__ import annotations

import json

import pytest

import meshcheck
from tests.conftest import FIXTURES

EXPECTED = json.loads((FIXTURES / "expected.json").read_text())


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_stats_match_construction(name: str) -> None:
    want = EXPECTED[name]
    report = meshcheck.check_file(str(FIXTURES / name))
    assert report.status == "ok", report.error
    stats = report.stats
    for key, value in want.items():
        if key == "what":
            continue
        if key == "volume_sign":
            volume = stats["volume"]
            got = None if volume is None else (1 if volume > 0 else -1)
            assert got == value, (key, volume)
            continue
        assert stats[key] == value, (name, key, stats[key], value)


def test_every_fixture_file_has_expectations() -> None:
    from meshcheck.io.registry import EXTENSIONS

    suffixes = set(EXTENSIONS)
    meshes = {p.name for p in FIXTURES.iterdir() if p.suffix.lower() in suffixes}
    assert meshes == set(EXPECTED)


def test_same_cube_in_every_format_gives_identical_stats() -> None:
    names = [
        "cube_ascii.stl",
        "cube_binary_solid_header.stl",
        "cube_ascii.ply",
        "cube_binary_le.ply",
        "cube_binary_be.ply",
        "cube.off",
        "crlf_quads.obj",
        "textured_uv_seams.obj",
    ]
    keys = ("vertices", "faces", "euler_characteristic", "genus", "closed", "volume")
    stats = {n: meshcheck.check_file(str(FIXTURES / n)).stats for n in names}
    seen = {n: tuple(s[k] for k in keys) for n, s in stats.items()}
    assert set(seen.values()) == {(8, 12, 2, 0, True, 1.0)}, seen
    # an edge is a side as written: 12 for the cube of 6 quads, 18 for the triangulated one
    edges = {n: (s["polygons"], s["edges"]) for n, s in stats.items()}
    assert edges == {n: (12, 18) if n.endswith(".stl") else (6, 12) for n in names}, edges
