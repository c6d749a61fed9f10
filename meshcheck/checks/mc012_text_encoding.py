"""The text is in an encoding no mesh format uses (UTF-16 or UTF-32).

What it detects:
    A text format (OBJ, ASCII PLY/STL, OFF) saved as UTF-16/32, with or without a byte order
    mark. A UTF-8 byte order mark is accepted and noted.

Why it matters:
    Every mesh reader expects ASCII-compatible bytes; such a file reads as garbage or empty in
    most tools.

Example:
    `fixtures/hostile/obj_utf16.obj`.

How to fix:
    Save the file again as UTF-8 / ASCII (`iconv -f UTF-16 -t UTF-8`).

Options:
    None.
"""

CODE = "MC012"
NAME = "text-encoding"
SEVERITY = "error"
SUMMARY = "A text mesh saved as UTF-16/32, with or without a byte order mark."
