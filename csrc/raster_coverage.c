/* raster_coverage.c — part of raster.c (included by it, one translation
 * unit): stage 5, anti-aliased edges (docs/renderer.md, "Anti-aliased
 * edges").  Runs after the scan, on the picture and the id buffer it made.
 *
 * A pixel whose 3×3 neighbourhood of pixel centres all show one polygon is
 * left as it is: a convex polygon that covers those nine centres covers the
 * whole pixel.  Any other pixel is remade from the polygons (and the
 * background) visible at those nine centres.  Each polygon's exact share of
 * the pixel square is its projected ring's area clipped to the square
 * (Green's theorem, edge by edge, no sampling); the polygons are taken
 * nearest first by their depth planes at the pixel centre, each getting its
 * area up to what the nearer ones left, and the background what remains
 * when a neighbouring centre sees it; when none does, the shares are scaled
 * to fill the pixel, so that faces too small for any centre leave no hole.
 * A polygon's colour there is the colour the scan painted at the nearest
 * of those centres that shows it. */

#include "raster_internal.h"

/* ∫ clamp(u, 0, 1) over a height h while u runs linearly from u1 to u2. */
static double clamped_integral(double u1, double u2, double h)
{
    if (u1 > u2) { double t = u1; u1 = u2; u2 = t; }
    if (u2 <= 0.0) return 0.0;
    if (u1 >= 1.0) return h;
    double span = u2 - u1;
    if (span < 1e-12) return h * clamp01(0.5 * (u1 + u2));
    double a = u1 > 0.0 ? u1 : 0.0, b = u2 < 1.0 ? u2 : 1.0;
    double inside = (b - a) * 0.5 * (a + b);          /* where 0 < u < 1 */
    double above = u2 > 1.0 ? u2 - (u1 > 1.0 ? u1 : 1.0) : 0.0;
    return h * (inside + above) / span;
}

/* The signed contribution of the edge (xa, ya)–(xb, yb), in the pixel's own
 * coordinates (the pixel is [0, 1]²), to the area of its polygon inside the
 * pixel: ∫ clamp(x, 0, 1) dy along the edge within 0 ≤ y ≤ 1. */
static double edge_coverage(double xa, double ya, double xb, double yb)
{
    if (ya == yb || (ya <= 0.0 && yb <= 0.0) || (ya >= 1.0 && yb >= 1.0)) return 0.0;
    double sign = 1.0;
    if (ya > yb) {
        double t = xa; xa = xb; xb = t;
        t = ya; ya = yb; yb = t;
        sign = -1.0;
    }
    double dxdy = (xb - xa) / (yb - ya);
    double y1 = ya > 0.0 ? ya : 0.0, y2 = yb < 1.0 ? yb : 1.0;
    double x1 = xa + (y1 - ya) * dxdy, x2 = xa + (y2 - ya) * dxdy;
    return sign * clamped_integral(x1, x2, y2 - y1);
}

/* The area of the ring inside the pixel whose top-left corner is (px, py). */
static double ring_coverage(const corner_t *ring, int n, double px, double py)
{
    double sum = 0.0;
    for (int k = 0; k < n; ++k) {
        const corner_t *a = &ring[k], *b = &ring[k + 1 < n ? k + 1 : 0];
        sum += edge_coverage(a->x - px, a->y - py, b->x - px, b->y - py);
    }
    sum = fabs(sum);
    return sum < 1.0 ? sum : 1.0; /* a ring that winds twice (self-intersecting) */
}

/* Polygon p's screen ring as the scan drew it (clipped when it had to be),
 * into L->ring_a or L->ring_b; its corner count, 0 when it covers nothing. */
static int screen_ring(const mop_mesh *mesh, const mop_view *view, const layout_t *L, int32_t p,
                       double width, double height, corner_t **ring)
{
    int32_t s = mesh->poly_start[p], e = mesh->poly_start[p + 1];
    int n = (int)(e - s);
    if (n < 3) return 0;
    const int32_t *index = mesh->poly_vertices + s;
    uint32_t any = 0;
    for (int k = 0; k < n; ++k) any |= L->vertex[index[k]].code;
    if (any & BAD) return 0;
    *ring = L->ring_a;
    if (any & (OUT_NEAR | NEEDS_GUARD)) {
        polygon_corners(L->ring_a, mesh, view, L->vertex, p, (any & OUT_NEAR) != 0);
        int m = clip_polygon(L, ring, n, any, width, height);
        return m > 0 ? m : 0;
    }
    for (int k = 0; k < n; ++k) {
        const vertex_t *v = &L->vertex[index[k]];
        L->ring_a[k].x = v->sx;
        L->ring_a[k].y = v->sy;
        L->ring_a[k].z = v->sz;
    }
    return n;
}

/* The plane z = a·x + b·y + c through the ring (Newell's normal, through
 * its centroid), in screen x, y and NDC depth: NDC depth is affine on the
 * screen, as the scan interpolates it. */
static aa_plane_t depth_plane(const corner_t *ring, int n)
{
    double nx = 0.0, ny = 0.0, nz = 0.0, cx = 0.0, cy = 0.0, cz = 0.0;
    for (int k = 0; k < n; ++k) {
        const corner_t *a = &ring[k], *b = &ring[k + 1 < n ? k + 1 : 0];
        nx += (a->y - b->y) * (a->z + b->z);
        ny += (a->z - b->z) * (a->x + b->x);
        nz += (a->x - b->x) * (a->y + b->y);
        cx += a->x; cy += a->y; cz += a->z;
    }
    cx /= n; cy /= n; cz /= n;
    aa_plane_t q = {0.0, 0.0, cz};
    if (fabs(nz) > 0.0 && isfinite(nx / nz) && isfinite(ny / nz)) {
        q.a = -nx / nz;
        q.b = -ny / nz;
        q.c = cz - q.a * cx - q.b * cy;
    }
    return q;
}

/* A polygon's edges made ready once a frame for the pixels along its
 * outline (~2–3 polygons a pixel, each pixel of a run along an edge meeting
 * the same ones): each edge top end first, its slope and the slope's
 * reciprocal worked out here rather than once per pixel, and its x extent,
 * so that the pixels it passes wide of cost a compare.  Horizontal edges,
 * which add nothing, are dropped. */
typedef struct {
    double xt, yt, yb;        /* top end; the bottom's y */
    double dxdy, dydx;        /* dydx: |dy/dx|, 0 for a vertical edge */
    double xlo, xhi;          /* the edge's x extent */
    double sign;              /* −1 for an edge that runs up the ring */
} aa_edge_t;

/* Rings of up to AA_CORNERS corners are kept, in a table of AA_CACHE
 * entries indexed by polygon number (neighbouring pixels see the same few
 * polygons); a ring with more corners (clipped, or a large polygon) is
 * integrated as it is every time. */
#define AA_CACHE 32
#define AA_CORNERS 12
typedef struct {
    int32_t poly;             /* −1: empty */
    int n;                    /* edges kept; −1: too many corners, not kept */
    aa_edge_t e[AA_CORNERS];
} aa_ring_t;

static void aa_ring_make(aa_ring_t *r, const corner_t *ring, int m)
{
    r->n = 0;
    if (m > AA_CORNERS) { r->n = -1; return; }
    for (int k = 0; k < m; ++k) {
        const corner_t *a = &ring[k], *b = &ring[k + 1 < m ? k + 1 : 0];
        if (a->y == b->y) continue;
        aa_edge_t *e = &r->e[r->n++];
        const corner_t *top = a->y < b->y ? a : b, *bottom = a->y < b->y ? b : a;
        e->sign = a->y < b->y ? 1.0 : -1.0;
        e->xt = top->x;
        e->yt = top->y;
        e->yb = bottom->y;
        e->dxdy = (bottom->x - top->x) / (bottom->y - top->y);
        e->dydx = bottom->x != top->x ? fabs((bottom->y - top->y) / (bottom->x - top->x)) : 0.0;
        e->xlo = top->x < bottom->x ? top->x : bottom->x;
        e->xhi = top->x < bottom->x ? bottom->x : top->x;
    }
}

/* Spans of u narrower than this are integrated by the midpoint (exact
 * unless u crosses 0 or 1 there, and then within SPAN_MIDPOINT / 8 of the
 * height); wider ones by the reciprocal slope, which then stays accurate
 * however the crossings were rounded. */
#define SPAN_MIDPOINT 1e-9

/* ring_coverage() of a kept ring: the same integral, with no division. */
static double cached_coverage(const aa_ring_t *r, double px, double py)
{
    double sum = 0.0;
    for (int k = 0; k < r->n; ++k) {
        const aa_edge_t *e = &r->e[k];
        if (e->yb <= py || e->yt >= py + 1.0 || e->xhi <= px) continue;
        double ya = e->yt - py, yb = e->yb - py;
        double y1 = ya > 0.0 ? ya : 0.0, y2 = yb < 1.0 ? yb : 1.0, h = y2 - y1;
        if (e->xlo >= px + 1.0) { sum += e->sign * h; continue; }
        double xa = e->xt - px;
        double u1 = xa + (y1 - ya) * e->dxdy, u2 = xa + (y2 - ya) * e->dxdy;
        if (u1 > u2) { double t = u1; u1 = u2; u2 = t; }
        double v;
        if (u2 <= 0.0) v = 0.0;
        else if (u1 >= 1.0) v = h;
        else if (u2 - u1 < SPAN_MIDPOINT || e->dydx == 0.0) v = h * clamp01(0.5 * (u1 + u2));
        else {
            double a = u1 > 0.0 ? u1 : 0.0, b = u2 < 1.0 ? u2 : 1.0;
            double inside = (b - a) * 0.5 * (a + b);
            double above = u2 > 1.0 ? u2 - (u1 > 1.0 ? u1 : 1.0) : 0.0;
            v = (inside + above) * e->dydx;
            if (v > h) v = h;
        }
        sum += e->sign * v;
    }
    sum = fabs(sum);
    return sum < 1.0 ? sum : 1.0;
}

/* One polygon seen near the pixel: its share of the pixel, its depth at the
 * pixel centre, the colour it was painted with nearest the pixel. */
typedef struct {
    double area, z;
    const uint8_t *color;
    int32_t poly;
} fragment_t;

/* The 3×3 centres, the pixel's own first, then its four sides, then its
 * corners: the first centre found showing a polygon gives its colour. */
static const int NEIGHBOUR[9][2] = {{0, 0}, {-1, 0}, {1, 0}, {0, -1}, {0, 1}, {-1, -1}, {1, -1}, {-1, 1}, {1, 1}};

/* Pixel (x, row) remade from the polygons visible at its 3×3 centres.
 * above, here: the row above and this row as the scan painted them (this
 * one before it is changed); the row below is still the scan's in t->rgb. */
static void antialias_pixel(const target_t *t, const mop_mesh *mesh, const mop_view *view, const layout_t *L,
                            aa_ring_t *cache, int32_t x, int32_t row, const uint8_t *above, const uint8_t *here)
{
    fragment_t frag[9];
    int n = 0, background = 0;
    for (int k = 0; k < 9; ++k) {
        int32_t nx = x + NEIGHBOUR[k][0], ny = row + NEIGHBOUR[k][1];
        if (nx < 0 || nx >= t->width || ny < 0 || ny >= t->height) continue;
        int32_t id = t->ids[(size_t)ny * (size_t)t->stride + (size_t)nx];
        if (id < 0) { background = 1; continue; }
        int seen = 0;
        for (int j = 0; j < n; ++j) seen |= frag[j].poly == id;
        if (seen) continue;
        const uint8_t *rowbytes = ny < row ? above : ny == row ? here : t->rgb + (size_t)ny * (size_t)t->stride * 3;
        frag[n].poly = id;
        frag[n].color = rowbytes + 3 * (size_t)nx;
        n++;
    }
    double px = (double)x, py = (double)row;
    for (int j = 0; j < n; ++j) {
        int32_t p = frag[j].poly;
        aa_ring_t *r = &cache[p & (AA_CACHE - 1)];
        if (r->poly != p) {
            corner_t *ring = NULL;
            int m = screen_ring(mesh, view, L, p, (double)t->width, (double)t->height, &ring);
            if (m > 0) aa_ring_make(r, ring, m); else r->n = 0;
            r->poly = p;
            if (!L->aa_ready[p]) {
                L->aa_plane[p] = m > 0 ? depth_plane(ring, m) : (aa_plane_t){0.0, 0.0, 0.0};
                L->aa_ready[p] = 1;
            }
        }
        if (r->n >= 0) {
            frag[j].area = cached_coverage(r, px, py);
        } else {
            corner_t *ring = NULL;
            int m = screen_ring(mesh, view, L, p, (double)t->width, (double)t->height, &ring);
            frag[j].area = m > 0 ? ring_coverage(ring, m, px, py) : 0.0;
        }
        const aa_plane_t *q = &L->aa_plane[frag[j].poly];
        frag[j].z = q->a * (px + 0.5) + q->b * (py + 0.5) + q->c;
    }
    /* Nearest first; equal depths to the polygon first in the table, as in the scan. */
    for (int j = 1; j < n; ++j) {
        fragment_t f = frag[j];
        int i = j;
        for (; i > 0 && (frag[i - 1].z > f.z || (frag[i - 1].z == f.z && frag[i - 1].poly > f.poly)); --i)
            frag[i] = frag[i - 1];
        frag[i] = f;
    }
    double left = 1.0, sum[3] = {0.0, 0.0, 0.0};
    for (int j = 0; j < n && left > 0.0; ++j) {
        double v = frag[j].area < left ? frag[j].area : left;
        if (!(v > 0.0)) continue;
        left -= v;
        for (int c = 0; c < 3; ++c) sum[c] += v * frag[j].color[c];
    }
    double taken = 1.0 - left;
    uint8_t *out = t->rgb + ((size_t)row * (size_t)t->stride + (size_t)x) * 3;
    if (background) {
        for (int c = 0; c < 3; ++c) sum[c] += left * t->bg[c];
    } else if (taken > 0.0) {
        for (int c = 0; c < 3; ++c) sum[c] /= taken;
    } else {
        return;
    }
    for (int c = 0; c < 3; ++c) out[c] = (uint8_t)((sum[c] < 255.0 ? sum[c] : 255.0) + 0.5);
}

/* Which pixels of `row` have centres around them showing more than one
 * thing: need[x] is nonzero when two of its 3×3 centres, side by side or one
 * above the other, differ in the id buffer. */
#if !MOP_SSE2
static void antialias_mask(const target_t *t, int32_t row, uint8_t *across, uint8_t *down)
{
    const int32_t w = t->width;
    const int32_t *mid = t->ids + (size_t)row * (size_t)t->stride;
    const int32_t *up = row > 0 ? mid - t->stride : mid;
    const int32_t *dn = row + 1 < t->height ? mid + t->stride : mid;
    /* across[x]: some row of the three differs between x and x + 1;
     * down[x]: column x differs between this row and the one above or below. */
    for (int32_t x = 0; x + 1 < w; ++x)
        across[x] = (uint8_t)((up[x] != up[x + 1]) | (mid[x] != mid[x + 1]) | (dn[x] != dn[x + 1]));
    across[w - 1] = 0;
    for (int32_t x = 0; x < w; ++x) down[x] = (uint8_t)((up[x] != mid[x]) | (dn[x] != mid[x]));
}
#endif

#if MOP_SSE2
/* Whether pixel x of the row `mid` has 3×3 centres that do not all show
 * one thing (up and dn are the rows above and below, or mid itself at the
 * picture's top and bottom; columns outside the picture are not looked at). */
static MOP_ALWAYS_INLINE int mixed_at(const int32_t *up, const int32_t *mid, const int32_t *dn, int32_t x,
                                      int32_t w)
{
    int32_t lo = x > 0 ? x - 1 : x, hi = x + 1 < w ? x + 1 : x, c = mid[x];
    for (int32_t i = lo; i <= hi; ++i)
        if ((up[i] != c) | (mid[i] != c) | (dn[i] != c)) return 1;
    return 0;
}

/* Which of pixels x .. x + 7 have 3×3 centres that do not all show one
 * thing (1 ≤ x, x + 9 ≤ w): a bit each, from eight compares of four ids at
 * once per half.  About 97% of a frame of the hand is pixels with none, so
 * those are passed over eight at a time. */
static MOP_ALWAYS_INLINE unsigned mixed8(const int32_t *up, const int32_t *mid, const int32_t *dn, int32_t x)
{
    unsigned bits = 0;
    for (int half = 0; half < 2; ++half, x += 4) {
        const __m128i c = _mm_loadu_si128((const __m128i *)(mid + x));
        __m128i eq = _mm_and_si128(_mm_cmpeq_epi32(c, _mm_loadu_si128((const __m128i *)(mid + x - 1))),
                                   _mm_cmpeq_epi32(c, _mm_loadu_si128((const __m128i *)(mid + x + 1))));
        const int32_t *rows[2] = {up, dn};
        for (int k = 0; k < 2; ++k) {
            const int32_t *r = rows[k];
            eq = _mm_and_si128(eq, _mm_cmpeq_epi32(c, _mm_loadu_si128((const __m128i *)(r + x - 1))));
            eq = _mm_and_si128(eq, _mm_cmpeq_epi32(c, _mm_loadu_si128((const __m128i *)(r + x))));
            eq = _mm_and_si128(eq, _mm_cmpeq_epi32(c, _mm_loadu_si128((const __m128i *)(r + x + 1))));
        }
        bits |= (unsigned)(~_mm_movemask_ps(_mm_castsi128_ps(eq)) & 0xF) << (4 * half);
    }
    return bits;
}
#endif

/* Stage 5: every pixel whose neighbourhood shows more than one polygon, or
 * a polygon and the background, remade from their exact areas. */
static void antialias(const target_t *t, const mop_mesh *mesh, const mop_view *view, const layout_t *L)
{
    const int32_t w = t->width;
    const size_t row_bytes = 3 * (size_t)w;
    memset(L->aa_ready, 0, (size_t)mesh->n_polys);
    aa_ring_t cache[AA_CACHE];
    for (int k = 0; k < AA_CACHE; ++k) cache[k].poly = -1;
    uint8_t *saved[2] = {L->aa_rows, L->aa_rows + row_bytes};
    for (int32_t row = 0; row < t->height; ++row) {
        uint8_t *rgb = t->rgb + (size_t)row * (size_t)t->stride * 3;
        const uint8_t *above = saved[(row + 1) & 1];
        uint8_t *here = saved[row & 1];
        memcpy(here, rgb, row_bytes);
#if MOP_SSE2
        const int32_t *mid = t->ids + (size_t)row * (size_t)t->stride;
        const int32_t *up = row > 0 ? mid - t->stride : mid;
        const int32_t *dn = row + 1 < t->height ? mid + t->stride : mid;
        int32_t x = 0;
        if (w >= 10) {
            if (mixed_at(up, mid, dn, 0, w)) antialias_pixel(t, mesh, view, L, cache, 0, row, above, here);
            for (x = 1; x + 9 <= w; x += 8) {
                unsigned bits = mixed8(up, mid, dn, x);
                for (int i = 0; bits; ++i, bits >>= 1)
                    if (bits & 1) antialias_pixel(t, mesh, view, L, cache, x + i, row, above, here);
            }
        }
        for (; x < w; ++x)
            if (mixed_at(up, mid, dn, x, w)) antialias_pixel(t, mesh, view, L, cache, x, row, above, here);
#else
        antialias_mask(t, row, L->aa_across, L->aa_down);
        const uint8_t *across = L->aa_across, *down = L->aa_down;
        for (int32_t x = 0; x < w; ++x) {
            int need = across[x] | down[x];
            if (x > 0) need |= across[x - 1] | down[x - 1];
            if (x + 1 < w) need |= down[x + 1];
            if (need) antialias_pixel(t, mesh, view, L, cache, x, row, above, here);
        }
#endif
    }
}
