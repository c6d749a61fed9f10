/* Weld, topology and geometry kernels: group_rows, edge_table, components, face_measures,
 * faces_by_first_vertex, corner_fans, bounding_box. */

#include "kernels.h"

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

PyObject *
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
PyObject *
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
PyObject *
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
PyObject *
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
PyObject *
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
PyObject *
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

/* bounding_box(points f64 (V,3), used u8 (V or 0: all)) -> (ok, (lo xyz), (hi xyz)) over the
 * used points in one pass. ok = 0 where numpy's reduction must decide: a non-finite
 * coordinate, no used point, or a zero in a corner (whose sign the reduction order picks) */
PyObject *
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
