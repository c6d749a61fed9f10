"""Shared helpers: paths to the fixtures and a tiny OBJ writer for generated meshes; and the
`requires_*` markers, so that a base install (`pip install .` plus pytest) skips what needs an
extra, with the install command as the reason, instead of failing or waiting on an engine."""

from __future__ import annotations

import functools
import importlib.util
import json
import os
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = ROOT / "fixtures"
CORPUS = ROOT.parent / "shared" / "corpus"

#: marker -> (the modules a test needs, all of them, and the skip reason: what to install).
#: The extras are pyproject.toml's; trimesh, lib3mf and PyYAML come with the `test` extra only.
EXTRAS: dict[str, tuple[tuple[str, ...], str]] = {
    "requires_repair": (
        ("pymeshlab", "manifold3d"),
        "needs the repair extra (pymeshlab, manifold3d): pip install 'meshcheck-cli[repair]'",
    ),
    "requires_libigl": (
        ("igl",),
        "needs the repair extra (libigl): pip install 'meshcheck-cli[repair]'",
    ),
    "requires_meshopt": (
        ("meshopt",),
        "needs the meshopt extra (meshopt): pip install 'meshcheck-cli[meshopt]'",
    ),
    "requires_draco": (
        ("DracoPy",),
        "needs the draco extra (DracoPy): pip install 'meshcheck-cli[draco]'",
    ),
    "requires_dask": (
        ("distributed",),
        "needs the dask extra (distributed): pip install 'meshcheck-cli[dask]'",
    ),
    "requires_trimesh": (("trimesh",), "needs trimesh: pip install 'meshcheck-cli[test]'"),
    "requires_lib3mf": (("lib3mf",), "needs lib3mf: pip install 'meshcheck-cli[test]'"),
    "requires_yaml": (
        ("yaml",),
        "needs PyYAML (with pre-commit): pip install 'meshcheck-cli[test]'",
    ),
}
CHROMIUM_MARKER = "requires_chromium"


@functools.cache
def missing_modules(names: tuple[str, ...]) -> tuple[str, ...]:
    """The modules of `names` that cannot be found. Found is enough: a found module that then
    fails to import is a broken install, and its tests should fail and say so. A module set to
    None in sys.modules (how tests/test_extras_markers.py hides one) counts as missing."""

    def found(name: str) -> bool:
        try:
            return importlib.util.find_spec(name) is not None
        except (ImportError, ValueError):
            return False

    return tuple(name for name in names if not found(name))


@functools.cache
def _chromium_missing() -> str | None:
    from scripts.chromium import BROWSERS, find_chromium

    if find_chromium():
        return None
    return "needs a Chromium binary (looked for /usr/bin/chromium and " + ", ".join(BROWSERS) + ")"


@functools.cache
def draco_fixtures() -> frozenset[str]:
    """The fixtures whose meshes are Draco-compressed: a test parametrized by one of them (or by
    its golden report, NAME.json) needs the draco extra."""
    return frozenset(
        path.name
        for path in FIXTURES.rglob("*")
        if path.suffix in {".glb", ".gltf"}
        and path.is_file()
        and b"KHR_draco_mesh_compression" in path.read_bytes()
    )


def pytest_configure(config: pytest.Config) -> None:
    for marker, (_, reason) in EXTRAS.items():
        config.addinivalue_line("markers", f"{marker}: skipped where it is missing; {reason}")
    config.addinivalue_line(
        "markers", f"{CHROMIUM_MARKER}: drives headless Chromium; skipped where none is installed"
    )


def _parametrized_by_a_draco_fixture(item: pytest.Item) -> bool:
    callspec = getattr(item, "callspec", None)
    if callspec is None:
        return False
    names = draco_fixtures()
    for value in callspec.params.values():
        if isinstance(value, str | os.PathLike):
            name = os.path.basename(os.fspath(value))
            if name in names or name.removesuffix(".json") in names:
                return True
    return False


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Skip, with the install command, each test marked with an extra that is not installed."""
    for item in items:
        if _parametrized_by_a_draco_fixture(item):
            item.add_marker(pytest.mark.requires_draco)
        for marker, (modules, reason) in EXTRAS.items():
            if item.get_closest_marker(marker) is not None and missing_modules(modules):
                item.add_marker(pytest.mark.skip(reason=reason))
        if item.get_closest_marker(CHROMIUM_MARKER) is not None:
            chromium = _chromium_missing()
            if chromium:
                item.add_marker(pytest.mark.skip(reason=chromium))


def write_obj(path: Path, vertices: np.ndarray, faces: np.ndarray) -> Path:
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in np.asarray(vertices, dtype=float).tolist()]
    lines += ["f " + " ".join(str(i + 1) for i in f) for f in np.asarray(faces).tolist()]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(autouse=True)
def _private_cache(tmp_path_factory, monkeypatch):
    """Each test gets its own result cache, never the user's."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("cache")))


@pytest.fixture(scope="session")
def expected() -> dict:
    return json.loads((FIXTURES / "expected.json").read_text())


@pytest.fixture
def tmp_cwd(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def corpus_available() -> bool:
    return (
        CORPUS.is_dir()
        and (CORPUS / "CONSENSUS.tsv").is_file()
        and not os.environ.get("MESHCHECK_NO_CORPUS")
    )


def split_runner():
    """A click CliRunner whose result keeps stderr apart from stdout, on click 8.1 (where that
    takes `mix_stderr=False`) as on 8.2 and later (where it is the default)."""
    from click.testing import CliRunner

    try:
        return CliRunner(mix_stderr=False)  # type: ignore[call-arg]
    except TypeError:
        return CliRunner()
