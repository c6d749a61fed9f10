"""The package's parts import only downwards (issue 26, item 5).

Every import of `meshcheck.*` in the package, at module level or inside a function, is an
edge from the importing part (`core`, `io`, `runner`, …) to the imported one. Each part has
a layer; an edge may only go to a lower layer. The edges that run up today are listed in
`KNOWN_UPWARD` with the reason they exist: the test fails on any other (a new upward import)
and on a listed one that is gone (so the list only shrinks).
"""

from __future__ import annotations

import ast

from tests.conftest import ROOT

#: lower layers first; a part may import its own layer's parts and any lower one
LAYERS: tuple[frozenset[str], ...] = (
    frozenset({"model", "_version"}),
    frozenset({"core"}),
    frozenset({"io", "options", "printers"}),
    frozenset({"checks"}),
    frozenset({"runner"}),
    frozenset({"report"}),
    frozenset({"batch"}),
    frozenset({"repair"}),
    frozenset({"cli"}),
    frozenset({"(package)", "__main__"}),
)

#: upward edges that exist today, each with the reason (issue 26 paid the last three: the
#: runner no longer imports the batch or the report layer, nor the cache the package)
KNOWN_UPWARD: dict[tuple[str, str], str] = {}


def _part(module: str) -> str:
    pieces = module.split(".")
    return pieces[1] if len(pieces) > 1 else "(package)"


def _edges() -> set[tuple[str, str]]:
    found = set()
    for path in sorted((ROOT / "meshcheck").rglob("*.py")):
        module = ".".join(path.relative_to(ROOT).with_suffix("").parts)
        module = module.removesuffix(".__init__")
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = []
            if isinstance(node, ast.ImportFrom) and node.module == "meshcheck" and not node.level:
                names = [f"meshcheck.{alias.name}" for alias in node.names]  # its submodules
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module]
            elif isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            for name in names:
                if name == "meshcheck" or name.startswith("meshcheck."):
                    found.add((_part(module), _part(name)))
    return {(a, b) for a, b in found if a != b}


def _layer(part: str) -> int:
    return next(i for i, parts in enumerate(LAYERS) if part in parts)


def test_every_part_has_a_layer() -> None:
    parts = {p for edge in _edges() for p in edge}
    assert {p for p in parts if not any(p in layer for layer in LAYERS)} == set()


def test_imports_run_only_downwards_but_for_the_known_debts() -> None:
    upward = {(a, b) for a, b in _edges() if _layer(b) > _layer(a)}
    assert upward - set(KNOWN_UPWARD) == set(), "a new import runs up a layer"
    assert set(KNOWN_UPWARD) - upward == set(), "a debt is paid: remove it from KNOWN_UPWARD"
