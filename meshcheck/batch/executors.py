"""Where the per-file work runs: local supervised workers, or an existing Dask cluster.

Both call the same `runner.check_path` and return FileReports in input order, so the report
is identical whichever executor ran it; execution settings never enter the report. The Dask
executor needs the `dask` extra (`distributed`) and files every worker can read at the same
absolute path: paths are made absolute on the client (a worker's own working folder never
decides which file is read), and each report carries the path as it was given.

On a worker, each file runs on a helper process (a fresh interpreter the Dask worker keeps
for file after file) supervised by the task, so `--timeout` (default 60 s) and `--max-memory`
mean there what they mean locally, with the same MC010, MC008 and MC014 records. A broken
cluster is not a broken mesh: a malformed address is a usage error (ExecutorError); an
unreachable or lost scheduler, or no workers, raises ClusterError (the CLI's exit 3); a task
lost with its workers while the cluster lives on is that file's MC014 record.
"""

from __future__ import annotations

import contextlib
import logging
import os
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

from meshcheck.options import CheckOptions

DEFAULT_TIMEOUT = 60.0  # seconds per file, as for the local executor
CONNECT_TIMEOUT = 10.0  # seconds to reach the scheduler
NO_WORKERS_GRACE = 10.0  # seconds a cluster may have no worker before the run gives up
HELPER_START = 30.0  # seconds a new helper process may take to be ready
_POLL = 0.1  # seconds between looks at the futures
_HEALTH_EVERY = 1.0  # seconds between questions to the scheduler
_HEALTH_TIMEOUT = 30.0  # seconds the scheduler may take to answer one
_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")  # what `dask scheduler` listens on
_HINT = "expected SCHEME://HOST:PORT, e.g. tcp://scheduler.example:8786"


class ExecutorError(Exception):
    """The executor cannot run as asked (missing extra, malformed scheduler address)."""


class ClusterError(ExecutorError):
    """The Dask cluster failed the run (unreachable or lost scheduler, no workers)."""


def run_dask(
    paths: Sequence[str],
    options_for: Callable[[str], CheckOptions],
    scheduler: str,
    timeout: float | None,
    cache_dir: str | None = None,
    progress: Callable[[Any], None] | None = None,
    memory_limit: int = 0,
) -> list[Any]:
    """Analyse `paths` on a Dask distributed cluster; returns FileReports in input order.

    ExecutorError: the address is malformed or the extra is missing (a usage error).
    ClusterError: the cluster could not run the files (an infrastructure failure).
    """
    try:
        from distributed import Client
    except ImportError:
        raise ExecutorError(
            "the dask executor needs the 'dask' extra: pip install 'meshcheck-cli[dask]'"
        ) from None
    scheme, host, port = parse_scheduler(scheduler)
    if not paths:
        return []

    def failure(reason: str) -> ClusterError:
        return ClusterError(f"the Dask cluster at {scheduler}: {reason}")

    if scheme != "ucx":  # a refused or unroutable address fails here, in seconds
        _probe(host, port, failure)
    _handshake(scheduler, failure)  # distributed's own handshake waits forever for an answer
    deadline = timeout or DEFAULT_TIMEOUT
    with _quiet_distributed_logs():
        client = _connect(Client, scheduler, failure)
        try:
            return _gather(
                client, paths, options_for, deadline, cache_dir, memory_limit, progress, failure
            )
        finally:
            with contextlib.suppress(Exception):
                client.close(timeout=5)


def parse_scheduler(address: str) -> tuple[str, str, int]:
    """(scheme, host, port) of a Dask scheduler address; ExecutorError if it is not one.

    As in Dask, an address without a scheme is tcp.
    """
    from distributed.comm.addressing import parse_address, parse_host_port

    try:
        scheme, location = parse_address(address)
        host, port = parse_host_port(location)
    except (TypeError, ValueError):
        raise ExecutorError(f"--scheduler {address!r} is not a Dask address ({_HINT})") from None
    if scheme not in _SCHEMES:
        known = ", ".join(_SCHEMES)
        raise ExecutorError(f"--scheduler {address!r}: unknown scheme {scheme!r} (one of {known})")
    if not host or not 0 < int(port) < 65536 or any(c.isspace() for c in host):
        raise ExecutorError(f"--scheduler {address!r} is not a Dask address ({_HINT})")
    return scheme, host, int(port)


def _probe(host: str, port: int, failure: Callable[[str], ClusterError]) -> None:
    """Open and close one TCP connection: nothing listening is known at once, not in 10 s."""
    try:
        with socket.create_connection((host, port), timeout=CONNECT_TIMEOUT):
            pass
    except TimeoutError:
        raise failure(f"no answer within {CONNECT_TIMEOUT:g} s") from None
    except OSError as error:
        raise failure(f"cannot connect: {error.strerror or error}") from None


def _handshake(scheduler: str, failure: Callable[[str], ClusterError]) -> None:
    """Open a Dask comm (its handshake answered) within CONNECT_TIMEOUT, in a thread of its
    own: a listener that accepts but never speaks Dask would hold `Client()` for ever."""
    import asyncio
    import threading

    from distributed.comm import connect
    from distributed.security import Security

    async def hello() -> None:
        args = Security().get_connection_args("client")
        comm = await connect(scheduler, timeout=CONNECT_TIMEOUT, **args)
        comm.abort()

    outcome: list[BaseException] = []

    def probe() -> None:
        try:
            asyncio.run(asyncio.wait_for(hello(), CONNECT_TIMEOUT))
        except BaseException as error:
            outcome.append(error)

    thread = threading.Thread(target=probe, name="meshcheck-dask-handshake", daemon=True)
    thread.start()
    thread.join(CONNECT_TIMEOUT + 5)
    if thread.is_alive() or (outcome and isinstance(outcome[0], TimeoutError)):
        raise failure(f"no Dask scheduler answered within {CONNECT_TIMEOUT:g} s")
    if outcome:
        raise failure(f"cannot connect: {_one_line(outcome[0])}")


def _connect(client_class: Any, scheduler: str, failure: Callable[[str], ClusterError]) -> Any:
    """A client, or ClusterError; a half-made client's clean-up noise is silenced."""
    reason = None
    hook = sys.unraisablehook
    sys.unraisablehook = lambda _unraisable: None  # the failed Client's __del__ complains
    try:
        try:
            return client_class(scheduler, timeout=f"{CONNECT_TIMEOUT:g}s", set_as_default=False)
        except Exception as error:  # OSError, TimeoutError, a handshake that is not Dask's
            reason = _one_line(error)
        import gc

        gc.collect()
    finally:
        sys.unraisablehook = hook
    raise failure(f"cannot connect: {reason}")


def _gather(
    client: Any,
    paths: Sequence[str],
    options_for: Callable[[str], CheckOptions],
    deadline: float,
    cache_dir: str | None,
    memory_limit: int,
    progress: Callable[[Any], None] | None,
    failure: Callable[[str], ClusterError],
) -> list[Any]:
    cache = os.path.abspath(cache_dir) if cache_dir else None
    futures = [
        client.submit(
            _check_on_worker,
            os.path.abspath(path),  # the client's file, whatever the worker's working folder
            options_for(path),
            cache,
            deadline,
            memory_limit,
            pure=False,
        )
        for path in paths
    ]
    results: list[Any] = [None] * len(paths)
    pending = dict(enumerate(futures))
    stall_limit = max(300.0, 4 * (deadline + HELPER_START))  # a backstop, never the deadline
    last_result = next_health = time.monotonic()
    no_workers_since: float | None = None
    try:
        while pending:
            for index, future in list(pending.items()):
                if future.status == "pending":
                    continue
                report = _outcome(client, future, paths[index], failure)
                results[index] = replace(report, path=paths[index])
                del pending[index]
                last_result = time.monotonic()
                if progress:
                    progress(results[index])
            if not pending:
                break
            now = time.monotonic()
            if now >= next_health:
                if not _workers(client, failure):
                    no_workers_since = no_workers_since or now
                    if now - no_workers_since >= NO_WORKERS_GRACE:
                        raise failure(f"no workers (none for {NO_WORKERS_GRACE:g} s)")
                else:
                    no_workers_since = None
                if now - last_result > stall_limit:
                    raise failure(f"no file finished in {stall_limit:g} s (the workers are stuck)")
                next_health = time.monotonic() + _HEALTH_EVERY
            time.sleep(_POLL)
    except KeyboardInterrupt as stop:
        stop.reports = [r for r in results if r is not None]  # type: ignore[attr-defined]
        raise
    return results


def _workers(client: Any, failure: Callable[[str], ClusterError]) -> int:
    """How many workers the scheduler knows of; ClusterError if it cannot be asked."""
    if client.status != "running":
        raise failure("lost the connection to the scheduler")
    try:
        return len(client.nthreads(callback_timeout=_HEALTH_TIMEOUT))
    except Exception as error:
        if client.status != "running":
            raise failure("lost the connection to the scheduler") from None
        raise failure(f"the scheduler did not answer: {_one_line(error)}") from None


def _outcome(client: Any, future: Any, path: str, failure: Callable[[str], ClusterError]) -> Any:
    """The report of one settled future: its result, or a one-line MC014 record."""
    from meshcheck.runner import error_report

    status = future.status
    if status == "finished":
        try:
            return future.result()
        except Exception as error:  # the result could not be fetched
            if client.status != "running":
                raise failure("lost the connection to the scheduler") from None
            message = f"the Dask task's result was lost: {_one_line(error)}"
    elif status == "cancelled":
        if client.status != "running":
            raise failure("lost the connection to the scheduler")
        message = "the Dask task was cancelled"
    elif status == "error":
        failed = future.exception()
        if type(failed).__name__ == "KilledWorker":
            message = "the Dask workers running this file died (KilledWorker)"
        else:
            message = f"the Dask task failed: {_one_line(failed)}"
    else:
        message = f"the Dask task ended as {status!r}"
    return error_report(path, "MC014", message[:300])


def _one_line(error: BaseException) -> str:
    text = str(error).strip().splitlines()
    first = text[0].strip() if text else ""
    name = type(error).__name__
    return f"{name}: {first}"[:200] if first else name


@contextlib.contextmanager
def _quiet_distributed_logs():
    """Keep distributed's own log lines (reconnect attempts, tracebacks) off stderr.

    What went wrong reaches the user as a record or as one ClusterError line instead.
    """
    handlers = logging.getLogger("distributed").handlers
    levels = [handler.level for handler in handlers]
    for handler in handlers:
        handler.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for handler, level in zip(handlers, levels, strict=True):
            handler.setLevel(level)


def _check_on_worker(
    path: str,
    options: CheckOptions,
    cache_dir: str | None,
    timeout: float,
    memory_limit: int,
) -> Any:
    """The Dask task: one file on a helper process, supervised as a local worker is.

    A Dask worker's process may not start multiprocessing children (it is a daemon) and a
    thread cannot be stopped, so the Dask worker keeps helpers: fresh interpreters, each with
    `memory_limit` as its address-space limit, that analyse file after file. Past `timeout`
    the helper is killed (MC010); a helper that dies is its file's MC014. Both records, and
    their messages, are the local executor's.
    """
    from meshcheck.batch.run import _death
    from meshcheck.runner import error_report

    for attempt in range(2):  # an idle helper may have gone since: one retry on a fresh one
        taken = _POOL.take(memory_limit)
        if isinstance(taken, str):
            return error_report(path, "MC014", taken)
        helper = taken
        try:
            helper.tasks.send((path, options, cache_dir))
        except OSError:
            helper.stop()
            if attempt:
                return error_report(path, "MC014", _death(helper.process.returncode))
            continue
        break
    finished = False
    try:
        if not helper.results.poll(timeout):
            message = f"timed out after {timeout:g} s (the worker was stopped)"
            return error_report(path, "MC010", message)
        try:
            report = helper.results.recv()
        except (EOFError, OSError):
            helper.stop()
            return error_report(path, "MC014", _death(helper.process.returncode))
        finished = True
        return report
    finally:
        if finished:
            _POOL.give_back(helper)
        else:
            helper.stop()


# the helper's start: the Dask worker's import path, then `_helper_main`
_BOOTSTRAP = (
    "import sys\n"
    "from multiprocessing.connection import Connection\n"
    "tasks = Connection(int(sys.argv[1]), writable=False)\n"
    "results = Connection(int(sys.argv[2]), readable=False)\n"
    "sys.path[:], parent, memory_limit = tasks.recv()\n"
    "from meshcheck.batch.executors import _helper_main\n"
    "_helper_main(tasks, results, parent, memory_limit)\n"
)


class _Helper:
    """One helper process and its two pipes, owned by the Dask worker process."""

    def __init__(self, memory_limit: int) -> None:
        from multiprocessing.connection import Connection

        task_read, task_write = os.pipe()
        result_read, result_write = os.pipe()
        try:
            self.process = subprocess.Popen(
                [sys.executable, "-P", "-c", _BOOTSTRAP, str(task_read), str(result_write)],
                stdin=subprocess.DEVNULL,
                pass_fds=(task_read, result_write),
                start_new_session=True,  # a Ctrl-C at the worker's terminal is not its own
            )
        finally:
            os.close(task_read)
            os.close(result_write)
        self.tasks = Connection(task_write, readable=False)
        self.results = Connection(result_read, writable=False)
        self.memory_limit = memory_limit
        self.idle_since = 0.0

    def start(self) -> str | None:
        """Hand over the import path and the limit; None once ready, else why not."""
        try:
            self.tasks.send((list(sys.path), os.getpid(), self.memory_limit))
            if self.results.poll(HELPER_START) and self.results.recv() == "ready":
                return None
        except (EOFError, OSError):
            pass
        self.stop()
        status = self.process.returncode
        return f"the helper process on the Dask worker did not start (status {status})"

    def usable(self, memory_limit: int, now: float) -> bool:
        fresh = now - self.idle_since < _IDLE_EXIT / 2  # it leaves on its own at _IDLE_EXIT
        return self.memory_limit == memory_limit and fresh and self.process.poll() is None

    def stop(self) -> None:
        with contextlib.suppress(OSError):
            self.process.kill()
        with contextlib.suppress(Exception):
            self.process.wait(5)
        for end in (self.tasks, self.results):
            with contextlib.suppress(OSError):
                end.close()


class _Pool:
    """The Dask worker process's idle helpers (each busy one belongs to one task thread)."""

    def __init__(self) -> None:
        import threading

        self.lock = threading.Lock()
        self.idle: list[_Helper] = []

    def take(self, memory_limit: int) -> _Helper | str:
        """A ready helper with this limit, or why none could start."""
        now = time.monotonic()
        with self.lock:
            chosen = next((h for h in self.idle if h.usable(memory_limit, now)), None)
            if chosen:
                self.idle.remove(chosen)
            stale = [h for h in self.idle if now - h.idle_since >= _IDLE_EXIT / 2]
            self.idle = [h for h in self.idle if h not in stale]
        for helper in stale:
            helper.stop()
        if chosen:
            return chosen
        try:
            helper = _Helper(memory_limit)
        except (OSError, ValueError) as error:  # no fork, no fds to pass (not POSIX)
            return f"the helper process on the Dask worker did not start: {_one_line(error)}"
        failed = helper.start()
        return failed or helper

    def give_back(self, helper: _Helper) -> None:
        helper.idle_since = time.monotonic()
        with self.lock:
            self.idle.append(helper)
            extra = self.idle[:-_MAX_IDLE]
            del self.idle[:-_MAX_IDLE]
        for old in extra:
            old.stop()


_POOL = _Pool()
_IDLE_EXIT = 120.0  # seconds an idle helper waits for another file before it leaves
_MAX_IDLE = 16  # idle helpers kept per Dask worker process


def _helper_main(tasks: Any, results: Any, parent: int, memory_limit: int) -> None:
    """In the helper: the local worker's set-up, then check_path on file after file."""
    import threading

    from meshcheck.batch.run import prepare_worker

    prepare_worker(memory_limit)  # as a local worker
    threading.Thread(target=_leave_with, args=(parent,), daemon=True).start()
    from meshcheck.batch.work import RunPlan, check_one

    results.send("ready")
    while tasks.poll(_IDLE_EXIT):
        try:
            path, options, cache_dir = tasks.recv()
        except (EOFError, OSError):
            return
        # a cluster's files keep no pictures: the page reads their reports (or its own
        # analysis), not folders on the helpers' machines
        plan = RunPlan(cache_dir=cache_dir, memory_limit=memory_limit)
        results.send(check_one(path, options, plan))


def _leave_with(parent: int) -> None:
    """A helper whose Dask worker died exits, even in the middle of a file."""
    while os.getppid() == parent:
        time.sleep(1.0)
    os._exit(1)
