"""Bytes after the end of the mesh data.

What it detects:
    A binary STL longer than 84 + 50 × its declared triangle count (the extra bytes are not
    read); OFF tokens or PLY bytes/lines after the last declared face or element; ASCII STL
    text after `endsolid`.

Why it matters:
    Usually harmless padding, sometimes the sign that two files were concatenated or that the
    count field is wrong and triangles are being ignored.

Example:
    `fixtures/hostile/stl_trailing_bytes.stl`.

How to fix:
    Re-export; `meshcheck fix` writes a file with exact sizes.

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context
from meshcheck.model import Diagnostic

CODE = "MC016"
NAME = "trailing-data"
SEVERITY = "warning"
SUMMARY = "Bytes after the end of the declared mesh data."


def run(ctx: Context) -> Iterator[Diagnostic]:
    extra = ctx.mesh.source.trailing_bytes
    if extra:
        yield Diagnostic(extra, f"{extra} bytes after the declared data were not read")
