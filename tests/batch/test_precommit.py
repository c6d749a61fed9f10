"""The pre-commit hook, run by pre-commit itself on a temporary repository pointing at this one."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

import pytest

from tests.conftest import FIXTURES, ROOT

pytestmark = pytest.mark.slow


def _git(*args: str, cwd) -> str:
    return subprocess.run(
        ["git", *args], cwd=cwd, check=True, capture_output=True, text=True
    ).stdout.strip()


@pytest.fixture(scope="module")
def hook_repo(tmp_path_factory):
    pytest.importorskip("pre_commit")
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("needs a git checkout of meshcheck")
    head = _git("rev-parse", "HEAD", cwd=ROOT)
    repo = tmp_path_factory.mktemp("hooked")
    _git("init", "-q", cwd=repo)
    (repo / ".pre-commit-config.yaml").write_text(
        f"repos:\n  - repo: {ROOT}\n    rev: {head}\n    hooks:\n      - id: meshcheck\n"
    )
    shutil.copy(FIXTURES / "torus.obj", repo / "good.obj")
    shutil.copy(FIXTURES / "open_box.obj", repo / "bad.obj")
    (repo / "notes.txt").write_text("not a mesh\n")
    _git("add", "-A", cwd=repo)
    return repo, tmp_path_factory.mktemp("pre-commit-home")


def _run(repo, home, *files: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PRE_COMMIT_HOME=str(home))  # keeps pip's own cache and settings
    return subprocess.run(
        [sys.executable, "-m", "pre_commit", "run", "--files", *files],
        cwd=repo,
        capture_output=True,
        text=True,
        env=env,
        timeout=900,
    )


def test_hook_passes_a_clean_mesh_and_fails_a_holed_one(hook_repo) -> None:
    repo, home = hook_repo
    good = _run(repo, home, "good.obj", "notes.txt")
    assert good.returncode == 0, good.stdout + good.stderr
    assert "meshcheck" in good.stdout and "Passed" in good.stdout
    bad = _run(repo, home, "bad.obj")
    assert bad.returncode == 1
    assert "MC101 boundary-edge" in bad.stdout
