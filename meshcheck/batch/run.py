"""Many files on long-lived worker processes, under a supervisor that isolates each file.

Each worker takes file after file (no interpreter start per file). The supervisor gives every
file a deadline: a worker past its `--timeout` is killed and the file becomes an MC010 record;
a worker that dies (a segfault in a native library, the OOM killer) turns its file into an
MC014 record; either way a fresh worker takes over and every other file is still reported.
Results are keyed by input position, so the report is the same for any number of workers.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from multiprocessing.connection import Connection, wait
from typing import Any

from meshcheck.batch.work import RunPlan
from meshcheck.options import CheckOptions


class Interrupted(Exception):
    """Ctrl-C (or SIGTERM/SIGHUP: `signum`) during a batch: the workers are stopped;
    `reports` holds what had finished."""

    def __init__(self, reports: list[Any], signum: int = signal.SIGINT) -> None:
        super().__init__("interrupted")
        self.reports = reports
        self.signum = signum


@dataclass
class _Worker:
    process: Any
    conn: Connection
    task: tuple[int, str] | None = None
    started: float = 0.0


def prepare_worker(memory_limit: int) -> None:
    """What every process that analyses files for a supervisor sets first (local workers and
    Dask helpers alike): Ctrl-C is the supervisor's, one BLAS thread, the memory limit."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the supervisor handles Ctrl-C
    # a worker analyses one file at a time on one core: BLAS thread pools of libraries loaded
    # later (scipy's) would only cost memory, and under --max-memory fail noisily
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    if memory_limit:
        try:
            import resource

            resource.setrlimit(resource.RLIMIT_AS, (memory_limit, memory_limit))
        except (ImportError, ValueError, OSError):
            pass


def _worker_main(
    conn: Connection, plan: RunPlan, supervisor: int, not_ours: Sequence[Connection] = ()
) -> None:
    """Worker loop: receive (index, path, options), send (index, report dict), each file
    analysed as the run's `plan` says."""
    from meshcheck.batch.lifetime import die_with_parent

    # the supervisor's ends of this and every other worker's pipe came with the fork: close
    # them, so a supervisor that dies leaves this worker reading EOF; and die with it anyway
    for other in not_ours:
        with contextlib.suppress(OSError):
            other.close()
    die_with_parent(supervisor)
    import faulthandler

    # a crash of this worker is the supervisor's MC014 record, not a C-level dump on the
    # user's terminal (faulthandler is on when a test runner or -X faulthandler forked us)
    faulthandler.disable()
    prepare_worker(plan.memory_limit)
    for signum in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, signal.SIG_DFL)
    from meshcheck.batch.work import check_one

    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            return
        if message is None:
            return
        index, path, options = message
        conn.send((index, check_one(path, options, plan)))


def _context():
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("fork" if "fork" in methods else "spawn")


#: batches from this many files load the compiled self-intersection kernels once, before the
#: workers fork, so that every worker inherits them loaded and warm
PRELOAD_FILES = 32


def run_batch(
    paths: Sequence[str],
    options_for: Callable[[str], CheckOptions],
    jobs: int,
    timeout: float | None,
    plan: RunPlan | None = None,
    progress: Callable[[Any], None] | None = None,
    on_result: Callable[[int, Any], None] | None = None,
) -> list[Any]:
    """Analyse `paths` on `jobs` workers, each file as `plan` says (its memory limit, cache
    and picture folders); returns FileReports in input order. One file alone may use the
    cores the run is allowed (-j) as threads within it."""
    from meshcheck.runner import error_report

    plan = replace(plan or RunPlan(), threads=jobs if len(paths) == 1 else 1)
    ctx = _context()
    if len(paths) >= PRELOAD_FILES and ctx.get_start_method() == "fork":
        from meshcheck.core import self_intersections

        if self_intersections.kernels_cached():
            self_intersections.preload()  # forked workers inherit the loaded kernels
    results: list[Any] = [None] * len(paths)
    pending = _schedule(paths, jobs, streaming=on_result is not None)
    workers: list[_Worker] = []

    def spawn() -> _Worker:
        parent, child = ctx.Pipe()
        not_ours = [parent, *(w.conn for w in workers)]
        args = (child, plan, os.getpid(), not_ours)
        process = ctx.Process(target=_worker_main, args=args)
        process.daemon = True
        process.start()
        child.close()
        return _Worker(process, parent)

    def assign(worker: _Worker) -> None:
        if pending:
            index, path = pending.pop()
            worker.task = (index, path)
            worker.started = time.monotonic()
            worker.conn.send((index, path, options_for(path)))
        else:
            worker.task = None

    def finish(index: int, report: Any) -> None:
        results[index] = report
        if progress:
            progress(report)
        if on_result:
            on_result(index, report)

    def replace_worker(worker: _Worker) -> None:
        worker.process.kill()
        worker.process.join(5)
        worker.conn.close()
        workers.remove(worker)
        if pending:
            fresh = spawn()
            workers.append(fresh)
            assign(fresh)

    try:
        for _ in range(max(1, min(jobs, len(paths)))):
            worker = spawn()
            workers.append(worker)
            assign(worker)
        while any(w.task for w in workers):
            busy = [w for w in workers if w.task]
            wait_for = None
            if timeout:
                now = time.monotonic()
                wait_for = max(0.0, min(w.started + timeout - now for w in busy))
            ready = wait([w.conn for w in busy], timeout=wait_for)
            for worker in busy:
                if worker.conn not in ready or worker.task is None:
                    continue
                index, path = worker.task
                try:
                    got_index, report = worker.conn.recv()
                except (EOFError, OSError):
                    worker.process.join(5)
                    finish(index, error_report(path, "MC014", _death(worker.process.exitcode)))
                    replace_worker(worker)
                    continue
                finish(got_index, report)
                assign(worker)
            if timeout:
                now = time.monotonic()
                for worker in [w for w in workers if w.task and now - w.started > timeout]:
                    assert worker.task is not None
                    index, path = worker.task
                    message = f"timed out after {timeout:g} s (the worker was stopped)"
                    finish(index, error_report(path, "MC010", message))
                    replace_worker(worker)
    except KeyboardInterrupt as stop:
        done = [r for r in results if r is not None]
        raise Interrupted(done, getattr(stop, "signum", signal.SIGINT)) from None
    finally:
        for worker in workers:
            with contextlib.suppress(OSError, ValueError):
                worker.conn.send(None)
        for worker in workers:
            worker.process.join(1)
            if worker.process.is_alive():
                worker.process.kill()
                worker.process.join(1)
    return results


#: up to this many files, a parallel batch starts with its biggest files (below)
LARGEST_FIRST_FILES = 10_000


def _schedule(paths: Sequence[str], jobs: int, streaming: bool) -> list[tuple[int, str]]:
    """The (index, path) tasks in the order `pop()` hands them out. On several workers the
    biggest files go first (longest processing time first), so no worker is left with one
    big file while the others idle at the end; results still come out in input order. A
    streamed report (one record per file as files finish, in input order) and huge batches
    keep input order, so the first records are not held back behind the big files."""
    tasks = list(enumerate(paths))
    if jobs > 1 and not streaming and len(paths) <= LARGEST_FIRST_FILES:
        sizes = [_size_of(path) for path in paths]
        tasks.sort(key=lambda task: (sizes[task[0]], -task[0]))  # biggest last: popped first
        return tasks
    return tasks[::-1]


def _size_of(path: str) -> int:
    try:
        return os.stat(path).st_size
    except OSError:
        return 0


def _death(exitcode: int | None) -> str:
    if exitcode is not None and exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = "unknown"
        return f"the worker analysing this file crashed (signal {-exitcode}, {name})"
    return f"the worker analysing this file exited unexpectedly (status {exitcode})"


def memory_share(workers: int) -> int:
    """The default address-space limit of one worker: 80 % of physical memory shared by the
    workers, but never below 512 MiB (0, no limit, where the memory size is unknown)."""
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 0
    return max(512 << 20, int(total * 0.8) // max(1, workers))


def default_jobs() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover (not Linux)
        return max(1, os.cpu_count() or 1)
