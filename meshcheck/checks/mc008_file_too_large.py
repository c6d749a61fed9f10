"""The file exceeds the size or face limit and was refused before reading.

What it detects:
    A file larger than `--max-file-size` (default 4 GiB) or holding more triangles than
    `--max-faces` (default 200 million); or, under `--max-memory`, a file whose header
    declares more triangles (binary STL, PLY, OFF) than the limit can hold — the message
    gives the estimated peak (500 bytes a triangle, measured) — or one that ran out of memory
    while being analysed.

Why it matters:
    A limit turns an accidental upload of a huge scan, or a file built to exhaust memory,
    into a clear answer instead of a killed CI runner.

Example:
    Any file checked with `--max-file-size 10`.

How to fix:
    Raise the limit if the file is genuine (`--max-file-size 16GiB`, `--max-memory 16GiB`,
    fewer `--jobs`), or decimate it.

Options:
    `--max-file-size`, `--max-faces`, `--max-memory`.
"""

CODE = "MC008"
NAME = "file-too-large"
SEVERITY = "error"
SUMMARY = "The file is above --max-file-size or --max-faces."
OPTIONS = ("max-file-size", "max-faces", "max-memory")
