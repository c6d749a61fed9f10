"""PNG pictures of a model and its defects: a numpy z-buffer rasterizer, headless, no GPU.

`render_png(view)` draws a `DefectView` (meshcheck.report.view) with an orthographic camera
that frames the model (`view.bounds()`, fitted tightly along the view): flat-shaded triangles
(a head light plus ambient, both sides lit, back faces darker) in their shell's colour, then
the defect overlays with a depth test and a small bias, so an edge lying on the surface shows
and one behind the model does not, and a legend of the classes present. Colours and marks are
those of `meshcheck.report.palette`; the overlays are drawn unshaded, so the boundary red stays
the saturated red of the contract.

How it stays fast without a Python loop per triangle or pixel: triangles are grouped by the
size of their pixel bounding box (powers of two up to 32 in x and in y); a group's boxes are cut
into tiles of that size and every tile is tested against all its pixel centres at once, in
chunks of bounded size. Each covered pixel proposes a 64-bit key, quantized depth above the
triangle number, and `np.minimum.at` keeps the nearest (the lower triangle number on a tie),
so the result does not depend on the order the work is done in.

Determinism: only correctly rounded element-wise numpy operations decide a pixel (no BLAS
products, no reductions whose order could vary), so the same view gives the same pixels on any
numpy; the PNG is encoded here (zlib + struct, no time stamp), so the same pixels give the same
bytes with the same zlib. Non-finite coordinates drop their triangles and overlay elements.

Up is +Z, as in 3D printing; a format whose own up is another axis says so by an `UP_AXIS`
in its module (glTF: "y"), and its pictures turn that axis up (`up_axis`): the camera is
turned, not the model, so the view keeps the file's coordinates and the analysis is untouched.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from meshcheck.report.palette import BACKGROUND, OVERLAY_STYLE, shell_colour
from meshcheck.report.view import OVERLAY_CODES, DefectView

#: camera directions: (from the model towards the camera, screen up); z is up, as in 3D printing
VIEWS: dict[str, tuple[tuple[float, float, float], tuple[float, float, float]]] = {
    "iso": ((1.0, -1.3, 0.9), (0.0, 0.0, 1.0)),
    "front": ((0.0, -1.0, 0.0), (0.0, 0.0, 1.0)),
    "back": ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
    "left": ((-1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    "right": ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    "top": ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0)),
    "bottom": ((0.0, 0.0, -1.0), (0.0, -1.0, 0.0)),
}

#: pixel labels of a Picture: what each pixel shows (legend pixels carry their class's label)
BACKGROUND_LABEL, FRONT_LABEL, BACK_LABEL = 0, 1, 2
CLASS_LABEL: dict[str, int] = {name: 3 + k for k, name in enumerate(OVERLAY_CODES)}
LEGEND_TEXT_LABEL = 3 + len(OVERLAY_CODES)  # after every class's label

#: neutral ink of the legend text (not a class colour: grey, far from every palette colour)
INK = (60, 60, 60)

AMBIENT, DIFFUSE, BACK_SHADE = 0.45, 0.55, 0.78
MARGIN = 0.06  # of the picture's smaller side, around the model
LINE_RADIUS = 1  # overlay lines are a (2r+1)-pixel square brush: 3 px wide
DIAMOND_RADIUS = 7
DEPTH_BIAS = 0.003  # of the model's depth range, plus DEPTH_BIAS_PX pixels' worth
DEPTH_BIAS_PX = 2.0

#: faces under lines under points; the boundary red over the dashed orange
_DRAW_ORDER = (
    "changed", "overhang", "thin", "flip", "crossing", "nonmanifold", "boundary", "pinch",
)  # fmt: skip
_EMPTY = np.iinfo(np.int64).max
_DEPTH_STEPS = (1 << 31) - 1
_TILES = (1, 2, 4, 8, 16, 32)
_CANDIDATES = 1 << 21  # pixel candidates tested at once (bounds the working memory)
_TRIANGLE_CHUNK = 1 << 18  # triangles projected and binned at once
_EDGE_TOLERANCE = 1e-6  # pixels: a centre on a shared edge is covered by both triangles


@dataclass(frozen=True)
class Camera:
    """An orthographic camera: world → pixel (x right, y down) and depth t in [0, 1] (0 near)."""

    width: int
    height: int
    right: tuple[float, float, float]
    up: tuple[float, float, float]
    towards: tuple[float, float, float]  # from the model to the camera
    centre: tuple[float, float, float]  # world point at the picture position (cx, cy)
    cx: float
    cy: float
    scale: float  # pixels per world unit
    near: float
    depth_range: float

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x, y, t) float64 arrays of (n, 3) points; non-finite points give non-finite x."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        r, u, e = self.right, self.up, self.towards
        with np.errstate(all="ignore"):  # inf - inf, inf * 0: non-finite results, dropped later
            q0, q1, q2 = (p[:, k] - self.centre[k] for k in range(3))
            x = self.cx + self.scale * (q0 * r[0] + q1 * r[1] + q2 * r[2])
            y = self.cy - self.scale * (q0 * u[0] + q1 * u[1] + q2 * u[2])
            distance = -(q0 * e[0] + q1 * e[1] + q2 * e[2])
            return x, y, (distance - self.near) / self.depth_range

    @property
    def bias(self) -> float:
        """The depth margin (in t) by which an overlay may lie behind the surface and show."""
        return DEPTH_BIAS + DEPTH_BIAS_PX / (self.scale * self.depth_range)


@dataclass(frozen=True)
class Picture:
    """A rendered picture: `rgb` (H, W, 3) uint8, `label` (H, W) uint8 (see *_LABEL),
    `triangle` (H, W) int64 display triangle shown (-1: none) and the camera used."""

    rgb: np.ndarray
    label: np.ndarray
    triangle: np.ndarray
    camera: Camera


def up_axis(view: DefectView) -> str:
    """The axis the file's format calls up ("z", or "y" for glTF): its module's `UP_AXIS`."""
    from meshcheck.io.registry import BY_NAME

    fmt = BY_NAME.get(getattr(view.report, "format", None) or "")
    return str(getattr(fmt.module, "UP_AXIS", "z")) if fmt is not None else "z"


def to_z_up(coordinates: np.ndarray, axis: str) -> np.ndarray:
    """`coordinates` (…, 3) of a file whose up is `axis`, turned so that axis points along +Z
    (for "y": +90° about X, (x, y, z) → (x, −z, y), the turn that stands a glTF scene up with
    its front, +Z, towards the front view). Exact: a signed permutation, no rounding."""
    if axis == "z":
        return coordinates
    if axis != "y":
        raise ValueError(f"unknown up axis {axis!r}")
    c = np.asarray(coordinates)
    return np.stack([c[..., 0], -c[..., 2], c[..., 1]], axis=-1)


def _from_z_up(vector: np.ndarray, axis: str) -> np.ndarray:
    """The inverse of `to_z_up` for one vector: a camera direction of the Z-up picture in the
    file's own coordinates."""
    if axis == "z":
        return vector
    return np.array([vector[0], vector[2], -vector[1]], dtype=np.float64)


def camera_for(
    view: DefectView,
    width: int = 800,
    height: int = 600,
    direction: str | Sequence[float] = "iso",
) -> Camera:
    """The camera `render_png` uses: `direction` a VIEWS name or a vector towards the camera;
    the model's box fills the picture less a margin and the legend's strip at the bottom.
    The directions are those of the Z-up picture; for a Y-up format (`up_axis`) they are
    turned into the file's coordinates, so the file's up is drawn up."""
    towards, up_hint = _direction(direction)
    axis = up_axis(view)
    towards, up_hint = _from_z_up(towards, axis), _from_z_up(up_hint, axis)
    right = np.cross(up_hint, towards)
    right = right / np.sqrt(right[0] ** 2 + right[1] ** 2 + right[2] ** 2)
    up = np.cross(towards, right)
    low, high = _box(view)
    box_centre = (low + high) / 2.0
    spans = _spans_along(view, box_centre, (right, up, towards))
    (x_low, x_high), (y_low, y_high), (d_low, d_high) = spans
    centre = box_centre + right * ((x_low + x_high) / 2.0) + up * ((y_low + y_high) / 2.0)
    half_x, half_y = (x_high - x_low) / 2.0, (y_high - y_low) / 2.0
    legend = _legend_height(view, width, height)
    margin = MARGIN * min(width, height - legend)
    room_x, room_y = max(width / 2.0 - margin, 1.0), max((height - legend) / 2.0 - margin, 1.0)
    fits = [room / half for room, half in ((room_x, half_x), (room_y, half_y)) if half > 0]
    scale = min(fits) if fits else 1.0
    if not np.isfinite(scale) or scale <= 0:
        scale = 1.0
    near, far = -d_high, -d_low  # the centre moved across the view only: depths keep
    depth_range = far - near if far > near else 1.0
    if not np.isfinite(depth_range):
        depth_range = 1.0
    return Camera(
        width=width,
        height=height,
        right=_triple(right),
        up=_triple(up),
        towards=_triple(towards),
        centre=_triple(centre),
        cx=width / 2.0,
        cy=(height - legend) / 2.0,
        scale=scale,
        near=near,
        depth_range=depth_range,
    )


def _finite_chunks(view: DefectView) -> Iterator[np.ndarray]:
    """The finite points of the model and its overlays, float64, in bounded chunks."""
    for part in [view.points] + [o.coordinates for o in view.overlays]:
        flat = np.asarray(part).reshape(-1, 3)
        for start in range(0, flat.shape[0], _TRIANGLE_CHUNK):
            p = flat[start : start + _TRIANGLE_CHUNK].astype(np.float64)
            p = p[_finite_rows(p)]
            if p.shape[0]:
                yield p


def _box(view: DefectView) -> tuple[np.ndarray, np.ndarray]:
    """`view.bounds()` (the same box) without concatenating millions of overlay points."""
    low, high = np.full(3, np.inf), np.full(3, -np.inf)
    for p in _finite_chunks(view):
        low, high = np.minimum(low, p.min(axis=0)), np.maximum(high, p.max(axis=0))
    if not (low <= high).all():
        return np.zeros(3), np.zeros(3)
    return low, high


def _spans_along(
    view: DefectView, origin: np.ndarray, axes: tuple[np.ndarray, ...]
) -> list[tuple[float, float]]:
    """(low, high) of the model's finite points (and overlays) along each axis, from
    `origin`; (0, 0) when there is none. Min and max are exact, so no order matters."""
    spans = [(np.inf, -np.inf)] * len(axes)
    for chunk in _finite_chunks(view):
        p = chunk - origin
        for k, v in enumerate(axes):
            along = p[:, 0] * v[0] + p[:, 1] * v[1] + p[:, 2] * v[2]
            low, high = spans[k]
            spans[k] = (min(low, float(along.min())), max(high, float(along.max())))
    return [(low, high) if low <= high else (0.0, 0.0) for low, high in spans]


def _triple(vector: np.ndarray) -> tuple[float, float, float]:
    return (float(vector[0]), float(vector[1]), float(vector[2]))


def _direction(direction: str | Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(direction, str):
        if direction not in VIEWS:
            raise ValueError(f"unknown view {direction!r} (use {', '.join(VIEWS)})")
        towards_, up_ = VIEWS[direction]
        towards, up = np.array(towards_, np.float64), np.array(up_, np.float64)
    else:
        towards = np.asarray(direction, dtype=np.float64).reshape(3)
        up = np.array([0.0, 0.0, 1.0])
    length = np.sqrt(towards[0] ** 2 + towards[1] ** 2 + towards[2] ** 2)
    if not np.isfinite(length) or length == 0:
        raise ValueError("the view direction must be a finite, non-zero vector")
    towards = towards / length
    side = np.cross(up, towards)
    if np.sqrt(side[0] ** 2 + side[1] ** 2 + side[2] ** 2) < 1e-6:  # looking along z
        up = np.array([0.0, 1.0, 0.0]) if towards[2] > 0 else np.array([0.0, -1.0, 0.0])
    return towards, up


def render_png(
    view: DefectView,
    width: int = 800,
    height: int = 600,
    direction: str | Sequence[float] = "iso",
) -> bytes:
    """The view as PNG bytes (RGB, 8 bits): same view and arguments, same bytes."""
    return encode_png(render_picture(view, width, height, direction).rgb)


def render_picture(
    view: DefectView,
    width: int = 800,
    height: int = 600,
    direction: str | Sequence[float] = "iso",
    overlays: bool = True,
    camera: Camera | None = None,
) -> Picture:
    """The view drawn into arrays; `overlays=False` leaves out the defect overlays and the
    legend but keeps the same camera (to compare a picture with and without them). A given
    `camera` replaces the one `camera_for` would make (its size wins over width/height)."""
    if camera is None:
        if width < 1 or height < 1:
            raise ValueError("the picture needs at least one pixel")
        camera = camera_for(view, width, height, direction)
    with np.errstate(all="ignore"):  # non-finite input is dropped, never warned about
        return _render(view, camera, overlays)


def _render(view: DefectView, camera: Camera, overlays: bool) -> Picture:
    width, height = camera.width, camera.height
    n_pixels = width * height
    x, y, t = camera.project(view.points)
    triangles = np.asarray(view.triangles, dtype=np.int64).reshape(-1, 3)
    keys = np.full(n_pixels, _EMPTY, dtype=np.int64)
    for start in range(0, triangles.shape[0], _TRIANGLE_CHUNK):
        chunk = triangles[start : start + _TRIANGLE_CHUNK]
        _rasterize(x[chunk], y[chunk], t[chunk], start, camera, keys)
    covered = keys != _EMPTY
    shown = np.where(covered, keys & 0xFFFFFFFF, -1)
    surface_t = np.where(covered, (keys >> 32) / _DEPTH_STEPS, np.inf)
    rgb = np.empty((n_pixels, 3), dtype=np.uint8)
    rgb[:] = BACKGROUND
    label = np.zeros(n_pixels, dtype=np.uint8)
    pixels = np.flatnonzero(covered)
    if pixels.size:
        colour, front = _shade(view, shown[pixels], camera)
        rgb[pixels] = colour
        label[pixels] = np.where(front, FRONT_LABEL, BACK_LABEL)
    if overlays:
        canvas = _Canvas(rgb, label, width, height)
        for overlay in sorted(view.overlays, key=lambda o: _DRAW_ORDER.index(o.name)):
            _draw_overlay(
                canvas, overlay.name, overlay.coordinates, camera, surface_t, overlay.shade
            )
        _draw_legend(canvas, view)
        canvas.finish()
    return Picture(
        rgb=rgb.reshape(height, width, 3),
        label=label.reshape(height, width),
        triangle=shown.reshape(height, width),
        camera=camera,
    )


def without_overlays(view: DefectView) -> DefectView:
    """The same view with no defect overlays (its camera frames the same box only if the
    overlays lie inside the model's, which they do for every overlay `defect_view` makes)."""
    return replace(view, overlays=())


# --------------------------------------------------------------------------- rasterization


def _rasterize(
    x: np.ndarray, y: np.ndarray, t: np.ndarray, first_id: int, camera: Camera, keys: np.ndarray
) -> None:
    """Fold triangles (x, y, t of shape (n, 3), numbered from `first_id`) into `keys`."""
    width, height = camera.width, camera.height
    finite = _finite_rows(x) & _finite_rows(y) & _finite_rows(t)
    x, y, t = (np.where(finite[:, None], a, 0.0) for a in (x, y, t))
    x0, x1, x2 = x[:, 0], x[:, 1], x[:, 2]
    y0, y1, y2 = y[:, 0], y[:, 1], y[:, 2]
    area = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)
    # pixel (c, r) has its centre at (c + 0.5, r + 0.5)
    c_low = np.ceil(np.clip(_row_min(x), -2.0, width + 2.0) - 0.5)
    c_high = np.floor(np.clip(_row_max(x), -2.0, width + 2.0) - 0.5)
    r_low = np.ceil(np.clip(_row_min(y), -2.0, height + 2.0) - 0.5)
    r_high = np.floor(np.clip(_row_max(y), -2.0, height + 2.0) - 0.5)
    c_low, r_low = np.maximum(c_low, 0).astype(np.int64), np.maximum(r_low, 0).astype(np.int64)
    c_high = np.minimum(c_high, width - 1).astype(np.int64)
    r_high = np.minimum(r_high, height - 1).astype(np.int64)
    alive = finite & (area != 0) & (c_high >= c_low) & (r_high >= r_low)
    ids = np.flatnonzero(alive)
    if not ids.size:
        return
    sign = np.where(area[ids] > 0, 1.0, -1.0)
    # edge i (opposite vertex i) as a signed distance in pixels: a*px + b*py + c >= 0 inside
    edges = []
    for (ax, ay), (bx, by) in (((x1, y1), (x2, y2)), ((x2, y2), (x0, y0)), ((x0, y0), (x1, y1))):
        dx, dy = bx[ids] - ax[ids], by[ids] - ay[ids]
        length = np.sqrt(dx * dx + dy * dy)
        length = np.where(length > 0, length, 1.0)
        a, b = -dy * sign / length, dx * sign / length
        edges.append((a, b, -(a * ax[ids] + b * ay[ids])))
    # depth plane t = at*px + bt*py + ct, clamped to the triangle's own range
    ta, tb, tc = t[ids, 0], t[ids, 1], t[ids, 2]
    ar = area[ids]
    xa, ya = x0[ids], y0[ids]
    grad_x = ((tb - ta) * (y2[ids] - ya) - (tc - ta) * (y1[ids] - ya)) / ar
    grad_y = ((tc - ta) * (x1[ids] - xa) - (tb - ta) * (x2[ids] - xa)) / ar
    plane = (grad_x, grad_y, ta - grad_x * xa - grad_y * ya)
    t_low, t_high = _row_min(t[ids]), _row_max(t[ids])
    box = (c_low[ids], c_high[ids], r_low[ids], r_high[ids])
    tile_x = np.minimum(np.searchsorted(_TILES, box[1] - box[0] + 1), len(_TILES) - 1)
    tile_y = np.minimum(np.searchsorted(_TILES, box[3] - box[2] + 1), len(_TILES) - 1)
    bucket = tile_x * len(_TILES) + tile_y
    for b in np.unique(bucket):
        members = np.flatnonzero(bucket == b)
        size_x, size_y = _TILES[int(b) // len(_TILES)], _TILES[int(b) % len(_TILES)]
        for rows, origin_x, origin_y in _tiles(members, box, size_x, size_y):
            offset_x = np.tile(np.arange(size_x), size_y)[None, :]
            offset_y = np.repeat(np.arange(size_y), size_x)[None, :]
            px = origin_x[:, None] + offset_x
            py = origin_y[:, None] + offset_y
            inside = (px <= box[1][rows, None]) & (py <= box[3][rows, None])
            fx, fy = px + 0.5, py + 0.5
            for a, b_, c in edges:
                inside &= a[rows, None] * fx + b_[rows, None] * fy + c[rows, None] >= (
                    -_EDGE_TOLERANCE
                )
            depth = plane[0][rows, None] * fx + plane[1][rows, None] * fy + plane[2][rows, None]
            depth = np.clip(depth, t_low[rows, None], t_high[rows, None])
            steps = (np.clip(depth, 0.0, 1.0) * _DEPTH_STEPS).astype(np.int64)
            key = (steps << 32) | (ids[rows] + first_id)[:, None]
            np.minimum.at(keys, (py * width + px)[inside], key[inside])


def _finite_rows(a: np.ndarray) -> np.ndarray:
    """Rows of a narrow (n, k) array whose values are all finite (column by column: numpy's
    reductions along a short last axis are slow)."""
    finite = np.isfinite(a[:, 0])
    for k in range(1, a.shape[1]):
        finite &= np.isfinite(a[:, k])
    return finite


def _row_min(a: np.ndarray) -> np.ndarray:
    return np.minimum(np.minimum(a[:, 0], a[:, 1]), a[:, 2])


def _row_max(a: np.ndarray) -> np.ndarray:
    return np.maximum(np.maximum(a[:, 0], a[:, 1]), a[:, 2])


def _tiles(
    members: np.ndarray, box: tuple[np.ndarray, ...], size_x: int, size_y: int
) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(triangle rows, tile origin x, tile origin y) covering the members' boxes with
    size_x × size_y tiles, in chunks of at most _CANDIDATES pixel candidates."""
    c_low, c_high, r_low, r_high = (v[members] for v in box)
    across = (c_high - c_low) // size_x + 1
    down = (r_high - r_low) // size_y + 1
    count = across * down
    for part in _spans(count, max(1, _CANDIDATES // (size_x * size_y))):
        sel = np.arange(part.start, part.stop)
        rep = np.repeat(sel, count[sel])
        starts = np.cumsum(count[sel]) - count[sel]
        within = np.arange(rep.size) - np.repeat(starts, count[sel])
        origin_x = c_low[rep] + (within % across[rep]) * size_x
        origin_y = r_low[rep] + (within // across[rep]) * size_y
        yield members[rep], origin_x, origin_y


def _spans(counts: np.ndarray, budget: int) -> Iterator[slice]:
    """Consecutive runs of items whose counts add up to at most `budget` (one item if it
    alone is over): the chunks that bound the working memory."""
    ends = np.cumsum(counts)
    first = 0
    while first < counts.size:
        done = int(ends[first - 1]) if first else 0
        last = max(int(np.searchsorted(ends, done + budget, side="right")), first + 1)
        yield slice(first, last)
        first = last


# --------------------------------------------------------------------------- shading


def _shade(view: DefectView, shown: np.ndarray, camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """(RGB uint8 (n, 3), front-facing bool (n,)) of pixels showing display triangles `shown`:
    the shell's colour times ambient + diffuse·|cos| of a light at the camera."""
    corners = np.asarray(view.points, dtype=np.float64)[
        np.asarray(view.triangles, dtype=np.int64)[shown]
    ]
    u = corners[:, 1] - corners[:, 0]
    v = corners[:, 2] - corners[:, 0]
    n0 = u[:, 1] * v[:, 2] - u[:, 2] * v[:, 1]
    n1 = u[:, 2] * v[:, 0] - u[:, 0] * v[:, 2]
    n2 = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
    length = np.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    e = camera.towards
    facing = n0 * e[0] + n1 * e[1] + n2 * e[2]
    cosine = np.where(length > 0, np.abs(facing) / np.where(length > 0, length, 1.0), 0.0)
    cosine = np.where(np.isfinite(cosine), np.minimum(cosine, 1.0), 0.0)
    front = facing >= 0
    light = (AMBIENT + DIFFUSE * cosine) * np.where(front, 1.0, BACK_SHADE)
    shells = np.asarray(view.shell, dtype=np.int64)[shown]
    table = np.array([shell_colour(s) for s in range(max(int(view.n_shells), 1))], np.float64)
    base = table[shells % table.shape[0]]
    return np.floor(base * light[:, None] + 0.5).astype(np.uint8), front


# --------------------------------------------------------------------------- overlays


@dataclass
class _Canvas:
    rgb: np.ndarray  # (H*W, 3)
    label: np.ndarray  # (H*W,)
    width: int
    height: int
    colours: dict[int, tuple[int, int, int]] = field(default_factory=dict)
    #: pixels painted a colour of their own (a shade of their label's), and that colour
    own: np.ndarray | None = None
    own_rgb: np.ndarray | None = None

    def paint(
        self,
        cols: np.ndarray,
        rows: np.ndarray,
        colour: tuple[int, int, int],
        lab: int,
        shades: np.ndarray | None = None,
    ) -> None:
        """Label the pixels (later paint wins); `finish` gives them their colours: the
        label's, or with `shades` ((n, 3) uint8, one per pixel) each pixel its own."""
        keep = (cols >= 0) & (cols < self.width) & (rows >= 0) & (rows < self.height)
        at = rows[keep] * self.width + cols[keep]
        self.label[at] = lab
        self.colours[lab] = colour
        if shades is not None:
            if self.own is None:
                self.own = np.zeros(self.label.shape[0], dtype=bool)
                self.own_rgb = np.zeros((self.label.shape[0], 3), dtype=np.uint8)
            self.own[at] = True
            self.own_rgb[at] = shades[keep]  # type: ignore[index]
        elif self.own is not None:
            self.own[at] = False

    def finish(self) -> None:
        """Colour every painted pixel by its final label (one pass per label, not per
        paint), then the shaded pixels by their own colours."""
        for lab, colour in sorted(self.colours.items()):
            self.rgb[self.label == lab] = colour
        if self.own is not None and self.own_rgb is not None:
            self.rgb[self.own] = self.own_rgb[self.own]


def _draw_overlay(
    canvas: _Canvas,
    name: str,
    coordinates: np.ndarray,
    camera: Camera,
    surface_t: np.ndarray,
    shade: np.ndarray | None = None,
) -> None:
    colour = OVERLAY_STYLE[name][0]
    lab = CLASS_LABEL[name]
    coords = np.asarray(coordinates, dtype=np.float64)
    if not coords.size:
        return
    if name in ("boundary", "nonmanifold"):
        _draw_lines(canvas, coords.reshape(-1, 2, 3), camera, surface_t, colour, lab, name)
    elif name == "pinch":
        _draw_points(canvas, coords.reshape(-1, 3), camera, surface_t, colour, lab)
    else:
        faces = coords.reshape(-1, 3, 3)
        _draw_faces(canvas, faces, camera, surface_t, colour, lab, name, shade)


def _visible(
    camera: Camera, surface_t: np.ndarray, cols: np.ndarray, rows: np.ndarray, t: np.ndarray
) -> np.ndarray:
    inside = (cols >= 0) & (cols < camera.width) & (rows >= 0) & (rows < camera.height)
    at = np.where(inside, rows * camera.width + cols, 0)
    return inside & (t <= surface_t[at] + camera.bias)


def _draw_lines(
    canvas: _Canvas,
    lines: np.ndarray,
    camera: Camera,
    surface_t: np.ndarray,
    colour: tuple[int, int, int],
    lab: int,
    name: str,
) -> None:
    """Segments sampled every half pixel; a visible sample stamps the square brush. The
    non-manifold class is dashed (6 px on, 4 off, along each segment)."""
    brush = np.arange(-LINE_RADIUS, LINE_RADIUS + 1)
    brush_x, brush_y = np.tile(brush, brush.size), np.repeat(brush, brush.size)
    for start in range(0, lines.shape[0], _TRIANGLE_CHUNK):
        x, y, t = camera.project(lines[start : start + _TRIANGLE_CHUNK].reshape(-1, 3))
        x, y, t = x.reshape(-1, 2), y.reshape(-1, 2), t.reshape(-1, 2)
        finite = _finite_rows(x) & _finite_rows(y) & _finite_rows(t)
        x, y, t = x[finite], y[finite], t[finite]
        full = np.sqrt((x[:, 1] - x[:, 0]) ** 2 + (y[:, 1] - y[:, 0]) ** 2)
        enter, leave = _clip_segments(x, y, camera.width, camera.height, LINE_RADIUS + 1)
        x, y, t = (_along(a, enter, leave) for a in (x, y, t))
        inside = leave >= enter
        dash_start, length = enter * full, np.where(inside, leave - enter, 0.0) * full
        samples = np.where(inside, np.ceil(length * 2.0).astype(np.int64) + 1, 0)
        for part in _spans(samples, max(1, _CANDIDATES // brush_x.size)):
            n = samples[part]
            seg = np.repeat(np.arange(part.start, part.stop), n)
            step = np.arange(seg.size) - np.repeat(np.cumsum(n) - n, n)
            s = step / np.maximum(samples[seg] - 1, 1)
            sx = x[seg, 0] + s * (x[seg, 1] - x[seg, 0])
            sy = y[seg, 0] + s * (y[seg, 1] - y[seg, 0])
            st = t[seg, 0] + s * (t[seg, 1] - t[seg, 0])
            cols, rows = np.floor(sx).astype(np.int64), np.floor(sy).astype(np.int64)
            keep = _visible(camera, surface_t, cols, rows, st)
            if name == "nonmanifold":
                keep &= np.mod(dash_start[seg] + s * length[seg], 10.0) < 6.0
            cols, rows = cols[keep], rows[keep]
            spread_x = (cols[:, None] + brush_x).reshape(-1)
            spread_y = (rows[:, None] + brush_y).reshape(-1)
            canvas.paint(spread_x, spread_y, colour, lab)


def _clip_segments(
    x: np.ndarray, y: np.ndarray, width: int, height: int, margin: int
) -> tuple[np.ndarray, np.ndarray]:
    """(enter, leave) fractions of each segment (x, y of shape (n, 2)) inside the picture
    grown by `margin` pixels (Liang–Barsky); enter > leave for a segment entirely outside."""
    x0, y0 = x[:, 0], y[:, 0]
    dx, dy = x[:, 1] - x0, y[:, 1] - y0
    enter, leave = np.zeros(x0.size), np.ones(x0.size)
    for p, q in (
        (-dx, x0 + margin),
        (dx, width + margin - x0),
        (-dy, y0 + margin),
        (dy, height + margin - y0),
    ):
        ratio = q / np.where(p != 0, p, 1.0)
        enter = np.where(p < 0, np.maximum(enter, ratio), enter)
        leave = np.where(p > 0, np.minimum(leave, ratio), leave)
        leave = np.where((p == 0) & (q < 0), -1.0, leave)
    outside = ~(enter <= leave)
    return np.where(outside, 1.0, enter), np.where(outside, 0.0, leave)


def _along(values: np.ndarray, enter: np.ndarray, leave: np.ndarray) -> np.ndarray:
    """(n, 2) end values of the clipped segments (a segment outside collapses to nothing:
    its samples are later dropped as off the picture)."""
    delta = values[:, 1] - values[:, 0]
    return np.stack([values[:, 0] + enter * delta, values[:, 0] + leave * delta], axis=1)


def _draw_points(
    canvas: _Canvas,
    points: np.ndarray,
    camera: Camera,
    surface_t: np.ndarray,
    colour: tuple[int, int, int],
    lab: int,
) -> None:
    """A filled diamond on each visible point."""
    r = DIAMOND_RADIUS
    grid = np.arange(-r, r + 1)
    dx, dy = np.tile(grid, grid.size), np.repeat(grid, grid.size)
    diamond = np.abs(dx) + np.abs(dy) <= r
    dx, dy = dx[diamond], dy[diamond]
    per_chunk = max(1, _CANDIDATES // dx.size)
    for start in range(0, points.shape[0], per_chunk):
        x, y, t = camera.project(points[start : start + per_chunk])
        finite = np.isfinite(x) & np.isfinite(y) & np.isfinite(t)
        x, y, t = x[finite], y[finite], t[finite]
        limit = 4 * (camera.width + camera.height)
        cols = np.floor(np.clip(x, -limit, limit)).astype(np.int64)
        rows = np.floor(np.clip(y, -limit, limit)).astype(np.int64)
        keep = _visible(camera, surface_t, cols, rows, t)
        cols, rows = cols[keep], rows[keep]
        spread_x, spread_y = (cols[:, None] + dx).reshape(-1), (rows[:, None] + dy).reshape(-1)
        canvas.paint(spread_x, spread_y, colour, lab)


def _draw_faces(
    canvas: _Canvas,
    faces: np.ndarray,
    camera: Camera,
    surface_t: np.ndarray,
    colour: tuple[int, int, int],
    lab: int,
    name: str,
    shade: np.ndarray | None = None,
) -> None:
    """The faces rasterized on their own, then a pattern where they are not behind the
    surface: diagonal stripes (faces to flip) or a grid of dots (self-intersecting faces).
    With `shade` (one value in [0, 1] per face) each face's pattern takes its own shade of the
    colour (`shade_of`)."""
    keys = np.full(camera.width * camera.height, _EMPTY, dtype=np.int64)
    for start in range(0, faces.shape[0], _TRIANGLE_CHUNK):
        chunk = faces[start : start + _TRIANGLE_CHUNK]
        x, y, t = camera.project(chunk.reshape(-1, 3))
        _rasterize(x.reshape(-1, 3), y.reshape(-1, 3), t.reshape(-1, 3), start, camera, keys)
    at = np.flatnonzero(keys != _EMPTY)
    depth = (keys[at] >> 32) / _DEPTH_STEPS
    front = depth <= surface_t[at] + camera.bias
    at, face = at[front], (keys[at] & 0xFFFFFFFF)[front]
    cols, rows = at % camera.width, at // camera.width
    mark = _face_mark(name, cols, rows)
    shades = None if shade is None else shade_of(colour, np.asarray(shade)[face[mark]])
    canvas.paint(cols[mark], rows[mark], colour, lab, shades)


#: a shaded class's colour at the thinnest (a fraction of it) and at the limit (all of it)
SHADE_RANGE = (0.4, 1.0)
#: the shades a shaded class is drawn in: values in [0, 1] fall into this many steps
SHADE_STEPS = 4


def shade_of(colour: tuple[int, int, int], value: np.ndarray) -> np.ndarray:
    """(n, 3) uint8: `colour` darkened for small values (a thin wall's thickness as a fraction
    of the minimum wall: thinner is darker), in SHADE_STEPS steps from SHADE_RANGE[0] of the
    colour (value 0) to all of it (value 1)."""
    step = np.clip(np.floor(np.nan_to_num(value) * SHADE_STEPS), 0, SHADE_STEPS - 1)
    low, high = SHADE_RANGE
    factor = low + (high - low) * step / (SHADE_STEPS - 1)
    return np.floor(np.asarray(colour, np.float64)[None, :] * factor[:, None] + 0.5).astype(
        np.uint8
    )


def _face_mark(name: str, cols: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Where a face class paints: 3-px diagonal stripes every 7 px (flip, and the other way
    for changed faces), 2-px vertical stripes (thin walls) or horizontal bands (overhangs)
    every 6 px, 2×2 dots every 5 px (crossing); fixed to the picture's pixels, so touching
    faces continue the pattern."""
    if name == "flip":
        return np.asarray((cols + rows) % 7 < 3)
    if name == "changed":  # hatched the other way
        return np.asarray((cols - rows) % 7 < 3)
    if name == "thin":  # vertical stripes
        return np.asarray(cols % 6 < 2)
    if name == "overhang":  # horizontal bands
        return np.asarray(rows % 6 < 2)
    return np.asarray((cols % 5 < 2) & (rows % 5 < 2))


# --------------------------------------------------------------------------- legend

_ROW = 14  # legend row height in pixels
_SWATCH = 30


def _legend_names(view: DefectView) -> list[str]:
    present = {o.name for o in view.overlays if o.found}
    return [name for name in OVERLAY_CODES if name in present]


def _legend_height(view: DefectView, width: int, height: int) -> int:
    """The strip the legend takes at the bottom (0 if no class is present or it would not
    fit in a third of the picture)."""
    names = _legend_names(view)
    need = 8 + _ROW * len(names)
    return need if names and need <= height // 3 and width >= 2 * _SWATCH else 0


def _draw_legend(canvas: _Canvas, view: DefectView) -> None:
    """One row per class present: a swatch with the class's mark, then its label."""
    strip = _legend_height(view, canvas.width, canvas.height)
    if not strip:
        return
    top = canvas.height - strip + 4
    left = 8
    for k, name in enumerate(_legend_names(view)):
        colour, _, text = OVERLAY_STYLE[name]
        lab = CLASS_LABEL[name]
        y0 = top + k * _ROW
        cols, rows = _swatch(name)
        shades = None
        if name == "thin" and overlay_shaded(view, name):  # its shades, thinnest at the left
            shades = shade_of(colour, (cols + 0.5) / _SWATCH)
        canvas.paint(cols + left, rows + y0, colour, lab, shades)
        overlay = view.overlay(name)
        if overlay is not None and overlay.coordinates.shape[0] < overlay.found:
            text += f" - {overlay.coordinates.shape[0]} of {overlay.found} drawn"
        tc, tr = text_pixels(text)
        canvas.paint(tc + left + _SWATCH + 6, tr + y0 + 3, INK, LEGEND_TEXT_LABEL)


def overlay_shaded(view: DefectView, name: str) -> bool:
    """Whether the class `name` is drawn in shades (thin walls with their thickness)."""
    overlay = view.overlay(name)
    return overlay is not None and overlay.shade is not None


def _swatch(name: str) -> tuple[np.ndarray, np.ndarray]:
    """Pixels (cols, rows) of a class's legend mark in a _SWATCH × 11 box."""
    w, h = _SWATCH, 11
    cols, rows = np.tile(np.arange(w), h), np.repeat(np.arange(h), w)
    mid = h // 2
    if name == "boundary":
        on = np.abs(rows - mid) <= LINE_RADIUS
    elif name == "nonmanifold":
        on = (np.abs(rows - mid) <= LINE_RADIUS) & (cols % 10 < 6)
    elif name == "pinch":
        on = np.abs(cols - w // 2) + np.abs(rows - mid) <= DIAMOND_RADIUS
    else:
        on = _face_mark(name, cols, rows)
    return cols[on], rows[on]


# a 5×5 capital font for the legend: each glyph is five rows of five bits
_GLYPHS: dict[str, str] = {
    "A": "01110 10001 11111 10001 10001",
    "B": "11110 10001 11110 10001 11110",
    "C": "01111 10000 10000 10000 01111",
    "D": "11110 10001 10001 10001 11110",
    "E": "11111 10000 11110 10000 11111",
    "F": "11111 10000 11110 10000 10000",
    "G": "01111 10000 10011 10001 01111",
    "H": "10001 10001 11111 10001 10001",
    "I": "11111 00100 00100 00100 11111",
    "J": "00111 00010 00010 10010 01100",
    "K": "10010 10100 11000 10100 10010",
    "L": "10000 10000 10000 10000 11111",
    "M": "10001 11011 10101 10001 10001",
    "N": "10001 11001 10101 10011 10001",
    "O": "01110 10001 10001 10001 01110",
    "P": "11110 10001 11110 10000 10000",
    "Q": "01110 10001 10101 10010 01101",
    "R": "11110 10001 11110 10010 10001",
    "S": "01111 10000 01110 00001 11110",
    "T": "11111 00100 00100 00100 00100",
    "U": "10001 10001 10001 10001 01110",
    "V": "10001 10001 10001 01010 00100",
    "W": "10001 10001 10101 11011 10001",
    "X": "10001 01010 00100 01010 10001",
    "Y": "10001 01010 00100 00100 00100",
    "Z": "11111 00010 00100 01000 11111",
    "0": "01110 10011 10101 11001 01110",
    "1": "00100 01100 00100 00100 01110",
    "2": "11110 00001 01110 10000 11111",
    "3": "11110 00001 00110 00001 11110",
    "4": "10010 10010 11111 00010 00010",
    "5": "11111 10000 11110 00001 11110",
    "6": "01110 10000 11110 10001 01110",
    "7": "11111 00010 00100 01000 01000",
    "8": "01110 10001 01110 10001 01110",
    "9": "01110 10001 01111 00001 01110",
    "(": "00010 00100 00100 00100 00010",
    ")": "01000 00100 00100 00100 01000",
    "/": "00001 00010 00100 01000 10000",
    "-": "00000 00000 01110 00000 00000",
    ".": "00000 00000 00000 00000 00100",
    " ": "00000 00000 00000 00000 00000",
}


def text_pixels(text: str) -> tuple[np.ndarray, np.ndarray]:
    """Pixels (cols, rows) of `text` in the 5×5 capital font, 6 px per character (a character
    without a glyph is left blank)."""
    cols: list[int] = []
    rows: list[int] = []
    for k, char in enumerate(text.upper()):
        glyph = _GLYPHS.get(char, _GLYPHS[" "]).split()
        for r, bits in enumerate(glyph):
            for c, bit in enumerate(bits):
                if bit == "1":
                    cols.append(6 * k + c)
                    rows.append(r)
    return np.array(cols, dtype=np.int64), np.array(rows, dtype=np.int64)


# --------------------------------------------------------------------------- PNG


def encode_png(rgb: np.ndarray) -> bytes:
    """An (H, W, 3) uint8 array as a PNG: 8-bit RGB, every row filtered "Up", zlib level 6,
    no ancillary chunks (nothing that changes between runs)."""
    pixels = np.ascontiguousarray(rgb, dtype=np.uint8)
    height, width = pixels.shape[:2]
    rows = pixels.reshape(height, width * 3)
    filtered = np.empty((height, width * 3 + 1), dtype=np.uint8)
    filtered[:, 0] = 2
    filtered[0, 1:] = rows[0]
    filtered[1:, 1:] = rows[1:] - rows[:-1]  # uint8 arithmetic wraps, as the filter wants
    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + _chunk(b"IHDR", header)
        + _chunk(b"IDAT", zlib.compress(filtered.tobytes(), 6))
        + _chunk(b"IEND", b"")
    )


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def decode_png(data: bytes) -> np.ndarray:
    """The (H, W, 3) uint8 pixels of an 8-bit RGB PNG with filters None/Sub/Up (what
    `encode_png` writes; enough for the tests and the golden script)."""
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG")
    offset, idat, width, height = 8, b"", 0, 0
    while offset < len(data):
        (length,) = struct.unpack(">I", data[offset : offset + 4])
        kind = data[offset + 4 : offset + 8]
        body = data[offset + 8 : offset + 8 + length]
        if kind == b"IHDR":
            width, height, depth, colour_type = struct.unpack(">IIBB", body[:10])
            if (depth, colour_type) != (8, 2):
                raise ValueError("only 8-bit RGB PNGs are decoded")
        elif kind == b"IDAT":
            idat += body
        offset += 12 + length
    raw = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(height, width * 3 + 1)
    out = np.empty((height, width * 3), dtype=np.uint8)
    previous = np.zeros(width * 3, dtype=np.uint8)
    for r in range(height):
        row_filter, line = int(raw[r, 0]), raw[r, 1:]
        if row_filter == 0:
            out[r] = line
        elif row_filter == 1:
            out[r] = (
                np.cumsum(line.reshape(width, 3), axis=0, dtype=np.uint64)
                .astype(np.uint8)
                .reshape(-1)
            )
        elif row_filter == 2:
            out[r] = line + previous
        else:
            raise ValueError(f"PNG filter {row_filter} is not decoded here")
        previous = out[r]
    return out.reshape(height, width, 3)
