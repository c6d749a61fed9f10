"""The file exceeds the size or face limit and was refused before reading.

What it detects:
    A file larger than `--max-file-size` (default 4 GiB) or holding more triangles than
    `--max-faces` (default 200 million).

Why it matters:
    A limit turns an accidental upload of a huge scan, or a file built to exhaust memory,
    into a clear answer instead of a killed CI runner.

Example:
    Any file checked with `--max-file-size 10`.

How to fix:
    Raise the limit if the file is genuine (`--max-file-size 16GiB`), or decimate it.

Options:
    `--max-file-size`, `--max-faces`.
"""

CODE = "MC008"
NAME = "file-too-large"
SEVERITY = "error"
SUMMARY = "The file is above --max-file-size or --max-faces."
OPTIONS = ("max-file-size", "max-faces")
