"""The result cache never serves a report made by other code: the code fingerprint in every
cache key covers each file of the installed package (issue 23), by relative path and bytes.

Each test works on a copy of the package, imported in a child process through PYTHONPATH, so
the checkout the suite runs from is never edited.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

import meshcheck
from tests.conftest import FIXTURES

PACKAGE = Path(meshcheck.__file__).resolve().parent
CHECK_MODULE = "checks/mc101_boundary_edge.py"
OLD_TAIL = "'boundary edge')} in all\""
NEW_TAIL = "'boundary edge')} in total\""
FINGERPRINT = "import meshcheck.batch.cache as c; print(c.__file__); print(c._code_fingerprint())"


def copy_package(parent: Path) -> Path:
    """A copy of the package as `parent/meshcheck`, without bytecode; `parent` is its root."""
    target = parent / "meshcheck"
    shutil.copytree(PACKAGE, target, ignore=shutil.ignore_patterns("__pycache__", "*.py[co]"))
    return target


def child(root: Path, *args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """Python with the package copy under `root` first on its path (and no checkout in cwd)."""
    env = dict(os.environ, PYTHONPATH=str(root), PYTHONDONTWRITEBYTECODE="1")
    return subprocess.run(
        [sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=120
    )


def fingerprint(root: Path, cwd: Path) -> str:
    result = child(root, "-c", FINGERPRINT, cwd=cwd)
    assert result.returncode == 0, result.stderr
    module, value = result.stdout.split()
    assert Path(module) == root / "meshcheck" / "batch" / "cache.py"  # the copy, not the checkout
    assert len(value) == 64 and int(value, 16) >= 0
    return value


def keep_stat(path: Path, edit: Callable[[bytes], bytes]) -> None:
    """Edit `path` without changing its size or its mtime."""
    before = path.stat()
    data = edit(path.read_bytes())
    assert len(data) == before.st_size
    path.write_bytes(data)
    os.utime(path, ns=(before.st_atime_ns, before.st_mtime_ns))


def edit_check_message(package: Path) -> None:
    path = package / CHECK_MODULE
    text = path.read_text(encoding="utf-8")
    assert text.count(OLD_TAIL) == 1
    path.write_text(text.replace(OLD_TAIL, NEW_TAIL), encoding="utf-8")


def swap_case_same_stat(package: Path) -> None:
    """A batch module edited to the same size, its mtime restored (as a checkout can leave it)."""

    def swap(data: bytes) -> bytes:
        start = data.index(b'"""') + 3  # the module docstring's first letter
        return data[:start] + data[start : start + 1].swapcase() + data[start + 1 :]

    keep_stat(package / "batch" / "baseline.py", swap)


def edit_schema(package: Path) -> None:
    path = package / "report" / "report-v1.schema.json"
    text = path.read_text(encoding="utf-8")
    assert text.count('"meshcheck/report/v1"') >= 1
    path.write_text(text.replace('"meshcheck/report/v1"', '"meshcheck/report/v9"'), "utf-8")


def rebuild_kernels(package: Path) -> None:
    built = sorted(p for p in (package / "core").glob("_ckernels*") if p.suffix in (".so", ".pyd"))
    if not built:
        pytest.skip("the C kernels are not built in this install")
    built[0].write_bytes(built[0].read_bytes() + b"\0")


def add_module(package: Path) -> None:
    (package / "core" / "extra.py").write_text('"""A new module."""\n', encoding="utf-8")


def remove_asset(package: Path) -> None:
    (package / "report" / "assets" / "report.css").unlink()


def move_module(package: Path) -> None:
    """Same name, same bytes, another folder: the relative path is part of what is hashed."""
    (package / "core" / "stats.py").rename(package / "checks" / "stats.py")


@pytest.mark.parametrize(
    "edit",
    [
        edit_check_message,
        swap_case_same_stat,
        edit_schema,
        rebuild_kernels,
        add_module,
        remove_asset,
        move_module,
    ],
)
def test_any_change_to_the_package_changes_the_fingerprint(
    tmp_path: Path, edit: Callable[[Path], None]
) -> None:
    root = tmp_path / "site"
    package = copy_package(root)
    before = fingerprint(root, tmp_path)
    edit(package)
    assert fingerprint(root, tmp_path) != before


def test_the_fingerprint_is_paths_and_bytes_not_mtimes_or_bytecode(tmp_path: Path) -> None:
    """Two copies of the same bytes agree - at other paths, with other mtimes, with bytecode
    caches written into one of them - so a fresh checkout in CI reuses a restored cache."""
    first, second = tmp_path / "a", tmp_path / "b"
    copy_package(first)
    package = copy_package(second)
    for path in package.rglob("*"):
        if path.is_file():
            os.utime(path, ns=(10**18, 10**18))  # 2001, whatever the first copy says
    pycache = package / "checks" / "__pycache__"
    pycache.mkdir()
    (pycache / "mc101_boundary_edge.cpython-311.pyc").write_bytes(b"bytecode")
    (pycache / "index.nbi").write_bytes(b"a cache")
    (package / "core" / "stray.pyc").write_bytes(b"bytecode")
    assert fingerprint(first, tmp_path) == fingerprint(second, tmp_path)


def check_json(root: Path, mesh: Path, cache_dir: Path, cwd: Path) -> str:
    """`meshcheck check` from the copy under `root`; the MC101 message it reports."""
    result = child(
        root,
        "-m",
        "meshcheck",
        "check",
        str(mesh),
        "--cache-dir",
        str(cache_dir),
        "--format",
        "json",
        cwd=cwd,
    )
    assert result.returncode == 1, result.stderr  # the open box fails on MC101
    (record,) = json.loads(result.stdout)["files"]
    (message,) = [f["message"] for f in record["findings"] if f["code"] == "MC101"]
    return str(message)


def entries(cache_dir: Path) -> dict[str, int]:
    """Each cache entry's file name and inode (a rewrite replaces the inode)."""
    return {p.name: p.stat().st_ino for p in cache_dir.glob("??/*.json")}


def test_a_cached_run_with_an_edited_check_message_is_a_miss(tmp_path: Path) -> None:
    root = tmp_path / "site"
    package = copy_package(root)
    mesh = tmp_path / "open_box.obj"
    shutil.copyfile(FIXTURES / "open_box.obj", mesh)
    cache_dir = tmp_path / "results"

    old = "1 hole (loop sizes 4); 4 boundary edges in all"
    assert check_json(root, mesh, cache_dir, tmp_path) == old
    stored = entries(cache_dir)
    assert len(stored) == 1

    assert check_json(root, mesh, cache_dir, tmp_path) == old  # unchanged code: a hit
    assert entries(cache_dir) == stored  # served, not rewritten

    edit_check_message(package)
    assert check_json(root, mesh, cache_dir, tmp_path) == (
        "1 hole (loop sizes 4); 4 boundary edges in total"
    )
    after = entries(cache_dir)
    assert len(after) == 2 and set(stored) < set(after)  # a new key beside the old entry
