"""Which file a worker takes next: the biggest first on several workers (no worker left with
one big file at the end), input order otherwise — and the report in input order either way."""

from __future__ import annotations

from pathlib import Path

import pytest

from meshcheck.batch import run
from meshcheck.options import CheckOptions


def files(tmp_path: Path, sizes: list[int]) -> list[str]:
    paths = []
    for k, size in enumerate(sizes):
        path = tmp_path / f"{k}.stl"
        path.write_bytes(b"x" * size)
        paths.append(str(path))
    return paths


def handed_out(tasks: list[tuple[int, str]]) -> list[int]:
    return [tasks.pop()[0] for _ in range(len(tasks))]


def test_several_workers_take_the_biggest_files_first(tmp_path: Path) -> None:
    paths = files(tmp_path, [10, 300, 20, 300, 5000])
    # equal sizes keep their input order; a missing file counts as empty
    assert handed_out(run._schedule([*paths, str(tmp_path / "gone.stl")], 2, False)) == [
        4,
        1,
        3,
        2,
        0,
        5,
    ]


@pytest.mark.parametrize(("jobs", "streaming"), [(1, False), (2, True)])
def test_input_order_for_one_worker_or_a_streamed_report(
    tmp_path: Path, jobs: int, streaming: bool
) -> None:
    paths = files(tmp_path, [10, 300, 20])
    assert handed_out(run._schedule(paths, jobs, streaming)) == [0, 1, 2]


def test_huge_batches_keep_input_order(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    paths = files(tmp_path, [10, 300, 20])
    monkeypatch.setattr(run, "LARGEST_FIRST_FILES", 2)
    assert handed_out(run._schedule(paths, 2, False)) == [0, 1, 2]


def test_the_report_stays_in_input_order(tmp_path: Path) -> None:
    from tests.conftest import FIXTURES

    paths = [str(FIXTURES / n) for n in ("cube.off", "assembly.glb", "open_box.obj", "fin.obj")]
    reports = run.run_batch(paths, lambda _p: CheckOptions(), jobs=2, timeout=60)
    assert [r.path for r in reports] == paths
