"""`check --thumbnails DIR` and the GitHub job summary: one picture per readable file from the
run's own analysis (the same bytes `render` would make of it), stable names, and a summary
that escapes whatever a file name holds."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from meshcheck.cli import main
from meshcheck.options import CheckOptions
from meshcheck.report.raster import render_png
from meshcheck.report.thumbnails import (
    DISPLAY_TRIANGLES,
    HEIGHT,
    WIDTH,
    markdown_cell,
    step_summary,
    thumbnail_name,
)
from meshcheck.report.view import defect_view
from tests.conftest import FIXTURES

FILES = ["open_box.obj", "cube.off", "fin.obj", "mirrored_parts.3mf"]


def test_names_are_stable_safe_and_distinct(tmp_path: Path) -> None:
    a, b = tmp_path / "x" / "box.stl", tmp_path / "y" / "box.stl"
    assert thumbnail_name(str(a)) == thumbnail_name(str(a))
    assert thumbnail_name(str(a)) != thumbnail_name(str(b))
    assert thumbnail_name(str(a)).startswith("box.stl-") and thumbnail_name(str(a)).endswith(".png")
    odd = thumbnail_name("/tmp/../a b/<script>|x.stl")
    assert "/" not in odd and "<" not in odd and " " not in odd and "|" not in odd


def test_each_readable_file_gets_the_picture_of_its_analysis(tmp_path: Path) -> None:
    folder = tmp_path / "thumbs"
    paths = [str(FIXTURES / name) for name in FILES] + [str(FIXTURES / "hostile" / "empty.stl")]
    result = CliRunner().invoke(
        main, ["check", "--no-cache", "--exit-zero", "--thumbnails", str(folder), *paths]
    )
    assert result.exit_code == 0, result.output
    written = sorted(os.listdir(folder))
    assert written == sorted(thumbnail_name(p) for p in paths[:-1])  # none for the empty file
    for path in paths[:-1]:
        expected = render_png(defect_view(path, CheckOptions(), DISPLAY_TRIANGLES), WIDTH, HEIGHT)
        assert (folder / thumbnail_name(path)).read_bytes() == expected, path


def test_thumbnails_are_made_even_when_the_cache_knows_the_file(tmp_path: Path) -> None:
    path = str(FIXTURES / "open_box.obj")
    cache = ["--cache-dir", str(tmp_path / "cache")]
    assert CliRunner().invoke(main, ["check", "--exit-zero", *cache, path]).exit_code == 0
    folder = tmp_path / "thumbs"
    args = ["check", "--exit-zero", *cache, "--thumbnails", str(folder), path]
    assert CliRunner().invoke(main, args).exit_code == 0
    assert os.listdir(folder) == [thumbnail_name(path)]


def test_the_job_summary_lists_files_with_findings(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    summary = tmp_path / "summary.md"
    summary.write_text("earlier step\n")
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(summary))
    hostile = tmp_path / "<img src=x>|a_b.obj"
    shutil.copy(FIXTURES / "open_box.obj", hostile)
    folder = tmp_path / "thumbs"
    args = ["check", "--no-cache", "--format", "github", "--thumbnails", str(folder)]
    result = CliRunner().invoke(main, [*args, str(FIXTURES / "cube.off"), str(hostile)])
    assert result.exit_code == 1
    text = summary.read_text()
    assert text.startswith("earlier step\n### meshcheck\n")  # appended, never replaced
    assert "cube.off" not in text  # clean files are not listed
    assert "&lt;img src=x&gt;\\|a\\_b.obj" in text and "<img src=x>" not in text
    assert f"`{thumbnail_name(str(hostile))}`" in text
    monkeypatch.setenv("MESHCHECK_THUMBNAILS_URL", "https://example.org/run/")
    CliRunner().invoke(main, [*args, str(hostile)])
    expected = f'<img src="https://example.org/run/{thumbnail_name(str(hostile))}" width="160"'
    assert expected in summary.read_text()


def test_no_job_summary_outside_github_or_for_other_formats(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    summary = tmp_path / "summary.md"
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(summary))
    CliRunner().invoke(main, ["check", "--no-cache", str(FIXTURES / "open_box.obj")])
    assert not summary.exists()


def test_markdown_cells_cannot_break_the_table() -> None:
    # the newline is printed as the text report prints it (\x0a), its backslash escaped
    assert markdown_cell("a|b\nc`d*e") == "a\\|b\\\\x0ac\\`d\\*e"
    assert markdown_cell("back\\slash") == "back\\\\slash"
    assert step_summary([], "all clean", None, None) == "### meshcheck\n\nall clean\n\n"
