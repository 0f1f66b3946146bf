/* raster_wire.c — part of raster.c (included by it, one translation
 * unit): WIRE, the paper's vector-scope view, in place of stages 2–4.  Every
 * polygon edge is a 1-pixel line in the polygon's colour at full intensity,
 * with no hidden-line removal, clipped to the near and far planes. */

#include "raster_internal.h"

static void plot(const target_t *t, int i, int j, const uint8_t *rgb, int32_t id)
{
    uint8_t *dst = t->rgb + ((size_t)j * (size_t)t->stride + (size_t)i) * 3;
    dst[0] = rgb[0]; dst[1] = rgb[1]; dst[2] = rgb[2];
    if (t->ids) t->ids[(size_t)j * (size_t)t->stride + (size_t)i] = id;
}

/* Liang–Barsky: narrows [*t0, *t1] to where p + t·d ≥ lo and ≤ hi. */
static int clip_axis(double p, double d, double lo, double hi, double *t0, double *t1)
{
    if (d == 0.0) return p >= lo && p <= hi;
    double ta = (lo - p) / d, tb = (hi - p) / d;
    if (ta > tb) { double x = ta; ta = tb; tb = x; }
    if (ta > *t0) *t0 = ta;
    if (tb < *t1) *t1 = tb;
    return *t0 <= *t1;
}

/* A 1-pixel line between two screen points (x, y, NDC depth): the part in
 * front of the far plane, one pixel per column (or per row, whichever axis
 * is longer) at the pixel centres between the ends. */
static void draw_line(const target_t *t, const double *p, const double *q, const uint8_t *rgb, int32_t id)
{
    double t0 = 0.0, t1 = 1.0;
    double dz = q[2] - p[2];
    if (p[2] > 1.0 && q[2] > 1.0) return;
    if (p[2] > 1.0) t0 = (1.0 - p[2]) / dz;
    else if (q[2] > 1.0) t1 = (1.0 - p[2]) / dz;
    const double W = (double)t->width, H = (double)t->height;
    if (!clip_axis(p[0], q[0] - p[0], -1.0, W + 1.0, &t0, &t1)) return;
    if (!clip_axis(p[1], q[1] - p[1], -1.0, H + 1.0, &t0, &t1)) return;
    double x0 = (1.0 - t0) * p[0] + t0 * q[0], y0 = (1.0 - t0) * p[1] + t0 * q[1];
    double x1 = (1.0 - t1) * p[0] + t1 * q[0], y1 = (1.0 - t1) * p[1] + t1 * q[1];
    int xmajor = fabs(x1 - x0) >= fabs(y1 - y0);
    /* Along the major axis u, the minor axis v. */
    double u0 = xmajor ? x0 : y0, u1 = xmajor ? x1 : y1;
    double v0 = xmajor ? y0 : x0, v1 = xmajor ? y1 : x1;
    double ulimit = xmajor ? W : H, vlimit = xmajor ? H : W;
    if (u1 < u0) {
        double s = u0; u0 = u1; u1 = s;
        s = v0; v0 = v1; v1 = s;
    }
    double first = ceil(u0 - 0.5), last = floor(u1 - 0.5);
    if (first > last) { /* shorter than a pixel: the pixel under its middle */
        double um = 0.5 * (u0 + u1), vm = 0.5 * (v0 + v1);
        if (um >= 0.0 && um < ulimit && vm >= 0.0 && vm < vlimit) {
            int i = (int)um, j = (int)vm;
            if (xmajor) plot(t, i, j, rgb, id); else plot(t, j, i, rgb, id);
        }
        return;
    }
    if (first < 0.0) first = 0.0;
    if (last > ulimit - 1.0) last = ulimit - 1.0;
    if (first > last) return;
    double slope = u1 > u0 ? (v1 - v0) / (u1 - u0) : 0.0;
    for (int i = (int)first, end = (int)last; i <= end; ++i) {
        double v = v0 + ((double)i + 0.5 - u0) * slope;
        if (v >= 0.0 && v < vlimit) {
            int j = (int)v;
            if (xmajor) plot(t, i, j, rgb, id); else plot(t, j, i, rgb, id);
        }
    }
}

/* The screen position of a point, or of where the segment toward `other`
 * meets the near plane (interpolated from this, the inside end); 0 when the
 * result is not finite. */
static int screen_point(const vertex_t *v, const vertex_t *other, int clip, double width, double height,
                        double *out)
{
    if (!clip) {
        out[0] = v->sx; out[1] = v->sy; out[2] = v->sz;
        return 1;
    }
    double da = v->cz + v->cw, db = other->cz + other->cw;
    double t = da / (da - db), s = 1.0 - t;
    double x = s * v->cx + t * other->cx, y = s * v->cy + t * other->cy;
    double z = s * v->cz + t * other->cz, w = s * v->cw + t * other->cw;
    if (!(w > 0.0)) return 0;
    out[0] = (x / w + 1.0) * 0.5 * width;
    out[1] = (1.0 - y / w) * 0.5 * height;
    out[2] = z / w;
    return isfinite(out[0]) && isfinite(out[1]) && isfinite(out[2]);
}

static void draw_wire(const target_t *t, const mop_mesh *mesh, const vertex_t *vertex)
{
    const double width = (double)t->width, height = (double)t->height;
    for (int32_t p = 0; p < mesh->n_polys; ++p) {
        int32_t s = mesh->poly_start[p], e = mesh->poly_start[p + 1];
        if (e - s < 2) continue;
        const double *color = mesh->poly_colors + 3 * (size_t)p;
        uint8_t rgb[3];
        for (int k = 0; k < 3; ++k) rgb[k] = (uint8_t)(255.0 * clamp01(color[k]) + 0.5);
        for (int32_t k = s; k < e; ++k) {
            int32_t ia = mesh->poly_vertices[k], ib = mesh->poly_vertices[k + 1 < e ? k + 1 : s];
            if (ia > ib) { int32_t x = ia; ia = ib; ib = x; }   /* a shared edge draws the same pixels */
            const vertex_t *a = &vertex[ia], *b = &vertex[ib];
            if ((a->code & b->code & OUTSIDE) || ((a->code | b->code) & BAD)) continue;
            double pa[3], pb[3];
            if (!screen_point(a, b, (a->code & OUT_NEAR) != 0, width, height, pa)) continue;
            if (!screen_point(b, a, (b->code & OUT_NEAR) != 0, width, height, pb)) continue;
            draw_line(t, pa, pb, rgb, p);
        }
    }
}
