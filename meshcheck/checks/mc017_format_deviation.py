"""The file breaks a rule of its format in a way meshcheck could read past unambiguously.

What it detects:
    Syntax that the format's specification does not allow but that leaves no doubt about the
    mesh, which meshcheck therefore reads: an ASCII STL without its `endsolid` line (every
    facet complete), a blank line inside a PLY header, lines in an OBJ file that cannot be
    OBJ statements (binary junk, stray text), ignored. The message says what and where.

Why it matters:
    Other readers are stricter or guess differently: the same file may be refused by a slicer,
    or read with lines dropped. Often the mark of an interrupted write (a missing `endsolid`)
    or of two files run together.

Example:
    `fixtures/hostile/stl_ascii_no_endsolid.stl`, `fixtures/hostile/ply_blank_header_line.ply`,
    `fixtures/hostile/obj_garbage_appended.obj`.

How to fix:
    Re-export from the authoring tool; `meshcheck fix` writes a conforming file.

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context
from meshcheck.model import Diagnostic

CODE = "MC017"
NAME = "format-deviation"
SEVERITY = "warning"
SUMMARY = "The file breaks a rule of its format that could be read past unambiguously."
FIXABLE = "rewrite"


def run(ctx: Context) -> Iterator[Diagnostic]:
    from meshcheck.io import DEVIATION

    found = [n[len(DEVIATION) :] for n in ctx.mesh.source.notes if n.startswith(DEVIATION)]
    if found:
        yield Diagnostic(len(found), "; ".join(found))
