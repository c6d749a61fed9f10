"""How much memory a file's check will need at its peak, judged from its header alone.

Why: under `--max-memory` a worker's address space is capped, so a file too big for it ends
in a MemoryError part-way through (MC008 "out of memory while analysing") after reading and
welding for a while. Where the file says up front how many triangles it holds — a binary
STL's count, a PLY's or OFF's face element — the peak can be estimated before anything is
read, and the file refused at once with the estimate and the limit in the message, which
tells the user what to ask for. Formats that do not say (OBJ, ASCII STL, 3MF, glTF) are
read as before, still under the cap.

The rate is measured (`python -m bench`, `--timings`, issue 28): the full default check,
the exact crossing test included, peaks at 440-490 bytes a triangle on binary STL from 1M to
20M triangles and about 360 on binary PLY; `BYTES_PER_TRIANGLE` sits just above the highest,
so a file the estimate refuses would not have fitted.
"""

from __future__ import annotations

import os
import re

#: peak bytes of the full default check per triangle (see the module docstring)
BYTES_PER_TRIANGLE = 500
#: what a worker holds before it reads a file (the interpreter, numpy, the C kernels)
BASE_BYTES = 150 << 20
#: the fewest bytes a PLY or OFF face takes in any encoding (a count and three indices of a
#: byte each; "3 0 1 2" with its newline is eight)
MIN_FACE_BYTES = 4
#: header bytes read to find the counts
HEADER_BYTES = 64 << 10

_PLY_FACE = re.compile(rb"^element\s+face\s+(\d+)\s*$", re.MULTILINE)


def declared_triangles(path: str) -> int | None:
    """Triangles (at least) the file's header declares, or None when its format does not
    say or the header cannot be read (the reader then decides, as always)."""
    lower = path.lower()
    try:
        size = os.path.getsize(path)
        with open(path, "rb") as handle:
            head = handle.read(HEADER_BYTES)
    except OSError:
        return None
    if lower.endswith(".stl") and len(head) >= 84:  # binary: its size says so
        count = int.from_bytes(head[80:84], "little")
        return count if 84 + 50 * count == size else None
    declared = None
    if lower.endswith(".ply") and head.startswith(b"ply"):
        end = head.find(b"end_header")
        found = _PLY_FACE.search(head[:end]) if end >= 0 else None
        declared = int(found.group(1)) if found else None  # a polygon: at least one triangle
    elif lower.endswith(".off"):
        words = re.sub(rb"#[^\n]*", b"", head).split()
        if words and words[0].endswith(b"OFF") and len(words) >= 3 and words[2].isdigit():
            declared = int(words[2])
    # a header may lie: a count the file is too small to hold is the reader's to refuse
    # (truncated), not a memory estimate
    if declared is None or declared * MIN_FACE_BYTES > size:
        return None
    return declared


def estimated_peak(path: str) -> tuple[int, int] | None:
    """(bytes, triangles): the estimated peak of checking `path`, from its header; None
    when the header does not say how many triangles it holds."""
    triangles = declared_triangles(path)
    if triangles is None:
        return None
    return BASE_BYTES + BYTES_PER_TRIANGLE * triangles, triangles


def refusal(path: str, limit: int) -> str | None:
    """MC008's message when the estimated peak of `path` is above `limit` bytes (0: no
    limit), else None."""
    if not limit:
        return None
    estimate = estimated_peak(path)
    if estimate is None or estimate[0] <= limit:
        return None
    peak, triangles = estimate
    return (
        f"checking its {triangles:,} triangles needs about {_gib(peak)} at the peak "
        f"({BYTES_PER_TRIANGLE} bytes a triangle), above --max-memory {_gib(limit)} per "
        "worker: not read (raise --max-memory, use fewer --jobs, or a bigger machine)"
    )


def _gib(n: int) -> str:
    return f"{n / (1 << 30):.1f} GiB" if n >= 1 << 30 else f"{n / (1 << 20):.0f} MiB"
