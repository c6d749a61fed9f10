"""The catalogue: codes, names, docs sections, and each doc's example fixture triggers its code."""

from __future__ import annotations

import re

import pytest

import meshcheck
from meshcheck.checks import ALL
from meshcheck.checks.base import CODE_PATTERN, NAME_PATTERN, REQUIRED_SECTIONS
from tests.conftest import FIXTURES


def test_codes_and_names_are_unique_and_well_formed() -> None:
    codes = [c.code for c in ALL]
    names = [c.name for c in ALL]
    assert len(set(codes)) == len(codes) and len(set(names)) == len(names)
    assert codes == sorted(codes)
    for check in ALL:
        assert CODE_PATTERN.match(check.code) and NAME_PATTERN.match(check.name), check


@pytest.mark.parametrize("check", ALL, ids=lambda c: c.code)
def test_every_check_documents_every_section(check) -> None:
    sections = check.sections()
    missing = [s for s in REQUIRED_SECTIONS if not sections.get(s)]
    assert not missing, f"{check.code} lacks {missing}"
    assert check.summary and check.doc.splitlines()[0].strip()


EXAMPLES = [
    (c, name)
    for c in ALL
    if c.run is not None
    for name in re.findall(r"`fixtures/([\w.]+)`", c.sections()["Example"])
    if (FIXTURES / name).exists()
]


def example_options(check) -> dict:
    """The options an Example names (print readiness is off unless `--printer P` is given)."""
    found = re.search(r"`--printer ([\w.-]+)`", check.sections()["Example"])
    return {"printer": found.group(1)} if found else {}


@pytest.mark.parametrize("check,name", EXAMPLES, ids=[f"{c.code}-{n}" for c, n in EXAMPLES])
def test_example_fixture_triggers_its_check(check, name) -> None:
    report = meshcheck.check_file(str(FIXTURES / name), **example_options(check))
    assert check.code in {f.code for f in report.findings}
    if example_options(check):  # and only with the printer it names
        plain = meshcheck.check_file(str(FIXTURES / name))
        assert check.code not in {f.code for f in plain.findings}


def test_most_analysis_checks_have_a_shipped_example() -> None:
    covered = {c.code for c, _ in EXAMPLES}
    needs_an_option = {"MC203", "MC405"}  # --expect-genus / --expect-components: test_cli.py
    analysis = {c.code for c in ALL if c.run is not None and c.code >= "MC100"}
    assert analysis - needs_an_option <= covered, sorted(analysis - needs_an_option - covered)
