/* The kernels of `meshcheck.core._ckernels`, one declaration each, by the file that defines
 * them; module.c puts them in the module's method table. Hidden from other shared objects. */

#ifndef MESHCHECK_KERNELS_H
#define MESHCHECK_KERNELS_H

#include "kernel_args.h"

#if defined(__GNUC__) || defined(__clang__)
#define MCK_HIDDEN __attribute__((visibility("hidden")))
#else
#define MCK_HIDDEN
#endif

MCK_HIDDEN PyObject *group_rows(PyObject *self, PyObject *args);
MCK_HIDDEN PyObject *edge_table(PyObject *self, PyObject *args);
MCK_HIDDEN PyObject *components(PyObject *self, PyObject *args);
MCK_HIDDEN PyObject *face_measures(PyObject *self, PyObject *args);
MCK_HIDDEN PyObject *faces_by_first_vertex(PyObject *self, PyObject *args);
MCK_HIDDEN PyObject *corner_fans(PyObject *self, PyObject *args);
MCK_HIDDEN PyObject *bounding_box(PyObject *self, PyObject *args);
MCK_HIDDEN PyObject *si_face_filter(PyObject *self, PyObject *args);
MCK_HIDDEN PyObject *si_box_stats(PyObject *self, PyObject *args);
MCK_HIDDEN PyObject *si_sort_pairs(PyObject *self, PyObject *args);
MCK_HIDDEN PyObject *si_face_levels(PyObject *self, PyObject *args);
MCK_HIDDEN PyObject *si_slab_faces(PyObject *self, PyObject *args);
MCK_HIDDEN PyObject *si_level_entries(PyObject *self, PyObject *args);
MCK_HIDDEN PyObject *si_level_entries_dense(PyObject *self, PyObject *args);
MCK_HIDDEN PyObject *si_level_pairs(PyObject *self, PyObject *args);
MCK_HIDDEN PyObject *bvh_frontier(PyObject *self, PyObject *args);
MCK_HIDDEN PyObject *bvh_disks(PyObject *self, PyObject *args);
MCK_HIDDEN PyObject *bvh_shrink(PyObject *self, PyObject *args);

/* crossings.c: the filters' error constants (SI_CONSTANTS) into the module; 0, or -1 */
MCK_HIDDEN int crossings_add_constants(PyObject *module);

#endif /* MESHCHECK_KERNELS_H */
