"""The HTML report (`--format html`): one self-contained offline page — the verdict, stats and
findings of each file beside a WebGL view of its model with the defects drawn on it.

Nothing is fetched: three.js (bundled once by viewer/build.sh into assets/three.min.js) and
our viewer (assets/viewer.js) are inlined, and each file's model travels in the page as a JSON
payload in a `<script type="application/json">` (its `<`, `>` and `&` escaped): base64
little-endian float32 positions, uint32 triangle indices and per-triangle shell ids, and one
base64 float32 coordinate array per defect class (`meshcheck.report.view`). Every string that
came from a file, a path or a report is escaped (after `printable`, so bidirectional controls
show as text too).

The views come from the run's own analysis when the CLI asks the workers to leave them in a
folder (`keep_view`, the `view_dir` of the run plan, `meshcheck.batch.work.RunPlan`);
otherwise (a cached report, a Dask run, a direct call) the formatter analyses the file again
with `defect_view`. A folder of files is one page: a file list (verdict, codes) on the side,
one file shown at a time, and a budget of display triangles shared by the page so a thousand
files stay a sane size.
"""

from __future__ import annotations

import base64
import hashlib
import html
import importlib
import json
import os
from collections.abc import Sequence
from dataclasses import replace
from functools import cache
from pathlib import Path
from typing import Any

from meshcheck.report.raster import SHADE_RANGE, SHADE_STEPS
from meshcheck.report.text import printable

ASSETS = Path(__file__).with_name("assets")
#: display triangles one page embeds in all (a single file gets view.DISPLAY_TRIANGLES)
PAGE_TRIANGLES = 600_000
#: … but each file of a folder keeps at least this many
MIN_FILE_TRIANGLES = 1_000
#: pages with up to this many drawable files carry a static PNG per file (no-WebGL fallback),
#: when meshcheck.report.raster is there to make it
PNG_FALLBACK_FILES = 20
#: the default camera: looking from this direction (z up), vertical field of view in degrees,
#: and the bounding sphere filling 1/margin of the narrower side. viewer.js reads these from
#: the page; tests project with them
CAMERA = {"direction": [1.0, -1.6, 1.2], "up": [0.0, 0.0, 1.0], "fov": 35.0, "margin": 1.08}
#: boundary and non-manifold lines, CSS pixels
LINE_WIDTH = 3.0


# ---------------------------------------------------------------------------- views


def view_file(folder: str, path: str) -> str:
    """Where the view of `path` is kept in a run's view folder."""
    digest = hashlib.sha256(path.encode("utf-8", "surrogatepass")).hexdigest()
    return os.path.join(folder, digest + ".npz")


def keep_view(folder: str, report: Any, ctx: Any) -> None:
    """Make the view of an analysis (a worker, right after the checks) and leave it in
    `folder` for the page; written under a temporary name and renamed, so a worker stopped
    half-way leaves nothing the page would read."""
    import numpy as np

    from meshcheck.report.files import write_atomically
    from meshcheck.report.view import view_of

    view = view_of(report, ctx)
    target = view_file(folder, report.path)
    arrays: dict[str, Any] = {
        "points": view.points,
        "triangles": view.triangles,
        "shell": view.shell,
        "meta": np.array([view.n_shells, view.full_triangles], dtype=np.int64),
        "names": np.array([o.name for o in view.overlays], dtype=str),
        "kinds": np.array([o.kind for o in view.overlays], dtype=str),
        "found": np.array([o.found for o in view.overlays], dtype=np.int64),
    }
    for k, overlay in enumerate(view.overlays):
        arrays[f"overlay{k}"] = overlay.coordinates
        if overlay.shade is not None:
            arrays[f"shade{k}"] = overlay.shade
    write_atomically(target, lambda out: np.savez(out, **arrays))


def load_view(folder: str, report: Any) -> Any:
    """The view a worker kept for `report`'s file, or None."""
    import numpy as np

    from meshcheck.report.view import DefectView, Overlay

    try:
        with np.load(view_file(folder, report.path), allow_pickle=False) as kept:
            n_shells, full = (int(v) for v in kept["meta"])
            overlays = tuple(
                Overlay(
                    str(name),
                    str(kind),
                    kept[f"overlay{k}"],
                    int(found),
                    kept[f"shade{k}"] if f"shade{k}" in kept.files else None,
                )
                for k, (name, kind, found) in enumerate(
                    zip(kept["names"], kept["kinds"], kept["found"], strict=True)
                )
            )
            return DefectView(
                report=report,
                points=kept["points"],
                triangles=kept["triangles"],
                shell=kept["shell"],
                n_shells=n_shells,
                full_triangles=full,
                overlays=overlays,
            )
    except (OSError, KeyError, ValueError):
        return None


def _view_for(report: Any, options: Any, folder: str | None, budget: int) -> tuple[Any, str]:
    """(view, "") of an analysed file, or (None, why it has no picture)."""
    from meshcheck.model import MeshReadError
    from meshcheck.report.view import defect_view

    if report.status != "ok":
        return None, ""
    view = load_view(folder, report) if folder else None
    if view is None:
        try:
            view = replace(defect_view(report.path, options, budget), report=report)
        except MeshReadError as error:
            return None, f"the file could not be read again: {error.code} {error.message}"
        except Exception as error:  # a picture is never worth losing the report over
            return None, f"the model could not be drawn ({type(error).__name__}: {error})"
    if not view.triangles.shape[0] and not view.overlays:
        return None, "the model has no faces to draw"
    return fit(view, budget), ""


def fit(view: Any, budget: int) -> Any:
    """The view with at most `budget` display triangles (overlays untouched, still exact)."""
    import numpy as np

    from meshcheck.report.view import reduce_for_display

    if view.triangles.shape[0] <= budget:
        return view
    points, triangles, kept = reduce_for_display(
        view.points.astype(np.float64), view.triangles.astype(np.int64), budget
    )
    return replace(
        view,
        points=points.astype(np.float32),
        triangles=triangles.astype(np.uint32),
        shell=view.shell[kept],
    )


# ---------------------------------------------------------------------------- payload


def _b64(array: Any, dtype: str) -> str:
    import numpy as np

    return base64.b64encode(np.ascontiguousarray(array, dtype=dtype).tobytes()).decode("ascii")


def shell_dtype(view: Any) -> str:
    """The narrowest unsigned type that holds the view's shell ids."""
    top = int(view.shell.max()) if view.shell.size else 0
    return "uint8" if top < 1 << 8 else ("uint16" if top < 1 << 16 else "uint32")


_LITTLE = {"uint8": "u1", "uint16": "<u2", "uint32": "<u4"}


def payload(view: Any) -> dict[str, Any]:
    """What viewer.js draws for one file (all arrays little-endian, base64). The page's one
    camera has +Z up: a Y-up file (glTF) travels turned so its up is +Z (display only; its
    report keeps the file's coordinates)."""
    view = z_up(view)
    low, high = view.bounds()
    kind = shell_dtype(view)
    return {
        "mesh": {
            "positions": _b64(view.points, "<f4"),
            "indices": _b64(view.triangles, "<u4"),
            "shells": _b64(view.shell, _LITTLE[kind]),
            "shell_type": kind,
            "vertices": int(view.points.shape[0]),
            "triangles": int(view.triangles.shape[0]),
            "full_triangles": int(view.full_triangles),
            "n_shells": int(view.n_shells),
        },
        "overlays": [
            {
                "name": o.name,
                "kind": o.kind,
                "coordinates": _b64(o.coordinates, "<f4"),
                "drawn": int(o.coordinates.shape[0]),
                "found": int(o.found),
                **({} if o.shade is None else {"shade": _b64(o.shade, "<f4")}),
            }
            for o in view.overlays
        ],
        "bounds": [[float(v) for v in low], [float(v) for v in high]],
        "radius": reach(view),
    }


def z_up(view: Any) -> Any:
    """The view with its coordinates turned so the format's up axis is +Z (the same view for
    a Z-up format). `meshcheck.report.raster` knows each format's up and the exact turn."""
    from meshcheck.report.raster import to_z_up, up_axis

    axis = up_axis(view)
    if axis == "z":
        return view
    overlays = tuple(replace(o, coordinates=to_z_up(o.coordinates, axis)) for o in view.overlays)
    return replace(view, points=to_z_up(view.points, axis), overlays=overlays)


def reach(view: Any) -> float:
    """How far the drawn points reach from the centre of the view's box: the default camera
    fits this sphere (tighter than the box's own for round models)."""
    import numpy as np

    low, high = view.bounds()
    centre = (low.astype(np.float64) + high) / 2
    parts = [view.points.reshape(-1, 3)] + [o.coordinates.reshape(-1, 3) for o in view.overlays]
    far = 0.0
    for part in parts:
        finite = part[np.isfinite(part).all(axis=1)].astype(np.float64)
        if finite.size:
            far = max(far, float(np.sqrt(((finite - centre) ** 2).sum(axis=1).max())))
    return far


def script_json(value: Any) -> str:
    """JSON safe inside a `<script>` element: no `<`, `>` or `&` can end it or open a comment."""
    text = json.dumps(value, ensure_ascii=True, allow_nan=False, separators=(",", ":"))
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def _fallback_png(view: Any) -> str | None:
    """A data: URI of the static picture, when meshcheck.report.raster exists and draws it."""
    try:
        raster = importlib.import_module("meshcheck.report.raster")
    except ImportError:
        return None
    try:
        png: bytes = raster.render_png(view, 640, 480)
    except Exception:  # the fallback is optional; its absence says so on the page
        return None
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


# ---------------------------------------------------------------------------- page


def esc(value: Any) -> str:
    """Text for HTML (element content or a quoted attribute), control and bidi characters
    shown as escapes first."""
    return html.escape(printable(str(value)), quote=True)


@cache
def _asset(name: str) -> str:
    text = (ASSETS / name).read_text(encoding="utf-8")
    # inlined in <script>: nothing may close the element (not found in our assets today)
    return text.replace("</script", "<\\/script").replace("</SCRIPT", "<\\/SCRIPT")


def render(
    reports: Sequence[Any],
    options: Any,
    summary: dict[str, Any],
    *,
    color: bool = False,
    quiet: bool = False,
    configs: Sequence[str] = (),
    views: str | None = None,
    **_: Any,
) -> str:
    """The page. `views`: the run's view folder (see `keep_view`), if the CLI made one."""
    from meshcheck.report.shared import summary_sentence
    from meshcheck.report.view import DISPLAY_TRIANGLES

    threshold = options.fail_severity
    ordered = sorted(reports, key=lambda r: r.path)
    if quiet:
        ordered = [r for r in ordered if r.fails(threshold)] or ordered
    drawable = sum(1 for r in ordered if r.status == "ok")
    budget = DISPLAY_TRIANGLES
    if drawable > 1:
        budget = min(DISPLAY_TRIANGLES, max(MIN_FILE_TRIANGLES, PAGE_TRIANGLES // drawable))
    pictures = drawable <= PNG_FALLBACK_FILES
    files = []
    for index, report in enumerate(ordered):
        view, why = _view_for(report, options, views, budget)
        data = payload(view) if view is not None else None
        if data is not None and pictures:
            png = _fallback_png(view)
            if png:
                data["png"] = png
        files.append(_FilePart(index, report, view, why, data))
    # first shown: the first failing file that has a model, else the first failing, else the first
    failing = [f.index for f in files if f.report.fails(threshold)]
    selected = next((i for i in failing if files[i].data is not None), failing[0] if failing else 0)
    heading = esc(summary_sentence(summary, options.fail_on))
    if configs:
        heading += f'</p><p class="config">config: {esc(", ".join(configs))}'
    return page(files, selected, "meshcheck report", heading, threshold)


def page(
    files: list[_FilePart], selected: int, name: str, heading: str, threshold: Any, lead: str = ""
) -> str:
    """The whole page: a header (`heading`: HTML already escaped), `lead` HTML before the
    files, the file list when there are several, one section per file, one viewer."""
    # the one viewer starts in the shown file, or in the first that has a model (hidden there)
    home = selected if files and files[selected].data is not None else None
    if home is None:
        home = next((f.index for f in files if f.data is not None), None)
    multi = len(files) > 1
    title = name + ("" if multi or not files else f": {esc(files[0].report.path)}")
    out = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        '<meta name="generator" content="meshcheck">',
        f"<title>{title}</title>",
        f"<style>{_asset('report.css')}</style>",
        "<noscript><style>.file[hidden]{display:block}.viewer{display:none}</style></noscript>",
        "</head>",
        f'<body class="{"multi" if multi else "single"}" data-meshcheck-viewer="loading">',
        f'<header class="top"><h1>{esc(name)}</h1>',
        f'<p class="summary">{heading}</p>',
        "</header>",
        lead,
        '<div class="page">',
    ]
    if multi:
        out.append(_file_list(files, threshold, selected))
    out.append('<main class="files">')
    if not files:
        out.append('<p class="empty">No files were checked.</p>')
    for part in files:
        out.append(_file_section(part, threshold, selected, home))
    out.append("</main></div>")
    page_config = {
        "overlay_codes": _overlay_codes(),
        "styles": _styles(),
        "shell_colours": _shell_colours(),
        "background": _background(),
        "camera": CAMERA,
        "line_width": LINE_WIDTH,
        "shade_range": list(SHADE_RANGE),
        "shade_steps": SHADE_STEPS,
        "selected": selected,
    }
    out.append(
        f'<script type="application/json" id="mc-config">{script_json(page_config)}</script>'
    )
    for part in files:
        if part.data is not None:
            out.append(
                f'<script type="application/json" id="mc-payload-{part.index}">'
                f"{script_json(part.data)}</script>"
            )
    out.append(f"<script>{_asset('three.min.js')}</script>")
    out.append(f"<script>{_asset('viewer.js')}</script>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"


class _FilePart:
    def __init__(self, index: int, report: Any, view: Any, why: str, data: Any) -> None:
        self.index, self.report, self.view, self.why, self.data = index, report, view, why, data


def _overlay_codes() -> dict[str, list[str]]:
    from meshcheck.report.view import OVERLAY_CODES

    return {name: list(codes) for name, codes in OVERLAY_CODES.items()}


def _styles() -> dict[str, Any]:
    from meshcheck.report.palette import OVERLAY_STYLE

    return {
        name: {"rgb": list(rgb), "mark": mark, "label": label}
        for name, (rgb, mark, label) in OVERLAY_STYLE.items()
    }


def _shell_colours() -> list[list[int]]:
    from meshcheck.report.palette import SHELL_COLOURS

    return [list(c) for c in SHELL_COLOURS]


def _background() -> list[int]:
    from meshcheck.report.palette import BACKGROUND

    return list(BACKGROUND)


def _codes(report: Any) -> list[str]:
    codes = [f.code for f in report.findings]
    if report.error:
        codes.insert(0, report.error["code"])
    for obj in report.objects or ():
        codes.extend(f["code"] for f in obj["findings"])
    return list(dict.fromkeys(codes))


def _state(report: Any, threshold: Any) -> tuple[str, str]:
    """(css class, word) of a file's outcome."""
    if report.status != "ok":
        return "unreadable", "unreadable"
    if report.fails(threshold):
        return "fail", "fails"
    return ("warn", "passes with findings") if report.findings else ("pass", "passes")


def _short_names(paths: list[str]) -> list[str]:
    """The paths without the folder they all share (the full path stays in the title)."""
    if len(paths) < 2:
        return paths
    try:
        root = os.path.commonpath(paths)
    except ValueError:  # relative and absolute paths mixed
        return paths
    if root in paths:  # one path is the common folder itself (cannot be: files), keep all
        return paths
    cut = len(root) + 1 if root and not root.endswith(os.sep) else len(root)
    return [p[cut:] for p in paths]


def _file_list(files: list[_FilePart], threshold: Any, selected: int) -> str:
    rows = []
    names = _short_names([part.report.path for part in files])
    for part, name in zip(files, names, strict=True):
        state, word = _state(part.report, threshold)
        current = ' aria-current="true"' if part.index == selected else ""
        codes = " ".join(_codes(part.report))
        rows.append(
            f'<li class="{state}" data-file="{part.index}"{current}>'
            f'<a href="#file-{part.index}" data-file="{part.index}" '
            f'title="{esc(part.report.path)}">{esc(name)}</a> '
            f'<span class="badge {state}">{esc(word)}</span>'
            + (f' <span class="codes">{esc(codes)}</span>' if codes else "")
            + "</li>"
        )
    return (
        '<nav class="file-list" aria-label="files">'
        f"<h2>{len(files)} files</h2><ol>" + "".join(rows) + "</ol></nav>"
    )


def _file_section(part: _FilePart, threshold: Any, selected: int, home: int | None) -> str:
    report = part.report
    state, word = _state(report, threshold)
    hidden = "" if part.index == selected else " hidden"
    payload_id = f"mc-payload-{part.index}" if part.data is not None else ""
    out = [
        f'<section class="file" id="mc-file-{part.index}" data-file="{part.index}" '
        f'data-payload="{payload_id}"{hidden}>',
        f'<h2 class="file-name">{esc(report.path)}</h2>',
        f'<p class="verdict"><span class="badge {state}">{esc(word)}</span> '
        f"{esc(report.verdict)}</p>",
    ]
    if report.status != "ok":
        err = report.error or {"code": "", "message": ""}
        out.append(
            f'<p class="error"><span class="code">{esc(err["code"])}</span> '
            f"{esc(err['message'])}</p></section>"
        )
        return "".join(out)
    out.append('<div class="layout">')
    out.append('<div class="viewer-slot">')
    if part.index == home:
        out.append(_viewer(hidden=part.index != selected))
    if part.data is None:
        out.append(f'<p class="no-view">No picture: {esc(part.why or "nothing to draw")}</p>')
    out.append("</div>")
    out.append('<div class="details">')
    if part.view is not None and part.view.reduced:
        out.append(
            f'<p class="reduced">shown reduced: {part.view.triangles.shape[0]} of '
            f"{part.view.full_triangles} triangles (the defects are drawn exactly)</p>"
        )
    out.append(_overlay_notes(part))
    out.append(_findings_table(report))
    out.append(_stats_table(report.stats or {}))
    out.append("</div></div></section>")
    return "".join(out)


def _overlay_notes(part: _FilePart) -> str:
    if part.view is None:
        return ""
    notes = [
        f"{o.name}: {o.coordinates.shape[0]} of {o.found} drawn"
        for o in part.view.overlays
        if o.coordinates.shape[0] < o.found
    ]
    return f'<p class="note">{esc("; ".join(notes))}</p>' if notes else ""


def _findings_table(report: Any) -> str:
    """One tbody per finding: severity, code (a button that shows its elements), check,
    count (and object) on a line, the message and sample under them."""
    from meshcheck.report.shared import object_findings, sample_suffix

    rows = object_findings(report)  # a container's objects' findings are the file's
    if not rows:
        return '<p class="clean">No findings.</p>'
    with_object = any(label for label, _ in rows)
    heads = ["severity", "code", "check", "count"] + (["object"] if with_object else [])
    head = "".join(f'<th scope="col">{h}</th>' for h in heads)
    body = []
    for label, f in rows:
        sev = f.severity.label
        cells = [
            f'<td class="severity {sev}">{esc(sev)}</td>',
            f'<td><button type="button" class="frame" data-code="{esc(f.code)}" '
            f'title="show in the view">{esc(f.code)}</button></td>',
            f"<td>{esc(f.name)}</td>",
            f'<td class="num">{f.count}</td>',
        ]
        if with_object:
            cells.append(f"<td>{esc(label)}</td>")
        sample = sample_suffix(f.sample).strip()
        sample_html = f' <span class="sample">{esc(sample)}</span>' if sample else ""
        body.append(
            f'<tbody data-code="{esc(f.code)}"><tr>' + "".join(cells) + "</tr>"
            f'<tr class="message"><td colspan="{len(heads)}">{esc(f.message)}{sample_html}'
            "</td></tr></tbody>"
        )
    return (
        '<table class="findings"><caption>findings (a code button shows it in the view)'
        f"</caption><thead><tr>{head}</tr></thead>" + "".join(body) + "</table>"
    )


def _number(value: Any) -> str:
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return format(value, ".6g")
    return str(value)


_STATS = (
    ("vertices", "vertices"),
    ("edges", "edges"),
    ("faces", "faces"),
    ("polygons", "polygons"),
    ("components", "components"),
    ("euler_characteristic", "Euler characteristic χ"),
    ("genus", "genus"),
    ("closed", "closed"),
    ("orientable", "orientable"),
    ("boundary_loops", "boundary loops"),
    ("boundary_edges", "boundary edges"),
    ("non_manifold_edges", "non-manifold edges"),
    ("non_manifold_vertices", "pinch vertices"),
    ("self_intersections", "self-intersecting pairs"),
    ("volume", "volume"),
    ("area", "area"),
)


def _stats_table(stats: dict[str, Any]) -> str:
    rows = [
        f'<tr><th scope="row">{esc(label)}</th><td class="num">{esc(_number(stats[key]))}</td></tr>'
        for key, label in _STATS
        if key in stats
    ]
    box = stats.get("bbox")
    if box:
        low, high = box
        size = " × ".join(_number(float(h) - float(lo)) for lo, h in zip(low, high, strict=False))
        rows.append(f'<tr><th scope="row">box size</th><td class="num">{esc(size)}</td></tr>')
    return '<table class="stats"><caption>stats</caption>' + "".join(rows) + "</table>"


def _viewer(hidden: bool = False) -> str:
    """The viewer's markup (one per page; viewer.js moves it to the chosen file)."""
    import numpy as np

    from meshcheck.report.palette import OVERLAY_STYLE, SHELL_COLOURS, hex_colour
    from meshcheck.report.raster import shade_of

    toggles = []
    for name, (rgb, mark, label) in OVERLAY_STYLE.items():
        swatch = _swatch(mark, hex_colour(rgb))
        if name == "thin":  # drawn in shades of its thickness: the swatch's stripes too
            steps = (np.arange(6) * SHADE_STEPS // 6 + 0.5) / SHADE_STEPS
            shades = [hex_colour((int(c[0]), int(c[1]), int(c[2]))) for c in shade_of(rgb, steps)]
            swatch = _swatch(mark, hex_colour(rgb), shades)
            label += ", darker where thinner"
        toggles.append(
            f'<label class="toggle" data-overlay="{name}" hidden>'
            f'<input type="checkbox" checked data-overlay="{name}"> '
            f"{swatch} <span>{esc(label)}</span> "
            f'<span class="count" data-count="{name}"></span></label>'
        )
    shells = "".join(
        f'<span class="shell-chip" style="background:{hex_colour(c)}"></span>'
        for c in SHELL_COLOURS
    )
    return (
        f'<div class="viewer" id="mc-viewer"{" hidden" if hidden else ""}>'
        '<div class="stage" id="mc-stage" tabindex="0" role="application" '
        'aria-label="3D view of the model: drag or arrow keys to orbit, right-drag or '
        'shift-drag to pan, wheel or + and − to zoom, R to reset">'
        '<canvas id="mc-canvas"></canvas>'
        '<div class="viewer-message" id="mc-message" role="status" hidden></div>'
        '<img id="mc-fallback" alt="static picture of the model and its defects" hidden>'
        "</div>"
        '<div class="toolbar"><button type="button" id="mc-reset">Reset view (R)</button>'
        '<span class="hint">drag or arrows: orbit · right-drag: pan · wheel or +/−: zoom'
        "</span></div>"
        '<fieldset class="legend"><legend>show</legend>' + "".join(toggles) + "</fieldset>"
        f'<p class="shells">{shells} <span id="mc-shells">shells of the model</span></p>'
        "</div>"
    )


def _swatch(mark: str, colour: str, shades: list[str] | None = None) -> str:
    """A 28×14 SVG of a class's mark in its colour (the legend reads without colour too);
    `shades`, for a striped face, colour its six stripes from left to right."""
    body = {
        "solid line": f'<line x1="1" y1="7" x2="27" y2="7" stroke="{colour}" stroke-width="3"/>',
        "dashed line": (
            f'<line x1="1" y1="7" x2="27" y2="7" stroke="{colour}" stroke-width="3" '
            'stroke-dasharray="5 3"/>'
        ),
        "diamond": (
            f'<polygon points="14,1 20,7 14,13 8,7" fill="{colour}" stroke="#222" '
            'stroke-width="1"/>'
        ),
        "hatched face": (
            f'<rect x="1" y="1" width="26" height="12" fill="#d8d8d8"/><g stroke="{colour}" '
            'stroke-width="2">'
            + "".join(f'<line x1="{x}" y1="13" x2="{x + 12}" y2="1"/>' for x in range(-10, 28, 4))
            + '</g><rect x="1" y="1" width="26" height="12" fill="none" stroke="#666"/>'
        ),
        "striped face": (
            f'<rect x="1" y="1" width="26" height="12" fill="#d8d8d8"/><g stroke="{colour}" '
            'stroke-width="2">'
            + "".join(
                f'<line x1="{x}" y1="1" x2="{x}" y2="13"'
                + (f' stroke="{shades[k]}"' if shades else "")
                + "/>"
                for k, x in enumerate(range(3, 27, 4))
            )
            + '</g><rect x="1" y="1" width="26" height="12" fill="none" stroke="#666"/>'
        ),
        "banded face": (
            f'<rect x="1" y="1" width="26" height="12" fill="#d8d8d8"/><g stroke="{colour}" '
            'stroke-width="2">'
            + "".join(f'<line x1="1" y1="{y}" x2="27" y2="{y}"/>' for y in (3, 7, 11))
            + '</g><rect x="1" y="1" width="26" height="12" fill="none" stroke="#666"/>'
        ),
        "dotted face": (
            '<rect x="1" y="1" width="26" height="12" fill="#d8d8d8" stroke="#666"/>'
            + "".join(
                f'<circle cx="{x}" cy="{y}" r="1.4" fill="{colour}"/>'
                for x in range(4, 27, 4)
                for y in (4, 10)
            )
        ),
    }.get(mark, "")
    return (
        '<svg class="swatch" width="28" height="14" viewBox="0 0 28 14" aria-hidden="true">'
        f"{body}</svg>"
    )
