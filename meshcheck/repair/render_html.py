"""`meshcheck fix … --format html`: the repair as one offline page — the input and the written
file side by side (pictures), the proof table, the steps, and both models in the 3D viewer with
the faces the repair changed highlighted on the written one.

A face counts as changed when the written file has no face with the same three corner positions
in the same cyclic order: added faces (closed holes), flipped faces, faces whose corners moved.
Positions are compared bit for bit through a 64-bit hash per corner (a collision would need
two different triangles' hashes to agree: odds about F²/2⁶⁴).
"""

from __future__ import annotations

import base64
from dataclasses import replace
from typing import Any

import numpy as np

from meshcheck.model import Severity
from meshcheck.repair.pipeline import FixReport

#: the picture size of each side
SIDE_WIDTH, SIDE_HEIGHT = 480, 360


def to_html(report: FixReport) -> str:
    from meshcheck.options import CheckOptions
    from meshcheck.report.html import _FilePart, esc, fit, page, payload
    from meshcheck.report.view import DISPLAY_TRIANGLES

    options = CheckOptions(
        fail_on=report.options.get("fail_on", "error"),
        allow_open=bool(report.options.get("allow_open", False)),
    )
    threshold = options.fail_severity
    before = _view(report.input, options)
    after = _view(report.output, options) if report.written and report.output else None
    if before is not None and after is not None:
        after = with_changed_faces(after, before)
    sides = [("before", report.input, before), ("after", report.output, after)]
    files = []
    for index, view in enumerate(v for _, _, v in sides if v is not None):
        shown = fit(view, DISPLAY_TRIANGLES // 2)
        files.append(_FilePart(index, shown.report, shown, "", payload(shown)))
    lead = _lead(report, sides, threshold)
    selected = len(files) - 1 if files else 0
    return page(files, selected, "meshcheck fix", esc(report.verdict), threshold, lead)


def _view(path: str | None, options: Any) -> Any:
    """The full-resolution DefectView of a file (reduced for display later), or None when
    it cannot be read."""
    from meshcheck.model import MeshReadError
    from meshcheck.report.view import defect_view

    if not path:
        return None
    try:
        return defect_view(path, options, display_triangles=1 << 62)
    except (MeshReadError, OSError):
        return None


def with_changed_faces(view: Any, before: Any) -> Any:
    """The written file's view with an overlay of the faces not in the input (see module)."""
    from meshcheck.report.view import Overlay

    ours = _triangle_keys(view.points, view.triangles)
    theirs = _triangle_keys(before.points, before.triangles)
    changed = ~np.isin(ours, theirs)
    corners = view.points[view.triangles[changed]].astype(np.float32)
    overlay = Overlay("changed", "triangles", corners, int(changed.sum()))
    kept = tuple(o for o in view.overlays if o.name != "changed")
    return replace(view, overlays=(*kept, overlay) if overlay.found else kept)


def _triangle_keys(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """One uint64 per triangle: its corners' hashes, rotated to start at the smallest (the
    same for the same triangle written from any corner; differs when flipped)."""
    bits = np.ascontiguousarray(points, dtype=np.float64).view(np.uint64).reshape(-1, 3)
    with np.errstate(over="ignore"):
        corner = bits[:, 0] * np.uint64(0x9E3779B97F4A7C15)
        corner ^= bits[:, 1] * np.uint64(0xC2B2AE3D27D4EB4F)
        corner ^= bits[:, 2] * np.uint64(0x165667B19E3779F9)
        h = corner[triangles.astype(np.int64)]  # (F, 3)
        start = np.argmin(h, axis=1)
        rows = np.arange(h.shape[0])
        a = h[rows, start]
        b = h[rows, (start + 1) % 3]
        c = h[rows, (start + 2) % 3]
        return a ^ _rotl(b * np.uint64(0xFF51AFD7ED558CCD), 21) ^ _rotl(c, 42)


def _rotl(x: np.ndarray, k: int) -> np.ndarray:
    return (x << np.uint64(k)) | (x >> np.uint64(64 - k))


def _lead(report: FixReport, sides: list[Any], threshold: Severity) -> str:
    """The pictures side by side, then the proof and the steps."""
    from meshcheck.report.html import esc

    out = ['<section class="fix">', '<div class="sides">']
    for label, path, view in sides:
        out.append(f'<figure class="side"><figcaption>{esc(label)}: {esc(path or "—")}')
        if view is None:
            why = "nothing written" if label == "after" else "the input could not be read"
            out.append(f'</figcaption><p class="no-view">{esc(why)}</p></figure>')
            continue
        out.append(f" — {esc(view.report.verdict)}</figcaption>")
        picture = _picture(view)
        if picture:
            alt = f"{label}: {view.report.verdict}"
            out.append(f'<img src="data:image/png;base64,{picture}" alt="{esc(alt)}">')
        changed = view.overlay("changed")
        if changed is not None:
            out.append(f'<p class="changed">{changed.found} faces changed by the repair</p>')
        out.append("</figure>")
    out.append("</div>")
    out.append(_proof_table(report, threshold))
    out.append(_steps_table(report))
    out.append("</section>")
    return "".join(out)


def _picture(view: Any) -> str | None:
    try:
        from meshcheck.report.raster import render_png
    except ImportError:
        return None
    png = render_png(view, SIDE_WIDTH, SIDE_HEIGHT)
    return base64.b64encode(png).decode("ascii")


def _proof_table(report: FixReport, threshold: Severity) -> str:
    from meshcheck.report.html import esc

    proof = report.proof
    if proof is None:
        return '<p class="proof">No proof: nothing was repaired.</p>'
    rows = []
    for code in proof.codes:
        status = code.status
        if status == "still failing" and Severity.parse(code.severity) < threshold:
            status = "still present"
        rows.append(
            f"<tr><td>{esc(status)}</td><td>{esc(code.code)}</td><td>{esc(code.name)}</td>"
            f"<td>{esc(code.severity)}</td><td>{code.before}</td><td>{code.after}</td></tr>"
        )
    body = "".join(rows) or '<tr><td colspan="6">no findings before or after</td></tr>'
    return (
        '<table class="proof"><caption>proof: every check on the input and on the written '
        "bytes</caption><thead><tr><th>outcome</th><th>code</th><th>check</th><th>severity</th>"
        f"<th>before</th><th>after</th></tr></thead><tbody>{body}</tbody></table>"
    )


def _steps_table(report: FixReport) -> str:
    from meshcheck.report.html import esc

    rows = "".join(
        f"<tr><td>{esc(s.name)}</td><td>{esc(s.engine)}</td><td>{esc(s.status)}</td>"
        f"<td>{esc(s.message)}</td></tr>"
        for s in report.steps
    )
    if not rows:
        return ""
    return (
        '<table class="steps"><caption>steps</caption><thead><tr><th>step</th><th>engine</th>'
        f"<th>status</th><th>what changed</th></tr></thead><tbody>{rows}</tbody></table>"
    )
