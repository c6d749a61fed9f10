/* The self-intersection test's compiled passes (si_*). */

#include "kernels.h"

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
PyObject *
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
PyObject *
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
PyObject *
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
PyObject *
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
PyObject *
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
PyObject *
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
PyObject *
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
PyObject *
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

int
crossings_add_constants(PyObject *m)
{
    /* the filters' constants, for self_intersections to check against predicates.py */
    PyObject *c = Py_BuildValue("dddddd", O3_ERR, O2_ERR, O3_LO, O3_HI, O2_LO, O2_HI);
    if (c == NULL || PyModule_AddObject(m, "SI_CONSTANTS", c) < 0) {
        Py_XDECREF(c);
        return -1;
    }
    return 0;
}
