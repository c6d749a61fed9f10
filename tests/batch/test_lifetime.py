"""Children die with their parent; SIGTERM and SIGHUP stop a run like Ctrl-C.

Each test starts meshcheck in a subprocess whose slow step announces itself with a marker
file, waits for that evidence (never a fixed delay), signals the parent, and then looks for
the children it had started in /proc.
"""

from __future__ import annotations

import glob
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from tests.conftest import FIXTURES, ROOT

pytestmark = pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs /proc")

SLOW_CHECK = (
    "import pathlib, time, meshcheck.runner as r\n"
    "real = r.analyse_file\n"
    "def slow(path, options, *args, **kwargs):\n"
    "    if path.endswith('slow.obj'):\n"
    "        pathlib.Path({marker!r}).write_text('working')\n"
    "        time.sleep(300)\n"
    "    return real(path, options, *args, **kwargs)\n"
    "r.analyse_file = slow\n"
    "from meshcheck.cli import main\n"
    "main()\n"
)


def children_of(pid: int) -> set[int]:
    found = set()
    for stat_path in glob.glob("/proc/[0-9]*/stat"):
        try:
            fields = Path(stat_path).read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.add(int(stat_path.split("/")[2]))
    return found


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def wait_for(condition, seconds: float = 60.0) -> bool:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.05)
    return condition()


def start(args: list[str], script: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-c", script, *args],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: [
            signal.signal(s, signal.SIG_DFL) for s in (signal.SIGINT, signal.SIGHUP)
        ],
    )


def slow_folder(tmp_path: Path) -> Path:
    folder = tmp_path / "meshes"
    folder.mkdir()
    shutil.copy(FIXTURES / "torus.obj", folder / "a.obj")
    shutil.copy(FIXTURES / "torus.obj", folder / "slow.obj")
    return folder


def test_workers_die_with_a_killed_supervisor(tmp_path: Path) -> None:
    marker = tmp_path / "working"
    folder = slow_folder(tmp_path)
    proc = start(
        ["check", "--no-cache", "-j2", "--timeout", "600", str(folder)],
        SLOW_CHECK.format(marker=str(marker)),
    )
    try:
        assert wait_for(marker.exists), proc.communicate(timeout=30)
        workers = children_of(proc.pid)
        assert workers, "the supervisor has no worker processes"
        proc.kill()
        proc.wait(30)
        assert wait_for(lambda: not any(alive(w) for w in workers), 10), [
            w for w in workers if alive(w)
        ]
    finally:
        proc.kill()
        proc.communicate(timeout=30)


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP])
def test_sigterm_and_sighup_stop_like_ctrl_c(tmp_path: Path, signum: int) -> None:
    marker = tmp_path / "working"
    folder = slow_folder(tmp_path)
    proc = start(
        ["check", "--no-cache", "-j1", "--timeout", "600", str(folder)],
        SLOW_CHECK.format(marker=str(marker)),
    )
    assert wait_for(marker.exists), proc.communicate(timeout=30)
    workers = children_of(proc.pid)
    proc.send_signal(signum)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signum, (proc.returncode, out, err)
    name = signal.Signals(signum).name
    assert f"terminated ({name})" in err and "1 of 2 files done" in err, err
    assert "Traceback" not in err
    assert wait_for(lambda: not any(alive(w) for w in workers), 10)


FIX_WITH_STUCK_ENGINE = (
    "import meshcheck.repair.engines as e\n"
    "e.VERIFY_JOB = 'tests.engine_jobs:sleep_job'\n"
    "from meshcheck.cli.fix import fix\n"
    "fix()\n"
)


def engine_folders() -> set[str]:
    return set(glob.glob(os.path.join(tempfile.gettempdir(), "meshcheck-engine-*")))


def _alive_pid(pid: int | None) -> bool:
    from meshcheck.repair.engines import _alive

    return pid is not None and _alive(pid)


def _owner(folder: str) -> int | None:
    """The pid an engine folder names as its owner (None if it names none)."""
    try:
        with open(os.path.join(folder, "owner.pid")) as handle:
            return int(handle.read().strip())
    except (OSError, ValueError):
        return None


@pytest.mark.requires_repair
def test_a_killed_fix_takes_its_engine_along_and_leaves_nothing_beside_out(tmp_path) -> None:
    before = engine_folders()
    out = tmp_path / "out.ply"
    proc = start(
        [str(FIXTURES / "repair" / "flipped_face.ply"), "-o", str(out)], FIX_WITH_STUCK_ENGINE
    )
    try:
        assert wait_for(lambda: bool(children_of(proc.pid))), proc.communicate(timeout=30)
        engine = children_of(proc.pid)
        proc.kill()
        proc.wait(30)
        assert wait_for(lambda: not any(alive(c) for c in engine), 10)
    finally:
        proc.kill()
        proc.communicate(timeout=30)
    assert list(tmp_path.iterdir()) == []  # nothing staged beside OUT survives
    # the killed fix's own folders: those whose owner is dead now (another fix running on
    # this machine meanwhile has folders of its own, their owners alive, not to be swept)
    left = {f for f in engine_folders() - before if not _alive_pid(_owner(f))}
    from meshcheck.repair import engines

    engines._sweep_orphaned_folders()  # what the next run does first
    assert not (left & engine_folders())


@pytest.mark.requires_repair
def test_sigterm_of_fix_stops_the_engine_and_writes_nothing(tmp_path) -> None:
    out = tmp_path / "out.ply"
    proc = start(
        [str(FIXTURES / "repair" / "flipped_face.ply"), "-o", str(out)], FIX_WITH_STUCK_ENGINE
    )
    assert wait_for(lambda: bool(children_of(proc.pid))), proc.communicate(timeout=30)
    engine = children_of(proc.pid)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143 and "terminated (SIGTERM); nothing written" in err, err
    assert wait_for(lambda: not any(alive(c) for c in engine), 10)
    assert list(tmp_path.iterdir()) == []
