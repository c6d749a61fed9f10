"""Every check code written anywhere in the package names a check of the catalogue.

Codes are strings ("MC101") in ~130 places; a typo would report a code no catalogue, SARIF
rule or `meshcheck explain` knows. This test reads the package's source for code literals.
"""

from __future__ import annotations

import re

from meshcheck.checks import BY_CODE
from tests.conftest import ROOT

LITERAL = re.compile(r"""["'](MC\d{3})["']""")


def test_every_code_literal_is_in_the_catalogue() -> None:
    found: dict[str, list[str]] = {}
    for path in sorted((ROOT / "meshcheck").rglob("*.py")):
        for code in LITERAL.findall(path.read_text(encoding="utf-8")):
            found.setdefault(code, []).append(path.relative_to(ROOT).as_posix())
    assert len(found) >= 40  # the scan really reads the package
    unknown = {code: where for code, where in found.items() if code not in BY_CODE}
    assert unknown == {}
