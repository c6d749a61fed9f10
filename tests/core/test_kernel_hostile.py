"""Every C kernel called directly with hostile arguments answers with a Python exception.

The kernels are reached through kernels.py and self_intersections.py, which pass well-formed
arrays; but they are importable functions, and a bad argument that reached a loop would write
out of bounds or abort the interpreter rather than raise. Each kernel's calls run in a child
interpreter (one per kernel), so a crash fails the test naming the call that crashed instead of
killing pytest. scripts/sanitize.sh runs this file under AddressSanitizer and UBSan.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from meshcheck.core import kernels

# Shared by every child: small valid arguments each case spoils one way.
PRELUDE = """
import numpy as np
from meshcheck.core import _ckernels as c

I = lambda *a: np.array(a, dtype=np.int64)
TRI = np.array([[0, 1, 2]], dtype=np.int64)
PTS = np.eye(3)

def group_args(n=2, **kw):
    a = dict(bits=np.zeros((n, 3), np.uint64), singles=b"", as_float=False,
             group=np.empty(n, np.int64))
    a.update(kw)
    return a["bits"], a["singles"], a["as_float"], a["group"]

def measures(faces=TRI, points=PTS, centre=np.zeros(3), n=None, **out):
    n = len(faces) if n is None else n
    o = dict(twice_area=np.empty(n), lengths=np.empty((n, 3)),
             angle_sum=np.empty(len(points)), normal=np.empty((n, 3)), volume=np.empty(n))
    o.update(out)
    return (points, faces, centre, o["twice_area"], o["lengths"], o["angle_sum"],
            o["normal"], o["volume"])

def filter_args(**kw):
    a = dict(Vt=PTS.copy(), Vb=PTS.copy(), F=TRI, f0=0, f1=1,
             box=np.empty((1, 6), np.float32), ext=np.empty(1), axis=np.empty(1, np.int8),
             orient=np.empty(1, np.int8))
    a.update(kw)
    return tuple(a[k] for k in ("Vt", "Vb", "F", "f0", "f1", "box", "ext", "axis", "orient"))

# a grid of 4 x 4 x 4 cells of 0.25 holding two overlapping boxes
BOX = np.array([[0, 0, 0, .5, .5, .5], [.25, .25, .25, .75, .75, .75]], np.float32)

def grid(box=BOX, level=None, lv=0, origin=None, inv=4.0, dims=None):
    level = np.zeros(len(box), np.int8) if level is None else level
    origin = np.zeros(3) if origin is None else origin
    dims = I(4, 4, 4) if dims is None else dims
    return box, level, lv, origin, inv, dims

def dense(*slab, cells=64, cnt=None, mark=None, **kw):
    cnt = np.zeros(cells, np.int32) if cnt is None else cnt
    mark = np.zeros(cells, np.uint8) if mark is None else mark
    return c.si_level_entries_dense(*grid(**kw), cnt, mark, *slab)

def pairs_args(**kw):
    # one bucket holding faces 0 and 1, boxes overlapping, corners completing each other: an
    # edge of face 1 pierces face 0
    a = dict(starts=I(0, 2), face=I(0, 1), corner=np.array([7, 7], np.uint8),
             native=np.array([1, 1], np.bool_), box=np.array([[0, 0, 0, 1, 1, 1]] * 2, np.float32),
             grp=np.zeros(0, np.int64), idx=np.array([[0, 1, 2], [3, 4, 5]], np.int64),
             Vt=np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [.2, .2, -1], [.2, .2, 1], [.3, .1, 1]]),
             axis=np.array([2, 2], np.int8), orient=np.array([1, 1], np.int8), b0=0, b1=1)
    a.update(kw)
    return tuple(a[k] for k in ("starts", "face", "corner", "native", "box", "grp", "idx", "Vt",
                                "axis", "orient", "b0", "b1"))

def frontier_args(**kw):
    # a hierarchy of two leaves under one root over one face at the origin (boxes and disks
    # of zero size there), one query at distance 1 with room for it
    a = dict(packed=np.zeros((3, 14)), starts=I(0, 2, 3), leaves=np.zeros((2, 4), np.int64),
             centre=np.zeros((1, 3)), unit=np.array([[0.0, 0.0, 1.0]]), radius=np.zeros(1),
             C=np.array([[0.0, 0.0, 1.0]]), limit2=np.array([4.0]), tighten=0, disk_only=0,
             disk_levels=8)
    a.update(kw)
    return tuple(a[k] for k in ("packed", "starts", "leaves", "centre", "unit", "radius", "C",
                                "limit2", "tighten", "disk_only", "disk_levels"))

def shrink_args(**kw):
    # a 4 x 4 mm plate 2 mm thick (the hierarchy printability builds), one sample at the
    # centre of its bottom looking down, from a guess of 0.5: the inscribed ball has radius 1
    # and touches the top at (2, 2, 2)
    from meshcheck.core import printability as pr
    V = np.array([[x, y, z] for x in (0, 4) for y in (0, 4) for z in (0, 2)], float)
    F = np.array([[0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3], [0, 1, 3], [0, 3, 2],
                  [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6]])
    tree = dict(zip(("packed", "starts", "leaves", "centre", "unit", "radius", "corners"),
                    pr._Hierarchy(V, F).search_arrays()))
    a = dict(tree, p=np.array([[2.0, 2.0, 0.0]]), n=np.array([[0.0, 0.0, -1.0]]),
             r=np.array([0.5]), upper=np.zeros(1, np.bool_), floor=np.zeros(1),
             done=np.zeros(1, np.bool_), cap=10.0, rounds=64, grow=1.5, rel_tol=1e-7,
             disk_only=3, disk_levels=8, local=2.0, crowd=96, out_r=np.empty(1),
             out_q=np.empty((1, 3)))
    a.update(kw)
    return tuple(a[k] for k in ("packed", "starts", "leaves", "centre", "unit", "radius",
                                "corners", "p", "n", "r", "upper", "floor", "done", "cap",
                                "rounds", "grow", "rel_tol", "disk_only", "disk_levels", "local",
                                "crowd", "out_r", "out_q"))

def shrunk(**kw):
    args = shrink_args(**kw)
    c.bvh_shrink(*args)
    return args[-2].tolist(), args[-1].tolist()

def disks_args(**kw):
    # one level of one node: the right triangle (0,0,0), (1,0,0), (0,1,0)
    corners = np.array([[0.0, 0, 0, 1, 0, 0, 0, 1, 0]])
    a = dict(corners=corners, sums=corners.reshape(1, 3, 3).sum(axis=1),
             normal=np.array([[0.0, 0.0, 1.0]]), begin=I(0), frame=np.empty((1, 6)),
             size=np.empty((1, 2)))
    a.update(kw)
    return tuple(a[k] for k in ("corners", "sums", "normal", "begin", "frame", "size"))

def disks(**kw):
    n = len(kw.get("begin", [0]))
    kw.setdefault("frame", np.empty((n, 6)))
    kw.setdefault("size", np.empty((n, 2)))
    a = disks_args(**kw)
    c.bvh_disks(*a)
    return a[4], a[5]
"""

# kernel -> [(what is wrong, the call, the outcome: an exception's name or OK)]. OK cases check
# exact results where a hostile value has a defined answer.
CASES: dict[str, list[tuple[str, str, str]]] = {
    "group_rows": [
        ("valid", "assert c.group_rows(*group_args()) == 1", "OK"),
        ("no arguments", "c.group_rows()", "TypeError"),
        ("bits not a buffer", "c.group_rows(None, b'', False, np.empty(2, np.int64))", "TypeError"),
        (
            "bits float32",
            "c.group_rows(*group_args(bits=np.zeros((2, 3), np.float32)))",
            "TypeError",
        ),
        ("bits big-endian", "c.group_rows(*group_args(bits=np.zeros((2, 3), '>u8')))", "TypeError"),
        (
            "bits (n, 2)",
            "c.group_rows(*group_args(bits=np.zeros((3, 2), np.uint64)))",
            "ValueError",
        ),
        (
            "bits strided",
            "c.group_rows(*group_args(bits=np.zeros((4, 3), np.uint64)[::2]))",
            "ValueError",
        ),
        ("group int32", "c.group_rows(*group_args(group=np.empty(2, np.int32)))", "TypeError"),
        ("group too short", "c.group_rows(*group_args(group=np.empty(1, np.int64)))", "ValueError"),
        (
            "group read-only",
            "c.group_rows(*group_args(group=np.frombuffer(bytes(16), np.int64)))",
            "TypeError",
        ),
        (
            "singles too short",
            "c.group_rows(*group_args(singles=np.zeros(1, np.bool_)))",
            "ValueError",
        ),
        ("singles float", "c.group_rows(*group_args(singles=np.zeros(2)))", "TypeError"),
        (
            "group over bits",
            "b = np.zeros((2, 3), np.uint64); c.group_rows(b, b'', False, "
            "b.view(np.int64).reshape(-1)[:2])",
            "ValueError",
        ),
    ],
    "edge_table": [
        ("valid", "assert len(c.edge_table(TRI, 3)) == 11", "OK"),
        ("negative n_vertices", "c.edge_table(TRI, -5)", "ValueError"),
        ("index past n_vertices", "c.edge_table(TRI, 2)", "ValueError"),
        ("negative index", "c.edge_table(I(0, 1, -1).reshape(1, 3), 3)", "ValueError"),
        ("n_vertices past Py_ssize_t", "c.edge_table(TRI, 2**70)", "OverflowError"),
        ("n_vertices NaN", "c.edge_table(TRI, float('nan'))", "TypeError"),
        ("n_vertices too big to allocate", "c.edge_table(TRI, 2**62)", "MemoryError"),
        ("faces float64", "c.edge_table(np.eye(3), 3)", "TypeError"),
        ("faces (n, 4)", "c.edge_table(np.zeros((3, 4), np.int64), 3)", "ValueError"),
        ("faces flat", "c.edge_table(I(0, 1, 2), 3)", "ValueError"),
    ],
    "components": [
        (
            "valid",
            "lab = np.empty(3, np.int64); assert c.components(3, I(0), I(2), lab) == 2",
            "OK",
        ),
        ("negative n", "c.components(-1, I(), I(), np.empty(0, np.int64))", "ValueError"),
        ("labels not n", "c.components(3, I(0), I(1), np.empty(2, np.int64))", "ValueError"),
        ("a and b differ", "c.components(3, I(0, 1), I(1), np.empty(3, np.int64))", "ValueError"),
        ("index past n", "c.components(3, I(0), I(3), np.empty(3, np.int64))", "ValueError"),
        ("negative index", "c.components(3, I(-1), I(0), np.empty(3, np.int64))", "ValueError"),
        (
            "a int32",
            "c.components(3, np.zeros(1, np.int32), I(0), np.empty(3, np.int64))",
            "TypeError",
        ),
        ("labels over a", "a = I(0, 1, 2); c.components(3, a, I(1, 2, 0), a)", "ValueError"),
    ],
    "corner_fans": [
        ("valid", "assert c.corner_fans(TRI, 3)[1] == 3", "OK"),
        ("negative n_vertices", "c.corner_fans(TRI, -1)", "ValueError"),
        ("n_vertices past 32 bits", "c.corner_fans(TRI, 2**31)", "ValueError"),
        ("index past n_vertices", "c.corner_fans(TRI, 2)", "ValueError"),
        ("faces uint64", "c.corner_fans(TRI.astype(np.uint64), 3)", "TypeError"),
    ],
    "face_measures": [
        ("valid", "assert c.face_measures(*measures()) is True", "OK"),
        (
            "index past points",
            "c.face_measures(*measures(faces=I(0, 1, 3).reshape(1, 3)))",
            "ValueError",
        ),
        ("outputs too short", "c.face_measures(*measures(n=0))", "ValueError"),
        ("centre of 2", "c.face_measures(*measures(centre=np.zeros(2)))", "ValueError"),
        (
            "points float32",
            "c.face_measures(*measures(points=PTS.astype(np.float32)))",
            "TypeError",
        ),
        ("lengths flat", "c.face_measures(*measures(lengths=np.empty(3)))", "ValueError"),
        (
            "angle_sum over faces",
            "buf = np.zeros(3); f = buf.view(np.int64).reshape(1, 3); "
            "c.face_measures(*measures(faces=f, angle_sum=buf))",
            "ValueError",
        ),
    ],
    "faces_by_first_vertex": [
        (
            "valid",
            "o = np.empty(1, np.int64); out = np.empty((1, 3), np.int64); "
            "c.faces_by_first_vertex(I(2, 1, 0), TRI, o, out); assert out.tolist() == [[2, 1, 0]]",
            "OK",
        ),
        (
            "rank past its length",
            "c.faces_by_first_vertex(I(0, 1, 3), TRI, np.empty(1, np.int64), np.empty((1, 3), "
            "np.int64))",
            "ValueError",
        ),
        (
            "face past rank",
            "c.faces_by_first_vertex(I(0, 1), TRI, np.empty(1, np.int64), np.empty((1, 3), "
            "np.int64))",
            "ValueError",
        ),
        (
            "order too long",
            "c.faces_by_first_vertex(I(0, 1, 2), TRI, np.empty(2, np.int64), np.empty((1, 3), "
            "np.int64))",
            "ValueError",
        ),
        (
            "out over faces",
            "f = TRI.copy(); c.faces_by_first_vertex(I(0, 1, 2), f, np.empty(1, np.int64), f)",
            "ValueError",
        ),
        (
            "out float",
            "c.faces_by_first_vertex(I(0, 1, 2), TRI, np.empty(1, np.int64), np.empty((1, 3)))",
            "TypeError",
        ),
    ],
    "bounding_box": [
        ("valid", "assert c.bounding_box(PTS + 1, b'')[1] == (1.0, 1.0, 1.0)", "OK"),
        ("used too short", "c.bounding_box(PTS, np.ones(2, np.bool_))", "ValueError"),
        ("points (n, 2)", "c.bounding_box(np.ones((3, 2)), b'')", "ValueError"),
        ("used float", "c.bounding_box(PTS, np.ones(3))", "TypeError"),
    ],
    "si_face_filter": [
        (
            "valid",
            "a = filter_args(); c.si_face_filter(*a); "
            "assert a[7].tolist() == [0] and a[8].tolist() == [1]",
            "OK",
        ),
        ("f1 past the faces", "c.si_face_filter(*filter_args(f1=2))", "ValueError"),
        ("negative f0", "c.si_face_filter(*filter_args(f0=-1))", "ValueError"),
        ("f0 after f1", "c.si_face_filter(*filter_args(f0=1, f1=0))", "ValueError"),
        (
            "index past Vt",
            "c.si_face_filter(*filter_args(F=I(0, 1, 3).reshape(1, 3)))",
            "ValueError",
        ),
        ("Vb shorter than Vt", "c.si_face_filter(*filter_args(Vb=PTS[:2].copy()))", "ValueError"),
        ("box float64", "c.si_face_filter(*filter_args(box=np.empty((1, 6))))", "TypeError"),
        ("axis uint8", "c.si_face_filter(*filter_args(axis=np.empty(1, np.uint8)))", "TypeError"),
        (
            "ext over Vb",
            "v = PTS.copy(); c.si_face_filter(*filter_args(Vb=v, ext=v.reshape(-1)[:1]))",
            "ValueError",
        ),
    ],
    "si_box_stats": [
        ("valid", "assert c.si_box_stats(BOX, np.ones(2, np.int8))[0] == 2", "OK"),
        ("orient too short", "c.si_box_stats(BOX, np.ones(1, np.int8))", "ValueError"),
        ("box float64", "c.si_box_stats(BOX.astype(np.float64), np.ones(2, np.int8))", "TypeError"),
    ],
    "si_sort_pairs": [
        (
            "valid",
            "k, v = c.si_sort_pairs(I(2, 1), I(0, 1)); assert np.frombuffer(v, "
            "np.int64).tolist() == [1, 0]",
            "OK",
        ),
        ("negative key", "c.si_sort_pairs(I(1, -1), I(0, 1))", "ValueError"),
        ("lengths differ", "c.si_sort_pairs(I(1, 2), I(0))", "ValueError"),
        ("keys float", "c.si_sort_pairs(np.ones(2), I(0, 1))", "TypeError"),
    ],
    "si_face_levels": [
        (
            "infinite and NaN extents",
            "lvl = np.empty(3, np.int8); c.si_face_levels(np.array([np.inf, np.nan, 4.0]), "
            "np.ones(3, np.int8), 1.0, 63, lvl); assert lvl.tolist() == [62, 0, 2], lvl",
            "OK",
        ),
        (
            "cell zero",
            "c.si_face_levels(np.ones(1), np.ones(1, np.int8), 0.0, 63, np.empty(1, np.int8))",
            "ValueError",
        ),
        (
            "cell NaN",
            "c.si_face_levels(np.ones(1), np.ones(1, np.int8), float('nan'), 63, np.empty(1, "
            "np.int8))",
            "ValueError",
        ),
        (
            "cell negative",
            "c.si_face_levels(np.ones(1), np.ones(1, np.int8), -1.0, 63, np.empty(1, np.int8))",
            "ValueError",
        ),
        (
            "none wraps int8",
            "c.si_face_levels(np.ones(1), np.ones(1, np.int8), 1.0, 200, np.empty(1, np.int8))",
            "ValueError",
        ),
        (
            "none zero",
            "c.si_face_levels(np.ones(1), np.ones(1, np.int8), 1.0, 0, np.empty(1, np.int8))",
            "ValueError",
        ),
        (
            "level int64",
            "c.si_face_levels(np.ones(1), np.ones(1, np.int8), 1.0, 63, np.empty(1, np.int64))",
            "TypeError",
        ),
    ],
    "si_slab_faces": [
        (
            "valid",
            "s, f = c.si_slab_faces(*grid(), I(0, 2, 4)); assert np.frombuffer(s, "
            "np.int64).tolist() == [0, 2, 4]",
            "OK",
        ),
        ("negative dims", "c.si_slab_faces(*grid(dims=I(4, 4, -4)), I(0, 4))", "ValueError"),
        (
            "dims overflowing",
            "c.si_slab_faces(*grid(dims=I(2**40, 2**40, 4)), I(0, 4))",
            "ValueError",
        ),
        ("inv NaN", "c.si_slab_faces(*grid(inv=float('nan')), I(0, 4))", "ValueError"),
        (
            "origin inf",
            "c.si_slab_faces(*grid(origin=np.array([0, 0, np.inf])), I(0, 4))",
            "ValueError",
        ),
        ("box past dims", "c.si_slab_faces(*grid(dims=I(4, 4, 2)), I(0, 2))", "ValueError"),
        (
            "box NaN",
            "b = BOX.copy(); b[0, 5] = np.nan; c.si_slab_faces(*grid(box=b), I(0, 4))",
            "ValueError",
        ),
        (
            "box inverted",
            "b = BOX.copy(); b[1, 5] = 0.0; c.si_slab_faces(*grid(box=b), I(0, 4))",
            "ValueError",
        ),
        ("cuts decreasing", "c.si_slab_faces(*grid(), I(4, 0))", "ValueError"),
        (
            "level int64",
            "c.si_slab_faces(*grid(level=np.zeros(2, np.int64)), I(0, 4))",
            "TypeError",
        ),
    ],
    "si_level_entries": [
        (
            "valid",
            "s = np.frombuffer(c.si_level_entries(*grid())[0], np.int64); assert (len(s), "
            "s[-1]) == (47, 54)",
            "OK",
        ),
        ("zero dims", "c.si_level_entries(*grid(dims=I(0, 4, 4)))", "ValueError"),
        ("negative dims", "c.si_level_entries(*grid(dims=I(-4, 4, 4)))", "ValueError"),
        ("inv zero", "c.si_level_entries(*grid(inv=0.0))", "ValueError"),
        ("box past dims", "c.si_level_entries(*grid(dims=I(2, 4, 4)))", "ValueError"),
        (
            "box below origin",
            "c.si_level_entries(*grid(origin=np.array([.3, 0, 0])))",
            "ValueError",
        ),
        (
            "box inverted",
            "b = BOX.copy(); b[1, 3] = 0.0; c.si_level_entries(*grid(box=b))",
            "ValueError",
        ),
        (
            "box inf",
            "b = BOX.copy(); b[1, 3] = np.inf; c.si_level_entries(*grid(box=b))",
            "ValueError",
        ),
        ("slab past dims", "c.si_level_entries(*grid(), 0, 5)", "ValueError"),
        ("slab inverted", "c.si_level_entries(*grid(), 3, 1)", "ValueError"),
        ("slab negative", "c.si_level_entries(*grid(), -2, 1)", "ValueError"),
        (
            "face list past the faces",
            "c.si_level_entries(*grid(), 0, 4, np.array([2], np.int32))",
            "ValueError",
        ),
        ("face list int64", "c.si_level_entries(*grid(), 0, 4, I(0))", "TypeError"),
        ("level too short", "c.si_level_entries(*grid(level=np.zeros(1, np.int8)))", "ValueError"),
    ],
    "si_level_entries_dense": [
        ("valid", "assert dense()[4] is True", "OK"),
        (
            "stray counts and marks",
            "a = dense(); b = dense(cnt=np.full(64, 1000, np.int32), mark=np.ones(64, "
            "np.uint8)); assert all(bytes(x) == bytes(y) for x, y in zip(a[:4], b[:4]))",
            "OK",
        ),
        ("too few cells", "dense(cells=63)", "ValueError"),
        ("negative dims", "dense(dims=I(4, -4, 4))", "ValueError"),
        ("negative dims, product positive", "dense(dims=I(-4, -4, 4))", "ValueError"),
        ("box past dims", "dense(dims=I(4, 4, 2), cells=32)", "ValueError"),
        ("box inverted", "b = BOX.copy(); b[1, 4] = 0.0; dense(box=b)", "ValueError"),
        ("box NaN", "b = BOX.copy(); b[0, 0] = np.nan; dense(box=b)", "ValueError"),
        ("slab past dims", "dense(0, 5)", "ValueError"),
        ("mark shorter than cnt", "dense(mark=np.zeros(8, np.uint8))", "ValueError"),
        (
            "cnt over mark",
            "m = np.zeros(64 * 4, np.uint8); dense(cnt=m.view(np.int32), mark=m[:64])",
            "ValueError",
        ),
        ("cnt int64", "dense(cnt=np.zeros(64, np.int64))", "TypeError"),
    ],
    "bvh_frontier": [
        (
            "valid: both leaves hold the face",
            "q, f = c.bvh_frontier(*frontier_args()); "
            "assert (np.frombuffer(q, np.int64).tolist(), np.frombuffer(f, np.int64).tolist())"
            " == ([0] * 8, [0] * 8)",
            "OK",
        ),
        (
            "valid: too far for the limit",
            "q, f = c.bvh_frontier(*frontier_args(limit2=np.array([0.5]))); assert len(q) == 0",
            "OK",
        ),
        ("no arguments", "c.bvh_frontier()", "TypeError"),
        (
            "packed float32",
            "c.bvh_frontier(*frontier_args(packed=np.zeros((3, 14), np.float32)))",
            "TypeError",
        ),
        (
            "packed (n, 13)",
            "c.bvh_frontier(*frontier_args(packed=np.zeros((3, 13))))",
            "ValueError",
        ),
        ("starts short of packed", "c.bvh_frontier(*frontier_args(starts=I(0, 2)))", "ValueError"),
        ("starts past packed", "c.bvh_frontier(*frontier_args(starts=I(0, 2, 4)))", "ValueError"),
        (
            "levels not halving",
            "c.bvh_frontier(*frontier_args(packed=np.zeros((4, 14)), starts=I(0, 2, 4)))",
            "ValueError",
        ),
        (
            "leaves not the first level",
            "c.bvh_frontier(*frontier_args(leaves=np.zeros((1, 4), np.int64)))",
            "ValueError",
        ),
        (
            "leaf face past the faces",
            "c.bvh_frontier(*frontier_args(leaves=np.ones((2, 4), np.int64)))",
            "ValueError",
        ),
        (
            "negative leaf face",
            "c.bvh_frontier(*frontier_args(leaves=-np.ones((2, 4), np.int64)))",
            "ValueError",
        ),
        (
            "unit per face missing",
            "c.bvh_frontier(*frontier_args(unit=np.zeros((0, 3))))",
            "ValueError",
        ),
        (
            "a limit per query missing",
            "c.bvh_frontier(*frontier_args(limit2=np.zeros(2)))",
            "ValueError",
        ),
        (
            "queries strided",
            "c.bvh_frontier(*frontier_args(C=np.zeros((4, 3))[::2], limit2=np.ones(2)))",
            "ValueError",
        ),
    ],
    "bvh_shrink": [
        ("valid: the plate's ball", "assert shrunk() == ([1.0], [[2.0, 2.0, 2.0]])", "OK"),
        (
            "valid: both local and large balls reach it",
            "assert shrunk(local=0.0) == shrunk(crowd=0) == ([1.0], [[2.0, 2.0, 2.0]])",
            "OK",
        ),
        (
            "valid: a done sample is returned capped, without contact",
            "r, q = shrunk(done=np.ones(1, np.bool_), r=np.array([20.0])); "
            "assert r == [10.0] and np.isnan(q).all()",
            "OK",
        ),
        (
            "valid: no rounds leave the guess",
            "r, q = shrunk(rounds=0); assert r == [0.5] and np.isnan(q).all()",
            "OK",
        ),
        ("no arguments", "c.bvh_shrink()", "TypeError"),
        ("p float32", "shrunk(p=np.zeros((1, 3), np.float32))", "TypeError"),
        ("upper int64", "shrunk(upper=np.zeros(1, np.int64))", "TypeError"),
        ("p (1, 2)", "shrunk(p=np.zeros((1, 2)))", "ValueError"),
        ("a radius per sample missing", "shrunk(r=np.zeros(2))", "ValueError"),
        ("corners of one face short", "shrunk(corners=np.zeros((11, 9)))", "ValueError"),
        ("leaf face past the faces", "shrunk(leaves=np.full((4, 4), 12, np.int64))", "ValueError"),
        ("starts past packed", "shrunk(starts=I(0, 4, 6, 9))", "ValueError"),
        ("out radius over r", "a = np.zeros(1); shrunk(r=a, out_r=a)", "ValueError"),
        ("out contact over p", "a = np.zeros((1, 3)); shrunk(p=a, out_q=a)", "ValueError"),
        ("grow 1", "shrunk(grow=1.0)", "ValueError"),
        ("rel_tol 1", "shrunk(rel_tol=1.0)", "ValueError"),
        ("cap NaN", "shrunk(cap=float('nan'))", "ValueError"),
        ("local NaN", "shrunk(local=float('nan'))", "ValueError"),
        ("crowd negative", "shrunk(crowd=-1)", "ValueError"),
        ("rounds negative", "shrunk(rounds=-1)", "ValueError"),
    ],
    "bvh_disks": [
        (
            "valid: the triangle's disk",
            "f, s = disks(); f, s = f[0], s[0]; "
            "assert np.allclose(f, [1/3, 1/3, 0, 0, 0, 1], rtol=0, atol=1e-15) and s[0] == 0 "
            "and abs(s[1] - 5 ** 0.5 / 3) < 1e-12",
            "OK",
        ),
        (
            "valid: normals cancelling give the +z axis",
            "assert disks(normal=np.zeros((1, 3)))[0][0][3:].tolist() == [0.0, 0.0, 1.0]",
            "OK",
        ),
        ("no arguments", "c.bvh_disks()", "TypeError"),
        ("corners (1, 8)", "disks(corners=np.zeros((1, 8)))", "ValueError"),
        ("sums float32", "disks(sums=np.zeros((1, 3), np.float32))", "TypeError"),
        ("begin not at 0", "disks(begin=I(1))", "ValueError"),
        ("begin not rising", "disks(begin=I(0, 0))", "ValueError"),
        ("begin past the faces", "disks(begin=I(0, 5))", "ValueError"),
        ("a frame per node missing", "disks(frame=np.empty((2, 6)))", "ValueError"),
        ("normals of faces short", "disks(normal=np.zeros((0, 3)))", "ValueError"),
        (
            "out size over out frame",
            "f = np.empty(8); disks(frame=f[:6].reshape(1, 6), size=f[4:6].reshape(1, 2))",
            "ValueError",
        ),
        (
            "out frame over the corners",
            "k = np.zeros((1, 9)); disks(corners=k, frame=k[:, :6])",
            "ValueError",
        ),
    ],
    "si_level_pairs": [
        (
            "valid",
            "h, u = c.si_level_pairs(*pairs_args()); assert np.frombuffer(h, "
            "np.int64).tolist() == [0, 1]",
            "OK",
        ),
        (
            "a face repeating a vertex",
            "h, u = c.si_level_pairs(*pairs_args(idx=np.array([[0, 1, 2], [0, 1, 1]], "
            "np.int64))); assert (len(h), np.frombuffer(u, np.int64).tolist()) == (0, [0, 1])",
            "OK",
        ),
        (
            "negative axis",
            "c.si_level_pairs(*pairs_args(axis=np.array([-5, 2], np.int8)))",
            "ValueError",
        ),
        (
            "axis past 3",
            "c.si_level_pairs(*pairs_args(axis=np.array([2, 9], np.int8)))",
            "ValueError",
        ),
        ("bucket range past starts", "c.si_level_pairs(*pairs_args(b1=2))", "ValueError"),
        ("bucket range inverted", "c.si_level_pairs(*pairs_args(b0=1, b1=0))", "ValueError"),
        ("starts past the entries", "c.si_level_pairs(*pairs_args(starts=I(0, 3)))", "ValueError"),
        (
            "starts decreasing",
            "c.si_level_pairs(*pairs_args(starts=I(0, 2, 1), b1=2))",
            "ValueError",
        ),
        ("face past the faces", "c.si_level_pairs(*pairs_args(face=I(0, 2)))", "ValueError"),
        (
            "idx past Vt",
            "c.si_level_pairs(*pairs_args(idx=np.array([[0, 1, 2], [3, 4, 6]], np.int64)))",
            "ValueError",
        ),
        ("grp too short", "c.si_level_pairs(*pairs_args(grp=I(0)))", "ValueError"),
        (
            "corner too short",
            "c.si_level_pairs(*pairs_args(corner=np.array([7], np.uint8)))",
            "ValueError",
        ),
        (
            "Vt float32",
            "c.si_level_pairs(*pairs_args(Vt=np.zeros((6, 3), np.float32)))",
            "TypeError",
        ),
    ],
}

CHILD = """
import json, sys
cases = json.loads(sys.stdin.read())
env = {}
exec(PRELUDE, env)
for what, call, _ in cases:
    try:
        exec(call, dict(env))
        outcome = "OK"
    except BaseException as error:
        outcome = type(error).__name__
    print(json.dumps([what, outcome]), flush=True)
"""


def _require_c() -> None:
    if not kernels.c_available():
        pytest.skip("the C kernels are not installed")


def test_every_kernel_has_hostile_cases() -> None:
    """A kernel added to meshcheck/core/ckernels/ must come with its hostile calls here."""
    _require_c()
    from meshcheck.core import _ckernels

    exported = {name for name in dir(_ckernels) if callable(getattr(_ckernels, name))}
    assert exported == set(CASES)


@pytest.mark.parametrize("kernel", sorted(CASES))
def test_hostile_arguments_raise_cleanly(kernel: str) -> None:
    """Each call ends in the stated exception (or its exact result), in a child that lives."""
    _require_c()
    cases = CASES[kernel]
    child = subprocess.run(
        [sys.executable, "-c", f"PRELUDE = {PRELUDE!r}\n{CHILD}"],
        input=json.dumps(cases),
        capture_output=True,
        text=True,
        timeout=120,
    )
    got = [tuple(json.loads(line)) for line in child.stdout.splitlines()]
    if child.returncode != 0:
        crashed = cases[len(got)][0] if len(got) < len(cases) else "after the last call"
        pytest.fail(
            f"{kernel}: the interpreter died (exit {child.returncode}) at {crashed!r}\n"
            f"{child.stderr[-3000:]}"
        )
    assert got == [(what, outcome) for what, _, outcome in cases]
