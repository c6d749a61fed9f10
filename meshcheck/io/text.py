"""Whole-buffer helpers for the text formats (OBJ, ASCII PLY, OFF, ASCII STL).

Text is tokenised once with `bytes.split` (C speed) and every token gets its line number and
byte offset from one pass over the byte array, so readers index tokens with numpy instead of
looping over lines in Python. The helpers also hold the rules every text reader shares: which
encodings and line endings are accepted (and said), how a bad number is reported (with its
line), and how a token taken from a hostile file is shown in a message (escaped, capped).
"""

from __future__ import annotations

import io
import re
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from meshcheck.model import MeshReadError

_WHITESPACE = np.zeros(256, dtype=bool)
_WHITESPACE[[9, 10, 11, 12, 13, 32]] = True  # exactly the set bytes.split() splits on
_CONTINUATION = re.compile(rb"\\[ \t]*\n")
_INTEGER = re.compile(rb"^[+-]?[0-9]+$")
_CONTROL = re.compile(rb"[\x00-\x08\x0e-\x1f\x7f]")
_BOMS = (
    (b"\xff\xfe\x00\x00", "UTF-32 LE"),
    (b"\x00\x00\xfe\xff", "UTF-32 BE"),
    (b"\xff\xfe", "UTF-16 LE"),
    (b"\xfe\xff", "UTF-16 BE"),
)
#: NUL-byte pattern by position mod 4 of ASCII text in a wide encoding (True = always NUL)
_WIDE = (
    ((False, True, True, True), "UTF-32 LE"),
    ((True, True, True, False), "UTF-32 BE"),
    ((False, True, False, True), "UTF-16 LE"),
    ((True, False, True, False), "UTF-16 BE"),
)

Where = Callable[[int], str]


def shown(token: bytes, limit: int = 40) -> str:
    """A token from the file as it may appear in a message: escaped and capped."""
    text = token[:limit].decode("utf-8", "backslashreplace")
    return repr(text + ("…" if len(token) > limit else ""))


def wide_encoding(data: bytes) -> str | None:
    """'UTF-16 LE' etc. when `data` is text in a 2- or 4-byte encoding, else None.

    A byte order mark decides; without one, ASCII text in UTF-16/32 shows NUL bytes at fixed
    positions mod 4, which a few NULs in a comment of an 8-bit file never do.
    """
    for bom, name in _BOMS:
        if data.startswith(bom):
            return name
    head = data[:4096]
    sample = np.frombuffer(head[: len(head) - len(head) % 4], dtype=np.uint8)
    if sample.size < 8:
        return None
    nul = (sample.reshape(-1, 4) == 0).mean(axis=0)
    for pattern, name in _WIDE:
        if all(
            (share > 0.75) if zero else (share < 0.25)
            for share, zero in zip(nul, pattern, strict=True)
        ):
            return name
    return None


def normalise_text(
    data: bytes, fmt: str, *, comment: bytes | None = None, continuations: bool = False
) -> tuple[bytes, tuple[str, ...]]:
    """Return text with LF line ends and no BOM; plus notes on what was seen.

    UTF-16/32 files are refused with MC012 (no mesh format is defined in them); CR-only and
    mixed line endings are accepted. `comment` blanks comments (before continuations are
    looked for, so a comment ending in a backslash does not swallow the next line).
    `continuations` joins backslash-continued lines (OBJ); line numbers survive, because a
    joined line is followed by as many empty lines as it swallowed.
    """
    notes: list[str] = []
    wide = wide_encoding(data)
    if wide:
        raise MeshReadError(
            "MC012",
            f"text is {wide} encoded; {fmt.upper()} must be ASCII/UTF-8 (re-save it as UTF-8)",
        )
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
        notes.append("UTF-8 byte order mark skipped")
    if b"\r" in data:
        crlf = data.count(b"\r\n")
        lone = data.count(b"\r") - crlf
        data = data.replace(b"\r\n", b"\n").replace(b"\r", b"\n")
        if crlf and (lone or data.count(b"\n") > crlf + 1):
            notes.append("mixed line endings")
        else:
            notes.append("CRLF line endings" if crlf else "CR line endings")
    if comment is not None:
        data = strip_comments(data, comment)
    if continuations and b"\\" in data and _CONTINUATION.search(data):
        data = join_continuations(data)
        notes.append("backslash line continuations joined")
    return data, tuple(notes)


def join_continuations(data: bytes) -> bytes:
    """Join lines ending in a backslash to the next, in linear time, keeping line numbers."""
    pieces = _CONTINUATION.split(data)
    out = [pieces[0]]
    owed = 0
    for piece in pieces[1:]:  # one iteration per continuation, not per line
        owed += 1
        newline = piece.find(b"\n")
        if newline < 0:
            out.append(b" " + piece)
        else:
            out.append(b" " + piece[:newline] + b"\n" * owed + piece[newline:])
            owed = 0
    if owed:
        out.append(b"\n" * owed)
    return b"".join(out)


def strip_comments(data: bytes, marker: bytes = b"#") -> bytes:
    """Blank out everything from `marker` to the end of its line, keeping line structure."""
    if marker not in data:
        return data
    return re.sub(re.escape(marker) + rb"[^\n]*", b"", data)


@dataclass(frozen=True)
class Tokens:
    """All whitespace-separated tokens of a text, the 0-based line and byte offset of each."""

    words: list[bytes]
    line: np.ndarray  # int64, same length as words
    start: np.ndarray  # int64 byte offset of each token in the text
    n_lines: int
    size: int  # length of the text in bytes

    def where(self, offset: int = 0) -> Where:
        """A message helper: token k (counted from `offset`) -> 'line N'."""
        return lambda k: f"line {int(self.line[offset + k]) + 1}"


def tokenize(data: bytes) -> Tokens:
    """Split `data` into tokens with their line numbers, vectorised over the whole buffer."""
    words = data.split()
    if not data:
        empty = np.zeros(0, dtype=np.int64)
        return Tokens(words, empty, empty, 0, 0)
    raw = np.frombuffer(data, dtype=np.uint8)
    space = _WHITESPACE[raw]
    begins = ~space
    begins[1:] &= space[:-1]
    starts = np.flatnonzero(begins)
    newlines = np.flatnonzero(raw == 10)
    lines = np.searchsorted(newlines, starts)  # newlines before each token
    return Tokens(
        words, lines.astype(np.int64), starts.astype(np.int64), newlines.size + 1, raw.size
    )


def to_float(words: list[bytes], what: str, where: Where | None = None) -> np.ndarray:
    """Parse number tokens as float64; a bad token is MC001 naming its text and line."""
    try:
        return np.array(words, dtype=np.float64)
    except (ValueError, TypeError):
        k, bad = _first_bad(words, float)
        place = f" on {where(k)}" if where else ""
        raise MeshReadError("MC001", f"{what}{place}: not a number: {shown(bad)}") from None


def to_int(
    words: list[bytes], what: str, where: Where | None = None, huge_code: str = "MC003"
) -> np.ndarray:
    """Parse integer tokens as int64.

    A token that is not an integer is MC001; an integer beyond 64 bits is `huge_code`
    (MC003 for vertex indices: it is out of range of any mesh). Both name the token and line.
    """
    try:
        return np.array(words, dtype=np.int64)
    except (ValueError, OverflowError, TypeError):
        k, bad = _first_bad(words, int)
        place = f" on {where(k)}" if where else ""
        if _INTEGER.match(bad):
            raise MeshReadError(
                huge_code, f"{what}{place}: {bad[:80].decode()} is out of range (beyond 64 bits)"
            ) from None
        raise MeshReadError("MC001", f"{what}{place}: not an integer: {shown(bad)}") from None


def _first_bad(words: list[bytes], kind: type) -> tuple[int, bytes]:
    """Find the first token that does not parse (only called on the error path)."""
    for k, word in enumerate(words):
        try:
            value = kind(word)
            if kind is int and not -(2**63) <= value < 2**63:
                raise OverflowError
        except (ValueError, OverflowError):
            return k, word
    return 0, b"?"


def nonblank_lines(text: bytes) -> tuple[np.ndarray, np.ndarray]:
    """Byte offsets (start, end before the newline) of the lines that hold a token."""
    raw = np.frombuffer(text, dtype=np.uint8)
    newline = np.flatnonzero(raw == 10)
    starts = np.concatenate(([0], newline + 1))
    ends = np.append(newline, raw.size)
    keep = starts < ends
    starts, ends = starts[keep], ends[keep]
    if not starts.size:
        return starts, ends
    has_token = np.logical_or.reduceat(~_WHITESPACE[raw], starts)
    return starts[has_token], ends[has_token]


def first_token_at(text: bytes, start: int, end: int) -> int:
    """Offset of the first token of the line text[start:end] (it holds one)."""
    line = text[start:end]
    return start + len(line) - len(line.lstrip())


def fast_table(
    text: bytes, dtype: type, rows: int, usecols: tuple[int, ...] | None = None
) -> np.ndarray | None:
    """`text` parsed in C as a whitespace table of `rows` rows (np.loadtxt), or None.

    The fast path for the common case (every record one line with the same number of
    numbers): no Python object per token. None means "not such a table" — the caller then
    takes its token path, which accepts the same numbers and reports exactly what is wrong
    and where.
    """
    if rows == 0 or not text.isascii() or _CONTROL.search(text):
        return None  # np.loadtxt splits on str whitespace (NBSP, \x1c…): only plain ASCII
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "input contained no data" and the like
            # numpy 1.x reads "2.5" or an integer beyond 64 bits into an int column through a
            # float, saying so only in this warning: treat it as "not such a table"
            warnings.simplefilter("error", DeprecationWarning)
            # numpy 1.26's stubs have no overload for these arguments (2.x's do)
            table: np.ndarray = np.loadtxt(  # type: ignore[call-overload]
                io.BytesIO(text), dtype=dtype, comments=None, ndmin=2, usecols=usecols
            )
    except (ValueError, OverflowError, IndexError, TypeError, DeprecationWarning):
        return None
    return table if table.shape[0] == rows else None


def quiet_nans(values: np.ndarray) -> np.ndarray:
    """Replace signalling NaNs (binary files may hold any bit pattern) by the quiet NaN, in place.

    A signalling NaN raises "invalid value" in every later arithmetic step; as a quiet NaN it
    is what it means, a coordinate that is not a number (MC004).
    """
    with np.errstate(invalid="ignore", over="ignore"):
        if values.size and np.isfinite(values.sum()):
            return values  # no NaN at all (one pass, no mask)
    nan = np.isnan(values)
    if nan.any():
        values[nan] = np.nan
    return values


def fan_triangulate(sizes: np.ndarray, flat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fan-triangulate polygons given their sizes and concatenated indices.

    Returns (faces (T,3), source polygon of each triangle). Polygons with fewer than 3
    indices produce no triangle (the caller reports them).
    """
    sizes = sizes.astype(np.int64, copy=False)
    if sizes.size and flat.size == 3 * sizes.size and bool((sizes == 3).all()):
        # only triangles (most files): the records are the faces, nothing to fan out
        faces = flat.astype(np.int64).reshape(-1, 3)  # a copy, as the general path makes
        return faces, np.arange(sizes.size, dtype=np.int64)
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


def first_out_of_range(flat: np.ndarray, n_vertices: int, sizes: np.ndarray) -> tuple[int, int]:
    """(polygon record, flat position) of the first index outside 0..n_vertices-1, or (-1, -1)."""
    if not flat.size:
        return -1, -1
    bad = (flat < 0) | (flat >= n_vertices)
    if not bad.any():
        return -1, -1
    k = int(np.argmax(bad))
    return int(np.searchsorted(np.cumsum(sizes), k, side="right")), k


def polygon_size_counts(sizes: np.ndarray) -> dict[int, int]:
    """Histogram of polygon sizes as a plain dict (for source facts)."""
    if sizes.size == 0:
        return {}
    values, counts = np.unique(sizes, return_counts=True)
    return {int(v): int(c) for v, c in zip(values, counts, strict=True)}


def number_lines(prefix: str, rows: np.ndarray) -> list[str]:
    return [prefix + " ".join(repr(x) for x in row) for row in rows.tolist()]
