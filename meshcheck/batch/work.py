"""One file's check as a run does it: the result cache in front of the analysis, and the
pictures of the run's own analysis kept for the report.

Why here and not in the runner: the runner is the analysis of one file and knows nothing of
caches or pictures (issue 26: the layers point down). A batch worker, a Dask helper and the
single-file path all call `check_one` with the run's `RunPlan`.

Pictures: `--format html` (and `--thumbnails`) name private folders in the plan before the
workers start; each analysis then also leaves its file's DefectView and thumbnail there, so
the page draws the run's own analysis instead of reading and analysing every file a second
time. The cache is not read then.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, replace
from typing import Any

from meshcheck.model import FileReport
from meshcheck.options import CheckOptions


@dataclass(frozen=True)
class RunPlan:
    """How a run analyses each file, fixed before any worker starts and handed to each
    (pickled to a spawned worker or a Dask helper): no environment variable or module global
    carries any of it."""

    #: the result cache's folder (None: no cache)
    cache_dir: str | None = None
    #: the worker's --max-memory in bytes (0: none): a file whose header declares more
    #: triangles than fit is refused up front (MC008, `batch.memory`)
    memory_limit: int = 0
    #: threads one file's analysis may use (more than one when the run is one file)
    threads: int = 1
    #: where each analysis leaves its HTML view (`--format html`), if anywhere
    view_dir: str | None = None
    #: where each analysis leaves its thumbnail (`--thumbnails DIR`), if anywhere
    thumbnail_dir: str | None = None


def check_one(path: str, options: CheckOptions, plan: RunPlan = RunPlan()) -> FileReport:
    """Analyse one file as `plan` says; every failure becomes an error record, never an
    exception. With a cache folder, a report for the same bytes, meshcheck version and
    options is reused (unless the plan keeps pictures of this very analysis)."""
    from meshcheck import runner
    from meshcheck.batch import memory

    too_big = memory.refusal(path, plan.memory_limit)
    if too_big is not None:  # said up front, from the header, not after a MemoryError
        return runner.error_report(path, "MC008", too_big, options)

    views, thumbs = plan.view_dir, plan.thumbnail_dir
    if views or thumbs:  # pictures from this very analysis: the cache is not read

        def keep(report: FileReport, ctx: Any) -> None:
            keep_pictures(views, thumbs, report, ctx)

        return runner.check_path(path, options, keep=keep, threads=plan.threads)
    if plan.cache_dir is None:
        return runner.check_path(path, options, threads=plan.threads)
    cache_dir = plan.cache_dir
    return runner.guarded(path, options, lambda: _cached(path, options, cache_dir, plan.threads))


def keep_pictures(views: str | None, thumbs: str | None, report: FileReport, ctx: Any) -> None:
    """Leave the analysis's pictures: its view for the HTML page (`views`), its thumbnail
    (`thumbs`). A picture that fails costs only itself (the page then analyses the file
    itself), never the report."""
    if views:
        from meshcheck.report.html import keep_view

        with contextlib.suppress(Exception):
            keep_view(views, report, ctx)
    if thumbs:
        from meshcheck.report.thumbnails import keep_thumbnail

        with contextlib.suppress(Exception):
            keep_thumbnail(thumbs, report, ctx)


def _cached(path: str, options: CheckOptions, cache_dir: str, threads: int) -> FileReport:
    from meshcheck import runner
    from meshcheck.batch import cache
    from meshcheck.io import read_bytes, reader_for

    reader_for(path)  # refuse an unknown extension before reading
    data = read_bytes(path, options.max_file_size)
    entry = cache.key(data, cache.options_digest(options), path)
    hit = cache.get(cache_dir, entry)
    if hit is not None:
        try:
            return replace(FileReport.from_dict(hit), path=path)
        except (KeyError, TypeError, ValueError):
            pass  # a corrupt entry is ignored, then overwritten
    report = runner.analyse_file(path, options, data, threads=threads)
    if report.error is None or report.error["code"] != "MC090":
        cache.put(cache_dir, entry, replace(report, timings=None, memory=None).to_dict())
    return report
