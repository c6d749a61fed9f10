"""Property fuzzing of every reader on mutated and truncated bytes of the shipped fixtures.

Why: hand-written hostile cases cover the failures we thought of; mutation finds the rest.
Each reader gets bytes (no file system) built from a real fixture by a few random edits —
truncation, bit flips, inserted or deleted runs, duplicated slices, hostile numbers written
over digits or binary words — and must either return a Mesh that satisfies the invariants
(vertices float64 (V,3), faces int64 (F,3) with indices in 0..V-1, one source record per
triangle) or raise MeshReadError with a catalogue code. Any other exception, a warning
(pytest turns them into errors), or an allocation far beyond the input's size fails.
A smaller run pushes the same inputs through `meshcheck.check_file`, which must never answer
MC090. The runs are derandomised and bounded (CI); `fuzz/` holds the open-ended harness.
"""

from __future__ import annotations

import os
import struct
import tempfile
import tracemalloc
from importlib import import_module

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import meshcheck
from meshcheck.checks import BY_CODE
from meshcheck.model import MeshReadError
from tests.conftest import FIXTURES

READERS = {
    "stl": ("meshcheck.io.stl", "read_stl"),
    "obj": ("meshcheck.io.obj", "read_obj"),
    "ply": ("meshcheck.io.ply", "read_ply"),
    "off": ("meshcheck.io.off", "read_off"),
}
SEEDS = {
    fmt: sorted(
        {p.read_bytes() for p in [*FIXTURES.glob(f"*.{fmt}"), *FIXTURES.glob(f"hostile/*.{fmt}")]}
        - {b""}
    )
    for fmt in READERS
}
HOSTILE_TEXT = [
    b"0", b"-1", b"-0", b"1.5", b"nan", b"-inf", b"1e308", b"1e-320", b"4294967295",
    b"2147483648", b"9223372036854775808", b"1180591620717411303424", b"\x00", b"#", b"\\\n",
    b"\r", b"\xff\xfe", b"end_header", b"endsolid", b"facet", b"f", b"v", b"element face 9",
]  # fmt: skip
HOSTILE_WORDS = [
    struct.pack("<I", 0xFFFFFFFF), struct.pack("<I", 0x7FFFFFFF), struct.pack("<I", 10**9),
    struct.pack("<i", -1), struct.pack("<f", float("nan")), struct.pack("<f", float("inf")),
    struct.pack("<f", 3.4e38), struct.pack("<f", 1e-45), b"\xff", b"\x00" * 4,
    struct.pack("<I", 0x7F800001), struct.pack(">I", 0xFF800001),  # signalling NaNs
]  # fmt: skip
LIMIT = 64 << 20  # bytes a reader may allocate beyond a few hundred per input byte
FUZZ = settings(
    max_examples=150,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


@st.composite
def mutated(draw: st.DrawFn, fmt: str) -> bytes:
    data = bytearray(draw(st.sampled_from(SEEDS[fmt])))
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["truncate", "flip", "insert", "delete", "dup", "text", "word"]))
        at = draw(st.integers(0, len(data)))
        if op == "truncate":
            del data[at:]
        elif op == "flip" and data:
            at = min(at, len(data) - 1)
            data[at] ^= 1 << draw(st.integers(0, 7))
        elif op == "insert":
            data[at:at] = draw(st.binary(min_size=1, max_size=16))
        elif op == "delete":
            del data[at : at + draw(st.integers(1, 64))]
        elif op == "dup":
            size = draw(st.integers(1, 200))
            data[at:at] = data[at : at + size]
        elif op == "text":
            data[at : at + draw(st.integers(0, 3))] = draw(st.sampled_from(HOSTILE_TEXT))
        else:
            word = draw(st.sampled_from(HOSTILE_WORDS))
            data[at : at + len(word)] = word
    return bytes(data)


def read(fmt: str, data: bytes):
    module, function = READERS[fmt]
    return getattr(import_module(module), function)(data)


def check_invariants(mesh) -> None:
    vertices, faces = mesh.vertices, mesh.faces
    assert vertices.dtype == np.float64 and vertices.ndim == 2 and vertices.shape[1] == 3
    assert faces.dtype == np.int64 and faces.ndim == 2 and faces.shape[1] == 3
    if faces.size:
        assert faces.min() >= 0 and faces.max() < vertices.shape[0]
    if mesh.face_source is not None:
        assert mesh.face_source.shape == (faces.shape[0],)
        if faces.size:
            assert mesh.face_source.min() >= 0 and mesh.face_source.max() < mesh.source.polygons
    if mesh.stored_normals is not None:
        assert mesh.stored_normals.shape == faces.shape
    assert mesh.source.short_faces <= mesh.source.polygons
    assert mesh.source.trailing_bytes >= 0


def fuzz_one(fmt: str, data: bytes) -> None:
    tracemalloc.start()
    try:
        mesh = read(fmt, data)
    except MeshReadError as error:
        assert error.code in BY_CODE and error.code < "MC100", error.code
        assert error.message
        mesh = None
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    assert peak < LIMIT + 400 * len(data), f"{fmt}: {peak} bytes for {len(data)} input bytes"
    if mesh is not None:
        check_invariants(mesh)


@FUZZ
@given(data=mutated("stl"))
def test_fuzz_stl(data: bytes) -> None:
    fuzz_one("stl", data)


@FUZZ
@given(data=mutated("obj"))
def test_fuzz_obj(data: bytes) -> None:
    fuzz_one("obj", data)


@FUZZ
@given(data=mutated("ply"))
def test_fuzz_ply(data: bytes) -> None:
    fuzz_one("ply", data)


@FUZZ
@given(data=mutated("off"))
def test_fuzz_off(data: bytes) -> None:
    fuzz_one("off", data)


@settings(FUZZ, max_examples=40)
@given(fmt=st.sampled_from(sorted(READERS)), data=st.data())
def test_fuzzed_files_never_make_an_internal_error(fmt: str, data: st.DataObject) -> None:
    payload = data.draw(mutated(fmt))
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, f"fuzz.{fmt}")
        with open(path, "wb") as handle:
            handle.write(payload)
        report = meshcheck.check_file(path)
    assert not (report.error and report.error["code"] == "MC090"), report.error


def outcome(fmt: str, data: bytes):
    """What a reader makes of `data`: its error, or the arrays and facts of its mesh."""
    try:
        mesh = read(fmt, data)
    except MeshReadError as error:
        return ("error", error.code, error.message)
    return (
        "mesh",
        mesh.vertices.tobytes(),
        mesh.faces.tobytes(),
        None if mesh.face_source is None else mesh.face_source.tobytes(),
        mesh.source,
    )


@settings(FUZZ, max_examples=100)
@given(fmt=st.sampled_from(["obj", "off", "ply"]), data=st.data())
def test_fast_paths_agree_with_the_token_paths(fmt: str, data: st.DataObject) -> None:
    """The C-parsed fast path (np.loadtxt) and the token path read every input alike."""
    from unittest import mock

    payload = data.draw(mutated(fmt))
    fast = outcome(fmt, payload)
    with mock.patch(f"meshcheck.io.{fmt}.fast_table", lambda *args, **kwargs: None):
        slow = outcome(fmt, payload)
    assert fast == slow
