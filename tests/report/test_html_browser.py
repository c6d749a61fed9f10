"""The HTML report in a real headless Chromium: the viewer says it drew a frame, the picture
is not blank, the boundary red lies where open_box.obj's hole projects under the default
camera (and nowhere on a closed cube), clicking a finding frames its elements, the keyboard
orbits and resets, and without WebGL the page says so instead of hanging.

Skipped, with the reason, only when no Chromium binary exists (.ci/run installs one when it
can). PNG screenshots are decoded with zlib + struct (no imaging dependency)."""

from __future__ import annotations

import math
import os
import re
import struct
import subprocess
import zlib
from pathlib import Path

import numpy as np
import pytest

from meshcheck.options import CheckOptions
from meshcheck.report import html, summarize
from meshcheck.report.view import defect_view
from meshcheck.runner import check_path
from scripts.chromium import find_chromium, flags
from tests.conftest import FIXTURES

FLAGS = flags(800, 600)


CHROMIUM = find_chromium()
pytestmark = pytest.mark.requires_chromium  # skipped where find_chromium() finds none


def browse(page: Path, tmp_path: Path, *args: str, fragment: str = "") -> str:
    """Run Chromium on `page`; returns what it wrote to stdout."""
    assert CHROMIUM is not None
    profile = tmp_path / f"profile-{len(list(tmp_path.glob('profile-*')))}"
    profile.mkdir()
    command = [
        CHROMIUM,
        *FLAGS,
        f"--user-data-dir={profile}",
        *args,
        page.resolve().as_uri() + fragment,
    ]
    result = subprocess.run(command, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    return result.stdout


def dump_dom(page: Path, tmp_path: Path, *args: str, fragment: str = "") -> dict[str, str]:
    """The <body> attributes once the page settled (the viewer's test hooks are there)."""
    dom = browse(page, tmp_path, "--dump-dom", *args, fragment=fragment)
    body = re.search(r"<body([^>]*)>", dom)
    assert body, dom[:2000]
    return dict(re.findall(r'([\w-]+)="([^"]*)"', body[1])) | {"_dom": dom}


def screenshot(page: Path, tmp_path: Path) -> np.ndarray:
    out = tmp_path / f"shot-{len(list(tmp_path.glob('shot-*')))}.png"
    browse(page, tmp_path, f"--screenshot={out}")
    assert out.is_file(), "Chromium wrote no screenshot"
    return decode_png(out.read_bytes())


def decode_png(data: bytes) -> np.ndarray:
    """(height, width, 3) uint8 of an 8-bit RGB or RGBA, non-interlaced PNG."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, chunks, header = 8, [], None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos : pos + 8])
        body = data[pos + 8 : pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            chunks.append(body)
        elif kind == b"IEND":
            break
    assert header is not None
    width, height, depth, colour, _, _, interlace = header
    assert depth == 8 and colour in (2, 6) and interlace == 0, header
    channels = 3 if colour == 2 else 4
    raw = np.frombuffer(zlib.decompress(b"".join(chunks)), np.uint8)
    raw = raw.reshape(height, 1 + width * channels)
    out = np.zeros((height, width * channels), np.int32)
    previous = np.zeros(width * channels, np.int32)
    for y in range(height):
        kind, line = raw[y, 0], raw[y, 1:].astype(np.int32)
        if kind == 0:
            row = line
        elif kind == 2:
            row = (line + previous) & 255
        else:  # Sub, Average, Paeth depend on the pixel to the left: one pixel at a time
            row = np.zeros_like(line)
            for x in range(line.size):
                left = row[x - channels] if x >= channels else 0
                up = previous[x]
                corner = previous[x - channels] if x >= channels else 0
                if kind == 1:
                    value = left
                elif kind == 3:
                    value = (left + up) // 2
                else:
                    p = left + up - corner
                    pa, pb, pc = abs(p - left), abs(p - up), abs(p - corner)
                    value = left if pa <= pb and pa <= pc else (up if pb <= pc else corner)
                row[x] = (line[x] + value) & 255
        out[y] = row
        previous = row
    return out.reshape(height, width, channels)[:, :, :3].astype(np.uint8)


def red_mask(image: np.ndarray) -> np.ndarray:
    r, g, b = (image[:, :, k].astype(int) for k in range(3))
    return (r >= 170) & (g <= 100) & (b <= 100)


def write_page(
    tmp_path: Path,
    paths: list[str],
    name: str = "report.html",
    options: CheckOptions | None = None,
    **kw,
) -> Path:
    options = options or CheckOptions()
    reports = [check_path(p, options) for p in paths]
    page = tmp_path / name
    text = html.render(reports, options, summarize(reports, options.fail_severity), **kw)
    page.write_text(text, encoding="utf-8")
    return page


def canvas_box(attrs: dict[str, str]) -> tuple[int, int, int, int]:
    x, y, w, h = (int(v) for v in attrs["data-meshcheck-canvas"].split(","))
    assert w > 100 and h > 100, (w, h)
    return x, y, w, h


def project(points: np.ndarray, attrs: dict[str, str]) -> np.ndarray:
    """Page pixel (x, y) of world points under the camera the viewer reports, with the
    field of view the page gives it (html.CAMERA); the canvas's aspect is its box's."""
    x0, y0, w, h = canvas_box(attrs)
    values = [float(v) for v in attrs["data-meshcheck-camera"].split(",")]
    target, eye = np.array(values[:3]), np.array(values[3:])
    forward = target - eye
    forward /= np.linalg.norm(forward)
    up = np.array(html.CAMERA["up"], float)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    true_up = np.cross(right, forward)
    rel = points - eye
    depth = rel @ forward
    focal = 1 / math.tan(math.radians(html.CAMERA["fov"]) / 2)
    ndc_x = (rel @ right) * focal / (depth * (w / h))
    ndc_y = (rel @ true_up) * focal / depth
    return np.stack([x0 + (ndc_x + 1) / 2 * w, y0 + (1 - ndc_y) / 2 * h], axis=1)


def default_eye(view, attrs: dict[str, str]) -> np.ndarray:
    """Where the default camera stands: the sphere around the box's centre through the
    farthest drawn point, fitted into the narrower field of view, from html.CAMERA's
    direction (viewer.js `frame`)."""
    _, _, w, h = canvas_box(attrs)
    low, high = (np.asarray(v, float) for v in view.bounds())
    centre = (low + high) / 2
    drawn = [view.points, *(o.coordinates.reshape(-1, 3) for o in view.overlays)]
    radius = max(np.linalg.norm(p.astype(float) - centre, axis=1).max() for p in drawn)
    vfov = math.radians(html.CAMERA["fov"])
    hfov = 2 * math.atan(math.tan(vfov / 2) * w / h)
    distance = radius * html.CAMERA["margin"] / math.sin(min(vfov, hfov) / 2)
    direction = np.asarray(html.CAMERA["direction"], float)
    return centre + direction / np.linalg.norm(direction) * distance


def camera_of(attrs: dict[str, str]) -> tuple[np.ndarray, np.ndarray]:
    values = np.array([float(v) for v in attrs["data-meshcheck-camera"].split(",")])
    return values[:3], values[3:]


def test_viewer_draws_open_box_with_red_where_the_hole_projects(tmp_path: Path) -> None:
    path = str(FIXTURES / "open_box.obj")
    page = write_page(tmp_path, [path])
    attrs = dump_dom(page, tmp_path)
    assert attrs.get("data-meshcheck-viewer") == "ready", attrs.get("data-meshcheck-viewer")
    view = defect_view(path, CheckOptions())
    # the camera the viewer reports is the default one computed independently here
    target, eye = camera_of(attrs)
    low, high = (np.asarray(v, float) for v in view.bounds())
    assert np.allclose(target, (low + high) / 2, atol=1e-4)
    assert np.allclose(eye, default_eye(view, attrs), rtol=1e-4, atol=1e-4)

    image = screenshot(page, tmp_path)
    x0, y0, w, h = canvas_box(attrs)
    canvas = image[y0 : y0 + h, x0 : x0 + w]
    # not blank: the model covers a good part of the canvas in several shades
    background = np.all(np.abs(canvas.astype(int) - 250) <= 3, axis=2)
    assert 0.1 < 1 - background.mean() < 0.95
    assert len(np.unique(canvas.reshape(-1, 3), axis=0)) > 5

    red = red_mask(image)
    assert red[y0 : y0 + h, x0 : x0 + w].sum() > 200
    # samples along every hole edge land on (or within 3 px of) the red line
    edges = view.overlay("boundary").coordinates.astype(float)
    t = np.linspace(0.1, 0.9, 9)[:, None, None]
    samples = (edges[None, :, 0] * (1 - t) + edges[None, :, 1] * t).reshape(-1, 3)
    hits = 0
    for px, py in project(samples, attrs):
        x, y = round(px), round(py)
        hits += bool(red[y - 3 : y + 4, x - 3 : x + 4].any())
    assert hits >= 0.9 * len(samples), f"{hits} of {len(samples)} samples on red"
    # and the red is on those lines only: nothing red far from every projected edge
    ys, xs = np.nonzero(red[y0 : y0 + h, x0 : x0 + w])
    xs, ys = xs + x0, ys + y0
    corners = project(edges.reshape(-1, 3), attrs).reshape(-1, 2, 2)
    far = 0
    for x, y in zip(xs[::7], ys[::7], strict=True):
        a, b = corners[:, 0], corners[:, 1]
        ab = b - a
        s = np.clip(((np.array([x, y]) - a) * ab).sum(1) / (ab * ab).sum(1), 0, 1)
        far += np.min(np.linalg.norm(a + ab * s[:, None] - [x, y], axis=1)) > 4
    assert far == 0


def test_thin_walls_are_drawn_in_the_shade_of_their_thickness(tmp_path: Path) -> None:
    """The 0.5 mm plate against fdm-0.4's 0.8 mm wall (0.625 of it) is striped in the third
    of four shades, 80 % of the thin colour (as the PNG pictures draw it), never in the plain
    colour."""
    from meshcheck.report.palette import OVERLAY_STYLE

    options = CheckOptions(printer="fdm-0.4")
    page = write_page(tmp_path, [str(FIXTURES / "thin_plate.stl")], options=options)
    attrs = dump_dom(page, tmp_path)
    assert attrs.get("data-meshcheck-viewer") == "ready", attrs.get("data-meshcheck-viewer")
    image = screenshot(page, tmp_path)
    x0, y0, w, h = canvas_box(attrs)
    canvas = image[y0 : y0 + h, x0 : x0 + w].astype(int)
    plain = np.array(OVERLAY_STYLE["thin"][0])

    def near(colour: np.ndarray) -> int:
        return int(np.all(np.abs(canvas - colour) <= 4, axis=2).sum())

    assert near(np.floor(plain * 0.8 + 0.5)) > 200
    assert near(plain) == 0


def test_closed_cube_has_no_red(tmp_path: Path) -> None:
    page = write_page(tmp_path, [str(FIXTURES / "cube.off")])
    attrs = dump_dom(page, tmp_path)
    assert attrs.get("data-meshcheck-viewer") == "ready"
    image = screenshot(page, tmp_path)
    x0, y0, w, h = canvas_box(attrs)
    canvas = image[y0 : y0 + h, x0 : x0 + w]
    assert not red_mask(canvas).any()
    assert (np.abs(canvas.astype(int) - 250) > 3).any(axis=2).mean() > 0.1  # the cube is there
    assert not red_mask(image).any()  # and no UI surface uses the boundary red


INTERACT = """
<script>
(function () {
  var body = document.body;
  function when(test, then) {
    if (test()) then(); else setTimeout(function () { when(test, then); }, 50);
  }
  function camera() { return body.dataset.meshcheckCamera; }
  when(function () { return body.dataset.meshcheckViewer === "ready"; }, function () {
    var steps = [];
    body.dataset.testDefault = camera();
    document.querySelector('button.frame[data-code="MC101"]').click();
    setTimeout(function () {
      body.dataset.testFramed = camera();
      var stage = document.getElementById("mc-stage");
      stage.dispatchEvent(new KeyboardEvent("keydown", {key: "ArrowLeft", bubbles: true}));
      setTimeout(function () {
        body.dataset.testOrbited = camera();
        stage.dispatchEvent(new KeyboardEvent("keydown", {key: "+", bubbles: true}));
        setTimeout(function () {
          body.dataset.testZoomed = camera();
          stage.dispatchEvent(new KeyboardEvent("keydown", {key: "r", bubbles: true}));
          setTimeout(function () {
            body.dataset.testReset = camera();
            var box = document.querySelector('input[data-overlay="boundary"]');
            body.dataset.testToggle = box && !box.closest("label").hidden ? "shown" : "hidden";
            body.dataset.testDone = "yes";
          }, 300);
        }, 300);
      }, 300);
    }, 300);
  });
})();
</script>
"""


def test_click_frames_the_hole_and_keys_orbit_zoom_reset(tmp_path: Path) -> None:
    page = write_page(tmp_path, [str(FIXTURES / "open_box.obj")])
    text = page.read_text(encoding="utf-8")
    page.write_text(text.replace("</body>", INTERACT + "</body>"), encoding="utf-8")
    attrs = dump_dom(page, tmp_path)
    assert attrs.get("data-test-done") == "yes", attrs.get("data-meshcheck-viewer")
    parse = lambda key: np.array([float(v) for v in attrs[key].split(",")])  # noqa: E731
    default, framed = parse("data-test-default"), parse("data-test-framed")
    orbited, zoomed = parse("data-test-orbited"), parse("data-test-zoomed")
    reset = parse("data-test-reset")
    # MC101 frames the hole (the top square, centre (0.5, 0.5, 1)), closer than the model
    assert np.allclose(framed[:3], [0.5, 0.5, 1.0], atol=1e-4)
    distance = lambda c: np.linalg.norm(c[3:] - c[:3])  # noqa: E731
    assert distance(framed) < distance(default)
    # ArrowLeft orbits around the target at the same distance; + comes closer; R resets
    assert np.allclose(orbited[:3], framed[:3]) and not np.allclose(orbited[3:], framed[3:])
    assert math.isclose(distance(orbited), distance(framed), rel_tol=1e-4)
    assert distance(zoomed) < distance(orbited)
    assert np.allclose(reset, default, rtol=1e-4, atol=1e-4)
    assert attrs["data-test-toggle"] == "shown"


def test_folder_page_shows_the_file_the_link_names(tmp_path: Path) -> None:
    paths = [str(FIXTURES / n) for n in ("bowtie.obj", "cube.off", "open_box.obj")]
    page = write_page(tmp_path, paths)
    attrs = dump_dom(page, tmp_path, fragment="#file-2")
    assert attrs.get("data-meshcheck-viewer") == "ready"
    dom = attrs["_dom"]
    section = re.search(r'<section class="file" id="mc-file-2"[^>]*>', dom)
    assert section and "hidden" not in section[0]
    assert len(re.findall(r'<section class="file"[^>]* hidden', dom)) == 2
    # the viewer moved into the chosen file's section and shows open_box's camera target
    file2 = dom[section.start() :]
    assert file2.find('id="mc-viewer"') != -1
    target, _ = camera_of(attrs)
    assert np.allclose(target, [0.5, 0.5, 0.5], atol=1e-4)


def test_without_webgl_the_page_says_so(tmp_path: Path) -> None:
    page = write_page(tmp_path, [str(FIXTURES / "open_box.obj")])
    attrs = dump_dom(page, tmp_path, "--disable-webgl", "--disable-3d-apis")
    assert attrs.get("data-meshcheck-viewer") == "error"
    dom = attrs["_dom"]
    message = re.search(r'<div class="viewer-message" id="mc-message"[^>]*>([^<]*)<', dom)
    assert message and "hidden" not in message[0] and "WebGL" in message[1]
    picture = re.search(r'<img id="mc-fallback"[^>]*>', dom)
    assert picture
    has_raster = os.path.exists(Path(html.__file__).with_name("raster.py"))
    if has_raster:  # the static picture of meshcheck.report.raster is shown instead
        assert 'src="data:image/png;base64,' in picture[0] and "hidden" not in picture[0]
    else:
        assert "No static picture" in message[1]
