/* The argument checks every C kernel of `meshcheck.core._ckernels` shares (one extension
 * module built from the sources of this folder: mesh.c, crossings.c, thickness.c, module.c).
 * The kernels give the same answers as the numpy reference path, without a JIT: built once
 * by setuptools, imported in about a millisecond.
 *
 * Plain CPython C API and the buffer protocol only (no numpy headers at build time). Inputs are
 * C-contiguous buffers of the stated types; outputs of a size known in advance are writable
 * buffers the caller allocates, outputs whose size the kernel finds are returned as bytearrays
 * (kernels.py views them with np.frombuffer, no copy). Every loop runs without the GIL.
 *
 * Every argument is checked once, before any loop (O(n) at most), so that a direct call with
 * bad arguments raises and never reads or writes out of bounds: each buffer's element type,
 * byte order and shape (`typed`: TypeError, ValueError), lengths against each other, outputs
 * not sharing memory with inputs (`apart`), indices against their ranges, counts and ranges
 * non-negative, grid dims positive with a product below 2^62, boxes that are finite, not
 * inverted and inside the grid (`cells`), and no NaN or infinity converted to an integer.
 * Every error path sets an exception (allocation failures: MemoryError).
 * tests/core/test_kernel_hostile.py calls each kernel with such arguments, and
 * scripts/sanitize.sh runs it under AddressSanitizer and UBSan. Buffers must not be changed
 * by another thread during a call.
 *
 * Floating point: the build turns off contraction (-ffp-contract=off), so every product and sum
 * rounds as numpy's do; the face measures are bit-identical to the numpy path but for atan2
 * (libm's, ≤ 1 ulp from numpy's SIMD one).
 */

#ifndef MESHCHECK_KERNEL_ARGS_H
#define MESHCHECK_KERNEL_ARGS_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#if defined(__GNUC__) || defined(__clang__)
#define PREFETCH(p) __builtin_prefetch((const void *)(p))
#define PREFETCH_W(p) __builtin_prefetch((const void *)(p), 1)
#else
#define PREFETCH(p) ((void)0)
#define PREFETCH_W(p) ((void)0)
#endif

/* ------------------------------------------------------------------------------ helpers */

/* A bytearray of `nbytes` uninitialised bytes, its data in *data (NULL and an exception on
 * failure). */
static inline PyObject *
new_buffer(Py_ssize_t nbytes, void **data)
{
    PyObject *b = PyByteArray_FromStringAndSize(NULL, nbytes > 0 ? nbytes : 0);
    if (b != NULL) {
        *data = (void *)PyByteArray_AS_STRING(b);
    }
    return b;
}

static inline int
check_len(Py_buffer *b, Py_ssize_t itemsize, Py_ssize_t width, Py_ssize_t *rows,
          const char *name)
{
    Py_ssize_t row = itemsize * width;
    if (b->len % row != 0) {
        PyErr_Format(PyExc_ValueError, "%s: %zd bytes is not a whole number of %zd-byte rows",
                     name, b->len, row);
        return -1;
    }
    *rows = b->len / row;
    return 0;
}

static inline int
check_exact(Py_buffer *b, Py_ssize_t nbytes, const char *name)
{
    if (b->len != nbytes) {
        PyErr_Format(PyExc_ValueError, "%s: %zd bytes, expected %zd", name, b->len, nbytes);
        return -1;
    }
    return 0;
}

/* 1 when every id in ids[0..n) lies in [0, bound) (runs without the GIL) */
static inline int
ids_in_range(const int64_t *ids, Py_ssize_t n, int64_t bound)
{
    int64_t lo = 0, hi = -1;
    if (n == 0) {
        return 1;
    }
    lo = hi = ids[0];
    for (Py_ssize_t i = 1; i < n; i++) {
        int64_t v = ids[i];
        lo = v < lo ? v : lo;
        hi = v > hi ? v : hi;
    }
    return lo >= 0 && hi < bound;
}

static inline PyObject *
out_of_range(const char *name)
{
    PyErr_Format(PyExc_ValueError, "%s: index out of range", name);
    return NULL;
}

/* Element kinds of `typed`: I signed integer, U unsigned integer, F floating point, M a mask
 * (bool or uint8), W any 8-byte integer or float64 word (group_rows compares bits only). */
#define K_INT 'I'
#define K_UINT 'U'
#define K_FLOAT 'F'
#define K_MASK 'M'
#define K_WORD 'W'

static inline int
native_order(char c)
{
    const uint16_t one = 1;
    int little = *(const uint8_t *)&one == 1;
    return c == '@' || c == '=' || (c == '<' && little) || ((c == '>' || c == '!') && !little);
}

static inline int
kind_has(char kind, char c)
{
    switch (kind) {
    case K_INT: return strchr("bhilqn", c) != NULL;
    case K_UINT: return strchr("BHILQN", c) != NULL;
    case K_FLOAT: return strchr("efd", c) != NULL;
    case K_MASK: return c == '?' || c == 'B';
    default: return strchr("bhilqnBHILQNd", c) != NULL; /* K_WORD */
    }
}

static inline const char *
kind_name(char kind)
{
    switch (kind) {
    case K_INT: return "signed integer";
    case K_UINT: return "unsigned integer";
    case K_FLOAT: return "float";
    case K_MASK: return "bool or uint8";
    default: return "integer or float";
    }
}

/* What the buffer `b` (already C-contiguous: y* and w* refuse others) holds: elements of
 * `kind` and `itemsize` bytes, native order, 1-D (width 0) or 2-D (rows, width). TypeError for
 * the element type, ValueError for the shape: the bytes are then what the kernel reads them
 * as, so every count derived from the length is one of elements of the stated type. */
static inline int
typed(Py_buffer *b, const char *name, char kind, Py_ssize_t itemsize, int width)
{
    Py_buffer v;
    if (b->obj == NULL) {
        PyErr_Format(PyExc_TypeError, "%s: expected an array", name);
        return -1;
    }
    if (PyObject_GetBuffer(b->obj, &v, PyBUF_FORMAT | PyBUF_ND) < 0) {
        PyErr_Clear();
        PyErr_Format(PyExc_TypeError, "%s: expected a C-contiguous array", name);
        return -1;
    }
    const char *f = v.format != NULL ? v.format : "B";
    if (*f != '\0' && strchr("@=<>!", *f) != NULL) {
        if (!native_order(*f)) {
            f = "?!"; /* refused below */
        }
        else {
            f++;
        }
    }
    int ok_type = f[0] != '\0' && f[1] == '\0' && kind_has(kind, f[0]) && v.itemsize == itemsize;
    int ok_shape = width == 0 ? v.ndim == 1 : (v.ndim == 2 && v.shape[1] == width);
    int ndim = v.ndim;
    PyBuffer_Release(&v);
    if (!ok_type) {
        PyErr_Format(PyExc_TypeError, "%s: expected %zd-byte %s elements in native order", name,
                     itemsize, kind_name(kind));
        return -1;
    }
    if (!ok_shape) {
        if (width == 0) {
            PyErr_Format(PyExc_ValueError, "%s: expected a 1-D array, got %d dimensions", name,
                         ndim);
        }
        else {
            PyErr_Format(PyExc_ValueError, "%s: expected a (rows, %d) array", name, width);
        }
        return -1;
    }
    return 0;
}

/* ValueError when an output buffer shares bytes with another buffer the kernel reads (a write
 * through one would change the indices or values read through the other mid-loop). */
static inline int
apart(Py_buffer *out, Py_buffer *in, const char *out_name, const char *in_name)
{
    const char *o = (const char *)out->buf, *i = (const char *)in->buf;
    if (out->len > 0 && in->len > 0 && o < i + in->len && i < o + out->len) {
        PyErr_Format(PyExc_ValueError, "%s: shares memory with %s", out_name, in_name);
        return -1;
    }
    return 0;
}

/* Two output buffers apart from each of the n inputs and from each other (`apart`). */
static inline int
pair_apart(Py_buffer *a, const char *a_name, Py_buffer *b, const char *b_name, Py_buffer **ins,
           const char **in_names, int n)
{
    for (int i = 0; i < n; i++) {
        if (apart(a, ins[i], a_name, in_names[i]) < 0 ||
            apart(b, ins[i], b_name, in_names[i]) < 0) {
            return -1;
        }
    }
    return apart(b, a, b_name, a_name);
}

typedef struct {
    int64_t key;
    int64_t pos;
} keyed;

static inline int
keyed_cmp(const void *pa, const void *pb)
{
    const keyed *a = (const keyed *)pa, *b = (const keyed *)pb;
    if (a->key != b->key) {
        return a->key < b->key ? -1 : 1;
    }
    return a->pos < b->pos ? -1 : (a->pos > b->pos);
}

#endif /* MESHCHECK_KERNEL_ARGS_H */
