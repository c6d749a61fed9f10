/* C bodies of `meshcheck.core.kernels` and of printability's hierarchy: the same answers as
 * the numpy reference path, without a JIT: built once by setuptools,
 * imported in about a millisecond.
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
static PyObject *
new_buffer(Py_ssize_t nbytes, void **data)
{
    PyObject *b = PyByteArray_FromStringAndSize(NULL, nbytes > 0 ? nbytes : 0);
    if (b != NULL) {
        *data = (void *)PyByteArray_AS_STRING(b);
    }
    return b;
}

static int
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

static int
check_exact(Py_buffer *b, Py_ssize_t nbytes, const char *name)
{
    if (b->len != nbytes) {
        PyErr_Format(PyExc_ValueError, "%s: %zd bytes, expected %zd", name, b->len, nbytes);
        return -1;
    }
    return 0;
}

/* 1 when every id in ids[0..n) lies in [0, bound) (runs without the GIL) */
static int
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

static PyObject *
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

static int
native_order(char c)
{
    const uint16_t one = 1;
    int little = *(const uint8_t *)&one == 1;
    return c == '@' || c == '=' || (c == '<' && little) || ((c == '>' || c == '!') && !little);
}

static int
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

static const char *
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
static int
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
static int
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
static int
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

static int
keyed_cmp(const void *pa, const void *pb)
{
    const keyed *a = (const keyed *)pa, *b = (const keyed *)pb;
    if (a->key != b->key) {
        return a->key < b->key ? -1 : 1;
    }
    return a->pos < b->pos ? -1 : (a->pos > b->pos);
}

/* ------------------------------------------------------------------------------ group_rows */

#define M1 0xBF58476D1CE4E5B9ULL
#define M2 0x94D049BB133111EBULL
#define M3 0x9E3779B97F4A7C15ULL
#define SIGN 0x8000000000000000ULL
#define EXPONENT 0x7FF0000000000000ULL

static inline uint64_t
hash3(uint64_t x, uint64_t y, uint64_t z)
{
    uint64_t h = x * M1, t = y * M2;
    h += (t << 21) | (t >> 43);
    t = z * M3;
    h += (t << 42) | (t >> 22);
    h = (h ^ (h >> 30)) * M1;
    h = (h ^ (h >> 27)) * M2;
    return h ^ (h >> 31);
}

static inline uint64_t
clean(uint64_t x, int as_float)
{
    return (as_float && x == SIGN) ? 0 : x;
}

/* A slot: the first row of a group and the group's id (row -1: empty). */
typedef struct {
    int32_t row;
    int32_t id;
} slot_t;

static slot_t *
new_table(size_t size)
{
    slot_t *t = (slot_t *)malloc(size * sizeof(slot_t));
    if (t != NULL) {
        memset(t, 0xff, size * sizeof(slot_t)); /* row = id = -1 */
    }
    return t;
}

/* Double the table (all keys distinct: no comparisons). 0 on allocation failure. */
static int
grow(slot_t **table, size_t *size, const uint64_t *bits, int as_float)
{
    size_t old = *size, size2 = old * 2, mask = size2 - 1;
    slot_t *t = new_table(size2);
    if (t == NULL) {
        return 0;
    }
    for (size_t s = 0; s < old; s++) {
        slot_t e = (*table)[s];
        if (e.row < 0) {
            continue;
        }
        const uint64_t *r = bits + 3 * (size_t)e.row;
        size_t k = hash3(clean(r[0], as_float), clean(r[1], as_float), clean(r[2], as_float)) &
                   mask;
        while (t[k].row >= 0) {
            k = (k + 1) & mask;
        }
        t[k] = e;
    }
    free(*table);
    *table = t;
    *size = size2;
    return 1;
}

#define AHEAD 16

/* = weld.row_groups / weld.exact_groups (as_float): ids of equal rows by first appearance.
 * Open addressing on the rows' bits, the table sized for the groups (grown at half load), and
 * the slot of the row AHEAD rows on prefetched. Returns the number of groups, -1 on no memory. */
static int64_t
group_rows_impl(const uint64_t *bits, Py_ssize_t n, const uint8_t *singles, int as_float,
                int64_t *group)
{
    size_t size = 64;
    while (size < (size_t)n / 2) {
        size <<= 1;
    }
    slot_t *table = new_table(size);
    if (table == NULL) {
        return -1;
    }
    size_t mask = size - 1, used = 0;
    int64_t next_id = 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        if (i + AHEAD < n) {
            const uint64_t *r = bits + 3 * (size_t)(i + AHEAD);
            PREFETCH(table + (hash3(clean(r[0], as_float), clean(r[1], as_float),
                                    clean(r[2], as_float)) &
                              mask));
        }
        const uint64_t *r = bits + 3 * (size_t)i;
        uint64_t x = r[0], y = r[1], z = r[2];
        int single = singles != NULL && singles[i];
        if (as_float) {
            single = single || (x & EXPONENT) == EXPONENT || (y & EXPONENT) == EXPONENT ||
                     (z & EXPONENT) == EXPONENT;
            x = clean(x, 1);
            y = clean(y, 1);
            z = clean(z, 1);
        }
        if (single) {
            group[i] = next_id++;
            continue;
        }
        size_t k = hash3(x, y, z) & mask;
        for (;;) {
            slot_t e = table[k];
            if (e.row < 0) {
                table[k].row = (int32_t)i;
                table[k].id = (int32_t)next_id;
                group[i] = next_id++;
                if (++used * 2 > size) {
                    if (!grow(&table, &size, bits, as_float)) {
                        free(table);
                        return -1;
                    }
                    mask = size - 1;
                }
                break;
            }
            const uint64_t *q = bits + 3 * (size_t)e.row;
            if (clean(q[0], as_float) == x && clean(q[1], as_float) == y &&
                clean(q[2], as_float) == z) {
                group[i] = e.id;
                break;
            }
            k = (k + 1) & mask;
        }
    }
    free(table);
    return next_id;
}

static PyObject *
group_rows(PyObject *self, PyObject *args)
{
    Py_buffer bits, singles, group;
    int as_float;
    Py_ssize_t n, n_singles, n_group;
    int64_t count;
    PyObject *result = NULL;
    if (!PyArg_ParseTuple(args, "y*y*pw*", &bits, &singles, &as_float, &group)) {
        return NULL;
    }
    if (typed(&bits, "bits", K_WORD, 8, 3) < 0 || typed(&singles, "singles", K_MASK, 1, 0) < 0 ||
        typed(&group, "group", K_INT, 8, 0) < 0 || apart(&group, &bits, "group", "bits") < 0 ||
        apart(&group, &singles, "group", "singles") < 0 ||
        check_len(&bits, 8, 3, &n, "bits") < 0 || check_len(&singles, 1, 1, &n_singles, "singles") < 0 ||
        check_len(&group, 8, 1, &n_group, "group") < 0) {
        goto done;
    }
    if ((n_singles != 0 && n_singles != n) || n_group != n || n >= ((Py_ssize_t)1 << 31)) {
        PyErr_SetString(PyExc_ValueError, "group_rows: inconsistent sizes (or 2**31 rows)");
        goto done;
    }
    Py_BEGIN_ALLOW_THREADS
    count = group_rows_impl((const uint64_t *)bits.buf, n,
                            n_singles ? (const uint8_t *)singles.buf : NULL, as_float,
                            (int64_t *)group.buf);
    Py_END_ALLOW_THREADS
    if (count < 0) {
        PyErr_NoMemory();
        goto done;
    }
    result = PyLong_FromLongLong(count);
done:
    PyBuffer_Release(&bits);
    PyBuffer_Release(&singles);
    PyBuffer_Release(&group);
    return result;
}

/* ------------------------------------------------------------------------------ edge_table */

/* Sort order[s..e) by key[s..e), stably (insertion for small buckets). 0 on no memory. */
static int
sort_bucket(int64_t *order, int64_t *key, int64_t s, int64_t e, keyed *scratch)
{
    if (e - s > 32) {
        for (int64_t j = s; j < e; j++) {
            scratch[j - s].key = key[j];
            scratch[j - s].pos = order[j]; /* increasing within a bucket: stable by (key, pos) */
        }
        qsort(scratch, (size_t)(e - s), sizeof(keyed), keyed_cmp);
        for (int64_t j = s; j < e; j++) {
            key[j] = scratch[j - s].key;
            order[j] = scratch[j - s].pos;
        }
        return 1;
    }
    for (int64_t j = s + 1; j < e; j++) {
        int64_t item = order[j], k = key[j], m = j - 1;
        while (m >= s && key[m] > k) {
            order[m + 1] = order[m];
            key[m + 1] = key[m];
            m--;
        }
        order[m + 1] = item;
        key[m + 1] = k;
    }
    return 1;
}

static inline int64_t
min64(int64_t a, int64_t b)
{
    return a < b ? a : b;
}

static inline int64_t
max64(int64_t a, int64_t b)
{
    return a > b ? a : b;
}

/* = topology.edge_table (numpy path): a counting sort of the
 * half-edges by lo carrying hi, each bucket sorted by hi; runs of equal hi are the edges. */
static PyObject *
edge_table(PyObject *self, PyObject *args)
{
    Py_buffer fb;
    Py_ssize_t n_vertices, n_faces;
    PyObject *result = NULL;
    int64_t *start = NULL, *order = NULL, *key = NULL;
    keyed *scratch = NULL;
    int ok = 1, in_range = 1;
    int64_t n_edges = 0, n_manifold = 0, largest = 0;
    PyObject *o_order = NULL, *o_starts = NULL, *o_count = NULL, *o_hee = NULL, *o_edges = NULL,
             *o_first = NULL, *o_me = NULL, *o_h1 = NULL, *o_h2 = NULL, *o_same = NULL,
             *o_pillow = NULL;
    int64_t *starts = NULL, *edge_count = NULL, *hee = NULL, *edges = NULL, *first_half = NULL;
    int64_t *me = NULL, *h1 = NULL, *h2 = NULL;
    uint8_t *same_way = NULL, *pillow = NULL;

    if (!PyArg_ParseTuple(args, "y*n", &fb, &n_vertices)) {
        return NULL;
    }
    if (typed(&fb, "faces", K_INT, 8, 3) < 0 || check_len(&fb, 8, 3, &n_faces, "faces") < 0) {
        goto done;
    }
    if (n_vertices < 0) {
        PyErr_SetString(PyExc_ValueError, "edge_table: n_vertices is negative");
        goto done;
    }
    const int64_t *faces = (const int64_t *)fb.buf;
    const int64_t n = 3 * (int64_t)n_faces, nv = n_vertices;
    start = (int64_t *)calloc((size_t)nv + 1, sizeof(int64_t));
    order = (int64_t *)malloc((size_t)(n ? n : 1) * sizeof(int64_t));
    key = (int64_t *)malloc((size_t)(n ? n : 1) * sizeof(int64_t));
    if (start == NULL || order == NULL || key == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    Py_BEGIN_ALLOW_THREADS
    in_range = ids_in_range(faces, n, nv);
    if (in_range) {
        for (int64_t f = 0; f < n_faces; f++) {
            int64_t a = faces[3 * f], b = faces[3 * f + 1], c = faces[3 * f + 2];
            start[min64(a, b) + 1]++;
            start[min64(b, c) + 1]++;
            start[min64(c, a) + 1]++;
        }
        for (int64_t v = 0; v < nv; v++) {
            int64_t d = start[v + 1];
            largest = d > largest ? d : largest;
            start[v + 1] += start[v];
        }
        /* fill: `key` holds the running bucket ends until it is written (start[v] is reused
         * as the fill pointer, then restored from the previous bucket's end) */
        for (int64_t i = 0; i < n; i++) {
            int64_t f = i / 3, k = i % 3;
            int64_t a = faces[i], b = faces[3 * f + (k + 1) % 3];
            int64_t v = min64(a, b);
            int64_t p = start[v]++;
            order[p] = i;
            key[p] = max64(a, b);
        }
        for (int64_t v = nv; v > 0; v--) {
            start[v] = start[v - 1];
        }
        start[0] = 0;
        if (largest > 32) {
            scratch = (keyed *)malloc((size_t)largest * sizeof(keyed));
            ok = scratch != NULL;
        }
        for (int64_t v = 0; ok && v < nv; v++) {
            int64_t s = start[v], e = start[v + 1];
            sort_bucket(order, key, s, e, scratch);
            for (int64_t j = s; j < e; j++) {
                if (j == s || key[j] != key[j - 1]) {
                    n_edges++;
                    int64_t stop = j + 1;
                    while (stop < e && key[stop] == key[j]) {
                        stop++;
                    }
                    n_manifold += stop - j == 2;
                }
            }
        }
    }
    Py_END_ALLOW_THREADS
    if (!in_range) {
        out_of_range("faces");
        goto done;
    }
    if (!ok) {
        PyErr_NoMemory();
        goto done;
    }
    o_order = PyByteArray_FromStringAndSize((const char *)order, (Py_ssize_t)(n * 8));
    if (!o_order) {
        goto done;
    }
    /* the sorted order and keys go back before the outputs are allocated (the fill reads the
     * copy, and recomputes each half-edge's key from the faces) */
    free(order);
    order = NULL;
    free(key);
    key = NULL;
    o_starts = new_buffer(n_edges * 8, (void **)&starts);
    o_count = new_buffer(n_edges * 8, (void **)&edge_count);
    o_hee = new_buffer(n * 8, (void **)&hee);
    o_edges = new_buffer(n_edges * 16, (void **)&edges);
    o_first = new_buffer(n_edges * 8, (void **)&first_half);
    o_me = new_buffer(n_manifold * 8, (void **)&me);
    o_h1 = new_buffer(n_manifold * 8, (void **)&h1);
    o_h2 = new_buffer(n_manifold * 8, (void **)&h2);
    o_same = new_buffer(n_manifold, (void **)&same_way);
    o_pillow = new_buffer(n_manifold, (void **)&pillow);
    if (!o_starts || !o_count || !o_hee || !o_edges || !o_first || !o_me || !o_h1 || !o_h2 ||
        !o_same || !o_pillow) {
        goto done;
    }
    Py_BEGIN_ALLOW_THREADS
    const int64_t *ord = (const int64_t *)PyByteArray_AS_STRING(o_order);
    int64_t edge = -1, m = 0;
    for (int64_t v = 0; v < nv; v++) {
        int64_t s = start[v], e = start[v + 1], prev = -1;
        for (int64_t j = s; j < e; j++) {
            int64_t i = ord[j], f = i / 3, k = i % 3;
            int64_t kj = max64(faces[i], faces[3 * f + (k + 1) % 3]); /* = key[j] */
            if (j == s || kj != prev) {
                edge++;
                starts[edge] = j;
                edges[2 * edge] = v;
                edges[2 * edge + 1] = kj;
                first_half[edge] = i;
            }
            prev = kj;
            hee[i] = edge;
        }
    }
    for (int64_t ed = 0; ed < n_edges; ed++) {
        int64_t stop = ed + 1 < n_edges ? starts[ed + 1] : n;
        int64_t cnt = stop - starts[ed];
        edge_count[ed] = cnt;
        if (cnt == 2) {
            int64_t a = ord[starts[ed]], b = ord[starts[ed] + 1];
            int64_t fa = a / 3, ka = a % 3, fbb = b / 3, kb = b % 3;
            me[m] = ed;
            h1[m] = a;
            h2[m] = b;
            same_way[m] = faces[3 * fa + ka] == faces[3 * fbb + kb];
            pillow[m] = faces[3 * fa + (ka + 2) % 3] == faces[3 * fbb + (kb + 2) % 3];
            m++;
        }
    }
    Py_END_ALLOW_THREADS
    result = PyTuple_Pack(11, o_order, o_starts, o_count, o_hee, o_edges, o_first, o_me, o_h1,
                          o_h2, o_same, o_pillow);
done:
    Py_XDECREF(o_order);
    Py_XDECREF(o_starts);
    Py_XDECREF(o_count);
    Py_XDECREF(o_hee);
    Py_XDECREF(o_edges);
    Py_XDECREF(o_first);
    Py_XDECREF(o_me);
    Py_XDECREF(o_h1);
    Py_XDECREF(o_h2);
    Py_XDECREF(o_same);
    Py_XDECREF(o_pillow);
    free(start);
    free(order);
    free(key);
    free(scratch);
    PyBuffer_Release(&fb);
    return result;
}

/* ------------------------------------------------------------------------------ components */

static inline int64_t
root(int64_t *parent, int64_t v)
{
    while (parent[v] != v) {
        parent[v] = parent[parent[v]]; /* path halving */
        v = parent[v];
    }
    return v;
}

/* = topology._components: union-find, the smaller root wins, labels in order of each
 * component's smallest node. Fills `labels` (n int64), returns the count. */
static PyObject *
components(PyObject *self, PyObject *args)
{
    Py_buffer ab, bb, lb;
    Py_ssize_t n, na, nb, nl;
    int64_t count = 0;
    int in_range = 1;
    PyObject *result = NULL;
    int64_t *parent = NULL;
    if (!PyArg_ParseTuple(args, "ny*y*w*", &n, &ab, &bb, &lb)) {
        return NULL;
    }
    if (typed(&ab, "a", K_INT, 8, 0) < 0 || typed(&bb, "b", K_INT, 8, 0) < 0 ||
        typed(&lb, "labels", K_INT, 8, 0) < 0 || apart(&lb, &ab, "labels", "a") < 0 ||
        apart(&lb, &bb, "labels", "b") < 0 || check_len(&ab, 8, 1, &na, "a") < 0 ||
        check_len(&bb, 8, 1, &nb, "b") < 0 || check_len(&lb, 8, 1, &nl, "labels") < 0) {
        goto done;
    }
    if (na != nb || nl != n || n < 0) {
        PyErr_SetString(PyExc_ValueError, "components: inconsistent sizes");
        goto done;
    }
    parent = (int64_t *)malloc((size_t)(n ? n : 1) * sizeof(int64_t));
    if (parent == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    const int64_t *a = (const int64_t *)ab.buf, *b = (const int64_t *)bb.buf;
    int64_t *labels = (int64_t *)lb.buf;
    Py_BEGIN_ALLOW_THREADS
    in_range = ids_in_range(a, na, n) && ids_in_range(b, nb, n);
    if (in_range) {
        for (Py_ssize_t v = 0; v < n; v++) {
            parent[v] = v;
        }
        for (Py_ssize_t i = 0; i < na; i++) {
            int64_t ra = root(parent, a[i]), rb = root(parent, b[i]);
            if (ra < rb) {
                parent[rb] = ra;
            }
            else if (rb < ra) {
                parent[ra] = rb;
            }
        }
        for (Py_ssize_t v = 0; v < n; v++) {
            int64_t r = root(parent, v);
            labels[v] = r == v ? count++ : labels[r];
        }
    }
    Py_END_ALLOW_THREADS
    if (!in_range) {
        out_of_range("components");
        goto done;
    }
    result = PyLong_FromLongLong(count);
done:
    free(parent);
    PyBuffer_Release(&ab);
    PyBuffer_Release(&bb);
    PyBuffer_Release(&lb);
    return result;
}

/* ------------------------------------------------------------------------------ face_measures */

/* = geometry._face_measures, the same operations in the same order per face; the angle sums
 * add corners in bincount's order. Returns whether every measure is finite. */
static PyObject *
face_measures(PyObject *self, PyObject *args)
{
    Py_buffer pb, fb, cb, ta, le, an, no, vo;
    Py_ssize_t n_points, n_faces;
    int finite = 1, in_range = 1;
    PyObject *result = NULL;
    if (!PyArg_ParseTuple(args, "y*y*y*w*w*w*w*w*", &pb, &fb, &cb, &ta, &le, &an, &no, &vo)) {
        return NULL;
    }
    {
        Py_buffer *ins[3] = {&pb, &fb, &cb}, *outs[5] = {&ta, &le, &an, &no, &vo};
        const char *in_names[3] = {"points", "faces", "centre"};
        const char *out_names[5] = {"twice_area", "lengths", "angle_sum", "normal", "volume"};
        const int out_width[5] = {0, 3, 0, 3, 0};
        if (typed(&pb, "points", K_FLOAT, 8, 3) < 0 || typed(&fb, "faces", K_INT, 8, 3) < 0 ||
            typed(&cb, "centre", K_FLOAT, 8, 0) < 0) {
            goto done;
        }
        for (int o = 0; o < 5; o++) {
            if (typed(outs[o], out_names[o], K_FLOAT, 8, out_width[o]) < 0) {
                goto done;
            }
            for (int i = 0; i < 3; i++) {
                if (apart(outs[o], ins[i], out_names[o], in_names[i]) < 0) {
                    goto done;
                }
            }
        }
    }
    if (check_len(&pb, 8, 3, &n_points, "points") < 0 || check_len(&fb, 8, 3, &n_faces, "faces") < 0 ||
        check_exact(&cb, 24, "centre") < 0 || check_exact(&ta, 8 * n_faces, "twice_area") < 0 ||
        check_exact(&le, 24 * n_faces, "lengths") < 0 ||
        check_exact(&an, 8 * n_points, "angle_sum") < 0 ||
        check_exact(&no, 24 * n_faces, "normal") < 0 ||
        check_exact(&vo, 8 * n_faces, "volume") < 0) {
        goto done;
    }
    const double *P = (const double *)pb.buf, *C = (const double *)cb.buf;
    const int64_t *faces = (const int64_t *)fb.buf;
    double *twice_area = (double *)ta.buf, *lengths = (double *)le.buf;
    double *angle_sum = (double *)an.buf, *normal = (double *)no.buf, *volume = (double *)vo.buf;
    Py_BEGIN_ALLOW_THREADS
    in_range = ids_in_range(faces, 3 * n_faces, n_points);
    if (in_range) {
        const double cx = C[0], cy = C[1], cz = C[2];
        memset(angle_sum, 0, (size_t)n_points * sizeof(double));
        for (Py_ssize_t f = 0; f < n_faces; f++) {
            int64_t a = faces[3 * f], b = faces[3 * f + 1], c = faces[3 * f + 2];
            double ax = P[3 * a] - cx, ay = P[3 * a + 1] - cy, az = P[3 * a + 2] - cz;
            double bx = P[3 * b] - cx, by = P[3 * b + 1] - cy, bz = P[3 * b + 2] - cz;
            double qx = P[3 * c] - cx, qy = P[3 * c + 1] - cy, qz = P[3 * c + 2] - cz;
            double e0x = bx - ax, e0y = by - ay, e0z = bz - az;
            double e1x = qx - bx, e1y = qy - by, e1z = qz - bz;
            double e2x = ax - qx, e2y = ay - qy, e2z = az - qz;
            double mx = -e2x, my = -e2y, mz = -e2z;
            double nx = e0y * mz - e0z * my;
            double ny = e0z * mx - e0x * mz;
            double nz = e0x * my - e0y * mx;
            double area2 = sqrt(nx * nx + ny * ny + nz * nz);
            double l0 = sqrt(e0x * e0x + e0y * e0y + e0z * e0z);
            double l1 = sqrt(e1x * e1x + e1y * e1y + e1z * e1z);
            double l2 = sqrt(e2x * e2x + e2y * e2y + e2z * e2z);
            double d0 = -(e0x * e2x + e0y * e2y + e0z * e2z);
            double d1 = -(e1x * e0x + e1y * e0y + e1z * e0z);
            double d2 = -(e2x * e1x + e2y * e1y + e2z * e1z);
            double vol = (ax * nx + ay * ny + az * nz) / 6.0;
            twice_area[f] = area2;
            lengths[3 * f] = l0;
            lengths[3 * f + 1] = l1;
            lengths[3 * f + 2] = l2;
            angle_sum[a] += atan2(area2, d0);
            angle_sum[b] += atan2(area2, d1);
            angle_sum[c] += atan2(area2, d2);
            normal[3 * f] = nx;
            normal[3 * f + 1] = ny;
            normal[3 * f + 2] = nz;
            volume[f] = vol;
            if (!(isfinite(area2) && isfinite(vol) && isfinite(l0) && isfinite(l1) &&
                  isfinite(l2))) {
                finite = 0;
            }
        }
    }
    Py_END_ALLOW_THREADS
    if (!in_range) {
        out_of_range("faces");
        goto done;
    }
    result = PyBool_FromLong(finite);
done:
    PyBuffer_Release(&pb);
    PyBuffer_Release(&fb);
    PyBuffer_Release(&cb);
    PyBuffer_Release(&ta);
    PyBuffer_Release(&le);
    PyBuffer_Release(&an);
    PyBuffer_Release(&no);
    PyBuffer_Release(&vo);
    return result;
}

/* ------------------------------------------------------------------------------ faces_by_first_vertex */

/* = locality's (stable argsort of each renumbered face's smallest id, faces renumbered and
 * put in that order), by one counting sort. */
static PyObject *
faces_by_first_vertex(PyObject *self, PyObject *args)
{
    Py_buffer rb, fb, ob, outb;
    Py_ssize_t nr, n;
    int in_range = 1, ok = 1;
    PyObject *result = NULL;
    if (!PyArg_ParseTuple(args, "y*y*w*w*", &rb, &fb, &ob, &outb)) {
        return NULL;
    }
    if (typed(&rb, "rank", K_INT, 8, 0) < 0 || typed(&fb, "faces", K_INT, 8, 3) < 0 ||
        typed(&ob, "order", K_INT, 8, 0) < 0 || typed(&outb, "out", K_INT, 8, 3) < 0 ||
        apart(&ob, &rb, "order", "rank") < 0 || apart(&ob, &fb, "order", "faces") < 0 ||
        apart(&outb, &rb, "out", "rank") < 0 || apart(&outb, &fb, "out", "faces") < 0 ||
        check_len(&rb, 8, 1, &nr, "rank") < 0 || check_len(&fb, 8, 3, &n, "faces") < 0 ||
        check_exact(&ob, 8 * n, "order") < 0 || check_exact(&outb, 24 * n, "out") < 0) {
        goto done;
    }
    const int64_t *rank = (const int64_t *)rb.buf, *faces = (const int64_t *)fb.buf;
    int64_t *order = (int64_t *)ob.buf, *out = (int64_t *)outb.buf;
    Py_BEGIN_ALLOW_THREADS
    in_range = ids_in_range(faces, 3 * n, nr) && ids_in_range(rank, nr, nr);
    int64_t *count = NULL, *first = NULL;
    if (in_range) {
        count = (int64_t *)calloc((size_t)nr + 1, sizeof(int64_t));
        first = (int64_t *)malloc((size_t)(n ? n : 1) * sizeof(int64_t));
        ok = count != NULL && first != NULL;
    }
    if (in_range && ok) {
        for (Py_ssize_t f = 0; f < n; f++) {
            int64_t m = min64(min64(rank[faces[3 * f]], rank[faces[3 * f + 1]]),
                              rank[faces[3 * f + 2]]);
            first[f] = m;
            count[m + 1]++;
        }
        for (Py_ssize_t v = 0; v < nr; v++) {
            count[v + 1] += count[v];
        }
        for (Py_ssize_t f = 0; f < n; f++) {
            int64_t pos = count[first[f]]++;
            order[pos] = f;
            out[3 * pos] = rank[faces[3 * f]];
            out[3 * pos + 1] = rank[faces[3 * f + 1]];
            out[3 * pos + 2] = rank[faces[3 * f + 2]];
        }
    }
    free(count);
    free(first);
    Py_END_ALLOW_THREADS
    if (!in_range) {
        out_of_range("faces_by_first_vertex");
        goto done;
    }
    if (!ok) {
        PyErr_NoMemory();
        goto done;
    }
    result = Py_None;
    Py_INCREF(result);
done:
    PyBuffer_Release(&rb);
    PyBuffer_Release(&fb);
    PyBuffer_Release(&ob);
    PyBuffer_Release(&outb);
    return result;
}

/* ------------------------------------------------------------------------------ corner_fans */

static inline int32_t
root32(int32_t *parent, int32_t v)
{
    while (parent[v] != v) {
        parent[v] = parent[parent[v]];
        v = parent[v];
    }
    return v;
}

/* = kernels.corner_fans's numpy path: the corners at each vertex joined across its manifold edges
 * (an edge {v, w} is manifold when exactly two corners at v name w as a neighbour). Returns
 * (fan of each corner (int32 bytes), fan count, vertex of each fan (int64 bytes)). */
static PyObject *
corner_fans(PyObject *self, PyObject *args)
{
    Py_buffer fb;
    Py_ssize_t n_vertices, n_faces;
    PyObject *result = NULL, *o_fan = NULL, *o_vertex = NULL;
    int64_t *start = NULL;
    int32_t *corners = NULL, *after = NULL, *before = NULL, *parent = NULL, *fan_vertex = NULL;
    keyed *keys = NULL;
    int32_t *fan_of_corner = NULL;
    int64_t *vertex_out = NULL;
    int in_range = 1, ok = 1;
    int64_t n_fans = 0, capacity = 0, largest = 0;

    if (!PyArg_ParseTuple(args, "y*n", &fb, &n_vertices)) {
        return NULL;
    }
    if (typed(&fb, "faces", K_INT, 8, 3) < 0 || check_len(&fb, 8, 3, &n_faces, "faces") < 0) {
        goto done;
    }
    const int64_t *faces = (const int64_t *)fb.buf;
    const int64_t n = 3 * (int64_t)n_faces, nv = n_vertices;
    if (n >= ((int64_t)1 << 31) || nv >= ((int64_t)1 << 31) || nv < 0) {
        PyErr_SetString(PyExc_ValueError, "corner_fans holds corners and vertices in 32 bits");
        goto done;
    }
    o_fan = new_buffer(n * 4, (void **)&fan_of_corner);
    if (o_fan == NULL) {
        goto done;
    }
    start = (int64_t *)calloc((size_t)nv + 1, sizeof(int64_t));
    corners = (int32_t *)malloc((size_t)(n ? n : 1) * sizeof(int32_t));
    after = (int32_t *)malloc((size_t)(n ? n : 1) * sizeof(int32_t));
    before = (int32_t *)malloc((size_t)(n ? n : 1) * sizeof(int32_t));
    capacity = nv + 16;
    fan_vertex = (int32_t *)malloc((size_t)capacity * sizeof(int32_t));
    if (!start || !corners || !after || !before || !fan_vertex) {
        PyErr_NoMemory();
        goto done;
    }
    Py_BEGIN_ALLOW_THREADS
    in_range = ids_in_range(faces, n, nv);
    if (in_range) {
        for (int64_t i = 0; i < n; i++) {
            start[faces[i] + 1]++;
        }
        for (int64_t v = 0; v < nv; v++) {
            largest = start[v + 1] > largest ? start[v + 1] : largest;
            start[v + 1] += start[v];
        }
        for (int64_t f = 0; f < n_faces; f++) {
            int64_t c3[3] = {faces[3 * f], faces[3 * f + 1], faces[3 * f + 2]};
            for (int k = 0; k < 3; k++) {
                int64_t v = c3[k];
                int64_t pos = start[v]++;
                corners[pos] = (int32_t)(3 * f + k);
                after[pos] = (int32_t)c3[(k + 1) % 3];
                before[pos] = (int32_t)c3[(k + 2) % 3];
            }
        }
        for (int64_t v = nv; v > 0; v--) {
            start[v] = start[v - 1];
        }
        start[0] = 0;
        keys = (keyed *)malloc((size_t)(2 * largest + 1) * sizeof(keyed));
        parent = (int32_t *)malloc((size_t)(largest + 1) * sizeof(int32_t));
        ok = keys != NULL && parent != NULL;
    }
    for (int64_t v = 0; in_range && ok && v < nv; v++) {
        int64_t s = start[v], d = start[v + 1] - s, m = 2 * d;
        for (int64_t t = 0; t < d; t++) {
            keys[2 * t].key = after[s + t];
            keys[2 * t].pos = 2 * t;
            keys[2 * t + 1].key = before[s + t];
            keys[2 * t + 1].pos = 2 * t + 1;
            parent[t] = (int32_t)t;
        }
        if (m > 64) {
            qsort(keys, (size_t)m, sizeof(keyed), keyed_cmp);
        }
        else {
            for (int64_t j = 1; j < m; j++) {
                keyed item = keys[j];
                int64_t i = j - 1;
                while (i >= 0 && keys[i].key > item.key) {
                    keys[i + 1] = keys[i];
                    i--;
                }
                keys[i + 1] = item;
            }
        }
        for (int64_t j = 0; j < m;) {
            int64_t run = j + 1;
            while (run < m && keys[run].key == keys[j].key) {
                run++;
            }
            if (run - j == 2) { /* a manifold edge: its two corners at v share a fan */
                int32_t a = root32(parent, (int32_t)(keys[j].pos >> 1));
                int32_t b = root32(parent, (int32_t)(keys[j + 1].pos >> 1));
                if (a < b) {
                    parent[b] = a;
                }
                else if (b < a) {
                    parent[a] = b;
                }
            }
            j = run;
        }
        /* fan ids: roots (each its component's smallest slot) numbered in slot order; the
         * keys' `pos` fields, no longer needed, hold each slot's fan */
        for (int64_t t = 0; t < d; t++) {
            int32_t r = root32(parent, (int32_t)t);
            int64_t fan;
            if (r == t) {
                if (n_fans == capacity) {
                    int32_t *grown = (int32_t *)realloc(fan_vertex,
                                                        (size_t)(2 * capacity) * sizeof(int32_t));
                    if (grown == NULL) {
                        ok = 0;
                        break;
                    }
                    fan_vertex = grown;
                    capacity *= 2;
                }
                fan_vertex[n_fans] = (int32_t)v;
                fan = n_fans++;
            }
            else {
                fan = keys[r].pos;
            }
            keys[t].pos = fan;
            fan_of_corner[corners[s + t]] = (int32_t)fan;
        }
    }
    Py_END_ALLOW_THREADS
    if (!in_range) {
        out_of_range("faces");
        goto done;
    }
    if (!ok) {
        PyErr_NoMemory();
        goto done;
    }
    o_vertex = new_buffer(n_fans * 8, (void **)&vertex_out);
    if (o_vertex == NULL) {
        goto done;
    }
    for (int64_t i = 0; i < n_fans; i++) {
        vertex_out[i] = fan_vertex[i];
    }
    result = Py_BuildValue("OLO", o_fan, (long long)n_fans, o_vertex);
done:
    Py_XDECREF(o_fan);
    Py_XDECREF(o_vertex);
    free(start);
    free(corners);
    free(after);
    free(before);
    free(parent);
    free(fan_vertex);
    free(keys);
    PyBuffer_Release(&fb);
    return result;
}

/* ==============================================================================
 * Self-intersections: the compiled passes of meshcheck/core/self_intersections.py.
 *
 * The filtered predicates use the same formulas in the same evaluation order as
 * predicates.py (no contraction: -ffp-contract=off), hence the same proven error bounds; a
 * pair any of whose predicates the filter leaves undecided is returned apart and decided
 * exactly by the numpy narrow phase, so the answers equal the numpy path's.
 * ============================================================================== */

/* = predicates.O3_ERR, O2_ERR, O3_LO, O3_HI, O2_LO, O2_HI (checked at import by
 * self_intersections: a mismatch is a KernelBuildError) */
#define O3_ERR 0x1p-49
#define O2_ERR 0x1p-50
#define O3_LO 0x1p-250
#define O3_HI 0x1p250
#define O2_LO 0x1p-480
#define O2_HI 0x1p480
#define UND 2

static inline int
in3(double x)
{
    double a = fabs(x);
    return (a == 0.0) | ((a >= O3_LO) & (a <= O3_HI));
}

static inline int
in2(double x)
{
    double a = fabs(x);
    return (a == 0.0) | ((a >= O2_LO) & (a <= O2_HI));
}

/* = predicates.orient3d_filter: -1, 0, 1, or UND */
static inline int
o3(const double *a, const double *b, const double *c, const double *d)
{
    double ax = b[0] - a[0], ay = b[1] - a[1], az = b[2] - a[2];
    double bx = c[0] - a[0], by = c[1] - a[1], bz = c[2] - a[2];
    double cx = d[0] - a[0], cy = d[1] - a[1], cz = d[2] - a[2];
    if (!(in3(ax) & in3(ay) & in3(az) & in3(bx) & in3(by) & in3(bz) & in3(cx) & in3(cy) &
          in3(cz))) {
        return UND;
    }
    double p1 = by * cz, p2 = bz * cy, p3 = bz * cx, p4 = bx * cz, p5 = bx * cy, p6 = by * cx;
    double det = ax * (p1 - p2) + ay * (p3 - p4) + az * (p5 - p6);
    double perm = fabs(ax) * (fabs(p1) + fabs(p2)) + fabs(ay) * (fabs(p3) + fabs(p4)) +
                  fabs(az) * (fabs(p5) + fabs(p6));
    if (fabs(det) > O3_ERR * perm) {
        return det > 0.0 ? 1 : -1;
    }
    if (perm == 0.0) {
        return 0;
    }
    return UND;
}

/* = predicates.plane_filter: orient3d(face with plane terms r, p) */
static inline int
plane(const double *r, const double *p)
{
    double px = p[0] - r[0], py = p[1] - r[1], pz = p[2] - r[2];
    if (!((r[9] != 0.0) & in3(px) & in3(py) & in3(pz))) {
        return UND;
    }
    double det = r[3] * px + r[4] * py + r[5] * pz;
    double perm = r[6] * fabs(px) + r[7] * fabs(py) + r[8] * fabs(pz);
    if (fabs(det) > O3_ERR * perm) {
        return det > 0.0 ? 1 : -1;
    }
    if (perm == 0.0) {
        return 0;
    }
    return UND;
}

/* = predicates.orient2d_filter on coordinates ((k + 1) % 3, (k + 2) % 3) */
static inline int
o2(const double *a, const double *b, const double *c, int k)
{
    int i = (k + 1) % 3, j = (k + 2) % 3;
    double ax = b[i] - a[i], ay = b[j] - a[j], bx = c[i] - a[i], by = c[j] - a[j];
    if (!(in2(ax) & in2(ay) & in2(bx) & in2(by))) {
        return UND;
    }
    double p1 = ax * by, p2 = ay * bx;
    double det = p1 - p2, perm = fabs(p1) + fabs(p2);
    if (fabs(det) > O2_ERR * perm) {
        return det > 0.0 ? 1 : -1;
    }
    if (perm == 0.0) {
        return 0;
    }
    return UND;
}

static inline int
weak_same(int x, int y, int z)
{
    if (x == UND || y == UND || z == UND) {
        return UND;
    }
    return (x >= 0 && y >= 0 && z >= 0) || (x <= 0 && y <= 0 && z <= 0);
}

static inline int
strict_same(int x, int y, int z)
{
    if (x == UND || y == UND || z == UND) {
        return UND;
    }
    return (x > 0 && y > 0 && z > 0) || (x < 0 && y < 0 && z < 0);
}

static inline int
outside(int o, int s)
{
    return s != UND && o * s < 0;
}

/* = self_intersections._seg_tri_2d for one pair: 1 meets, 0 apart, UND */
static int
seg_tri_2d(const double *p, const double *q, const double *t0, const double *t1,
           const double *t2, int o, int k)
{
    int unsure = 0;
    const double *us[3] = {t0, t1, t2}, *ws[3] = {t1, t2, t0};
    for (int e = 0; e < 3; e++) {
        int s1 = o2(us[e], ws[e], p, k), s2 = o2(us[e], ws[e], q, k);
        if (outside(o, s1) && outside(o, s2)) {
            return 0;
        }
        if (s1 == UND || s2 == UND) {
            unsure = 1;
        }
    }
    int r = strict_same(o2(p, q, t0, k), o2(p, q, t1, k), o2(p, q, t2, k));
    if (r == 1) {
        return 0;
    }
    if (unsure || r == UND) {
        return UND;
    }
    return 1;
}

static int
outside_all(const double *u, const double *w, int o, const double *x0, const double *x1,
            const double *x2, int k)
{
    int s0 = o2(u, w, x0, k), s1 = o2(u, w, x1, k), s2 = o2(u, w, x2, k);
    if (outside(o, s0) && outside(o, s1) && outside(o, s2)) {
        return 1;
    }
    if (s0 == UND || s1 == UND || s2 == UND) {
        return UND;
    }
    return 0;
}

/* = self_intersections._tri_tri_2d for one pair: 1 meets, 0 apart, UND */
static int
tri_tri_2d(const double *a0, const double *a1, const double *a2, int oa, const double *b0,
           const double *b1, const double *b2, int ob, int k)
{
    int unsure = 0;
    for (int e = 0; e < 6; e++) {
        int r;
        switch (e) {
        case 0: r = outside_all(a0, a1, oa, b0, b1, b2, k); break;
        case 1: r = outside_all(a1, a2, oa, b0, b1, b2, k); break;
        case 2: r = outside_all(a2, a0, oa, b0, b1, b2, k); break;
        case 3: r = outside_all(b0, b1, ob, a0, a1, a2, k); break;
        case 4: r = outside_all(b1, b2, ob, a0, a1, a2, k); break;
        default: r = outside_all(b2, b0, ob, a0, a1, a2, k); break;
        }
        if (r == 1) {
            return 0;
        }
        if (r == UND) {
            unsure = 1;
        }
    }
    return unsure ? UND : 1;
}

static inline int
transversal(int p, int q)
{
    return p * q <= 0 && (p != 0 || q != 0);
}

/* the corners and plane terms of one face from the vertices: the same operations as
 * predicates.plane_terms (and as the old prepared arrays), so the same doubles */
static inline void
face_terms(const double *Vt, const int64_t *ix, double *P, double *r)
{
    for (int i = 0; i < 3; i++) {
        for (int c = 0; c < 3; c++) {
            P[3 * i + c] = Vt[3 * ix[i] + c];
        }
    }
    double bx = P[3] - P[0], by = P[4] - P[1], bz = P[5] - P[2];
    double cx = P[6] - P[0], cy = P[7] - P[1], cz = P[8] - P[2];
    double p1 = by * cz, p2 = bz * cy, p3 = bz * cx, p4 = bx * cz, p5 = bx * cy, p6 = by * cx;
    r[0] = P[0];
    r[1] = P[1];
    r[2] = P[2];
    r[3] = p1 - p2;
    r[4] = p3 - p4;
    r[5] = p5 - p6;
    r[6] = fabs(p1) + fabs(p2);
    r[7] = fabs(p3) + fabs(p4);
    r[8] = fabs(p5) + fabs(p6);
    r[9] = (in3(bx) & in3(by) & in3(bz) & in3(cx) & in3(cy) & in3(cz)) ? 1.0 : 0.0;
}

#define PA(i) (pa + 3 * (i))
#define PB(i) (pb + 3 * (i))

/* = self_intersections._narrow for one candidate pair (vertex indices, corners and plane
 * terms of each face, face a's projection axis and orientation): 1 counts, 0 not, UND */
static int
narrow(const int64_t *ia, const int64_t *ib, const double *pa, const double *ra, const double *pb,
       const double *rb, int k, int oa)
{
    int shared = 0, ja = -1, na = -1, jb = -1, nb = -1;
    for (int i = 0; i < 3; i++) {
        if (ia[i] == ib[0] || ia[i] == ib[1] || ia[i] == ib[2]) {
            shared++;
            ja = i;
        }
        else {
            na = i;
        }
    }
    for (int j = 0; j < 3; j++) {
        if (ib[j] == ia[0] || ib[j] == ia[1] || ib[j] == ia[2]) {
            jb = j;
        }
        else {
            nb = j;
        }
    }
    if (shared == 3) {
        return 1;
    }
    if (shared == 2) {
        if (nb < 0) {
            return UND; /* b repeats a vertex (no face the filter keeps): decided exactly */
        }
        /* certificate: b3 not on a3's side of uw in a's projection (see _narrow_edge) */
        const double *b3 = PB(nb);
        int o = o2(PA((na + 1) % 3), PA((na + 2) % 3), b3, k);
        if (o != UND && o != oa) {
            return 0;
        }
        int s = plane(ra, b3);
        if (s != 0) {
            return s == UND ? UND : 0;
        }
        if (o == UND) {
            return UND;
        }
        return 1;
    }
    if (shared == 1) {
        const double *v = PA(ja), *a1 = PA((ja + 1) % 3), *a2 = PA((ja + 2) % 3);
        const double *b1 = PB((jb + 1) % 3), *b2 = PB((jb + 2) % 3);
        int sa1 = plane(rb, a1), sa2 = plane(rb, a2);
        if (strict_same(sa1, sa2, sa1) == 1) {
            return 0;
        }
        int sb1 = plane(ra, b1), sb2 = plane(ra, b2);
        if (strict_same(sb1, sb2, sb1) == 1) {
            return 0;
        }
        if (sa1 == UND || sa2 == UND || sb1 == UND || sb2 == UND) {
            /* certificate: disjoint but for v in a's projection */
            int ob = o2(v, b1, b2, k);
            if (ob == UND) {
                ob = 0;
            }
            if (seg_tri_2d(a1, a2, v, b1, b2, ob, k) == 0 &&
                seg_tri_2d(b1, b2, v, a1, a2, oa, k) == 0) {
                return 0;
            }
            return UND;
        }
        if (sa1 == 0 && sa2 == 0) {
            int ob = o2(v, b1, b2, k);
            if (ob == UND) {
                return UND;
            }
            int r = seg_tri_2d(a1, a2, v, b1, b2, ob, k);
            if (r != 0) {
                return r;
            }
            return seg_tri_2d(b1, b2, v, a1, a2, oa, k);
        }
        int w2 = o3(a1, a2, b1, b2);
        int r = weak_same(o3(a1, a2, v, b1), w2, o3(a1, a2, b2, v));
        if (r != 0) {
            return r;
        }
        return weak_same(o3(b1, b2, v, a1), w2, o3(b1, b2, a2, v));
    }
    /* no shared vertex */
    int s0 = plane(ra, PB(0)), s1 = plane(ra, PB(1)), s2 = plane(ra, PB(2));
    if (strict_same(s0, s1, s2) == 1) {
        return 0;
    }
    int t0 = plane(rb, PA(0)), t1 = plane(rb, PA(1)), t2 = plane(rb, PA(2));
    if (strict_same(t0, t1, t2) == 1) {
        return 0;
    }
    if (s0 == UND || s1 == UND || s2 == UND || t0 == UND || t1 == UND || t2 == UND) {
        /* certificate: disjoint in a's projection */
        int ob = o2(PB(0), PB(1), PB(2), k);
        if (ob == UND) {
            ob = 0;
        }
        int r = tri_tri_2d(PA(0), PA(1), PA(2), oa, PB(0), PB(1),
                           PB(2), ob, k);
        return r == 0 ? 0 : UND;
    }
    if (s0 == 0 && s1 == 0 && s2 == 0) {
        int ob = o2(PB(0), PB(1), PB(2), k);
        if (ob == UND) {
            return UND;
        }
        return tri_tri_2d(PA(0), PA(1), PA(2), oa, PB(0), PB(1),
                          PB(2), ob, k);
    }
    int undecided = 0;
    int ss[3] = {s0, s1, s2}, tt[3] = {t0, t1, t2};
    for (int i = 0; i < 3; i++) {
        if (transversal(ss[i], ss[(i + 1) % 3])) {
            const double *bp = PB(i), *bq = PB((i + 1) % 3);
            int r = weak_same(o3(bp, bq, PA(0), PA(1)), o3(bp, bq, PA(1), PA(2)),
                              o3(bp, bq, PA(2), PA(0)));
            if (r == 1) {
                return 1;
            }
            if (r == UND) {
                undecided = 1;
            }
        }
    }
    for (int j = 0; j < 3; j++) {
        if (transversal(tt[j], tt[(j + 1) % 3])) {
            const double *ap = PA(j), *aq = PA((j + 1) % 3);
            int r = weak_same(o3(PB(0), PB(1), ap, aq), o3(PB(1), PB(2), ap, aq),
                              o3(PB(2), PB(0), ap, aq));
            if (r == 1) {
                return 1;
            }
            if (r == UND) {
                undecided = 1;
            }
        }
    }
    return undecided ? UND : 0;
}

#undef PA
#undef PB

/* a growable list of (a, b) int64 pairs */
typedef struct {
    int64_t *data;
    int64_t n, cap;
} pairs_t;

static int
push_pair(pairs_t *p, int64_t a, int64_t b)
{
    if (p->n == p->cap) {
        int64_t cap = p->cap ? 2 * p->cap : 256;
        int64_t *d = (int64_t *)realloc(p->data, (size_t)cap * 2 * sizeof(int64_t));
        if (d == NULL) {
            return 0;
        }
        p->data = d;
        p->cap = cap;
    }
    p->data[2 * p->n] = a;
    p->data[2 * p->n + 1] = b;
    p->n++;
    return 1;
}

static PyObject *
pairs_bytes(pairs_t *p)
{
    return PyByteArray_FromStringAndSize((const char *)p->data, (Py_ssize_t)(p->n * 16));
}

/* ------------------------------------------------------------------------------ preparation */

/* the float32 box (lo xyz, hi xyz) of one face's corners in Vb, rounded outwards (it holds
 * the exact box: a candidate filter only); returns its largest extent */
static inline double
face_box(const double *Vb, int64_t i0, int64_t i1, int64_t i2, float *B)
{
    double e = 0.0;
    for (int c = 0; c < 3; c++) {
        double x0 = Vb[3 * i0 + c], x1 = Vb[3 * i1 + c], x2 = Vb[3 * i2 + c];
        double lo = x0 < x1 ? x0 : x1, hi = x0 > x1 ? x0 : x1;
        lo = lo < x2 ? lo : x2;
        hi = hi > x2 ? hi : x2;
        float l = (float)lo, h = (float)hi;
        if ((double)l > lo) {
            l = nextafterf(l, -INFINITY);
        }
        if ((double)h < hi) {
            h = nextafterf(h, INFINITY);
        }
        B[c] = l;
        B[3 + c] = h;
        double d = (double)h - (double)l;
        e = c ? (d > e ? d : e) : d;
    }
    return e;
}

/* self_intersections' face filter over faces f0..f1-1 */
static PyObject *
si_face_filter(PyObject *self, PyObject *args)
{
    Py_buffer vt, vb, fb, box, ext, ax, ori;
    Py_ssize_t f0, f1, nvt, nvb, nf;
    int in_range = 1;
    PyObject *result = NULL;
    if (!PyArg_ParseTuple(args, "y*y*y*nnw*w*w*w*", &vt, &vb, &fb, &f0, &f1, &box, &ext, &ax,
                          &ori)) {
        return NULL;
    }
    if (typed(&vt, "Vt", K_FLOAT, 8, 3) < 0 || typed(&vb, "Vb", K_FLOAT, 8, 3) < 0 ||
        typed(&fb, "F", K_INT, 8, 3) < 0 || typed(&box, "box", K_FLOAT, 4, 6) < 0 ||
        typed(&ext, "ext", K_FLOAT, 8, 0) < 0 || typed(&ax, "axis", K_INT, 1, 0) < 0 ||
        typed(&ori, "orient", K_INT, 1, 0) < 0) {
        goto done;
    }
    {
        Py_buffer *ins[3] = {&vt, &vb, &fb}, *outs[4] = {&box, &ext, &ax, &ori};
        const char *in_names[3] = {"Vt", "Vb", "F"};
        const char *out_names[4] = {"box", "ext", "axis", "orient"};
        for (int o = 0; o < 4; o++) {
            for (int i = 0; i < 3; i++) {
                if (apart(outs[o], ins[i], out_names[o], in_names[i]) < 0) {
                    goto done;
                }
            }
        }
    }
    if (check_len(&vt, 8, 3, &nvt, "Vt") < 0 || check_len(&vb, 8, 3, &nvb, "Vb") < 0 ||
        check_len(&fb, 8, 3, &nf, "F") < 0 || check_exact(&box, 24 * nf, "box") < 0 ||
        check_exact(&ext, 8 * nf, "ext") < 0 || check_exact(&ax, nf, "axis") < 0 ||
        check_exact(&ori, nf, "orient") < 0) {
        goto done;
    }
    if (nvt != nvb || f0 < 0 || f1 > nf || f0 > f1) {
        PyErr_SetString(PyExc_ValueError, "face_filter: inconsistent sizes");
        goto done;
    }
    const double *Vt = (const double *)vt.buf, *Vb = (const double *)vb.buf;
    const int64_t *F = (const int64_t *)fb.buf;
    float *B = (float *)box.buf;
    double *E = (double *)ext.buf;
    int8_t *axis = (int8_t *)ax.buf, *orient = (int8_t *)ori.buf;
    Py_BEGIN_ALLOW_THREADS
    in_range = ids_in_range(F + 3 * f0, 3 * (f1 - f0), nvt);
    for (Py_ssize_t f = f0; in_range && f < f1; f++) {
        int64_t i0 = F[3 * f], i1 = F[3 * f + 1], i2 = F[3 * f + 2];
        E[f] = face_box(Vb, i0, i1, i2, B + 6 * f);
        axis[f] = 0;
        orient[f] = 0;
        if (i0 == i1 || i0 == i2 || i1 == i2) {
            continue;
        }
        double bx = Vt[3 * i1] - Vt[3 * i0], by = Vt[3 * i1 + 1] - Vt[3 * i0 + 1],
               bz = Vt[3 * i1 + 2] - Vt[3 * i0 + 2];
        double cx = Vt[3 * i2] - Vt[3 * i0], cy = Vt[3 * i2 + 1] - Vt[3 * i0 + 1],
               cz = Vt[3 * i2 + 2] - Vt[3 * i0 + 2];
        axis[f] = 3;
        if (!(in3(bx) & in3(by) & in3(bz) & in3(cx) & in3(cy) & in3(cz))) {
            continue;
        }
        double p1 = by * cz, p2 = bz * cy, p3 = bz * cx, p4 = bx * cz, p5 = bx * cy, p6 = by * cx;
        double ns[3] = {p1 - p2, p3 - p4, p5 - p6};
        double perms[3] = {fabs(p1) + fabs(p2), fabs(p3) + fabs(p4), fabs(p5) + fabs(p6)};
        double best = -1.0;
        for (int a = 0; a < 3; a++) {
            double n = ns[a], perm = perms[a];
            if (n != 0.0 && (fabs(n) > O2_ERR * perm || perm == 0.0) && fabs(n) > best) {
                best = fabs(n);
                axis[f] = (int8_t)a;
                orient[f] = n > 0.0 ? 1 : -1;
            }
        }
    }
    Py_END_ALLOW_THREADS
    if (!in_range) {
        out_of_range("face_filter");
        goto done;
    }
    result = Py_None;
    Py_INCREF(result);
done:
    PyBuffer_Release(&vt);
    PyBuffer_Release(&vb);
    PyBuffer_Release(&fb);
    PyBuffer_Release(&box);
    PyBuffer_Release(&ext);
    PyBuffer_Release(&ax);
    PyBuffer_Release(&ori);
    return result;
}

/* = box_stats: (faces with orient != 0, (low corner), (high corner)) of their boxes */
static PyObject *
si_box_stats(PyObject *self, PyObject *args)
{
    Py_buffer box, ori;
    Py_ssize_t n;
    PyObject *result = NULL;
    if (!PyArg_ParseTuple(args, "y*y*", &box, &ori)) {
        return NULL;
    }
    if (typed(&box, "box", K_FLOAT, 4, 6) < 0 || typed(&ori, "orient", K_INT, 1, 0) < 0 ||
        check_len(&box, 4, 6, &n, "box") < 0 || check_exact(&ori, n, "orient") < 0) {
        goto done;
    }
    const float *B = (const float *)box.buf;
    const int8_t *orient = (const int8_t *)ori.buf;
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    int64_t count = 0;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t f = 0; f < n; f++) {
        if (orient[f] == 0) {
            continue;
        }
        count++;
        for (int c = 0; c < 3; c++) {
            double l = B[6 * f + c], h = B[6 * f + 3 + c];
            lo[c] = l < lo[c] ? l : lo[c]; /* = min(lo, l) for finite boxes */
            hi[c] = h > hi[c] ? h : hi[c];
        }
    }
    Py_END_ALLOW_THREADS
    result = Py_BuildValue("L(ddd)(ddd)", (long long)count, lo[0], lo[1], lo[2], hi[0], hi[1],
                           hi[2]);
done:
    PyBuffer_Release(&box);
    PyBuffer_Release(&ori);
    return result;
}

/* keys and vals reordered by keys (non-negative), stably: LSD radix sort in place (scratch
 * of n each). 0 on no memory. */
static int
radix_sort(int64_t *keys, int64_t *vals, int64_t n)
{
    if (n == 0) {
        return 1;
    }
    int64_t top = 0;
    for (int64_t i = 0; i < n; i++) {
        top = keys[i] > top ? keys[i] : top;
    }
    int bits = 0;
    while (bits < 64 && (top >> bits) > 0) {
        bits++;
    }
    if (bits == 0) {
        return 1;
    }
    int passes = (bits + 10) / 11, digit = (bits + passes - 1) / passes;
    int64_t size = (int64_t)1 << digit, mask = size - 1;
    int64_t *k2 = (int64_t *)malloc((size_t)n * sizeof(int64_t));
    int64_t *v2 = (int64_t *)malloc((size_t)n * sizeof(int64_t));
    int64_t *count = (int64_t *)malloc((size_t)(size + 1) * sizeof(int64_t));
    if (!k2 || !v2 || !count) {
        free(k2);
        free(v2);
        free(count);
        return 0;
    }
    int64_t *k1 = keys, *v1 = vals;
    int shift = 0;
    for (int p = 0; p < passes; p++) {
        memset(count, 0, (size_t)(size + 1) * sizeof(int64_t));
        for (int64_t i = 0; i < n; i++) {
            count[((k1[i] >> shift) & mask) + 1]++;
        }
        for (int64_t d = 0; d < size; d++) {
            count[d + 1] += count[d];
        }
        for (int64_t i = 0; i < n; i++) {
            int64_t d = (k1[i] >> shift) & mask, t = count[d]++;
            k2[t] = k1[i];
            v2[t] = v1[i];
        }
        int64_t *tk = k1, *tv = v1;
        k1 = k2;
        v1 = v2;
        k2 = tk;
        v2 = tv;
        shift += digit;
    }
    if (k1 != keys) {
        memcpy(keys, k1, (size_t)n * sizeof(int64_t));
        memcpy(vals, v1, (size_t)n * sizeof(int64_t));
        k2 = k1;
        v2 = v1;
    }
    free(k2);
    free(v2);
    free(count);
    return 1;
}

/* = sort_pairs: (keys, vals) sorted by keys (non-negative int64), stably, as bytearrays */
static PyObject *
si_sort_pairs(PyObject *self, PyObject *args)
{
    Py_buffer kb, vb;
    Py_ssize_t n, nv;
    int ok = 1;
    PyObject *result = NULL, *ok_ = NULL, *ov = NULL;
    if (!PyArg_ParseTuple(args, "y*y*", &kb, &vb)) {
        return NULL;
    }
    if (typed(&kb, "keys", K_INT, 8, 0) < 0 || typed(&vb, "vals", K_INT, 8, 0) < 0 ||
        check_len(&kb, 8, 1, &n, "keys") < 0 || check_len(&vb, 8, 1, &nv, "vals") < 0) {
        goto done;
    }
    if (nv != n) {
        PyErr_SetString(PyExc_ValueError, "sort_pairs: keys and vals differ in length");
        goto done;
    }
    ok_ = PyByteArray_FromStringAndSize((const char *)kb.buf, kb.len);
    ov = PyByteArray_FromStringAndSize((const char *)vb.buf, vb.len);
    if (!ok_ || !ov) {
        goto done;
    }
    int64_t *k = (int64_t *)PyByteArray_AS_STRING(ok_), *v = (int64_t *)PyByteArray_AS_STRING(ov);
    for (Py_ssize_t i = 0; i < n; i++) {
        if (k[i] < 0) {
            PyErr_SetString(PyExc_ValueError, "sort_pairs: negative key");
            goto done;
        }
    }
    Py_BEGIN_ALLOW_THREADS
    ok = radix_sort(k, v, n);
    Py_END_ALLOW_THREADS
    if (!ok) {
        PyErr_NoMemory();
        goto done;
    }
    result = PyTuple_Pack(2, ok_, ov);
done:
    Py_XDECREF(ok_);
    Py_XDECREF(ov);
    PyBuffer_Release(&kb);
    PyBuffer_Release(&vb);
    return result;
}

/* The cell of coordinate x on a grid axis of `dim` cells, floor((x - origin) * inv), in *out:
 * 1 when it lies in [0, dim), 0 otherwise (NaN, inf and values past 2^62 are never converted
 * to an integer). Inside the kernels' grids every box lies in [origin, upper], so in range. */
static inline int
cell_in(double x, double origin, double inv, int64_t dim, int64_t *out)
{
    double d = floor((x - origin) * inv);
    if (!(d >= 0.0 && d < 0x1p62)) {
        return 0;
    }
    *out = (int64_t)d;
    return *out < dim;
}

/* face_levels(ext f64 (n), orient i8 (n), cell, none, out level i8 (n)): each face's grid
 * level, ceil(log2(ext / cell)) clipped at 0 (at most 41: cells are at least 2^-40 of the
 * span), and `none` for the faces that take no part (orient 0) */
static PyObject *
si_face_levels(PyObject *self, PyObject *args)
{
    Py_buffer extb, orib, lvlb;
    double cell;
    int none;
    Py_ssize_t n;
    if (!PyArg_ParseTuple(args, "y*y*diw*", &extb, &orib, &cell, &none, &lvlb)) {
        return NULL;
    }
    PyObject *result = NULL;
    if (typed(&extb, "ext", K_FLOAT, 8, 0) < 0 || typed(&orib, "orient", K_INT, 1, 0) < 0 ||
        typed(&lvlb, "level", K_INT, 1, 0) < 0 || apart(&lvlb, &extb, "level", "ext") < 0 ||
        apart(&lvlb, &orib, "level", "orient") < 0 || check_len(&extb, 8, 1, &n, "ext") < 0 ||
        check_exact(&orib, n, "orient") < 0 || check_exact(&lvlb, n, "level") < 0) {
        goto done;
    }
    if (!(isfinite(cell) && cell > 0.0)) {
        PyErr_SetString(PyExc_ValueError, "face_levels: cell must be finite and positive");
        goto done;
    }
    if (none < 1 || none > INT8_MAX) {
        PyErr_SetString(PyExc_ValueError, "face_levels: none must be in [1, 127] (an int8 level)");
        goto done;
    }
    const double *ext = (const double *)extb.buf;
    int8_t *lvl = (int8_t *)lvlb.buf;
    const int8_t *orient = (const int8_t *)orib.buf;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t f = 0; f < n; f++) {
        /* compared as a double, converted only once below `none` (inf: none - 1) */
        double q = ext[f] / cell;
        double l = q > 1.0 ? ceil(log2(q)) : 0.0;
        lvl[f] = (int8_t)(orient[f] == 0 ? none : (l < (double)none ? (int)l : none - 1));
    }
    Py_END_ALLOW_THREADS
    result = Py_None;
    Py_INCREF(result);
done:
    PyBuffer_Release(&extb);
    PyBuffer_Release(&orib);
    PyBuffer_Release(&lvlb);
    return result;
}

/* ------------------------------------------------------------------------------ broad phase */

typedef struct {
    const float *box;
    const int8_t *level;
    int64_t n, lv;
    double origin[3], inv;
    int64_t dims[3];
    int64_t z0, z1; /* the slab of cells iz in [z0, z1) (all: 0, dims[2]) */
    const int32_t *sel; /* the faces to read (NULL: all), nsel of them */
    int64_t nsel;
} grid_t;

/* the face's cells (low xyz, high xyz): 1, or 0 when a corner is outside the grid (or not a
 * number) or the box is inverted */
static inline int
cells(const grid_t *g, int64_t f, int64_t c[6])
{
    const float *b = g->box + 6 * f;
    for (int k = 0; k < 3; k++) {
        if (!cell_in(b[k], g->origin[k], g->inv, g->dims[k], &c[k]) ||
            !cell_in(b[3 + k], g->origin[k], g->inv, g->dims[k], &c[3 + k]) || c[k] > c[3 + k]) {
            return 0;
        }
    }
    return 1;
}

static PyObject *
bad_box(const char *name)
{
    PyErr_Format(PyExc_ValueError,
                 "%s: a face's box is inverted, not finite or outside the grid's dims", name);
    return NULL;
}

/* The grid's arguments, checked: box float32 (n, 6), level int8 (n), origin float64 (3) finite,
 * inv finite and positive, dims int64 (3) each >= 1 with a product below 2^62 (cell keys fit
 * in int64), and the slab 0 <= z0 <= z1 <= dims[2] (z1 = -1: dims[2]). */
static int
parse_grid(grid_t *g, Py_buffer *box, Py_buffer *level, Py_ssize_t lv, Py_buffer *org, double inv,
           Py_buffer *dim)
{
    Py_ssize_t n;
    if (typed(box, "box", K_FLOAT, 4, 6) < 0 || typed(level, "level", K_INT, 1, 0) < 0 ||
        typed(org, "origin", K_FLOAT, 8, 0) < 0 || typed(dim, "dims", K_INT, 8, 0) < 0 ||
        check_len(box, 4, 6, &n, "box") < 0 || check_exact(level, n, "level") < 0 ||
        check_exact(org, 24, "origin") < 0 || check_exact(dim, 24, "dims") < 0) {
        return -1;
    }
    g->box = (const float *)box->buf;
    g->level = (const int8_t *)level->buf;
    g->n = n;
    g->lv = lv;
    memcpy(g->origin, org->buf, 24);
    memcpy(g->dims, dim->buf, 24);
    g->inv = inv;
    if (!(isfinite(inv) && inv > 0.0) || !isfinite(g->origin[0]) || !isfinite(g->origin[1]) ||
        !isfinite(g->origin[2])) {
        PyErr_SetString(PyExc_ValueError, "grid: origin and inv must be finite, inv positive");
        return -1;
    }
    const int64_t limit = (int64_t)1 << 62;
    if (g->dims[0] < 1 || g->dims[1] < 1 || g->dims[2] < 1 || g->dims[0] >= limit ||
        g->dims[1] >= limit / g->dims[0] || g->dims[2] >= limit / (g->dims[0] * g->dims[1])) {
        PyErr_SetString(PyExc_ValueError,
                        "grid: dims must be positive with a product below 2**62");
        return -1;
    }
    if (g->z1 == -1) {
        g->z1 = g->dims[2];
    }
    if (g->z0 < 0 || g->z0 > g->z1 || g->z1 > g->dims[2]) {
        PyErr_SetString(PyExc_ValueError, "grid: bad slab (0 <= z0 <= z1 <= dims[2])");
        return -1;
    }
    g->sel = NULL;
    g->nsel = n;
    return 0;
}

/* the faces of a slab given as a list (slab_faces): g reads only those */
static int
parse_sel(grid_t *g, Py_buffer *sel)
{
    Py_ssize_t m;
    if (sel->obj == NULL) {
        return 0;
    }
    if (typed(sel, "faces", K_INT, 4, 0) < 0 || check_len(sel, 4, 1, &m, "faces") < 0) {
        return -1;
    }
    const int32_t *ids = (const int32_t *)sel->buf;
    for (Py_ssize_t q = 0; q < m; q++) {
        if (ids[q] < 0 || ids[q] >= g->n) {
            out_of_range("grid faces");
            return -1;
        }
    }
    g->sel = ids;
    g->nsel = m;
    return 0;
}

#define GRID_FACE(g, q) ((g).sel ? (g).sel[q] : (q))

/* the face's cells clipped to the slab; 0 if it has none there, -1 if its box is bad (see
 * `cells`) */
static inline int
slab_cells(const grid_t *g, int64_t f, int64_t c[6], int64_t *zlo, int64_t *zhi)
{
    if (!cells(g, f, c)) {
        return -1;
    }
    *zlo = c[2] > g->z0 ? c[2] : g->z0;
    *zhi = c[5] < g->z1 - 1 ? c[5] : g->z1 - 1;
    return *zlo <= *zhi;
}


/* slab_faces(box, level, lv, origin, inv, dims, cuts i64 (S+1)): the faces of level <= lv
 * whose cells reach each slab cuts[s] <= iz < cuts[s+1], as (starts (S+1), faces) int64
 * bytes, so that each slab's grid reads its own faces only */
static PyObject *
si_slab_faces(PyObject *self, PyObject *args)
{
    Py_buffer box, level, org, dim, cutb;
    Py_ssize_t lv, nc;
    double inv;
    grid_t g;
    PyObject *result = NULL, *o_starts = NULL, *o_faces = NULL;
    int64_t *starts = NULL;
    int32_t *faces = NULL;
    if (!PyArg_ParseTuple(args, "y*y*ny*dy*y*", &box, &level, &lv, &org, &inv, &dim, &cutb)) {
        return NULL;
    }
    g.z0 = 0;
    g.z1 = -1;
    if (parse_grid(&g, &box, &level, lv, &org, inv, &dim) < 0 ||
        typed(&cutb, "cuts", K_INT, 8, 0) < 0 || check_len(&cutb, 8, 1, &nc, "cuts") < 0) {
        goto done;
    }
    const int64_t *cuts = (const int64_t *)cutb.buf;
    int64_t S = nc - 1;
    for (int64_t s = 0; s < S; s++) {
        if (cuts[s] > cuts[s + 1]) {
            S = -1;
        }
    }
    if (S < 1 || g.n >= ((int64_t)1 << 31)) {
        PyErr_SetString(PyExc_ValueError, "slab_faces: cuts must be increasing, faces < 2^31");
        goto done;
    }
    o_starts = new_buffer((S + 1) * 8, (void **)&starts);
    if (o_starts == NULL) {
        goto done;
    }
    memset(starts, 0, (size_t)(S + 1) * 8);
    int64_t total = 0;
    int bad = 0;
    for (int pass = 0; pass < 2; pass++) {
        Py_BEGIN_ALLOW_THREADS
        for (int64_t f = 0; f < g.n; f++) {
            if (g.level[f] > g.lv) {
                continue;
            }
            const float *b = g.box + 6 * f;
            int64_t lo, hi;
            if (!cell_in(b[2], g.origin[2], g.inv, g.dims[2], &lo) ||
                !cell_in(b[5], g.origin[2], g.inv, g.dims[2], &hi) || lo > hi) {
                bad = 1; /* the first pass stops here; the second never meets it */
                break;
            }
            int64_t a = 0, e = S; /* the last slab whose cut is <= lo */
            while (e - a > 1) {
                int64_t m = (a + e) / 2;
                if (cuts[m] <= lo) {
                    a = m;
                }
                else {
                    e = m;
                }
            }
            for (int64_t s = a; s < S && cuts[s] <= hi; s++) {
                if (cuts[s + 1] <= lo || cuts[s] == cuts[s + 1]) {
                    continue;
                }
                if (pass == 0) {
                    starts[s + 1]++;
                }
                else {
                    faces[starts[s]++] = (int32_t)f;
                }
            }
        }
        Py_END_ALLOW_THREADS
        if (bad) {
            bad_box("slab_faces");
            goto done;
        }
        if (pass == 0) {
            for (int64_t s = 0; s < S; s++) {
                starts[s + 1] += starts[s];
            }
            total = starts[S];
            o_faces = new_buffer(total * 4, (void **)&faces);
            if (o_faces == NULL) {
                goto done;
            }
        }
    }
    /* the fill advanced starts[s] to the end of slab s: shift back */
    for (int64_t s = S; s > 0; s--) {
        starts[s] = starts[s - 1];
    }
    starts[0] = 0;
    result = PyTuple_Pack(2, o_starts, o_faces);
done:
    Py_XDECREF(o_starts);
    Py_XDECREF(o_faces);
    PyBuffer_Release(&box);
    PyBuffer_Release(&level);
    PyBuffer_Release(&org);
    PyBuffer_Release(&dim);
    PyBuffer_Release(&cutb);
    return result;
}

/* = level_entries: the grid of level lv by a radix sort of its entries. Returns (starts,
 * face, corner, native) as bytearrays. */
static PyObject *
si_level_entries(PyObject *self, PyObject *args)
{
    Py_buffer box, level, org, dim, selb = {0};
    Py_ssize_t lv;
    double inv;
    grid_t g;
    int ok = 1;
    PyObject *result = NULL, *o_starts = NULL, *o_face = NULL, *o_corner = NULL,
             *o_native = NULL;
    int64_t *keys = NULL, *vals = NULL, *starts = NULL, *face = NULL;
    uint8_t *corner = NULL, *native = NULL;
    g.z0 = 0;
    g.z1 = -1;
    if (!PyArg_ParseTuple(args, "y*y*ny*dy*|LLy*", &box, &level, &lv, &org, &inv, &dim, &g.z0,
                          &g.z1, &selb)) {
        return NULL;
    }
    if (parse_grid(&g, &box, &level, lv, &org, inv, &dim) < 0 || parse_sel(&g, &selb) < 0) {
        goto done;
    }
    int64_t total = 0;
    int bad = 0;
    /* entries a grid may hold (keys and vals: 16 bytes each); each face's count is below
     * the grid's cells, < 2^62, so the sum is checked before it could overflow */
    const int64_t most = (int64_t)(PY_SSIZE_T_MAX / 16);
    Py_BEGIN_ALLOW_THREADS
    for (int64_t q = 0; q < g.nsel; q++) {
        int64_t f = GRID_FACE(g, q);
        int64_t c[6], zlo, zhi;
        if (g.level[f] > g.lv) {
            continue;
        }
        int r = slab_cells(&g, f, c, &zlo, &zhi);
        if (r < 0) {
            bad = 1;
            break;
        }
        if (r > 0) {
            int64_t k = (c[3] - c[0] + 1) * (c[4] - c[1] + 1) * (zhi - zlo + 1);
            if (k > most - total) {
                ok = 0;
                break;
            }
            total += k;
        }
    }
    if (!bad && ok) {
        keys = (int64_t *)malloc((size_t)(total ? total : 1) * sizeof(int64_t));
        vals = (int64_t *)malloc((size_t)(total ? total : 1) * sizeof(int64_t));
        ok = keys != NULL && vals != NULL;
    }
    int64_t m = 0;
    for (int64_t q = 0; !bad && ok && q < g.nsel; q++) {
        int64_t f = GRID_FACE(g, q);
        if (g.level[f] > g.lv) {
            continue;
        }
        int64_t finer = g.level[f] < g.lv, c[6], zlo, zhi;
        if (slab_cells(&g, f, c, &zlo, &zhi) <= 0) {
            continue;
        }
        for (int64_t iz = zlo; iz <= zhi; iz++) {
            int bz = iz == c[2] ? 4 : 0;
            for (int64_t iy = c[1]; iy <= c[4]; iy++) {
                int by = iy == c[1] ? 2 : 0;
                for (int64_t ix = c[0]; ix <= c[3]; ix++) {
                    int bx = ix == c[0] ? 1 : 0;
                    keys[m] = 2 * (ix + g.dims[0] * (iy + g.dims[1] * iz)) + finer;
                    vals[m] = 8 * f + (bx | by | bz);
                    m++;
                }
            }
        }
    }
    if (!bad && ok) {
        ok = radix_sort(keys, vals, total);
    }
    Py_END_ALLOW_THREADS
    if (bad) {
        bad_box("level_entries");
        goto done;
    }
    if (!ok) {
        PyErr_NoMemory();
        goto done;
    }
    /* keep the buckets holding a native entry (sorted first); sizes: at most total */
    int64_t nb = 0, k = 0;
    for (int64_t i = 0; i < total;) {
        int64_t cell = keys[i] >> 1, j = i;
        while (j < total && (keys[j] >> 1) == cell) {
            j++;
        }
        if ((keys[i] & 1) == 0) {
            nb++;
            k += j - i;
        }
        i = j;
    }
    o_starts = new_buffer((nb + 1) * 8, (void **)&starts);
    o_face = new_buffer(k * 8, (void **)&face);
    o_corner = new_buffer(k, (void **)&corner);
    o_native = new_buffer(k, (void **)&native);
    if (!o_starts || !o_face || !o_corner || !o_native) {
        goto done;
    }
    Py_BEGIN_ALLOW_THREADS
    int64_t b = 0, w = 0;
    for (int64_t i = 0; i < total;) {
        int64_t cell = keys[i] >> 1, j = i;
        while (j < total && (keys[j] >> 1) == cell) {
            j++;
        }
        if ((keys[i] & 1) == 0) {
            starts[b++] = w;
            for (int64_t t = i; t < j; t++) {
                face[w] = vals[t] >> 3;
                corner[w] = (uint8_t)(vals[t] & 7);
                native[w] = (keys[t] & 1) == 0;
                w++;
            }
        }
        i = j;
    }
    starts[b] = w;
    Py_END_ALLOW_THREADS
    result = PyTuple_Pack(4, o_starts, o_face, o_corner, o_native);
done:
    Py_XDECREF(o_starts);
    Py_XDECREF(o_face);
    Py_XDECREF(o_corner);
    Py_XDECREF(o_native);
    free(keys);
    free(vals);
    PyBuffer_Release(&box);
    PyBuffer_Release(&level);
    PyBuffer_Release(&org);
    PyBuffer_Release(&dim);
    PyBuffer_Release(&selb);
    return result;
}

/* = level_entries_dense: by a counting sort over all the cells of the level (`cnt` int32 and
 * `mark` uint8: zeroed, one per cell). Returns (starts, face, corner, native, ok). */
static PyObject *
si_level_entries_dense(PyObject *self, PyObject *args)
{
    Py_buffer box, level, org, dim, cntb, markb, selb = {0};
    Py_ssize_t lv, n_cells, n_mark;
    double inv;
    grid_t g;
    PyObject *result = NULL, *o_starts = NULL, *o_face = NULL, *o_corner = NULL,
             *o_native = NULL;
    int64_t *starts = NULL, *face = NULL;
    uint8_t *corner = NULL, *native = NULL;
    g.z0 = 0;
    g.z1 = -1;
    if (!PyArg_ParseTuple(args, "y*y*ny*dy*w*w*|LLy*", &box, &level, &lv, &org, &inv, &dim,
                          &cntb, &markb, &g.z0, &g.z1, &selb)) {
        return NULL;
    }
    if (parse_grid(&g, &box, &level, lv, &org, inv, &dim) < 0 || parse_sel(&g, &selb) < 0 ||
        typed(&cntb, "cnt", K_INT, 4, 0) < 0 || typed(&markb, "mark", K_MASK, 1, 0) < 0 ||
        apart(&cntb, &markb, "cnt", "mark") < 0 || apart(&cntb, &box, "cnt", "box") < 0 ||
        apart(&cntb, &level, "cnt", "level") < 0 || apart(&cntb, &selb, "cnt", "faces") < 0 ||
        apart(&markb, &box, "mark", "box") < 0 || apart(&markb, &level, "mark", "level") < 0 ||
        apart(&markb, &selb, "mark", "faces") < 0 ||
        check_len(&cntb, 4, 1, &n_cells, "cnt") < 0 ||
        check_len(&markb, 1, 1, &n_mark, "mark") < 0) {
        goto done;
    }
    /* dims were checked: the slab's cell count cannot overflow */
    if (n_mark != n_cells || g.dims[0] * g.dims[1] * (g.z1 - g.z0) > n_cells) {
        PyErr_SetString(PyExc_ValueError, "level_entries_dense: fewer cells than the grid's");
        goto done;
    }
    int32_t *cnt = (int32_t *)cntb.buf;
    uint8_t *mark = (uint8_t *)markb.buf;
    int64_t total = 0, n_buckets = 0;
    int fits = 1, bad = 0;
    Py_BEGIN_ALLOW_THREADS
    /* the counts and marks start at zero whatever the caller passed (the bucket offsets are
     * computed from them, so stray counts would place entries past the outputs) */
    memset(cnt, 0, (size_t)n_cells * sizeof(int32_t));
    memset(mark, 0, (size_t)n_cells);
    for (int finer = 0; finer < 2 && fits && !bad; finer++) {
        for (int64_t q = 0; q < g.nsel; q++) {
            int64_t f = GRID_FACE(g, q);
            if (finer == 0 ? g.level[f] != g.lv : g.level[f] >= g.lv) {
                continue;
            }
            int64_t c[6], zlo, zhi;
            int r = slab_cells(&g, f, c, &zlo, &zhi);
            if (r < 0) {
                bad = 1;
                break;
            }
            if (r == 0) {
                continue;
            }
            for (int64_t iz = zlo; iz <= zhi; iz++) {
                for (int64_t iy = c[1]; iy <= c[4]; iy++) {
                    for (int64_t ix = c[0]; ix <= c[3]; ix++) {
                        int64_t key = ix + g.dims[0] * (iy + g.dims[1] * (iz - g.z0));
                        if (finer == 0) {
                            mark[key] = 1;
                        }
                        else if (mark[key] == 0) {
                            continue;
                        }
                        cnt[key]++;
                        total++;
                    }
                }
            }
            if (total >= ((int64_t)1 << 31) - 1) {
                fits = 0;
                break;
            }
        }
    }
    if (fits && !bad) {
        for (Py_ssize_t c = 0; c < n_cells; c++) {
            n_buckets += cnt[c] > 0;
        }
    }
    Py_END_ALLOW_THREADS
    if (bad) {
        bad_box("level_entries_dense");
        goto done;
    }
    if (!fits) {
        PyObject *e8 = PyByteArray_FromStringAndSize(NULL, 0);
        if (e8 != NULL) {
            result = Py_BuildValue("OOOOO", e8, e8, e8, e8, Py_False);
            Py_DECREF(e8);
        }
        goto done;
    }
    o_starts = new_buffer((n_buckets + 1) * 8, (void **)&starts);
    o_face = new_buffer(total * 8, (void **)&face);
    o_corner = new_buffer(total, (void **)&corner);
    o_native = new_buffer(total, (void **)&native);
    if (!o_starts || !o_face || !o_corner || !o_native) {
        goto done;
    }
    Py_BEGIN_ALLOW_THREADS
    int64_t b = 0, run = 0;
    for (Py_ssize_t c = 0; c < n_cells; c++) {
        int32_t k = cnt[c];
        if (k > 0) {
            starts[b++] = run;
            cnt[c] = (int32_t)run;
            run += k;
        }
    }
    starts[n_buckets] = run;
    for (int finer = 0; finer < 2; finer++) {
        for (int64_t q = 0; q < g.nsel; q++) {
            int64_t f = GRID_FACE(g, q);
            if (finer == 0 ? g.level[f] != g.lv : g.level[f] >= g.lv) {
                continue;
            }
            int64_t c[6], zlo, zhi;
            if (slab_cells(&g, f, c, &zlo, &zhi) <= 0) {
                continue;
            }
            for (int64_t iz = zlo; iz <= zhi; iz++) {
                int bz = iz == c[2] ? 4 : 0;
                for (int64_t iy = c[1]; iy <= c[4]; iy++) {
                    int by = iy == c[1] ? 2 : 0;
                    for (int64_t ix = c[0]; ix <= c[3]; ix++) {
                        int64_t key = ix + g.dims[0] * (iy + g.dims[1] * (iz - g.z0));
                        if (finer == 1 && mark[key] == 0) {
                            continue;
                        }
                        int32_t t = cnt[key]++;
                        face[t] = f;
                        corner[t] = (uint8_t)((ix == c[0] ? 1 : 0) | by | bz);
                        native[t] = finer == 0;
                    }
                }
            }
        }
    }
    Py_END_ALLOW_THREADS
    result = Py_BuildValue("OOOOO", o_starts, o_face, o_corner, o_native, Py_True);
done:
    Py_XDECREF(o_starts);
    Py_XDECREF(o_face);
    Py_XDECREF(o_corner);
    Py_XDECREF(o_native);
    PyBuffer_Release(&box);
    PyBuffer_Release(&level);
    PyBuffer_Release(&org);
    PyBuffer_Release(&dim);
    PyBuffer_Release(&cntb);
    PyBuffer_Release(&markb);
    return result;
}

/* = level_pairs: the pairs of buckets b0..b1-1 of one level, (hits, undecided) as bytearrays
 * of (n, 2) int64 face ids; candidate pairs are never stored. */
static PyObject *
si_level_pairs(PyObject *self, PyObject *args)
{
    Py_buffer stb, fcb, cob, nab, boxb, grpb, idxb, vtb, axb, orb;
    Py_ssize_t b0, b1, n_starts, n_ent, nf, nv;
    PyObject *result = NULL, *o_hits = NULL, *o_und = NULL;
    int ok = 1, in_range = 1;
    pairs_t hits = {NULL, 0, 0}, und = {NULL, 0, 0};
    float *lb = NULL;
    double *lp = NULL, *lr = NULL;
    int64_t *lf = NULL, *lg = NULL;
    uint8_t *lc = NULL, *lh = NULL;
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*y*y*y*y*y*nn", &stb, &fcb, &cob, &nab, &boxb, &grpb,
                          &idxb, &vtb, &axb, &orb, &b0, &b1)) {
        return NULL;
    }
    if (typed(&stb, "starts", K_INT, 8, 0) < 0 || typed(&fcb, "face", K_INT, 8, 0) < 0 ||
        typed(&cob, "corner", K_MASK, 1, 0) < 0 || typed(&nab, "native", K_MASK, 1, 0) < 0 ||
        typed(&boxb, "box", K_FLOAT, 4, 6) < 0 ||
        (grpb.len != 0 && typed(&grpb, "grp", K_INT, 8, 0) < 0) ||
        typed(&idxb, "idx", K_INT, 8, 3) < 0 || typed(&vtb, "Vt", K_FLOAT, 8, 3) < 0 ||
        typed(&axb, "axis", K_INT, 1, 0) < 0 || typed(&orb, "orient", K_INT, 1, 0) < 0) {
        goto done;
    }
    if (check_len(&stb, 8, 1, &n_starts, "starts") < 0 || check_len(&fcb, 8, 1, &n_ent, "face") < 0 ||
        check_exact(&cob, n_ent, "corner") < 0 || check_exact(&nab, n_ent, "native") < 0 ||
        check_len(&boxb, 4, 6, &nf, "box") < 0 ||
        (grpb.len != 0 && check_exact(&grpb, 8 * nf, "grp") < 0) ||
        check_exact(&idxb, 24 * nf, "idx") < 0 || check_len(&vtb, 8, 3, &nv, "Vt") < 0 ||
        check_exact(&axb, nf, "axis") < 0 || check_exact(&orb, nf, "orient") < 0) {
        goto done;
    }
    if (b0 < 0 || b1 > n_starts - 1 || b0 > b1) {
        PyErr_SetString(PyExc_ValueError, "level_pairs: bucket range out of bounds");
        goto done;
    }
    const int64_t *starts = (const int64_t *)stb.buf, *face = (const int64_t *)fcb.buf,
                  *grp = (const int64_t *)grpb.buf, *idx = (const int64_t *)idxb.buf;
    const uint8_t *corner = (const uint8_t *)cob.buf, *native = (const uint8_t *)nab.buf;
    const float *box = (const float *)boxb.buf;
    const double *Vt = (const double *)vtb.buf;
    const int8_t *axis = (const int8_t *)axb.buf, *orient = (const int8_t *)orb.buf;
    Py_BEGIN_ALLOW_THREADS
    int64_t big = 0;
    for (Py_ssize_t bk = b0; bk < b1; bk++) {
        int64_t s = starts[bk], e = starts[bk + 1];
        if (s < 0 || e < s || e > n_ent) {
            in_range = 0;
            break;
        }
        big = e - s > big ? e - s : big;
    }
    if (in_range) {
        in_range = ids_in_range(face + starts[b0], starts[b1] - starts[b0], nf);
    }
    for (int64_t e = in_range ? starts[b0] : 0; in_range && e < starts[b1]; e++) {
        const int64_t *ix = idx + 3 * face[e]; /* the corners narrow reads from Vt */
        in_range = ix[0] >= 0 && ix[0] < nv && ix[1] >= 0 && ix[1] < nv && ix[2] >= 0 &&
                   ix[2] < nv;
        /* the projection's axis picks coordinates (k + 1) % 3, (k + 2) % 3: 0..2 (3: none
         * decided, read as 0) */
        in_range = in_range && axis[face[e]] >= 0 && axis[face[e]] <= 3;
    }
    if (in_range) {
        lb = (float *)malloc((size_t)(big ? big : 1) * 6 * sizeof(float));
        lf = (int64_t *)malloc((size_t)(big ? big : 1) * sizeof(int64_t));
        lg = (int64_t *)malloc((size_t)(big ? big : 1) * sizeof(int64_t));
        lc = (uint8_t *)malloc((size_t)(big ? big : 1));
        lp = (double *)malloc((size_t)(big ? big : 1) * 9 * sizeof(double));
        lr = (double *)malloc((size_t)(big ? big : 1) * 10 * sizeof(double));
        lh = (uint8_t *)malloc((size_t)(big ? big : 1));
        ok = lb && lf && lg && lc && lp && lr && lh;
    }
    for (Py_ssize_t bk = b0; in_range && ok && bk < b1; bk++) {
        int64_t s = starts[bk], m = starts[bk + 1] - s;
        for (int64_t t = 0; t < m; t++) {
            int64_t f = face[s + t];
            lf[t] = f;
            lg[t] = grpb.len ? grp[f] : f;
            lc[t] = corner[s + t];
            lh[t] = 0; /* corners and plane terms: computed on the entry's first pair */
            memcpy(lb + 6 * t, box + 6 * f, 6 * sizeof(float));
        }
        for (int64_t i = 0; i < m && ok; i++) {
            if (!native[s + i]) {
                break;
            }
            uint8_t ci = lc[i];
            int64_t gi = lg[i];
            const float *bi = lb + 6 * i;
            for (int64_t j = i + 1; j < m; j++) {
                if ((ci | lc[j]) != 7 || gi == lg[j]) {
                    continue;
                }
                const float *bj = lb + 6 * j;
                if (bi[0] > bj[3] || bj[0] > bi[3] || bi[1] > bj[4] || bj[1] > bi[4] ||
                    bi[2] > bj[5] || bj[2] > bi[5]) {
                    continue;
                }
                int64_t fa = lf[i], fb = lf[j];
                if (!lh[i]) {
                    face_terms(Vt, idx + 3 * fa, lp + 9 * i, lr + 10 * i);
                    lh[i] = 1;
                }
                if (!lh[j]) {
                    face_terms(Vt, idx + 3 * fb, lp + 9 * j, lr + 10 * j);
                    lh[j] = 1;
                }
                int r = narrow(idx + 3 * fa, idx + 3 * fb, lp + 9 * i, lr + 10 * i, lp + 9 * j,
                               lr + 10 * j, axis[fa], orient[fa]);
                if (r == 1) {
                    ok = push_pair(&hits, fa, fb);
                }
                else if (r == UND) {
                    ok = push_pair(&und, fa, fb);
                }
                if (!ok) {
                    break;
                }
            }
        }
    }
    Py_END_ALLOW_THREADS
    if (!in_range) {
        out_of_range("level_pairs");
        goto done;
    }
    if (!ok) {
        PyErr_NoMemory();
        goto done;
    }
    o_hits = pairs_bytes(&hits);
    o_und = pairs_bytes(&und);
    if (o_hits && o_und) {
        result = PyTuple_Pack(2, o_hits, o_und);
    }
done:
    Py_XDECREF(o_hits);
    Py_XDECREF(o_und);
    free(hits.data);
    free(und.data);
    free(lb);
    free(lf);
    free(lg);
    free(lc);
    free(lp);
    free(lr);
    free(lh);
    PyBuffer_Release(&stb);
    PyBuffer_Release(&fcb);
    PyBuffer_Release(&cob);
    PyBuffer_Release(&nab);
    PyBuffer_Release(&boxb);
    PyBuffer_Release(&grpb);
    PyBuffer_Release(&idxb);
    PyBuffer_Release(&vtb);
    PyBuffer_Release(&axb);
    PyBuffer_Release(&orb);
    return result;
}

/* bounding_box(points f64 (V,3), used u8 (V or 0: all)) -> (ok, (lo xyz), (hi xyz)) over the
 * used points in one pass. ok = 0 where numpy's reduction must decide: a non-finite
 * coordinate, no used point, or a zero in a corner (whose sign the reduction order picks) */
static PyObject *
bounding_box(PyObject *self, PyObject *args)
{
    Py_buffer pb, ub;
    Py_ssize_t nv, nu;
    PyObject *result = NULL;
    if (!PyArg_ParseTuple(args, "y*y*", &pb, &ub)) {
        return NULL;
    }
    if (typed(&pb, "points", K_FLOAT, 8, 3) < 0 || typed(&ub, "used", K_MASK, 1, 0) < 0 ||
        check_len(&pb, 8, 3, &nv, "points") < 0 || check_len(&ub, 1, 1, &nu, "used") < 0) {
        goto done;
    }
    if (nu != 0 && nu != nv) {
        PyErr_SetString(PyExc_ValueError, "bounding_box: used is not one per point");
        goto done;
    }
    const double *P = (const double *)pb.buf;
    const uint8_t *used = nu ? (const uint8_t *)ub.buf : NULL;
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    int finite = 1;
    int64_t count = 0;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t v = 0; v < nv; v++) {
        if (used && !used[v]) {
            continue;
        }
        count++;
        for (int c = 0; c < 3; c++) {
            double x = P[3 * v + c];
            finite &= isfinite(x) != 0;
            lo[c] = x < lo[c] ? x : lo[c];
            hi[c] = x > hi[c] ? x : hi[c];
        }
    }
    Py_END_ALLOW_THREADS
    int ok = finite && count > 0;
    for (int c = 0; c < 3; c++) {
        ok = ok && lo[c] != 0.0 && hi[c] != 0.0;
    }
    result = Py_BuildValue("O(ddd)(ddd)", ok ? Py_True : Py_False, lo[0], lo[1], lo[2], hi[0],
                           hi[1], hi[2]);
done:
    PyBuffer_Release(&pb);
    PyBuffer_Release(&ub);
    return result;
}


/* ------------------------------------------------------------------------------ bvh_shrink */

/* printability's hierarchy, checked once at a kernel's boundary (bvh_parse) */
typedef struct {
    const double *packed;  /* (N,14): box lo, hi, disk centre, axis, half-thickness, radius */
    const int64_t *starts; /* (levels+1): level k is packed[starts[k]:starts[k+1]] */
    Py_ssize_t levels;
    const int64_t *leaves; /* (leaf rows, 4) face ids */
    const double *cen, *uni, *rad; /* per face: the disk about its centroid */
    Py_ssize_t n_faces;
    int disk_only, disk_levels;
} bvh;

/* Check the hierarchy's buffers (shapes, the binary tree of levels, the leaves' face ids)
 * and fill `t`; 0, or -1 with an exception set. */
static int
bvh_parse(bvh *t, const char *kernel, Py_buffer *pk, Py_buffer *st, Py_buffer *lf,
          Py_buffer *ce, Py_buffer *un, Py_buffer *ra, int disk_only, int disk_levels)
{
    Py_ssize_t n_nodes, n_starts, n_leaf_rows, n_faces, n_unit, n_radius;
    if (typed(pk, "packed", K_FLOAT, 8, 14) < 0 || typed(st, "starts", K_INT, 8, 0) < 0 ||
        typed(lf, "leaf_faces", K_INT, 8, 4) < 0 || typed(ce, "centre", K_FLOAT, 8, 3) < 0 ||
        typed(un, "unit", K_FLOAT, 8, 3) < 0 || typed(ra, "radius", K_FLOAT, 8, 0) < 0 ||
        check_len(pk, 8, 14, &n_nodes, "packed") < 0 ||
        check_len(st, 8, 1, &n_starts, "starts") < 0 ||
        check_len(lf, 8, 4, &n_leaf_rows, "leaf_faces") < 0 ||
        check_len(ce, 8, 3, &n_faces, "centre") < 0 || check_len(un, 8, 3, &n_unit, "unit") < 0 ||
        check_len(ra, 8, 1, &n_radius, "radius") < 0) {
        return -1;
    }
    const int64_t *starts = (const int64_t *)st->buf;
    Py_ssize_t levels = n_starts - 1;
    if (levels < 1 || n_unit != n_faces || n_radius != n_faces) {
        PyErr_Format(PyExc_ValueError, "%s: inconsistent sizes", kernel);
        return -1;
    }
    /* the levels halve from the leaves up, and the leaves are the leaf rows */
    if (starts[0] != 0 || starts[levels] != n_nodes || starts[1] - starts[0] != n_leaf_rows) {
        PyErr_Format(PyExc_ValueError, "%s: starts do not cover packed", kernel);
        return -1;
    }
    for (Py_ssize_t k = 0; k < levels; k++) {
        int64_t count = starts[k + 1] - starts[k];
        if (count < 1 || (k + 1 < levels && starts[k + 2] - starts[k + 1] != (count + 1) / 2) ||
            (k > 0 && count * 2 < starts[k] - starts[k - 1])) {
            PyErr_Format(PyExc_ValueError, "%s: levels are not a binary tree", kernel);
            return -1;
        }
    }
    if (!ids_in_range((const int64_t *)lf->buf, n_leaf_rows * 4, n_faces)) {
        out_of_range("leaf_faces");
        return -1;
    }
    t->packed = (const double *)pk->buf;
    t->starts = starts;
    t->levels = levels;
    t->leaves = (const int64_t *)lf->buf;
    t->cen = (const double *)ce->buf;
    t->uni = (const double *)un->buf;
    t->rad = (const double *)ra->buf;
    t->n_faces = n_faces;
    t->disk_only = disk_only;
    t->disk_levels = disk_levels;
    return 0;
}

/* The squared distance from c to node g of a level `depth` above the leaves can be no less
 * than this: its box (levels from disk_only up), its disk (levels up to disk_levels), the
 * larger of the two. */
static inline double
node_near2(const bvh *t, const double *g, const double *c, Py_ssize_t depth)
{
    double near2 = 0.0;
    if (depth >= t->disk_only) {
        double s = 0.0;
        for (int k = 0; k < 3; k++) {
            double d = fmax(g[k] - c[k], 0.0) + fmax(c[k] - g[3 + k], 0.0);
            s += d * d;
        }
        near2 = s;
    }
    if (depth <= t->disk_levels) {
        double r0 = c[0] - g[6], r1 = c[1] - g[7], r2 = c[2] - g[8];
        double axial = r0 * g[9] + r1 * g[10] + r2 * g[11];
        double side = (r0 * r0 + r1 * r1 + r2 * r2) - axial * axial;
        double gap_a = fmax(fabs(axial) - g[12], 0.0);
        double gap_l = fmax(sqrt(fmax(side, 0.0)) - g[13], 0.0);
        near2 = fmax(near2, gap_a * gap_a + gap_l * gap_l);
    }
    return near2;
}

/* 1 when node g may come within √bound2 of c: node_near2(...) <= bound2, the cheap box test
 * first and the disk only when the box does not already rule the node out */
static inline int
node_within(const bvh *t, const double *g, const double *c, Py_ssize_t depth, double bound2)
{
    if (depth >= t->disk_only) {
        double s = 0.0;
        for (int k = 0; k < 3; k++) {
            double d = fmax(g[k] - c[k], 0.0) + fmax(c[k] - g[3 + k], 0.0);
            s += d * d;
        }
        if (s > bound2) {
            return 0;
        }
    }
    if (depth <= t->disk_levels) {
        double r0 = c[0] - g[6], r1 = c[1] - g[7], r2 = c[2] - g[8];
        double axial = r0 * g[9] + r1 * g[10] + r2 * g[11];
        double gap_a = fmax(fabs(axial) - g[12], 0.0);
        if (gap_a * gap_a > bound2) {
            return 0;
        }
        double side = (r0 * r0 + r1 * r1 + r2 * r2) - axial * axial;
        double gap_l = fmax(sqrt(fmax(side, 0.0)) - g[13], 0.0);
        return gap_a * gap_a + gap_l * gap_l <= bound2;
    }
    return 1;
}

/* 1 when face f, a disk of zero thickness about its centroid, may come within √bound of c */
static inline int
face_near(const bvh *t, int64_t f, const double *c, double bound)
{
    const double *o = t->cen + 3 * f, *u = t->uni + 3 * f;
    double r0 = c[0] - o[0], r1 = c[1] - o[1], r2 = c[2] - o[2];
    double axial = r0 * u[0] + r1 * u[1] + r2 * u[2];
    double lateral = sqrt(fmax((r0 * r0 + r1 * r1 + r2 * r2) - axial * axial, 0.0));
    double beside = fmax(lateral - t->rad[f], 0.0);
    return axial * axial + beside * beside <= bound * (1.0 + 1e-9);
}

/* = printability._closest_on_triangles for one row (the same operations in the same order,
 * so the same rounding): the point of triangle abc closest to p, into x. */
static void
closest_on_triangle(const double *p, const double *a, const double *b, const double *c,
                    double *x)
{
    double ab[3], ac[3], ap[3], bp[3], cp[3];
    for (int k = 0; k < 3; k++) {
        ab[k] = b[k] - a[k];
        ac[k] = c[k] - a[k];
        ap[k] = p[k] - a[k];
        bp[k] = p[k] - b[k];
        cp[k] = p[k] - c[k];
    }
    /* in numpy's einsum order for rows of three: (x0·y0 + x2·y2) + x1·y1 */
#define DOT3(u, v) (((u)[0] * (v)[0] + (u)[2] * (v)[2]) + (u)[1] * (v)[1])
    double d1 = DOT3(ab, ap), d2 = DOT3(ac, ap), d3 = DOT3(ab, bp);
    double d4 = DOT3(ac, bp), d5 = DOT3(ab, cp), d6 = DOT3(ac, cp);
#undef DOT3
    double va = d3 * d6 - d5 * d4, vb = d5 * d2 - d1 * d6, vc = d1 * d4 - d3 * d2;
    double v, w;
    if (d1 <= 0 && d2 <= 0) {
        v = 0.0, w = 0.0;
    }
    else if (d3 >= 0 && d4 <= d3) {
        v = 1.0, w = 0.0;
    }
    else if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        v = d1 / (d1 - d3), w = 0.0;
    }
    else if (d6 >= 0 && d5 <= d6) {
        v = 0.0, w = 1.0;
    }
    else if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        v = 0.0, w = d2 / (d2 - d6);
    }
    else if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {
        double t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        v = 1.0 - t_bc, w = t_bc;
    }
    else {
        double den = va + vb + vc;
        v = vb / den, w = vc / den;
    }
    if (!isfinite(v) || !isfinite(w)) {
        v = 0.0, w = 0.0;
    }
    for (int k = 0; k < 3; k++) {
        x[k] = a[k] + v * ab[k] + w * ac[k];
    }
}

/* The surface point nearest to c among those closer than √limit2, into q with its squared
 * distance in *d2: 1 if there is one, else 0. Depth first, the nearer child first, pruned by
 * the nearest point so far; of equally near points the first in leaf order wins (as the
 * breadth-first numpy search's first minimum). `stack` holds 2·levels + 2 entries. */
static int
bvh_nearest(const bvh *t, const double *corners, const double *c, double limit2, double *q,
            double *d2, int64_t *stack)
{
    double best = limit2; /* a point must be closer than this */
    int64_t best_pos = -1;
    Py_ssize_t top = t->levels - 1;
    Py_ssize_t n_stack = 0;
    int64_t n_top = t->starts[top + 1] - t->starts[top];
    for (int64_t j = n_top - 1; j >= 0; j--) { /* the top level's nodes, the first on top */
        stack[n_stack++] = (j << 8) | top;
    }
    while (n_stack > 0) {
        int64_t entry = stack[--n_stack];
        Py_ssize_t depth = (Py_ssize_t)(entry & 0xff);
        int64_t node = entry >> 8;
        const double *g = t->packed + 14 * (t->starts[depth] + node);
        if (node_near2(t, g, c, depth) > best) {
            continue; /* (re-tested: the bound may have dropped since it was pushed) */
        }
        if (depth > 0) {
            int64_t below = t->starts[depth] - t->starts[depth - 1];
            int64_t kid0 = 2 * node, kid1 = 2 * node + 1;
            if (kid1 >= below) {
                stack[n_stack++] = (kid0 << 8) | (depth - 1);
                continue;
            }
            const double *base = t->packed + 14 * t->starts[depth - 1];
            double n0 = node_near2(t, base + 14 * kid0, c, depth - 1);
            double n1 = node_near2(t, base + 14 * kid1, c, depth - 1);
            /* the nearer child on top; on a tie the first, for the leaf order */
            if (n1 < n0) {
                if (n0 <= best) {
                    stack[n_stack++] = (kid0 << 8) | (depth - 1);
                }
                if (n1 <= best) {
                    stack[n_stack++] = (kid1 << 8) | (depth - 1);
                }
            }
            else {
                if (n1 <= best) {
                    stack[n_stack++] = (kid1 << 8) | (depth - 1);
                }
                if (n0 <= best) {
                    stack[n_stack++] = (kid0 << 8) | (depth - 1);
                }
            }
            continue;
        }
        for (int s = 0; s < 4; s++) {
            int64_t f = t->leaves[4 * node + s];
            if (!face_near(t, f, c, best)) {
                continue;
            }
            double x[3];
            const double *abc = corners + 9 * f;
            closest_on_triangle(c, abc, abc + 3, abc + 6, x);
            double e0 = x[0] - c[0], e1 = x[1] - c[1], e2 = x[2] - c[2];
            double dist = e0 * e0 + e1 * e1 + e2 * e2;
            int64_t pos = 4 * node + s;
            if (dist < limit2 && (dist < best || (dist == best && pos < best_pos))) {
                best = dist;
                best_pos = pos;
                q[0] = x[0], q[1] = x[1], q[2] = x[2];
            }
        }
    }
    *d2 = best;
    return best_pos >= 0;
}

/* ------------------------------------------------------------------------------ bvh_frontier */

/* The (query, face) pairs found so far, written straight into two bytearrays that grow by a
 * quarter at a time (no copy of the answer is ever held beside it); `cap` pairs fit, `n` are
 * written. */
typedef struct {
    PyObject *q, *f;
    Py_ssize_t n, cap;
} pair_list;

/* Room for one more pair: grows both bytearrays, which needs the GIL (the caller holds it);
 * 0 on success, -1 with an exception set. */
static int
pairs_grow(pair_list *p)
{
    /* a quarter more each time: the final shrink keeps a bytearray's allocation when it
     * loses less than half of it, so doubling could leave the answer held twice */
    Py_ssize_t cap = p->cap ? p->cap + p->cap / 4 + 1024 : 1024;
    if (PyByteArray_Resize(p->q, cap * (Py_ssize_t)sizeof(int64_t)) < 0 ||
        PyByteArray_Resize(p->f, cap * (Py_ssize_t)sizeof(int64_t)) < 0) {
        return -1;
    }
    p->cap = cap;
    return 0;
}

/* bvh_frontier(packed f64 (N,14), starts i64 (L+1), leaf_faces i64 (leaves, leaf), centre f64
 * (F,3), unit f64 (F,3), radius f64 (F), C f64 (Q,3), limit2 f64 (Q), tighten, disk_only,
 * disk_levels) -> (query, face) int64 bytes: printability._Hierarchy._frontier for every
 * query, one query at a time (the numpy search is per query too, only vectorised), so the
 * pairs are the same and in the same order: by query, then leaf, then slot. Level k of the
 * hierarchy is packed[starts[k]:starts[k+1]] (k = 0: the leaves, 2^d nodes at depth d; node j
 * of level k+1 has children 2j, 2j+1 of level k); a row is box lo, hi, disk centre, axis,
 * half-thickness, radius. */
static PyObject *
bvh_frontier(PyObject *self, PyObject *args)
{
    Py_buffer pk, st, lf, ce, un, ra, cq, li;
    int tighten, disk_only, disk_levels;
    PyObject *result = NULL;
    Py_ssize_t n_q, n_limit;
    bvh t;
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*y*y*y*iii", &pk, &st, &lf, &ce, &un, &ra, &cq, &li,
                          &tighten, &disk_only, &disk_levels)) {
        return NULL;
    }
    const int leaf = 4;
    if (bvh_parse(&t, "bvh_frontier", &pk, &st, &lf, &ce, &un, &ra, disk_only, disk_levels) < 0 ||
        typed(&cq, "C", K_FLOAT, 8, 3) < 0 || typed(&li, "limit2", K_FLOAT, 8, 0) < 0 ||
        check_len(&cq, 8, 3, &n_q, "C") < 0 || check_len(&li, 8, 1, &n_limit, "limit2") < 0) {
        goto done;
    }
    if (n_limit != n_q) {
        PyErr_SetString(PyExc_ValueError, "bvh_frontier: inconsistent sizes");
        goto done;
    }
    const int64_t *starts = t.starts;
    Py_ssize_t levels = t.levels;
    const double *P = t.packed;
    const double *Cq = (const double *)cq.buf, *lim = (const double *)li.buf;
    const int64_t *leaves = t.leaves;
    int64_t widest = 0;
    for (Py_ssize_t k = 0; k < levels; k++) {
        int64_t count = starts[k + 1] - starts[k];
        widest = count > widest ? count : widest;
    }
    int64_t *front = (int64_t *)malloc((size_t)(2 * widest + 2) * sizeof(int64_t));
    int64_t *next = (int64_t *)malloc((size_t)(2 * widest + 2) * sizeof(int64_t));
    double *near_of = (double *)malloc((size_t)(2 * widest + 2) * sizeof(double));
    pair_list out = {PyByteArray_FromStringAndSize(NULL, 0), PyByteArray_FromStringAndSize(NULL, 0),
                     0, 0};
    int failed = front == NULL || next == NULL || near_of == NULL || out.q == NULL ||
                 out.f == NULL;
    int64_t *out_q = NULL, *out_f = NULL;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t q = 0; q < n_q && !failed; q++) {
        const double *c = Cq + 3 * q;
        double bound = lim[q];
        Py_ssize_t top = levels - 1;
        int64_t n_front = starts[top + 1] - starts[top];
        for (int64_t j = 0; j < n_front; j++) {
            front[j] = j;
        }
        for (Py_ssize_t depth = top; depth >= 0 && n_front > 0; depth--) {
            const double *level = P + 14 * starts[depth];
            int64_t kept = 0;
            double far_min = INFINITY;
            for (int64_t i = 0; i < n_front; i++) {
                const double *g = level + 14 * front[i];
                double near2 = node_near2(&t, g, c, depth);
                if (near2 <= bound) {
                    if (tighten) {
                        double s = 0.0;
                        for (int k = 0; k < 3; k++) {
                            double d = fmax(fabs(c[k] - g[k]), fabs(c[k] - g[3 + k]));
                            s += d * d;
                        }
                        far_min = s < far_min ? s : far_min;
                    }
                    near_of[kept] = near2;
                    front[kept++] = front[i];
                }
            }
            if (tighten && kept > 0) {
                bound = far_min < bound ? far_min : bound;
                int64_t again = 0;
                for (int64_t i = 0; i < kept; i++) {
                    if (near_of[i] <= bound) {
                        front[again++] = front[i];
                    }
                }
                kept = again;
            }
            if (depth > 0) {
                int64_t below = starts[depth] - starts[depth - 1];
                int64_t m = 0;
                for (int64_t i = 0; i < kept; i++) {
                    for (int64_t b = 0; b < 2; b++) {
                        int64_t child = 2 * front[i] + b;
                        if (child < below) {
                            next[m++] = child;
                        }
                    }
                }
                int64_t *swap = front;
                front = next;
                next = swap;
                n_front = m;
            }
            else {
                n_front = kept;
            }
        }
        /* the leaves' faces, each tested as a disk of zero thickness about its centroid */
        for (int64_t i = 0; i < n_front && !failed; i++) {
            for (int s = 0; s < leaf; s++) {
                int64_t f = leaves[leaf * front[i] + s];
                if (face_near(&t, f, c, bound)) {
                    if (out.n == out.cap) {
                        Py_BLOCK_THREADS
                        failed = pairs_grow(&out) < 0;
                        out_q = (int64_t *)PyByteArray_AS_STRING(out.q);
                        out_f = (int64_t *)PyByteArray_AS_STRING(out.f);
                        Py_UNBLOCK_THREADS
                        if (failed) {
                            break;
                        }
                    }
                    out_q[out.n] = (int64_t)q;
                    out_f[out.n] = f;
                    out.n++;
                }
            }
        }
    }
    Py_END_ALLOW_THREADS
    free(front);
    free(next);
    free(near_of);
    /* the bytearrays cut to what was written (a shrink: no copy held beside them) */
    if (!failed && (PyByteArray_Resize(out.q, out.n * (Py_ssize_t)sizeof(int64_t)) < 0 ||
                    PyByteArray_Resize(out.f, out.n * (Py_ssize_t)sizeof(int64_t)) < 0)) {
        failed = 1;
    }
    if (failed) {
        Py_XDECREF(out.q);
        Py_XDECREF(out.f);
        if (!PyErr_Occurred()) {
            PyErr_NoMemory();
        }
        goto done;
    }
    result = Py_BuildValue("NN", out.q, out.f);
done:
    PyBuffer_Release(&pk);
    PyBuffer_Release(&st);
    PyBuffer_Release(&lf);
    PyBuffer_Release(&ce);
    PyBuffer_Release(&un);
    PyBuffer_Release(&ra);
    PyBuffer_Release(&cq);
    PyBuffer_Release(&li);
    return result;
}

/* c = p − r·n, the centre of the ball of radius r tangent at p (as numpy rounds it) */
static inline const double *
p_minus(const double *p, const double *n, double r, double *c)
{
    c[0] = p[0] - r * n[0], c[1] = p[1] - r * n[1], c[2] = p[2] - r * n[2];
    return c;
}

/* The faces that may come within √bound2 of c, in leaf order (as the numpy search gives
 * them), into faces[0..count): the count, or -1 once there are more than `room`. */
static Py_ssize_t
bvh_collect(const bvh *t, const double *c, double bound2, int64_t *faces, Py_ssize_t room,
            int64_t *stack)
{
    Py_ssize_t top = t->levels - 1, n_stack = 0, count = 0;
    int64_t n_top = t->starts[top + 1] - t->starts[top];
    for (int64_t j = n_top - 1; j >= 0; j--) {
        if (node_within(t, t->packed + 14 * (t->starts[top] + j), c, top, bound2)) {
            stack[n_stack++] = (j << 8) | top;
        }
    }
    while (n_stack > 0) {
        int64_t entry = stack[--n_stack];
        Py_ssize_t depth = (Py_ssize_t)(entry & 0xff);
        int64_t node = entry >> 8;
        if (depth > 0) { /* the children that may come near, the first on top */
            const double *base = t->packed + 14 * t->starts[depth - 1];
            int64_t below = t->starts[depth] - t->starts[depth - 1];
            for (int64_t kid = 2 * node + 1; kid >= 2 * node; kid--) {
                if (kid < below && node_within(t, base + 14 * kid, c, depth - 1, bound2)) {
                    stack[n_stack++] = (kid << 8) | (depth - 1);
                }
            }
            continue;
        }
        for (int s = 0; s < 4; s++) {
            int64_t f = t->leaves[4 * node + s];
            if (face_near(t, f, c, bound2)) {
                if (count == room) {
                    return -1;
                }
                faces[count++] = f;
            }
        }
    }
    return count;
}

/* Shrink the ball tangent at p (unit normal n, radius *r) on the collected faces alone until
 * none is inside (= printability._shrink_on_candidates for one sample): balls tangent at one
 * point are nested, so a face outside the ball stays outside every smaller one and is dropped.
 * 1 if the ball shrank (then *r and q are the last ball and its contact point), else 0. */
static int
shrink_on_faces(const double *corners, const double *p, const double *n, double *r, double *q,
                int64_t *faces, Py_ssize_t count, double rel_tol, int rounds)
{
    int touched = 0;
    for (int round = 0; round < rounds && count > 0; round++) {
        double c[3] = {p[0] - *r * n[0], p[1] - *r * n[1], p[2] - *r * n[2]};
        double within = *r * (1.0 - rel_tol), limit2 = within * within;
        double best = INFINITY, x_best[3] = {0.0, 0.0, 0.0};
        Py_ssize_t kept = 0;
        for (Py_ssize_t i = 0; i < count; i++) {
            double x[3];
            const double *abc = corners + 9 * faces[i];
            closest_on_triangle(c, abc, abc + 3, abc + 6, x);
            double e0 = x[0] - c[0], e1 = x[1] - c[1], e2 = x[2] - c[2];
            double dist = e0 * e0 + e1 * e1 + e2 * e2;
            if (dist < limit2) {
                faces[kept++] = faces[i];
                if (dist < best) { /* the first of equally near points */
                    best = dist;
                    x_best[0] = x[0], x_best[1] = x[1], x_best[2] = x[2];
                }
            }
        }
        count = kept;
        if (count == 0) {
            break;
        }
        double w0 = p[0] - x_best[0], w1 = p[1] - x_best[1], w2 = p[2] - x_best[2];
        double fresh =
            (w0 * w0 + w1 * w1 + w2 * w2) / (2.0 * (n[0] * w0 + n[1] * w1 + n[2] * w2));
        if (!(isfinite(fresh) && fresh >= 0 && fresh < *r)) {
            break;
        }
        *r = fresh;
        q[0] = x_best[0], q[1] = x_best[1], q[2] = x_best[2];
        touched = 1;
    }
    return touched;
}

/* bvh_shrink(packed, starts, leaf_faces, centre, unit, radius, corners f64 (F,9), p f64 (S,3),
 * n f64 (S,3), r f64 (S), upper u8 (S), floor f64 (S), done u8 (S), cap, rounds, grow, rel_tol,
 * disk_only, disk_levels, local, crowd, out radius f64 (S), out contact f64 (S,3)):
 * printability._shrink for every sample, one at a time, round for round as there. A ball of
 * radius at most `local` collects the faces it meets and shrinks on them until none is inside
 * (unless more than `crowd` faces: then as a large ball); a large ball shrinks to the ball
 * through the surface point nearest to its centre p − r·n and inside it (closer than
 * r·(1 − rel_tol)), an upper bound from then on, and stops once that is at most the floor.
 * An empty upper bound is the answer; an empty guess grows by `grow` up to `cap`. */
static PyObject *
bvh_shrink(PyObject *self, PyObject *args)
{
    Py_buffer pk, st, lf, ce, un, ra, co, pb, nb, rb, ub, fb, db, ro, cto;
    double cap, grow, rel_tol, local;
    int rounds, disk_only, disk_levels, crowd;
    PyObject *result = NULL;
    bvh t;
    Py_ssize_t n_corner, n_s, n_n, n_r, n_u, n_f, n_d, n_ro, n_co;
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*y*y*y*y*y*y*y*y*diddiidiw*w*", &pk, &st, &lf,
                          &ce, &un, &ra, &co, &pb, &nb, &rb, &ub, &fb, &db, &cap, &rounds, &grow,
                          &rel_tol, &disk_only, &disk_levels, &local, &crowd, &ro, &cto)) {
        return NULL;
    }
    if (bvh_parse(&t, "bvh_shrink", &pk, &st, &lf, &ce, &un, &ra, disk_only, disk_levels) < 0 ||
        typed(&co, "corners", K_FLOAT, 8, 9) < 0 || typed(&pb, "p", K_FLOAT, 8, 3) < 0 ||
        typed(&nb, "n", K_FLOAT, 8, 3) < 0 || typed(&rb, "r", K_FLOAT, 8, 0) < 0 ||
        typed(&ub, "upper", K_MASK, 1, 0) < 0 || typed(&fb, "floor", K_FLOAT, 8, 0) < 0 ||
        typed(&db, "done", K_MASK, 1, 0) < 0 || typed(&ro, "out radius", K_FLOAT, 8, 0) < 0 ||
        typed(&cto, "out contact", K_FLOAT, 8, 3) < 0 ||
        check_len(&co, 8, 9, &n_corner, "corners") < 0 || check_len(&pb, 8, 3, &n_s, "p") < 0 ||
        check_len(&nb, 8, 3, &n_n, "n") < 0 || check_len(&rb, 8, 1, &n_r, "r") < 0 ||
        check_len(&ub, 1, 1, &n_u, "upper") < 0 || check_len(&fb, 8, 1, &n_f, "floor") < 0 ||
        check_len(&db, 1, 1, &n_d, "done") < 0 || check_len(&ro, 8, 1, &n_ro, "out radius") < 0 ||
        check_len(&cto, 8, 3, &n_co, "out contact") < 0) {
        goto done;
    }
    if (n_corner != t.n_faces || n_n != n_s || n_r != n_s || n_u != n_s || n_f != n_s ||
        n_d != n_s || n_ro != n_s || n_co != n_s) {
        PyErr_SetString(PyExc_ValueError, "bvh_shrink: inconsistent sizes");
        goto done;
    }
    if (!(cap >= 0.0) || !(grow > 1.0) || !(rel_tol >= 0.0 && rel_tol < 1.0) || rounds < 0 ||
        isnan(local) || crowd < 0) {
        PyErr_SetString(PyExc_ValueError,
                        "bvh_shrink: cap, grow, rel_tol, rounds, local or crowd out of range");
        goto done;
    }
    Py_buffer *ins[] = {&pk, &st, &lf, &ce, &un, &ra, &co, &pb, &nb, &rb, &ub, &fb, &db};
    const char *in_names[] = {"packed", "starts", "leaf_faces", "centre", "unit",
                              "radius", "corners", "p", "n", "r", "upper", "floor", "done"};
    if (pair_apart(&ro, "out radius", &cto, "out contact", ins, in_names, 13) < 0) {
        goto done;
    }
    int64_t n_top = t.starts[t.levels] - t.starts[t.levels - 1];
    int64_t *stack = (int64_t *)malloc((size_t)(n_top + 2 * t.levels + 2) * sizeof(int64_t));
    int64_t *faces = (int64_t *)malloc((size_t)(crowd + 1) * sizeof(int64_t));
    if (stack == NULL || faces == NULL) {
        free(stack);
        free(faces);
        PyErr_NoMemory();
        goto done;
    }
    double c_buf[3];
    const double *corners = (const double *)co.buf, *P = (const double *)pb.buf;
    const double *N = (const double *)nb.buf, *R = (const double *)rb.buf;
    const double *floor_of = (const double *)fb.buf;
    const uint8_t *up_in = (const uint8_t *)ub.buf, *done_in = (const uint8_t *)db.buf;
    double *r_out = (double *)ro.buf, *contact = (double *)cto.buf;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t s = 0; s < n_s; s++) {
        const double *p = P + 3 * s, *n = N + 3 * s;
        double *q = contact + 3 * s;
        double r = fmin(R[s], cap);
        int upper = up_in[s] != 0 || r >= cap;
        q[0] = q[1] = q[2] = NAN;
        if (done_in[s] || (upper && r <= floor_of[s])) {
            r_out[s] = r;
            continue;
        }
        for (int round = 0; round < rounds; round++) {
            int empty;
            Py_ssize_t count = -1;
            if (r <= local) { /* a small ball: its faces at once, then shrunk on them */
                count = bvh_collect(&t, p_minus(p, n, r, c_buf), r * r, faces, crowd, stack);
            }
            if (count >= 0) {
                if (shrink_on_faces(corners, p, n, &r, q, faces, count, rel_tol, rounds)) {
                    upper = 1;
                    break; /* exact: no face is inside the ball any more */
                }
                empty = 1;
            }
            else { /* a large or crowded ball: one shrink to its nearest point */
                double within = r * (1.0 - rel_tol), x[3], d2;
                empty = !bvh_nearest(&t, corners, p_minus(p, n, r, c_buf), within * within, x,
                                     &d2, stack);
                if (!empty) {
                    double w0 = p[0] - x[0], w1 = p[1] - x[1], w2 = p[2] - x[2];
                    double fresh = (w0 * w0 + w1 * w1 + w2 * w2) /
                                   (2.0 * (n[0] * w0 + n[1] * w1 + n[2] * w2));
                    if (!(isfinite(fresh) && fresh >= 0 && fresh < r)) {
                        break; /* (rounding only: a point inside always shrinks the ball) */
                    }
                    r = fresh, upper = 1;
                    q[0] = x[0], q[1] = x[1], q[2] = x[2];
                    if (r <= floor_of[s]) {
                        break;
                    }
                }
            }
            if (empty) {
                if (upper) {
                    break; /* an empty upper bound: the answer */
                }
                r = fmin(grow * r, cap); /* an empty guess grows */
                upper = r >= cap;
            }
        }
        r_out[s] = r;
    }
    Py_END_ALLOW_THREADS
    free(stack);
    free(faces);
    result = Py_None;
    Py_INCREF(result);
done:
    PyBuffer_Release(&pk);
    PyBuffer_Release(&st);
    PyBuffer_Release(&lf);
    PyBuffer_Release(&ce);
    PyBuffer_Release(&un);
    PyBuffer_Release(&ra);
    PyBuffer_Release(&co);
    PyBuffer_Release(&pb);
    PyBuffer_Release(&nb);
    PyBuffer_Release(&rb);
    PyBuffer_Release(&ub);
    PyBuffer_Release(&fb);
    PyBuffer_Release(&db);
    PyBuffer_Release(&ro);
    PyBuffer_Release(&cto);
    return result;
}

/* ------------------------------------------------------------------------------ bvh_disks */

/* numpy's pairwise sum of n doubles `stride` apart (its rounding: 8 running sums in blocks
 * of at most 128, halves above) */
static double
pairwise_sum(const double *x, int64_t n, Py_ssize_t stride)
{
    if (n < 8) {
        double res = -0.0;
        for (int64_t i = 0; i < n; i++) {
            res += x[i * stride];
        }
        return res;
    }
    if (n <= 128) {
        double r[8];
        int64_t i;
        for (int j = 0; j < 8; j++) {
            r[j] = x[j * stride];
        }
        for (i = 8; i < n - (n % 8); i += 8) {
            for (int j = 0; j < 8; j++) {
                r[j] += x[(i + j) * stride];
            }
        }
        double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for (; i < n; i++) {
            res += x[i * stride];
        }
        return res;
    }
    int64_t half = n / 2;
    half -= half % 8;
    return pairwise_sum(x, half, stride) + pairwise_sum(x + half * stride, n - half, stride);
}

/* = np.add.reduceat over rows lo .. hi − 1 of a column of an (F,3) array: the first row plus
 * the pairwise sum of the rest */
static inline double
segment_sum(const double *column, int64_t lo, int64_t hi)
{
    return column[3 * lo] + pairwise_sum(column + 3 * (lo + 1), hi - lo - 1, 3);
}

/* bvh_disks(corners f64 (F,9), corner_sum f64 (F,3), area_normal f64 (F,3), begin i64 (count),
 * out frame f64
 * (count,6), out size f64 (count,2)) = printability._Hierarchy._disks for one level (corner_sum:
 * each face's three corners summed, (a + b) + c): node j
 * holds the faces begin[j] .. begin[j+1] − 1 (the last up to F), in space order. Its bounding
 * disk: centre o (the mean corner), unit axis u (the summed area normals; +z where they cancel),
 * half-thickness τ along u and radius ρ across it over the node's corners, both widened by
 * 1e-12 for rounding. Every sum and product in numpy's order, so the same bits. */
static PyObject *
bvh_disks(PyObject *self, PyObject *args)
{
    Py_buffer cb, sb, nb, bb, fo, so;
    Py_ssize_t n_faces, n_sums, n_normals, n_nodes, n_frame, n_size;
    PyObject *result = NULL;
    if (!PyArg_ParseTuple(args, "y*y*y*y*w*w*", &cb, &sb, &nb, &bb, &fo, &so)) {
        return NULL;
    }
    if (typed(&cb, "corners", K_FLOAT, 8, 9) < 0 || typed(&sb, "corner_sum", K_FLOAT, 8, 3) < 0 ||
        typed(&nb, "area_normal", K_FLOAT, 8, 3) < 0 ||
        typed(&bb, "begin", K_INT, 8, 0) < 0 || typed(&fo, "out frame", K_FLOAT, 8, 6) < 0 ||
        typed(&so, "out size", K_FLOAT, 8, 2) < 0 ||
        check_len(&cb, 8, 9, &n_faces, "corners") < 0 ||
        check_len(&sb, 8, 3, &n_sums, "corner_sum") < 0 ||
        check_len(&nb, 8, 3, &n_normals, "area_normal") < 0 ||
        check_len(&bb, 8, 1, &n_nodes, "begin") < 0 ||
        check_len(&fo, 8, 6, &n_frame, "out frame") < 0 ||
        check_len(&so, 8, 2, &n_size, "out size") < 0) {
        goto done;
    }
    if (n_sums != n_faces || n_normals != n_faces || n_frame != n_nodes || n_size != n_nodes) {
        PyErr_SetString(PyExc_ValueError, "bvh_disks: inconsistent sizes");
        goto done;
    }
    const int64_t *begin = (const int64_t *)bb.buf;
    for (Py_ssize_t j = 0; j < n_nodes; j++) { /* every node non-empty, in order */
        int64_t end = j + 1 < n_nodes ? begin[j + 1] : (int64_t)n_faces;
        if ((j == 0 && begin[0] != 0) || begin[j] >= end) {
            PyErr_SetString(PyExc_ValueError, "bvh_disks: begin must rise from 0 below F");
            goto done;
        }
    }
    Py_buffer *ins[] = {&cb, &sb, &nb, &bb};
    const char *in_names[] = {"corners", "corner_sum", "area_normal", "begin"};
    if (pair_apart(&fo, "out frame", &so, "out size", ins, in_names, 4) < 0) {
        goto done;
    }
    const double *K = (const double *)cb.buf, *A = (const double *)nb.buf;
    const double *S = (const double *)sb.buf;
    double *frame = (double *)fo.buf, *size = (double *)so.buf;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t j = 0; j < n_nodes; j++) {
        int64_t lo = begin[j], hi = j + 1 < n_nodes ? begin[j + 1] : (int64_t)n_faces;
        double o[3], u[3], sum[3];
        for (int k = 0; k < 3; k++) {
            o[k] = segment_sum(S + k, lo, hi) / (3.0 * (double)(hi - lo));
            sum[k] = segment_sum(A + k, lo, hi);
        }
        double length = sqrt((sum[0] * sum[0] + sum[1] * sum[1]) + sum[2] * sum[2]);
        for (int k = 0; k < 3; k++) {
            u[k] = length > 0 ? sum[k] / fmax(length, 1e-300) : (k == 2 ? 1.0 : 0.0);
        }
        double tau = 0.0, rho2 = 0.0;
        for (int64_t f = lo; f < hi; f++) {
            for (int corner = 0; corner < 3; corner++) {
                const double *x = K + 9 * f + 3 * corner;
                double r0 = x[0] - o[0], r1 = x[1] - o[1], r2 = x[2] - o[2];
                double axial = (r0 * u[0] + r2 * u[2]) + r1 * u[1]; /* einsum's order */
                double lateral2 = fmax(((r0 * r0 + r1 * r1) + r2 * r2) - axial * axial, 0.0);
                tau = fmax(tau, fabs(axial));
                rho2 = fmax(rho2, lateral2);
            }
        }
        for (int k = 0; k < 3; k++) {
            frame[6 * j + k] = o[k];
            frame[6 * j + 3 + k] = u[k];
        }
        size[2 * j] = tau * (1.0 + 1e-12);
        size[2 * j + 1] = sqrt(rho2) * (1.0 + 1e-12);
    }
    Py_END_ALLOW_THREADS
    result = Py_None;
    Py_INCREF(result);
done:
    PyBuffer_Release(&cb);
    PyBuffer_Release(&sb);
    PyBuffer_Release(&nb);
    PyBuffer_Release(&bb);
    PyBuffer_Release(&fo);
    PyBuffer_Release(&so);
    return result;
}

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
    "C kernels of meshcheck.core.kernels (see _ckernels.c).", -1, methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC
PyInit__ckernels(void)
{
    PyObject *m = PyModule_Create(&module);
    if (m == NULL) {
        return NULL;
    }
    /* the filters' constants, for self_intersections to check against predicates.py */
    PyObject *c = Py_BuildValue("dddddd", O3_ERR, O2_ERR, O3_LO, O3_HI, O2_LO, O2_HI);
    if (c == NULL || PyModule_AddObject(m, "SI_CONSTANTS", c) < 0) {
        Py_XDECREF(c);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
