/* raster_points.c — part of raster.c (included by it, one translation
 * unit): stage 1, every point once, and the lighting of SMOOTH and FLAT.
 * With SSE2 the points go two at a time, each lane doing exactly what the
 * scalar code does for its point (the divisions and the square root two at
 * once), so both builds give the same bits. */

#include "raster_internal.h"

/* AMBIENT + INTENSITY · max(0, n̂·l), n flipped to face the eye; a zero or
 * non-finite normal gets the ambient term only. */
static double lit(const mop_view *view, double nx, double ny, double nz, const double *p)
{
    /* Selects, not fmax(), which is a library call; the normals are finite. */
    double ax = fabs(nx), ay = fabs(ny), az = fabs(nz);
    double m = ay > az ? ay : az;
    m = ax > m ? ax : m;
    double d = 0.0;
    if (m > 0.0 && isfinite(m)) {
        nx /= m; ny /= m; nz /= m;
        double len = sqrt(nx * nx + ny * ny + nz * nz);
        d = (nx * view->light[0] + ny * view->light[1] + nz * view->light[2]) / len;
        double facing = nx * (view->eye[0] - p[0]) + ny * (view->eye[1] - p[1]) + nz * (view->eye[2] - p[2]);
        if (facing < 0.0) d = -d;
    }
    return view->ambient + view->intensity * (d > 0.0 ? d : 0.0);
}

/* FLAT: the polygon lit with its Newell normal, seen from its centroid. */
static double lit_polygon(const mop_view *view, const mop_mesh *mesh, int32_t s, int32_t e)
{
    double n[3] = {0.0, 0.0, 0.0}, c[3] = {0.0, 0.0, 0.0};
    for (int32_t k = s; k < e; ++k) {
        const double *a = mesh->points + 3 * (size_t)mesh->poly_vertices[k];
        const double *b = mesh->points + 3 * (size_t)mesh->poly_vertices[k + 1 < e ? k + 1 : s];
        n[0] += (a[1] - b[1]) * (a[2] + b[2]);
        n[1] += (a[2] - b[2]) * (a[0] + b[0]);
        n[2] += (a[0] - b[0]) * (a[1] + b[1]);
        c[0] += a[0]; c[1] += a[1]; c[2] += a[2];
    }
    double inv = 1.0 / (double)(e - s);
    c[0] *= inv; c[1] *= inv; c[2] *= inv;
    return lit(view, n[0], n[1], n[2], c);
}

/* The outcode of v, whose clip coordinates are (x, y, z, w), and unless
 * it is OUT_NEAR or BAD its screen position. */
static MOP_ALWAYS_INLINE uint32_t project(vertex_t *v, double x, double y, double z, double w, double width,
                                          double height)
{
    uint32_t code = 0;
    if (!(isfinite(x) && isfinite(y) && isfinite(z) && isfinite(w))) return BAD;
    code |= (x < -w) ? OUT_LEFT : 0;
    code |= (x > w) ? OUT_RIGHT : 0;
    code |= (y < -w) ? OUT_BOTTOM : 0;
    code |= (y > w) ? OUT_TOP : 0;
    code |= (z < -w) ? OUT_NEAR : 0;
    code |= (z > w) ? OUT_FAR : 0;
    if (code & OUT_NEAR) return code;
    if (!(w > 0.0)) return code | BAD;
    double inv = 1.0 / w;
    v->sx = (x * inv + 1.0) * 0.5 * width;
    v->sy = (1.0 - y * inv) * 0.5 * height;
    v->sz = z * inv;
    if (!(isfinite(v->sx) && isfinite(v->sy) && isfinite(v->sz))) return code | BAD;
    if (v->sx < -GUARD || v->sx > width + GUARD || v->sy < -GUARD || v->sy > height + GUARD)
        return code | NEEDS_GUARD;
    return code;
}

/* The first row of a point that needs no clipping: ceil(sy − ½), clamped. */
static MOP_ALWAYS_INLINE int32_t point_row(uint32_t code, double sy, double height)
{
    if (code & (OUT_NEAR | NEEDS_GUARD | BAD)) return 0;
    double r = ceil_bounded(sy - 0.5);
    return r < 0.0 ? 0 : r > height ? (int32_t)height : (int32_t)r;
}

#if MOP_SSE2

/* Lanes (a[k], b[k]). */
static MOP_ALWAYS_INLINE __m128d pair(const double *a, const double *b, int k)
{
    return _mm_unpacklo_pd(_mm_load_sd(a + k), _mm_load_sd(b + k));
}

/* One outcode bit of each lane: bit 0 of the mask is lane 0. */
static MOP_ALWAYS_INLINE void code_bits(uint32_t *c0, uint32_t *c1, __m128d test, uint32_t bit)
{
    int m = _mm_movemask_pd(test);
    *c0 |= (m & 1) ? bit : 0;
    *c1 |= (m & 2) ? bit : 0;
}

/* lit() for two points, lane by lane: the same operations in the same
 * order, so the same bits, with the divisions and the square root done two
 * at a time. */
static MOP_ALWAYS_INLINE __m128d lit_pair(const mop_view *view, __m128d nx, __m128d ny, __m128d nz, __m128d px,
                                         __m128d py, __m128d pz)
{
    const __m128d sign = _mm_set1_pd(-0.0), zero = _mm_setzero_pd();
    __m128d ax = _mm_andnot_pd(sign, nx), ay = _mm_andnot_pd(sign, ny), az = _mm_andnot_pd(sign, nz);
    __m128d m = _mm_max_pd(ax, _mm_max_pd(ay, az));
    /* m > 0 and finite: m − m is 0 only for a finite m. */
    __m128d usable = _mm_and_pd(_mm_cmpgt_pd(m, zero), _mm_cmpeq_pd(_mm_sub_pd(m, m), zero));
    nx = _mm_div_pd(nx, m);
    ny = _mm_div_pd(ny, m);
    nz = _mm_div_pd(nz, m);
    __m128d len = _mm_sqrt_pd(_mm_add_pd(_mm_add_pd(_mm_mul_pd(nx, nx), _mm_mul_pd(ny, ny)), _mm_mul_pd(nz, nz)));
    __m128d d = _mm_add_pd(_mm_add_pd(_mm_mul_pd(nx, _mm_set1_pd(view->light[0])),
                                      _mm_mul_pd(ny, _mm_set1_pd(view->light[1]))),
                           _mm_mul_pd(nz, _mm_set1_pd(view->light[2])));
    d = _mm_div_pd(d, len);
    __m128d facing = _mm_add_pd(_mm_add_pd(_mm_mul_pd(nx, _mm_sub_pd(_mm_set1_pd(view->eye[0]), px)),
                                           _mm_mul_pd(ny, _mm_sub_pd(_mm_set1_pd(view->eye[1]), py))),
                                _mm_mul_pd(nz, _mm_sub_pd(_mm_set1_pd(view->eye[2]), pz)));
    d = _mm_xor_pd(d, _mm_and_pd(_mm_cmplt_pd(facing, zero), sign));
    d = _mm_and_pd(d, usable);
    return _mm_add_pd(_mm_set1_pd(view->ambient), _mm_mul_pd(_mm_set1_pd(view->intensity), _mm_max_pd(d, zero)));
}

/* Stage 1 for points i and i + 1: transform_points() two at a time, each
 * lane computing exactly what project() and lit() compute for its point. */
static MOP_ALWAYS_INLINE int transform_pair(const mop_mesh *mesh, const mop_view *view, vertex_t *vertex,
                                            int32_t i, int smooth, double width, double height)
{
    const double *M = view->clip_from_world;
    const double *pa = mesh->points + 3 * (size_t)i, *pb = pa + 3;
    const __m128d px = pair(pa, pb, 0), py = pair(pa, pb, 1), pz = pair(pa, pb, 2);
    __m128d c[4];
    for (int r = 0; r < 4; ++r)
        c[r] = _mm_add_pd(_mm_add_pd(_mm_add_pd(_mm_mul_pd(_mm_set1_pd(M[4 * r]), px),
                                                _mm_mul_pd(_mm_set1_pd(M[4 * r + 1]), py)),
                                     _mm_mul_pd(_mm_set1_pd(M[4 * r + 2]), pz)),
                          _mm_set1_pd(M[4 * r + 3]));
    const __m128d x = c[0], y = c[1], z = c[2], w = c[3];
    const __m128d zero = _mm_setzero_pd(), one = _mm_set1_pd(1.0), half = _mm_set1_pd(0.5);
    const __m128d nw = _mm_xor_pd(w, _mm_set1_pd(-0.0));
    uint32_t c0 = 0, c1 = 0;
    code_bits(&c0, &c1, _mm_cmplt_pd(x, nw), OUT_LEFT);
    code_bits(&c0, &c1, _mm_cmpgt_pd(x, w), OUT_RIGHT);
    code_bits(&c0, &c1, _mm_cmplt_pd(y, nw), OUT_BOTTOM);
    code_bits(&c0, &c1, _mm_cmpgt_pd(y, w), OUT_TOP);
    code_bits(&c0, &c1, _mm_cmplt_pd(z, nw), OUT_NEAR);
    code_bits(&c0, &c1, _mm_cmpgt_pd(z, w), OUT_FAR);
    /* A lane that project() returns from before it divides: not finite, or
     * OUT_NEAR; then w ≤ 0. */
    const __m128d clip_finite = _mm_and_pd(_mm_and_pd(_mm_cmpeq_pd(_mm_sub_pd(x, x), zero),
                                                      _mm_cmpeq_pd(_mm_sub_pd(y, y), zero)),
                                           _mm_and_pd(_mm_cmpeq_pd(_mm_sub_pd(z, z), zero),
                                                      _mm_cmpeq_pd(_mm_sub_pd(w, w), zero)));
    const int finite = _mm_movemask_pd(clip_finite), positive = _mm_movemask_pd(_mm_cmpgt_pd(w, zero));
    const __m128d inv = _mm_div_pd(one, w);
    const __m128d sx = _mm_mul_pd(_mm_mul_pd(_mm_add_pd(_mm_mul_pd(x, inv), one), half), _mm_set1_pd(width));
    const __m128d sy = _mm_mul_pd(_mm_mul_pd(_mm_sub_pd(one, _mm_mul_pd(y, inv)), half), _mm_set1_pd(height));
    const __m128d sz = _mm_mul_pd(z, inv);
    const __m128d s_finite = _mm_and_pd(_mm_cmpeq_pd(_mm_sub_pd(sx, sx), zero),
                                        _mm_and_pd(_mm_cmpeq_pd(_mm_sub_pd(sy, sy), zero),
                                                   _mm_cmpeq_pd(_mm_sub_pd(sz, sz), zero)));
    const __m128d lo = _mm_set1_pd(-GUARD);
    const __m128d outside = _mm_or_pd(_mm_or_pd(_mm_cmplt_pd(sx, lo), _mm_cmpgt_pd(sx, _mm_set1_pd(width + GUARD))),
                                      _mm_or_pd(_mm_cmplt_pd(sy, lo), _mm_cmpgt_pd(sy, _mm_set1_pd(height + GUARD))));
    const int screen_finite = _mm_movemask_pd(s_finite), guard = _mm_movemask_pd(outside);
    /* The numbers given, finite (v − v is 0 only for a finite v). */
    __m128d given = _mm_and_pd(_mm_cmpeq_pd(_mm_sub_pd(px, px), zero),
                               _mm_and_pd(_mm_cmpeq_pd(_mm_sub_pd(py, py), zero), _mm_cmpeq_pd(_mm_sub_pd(pz, pz), zero)));
    __m128d light = zero;
    if (smooth) {
        const double *na = mesh->normals + 3 * (size_t)i, *nb = na + 3;
        const __m128d nx = pair(na, nb, 0), ny = pair(na, nb, 1), nz = pair(na, nb, 2);
        given = _mm_and_pd(given, _mm_and_pd(_mm_cmpeq_pd(_mm_sub_pd(nx, nx), zero),
                                             _mm_and_pd(_mm_cmpeq_pd(_mm_sub_pd(ny, ny), zero),
                                                        _mm_cmpeq_pd(_mm_sub_pd(nz, nz), zero))));
        light = lit_pair(view, nx, ny, nz, px, py, pz);
    }
    uint32_t code[2] = {c0, c1};
    for (int lane = 0; lane < 2; ++lane) {
        vertex_t *v = &vertex[i + lane];
        const int bit = 1 << lane;
        uint32_t k = code[lane];
        if (!(finite & bit)) k = BAD;
        else if (k & OUT_NEAR) {}
        else if (!(positive & bit)) k |= BAD;
        else if (!(screen_finite & bit)) k |= BAD;
        else if (guard & bit) k |= NEEDS_GUARD;
        _mm_storel_pd(&v->cx, lane ? _mm_unpackhi_pd(x, x) : x);
        _mm_storel_pd(&v->cy, lane ? _mm_unpackhi_pd(y, y) : y);
        _mm_storel_pd(&v->cz, lane ? _mm_unpackhi_pd(z, z) : z);
        _mm_storel_pd(&v->cw, lane ? _mm_unpackhi_pd(w, w) : w);
        /* Written for every point; read only for those that are not
         * OUT_NEAR or BAD, where project() writes the same. */
        _mm_storel_pd(&v->sx, lane ? _mm_unpackhi_pd(sx, sx) : sx);
        _mm_storel_pd(&v->sy, lane ? _mm_unpackhi_pd(sy, sy) : sy);
        _mm_storel_pd(&v->sz, lane ? _mm_unpackhi_pd(sz, sz) : sz);
        _mm_storel_pd(&v->light, lane ? _mm_unpackhi_pd(light, light) : light);
        v->code = k;
        v->row = point_row(k, v->sy, height);
    }
    return _mm_movemask_pd(given) == 3;
}

#endif

/* Stage 1: every point's clip coordinates, outcode, screen position and
 * first row, and in SMOOTH its lit intensity; whether the numbers read are
 * finite (see raster_internal.h). */
static int transform_points(const mop_mesh *mesh, const mop_view *view, vertex_t *vertex,
                            double width, double height)
{
    const double *M = view->clip_from_world;
    int smooth = view->shading == MOP_SMOOTH;
    int finite = 1;
    int32_t i = 0;
#if MOP_SSE2
    for (; i + 2 <= mesh->n_points; i += 2) finite &= transform_pair(mesh, view, vertex, i, smooth, width, height);
#endif
    for (; i < mesh->n_points; ++i) {
        const double *p = mesh->points + 3 * (size_t)i;
#if MOP_POINTS_CHECKED
        finite &= isfinite(p[0]) && isfinite(p[1]) && isfinite(p[2]);
        if (smooth) {
            const double *q = mesh->normals + 3 * (size_t)i;
            finite &= isfinite(q[0]) && isfinite(q[1]) && isfinite(q[2]);
        }
#endif
        vertex_t *v = &vertex[i];
        double x = M[0] * p[0] + M[1] * p[1] + M[2] * p[2] + M[3];
        double y = M[4] * p[0] + M[5] * p[1] + M[6] * p[2] + M[7];
        double z = M[8] * p[0] + M[9] * p[1] + M[10] * p[2] + M[11];
        double w = M[12] * p[0] + M[13] * p[1] + M[14] * p[2] + M[15];
        v->cx = x; v->cy = y; v->cz = z; v->cw = w;
        uint32_t code = project(v, x, y, z, w, width, height);
        v->code = code;
        v->row = point_row(code, v->sy, height);
        v->light = smooth ? lit(view, mesh->normals[3 * (size_t)i], mesh->normals[3 * (size_t)i + 1],
                                mesh->normals[3 * (size_t)i + 2], p)
                          : 0.0;
    }
    return finite;
}
