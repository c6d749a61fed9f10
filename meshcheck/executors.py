"""Where the per-file work runs: local supervised workers, or an existing Dask cluster.

Both call the same `runner.check_path` and return FileReports in input order, so the report
is identical whichever executor ran it; execution settings never enter the report. The Dask
executor needs the `dask` extra (`distributed`) and files on a path every worker can read.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from meshcheck.options import CheckOptions


class ExecutorError(Exception):
    """The executor could not start (missing extra, unreachable scheduler)."""


def run_dask(
    paths: Sequence[str],
    options_for: Callable[[str], CheckOptions],
    scheduler: str,
    timeout: float | None,
    cache_dir: str | None = None,
    progress: Callable[[Any], None] | None = None,
) -> list[Any]:
    """Analyse `paths` on a Dask distributed cluster; a lost or failed task is an error record."""
    try:
        from distributed import Client
    except ImportError:
        raise ExecutorError(
            "the dask executor needs the 'dask' extra: pip install 'meshcheck-cli[dask]'"
        ) from None
    from meshcheck.runner import check_path, error_report

    try:
        client = Client(scheduler, timeout="10s", set_as_default=False)
    except (OSError, TimeoutError) as error:
        raise ExecutorError(f"cannot reach the Dask scheduler {scheduler}: {error}") from None
    results: list[Any] = [None] * len(paths)
    try:
        futures = [
            client.submit(check_path, path, options_for(path), cache_dir, pure=False)
            for path in paths
        ]
        for index, future in enumerate(futures):
            try:
                report = future.result(timeout=timeout)
            except Exception as error:  # a worker lost the task (KilledWorker) or it failed
                name = type(error).__name__
                report = error_report(paths[index], "MC014", f"the Dask task failed: {name}")
            results[index] = report
            if progress:
                progress(report)
    finally:
        client.close()
    return results
