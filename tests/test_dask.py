"""The Dask executor against a real scheduler and worker on 127.0.0.1: same report as local."""

from __future__ import annotations

import shutil
import socket
import subprocess
import sys
import time

import pytest
from click.testing import CliRunner

from meshcheck.cli import main
from tests.conftest import FIXTURES

pytest.importorskip("distributed")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def scheduler():
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    procs = [
        subprocess.Popen(
            [*dask, "--host", "127.0.0.1", "--port", str(port), "--dashboard-address", ":0"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    ]
    worker = [sys.executable, "-m", "distributed.cli.dask_worker", address]
    procs.append(
        subprocess.Popen(
            [*worker, "--nworkers", "1", "--nthreads", "1", "--no-dashboard"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    )
    from distributed import Client

    deadline = time.monotonic() + 60
    while True:
        try:
            with Client(address, timeout="2s") as client:
                if client.scheduler_info()["workers"]:
                    break
        except OSError:
            pass
        if time.monotonic() > deadline:
            pytest.fail("the dask scheduler/worker did not come up")
        time.sleep(0.5)
    yield address
    for proc in procs[::-1]:
        proc.terminate()
        proc.wait(10)


def test_dask_report_equals_local(scheduler, tmp_path) -> None:
    folder = tmp_path / "m"
    folder.mkdir()
    for name in ("torus.obj", "fin.obj", "tetrahedron.stl", "moebius.obj"):
        shutil.copy(FIXTURES / name, folder / name)
    (folder / "broken.obj").write_text("f 1 2 3\n")
    base = ["check", "--format", "json", "--no-cache", str(folder)]
    local = CliRunner().invoke(main, base)
    remote = CliRunner().invoke(main, [*base, "--executor", "dask", "--scheduler", scheduler])
    assert remote.exit_code == local.exit_code == 1
    assert remote.stdout == local.stdout


def test_dask_needs_a_scheduler() -> None:
    result = CliRunner().invoke(main, ["check", "--executor", "dask", str(FIXTURES)])
    assert result.exit_code == 2 and "--scheduler" in result.output
