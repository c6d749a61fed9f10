"""The file is of a type or variant meshcheck does not read.

What it detects:
    An extension other than .stl, .obj, .ply, .off; a PLY `format` other than ascii and the
    two binary byte orders; a PLY property type that does not exist; an OFF variant in other
    than three dimensions (4OFF, nOFF).

Why it matters:
    A gate that silently skips a file it cannot read passes a file nobody checked.

Example:
    `fixtures/hostile/ply_unknown_format.ply`.

How to fix:
    Convert the file to STL, OBJ, PLY or OFF.

Options:
    None.
"""

CODE = "MC007"
NAME = "unsupported-format"
SEVERITY = "error"
SUMMARY = "A file type or format variant meshcheck does not read."
