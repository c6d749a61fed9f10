"""Under --max-memory, a file whose header declares more triangles than fit is refused up
front (MC008 with the estimate and the limit), before a byte of its faces is read; one that
fits, or whose format does not declare a count, is checked as always (issue 28 item 4)."""

from __future__ import annotations

import json
from pathlib import Path

from click.testing import CliRunner

from meshcheck.batch import memory
from meshcheck.cli import main
from tests.conftest import FIXTURES


def sparse_binary_stl(path: Path, triangles: int) -> Path:
    """A binary STL that declares `triangles` and has the size that goes with it, as a sparse
    file (no disk space: its records are zeros nobody reads)."""
    with open(path, "wb") as handle:
        handle.write(b"\0" * 80 + triangles.to_bytes(4, "little"))
        handle.truncate(84 + 50 * triangles)
    return path


def test_the_estimate_is_the_measured_rate_times_the_declared_triangles(tmp_path: Path) -> None:
    path = sparse_binary_stl(tmp_path / "scan.stl", 40_000_000)
    assert memory.declared_triangles(str(path)) == 40_000_000
    peak, triangles = memory.estimated_peak(str(path)) or (0, 0)
    assert triangles == 40_000_000
    assert peak == memory.BASE_BYTES + memory.BYTES_PER_TRIANGLE * 40_000_000
    # a size that does not match the count: not a binary STL's header, no estimate
    with open(path, "r+b") as handle:
        handle.truncate(84 + 50 * 40_000_000 - 1)
    assert memory.declared_triangles(str(path)) is None


def test_ply_and_off_headers_declare_their_faces(tmp_path: Path) -> None:
    ply = tmp_path / "a.ply"
    ply.write_bytes(
        b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        b"property float z\nelement face 7\nproperty list uchar int vertex_indices\nend_header\n"
    )
    off = tmp_path / "a.off"
    off.write_bytes(b"OFF\n# a comment\n4 9 0\n" + b"3 0 1 2\n" * 9)
    assert memory.declared_triangles(str(ply)) == 7
    assert memory.declared_triangles(str(off)) == 9
    # a header that declares more faces than its file can hold is the reader's to refuse
    # (truncated), not a memory estimate: the hostile fixtures keep their own answers
    for name in ("off_huge_counts.off", "ply_huge_counts.ply", "ply_ascii_huge_face_count.ply"):
        assert memory.declared_triangles(str(FIXTURES / "hostile" / name)) is None
    assert (FIXTURES / "bowtie.obj").exists()
    assert memory.declared_triangles(str(FIXTURES / "bowtie.obj")) is None  # OBJ does not say


def test_a_file_too_big_for_the_limit_is_refused_up_front(tmp_path: Path) -> None:
    big = sparse_binary_stl(tmp_path / "scan.stl", 20_000_000)  # ~9.5 GiB at the peak
    small = FIXTURES / "cube_ascii.stl"
    args = ["check", "--format", "json", "--no-cache", "--max-memory", "2GiB", "-j", "2"]
    result = CliRunner().invoke(main, [*args, str(big), str(small)])
    records = {Path(r["path"]).name: r for r in json.loads(result.output)["files"]}
    refused = records["scan.stl"]
    assert refused["status"] == "error" and refused["error"]["code"] == "MC008"
    message = refused["error"]["message"]
    assert "20,000,000 triangles needs about 9.5 GiB" in message and "2.0 GiB" in message
    assert records["cube_ascii.stl"]["status"] == "ok"  # the batch goes on
    assert memory.refusal(str(big), 0) is None  # no limit: nothing refused up front
    assert memory.refusal(str(big), 16 << 30) is None  # a limit it fits under
