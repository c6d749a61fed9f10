"""meshcheck: validate triangle meshes with stable check codes.

The package root stays import-light (no numpy) so `meshcheck --version`, `rules` and `explain`
start fast; `check_file` imports the analysis machinery on first use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from meshcheck._version import __version__

if TYPE_CHECKING:
    from meshcheck.runner import FileReport

__all__ = ["__version__", "check_file"]


def check_file(path: str, **options: Any) -> FileReport:
    """Analyse one mesh file and return its FileReport (never raises for bad input).

    Options are those of `meshcheck.options.CheckOptions` (e.g. `weld="none"`,
    `weld_tolerance=1e-6`, `expect_genus=0`, `allow_open=True`, `select=("MC1",)`).
    """
    from meshcheck.options import CheckOptions
    from meshcheck.runner import check_path

    return check_path(path, CheckOptions.from_kwargs(**options))
