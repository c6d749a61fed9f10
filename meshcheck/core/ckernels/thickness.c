/* Print readiness's hierarchy over the faces: bvh_frontier, bvh_shrink, bvh_disks
 * (meshcheck/core/printability.py is their numpy reference). */

#include "kernels.h"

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

/* The point x of face f (its corners in `corners`) closest to c, and its squared distance */
static inline double
face_distance2(const double *corners, int64_t f, const double *c, double *x)
{
    const double *abc = corners + 9 * f;
    closest_on_triangle(c, abc, abc + 3, abc + 6, x);
    double e0 = x[0] - c[0], e1 = x[1] - c[1], e2 = x[2] - c[2];
    return e0 * e0 + e1 * e1 + e2 * e2;
}

/* The radius of the ball tangent at p (outward unit normal n) whose sphere passes through x,
 * |p − x|² / (2 n·(p − x)) (as printability._shrink computes it), if it is smaller than r:
 * 1 and *out, else 0 (a point inside the ball always gives one; rounding may not) */
static inline int
ball_through(const double *p, const double *n, const double *x, double r, double *out)
{
    double w0 = p[0] - x[0], w1 = p[1] - x[1], w2 = p[2] - x[2];
    double fresh = (w0 * w0 + w1 * w1 + w2 * w2) / (2.0 * (n[0] * w0 + n[1] * w1 + n[2] * w2));
    if (!(isfinite(fresh) && fresh >= 0 && fresh < r)) {
        return 0;
    }
    *out = fresh;
    return 1;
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
            double dist = face_distance2(corners, f, c, x);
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
PyObject *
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
            double dist = face_distance2(corners, faces[i], c, x);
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
        if (!ball_through(p, n, x_best, *r, r)) {
            break;
        }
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
PyObject *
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
                double within = r * (1.0 - rel_tol), x[3] = {0.0, 0.0, 0.0}, d2;
                empty = !bvh_nearest(&t, corners, p_minus(p, n, r, c_buf), within * within, x,
                                     &d2, stack);
                if (!empty) {
                    if (!ball_through(p, n, x, r, &r)) {
                        break; /* (rounding only: a point inside always shrinks the ball) */
                    }
                    upper = 1;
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
PyObject *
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
