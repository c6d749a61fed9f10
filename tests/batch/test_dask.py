"""The Dask executor against a real scheduler and worker on 127.0.0.1: same report as local.

Every scheduler and worker runs in its own process group, killed whole in teardown; a run
under test is a `python -m meshcheck` subprocess with a time bound where it could hang.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time

import pytest
from click.testing import CliRunner

from meshcheck.cli import main
from tests.conftest import FIXTURES

pytestmark = pytest.mark.slow

pytest.importorskip("distributed")

TETRAHEDRON = str(FIXTURES / "tetrahedron.stl")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _kill_group(proc: subprocess.Popen, signum: int = signal.SIGKILL) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signum)


def _stop(proc: subprocess.Popen) -> None:
    _kill_group(proc, signal.SIGTERM)
    with contextlib.suppress(subprocess.TimeoutExpired):
        proc.wait(10)
    _kill_group(proc)  # the nanny's worker process too, should it outlive the nanny
    proc.wait(10)


@contextlib.contextmanager
def _cluster(cwd=None, workers: int = 1):
    """A scheduler (and `workers` one-thread workers) on 127.0.0.1: (address, processes)."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    spawn = dict(
        cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    worker = [sys.executable, "-m", "distributed.cli.dask_worker", address]
    procs: list[subprocess.Popen] = []
    try:
        procs.append(
            subprocess.Popen(
                [*dask, "--host", "127.0.0.1", "--port", str(port), "--dashboard-address", ":0"],
                **spawn,
            )
        )
        if workers:
            procs.append(
                subprocess.Popen(
                    [*worker, "--nworkers", str(workers), "--nthreads", "1", "--no-dashboard"],
                    **spawn,
                )
            )
        from distributed import Client

        deadline = time.monotonic() + 60
        while True:
            try:
                with Client(address, timeout="2s", set_as_default=False) as client:
                    if len(client.scheduler_info()["workers"]) >= workers:
                        break
            except OSError:
                pass
            if time.monotonic() > deadline:
                pytest.fail("the dask scheduler/worker did not come up")
            time.sleep(0.5)
        yield address, procs
    finally:
        for proc in procs[::-1]:
            _stop(proc)


@pytest.fixture(scope="module")
def scheduler():
    with _cluster() as (address, _procs):
        yield address


@pytest.fixture(scope="module")
def big_mesh(tmp_path_factory):
    """A 1M-triangle torus: over a second to analyse, over 300 MiB to hold."""
    from bench.meshes import torus, write_stl

    path = tmp_path_factory.mktemp("big") / "big.stl"
    verts, faces = torus(1000, 500)
    write_stl(path, verts, faces, "test")
    return path


def _cli(*args: str, cwd=None, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "meshcheck", "check", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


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


def test_relative_paths_are_the_clients_files_not_the_workers(tmp_path, monkeypatch) -> None:
    """The worker's working folder holds a cracked mesh under the client's clean file's name."""
    client_dir, worker_dir = tmp_path / "client", tmp_path / "worker"
    for folder, source in ((client_dir, "tetrahedron.stl"), (worker_dir, "hairline_crack.stl")):
        (folder / "fixtures").mkdir(parents=True)
        shutil.copy(FIXTURES / source, folder / "fixtures" / "tetrahedron.stl")
    relative = os.path.join("fixtures", "tetrahedron.stl")
    base = ["check", "--format", "json", "--no-cache", relative]
    with _cluster(cwd=worker_dir) as (address, _procs):
        monkeypatch.chdir(worker_dir)
        assert CliRunner().invoke(main, base).exit_code == 1  # the worker's file: 1 hole
        monkeypatch.chdir(client_dir)
        local = CliRunner().invoke(main, base)
        remote = CliRunner().invoke(main, [*base, "--executor", "dask", "--scheduler", address])
    assert local.exit_code == 0 and json.loads(local.stdout)["files"][0]["path"] == relative
    assert remote.exit_code == 0, remote.output
    assert remote.stdout == local.stdout


def test_timeout_is_the_local_mc010_record(scheduler, big_mesh) -> None:
    args = ["--format", "json", "--no-cache", "--timeout", "0.2", str(big_mesh)]
    local = _cli(*args)
    remote = _cli(*args, "--executor", "dask", "--scheduler", scheduler)
    assert remote.returncode == local.returncode == 1, remote.stderr
    record = json.loads(remote.stdout)["files"][0]
    assert record["error"] == {
        "code": "MC010",
        "message": "timed out after 0.2 s (the worker was stopped)",
    }
    assert remote.stdout == local.stdout


def test_max_memory_is_applied_on_the_worker(scheduler, big_mesh) -> None:
    args = ["--format", "json", "--no-cache", "--max-memory", "300MiB", str(big_mesh)]
    local = _cli(*args)
    remote = _cli(*args, "--executor", "dask", "--scheduler", scheduler)
    assert remote.returncode == local.returncode == 1, remote.stderr
    record = json.loads(remote.stdout)["files"][0]
    assert record["status"] == "error" and record["error"]["code"] in ("MC008", "MC014")
    assert remote.stdout == local.stdout
    assert "Traceback" not in remote.stderr


def _kill_mid_run(address: str, victim: subprocess.Popen, files: list[str]):
    """Start a Dask run, kill `victim`'s process group once a file is being analysed."""
    from distributed import Client

    command = ["check", "--no-cache", "--executor", "dask", "--scheduler", address, *files]
    run = subprocess.Popen(
        [sys.executable, "-m", "meshcheck", *command],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        with Client(address, timeout="5s", set_as_default=False) as monitor:
            deadline = time.monotonic() + 20
            while not any(monitor.processing().values()):
                assert run.poll() is None and time.monotonic() < deadline, "nothing ran"
                time.sleep(0.05)
        _kill_group(victim)
        start = time.monotonic()
        out, err = run.communicate(timeout=40)
        return run.returncode, out, err, time.monotonic() - start
    finally:
        if run.poll() is None:
            run.kill()
            run.communicate()


def _copies(big_mesh, tmp_path, n: int = 4) -> list[str]:
    paths = []
    for i in range(n):
        os.link(big_mesh, tmp_path / f"big{i}.stl")
        paths.append(str(tmp_path / f"big{i}.stl"))
    return paths


def test_workers_gone_mid_run_is_exit_3_not_a_wait(big_mesh, tmp_path) -> None:
    with _cluster() as (address, procs):
        code, out, err, took = _kill_mid_run(address, procs[1], _copies(big_mesh, tmp_path))
    assert code == 3 and out == "", out + err
    assert err == f"meshcheck: the Dask cluster at {address}: no workers (none for 10 s)\n"
    assert took < 25


def test_scheduler_lost_mid_run_is_exit_3_not_broken_meshes(big_mesh, tmp_path) -> None:
    with _cluster() as (address, procs):
        code, out, err, took = _kill_mid_run(address, procs[0], _copies(big_mesh, tmp_path))
    assert code == 3 and out == "" and "MC014" not in err, out + err
    assert (
        err == f"meshcheck: the Dask cluster at {address}: lost the connection to the scheduler\n"
    )
    assert took < 25


def test_nothing_listening_fails_fast_with_exit_3() -> None:
    address = f"tcp://127.0.0.1:{_free_port()}"
    start = time.monotonic()
    result = _cli("--no-cache", TETRAHEDRON, "--executor", "dask", "--scheduler", address)
    assert time.monotonic() - start < 8
    assert result.returncode == 3 and result.stdout == "", result.stderr
    assert result.stderr.startswith(f"meshcheck: the Dask cluster at {address}: cannot connect")
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr


def test_a_listener_that_is_not_dask_fails_in_seconds_with_exit_3() -> None:
    """It accepts (the kernel's backlog does) and never answers Dask's handshake."""
    with socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        listener.listen(8)
        address = f"tcp://127.0.0.1:{listener.getsockname()[1]}"
        start = time.monotonic()
        args = ("--no-cache", TETRAHEDRON, "--executor", "dask", "--scheduler", address)
        result = _cli(*args, timeout=40)
    assert time.monotonic() - start < 20
    assert result.returncode == 3 and result.stdout == "", result.stderr
    assert result.stderr == (
        f"meshcheck: the Dask cluster at {address}: no Dask scheduler answered within 10 s\n"
    )


@pytest.mark.parametrize(
    "address",
    ["nonsense", "tcp://127.0.0.1", "tcp://:8786", "http://127.0.0.1:8786", "127.0.0.1:99999"],
)
def test_a_malformed_scheduler_address_is_a_usage_error(address) -> None:
    start = time.monotonic()
    args = ["check", "--no-cache", TETRAHEDRON, "--executor", "dask", "--scheduler", address]
    result = CliRunner().invoke(main, args)
    assert time.monotonic() - start < 5
    assert result.exit_code == 2, result.output
    assert f"--scheduler {address!r}" in result.output
