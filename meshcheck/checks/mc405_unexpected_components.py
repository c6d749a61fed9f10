"""The number of components differs from `--expect-components`.

What it detects:
    With `--expect-components N`, an edge-connected component count other than N.

Why it matters:
    A single part must be one shell; an extra shell is a stray piece, a missing one a part
    that did not export.

Example:
    `meshcheck check --expect-components 1 fixtures/two_shells.stl`.

How to fix:
    `meshcheck fix --remove-small-components FACES` or `--keep-largest` for stray pieces.

Options:
    `--expect-components N`.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context
from meshcheck.model import Diagnostic

CODE = "MC405"
NAME = "unexpected-components"
SEVERITY = "error"
SUMMARY = "The component count is not the one --expect-components asks for."
OPTIONS = ("expect-components",)
FIXABLE = "remove-small-components"


def run(ctx: Context) -> Iterator[Diagnostic]:
    expected = ctx.options.expect_components
    found = ctx.topo.n_components
    if expected is not None and found != expected:
        yield Diagnostic(abs(found - expected), f"expected {expected} components, found {found}")
