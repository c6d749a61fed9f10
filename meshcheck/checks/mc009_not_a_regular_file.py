"""The path is not a readable regular file.

What it detects:
    A path that does not exist, a folder given where a file was expected, a FIFO, device or
    socket, or a file meshcheck has no permission to read.

Why it matters:
    Reading a FIFO or a device can block forever or return endless data; a gate must never
    hang on such a path.

Example:
    `mkfifo pipe.stl && meshcheck check pipe.stl`.

How to fix:
    Point meshcheck at the mesh file itself; check permissions.

Options:
    None.
"""

CODE = "MC009"
NAME = "not-a-regular-file"
SEVERITY = "error"
SUMMARY = "The path is missing, not a regular file, or not readable."
