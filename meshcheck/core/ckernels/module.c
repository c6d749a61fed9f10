/* The module `meshcheck.core._ckernels`: its method table and its init. */

#include "kernels.h"

/* ------------------------------------------------------------------------------ module */

static PyMethodDef methods[] = {
    {"group_rows", group_rows, METH_VARARGS,
     "group_rows(bits (n,3) u64, singles (0 or n) bool, as_float, out group (n) i64) -> count"},
    {"edge_table", edge_table, METH_VARARGS,
     "edge_table(faces (F,3) i64, n_vertices) -> 11 bytearrays (see topology.EdgeTable)"},
    {"components", components, METH_VARARGS,
     "components(n, a i64, b i64, out labels (n) i64) -> count"},
    {"face_measures", face_measures, METH_VARARGS,
     "face_measures(points, faces, centre, out twice_area, lengths, angle_sum, normal, volume)"
     " -> all finite"},
    {"faces_by_first_vertex", faces_by_first_vertex, METH_VARARGS,
     "faces_by_first_vertex(rank i64, faces (F,3) i64, out order (F) i64, out faces (F,3) i64)"},
    {"corner_fans", corner_fans, METH_VARARGS,
     "corner_fans(faces (F,3) i64, n_vertices) -> (fan of corner i32 bytes, count, fan vertex"
     " i64 bytes)"},
    {"bounding_box", bounding_box, METH_VARARGS,
     "bounding_box(points (V,3) f64, used (V or 0) bool) -> (ok, lo xyz, hi xyz)"},
    {"si_face_filter", si_face_filter, METH_VARARGS,
     "self_intersections' face filter (Vt, Vb, F, f0, f1, box, ext, axis, orient)"},
    {"si_box_stats", si_box_stats, METH_VARARGS,
     "= box_stats(box, orient) -> (n, (lo xyz), (hi xyz))"},
    {"si_sort_pairs", si_sort_pairs, METH_VARARGS,
     "= sort_pairs(keys, vals) -> (keys, vals) int64 bytes, stably by key"},
    {"si_face_levels", si_face_levels, METH_VARARGS,
     "face_levels(ext f64, orient i8, cell, none, out level i8)"},
    {"si_slab_faces", si_slab_faces, METH_VARARGS,
     "slab_faces(box, level, lv, origin, inv, dims, cuts) -> (starts i64, faces i32) bytes"},
    {"si_level_entries", si_level_entries, METH_VARARGS,
     "= level_entries(box, level, lv, origin, inv, dims[, z0, z1, faces]) -> 4"
     " bytearrays (the slab of cells z0 <= iz < z1 only, of these faces only)"},
    {"si_level_entries_dense", si_level_entries_dense, METH_VARARGS,
     "= level_entries_dense(box, level, lv, origin, inv, dims, cnt, mark[, z0, z1, faces]) -> 4"
     " bytearrays, ok (cnt, mark: one per cell of the slab)"},
    {"si_level_pairs", si_level_pairs, METH_VARARGS,
     "level_pairs(starts, face, corner, native, box, grp (or empty: the face ids), idx, Vt,"
     " axis, orient, b0, b1) ->"
     " (hits, undecided) int64 bytes (corners and plane terms from Vt[idx] per pair)"},
    {"bvh_frontier", bvh_frontier, METH_VARARGS,
     "bvh_frontier(packed, starts, leaf_faces, centre, unit, radius, C, limit2, tighten,"
     " disk_only, disk_levels) -> (query, face) int64 bytes (printability's hierarchy search)"},
    {"bvh_disks", bvh_disks, METH_VARARGS,
     "bvh_disks(corners (F,9), corner_sum (F,3), area_normal (F,3), begin (count) i64, out"
     " frame (count,6), out size (count,2)) (printability's bounding disks of one level)"},
    {"bvh_shrink", bvh_shrink, METH_VARARGS,
     "bvh_shrink(packed, starts, leaf_faces, centre, unit, radius, corners, p, n, r, upper,"
     " floor, done, cap, rounds, grow, rel_tol, disk_only, disk_levels, local, crowd, out"
     " radius, out contact) (printability's shrinking balls)"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_ckernels",
    "C kernels of meshcheck.core.kernels (see meshcheck/core/ckernels/).", -1, methods, NULL,
    NULL, NULL, NULL,
};

PyMODINIT_FUNC
PyInit__ckernels(void)
{
    PyObject *m = PyModule_Create(&module);
    if (m == NULL) {
        return NULL;
    }
    if (crossings_add_constants(m) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
