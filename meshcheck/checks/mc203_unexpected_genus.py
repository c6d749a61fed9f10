"""The genus differs from `--expect-genus`.

What it detects:
    With `--expect-genus N`, a total genus (sum over components of (2 − χᵢ − bᵢ)/2) other than
    N, or a genus that is undefined because a component is non-orientable or not a manifold.

Why it matters:
    A part designed with two through-holes has genus 2; a genus of 3 means an unintended
    tunnel (a gap between features), a genus of 1 a hole that closed. Genus is the cheapest
    exact test that the topology is the designed one.

Example:
    `meshcheck check --expect-genus 0 fixtures/torus.obj`.

How to fix:
    Inspect the model for the extra or missing handle; the per-component χ is in the message.

Options:
    `--expect-genus N`.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context
from meshcheck.model import Diagnostic

CODE = "MC203"
NAME = "unexpected-genus"
SEVERITY = "error"
SUMMARY = "The genus is not the one --expect-genus asks for."
OPTIONS = ("expect-genus",)


def run(ctx: Context) -> Iterator[Diagnostic]:
    expected = ctx.options.expect_genus
    if expected is None:
        return
    genus = ctx.stats["genus"]
    if genus is None:
        yield Diagnostic(
            1,
            f"expected genus {expected}; the genus is undefined (a component is "
            "non-orientable or not a manifold)",
        )
    elif genus != expected:
        yield Diagnostic(
            abs(genus - expected),
            f"expected genus {expected}, found {genus} (χ = {ctx.stats['euler_characteristic']})",
        )
