"""`check --thumbnails DIR`: a small PNG of every file with its defects, from the run's own
analysis, and the GitHub job summary that shows them.

Each worker renders its file right after the checks (`keep_thumbnail`, called by
`batch.work.check_one` when the run plan names the folder), so a batch pays no second
analysis. Names are stable
and collision-free: the file's name made safe, then 10 hex digits of its absolute path's
SHA-256 (`parts/box.stl` → `box.stl-3f2a…png`).

A job summary cannot show a file from the runner's disk: GitHub renders only images it can
fetch. Upload DIR as an artifact or publish it, and give its address in
`MESHCHECK_THUMBNAILS_URL`: the summary then shows each failing file's picture; without it,
the summary names each picture's file in DIR.
"""

from __future__ import annotations

import hashlib
import html
import os
import re
from collections.abc import Sequence
from typing import Any

#: where that folder is published, for the GitHub job summary's images
THUMBNAIL_URL_ENV = "MESHCHECK_THUMBNAILS_URL"
WIDTH, HEIGHT = 320, 240
#: a thumbnail draws a reduced model (the defects stay exact)
DISPLAY_TRIANGLES = 100_000
#: rows of the job summary (GitHub caps a summary at 1 MiB)
SUMMARY_ROWS = 200

_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")


def thumbnail_name(path: str) -> str:
    """The thumbnail's file name for the mesh at `path`."""
    digest = hashlib.sha256(os.path.abspath(path).encode("utf-8", "surrogateescape")).hexdigest()
    base = _UNSAFE.sub("_", os.path.basename(path))[:80] or "mesh"
    return f"{base}-{digest[:10]}.png"


def keep_thumbnail(folder: str, report: Any, ctx: Any) -> None:
    """Render the analysis's picture into `folder` (see `meshcheck.report.files`: never
    through a planted link, and a worker stopped half-way leaves no broken picture)."""
    from meshcheck.report.files import write_atomically
    from meshcheck.report.raster import render_png
    from meshcheck.report.view import view_of

    view = view_of(report, ctx, DISPLAY_TRIANGLES)
    png = render_png(view, WIDTH, HEIGHT)
    write_atomically(os.path.join(folder, thumbnail_name(report.path)), lambda out: out.write(png))


def step_summary(
    reports: Sequence[Any], summary_line: str, folder: str | None, url: str | None
) -> str:
    """Markdown for `$GITHUB_STEP_SUMMARY`: the summary, then a table of the files with
    findings (verdict, codes, and the picture when the thumbnails are published)."""
    lines = ["### meshcheck", "", markdown_cell(summary_line), ""]
    shown = [r for r in reports if r.findings or r.error]
    if not shown:
        return "\n".join(lines) + "\n"
    picture = " picture |" if folder else ""
    lines += [f"| file | verdict | codes |{picture}", "|---|---|---|" + ("---|" if folder else "")]
    for report in shown[:SUMMARY_ROWS]:
        codes = " ".join(f.code for f in report.findings) or (report.error or {}).get("code", "")
        verdict = report.verdict or (report.error or {}).get("message", "")
        row = f"| {markdown_cell(report.path)} | {markdown_cell(verdict)} | {codes} |"
        if folder:
            name = thumbnail_name(report.path)
            exists = os.path.exists(os.path.join(folder, name))
            if not exists:
                row += " — |"
            elif url:
                source = html.escape(published_address(url, name), quote=True)
                row += f' <img src="{source}" width="160" alt=""> |'
            else:
                row += f" `{name}` |"
        lines.append(row)
    if len(shown) > SUMMARY_ROWS:
        lines.append(f"\n… and {len(shown) - SUMMARY_ROWS} more files with findings")
    return "\n".join(lines) + "\n"


def published_address(url: str, name: str) -> str:
    """The picture's address under `url` (MESHCHECK_THUMBNAILS_URL), percent-encoded so that
    nothing in the variable can end the HTML attribute, the table cell or the line: a newline,
    a `|`, a quote or a space becomes %XX."""
    from urllib.parse import quote

    return quote(f"{url.rstrip('/')}/{name}", safe=_URL_SAFE)


#: characters kept as they are in a published address (RFC 3986's reserved and unreserved
#: sets, less the quote characters, plus `%` so an address already encoded stays as it is)
_URL_SAFE = ":/?#[]@!$&()*+,;=%-._~"


def markdown_cell(text: str) -> str:
    """`text` as one table cell of GitHub markdown: printable, no HTML, no cell break."""
    from meshcheck.report.text import printable

    cell = html.escape(printable(str(text)), quote=True)
    for char in "\\|`*_[]":  # the backslash first: the others add backslashes
        cell = cell.replace(char, "\\" + char)
    return cell
