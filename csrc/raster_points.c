/* raster_points.c — part of raster.c (included by it, one translation
 * unit): stage 1, every point once, and the lighting of SMOOTH and FLAT. */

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

/* Stage 1: every point's clip coordinates, outcode, screen position and
 * first row, and in SMOOTH its lit intensity. */
static void transform_points(const mop_mesh *mesh, const mop_view *view, vertex_t *vertex,
                             double width, double height)
{
    const double *M = view->clip_from_world;
    int smooth = view->shading == MOP_SMOOTH;
    for (int32_t i = 0; i < mesh->n_points; ++i) {
        const double *p = mesh->points + 3 * (size_t)i;
        vertex_t *v = &vertex[i];
        double x = M[0] * p[0] + M[1] * p[1] + M[2] * p[2] + M[3];
        double y = M[4] * p[0] + M[5] * p[1] + M[6] * p[2] + M[7];
        double z = M[8] * p[0] + M[9] * p[1] + M[10] * p[2] + M[11];
        double w = M[12] * p[0] + M[13] * p[1] + M[14] * p[2] + M[15];
        v->cx = x; v->cy = y; v->cz = z; v->cw = w;
        uint32_t code = project(v, x, y, z, w, width, height);
        v->code = code;
        v->row = 0;
        if (!(code & (OUT_NEAR | NEEDS_GUARD | BAD))) {
            double r = ceil_bounded(v->sy - 0.5);
            v->row = r < 0.0 ? 0 : r > height ? (int32_t)height : (int32_t)r;
        }
        v->light = smooth ? lit(view, mesh->normals[3 * (size_t)i], mesh->normals[3 * (size_t)i + 1],
                                mesh->normals[3 * (size_t)i + 2], p)
                          : 0.0;
    }
}
