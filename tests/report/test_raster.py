"""PNG pictures (meshcheck.report.raster, `meshcheck render`): golden pictures, where the
overlays land, the palette contract, shells, determinism, hostile input, the command line.

Golden pictures (fixtures/golden_png/, made by scripts/make_golden_png.py) are compared by
their decoded pixels, exactly (tolerance 0): the PNG bytes depend on the zlib build (zlib and
zlib-ng compress the same pixels differently), the pixels do not depend on numpy's version,
because every value deciding a pixel comes from correctly rounded element-wise operations (no
BLAS product, no reduction whose order may vary) and the z-buffer keeps the nearest key with
`np.minimum.at`, which no work order changes. Byte equality is tested within one process.
"""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from meshcheck.cli import main
from meshcheck.model import ExitCode
from meshcheck.options import CheckOptions
from meshcheck.report import raster
from meshcheck.report.palette import BACKGROUND, OVERLAY_STYLE, shell_colour
from meshcheck.report.raster import (
    BACK_LABEL,
    CLASS_LABEL,
    FRONT_LABEL,
    VIEWS,
    camera_for,
    decode_png,
    render_picture,
    render_png,
)
from meshcheck.report.view import DefectView, Overlay, defect_view
from scripts.make_golden_png import GOLDEN, golden_name, render_fixture
from tests.conftest import FIXTURES, ROOT, split_runner, write_obj

RED = OVERLAY_STYLE["boundary"][0]


def view_of(name: str) -> DefectView:
    return defect_view(str(FIXTURES / name), CheckOptions())


def red_range(rgb: np.ndarray) -> np.ndarray:
    """The palette's contract: boundary red is R ≥ 170, G ≤ 100, B ≤ 100."""
    r, g, b = (rgb[..., k].astype(int) for k in range(3))
    return (r >= 170) & (g <= 100) & (b <= 100)


# --------------------------------------------------------------------------- golden pictures


@pytest.mark.parametrize("fixture", sorted(GOLDEN))
def test_golden_pictures(fixture: str) -> None:
    width, height, view = GOLDEN[fixture]
    path = ROOT / "fixtures" / "golden_png" / golden_name(fixture, view)
    expected = decode_png(path.read_bytes())
    got = decode_png(render_fixture(fixture, width, height, view))
    assert got.shape == expected.shape == (height, width, 3)
    differing = int((got != expected).any(axis=2).sum())
    assert differing == 0, (
        f"{differing} pixels differ from {path.name}; if the change is meant, run "
        "scripts/make_golden_png.py and review the pictures"
    )


def test_png_is_well_formed_and_round_trips() -> None:
    data = render_png(view_of("fin.obj"), 123, 77)
    assert (
        data[:8] == b"\x89PNG\r\n\x1a\n"
        and data[12:16] == b"IHDR"
        and data.endswith(b"IEND\xaeB`\x82")
    )
    picture = render_picture(view_of("fin.obj"), 123, 77)
    assert np.array_equal(decode_png(data), picture.rgb)


# --------------------------------------------------------------------------- where things land


def test_open_box_hole_projects_where_the_red_loop_is() -> None:
    view = view_of("open_box.obj")  # the unit cube without its top (z = 1) face
    width, height = 800, 600
    picture = render_picture(view, width, height)
    camera = camera_for(view, width, height)
    assert picture.camera == camera
    corners = np.array([[0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], dtype=np.float64)
    x, y, _ = camera.project(corners)
    cx, cy, _ = camera.project(np.array([[0.5, 0.5, 1.0]]))
    centre = (int(cx[0]), int(cy[0]))
    red = red_range(picture.rgb)
    # through the hole one sees the inside of the walls: back faces, not red
    assert picture.label[centre[1], centre[0]] == BACK_LABEL
    assert not red[centre[1], centre[0]]
    # every corner of the hole has red at most 2 px away
    for px, py in zip(x, y, strict=True):
        c, r = int(px), int(py)
        assert red[r - 2 : r + 3, c - 2 : c + 3].any(), (c, r)
    # walking out from the hole's centre in 16 directions meets red before leaving the hole
    reach = float(np.hypot(x - cx[0], y - cy[0]).max()) + 3
    for angle in np.linspace(0, 2 * np.pi, 16, endpoint=False):
        steps = np.arange(0, reach, 0.5)
        cols = (cx[0] + steps * np.cos(angle)).astype(int)
        rows = (cy[0] + steps * np.sin(angle)).astype(int)
        assert red[rows, cols].any(), f"no red loop towards {angle:.2f} rad"
    # and outside the legend, red lies only near the hole's outline (its box ± the brush)
    model = red.copy()
    model[height - 40 :, :] = False
    rows, cols = np.nonzero(model)
    assert cols.min() >= x.min() - 3 and cols.max() <= x.max() + 3
    assert rows.min() >= y.min() - 3 and rows.max() <= y.max() + 3


def test_overlays_on_the_surface_show_and_behind_it_do_not() -> None:
    """The depth test with its bias: a line and a point drawn on the cube's front face show
    (they lie exactly on the surface), the same on the back face do not."""
    cube = view_of("cube.off")  # the unit cube; from "iso" the y = 0 face is seen, y = 1 not
    front = np.array([[[0.2, 0.0, 0.2], [0.8, 0.0, 0.8]]], np.float32)
    back = np.array([[[0.2, 1.0, 0.2], [0.8, 1.0, 0.8]]], np.float32)
    for lines, points, seen in ((front, front[0, :1], True), (back, back[0, :1], False)):
        view = replace(
            cube,
            overlays=(
                Overlay("boundary", "lines", lines, 1),
                Overlay("pinch", "points", points, 1),
            ),
        )
        picture = render_picture(view, 400, 300)
        legend_top = 300 - raster._legend_height(view, 400, 300)
        assert legend_top < 300
        for name in ("boundary", "pinch"):
            on_model = (picture.label[:legend_top] == CLASS_LABEL[name]).sum()
            assert (on_model > 20) if seen else (on_model == 0), (name, seen, on_model)


@pytest.mark.parametrize(
    ("fixture", "name"),
    [("open_box.obj", "boundary"), ("two_cubes_sharing_edge.obj", "nonmanifold")],
)
def test_edges_in_sight_are_drawn_whole(fixture: str, name: str) -> None:
    """An edge in sight lies on the surface (on a crease or the rim): the depth bias lets all
    of it show — as many pixels as the same overlay drawn with no surface at all."""
    view = view_of(fixture)
    with_surface = render_picture(view, 400, 300)
    alone = render_picture(
        replace(view, triangles=view.triangles[:0], shell=view.shell[:0]), 400, 300
    )
    assert with_surface.camera == alone.camera
    drawn = (with_surface.label == CLASS_LABEL[name]).sum()
    assert drawn == (alone.label == CLASS_LABEL[name]).sum() > 100


@pytest.mark.parametrize("direction", list(VIEWS))
def test_no_red_pixel_for_a_closed_cube(direction: str) -> None:
    picture = render_picture(view_of("cube.off"), 320, 240, direction)
    assert not red_range(picture.rgb).any()
    assert (picture.label == FRONT_LABEL).sum() > 1000


@pytest.mark.requires_draco
def test_no_red_pixel_for_any_fixture_without_holes() -> None:
    checked = 0
    for path in sorted(FIXTURES.iterdir()):
        if path.suffix not in {".obj", ".stl", ".off", ".ply", ".3mf", ".glb", ".gltf"}:
            continue
        view = view_of(path.name)
        if view.overlay("boundary") is not None:
            continue
        assert not red_range(render_picture(view, 160, 120).rgb).any(), path.name
        checked += 1
    assert checked > 20


@pytest.mark.parametrize(
    "fixture", ["open_box.obj", "fin.obj", "bowtie.obj", "moebius.obj", "hairline_crack.stl"]
)
def test_palette_contract_every_red_pixel_is_a_boundary_pixel(fixture: str) -> None:
    view = view_of(fixture)
    bare = render_picture(view, 400, 300, overlays=False)
    full = render_picture(view, 400, 300)
    assert bare.camera == full.camera
    assert not red_range(bare.rgb).any(), "the shaded surface reads as red"
    red = red_range(full.rgb)
    boundary = full.label == CLASS_LABEL["boundary"]
    assert red.any()
    assert np.array_equal(red, boundary), "red outside the boundary overlay, or a boundary not red"
    assert (full.rgb[boundary] == RED).all()  # drawn unshaded: the palette's red exactly
    # the overlays change only pixels that carry an overlay label
    changed = (bare.rgb != full.rgb).any(axis=2)
    assert (full.label[changed] >= CLASS_LABEL["boundary"]).all()


def test_each_class_is_drawn_in_its_colour() -> None:
    for fixture, name in [
        ("fin.obj", "nonmanifold"),
        ("bowtie.obj", "pinch"),
        ("flipped_face.obj", "flip"),
        ("interpenetrating_tetrahedra.obj", "crossing"),
    ]:
        picture = render_picture(view_of(fixture), 400, 300)
        mask = picture.label == CLASS_LABEL[name]
        legend_top = 300 - raster._legend_height(view_of(fixture), 400, 300)
        assert mask[:legend_top].sum() > 20, (fixture, name)  # on the model, not only the legend
        assert (picture.rgb[mask] == OVERLAY_STYLE[name][0]).all()


@pytest.mark.parametrize(
    ("fixture", "classes"),
    [
        ("cube.off", set()),
        ("fin.obj", {"boundary", "nonmanifold"}),
        ("bowtie.obj", {"boundary", "pinch"}),
        ("klein_bottle.obj", {"flip", "crossing"}),
    ],
)
def test_legend_lists_only_the_classes_present(fixture: str, classes: set[str]) -> None:
    view = view_of(fixture)
    picture = render_picture(view, 400, 300)
    strip = raster._legend_height(view, 400, 300)
    assert (strip > 0) == bool(classes)
    legend = picture.label[300 - strip :, :200] if strip else picture.label[:0]
    assert {name for name, lab in CLASS_LABEL.items() if (legend == lab).any()} == classes
    assert (legend == raster.LEGEND_TEXT_LABEL).sum() >= 50 * len(classes)
    assert (picture.rgb[picture.label == raster.LEGEND_TEXT_LABEL] == raster.INK).all()


def test_three_shells_three_distinct_colours() -> None:
    view = view_of("mirrored_parts.3mf")
    assert view.n_shells == 3
    picture = render_picture(view, 400, 300)
    shown = picture.triangle >= 0
    shells = view.shell.astype(np.int64)[picture.triangle[shown]]
    rgb = picture.rgb[shown].astype(np.float64)
    assert set(np.unique(shells)) == {0, 1, 2}
    seen: list[set[tuple[int, ...]]] = []
    for s in range(3):
        base = np.array(shell_colour(s), dtype=np.float64)
        mine = rgb[shells == s]
        light = mine.sum(axis=1) / base.sum()
        assert np.abs(mine - base * light[:, None]).max() <= 1.5  # a shade of its own colour
        seen.append({tuple(c) for c in mine.astype(int)})
    assert len({shell_colour(s) for s in range(3)}) == 3
    assert not (seen[0] & seen[1] or seen[0] & seen[2] or seen[1] & seen[2])


def test_back_faces_are_lit_but_darker() -> None:
    """Both sides are drawn; a back face is a darker shade of the same shell colour."""
    view = view_of("open_box.obj")
    picture = render_picture(view, 400, 300, "iso")
    inside = picture.rgb[picture.label == BACK_LABEL].astype(int)
    outside = picture.rgb[picture.label == FRONT_LABEL].astype(int)
    assert inside.size and outside.size
    assert inside.sum(axis=1).max() < outside.sum(axis=1).max()
    assert (inside.sum(axis=1) > sum(BACKGROUND) * 0.2).all()


def test_a_closed_sphere_has_no_cracks() -> None:
    """Pixel centres on shared edges belong to both triangles: no background inside."""
    u, v = np.meshgrid(np.linspace(0, np.pi, 60)[1:-1], np.linspace(0, 2 * np.pi, 121)[:-1])
    ring = np.stack([np.sin(u) * np.cos(v), np.sin(u) * np.sin(v), np.cos(u)], -1)
    points = np.vstack([[0, 0, 1], ring.transpose(1, 0, 2).reshape(-1, 3), [0, 0, -1]])
    n, m = 120, 58
    idx = lambda i, j: 1 + i * n + (j % n)  # noqa: E731
    j = np.arange(n)
    faces = [np.stack([np.zeros(n, int), idx(0, j), idx(0, j + 1)], 1)]
    for i in range(m - 1):
        faces += [np.stack([idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)], 1)]
        faces += [np.stack([idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)], 1)]
    faces += [np.stack([np.full(n, len(points) - 1), idx(m - 1, j + 1), idx(m - 1, j)], 1)]
    tri = np.concatenate(faces)
    view = synthetic_view(points, tri)
    picture = render_picture(view, 300, 300, "top")
    camera = picture.camera
    rows, cols = np.mgrid[0:300, 0:300]
    radius = camera.scale * np.cos(np.pi / 59)  # the inscribed polygon's smallest radius
    inner = np.hypot(cols + 0.5 - camera.cx, rows + 0.5 - camera.cy) < radius - 1.5
    assert inner.sum() > 10_000
    assert (picture.triangle[inner] >= 0).all()


# --------------------------------------------------------------------------- determinism


def test_same_input_same_bytes() -> None:
    first = render_png(view_of("klein_bottle.obj"))
    second = render_png(view_of("klein_bottle.obj"))
    assert first == second


def test_chunk_sizes_do_not_change_the_picture(monkeypatch) -> None:
    view = view_of("klein_bottle.obj")
    reference = render_picture(view, 300, 200)
    monkeypatch.setattr(raster, "_CANDIDATES", 64)
    monkeypatch.setattr(raster, "_TRIANGLE_CHUNK", 7)
    small = render_picture(view, 300, 200)
    assert np.array_equal(reference.rgb, small.rgb)
    assert np.array_equal(reference.triangle, small.triangle)


# --------------------------------------------------------------------------- hostile input


def synthetic_view(points, triangles, overlays=()) -> DefectView:
    triangles = np.asarray(triangles, dtype=np.uint32).reshape(-1, 3)
    return DefectView(
        report=None,  # type: ignore[arg-type]
        points=np.asarray(points, dtype=np.float32).reshape(-1, 3),
        triangles=triangles,
        shell=np.zeros(triangles.shape[0], dtype=np.uint32),
        n_shells=1,
        full_triangles=triangles.shape[0],
        overlays=tuple(overlays),
    )


def test_non_finite_coordinates_do_not_crash(tmp_path: Path) -> None:
    path = tmp_path / "nan.obj"
    path.write_text(
        "v 0 0 0\nv 1 0 0\nv nan 1 0\nv 0 0 inf\nv 0 1 -inf\nv 1 1 1\n"
        "f 1 2 3\nf 1 2 4\nf 1 3 4\nf 1 2 6\nf 2 5 6\n"
    )
    picture = render_picture(defect_view(str(path), CheckOptions()), 200, 150)
    assert picture.rgb.shape == (150, 200, 3)
    assert (picture.triangle >= 0).any()  # the finite triangles are drawn
    nan = np.float32("nan")
    inf = np.float32("inf")
    lines = np.array([[[0, 0, 0], [nan, 0, 0]], [[0, 0, 0], [1, 1, 1]]], np.float32)
    faces = np.array([[[0, 0, 0], [inf, 0, 0], [0, 1, 0]]], np.float32)
    points = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [nan, nan, nan], [inf, -inf, 0]]
    view = synthetic_view(
        points,
        [[0, 1, 2], [0, 3, 1], [4, 1, 2]],
        [
            Overlay("boundary", "lines", lines, 2),
            Overlay("pinch", "points", np.array([[nan, 0, 0], [0, 0, 0]], np.float32), 2),
            Overlay("flip", "triangles", faces, 1),
        ],
    )
    data = render_png(view, 64, 48)
    assert decode_png(data).shape == (48, 64, 3)
    all_bad = synthetic_view([[nan, 0, 0], [inf, 0, 0], [0, -inf, 0]], [[0, 1, 2]])
    assert (decode_png(render_png(all_bad, 40, 30)) == BACKGROUND).all()


def test_degenerate_views_render() -> None:
    """No triangles; one point; a flat model seen edge-on; huge and tiny coordinates."""
    empty = synthetic_view(np.zeros((0, 3)), np.zeros((0, 3)))
    assert (render_picture(empty, 50, 40).rgb == BACKGROUND).all()
    point = synthetic_view([[1, 1, 1]] * 3, [[0, 1, 2]])
    assert render_picture(point, 50, 40).rgb.shape == (40, 50, 3)
    flat = view_of("bowtie.obj")  # lies in z = 0: from the front it is a line
    render_picture(flat, 100, 80, "front")
    huge = synthetic_view([[-3e38, 0, 0], [3e38, 0, 0], [0, 3e38, 0]], [[0, 1, 2]])
    assert (render_picture(huge, 60, 40).triangle >= 0).any()
    tiny = synthetic_view([[0, 0, 0], [1e-30, 0, 0], [0, 1e-30, 0]], [[0, 1, 2]])
    render_picture(tiny, 60, 40)
    # a triangle far larger than the picture is clipped, not tiled to its full size
    big = synthetic_view([[-1e6, -1e6, 0], [1e6, -1e6, 0], [0, 1e6, 0], [0, 0, 0]], [[0, 1, 2]])
    big = replace(big, points=big.points[:3])
    assert render_picture(big, 60, 40).rgb.shape == (40, 60, 3)


def test_lines_reaching_far_outside_are_clipped_straight() -> None:
    """A segment from far off one side to far off the other crosses the picture as the same
    straight line; a segment entirely outside draws nothing."""
    cube = view_of("cube.off")
    through = np.array([[[-1e6, -1e6, -1e6], [1e6, 1e6, 1e6]]], np.float32)  # the diagonal
    outside = np.array([[[50.0, 0.0, 0.0], [60.0, 0.0, 0.0]]], np.float32)
    lines = np.concatenate([through, outside])
    view = replace(cube, overlays=(Overlay("nonmanifold", "lines", lines, 2),))
    camera = camera_for(view_of("cube.off"), 400, 300)  # framing the cube, not the lines
    picture = render_picture(replace(view, triangles=view.triangles[:0]), camera=camera)
    rows, cols = np.nonzero(picture.label[:-40] == CLASS_LABEL["nonmanifold"])
    x, y, _ = camera.project(np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]]))
    direction = np.array([x[1] - x[0], y[1] - y[0]])
    direction /= np.hypot(*direction)
    distance = np.abs((cols + 0.5 - x[0]) * direction[1] - (rows + 0.5 - y[0]) * direction[0])
    assert rows.size > 300 and distance.max() <= 2.5


def test_unknown_view_is_refused() -> None:
    with pytest.raises(ValueError):
        render_png(view_of("cube.off"), 50, 40, "sideways")
    with pytest.raises(ValueError):
        render_png(view_of("cube.off"), 50, 40, (0.0, 0.0, 0.0))
    assert render_png(view_of("cube.off"), 50, 40, (1.0, 2.0, 3.0))[:4] == b"\x89PNG"


# --------------------------------------------------------------------------- command line


def run(*args: str):
    return split_runner().invoke(main, list(args))


def test_render_writes_a_png_and_leaves_the_input_alone(tmp_path: Path) -> None:
    source = tmp_path / "box.obj"
    source.write_bytes((FIXTURES / "open_box.obj").read_bytes())
    before = source.read_bytes()
    target = tmp_path / "box.png"
    result = run("render", str(source), "-o", str(target), "--width", "320", "--height", "200")
    assert result.exit_code == ExitCode.OK, result.output
    assert decode_png(target.read_bytes()).shape == (200, 320, 3)
    assert target.read_bytes() == render_png(defect_view(str(source), CheckOptions()), 320, 200)
    assert source.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["box.obj", "box.png"]  # no partials


def test_render_replaces_an_existing_picture(tmp_path: Path) -> None:
    target = tmp_path / "out.png"
    target.write_bytes(b"old")
    result = run("render", str(FIXTURES / "cube.off"), "-o", str(target), "--view", "top")
    assert result.exit_code == 0
    expected = render_png(view_of("cube.off"), 800, 600, "top")
    assert target.read_bytes() == expected
    assert os.listdir(tmp_path) == ["out.png"]


def test_render_to_stdout() -> None:
    result = run("render", str(FIXTURES / "fin.obj"), "-o", "-", "--width", "64", "--height", "48")
    assert result.exit_code == 0
    assert result.stdout_bytes == render_png(view_of("fin.obj"), 64, 48)


def test_render_refuses_to_write_over_its_input(tmp_path: Path) -> None:
    source = write_obj(tmp_path / "t.obj", np.eye(3), np.array([[0, 1, 2]]))
    before = source.read_bytes()
    link = tmp_path / "link.obj"
    link.symlink_to(source)
    for target in (source, link):
        result = run("render", str(source), "-o", str(target))
        assert result.exit_code == ExitCode.USAGE
        assert "never writes over input" in result.stderr
        assert source.read_bytes() == before


def test_render_unreadable_input_is_a_coded_error(tmp_path: Path) -> None:
    bad = tmp_path / "bad.stl"
    bad.write_bytes(b"garbage")
    target = tmp_path / "bad.png"
    result = run("render", str(bad), "-o", str(target))
    assert result.exit_code == ExitCode.FINDINGS
    assert "MC013" in result.stderr and "bad.stl" in result.stderr
    assert "unreadable" in result.stderr and result.stdout == ""
    assert not target.exists()
    text = tmp_path / "notes.txt"
    text.write_text("hello")
    result = run("render", str(text), "-o", str(target))
    assert result.exit_code == ExitCode.FINDINGS and "MC007" in result.stderr
    assert not target.exists()


def test_render_usage_errors(tmp_path: Path) -> None:
    missing = run("render", str(tmp_path / "nope.stl"), "-o", str(tmp_path / "x.png"))
    assert missing.exit_code == ExitCode.USAGE
    no_output = run("render", str(FIXTURES / "cube.off"))
    assert no_output.exit_code == ExitCode.USAGE
    folder = run("render", str(FIXTURES / "cube.off"), "-o", str(tmp_path))
    assert folder.exit_code == ExitCode.USAGE
    view = run("render", str(FIXTURES / "cube.off"), "-o", "-", "--view", "sideways")
    assert view.exit_code == ExitCode.USAGE
    size = run("render", str(FIXTURES / "cube.off"), "-o", "-", "--width", "0")
    assert size.exit_code == ExitCode.USAGE
    gone = run("render", str(FIXTURES / "cube.off"), "-o", str(tmp_path / "no" / "x.png"))
    assert gone.exit_code == ExitCode.USAGE and "cannot write" in gone.stderr


def test_render_view_names_match_the_rasterizer() -> None:
    from meshcheck.cli.render import VIEW_NAMES

    assert tuple(VIEWS) == VIEW_NAMES


def test_render_is_listed_in_help() -> None:
    result = CliRunner().invoke(main, ["--help"])
    assert "render" in result.output


def test_triangulation_dependent_crossings_are_drawn_with_the_crossings() -> None:
    # twisted_slab's only crossings depend on how its non-planar quads are split (MC505, no
    # MC504): their faces are still drawn, and MC505's code frames them
    from meshcheck.options import CheckOptions
    from meshcheck.report.view import OVERLAY_CODES, defect_view

    view = defect_view(str(FIXTURES / "twisted_slab.obj"), CheckOptions())
    codes = {f.code for f in view.report.findings}
    assert "MC505" in codes and "MC504" not in codes
    crossing = next(o for o in view.overlays if o.name == "crossing")
    assert crossing.found > 0
    assert "MC505" in OVERLAY_CODES["crossing"]


@pytest.mark.parametrize(
    ("fixture", "name", "direction", "found"),
    [("thin_plate.stl", "thin", "front", 12), ("t_overhang.stl", "overhang", "bottom", 4)],
)
def test_print_readiness_is_drawn_when_a_printer_is_given(
    fixture: str, name: str, direction: str, found: int
) -> None:
    """Faces on walls below the minimum wall (MC601) and overhangs (MC602) are overlay classes
    of their own, drawn in their colour, in the legend — only with a printer profile."""
    from meshcheck.report.view import OVERLAY_CODES

    plain = defect_view(str(FIXTURES / fixture), CheckOptions())
    assert name not in {o.name for o in plain.overlays}
    view = defect_view(str(FIXTURES / fixture), CheckOptions(printer="fdm-0.4"))
    overlay = next(o for o in view.overlays if o.name == name)
    assert overlay.found == found and overlay.kind == "triangles"
    assert {"thin": "MC601", "overhang": "MC602"}[name] in OVERLAY_CODES[name]
    picture = render_picture(view, 400, 300, direction)
    mask = picture.label == CLASS_LABEL[name]
    legend_top = 300 - raster._legend_height(view, 400, 300)
    assert mask[:legend_top].sum() > 20  # on the model, not only the legend
    assert mask[legend_top:].any()  # and in the legend
    colour = OVERLAY_STYLE[name][0]
    model, legend = picture.rgb[:legend_top][mask[:legend_top]], picture.rgb[legend_top:]
    if name == "overhang":
        assert (picture.rgb[mask] == colour).all()
    else:  # thin walls in the shade of their thickness: the plate's 0.5 of 0.8 mm is 0.625,
        # the third of four steps from 40 % to all of the colour: 80 %
        assert (model == np.floor(np.array(colour) * 0.8 + 0.5)).all()
        shades = {tuple(c) for c in legend[mask[legend_top:]]}
        assert shades == {tuple(np.floor(np.array(colour) * f + 0.5)) for f in (0.4, 0.6, 0.8, 1)}
