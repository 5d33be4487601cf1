/* Compiled stages 1-2 of the collision prefilter, the distance-field clearance bound, and the
 * field's construction (one polygon's signed distance over a window of grid nodes).
 *
 * The same arithmetic as the numpy reference in world.py (`CollisionWorld._prefilter`,
 * `clearance_lower_bound`) and distance_field.py (`nearest_node_xy`, `polygon_signed_distance`,
 * `_segment_distance_sq`), operation for operation and in
 * the same order, so the verdicts and bounds are bit for bit the reference's: the tests check it.
 * The caller passes the cosines and sines of the yaws (numpy's), so no libm trigonometry enters;
 * the build turns floating-point contraction off (no fused multiply-add where numpy rounds twice).
 *
 * Plain C on the CPython API and the buffer protocol: no numpy headers at build time. Every array
 * comes in as a C-contiguous buffer of the stated format; outputs are preallocated by the caller.
 * One `Kernel` per collision world holds the field's grid (a read-only buffer, kept for its life)
 * and the footprint's constants.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* Bump when the calling convention changes: world.py refuses a stale build. */
#define KERNEL_VERSION 2

/* Verdicts, as in world.py. OPEN marks a pose still in play between stages; it ends UNDECIDED. */
enum { FREE = 0, OUTSIDE = 1, HIT = 2, UNDECIDED = 3, SKIPPED = 4 };
#define OPEN UNDECIDED

typedef struct {
    PyObject_HEAD
    Py_buffer grid; /* float64 [ny, nx]; grid.obj is NULL until set */
    const double *values;
    Py_ssize_t nx, ny;
    double origin_x, origin_y, resolution, inv_resolution;
    double x_min, x_max, y_min, y_max;
    double length, width, centre_offset;
    double bounding_radius, circle_radius, tol;
    Py_ssize_t num_circles, num_corners, num_edge_points;
    double *circle_offsets; /* [num_circles] along the heading from the rear axle */
    double *corners;        /* [num_corners, 2] in the rear-axle frame */
    double *edge_points;    /* [num_edge_points, 2] in the rear-axle frame */
} Kernel;

/* ------------------------------------------------------------------------- buffers */

/* A C-contiguous buffer of `items` elements of one format ('d', 'b', '?' or 8-byte integers
 * 'q'/'l'); `items` < 0: any count. Raises ValueError naming `name` on a mismatch. */
static int get_buffer(PyObject *obj, Py_buffer *view, char kind, Py_ssize_t items, int writable,
                      const char *name) {
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, view, flags) < 0) {
        view->obj = NULL;
        PyErr_Format(PyExc_ValueError, "%s: expected a C-contiguous%s buffer", name,
                     writable ? " writable" : "");
        return -1;
    }
    const char *f = view->format ? view->format : "B";
    if (f[0] == '<' || f[0] == '=' || f[0] == '@') f++;
    int ok;
    switch (kind) {
        case 'd': ok = f[0] == 'd' && f[1] == 0 && view->itemsize == 8; break;
        case 'b': ok = f[0] == 'b' && f[1] == 0 && view->itemsize == 1; break;
        case '?': ok = f[0] == '?' && f[1] == 0 && view->itemsize == 1; break;
        case 'q': ok = (f[0] == 'q' || f[0] == 'l') && f[1] == 0 && view->itemsize == 8; break;
        default: ok = 0;
    }
    Py_ssize_t n = view->itemsize ? view->len / view->itemsize : 0;
    if (!ok || (items >= 0 && n != items)) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd items of format '%c', got %zd of '%s'",
                     name, items, kind, n, view->format ? view->format : "B");
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

/* Poses: a C-contiguous float64 [N, 3] buffer. */
static int get_poses(PyObject *obj, Py_buffer *view) {
    if (get_buffer(obj, view, 'd', -1, 0, "poses") < 0) return -1;
    if (view->ndim != 2 || view->shape == NULL || view->shape[1] != 3) {
        PyBuffer_Release(view);
        PyErr_SetString(PyExc_ValueError, "poses: expected a float64 array of shape [N, 3]");
        return -1;
    }
    return 0;
}

/* A copy of a float64 buffer of exactly `items` values, PyMem-allocated (NULL + error on fail). */
static double *copy_doubles(PyObject *obj, Py_ssize_t items, const char *name) {
    Py_buffer view;
    if (get_buffer(obj, &view, 'd', items, 0, name) < 0) return NULL;
    double *out = PyMem_Malloc(sizeof(double) * (items > 0 ? items : 1));
    if (out == NULL) {
        PyBuffer_Release(&view);
        PyErr_NoMemory();
        return NULL;
    }
    if (items > 0) memcpy(out, view.buf, sizeof(double) * items);
    PyBuffer_Release(&view);
    return out;
}

/* ------------------------------------------------------------------------- the field */

/* f at the nearest (clamped) grid node and the distance to it: `DistanceField.nearest_node_xy`,
 * step for step (grid units, rint, clip, the squared offsets summed, sqrt, times the spacing). */
static inline void nearest(const Kernel *k, double x, double y, double *value, double *gap) {
    double u = (x - k->origin_x) * k->inv_resolution;
    double v = (y - k->origin_y) * k->inv_resolution;
    double iu = rint(u), iv = rint(v);
    const double u_max = (double)(k->nx - 1), v_max = (double)(k->ny - 1);
    /* np.clip(a, 0, hi) = minimum(maximum(a, 0), hi); the inputs here are never NaN. */
    if (iu < 0.0) iu = 0.0;
    if (iu > u_max) iu = u_max;
    if (iv < 0.0) iv = 0.0;
    if (iv > v_max) iv = v_max;
    u -= iu;
    v -= iv;
    u *= u;
    v *= v;
    u += v;
    *gap = sqrt(u) * k->resolution;
    *value = k->values[(Py_ssize_t)(iv * (double)k->nx + iu)];
}

/* ------------------------------------------------------------------------- the prefilter */

typedef struct {
    Py_ssize_t per_motion; /* poses per motion; 0: the poses are not motions */
    int prefix;            /* cut only the poses after a motion's first known hit */
    Py_ssize_t *cut;       /* [motions]: see world.py `_prefilter` */
    int8_t *verdict;
} Skip;

/* A pose found outside or hitting: what its motion's later (or all) open poses must know. */
static inline void record_hit(Skip *s, Py_ssize_t i) {
    if (s->per_motion == 0) return;
    Py_ssize_t m = i / s->per_motion;
    if (s->prefix) {
        if (i < s->cut[m]) s->cut[m] = i;
    } else {
        s->cut[m] = -1;
    }
}

/* The open poses of a stage (idx [n], in order) that stay in play, compacted in place; the others
 * become SKIPPED: world.py's `survivors`, run after every hit of the stage is recorded. */
static Py_ssize_t survivors(Skip *s, Py_ssize_t *idx, Py_ssize_t n) {
    Py_ssize_t out = 0;
    for (Py_ssize_t j = 0; j < n; j++) {
        Py_ssize_t i = idx[j];
        if (s->verdict[i] != OPEN) continue;
        int alive = 1;
        if (s->per_motion) {
            Py_ssize_t c = s->cut[i / s->per_motion];
            alive = s->prefix ? i < c : c >= 0;
        }
        if (alive)
            idx[out++] = i;
        else
            s->verdict[i] = SKIPPED;
    }
    return out;
}

/* Stage 2.3 for one set of outline points: an open pose with a point certainly inside an
 * obstacle is a hit. */
static void outline_stage(const Kernel *k, Skip *s, const double *poses, const double *cs,
                          const double *sn, const Py_ssize_t *idx, Py_ssize_t n,
                          const double *points, Py_ssize_t num_points) {
    const double neg_tol = -k->tol;
    for (Py_ssize_t j = 0; j < n; j++) {
        Py_ssize_t i = idx[j];
        double x = poses[3 * i], y = poses[3 * i + 1], c = cs[i], sv = sn[i];
        for (Py_ssize_t p = 0; p < num_points; p++) {
            double lx = points[2 * p], ly = points[2 * p + 1], value, gap;
            /* x + c * lx - s * ly and y + s * lx + c * ly, left to right as numpy evaluates */
            double px = x + c * lx;
            px = px - sv * ly;
            double py = y + sv * lx;
            py = py + c * ly;
            nearest(k, px, py, &value, &gap);
            if (value + gap < neg_tol) {
                s->verdict[i] = HIT;
                record_hit(s, i);
                break;
            }
        }
    }
}

static const char prefilter_doc[] =
    "prefilter(poses, cos, sin, poses_per_motion, prefix, verdict, blocked, first, undecided)\n"
    "    -> (free, outside, hit, undecided, skipped)\n\n"
    "Stages 1-2 of CollisionWorld._prefilter for poses [N, 3] (float64) with their yaws' cos and\n"
    "sin [N]: writes the verdicts (int8 [N]). poses_per_motion K > 0: the poses are N / K motions\n"
    "of K consecutive poses (the motion skipping, `prefix` as in _prefilter); 0: none.\n"
    "Optional outputs (None to skip): blocked (bool [N], verdict outside or hit), first (int64\n"
    "[N / K], each motion's first outside or hit pose, K for none), undecided (int64 [N], the\n"
    "undecided poses' indices in order; the count is returned). Returns the count per verdict.";

static PyObject *Kernel_prefilter(Kernel *k, PyObject *args) {
    PyObject *poses_o, *cos_o, *sin_o, *verdict_o, *blocked_o, *first_o, *undecided_o;
    Py_ssize_t per_motion;
    int prefix;
    if (!PyArg_ParseTuple(args, "OOOnpOOOO:prefilter", &poses_o, &cos_o, &sin_o, &per_motion,
                          &prefix, &verdict_o, &blocked_o, &first_o, &undecided_o))
        return NULL;
    if (k->values == NULL) {
        PyErr_SetString(PyExc_RuntimeError, "Kernel is not initialised");
        return NULL;
    }
    /* obj == NULL: not acquired; PyBuffer_Release is a no-op on those */
    Py_buffer pv = {0}, cv = {0}, sv = {0}, vv = {0}, bv = {0}, fv = {0}, uv = {0};
    int have_b = blocked_o != Py_None, have_f = first_o != Py_None, have_u = undecided_o != Py_None;
    PyObject *result = NULL;
    Py_ssize_t *idx = NULL, *cut = NULL;
    if (get_poses(poses_o, &pv) < 0) return NULL;
    Py_ssize_t n = pv.shape[0];
    if (per_motion < 0 || (per_motion > 0 && n % per_motion != 0)) {
        PyErr_Format(PyExc_ValueError, "poses_per_motion must be >= 0 and divide %zd, got %zd", n,
                     per_motion);
        goto done;
    }
    if (have_f && per_motion == 0) {
        PyErr_SetString(PyExc_ValueError, "first needs poses_per_motion > 0");
        goto done;
    }
    Py_ssize_t motions = per_motion ? n / per_motion : 0;
    if (get_buffer(cos_o, &cv, 'd', n, 0, "cos") < 0 || get_buffer(sin_o, &sv, 'd', n, 0, "sin") < 0 ||
        get_buffer(verdict_o, &vv, 'b', n, 1, "verdict") < 0 ||
        (have_b && get_buffer(blocked_o, &bv, '?', n, 1, "blocked") < 0) ||
        (have_f && get_buffer(first_o, &fv, 'q', motions, 1, "first") < 0) ||
        (have_u && get_buffer(undecided_o, &uv, 'q', n, 1, "undecided") < 0))
        goto done;
    idx = PyMem_Malloc(sizeof(Py_ssize_t) * (n > 0 ? n : 1));
    cut = PyMem_Malloc(sizeof(Py_ssize_t) * (motions > 0 ? motions : 1));
    if (idx == NULL || cut == NULL) {
        PyErr_NoMemory();
        goto done;
    }

    const double *poses = pv.buf, *cs = cv.buf, *sn = sv.buf;
    int8_t *verdict = vv.buf;
    Skip s = {per_motion, prefix, cut, verdict};
    for (Py_ssize_t m = 0; m < motions; m++) cut[m] = n;

    /* 1) bounds, from the footprint's axis-aligned box (exact for the convex footprint) */
    Py_ssize_t open = 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        double c = cs[i], sv_ = sn[i];
        double ac = fabs(c), as = fabs(sv_);
        double half_x = 0.5 * (k->length * ac + k->width * as);
        double half_y = 0.5 * (k->length * as + k->width * ac);
        double mid_x = poses[3 * i] + k->centre_offset * c;
        double mid_y = poses[3 * i + 1] + k->centre_offset * sv_;
        int inside = (mid_x - half_x >= k->x_min) & (mid_x + half_x <= k->x_max) &
                     (mid_y - half_y >= k->y_min) & (mid_y + half_y <= k->y_max);
        if (inside) {
            verdict[i] = OPEN;
        } else {
            verdict[i] = OUTSIDE;
            record_hit(&s, i);
        }
        idx[open++] = i;
    }
    open = survivors(&s, idx, open);

    /* 2.1) one circle about the footprint centre holding the whole footprint */
    const double free_one = k->bounding_radius + k->tol, neg_tol = -k->tol;
    for (Py_ssize_t j = 0; j < open; j++) {
        Py_ssize_t i = idx[j];
        double value, gap;
        nearest(k, poses[3 * i] + k->centre_offset * cs[i],
                poses[3 * i + 1] + k->centre_offset * sn[i], &value, &gap);
        if (value - gap > free_one) {
            verdict[i] = FREE;
        } else if (value + gap < neg_tol) {
            verdict[i] = HIT;
            record_hit(&s, i);
        }
    }
    open = survivors(&s, idx, open);

    /* 2.2) k circles along the axis: all certainly clear, or a centre certainly inside */
    const double free_k = k->circle_radius + k->tol;
    for (Py_ssize_t j = 0; j < open; j++) {
        Py_ssize_t i = idx[j];
        double x = poses[3 * i], y = poses[3 * i + 1], c = cs[i], sv_ = sn[i];
        int all_free = 1, any_hit = 0;
        for (Py_ssize_t q = 0; q < k->num_circles; q++) {
            double value, gap, off = k->circle_offsets[q];
            nearest(k, x + c * off, y + sv_ * off, &value, &gap);
            if (value + gap < neg_tol) {
                any_hit = 1; /* then not every circle is clear either */
                break;
            }
            if (!(value - gap > free_k)) all_free = 0;
        }
        if (any_hit) {
            verdict[i] = HIT;
            record_hit(&s, i);
        } else if (all_free) {
            verdict[i] = FREE;
        }
    }
    open = survivors(&s, idx, open);

    /* 2.3) a corner, then a point along an edge, certainly inside an obstacle */
    if (open) {
        outline_stage(k, &s, poses, cs, sn, idx, open, k->corners, k->num_corners);
        open = survivors(&s, idx, open);
    }
    if (open) {
        outline_stage(k, &s, poses, cs, sn, idx, open, k->edge_points, k->num_edge_points);
        open = survivors(&s, idx, open);
    }
    /* what is still open is UNDECIDED (OPEN == UNDECIDED) */

    Py_ssize_t counts[5] = {0, 0, 0, 0, 0};
    int8_t *blocked = have_b ? bv.buf : NULL;
    int64_t *first = have_f ? fv.buf : NULL;
    int64_t *undecided = have_u ? uv.buf : NULL;
    for (Py_ssize_t m = 0; m < motions && first; m++) first[m] = per_motion;
    for (Py_ssize_t i = 0; i < n; i++) {
        int8_t v = verdict[i];
        counts[v]++;
        int b = v == OUTSIDE || v == HIT;
        if (blocked) blocked[i] = (int8_t)b;
        if (first && b) {
            Py_ssize_t m = i / per_motion, local = i - m * per_motion;
            if (local < first[m]) first[m] = local;
        }
        if (undecided && v == UNDECIDED) undecided[counts[UNDECIDED] - 1] = i;
    }
    result = Py_BuildValue("(nnnnn)", counts[FREE], counts[OUTSIDE], counts[HIT],
                           counts[UNDECIDED], counts[SKIPPED]);

done:
    PyMem_Free(idx);
    PyMem_Free(cut);
    PyBuffer_Release(&uv);
    PyBuffer_Release(&fv);
    PyBuffer_Release(&bv);
    PyBuffer_Release(&vv);
    PyBuffer_Release(&sv);
    PyBuffer_Release(&cv);
    PyBuffer_Release(&pv);
    return result;
}

/* ------------------------------------------------------------------------- clearance bound */

static const char clearance_doc[] =
    "clearance_lower_bound(poses, cos, sin, slack, out)\n\n"
    "CollisionWorld.clearance_lower_bound for poses [N, 3] (float64) with their yaws' cos and\n"
    "sin [N] into out (float64 [N]): the better of the k circles' and the one circle's field\n"
    "bound, less slack, at least 0; 0 for a pose with a non-finite coordinate.";

static PyObject *Kernel_clearance(Kernel *k, PyObject *args) {
    PyObject *poses_o, *cos_o, *sin_o, *out_o;
    double slack;
    if (!PyArg_ParseTuple(args, "OOOdO:clearance_lower_bound", &poses_o, &cos_o, &sin_o, &slack,
                          &out_o))
        return NULL;
    if (k->values == NULL) {
        PyErr_SetString(PyExc_RuntimeError, "Kernel is not initialised");
        return NULL;
    }
    Py_buffer pv = {0}, cv = {0}, sv = {0}, ov = {0};
    if (get_poses(poses_o, &pv) < 0) return NULL;
    Py_ssize_t n = pv.shape[0];
    if (get_buffer(cos_o, &cv, 'd', n, 0, "cos") < 0 || get_buffer(sin_o, &sv, 'd', n, 0, "sin") < 0 ||
        get_buffer(out_o, &ov, 'd', n, 1, "out") < 0) {
        PyBuffer_Release(&ov);
        PyBuffer_Release(&sv);
        PyBuffer_Release(&cv);
        PyBuffer_Release(&pv);
        return NULL;
    }
    const double *poses = pv.buf, *cs = cv.buf, *sn = sv.buf;
    double *out = ov.buf;
    for (Py_ssize_t i = 0; i < n; i++) {
        double x = poses[3 * i], y = poses[3 * i + 1], yaw = poses[3 * i + 2];
        if (!(isfinite(x) && isfinite(y) && isfinite(yaw))) {
            out[i] = 0.0; /* the reference zeroes such a pose (a NaN would index the grid) */
            continue;
        }
        double c = cs[i], sv_ = sn[i], value, gap;
        /* every footprint point lies in one of the k circles: min over them of f(g) - |c - g| */
        double lower = INFINITY;
        for (Py_ssize_t q = 0; q < k->num_circles; q++) {
            double off = k->circle_offsets[q];
            nearest(k, x + c * off, y + sv_ * off, &value, &gap);
            double b = value - gap;
            if (b < lower) lower = b;
        }
        double bound = lower - k->circle_radius;
        /* the one circle about the footprint centre holding the whole footprint */
        nearest(k, x + k->centre_offset * c, y + k->centre_offset * sv_, &value, &gap);
        double one = value - gap - k->bounding_radius;
        if (one > bound) bound = one;
        bound = bound - slack;
        out[i] = bound > 0.0 ? bound : 0.0;
    }
    PyBuffer_Release(&ov);
    PyBuffer_Release(&sv);
    PyBuffer_Release(&cv);
    PyBuffer_Release(&pv);
    Py_RETURN_NONE;
}

/* ------------------------------------------------------------------------- the type */

static void Kernel_dealloc(Kernel *k) {
    if (k->grid.obj != NULL) PyBuffer_Release(&k->grid);
    PyMem_Free(k->circle_offsets);
    PyMem_Free(k->corners);
    PyMem_Free(k->edge_points);
    Py_TYPE(k)->tp_free((PyObject *)k);
}

static const char kernel_doc[] =
    "Kernel(grid, origin_x_m, origin_y_m, resolution_m, bounds, length_m, width_m,\n"
    "       centre_offset_m, bounding_radius_m, circle_radius_m, circle_offsets_m, corners,\n"
    "       edge_points, tol_m)\n\n"
    "The compiled prefilter and clearance bound of one collision world. grid: the distance\n"
    "field's float64 [ny, nx] (held, read-only); bounds: (x_min, x_max, y_min, y_max);\n"
    "circle_offsets_m float64 [k]; corners and edge_points float64 [P, 2] in the rear-axle frame.";

static int Kernel_init(Kernel *k, PyObject *args, PyObject *kwargs) {
    static char *names[] = {"grid", "origin_x_m", "origin_y_m", "resolution_m", "bounds",
                            "length_m", "width_m", "centre_offset_m", "bounding_radius_m",
                            "circle_radius_m", "circle_offsets_m", "corners", "edge_points",
                            "tol_m", NULL};
    PyObject *grid_o, *offsets_o, *corners_o, *edges_o;
    double x_min, x_max, y_min, y_max;
    if (k->grid.obj != NULL) {
        PyErr_SetString(PyExc_RuntimeError, "Kernel is already initialised");
        return -1;
    }
    if (!PyArg_ParseTupleAndKeywords(
            args, kwargs, "Oddd(dddd)dddddOOOd:Kernel", names, &grid_o, &k->origin_x,
            &k->origin_y, &k->resolution, &x_min, &x_max, &y_min, &y_max, &k->length, &k->width,
            &k->centre_offset, &k->bounding_radius, &k->circle_radius, &offsets_o, &corners_o,
            &edges_o, &k->tol))
        return -1;
    if (!(k->resolution > 0.0) || !isfinite(k->resolution)) {
        PyErr_SetString(PyExc_ValueError, "resolution_m must be a finite number > 0");
        return -1;
    }
    k->x_min = x_min;
    k->x_max = x_max;
    k->y_min = y_min;
    k->y_max = y_max;
    k->inv_resolution = 1.0 / k->resolution;
    Py_buffer g;
    if (get_buffer(grid_o, &g, 'd', -1, 0, "grid") < 0) return -1;
    if (g.ndim != 2 || g.shape == NULL || g.shape[0] < 1 || g.shape[1] < 1) {
        PyBuffer_Release(&g);
        PyErr_SetString(PyExc_ValueError, "grid: expected a non-empty [ny, nx] float64 array");
        return -1;
    }
    k->ny = g.shape[0];
    k->nx = g.shape[1];
    k->grid = g; /* released in dealloc; `values` is set once everything else is */

    Py_ssize_t counts[3];
    PyObject *objs[3] = {offsets_o, corners_o, edges_o};
    const char *what[3] = {"circle_offsets_m", "corners", "edge_points"};
    int per[3] = {1, 2, 2};
    double **dest[3] = {&k->circle_offsets, &k->corners, &k->edge_points};
    for (int a = 0; a < 3; a++) {
        Py_buffer v;
        if (get_buffer(objs[a], &v, 'd', -1, 0, what[a]) < 0) return -1;
        Py_ssize_t items = v.len / 8;
        PyBuffer_Release(&v);
        if (items % per[a] != 0) {
            PyErr_Format(PyExc_ValueError, "%s: expected [P, %d] float64", what[a], per[a]);
            return -1;
        }
        counts[a] = items / per[a];
        *dest[a] = copy_doubles(objs[a], items, what[a]);
        if (*dest[a] == NULL) return -1;
    }
    k->num_circles = counts[0];
    k->num_corners = counts[1];
    k->num_edge_points = counts[2];
    if (k->num_circles < 1) {
        PyErr_SetString(PyExc_ValueError, "circle_offsets_m: expected at least one circle");
        return -1;
    }
    k->values = k->grid.buf; /* initialised: the methods refuse to run before this */
    return 0;
}

static PyObject *Kernel_shape(Kernel *k, void *unused) {
    (void)unused;
    return Py_BuildValue("(nn)", k->ny, k->nx);
}

/* ------------------------------------------------------------------------- building the field */

static const char min_polygons_doc[] =
    "min_polygons_signed_distance(field, xs, ys, polygons)\n\n"
    "The polygons' part of distance_field.build_distance_field, bit for bit: field (float64\n"
    "[len(ys), len(xs)], C-contiguous, writable, holding the walls' distance) becomes the minimum of\n"
    "itself and every polygon's exact signed distance (negative inside, even-odd rule), the\n"
    "polygons (float64 [V, 2] each) taken largest box first, each over the window of nodes within\n"
    "the field's current maximum of its box, as the reference does.";

typedef struct {
    const double *v;
    Py_ssize_t nv;
    double x0, x1, y0, y1, area;
    Py_ssize_t order;
} Polygon;

/* Largest box first; equal boxes in their given order (Python's stable sort). */
static int by_area_desc(const void *pa, const void *pb) {
    const Polygon *a = pa, *b = pb;
    if (a->area > b->area) return -1;
    if (a->area < b->area) return 1;
    return (a->order > b->order) - (a->order < b->order);
}

/* np.searchsorted(sorted, value, side): the first index whose element is >= (left) or > (right)
 * the value. */
static Py_ssize_t search_sorted(const double *sorted, Py_ssize_t n, double value, int right) {
    Py_ssize_t lo = 0, hi = n;
    while (lo < hi) {
        Py_ssize_t mid = lo + (hi - lo) / 2;
        if (right ? sorted[mid] <= value : sorted[mid] < value)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

/* One polygon over nodes [j0, j1) x [i0, i1): per node the smallest squared distance to any edge
 * (`_segment_distance_sq`: t clipped to [0, 1], the residual squared) and the crossing-number
 * toggle of every edge whose y-span holds the node's row and whose crossing lies right of the
 * node, as polygon_signed_distance computes them; then sqrt, the sign, and np.minimum with what
 * the field holds. A node outside the polygon's box is at least the box distance from it: where
 * that exceeds what the node holds (with room for rounding), the minimum keeps it, uncomputed. */
static void min_polygon(double *f, Py_ssize_t nx, const double *xs, const double *ys,
                        const Polygon *p, Py_ssize_t i0, Py_ssize_t i1, Py_ssize_t j0,
                        Py_ssize_t j1) {
    const double *v = p->v;
    const Py_ssize_t nv = p->nv;
    for (Py_ssize_t j = j0; j < j1; j++) {
        const double y = ys[j];
        const double gy = fmax(fmax(p->y0 - y, 0.0), y - p->y1);
        for (Py_ssize_t i = i0; i < i1; i++) {
            const double x = xs[i];
            double *w = f + j * nx + i;
            const double gx = fmax(fmax(p->x0 - x, 0.0), x - p->x1);
            const double box2 = gx * gx + gy * gy;
            if (box2 > 0.0 && (*w <= 0.0 || box2 > (*w + 1e-9) * (*w + 1e-9))) continue;
            double best = INFINITY;
            int inside = 0;
            for (Py_ssize_t e = 0; e < nv; e++) {
                const double *a = v + 2 * e, *b = v + 2 * ((e + 1) % nv);
                const double ex = b[0] - a[0], ey = b[1] - a[1];
                const double dx = x - a[0], dy = y - a[1];
                const double length2 = ex * ex + ey * ey;
                double d2;
                if (length2 == 0.0) {
                    d2 = dx * dx + dy * dy;
                } else {
                    double t = dx * (ex / length2) + dy * (ey / length2);
                    if (t < 0.0) t = 0.0;
                    if (t > 1.0) t = 1.0;
                    const double rx = dx - t * ex, ry = dy - t * ey;
                    d2 = rx * rx + ry * ry;
                }
                if (d2 < best) best = d2; /* np.minimum; no NaN here */
                if ((a[1] > y) != (b[1] > y)) {
                    const double x_cross = a[0] + (y - a[1]) * ((b[0] - a[0]) / (b[1] - a[1]));
                    if (x < x_cross) inside ^= 1;
                }
            }
            const double d = sqrt(best);
            const double sd = inside ? -d : d;
            *w = *w < sd ? *w : sd; /* np.minimum: of equal values (0 and -0) the second */
        }
    }
}

static PyObject *min_polygons_signed_distance(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *field_obj, *xs_obj, *ys_obj, *polys_obj;
    if (!PyArg_ParseTuple(args, "OOOO", &field_obj, &xs_obj, &ys_obj, &polys_obj)) return NULL;
    PyObject *seq = PySequence_Fast(polys_obj, "polygons: expected a sequence of arrays");
    if (seq == NULL) return NULL;
    const Py_ssize_t count = PySequence_Fast_GET_SIZE(seq);
    Py_buffer field = {0}, xs_b = {0}, ys_b = {0};
    Py_buffer *views = PyMem_Calloc(count > 0 ? count : 1, sizeof(Py_buffer));
    Polygon *polys = PyMem_Calloc(count > 0 ? count : 1, sizeof(Polygon));
    Py_ssize_t held = 0; /* views acquired */
    PyObject *result = NULL;
    if (views == NULL || polys == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    if (get_buffer(xs_obj, &xs_b, 'd', -1, 0, "xs") < 0) goto done;
    if (get_buffer(ys_obj, &ys_b, 'd', -1, 0, "ys") < 0) goto done;
    const Py_ssize_t nx = xs_b.len / 8, ny = ys_b.len / 8;
    if (get_buffer(field_obj, &field, 'd', nx * ny, 1, "field") < 0) goto done;
    if (field.ndim != 2 || field.shape == NULL || field.shape[0] != ny || field.shape[1] != nx) {
        PyErr_Format(PyExc_ValueError, "field: expected shape [%zd, %zd] (len(ys), len(xs))", ny,
                     nx);
        goto done;
    }
    for (Py_ssize_t k = 0; k < count; k++) {
        if (get_buffer(PySequence_Fast_GET_ITEM(seq, k), &views[k], 'd', -1, 0, "polygon") < 0)
            goto done;
        held++;
        Polygon *p = &polys[k];
        p->v = views[k].buf;
        p->nv = views[k].len / 16;
        if (views[k].ndim != 2 || views[k].shape == NULL || views[k].shape[1] != 2 ||
            p->nv < 1) {
            PyErr_Format(PyExc_ValueError, "polygon %zd: expected a float64 array of shape [V, 2]",
                         k);
            goto done;
        }
        p->x0 = p->x1 = p->v[0];
        p->y0 = p->y1 = p->v[1];
        for (Py_ssize_t e = 1; e < p->nv; e++) {
            p->x0 = fmin(p->x0, p->v[2 * e]);
            p->x1 = fmax(p->x1, p->v[2 * e]);
            p->y0 = fmin(p->y0, p->v[2 * e + 1]);
            p->y1 = fmax(p->y1, p->v[2 * e + 1]);
        }
        p->area = (p->x1 - p->x0) * (p->y1 - p->y0);
        p->order = k;
    }
    qsort(polys, (size_t)count, sizeof(Polygon), by_area_desc);
    const double *xs = xs_b.buf, *ys = ys_b.buf;
    double *f = field.buf;
    for (Py_ssize_t k = 0; k < count; k++) {
        const Polygon *p = &polys[k];
        double reach = -INFINITY; /* float(field.max()) */
        for (Py_ssize_t n = 0; n < nx * ny; n++) reach = f[n] > reach ? f[n] : reach;
        const Py_ssize_t i0 = search_sorted(xs, nx, p->x0 - reach, 0);
        const Py_ssize_t i1 = search_sorted(xs, nx, p->x1 + reach, 1);
        const Py_ssize_t j0 = search_sorted(ys, ny, p->y0 - reach, 0);
        const Py_ssize_t j1 = search_sorted(ys, ny, p->y1 + reach, 1);
        if (i0 >= i1 || j0 >= j1) continue;
        min_polygon(f, nx, xs, ys, p, i0, i1, j0, j1);
    }
    result = Py_None;
    Py_INCREF(result);
done:
    for (Py_ssize_t k = 0; k < held; k++) PyBuffer_Release(&views[k]);
    if (xs_b.obj) PyBuffer_Release(&xs_b);
    if (ys_b.obj) PyBuffer_Release(&ys_b);
    if (field.obj) PyBuffer_Release(&field);
    PyMem_Free(views);
    PyMem_Free(polys);
    Py_DECREF(seq);
    return result;
}

static PyMethodDef module_methods[] = {
    {"min_polygons_signed_distance", min_polygons_signed_distance, METH_VARARGS, min_polygons_doc},
    {NULL, NULL, 0, NULL},
};

static PyMethodDef Kernel_methods[] = {
    {"prefilter", (PyCFunction)Kernel_prefilter, METH_VARARGS, prefilter_doc},
    {"clearance_lower_bound", (PyCFunction)Kernel_clearance, METH_VARARGS, clearance_doc},
    {NULL, NULL, 0, NULL},
};

static PyGetSetDef Kernel_getset[] = {
    {"shape_yx", (getter)Kernel_shape, NULL, "(ny, nx) of the held grid", NULL},
    {NULL, NULL, NULL, NULL, NULL},
};

static PyTypeObject KernelType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "parkzero.collision._kernels.Kernel",
    .tp_basicsize = sizeof(Kernel),
    .tp_dealloc = (destructor)Kernel_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = kernel_doc,
    .tp_methods = Kernel_methods,
    .tp_getset = Kernel_getset,
    .tp_init = (initproc)Kernel_init,
    .tp_new = PyType_GenericNew,
};

static struct PyModuleDef kernels_module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "_kernels",
    .m_doc = "Compiled prefilter, clearance bound and distance field of parkzero.collision (numpy "
             "reference: world.py, distance_field.py).",
    .m_size = -1,
    .m_methods = module_methods,
};

PyMODINIT_FUNC PyInit__kernels(void) {
    if (PyType_Ready(&KernelType) < 0) return NULL;
    PyObject *m = PyModule_Create(&kernels_module);
    if (m == NULL) return NULL;
    Py_INCREF(&KernelType);
    if (PyModule_AddObject(m, "Kernel", (PyObject *)&KernelType) < 0 ||
        PyModule_AddIntConstant(m, "KERNEL_VERSION", KERNEL_VERSION) < 0 ||
        PyModule_AddIntConstant(m, "FREE", FREE) < 0 ||
        PyModule_AddIntConstant(m, "OUTSIDE", OUTSIDE) < 0 ||
        PyModule_AddIntConstant(m, "HIT", HIT) < 0 ||
        PyModule_AddIntConstant(m, "UNDECIDED", UNDECIDED) < 0 ||
        PyModule_AddIntConstant(m, "SKIPPED", SKIPPED) < 0) {
        Py_DECREF(&KernelType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
