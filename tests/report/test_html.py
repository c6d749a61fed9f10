"""The HTML report without a browser: offline (no URL anywhere), every name escaped, the
payload decodes back to the DefectView's arrays exactly, a folder is one page listing every
file, and the CLI's html run draws the analysis its workers made (no second analysis)."""

from __future__ import annotations

import base64
import json
import os
import re
import shutil
import tempfile
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from meshcheck.batch.work import RunPlan, check_one
from meshcheck.cli import main
from meshcheck.options import CheckOptions
from meshcheck.report import FORMATTERS, formatter, html, summarize
from meshcheck.report.view import defect_view
from meshcheck.runner import check_path, error_report
from tests.conftest import FIXTURES, write_obj

URL = re.compile(r"https?://", re.IGNORECASE)
HOSTILE_NAME = '<script>alert("x")<!--&amp;\u202egpj.obj'


class Page(HTMLParser):
    """What a browser would see: text nodes, scripts by id, elements with their attributes."""

    def __init__(self, text: str) -> None:
        super().__init__(convert_charrefs=True)
        self.text: list[str] = []
        self.scripts: list[tuple[dict[str, str | None], str]] = []
        self.elements: list[tuple[str, dict[str, str | None]]] = []
        self._script: dict[str, str | None] | None = None
        self._buffer: list[str] = []
        self.feed(text)
        self.close()

    def handle_starttag(self, tag, attrs):
        self.elements.append((tag, dict(attrs)))
        if tag == "script":
            self._script, self._buffer = dict(attrs), []

    def handle_endtag(self, tag):
        if tag == "script" and self._script is not None:
            self.scripts.append((self._script, "".join(self._buffer)))
            self._script = None

    def handle_data(self, data):
        if self._script is not None:
            self._buffer.append(data)
        else:
            self.text.append(data)

    def json(self, element_id: str):
        return json.loads(next(b for attrs, b in self.scripts if attrs.get("id") == element_id))

    def payloads(self) -> dict[int, dict]:
        found = {}
        for attrs, body in self.scripts:
            ident = attrs.get("id") or ""
            if ident.startswith("mc-payload-"):
                assert attrs.get("type") == "application/json"
                found[int(ident.rsplit("-", 1)[1])] = json.loads(body)
        return found


def page_of(paths: list[str], options: CheckOptions | None = None, **kwargs) -> str:
    options = options or CheckOptions()
    reports = [check_path(p, options) for p in paths]
    return html.render(reports, options, summarize(reports, options.fail_severity), **kwargs)


def decoded(payload: dict) -> dict[str, np.ndarray]:
    mesh = payload["mesh"]
    shell_type = {"uint8": "u1", "uint16": "<u2", "uint32": "<u4"}[mesh["shell_type"]]
    out = {
        "points": np.frombuffer(base64.b64decode(mesh["positions"]), "<f4").reshape(-1, 3),
        "triangles": np.frombuffer(base64.b64decode(mesh["indices"]), "<u4").reshape(-1, 3),
        "shell": np.frombuffer(base64.b64decode(mesh["shells"]), shell_type),
    }
    for o in payload["overlays"]:
        shape = {"lines": (-1, 2, 3), "points": (-1, 3), "triangles": (-1, 3, 3)}[o["kind"]]
        out[o["name"]] = np.frombuffer(base64.b64decode(o["coordinates"]), "<f4").reshape(shape)
    return out


def assert_same_view(payload: dict, view) -> None:
    got = decoded(payload)
    assert np.array_equal(got["points"], view.points)
    assert got["points"].dtype == np.float32 and view.points.dtype == np.float32
    assert np.array_equal(got["triangles"], view.triangles)
    assert np.array_equal(got["shell"], view.shell)
    assert payload["mesh"]["full_triangles"] == view.full_triangles
    assert payload["mesh"]["n_shells"] == view.n_shells
    assert [o["name"] for o in payload["overlays"]] == [o.name for o in view.overlays]
    for o in view.overlays:
        assert np.array_equal(got[o.name], o.coordinates), o.name
        entry = next(e for e in payload["overlays"] if e["name"] == o.name)
        assert (entry["kind"], entry["found"]) == (o.kind, o.found)


def test_registered_and_writes_stdout_without_o() -> None:
    assert "html" in FORMATTERS
    assert formatter("html") is html.render
    result = CliRunner().invoke(
        main, ["check", "--no-cache", "--format", "html", str(FIXTURES / "open_box.obj")]
    )
    assert result.exit_code == 1, result.output
    assert result.output.startswith("<!DOCTYPE html>")
    assert result.output.rstrip().endswith("</html>")
    assert 'data-meshcheck-viewer="loading"' in result.output


def test_o_writes_the_file(tmp_path: Path) -> None:
    out = tmp_path / "report.html"
    result = CliRunner().invoke(
        main,
        ["check", "--no-cache", "--format", "html", "-o", str(out), str(FIXTURES / "cube.off")],
    )
    assert result.exit_code == 0, result.output
    assert result.output == ""
    assert out.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")


def test_no_url_anywhere_and_nothing_fetched() -> None:
    text = page_of([str(FIXTURES / "open_box.obj"), str(FIXTURES / "bowtie.obj")])
    assert not URL.search(text)
    page = Page(text)
    for tag, attrs in page.elements:
        assert tag not in ("link", "iframe", "object", "embed", "base"), tag
        for name in ("src", "href", "srcset", "action", "data"):
            value = attrs.get(name)
            if value is not None and tag != "object":
                assert value.startswith(("#", "data:")), (tag, name, value)
    for asset in html.ASSETS.iterdir():
        assert not URL.search(asset.read_text(encoding="utf-8")), asset.name


def test_bundle_carries_threes_licence_and_our_viewer_is_readable() -> None:
    bundle = (html.ASSETS / "three.min.js").read_text(encoding="utf-8")
    head = bundle[:2000]
    assert "The MIT License" in head and "three.js authors" in head
    assert "MESHCHECK_THREE" in bundle
    viewer = (html.ASSETS / "viewer.js").read_text(encoding="utf-8")
    assert max(len(line) for line in viewer.splitlines()) <= 120  # written, not minified
    for asset in ("three.min.js", "viewer.js"):
        assert "</script" not in (html.ASSETS / asset).read_text(encoding="utf-8").lower()


def test_hostile_name_renders_as_text(tmp_path: Path) -> None:
    target = tmp_path / HOSTILE_NAME
    shutil.copyfile(FIXTURES / "open_box.obj", target)
    unreadable = tmp_path / (HOSTILE_NAME + ".stl")
    unreadable.write_bytes(b"solid <script>\n")
    text = page_of([str(target), str(unreadable)])
    assert "<script>alert" not in text
    assert "<!--&" not in text
    page = Page(text)
    # every script on the page is one of ours: two inline programs and JSON data
    kinds = [attrs.get("type") for attrs, _ in page.scripts]
    assert kinds.count(None) == 2
    assert all(kind in (None, "application/json") for kind in kinds)
    for _attrs, body in page.scripts:
        assert "alert" not in body
    shown = "".join(page.text)
    assert '<script>alert("x")<!--&amp;\\u202egpj.obj' in shown  # the bidi control as text
    assert "\u202e" not in text
    assert "<title>meshcheck report</title>" in text


def test_script_json_cannot_end_its_element() -> None:
    value = {"a": "</script><!-- <b> & \u2028", "n": [1.5, 2]}
    text = html.script_json(value)
    assert not set("<>&") & set(text)
    assert json.loads(text) == value


@pytest.mark.parametrize(
    "name", ["open_box.obj", "bowtie.obj", "fin.obj", "two_shells.stl", "flipped_face.obj"]
)
def test_payload_round_trip(name: str) -> None:
    path = str(FIXTURES / name)
    page = Page(page_of([path]))
    (payload,) = page.payloads().values()
    assert_same_view(payload, defect_view(path, CheckOptions()))
    low, high = defect_view(path, CheckOptions()).bounds()
    assert payload["bounds"] == [[float(v) for v in low], [float(v) for v in high]]


def test_cli_page_draws_the_workers_analysis(tmp_path: Path, monkeypatch) -> None:
    """The CLI's page holds the view the worker kept (same arrays as a fresh analysis), the
    view folder is gone afterwards, and the environment says nothing of it (the run plan
    carries it)."""
    environment = dict(os.environ)
    folders = []
    real_mkdtemp = tempfile.mkdtemp

    def mkdtemp(*args, **kwargs):
        folders.append(real_mkdtemp(*args, **kwargs))
        return folders[-1]

    monkeypatch.setattr(tempfile, "mkdtemp", mkdtemp)
    calls = []
    real = html.load_view

    def spy(folder, report):
        view = real(folder, report)
        calls.append(view is not None)
        return view

    monkeypatch.setattr(html, "load_view", spy)
    out = tmp_path / "r.html"
    path = str(FIXTURES / "bowtie.obj")
    result = CliRunner().invoke(main, ["check", "--format", "html", "-o", str(out), path])
    assert result.exit_code == 1, result.output
    assert calls == [True]
    assert dict(os.environ) == environment
    assert folders and not any(os.path.exists(f) for f in folders)
    (payload,) = Page(out.read_text(encoding="utf-8")).payloads().values()
    assert_same_view(payload, defect_view(path, CheckOptions()))


def test_kept_view_and_report_match_a_plain_check(tmp_path: Path, monkeypatch) -> None:
    path = str(FIXTURES / "open_box.obj")
    plain = check_path(path, CheckOptions())
    kept = check_one(path, CheckOptions(), RunPlan(view_dir=str(tmp_path)))
    assert kept.to_dict() == plain.to_dict()
    view = html.load_view(str(tmp_path), kept)
    fresh = defect_view(path, CheckOptions())
    assert view is not None
    for field in ("points", "triangles", "shell"):
        assert np.array_equal(getattr(view, field), getattr(fresh, field))
    assert [(o.name, o.kind, o.found) for o in view.overlays] == [
        (o.name, o.kind, o.found) for o in fresh.overlays
    ]
    assert not [p for p in os.listdir(tmp_path) if p.endswith(".part")]


def sphere(n: int) -> tuple[np.ndarray, np.ndarray]:
    """A closed UV sphere with about 2 n² triangles."""
    vertices = [(0.0, 0.0, 1.0), (0.0, 0.0, -1.0)]
    for i in range(1, n):
        theta = np.pi * i / n
        for j in range(n):
            phi = 2 * np.pi * j / n
            ring_radius = np.sin(theta)
            vertices.append((ring_radius * np.cos(phi), ring_radius * np.sin(phi), np.cos(theta)))
    ring = lambda i, j: 2 + (i - 1) * n + j % n  # noqa: E731
    faces = []
    for j in range(n):
        faces.append((0, ring(1, j), ring(1, j + 1)))
        faces.append((1, ring(n - 1, j + 1), ring(n - 1, j)))
    for i in range(1, n - 1):
        for j in range(n):
            a, b, c, d = ring(i, j), ring(i + 1, j), ring(i + 1, j + 1), ring(i, j + 1)
            faces += [(a, b, c), (a, c, d)]
    return np.array(vertices), np.array(faces)


def test_a_big_model_is_shown_reduced(tmp_path: Path, monkeypatch) -> None:
    from meshcheck.report import view as view_module

    vertices, faces = sphere(40)
    path = str(write_obj(tmp_path / "sphere.obj", vertices, faces[:-1]))  # one hole
    monkeypatch.setattr(view_module, "DISPLAY_TRIANGLES", 1000)
    text = page_of([path])
    full = len(faces) - 1
    match = re.search(r"shown reduced: (\d+) of (\d+) triangles", text)
    assert match and int(match[2]) == full and int(match[1]) <= 1000
    (payload,) = Page(text).payloads().values()
    got = decoded(payload)
    assert got["triangles"].shape[0] == int(match[1])
    assert got["triangles"].max() < got["points"].shape[0]
    exact = defect_view(path, CheckOptions())
    assert np.array_equal(got["boundary"], exact.overlay("boundary").coordinates)


def test_folder_page_lists_every_file(tmp_path: Path) -> None:
    names = ["open_box.obj", "cube.off", "bowtie.obj", "two_shells.stl", "torus.obj"]
    for name in names:
        shutil.copyfile(FIXTURES / name, tmp_path / name)
    (tmp_path / "broken.obj").write_text("v 0 0 0\nf 1 2 3\n")
    out = tmp_path / "index.html"
    result = CliRunner().invoke(
        main, ["check", "--no-cache", "--format", "html", "-o", str(out), str(tmp_path)]
    )
    assert result.exit_code == 1, result.output
    text = out.read_text(encoding="utf-8")
    page = Page(text)
    items = [a for tag, a in page.elements if tag == "li" and "data-file" in a]
    assert len(items) == len(names) + 1
    links = [a["title"] for tag, a in page.elements if tag == "a" and a.get("title")]
    assert sorted(os.path.basename(p) for p in links) == sorted([*names, "broken.obj"])
    shown = "".join(page.text)
    assert "MC003" in shown and "out of range" in shown  # the unreadable file says why
    assert "MC101" in shown and "MC301" in shown
    payloads = page.payloads()
    assert len(payloads) == len(names)  # one model per readable file
    sections = [a for tag, a in page.elements if tag == "section"]
    assert sum("hidden" not in a for a in sections) == 1
    assert text.count('id="mc-viewer"') == 1


def test_unreadable_single_file_page() -> None:
    report = error_report("missing.stl", "MC001", "cannot read (No such file)")
    options = CheckOptions()
    text = html.render([report], options, summarize([report], options.fail_severity))
    page = Page(text)
    assert not page.payloads()
    shown = "".join(page.text)
    assert "MC001" in shown and "cannot read (No such file)" in shown


def test_page_budget_keeps_a_thousand_files_small(tmp_path: Path) -> None:
    """1,000 small files: one page, one viewer, each model once, a few kB per file (the
    views come from a view folder, as in a CLI run)."""
    from dataclasses import replace

    from meshcheck.runner import inspect

    options = CheckOptions()
    report, ctx = inspect(str(FIXTURES / "open_box.obj"), options)
    reports = [replace(report, path=f"parts/part{k:04d}.obj") for k in range(1000)]
    views = tmp_path / "views"
    views.mkdir()
    for r in reports:
        html.keep_view(str(views), r, ctx)
    text = html.render(
        reports, options, summarize(reports, options.fail_severity), views=str(views)
    )
    assert text.count('id="mc-viewer"') == 1
    assert text.count("MESHCHECK_THREE=") == 1
    assert len(Page(text).payloads()) == 1000
    fixed = len(html._asset("three.min.js")) + len(html._asset("viewer.js"))
    per_file = (len(text.encode()) - fixed) / 1000
    assert per_file < 5_000, per_file
