"""Start-up cost: catalogue commands load no numpy; `check` never loads the repair engines."""

from __future__ import annotations

import subprocess
import sys

import pytest

from tests.conftest import FIXTURES


def imported_modules(*args: str) -> set[str]:
    result = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "meshcheck", *args],
        capture_output=True,
        text=True,
    )
    names = set()
    for line in result.stderr.splitlines():
        if line.startswith("import time:") and "|" in line:
            names.add(line.rsplit("|", 1)[1].strip())
    return names


@pytest.mark.parametrize("args", [("--version",), ("rules",), ("explain", "MC101")])
def test_catalogue_commands_do_not_import_numpy(args) -> None:
    names = imported_modules(*args)
    assert "click" in names  # the probe sees imports at all
    assert "numpy" not in names and "scipy" not in names


def test_check_does_not_import_repair_engines_or_trimesh() -> None:
    names = imported_modules("check", str(FIXTURES / "torus.obj"), str(FIXTURES / "cube.off"))
    assert "numpy" in names
    assert not {"pymeshlab", "manifold3d", "trimesh"} & names


def test_a_closed_mesh_is_checked_without_scipy() -> None:
    """scipy is for the k-d tree of hairline cracks and tolerance welds only."""
    names = imported_modules("check", "--no-cache", str(FIXTURES / "torus.obj"))
    assert "numpy" in names and "scipy" not in names
    names = imported_modules("check", "--no-cache", str(FIXTURES / "open_box.obj"))
    assert "scipy.spatial" in names  # a boundary: the crack search runs
