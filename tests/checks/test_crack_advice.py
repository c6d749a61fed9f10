"""MC105's advice is the weld it recommends, run: its predicted effects are what
`check --weld-tolerance DIST` then reports, and a weld that makes anything worse is not advised."""

from __future__ import annotations

import re

import pytest

import meshcheck
from tests.conftest import FIXTURES

EFFECTS = re.compile(
    r"--weld-tolerance (?P<tol>\S+) \(as check and fix run it\) gives "
    r"boundary edges (\d+) → (?P<be>\d+), boundary loops (\d+) → (?P<bl>\d+), "
    r"non-manifold edges (\d+) → (?P<nm>\d+), pinch vertices (\d+) → (?P<pv>\d+), "
    r"degenerate faces (\d+) → (?P<df>\d+)"
)


def crack_finding(name: str):
    report = meshcheck.check_file(str(FIXTURES / name))
    return report, next(f for f in report.findings if f.code == "MC105")


@pytest.mark.parametrize("name", ["hairline_crack.stl", "hairline_crack_near_shell.stl"])
def test_the_predicted_effects_are_what_the_weld_gives(name: str) -> None:
    before, finding = crack_finding(name)
    found = EFFECTS.search(finding.message)
    assert found, finding.message
    assert int(found.group(2)) == before.stats["boundary_edges"]
    after = meshcheck.check_file(
        str(FIXTURES / name), weld="tolerance", weld_tolerance=float(found["tol"])
    ).stats
    assert (
        int(found["be"]),
        int(found["bl"]),
        int(found["nm"]),
        int(found["pv"]),
        int(found["df"]),
    ) == (
        after["boundary_edges"],
        after["boundary_loops"],
        after["non_manifold_edges"],
        after["non_manifold_vertices"],
        after["degenerate_faces"],
    )


def test_a_weld_that_closes_the_crack_cleanly_is_recommended() -> None:
    _, finding = crack_finding("hairline_crack.stl")
    assert finding.message.endswith("use --weld-tolerance 1e-09")


def test_a_weld_that_pinches_another_shell_is_not_recommended() -> None:
    _, finding = crack_finding("hairline_crack_near_shell.stl")
    assert "pinch vertices 0 → 1" in finding.message
    assert "not recommended: it makes the mesh worse (pinch vertices 0 → 1)" in finding.message
    assert "use --weld-tolerance" not in finding.message
