"""One file on two threads (`-j 2` with one file): the self-intersection test runs beside the
topology, and every report is the one the single thread gives — for every fixture, repeated
faces (which make it run again) and non-finite coordinates (which keep it from running)."""

from __future__ import annotations

import dataclasses

import pytest

import meshcheck.runner as runner
from meshcheck.options import CheckOptions
from tests.conftest import FIXTURES

CASES = sorted(
    [p for p in FIXTURES.iterdir() if p.suffix in (".stl", ".obj", ".ply", ".off", ".3mf", ".glb")]
    + [FIXTURES / "hostile" / "nan_vertex.obj"]
)


def _record(path: str, threads: int = 1) -> dict:
    report = runner.check_path(path, CheckOptions(), threads=threads)
    return dataclasses.replace(report, timings=None).to_dict()


@pytest.mark.parametrize("path", CASES, ids=lambda p: p.name)
def test_two_threads_give_the_one_thread_report(path, monkeypatch: pytest.MonkeyPatch) -> None:
    alone = _record(str(path))
    monkeypatch.setattr(runner, "THREADED_MIN_FACES", 0)
    started = []
    real = runner._early_crossings

    def spy(*args):
        future = real(*args)
        started.append(future is not None)
        return future

    monkeypatch.setattr(runner, "_early_crossings", spy)
    assert _record(str(path), threads=2) == alone
    if path.name in STARTS:  # the threaded path really ran where it should
        assert started == STARTS[path.name]


#: whether the thread starts: on triangle meshes with finite coordinates (a repeated face
#: starts it, then the test runs again after the topology); not on a NaN vertex; a polygon
#: mesh takes the polygon path, which does not ask
STARTS = {
    "tetrahedron.stl": [True],
    "interpenetrating_tetrahedra.obj": [True],
    "duplicate_face.obj": [True],
    "nan_vertex.obj": [False],
    "ngons.obj": [],
}
