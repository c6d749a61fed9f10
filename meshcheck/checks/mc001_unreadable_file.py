"""The file could not be parsed as the format its extension names.

What it detects:
    Syntax the reader cannot make sense of: a token that is not a number where a coordinate
    belongs, an ASCII STL facet without exactly three vertices, a PLY header keyword that does
    not exist. The message names the line, record or header entry and the reason.

Why it matters:
    Nothing can be said about a mesh that cannot be read; a slicer would refuse it or, worse,
    read a different shape than the author meant.

Example:
    `fixtures/hostile/` holds one such file per reason; any text file renamed to `.stl`.

How to fix:
    Re-export from the authoring tool. `meshcheck fix` cannot repair what it cannot read.

Options:
    None.
"""

CODE = "MC001"
NAME = "unreadable-file"
SEVERITY = "error"
SUMMARY = "The file cannot be parsed (the reason and location are in the message)."
