"""Whole-buffer helpers for the text formats (OBJ, ASCII PLY, OFF, ASCII STL).

Text is tokenised once with `bytes.split` (C speed) and every token gets its line number from
one cumulative sum over the byte array, so readers index tokens with numpy instead of looping
over lines in Python.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from meshcheck.errors import MeshReadError

_WHITESPACE = np.zeros(256, dtype=bool)
_WHITESPACE[[9, 10, 11, 12, 13, 32]] = True  # exactly the set bytes.split() splits on
_CONTINUATION = re.compile(rb"\\[ \t]*\n")


def normalise_text(data: bytes, fmt: str) -> tuple[bytes, tuple[str, ...]]:
    """Return text with LF line ends, no BOM, continuations joined; plus notes on what was seen.

    UTF-16/32 files are refused with MC012 (no mesh format is defined in them); CR-only and
    mixed line endings are accepted.
    """
    notes: list[str] = []
    if data.startswith((b"\xff\xfe", b"\xfe\xff")) or (
        len(data) >= 4 and data[1:4:2] == b"\x00\x00" and data[0:1] != b"\x00"
    ):
        raise MeshReadError("MC012", f"text is UTF-16 encoded; {fmt.upper()} must be ASCII/UTF-8")
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
        notes.append("UTF-8 byte order mark skipped")
    if b"\r" in data:
        crlf = b"\r\n" in data
        data = data.replace(b"\r\n", b"\n").replace(b"\r", b"\n")
        notes.append("CRLF line endings" if crlf else "CR line endings")
    if b"\\" in data:
        joined = _CONTINUATION.sub(b" ", data)
        if joined != data:
            notes.append("backslash line continuations joined")
            data = joined
    return data, tuple(notes)


def strip_comments(data: bytes, marker: bytes = b"#") -> bytes:
    """Blank out everything from `marker` to the end of its line, keeping line structure."""
    if marker not in data:
        return data
    return re.sub(re.escape(marker) + rb"[^\n]*", b"", data)


@dataclass(frozen=True)
class Tokens:
    """All whitespace-separated tokens of a text and the 0-based line each one is on."""

    words: list[bytes]
    line: np.ndarray  # int64, same length as words
    n_lines: int


def tokenize(data: bytes) -> Tokens:
    """Split `data` into tokens with their line numbers, vectorised over the whole buffer."""
    words = data.split()
    if not data:
        return Tokens(words, np.zeros(0, dtype=np.int64), 0)
    raw = np.frombuffer(data, dtype=np.uint8)
    space = _WHITESPACE[raw]
    starts = np.flatnonzero(~space & np.concatenate(([True], space[:-1])))
    line_before = np.cumsum(raw == 10, dtype=np.int64)
    lines = line_before[starts]
    return Tokens(words, lines, int(line_before[-1]) + 1)


def to_float(words: list[bytes], what: str) -> np.ndarray:
    """Parse number tokens as float64; a bad token is MC001 naming its text."""
    try:
        return np.array(words, dtype=np.float64)
    except ValueError:
        bad = _first_bad(words, float)
        raise MeshReadError("MC001", f"{what}: not a number: {bad!r}") from None


def to_int(words: list[bytes], what: str) -> np.ndarray:
    """Parse integer tokens as int64; a non-integer or a huge integer is MC001."""
    try:
        return np.array(words, dtype=np.int64)
    except (ValueError, OverflowError):
        bad = _first_bad(words, int)
        raise MeshReadError("MC001", f"{what}: not an integer index: {bad!r}") from None


def _first_bad(words: list[bytes], kind: type) -> str:
    """Find the first token that does not parse (only called on the error path)."""
    for word in words:
        try:
            value = kind(word)
            if kind is int and not -(2**63) <= value < 2**63:
                raise OverflowError
        except (ValueError, OverflowError):
            return word[:40].decode("utf-8", "replace")
    return "?"


def fan_triangulate(sizes: np.ndarray, flat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fan-triangulate polygons given their sizes and concatenated indices.

    Returns (faces (T,3), source polygon of each triangle). Polygons with fewer than 3
    indices produce no triangle (the caller reports them).
    """
    sizes = sizes.astype(np.int64, copy=False)
    starts = np.concatenate(([0], np.cumsum(sizes)[:-1])) if sizes.size else sizes
    n_tri = np.maximum(sizes - 2, 0)
    total = int(n_tri.sum())
    if total == 0:
        return np.zeros((0, 3), dtype=np.int64), np.zeros(0, dtype=np.int64)
    poly = np.repeat(np.arange(sizes.size, dtype=np.int64), n_tri)
    first_tri = np.concatenate(([0], np.cumsum(n_tri)[:-1]))
    k = np.arange(total, dtype=np.int64) - first_tri[poly]  # 0..n-3 within its polygon
    base = starts[poly]
    faces = np.stack([flat[base], flat[base + k + 1], flat[base + k + 2]], axis=1)
    return faces, poly


def polygon_size_counts(sizes: np.ndarray) -> dict[int, int]:
    """Histogram of polygon sizes as a plain dict (for source facts)."""
    if sizes.size == 0:
        return {}
    values, counts = np.unique(sizes, return_counts=True)
    return {int(v): int(c) for v, c in zip(values, counts, strict=True)}
