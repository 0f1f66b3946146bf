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
#define AA_CACHE 256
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

/* Polygon p's ring made into the kept ring r (with its depth plane, the
 * first time in the frame). */
static void make_ring(const target_t *t, const mop_mesh *mesh, const mop_view *view, const layout_t *L,
                      aa_ring_t *r, int32_t p)
{
    corner_t *ring = NULL;
    int m = screen_ring(mesh, view, L, p, (double)t->width, (double)t->height, &ring);
    if (m > 0) aa_ring_make(r, ring, m); else r->n = 0;
    r->poly = p;
    if (!L->aa_ready[p]) {
        L->aa_plane[p] = m > 0 ? depth_plane(ring, m) : (aa_plane_t){0.0, 0.0, 0.0};
        L->aa_ready[p] = 1;
    }
}

/* Polygon p's ring in the table of kept rings, made when it is not there
 * (once a frame for nearly every polygon: a pixel's are its neighbours'). */
static MOP_ALWAYS_INLINE aa_ring_t *kept_ring(const target_t *t, const mop_mesh *mesh, const mop_view *view,
                                              const layout_t *L, aa_ring_t *cache, int32_t p)
{
    aa_ring_t *r = &cache[p & (AA_CACHE - 1)];
    if (r->poly != p) make_ring(t, mesh, view, L, r, p);
    return r;
}

/* Polygon p's share of the pixel whose top-left corner is (px, py). */
static double fragment_area(const target_t *t, const mop_mesh *mesh, const mop_view *view, const layout_t *L,
                            aa_ring_t *cache, int32_t p, double px, double py)
{
    const aa_ring_t *r = kept_ring(t, mesh, view, L, cache, p);
    if (r->n >= 0) return cached_coverage(r, px, py);
    corner_t *ring = NULL;
    int m = screen_ring(mesh, view, L, p, (double)t->width, (double)t->height, &ring);
    return m > 0 ? ring_coverage(ring, m, px, py) : 0.0;
}

/* One polygon seen near the pixel: its depth at the pixel centre, the
 * colour it was painted with nearest the pixel. */
typedef struct {
    double z;
    const uint8_t *color;
    int32_t poly;
} fragment_t;

/* The 3×3 centres, the pixel's own first, then its four sides, then its
 * corners: the first centre found showing a polygon gives its colour. */
static const int NEIGHBOUR[9][2] = {{0, 0}, {-1, 0}, {1, 0}, {0, -1}, {0, 1}, {-1, -1}, {1, -1}, {-1, 1}, {1, 1}};

/* Pixel (x, row) remade from the polygons visible at its 3×3 centres, into
 * out: t->rgb is still the scan's picture around it (antialias() writes the
 * remade pixels back only when no other pixel will read them). */
static void antialias_pixel(const target_t *t, const mop_mesh *mesh, const mop_view *view, const layout_t *L,
                            aa_ring_t *cache, int32_t x, int32_t row, uint8_t *out)
{
    fragment_t frag[9];
    int n = 0, background = 0;
    int32_t last = -2;        /* the id just looked at: most of the nine are one polygon's */
    /* Away from the picture's border (nearly every pixel) all nine are there. */
    const int inside = x > 0 && x + 1 < t->width && row > 0 && row + 1 < t->height;
    for (int k = 0; k < 9; ++k) {
        int32_t nx = x + NEIGHBOUR[k][0], ny = row + NEIGHBOUR[k][1];
        if (!inside && (nx < 0 || nx >= t->width || ny < 0 || ny >= t->height)) continue;
        int32_t id = t->ids[(size_t)ny * (size_t)t->stride + (size_t)nx];
        if (id == last) continue;
        last = id;
        if (id < 0) { background = 1; continue; }
        int seen = 0;
        for (int j = 0; j < n; ++j) seen |= frag[j].poly == id;
        if (seen) continue;
        frag[n].poly = id;
        frag[n].color = t->rgb + ((size_t)ny * (size_t)t->stride + (size_t)nx) * 3;
        n++;
    }
    double px = (double)x, py = (double)row;
    for (int j = 0; j < n; ++j) {
        int32_t p = frag[j].poly;
        if (!L->aa_ready[p]) kept_ring(t, mesh, view, L, cache, p);
        const aa_plane_t *q = &L->aa_plane[p];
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
    /* The areas in that order, each only when the nearer ones leave some of
     * the pixel: a polygon that covers it all hides the rest. */
    double left = 1.0, sum[3] = {0.0, 0.0, 0.0};
    for (int j = 0; j < n && left > 0.0; ++j) {
        double area = fragment_area(t, mesh, view, L, cache, frag[j].poly, px, py);
        double v = area < left ? area : left;
        if (!(v > 0.0)) continue;
        left -= v;
        for (int c = 0; c < 3; ++c) sum[c] += v * frag[j].color[c];
    }
    double taken = 1.0 - left;
    if (background) {
        for (int c = 0; c < 3; ++c) sum[c] += left * t->bg[c];
    } else if (taken > 0.0) {
        for (int c = 0; c < 3; ++c) sum[c] /= taken;
    } else {
        memcpy(out, t->rgb + ((size_t)row * (size_t)t->stride + (size_t)x) * 3, 3);   /* as it was */
        return;
    }
    for (int c = 0; c < 3; ++c) out[c] = (uint8_t)((sum[c] < 255.0 ? sum[c] : 255.0) + 0.5);
}

/* ---------------------------------------------------------------- which pixels to remake */

/* Two polygons seen at neighbouring centres *join* when, in SMOOTH, they
 * share a corner point and have the same colour: the scan's Gouraud colour
 * is then continuous from one to the other (both interpolate the same
 * corner colours along a shared edge), so the pixel's mean over its square
 * is its colour at the centre, less a second-order term where the slopes
 * differ, and the scan's picture there is kept.  Everything else — the
 * background, another colour, polygons that meet at no point (an outline
 * over what lies behind it), FLAT, whose facets differ — is remade.  A
 * subdivided surface is nearly all such joins: at level 2 of the hand two
 * thirds of its pixels have centres on two or more faces, and only those
 * along outlines need their areas (docs/renderer.md, "Anti-aliased edges").
 *
 * A frame asks about the same pairs over and over (every pixel along a
 * seam), so answers are kept in a small table by the pair; one not there
 * is a few vector compares for the triangles and quadrilaterals of nearly
 * every mesh (~5,200 distinct pairs a frame at level 2 of the hand, each
 * met four times). */
#define AA_MEMO 512
typedef struct {
    const mop_mesh *mesh;
    int smooth;
    uint64_t key[AA_MEMO];
    uint8_t apart[AA_MEMO];
} aa_joins_t;

#if MOP_SSE2
/* Polygon p's 3 or 4 corner points in the four lanes (a triangle's first
 * repeated in the last, which changes no answer of share_a_point). */
static MOP_ALWAYS_INLINE __m128i corner_lanes(const mop_mesh *mesh, int32_t s, int32_t n)
{
    const int32_t *v = mesh->poly_vertices + s;
    if (n == 4) return _mm_loadu_si128((const __m128i *)v);
    return _mm_setr_epi32(v[0], v[1], v[2], v[0]);
}
#endif

static MOP_ALWAYS_INLINE int share_a_point(const mop_mesh *mesh, int32_t a, int32_t b)
{
    int32_t sa = mesh->poly_start[a], sb = mesh->poly_start[b];
    int32_t na = mesh->poly_start[a + 1] - sa, nb = mesh->poly_start[b + 1] - sb;
#if MOP_SSE2
    if (na >= 3 && na <= 4 && nb >= 3 && nb <= 4) {
        __m128i u = corner_lanes(mesh, sa, na), v = corner_lanes(mesh, sb, nb);
        __m128i eq = _mm_or_si128(_mm_or_si128(_mm_cmpeq_epi32(u, _mm_shuffle_epi32(v, 0x00)),
                                               _mm_cmpeq_epi32(u, _mm_shuffle_epi32(v, 0x55))),
                                  _mm_or_si128(_mm_cmpeq_epi32(u, _mm_shuffle_epi32(v, 0xAA)),
                                               _mm_cmpeq_epi32(u, _mm_shuffle_epi32(v, 0xFF))));
        return _mm_movemask_epi8(eq) != 0;
    }
#endif
    const int32_t *va = mesh->poly_vertices + sa, *vb = mesh->poly_vertices + sb;
    for (int32_t i = 0; i < na; ++i)
        for (int32_t j = 0; j < nb; ++j)
            if (va[i] == vb[j]) return 1;
    return 0;
}

/* apart() of a pair not in the table: worked out, and kept in `slot`. */
static int apart_new(aa_joins_t *J, int32_t lo, int32_t hi, uint64_t key, size_t slot)
{
    const double *ca = J->mesh->poly_colors + 3 * (size_t)lo, *cb = J->mesh->poly_colors + 3 * (size_t)hi;
    int far = !(ca[0] == cb[0] && ca[1] == cb[1] && ca[2] == cb[2]) || !share_a_point(J->mesh, lo, hi);
    J->key[slot] = key;
    J->apart[slot] = (uint8_t)far;
    return far;
}

/* Whether the ids a ≠ b, seen at neighbouring centres, do not join. */
static MOP_ALWAYS_INLINE int apart(aa_joins_t *J, int32_t a, int32_t b)
{
    if ((a | b) < 0 || !J->smooth) return 1;   /* −1 is the background */
    int32_t lo = a < b ? a : b, hi = a < b ? b : a;
    uint64_t key = (uint64_t)(uint32_t)lo << 32 | (uint32_t)hi;
    size_t slot = (size_t)((key * 0x9E3779B97F4A7C15ull) >> 55) & (AA_MEMO - 1);
    return J->key[slot] == key ? J->apart[slot] : apart_new(J, lo, hi, key, slot);
}

/* bits[x] = 1 where the ids u[x] and v[x] differ and do not join, for x in
 * [x, n), n ≤ the row's width; the row of bits was cleared.  u and v are
 * two rows (the pairs one above the other) or a row and itself one on (the
 * pairs side by side).  Most pairs are equal (~97% in a frame of the hand):
 * with SSE2 four are compared at once, and only those that differ are
 * looked at one by one. */
static void apart_bits(aa_joins_t *J, const int32_t *u, const int32_t *v, int32_t x, int32_t n, uint64_t *bits)
{
#if MOP_SSE2
    /* Sixteen pairs a step, one branch for the lot: runs of one id are long. */
    for (; x + 16 <= n; x += 16) {
        unsigned same = 0;
        for (int q = 0; q < 4; ++q) {
            __m128i eq = _mm_cmpeq_epi32(_mm_loadu_si128((const __m128i *)(u + x + 4 * q)),
                                         _mm_loadu_si128((const __m128i *)(v + x + 4 * q)));
            same |= (unsigned)_mm_movemask_ps(_mm_castsi128_ps(eq)) << (4 * q);
        }
        if (same == 0xFFFF) continue;
        for (unsigned differ = ~same & 0xFFFF; differ; differ &= differ - 1) {
            int32_t i = x + __builtin_ctz(differ);
            if (apart(J, u[i], v[i])) bits[i >> 6] |= 1ull << (i & 63);
        }
    }
#endif
    for (; x < n; ++x)
        if (u[x] != v[x] && apart(J, u[x], v[x])) bits[x >> 6] |= 1ull << (x & 63);
}

/* The pairs side by side of a row of ids whose columns [extent[0],
 * extent[1]) are not background: only those with a column there differ. */
static void across_bits(aa_joins_t *J, const int32_t *ids, const int32_t *extent, int32_t w, uint64_t *bits)
{
    if (extent[0] == extent[1]) return;
    int32_t first = extent[0] > 0 ? extent[0] - 1 : 0, last = extent[1] < w ? extent[1] : w - 1;
    apart_bits(J, ids, ids + 1, first, last, bits);
}

/* Row `row`'s remade pixels (the bits of need) from `made` into the picture. */
static void write_back(const target_t *t, int32_t row, const uint64_t *need, const uint8_t *made, size_t words)
{
    uint8_t *rgb = t->rgb + (size_t)row * (size_t)t->stride * 3;
    for (size_t k = 0; k < words; ++k)
        for (uint64_t bits = need[k]; bits; bits &= bits - 1) {
            size_t x = k * 64 + (size_t)__builtin_ctzll(bits);
            memcpy(rgb + 3 * x, made + 3 * x, 3);
        }
}

/* The background ids the search below reads where the scan wrote none
 * (t->ids_margins 0: the anti-aliasing's own id buffer, whose rows carry
 * ids only within their painted columns, extent[2r] to extent[2r + 1]).
 * The pairs it tests reach one column past a row's painted ones and its
 * rows above and below; a remade pixel is at most one column past those
 * and reads its neighbours, one more row and column out.  So row r needs
 * ids from two columns before the first painted column of rows r − 2 to
 * r + 2 to two after their last: marking those few costs a fraction of
 * writing the whole picture's. */
static void mark_margins(const target_t *t, const int32_t *extent)
{
    const int32_t w = t->width, h = t->height;
    for (int32_t row = 0; row < h; ++row) {
        int32_t lo = w, hi = 0;
        for (int32_t r = row - 2; r <= row + 2; ++r) {
            if (r < 0 || r >= h || extent[2 * r] == extent[2 * r + 1]) continue;
            lo = extent[2 * r] < lo ? extent[2 * r] : lo;
            hi = extent[2 * r + 1] > hi ? extent[2 * r + 1] : hi;
        }
        if (lo >= hi) continue;
        lo = lo > 2 ? lo - 2 : 0;
        hi = hi + 2 < w ? hi + 2 : w;
        int32_t *ids = t->ids + (size_t)row * (size_t)t->stride;
        int32_t first = extent[2 * row], last = extent[2 * row + 1];
        if (first == last) {        /* a row of background */
            fill_ids(ids + lo, hi - lo, -1);
            continue;
        }
        /* The row's own painted columns lie within [lo, hi). */
        fill_ids(ids + lo, first - lo, -1);
        fill_ids(ids + last, hi - last, -1);
    }
}

/* Stage 5: every pixel whose 3×3 centres show things that do not join —
 * a polygon and the background, polygons of different colours, an outline
 * over what lies behind it — remade from their exact areas.  The pairs of
 * neighbouring centres are tested once each, as rows of bits: side by side
 * for rows row − 1, row and row + 1 (across), one above the other between
 * row − 1 and row, and row and row + 1 (down); pixel x is remade when a pair
 * among its nine centres is apart, one of across[x − 1], across[x] in the
 * three rows or down[x − 1], down[x], down[x + 1] in the two (centres
 * outside the picture are not looked at).  A remade pixel reads the scan's
 * colours around it, so row r's are written back once row r + 1 is made. */
static void antialias(const target_t *t, const mop_mesh *mesh, const mop_view *view, const layout_t *L)
{
    const int32_t w = t->width, h = t->height;
    const size_t row_bytes = 3 * (size_t)w, words = L->aa_words, used = ((size_t)w + 63) / 64;
    memset(L->aa_ready, 0, (size_t)mesh->n_polys);
    aa_ring_t cache[AA_CACHE];
    for (int k = 0; k < AA_CACHE; ++k) cache[k].poly = -1;
    aa_joins_t *J = &(aa_joins_t){.mesh = mesh, .smooth = view->shading == MOP_SMOOTH};
    memset(J->key, 0xFF, sizeof J->key);      /* no pair of ids ≥ −1 makes this key */
    uint64_t *across[3] = {L->aa_bits, L->aa_bits + words, L->aa_bits + 2 * words};
    uint64_t *down[2] = {L->aa_bits + 3 * words, L->aa_bits + 4 * words};
    uint64_t *need[2] = {L->aa_bits + 5 * words, L->aa_bits + 6 * words};
    uint8_t *made[2] = {L->aa_rows, L->aa_rows + row_bytes};
    if (!t->ids_margins) mark_margins(t, L->extent);
    const int32_t *ids = t->ids;
    const size_t stride = (size_t)t->stride;
    /* Before row 0: no row above it (across[0], down[0] empty), row 0's pairs across. */
    memset(L->aa_bits, 0, AA_BIT_ROWS * words * sizeof(uint64_t));
    across_bits(J, ids, L->extent, w, across[1]);
    for (int32_t row = 0; row < h; ++row) {
        /* across: rows row − 1, row, row + 1; down: row − 1 to row, row to row + 1. */
        memset(across[2], 0, words * sizeof(uint64_t));
        memset(down[1], 0, words * sizeof(uint64_t));
        if (row + 1 < h) {
            const int32_t *next = ids + (size_t)(row + 1) * stride, *e = L->extent + 2 * (size_t)row;
            across_bits(J, next, e + 2, w, across[2]);
            /* Two rows differ only where one of them is not background. */
            int32_t lo = e[0] == e[1] ? e[2] : e[2] == e[3] ? e[0] : e[0] < e[2] ? e[0] : e[2];
            int32_t hi = e[1] > e[3] ? e[1] : e[3];
            if (lo < hi) apart_bits(J, ids + (size_t)row * stride, next, lo, hi, down[1]);
        }
        uint64_t *mine = need[row & 1];
        uint8_t *out = made[row & 1];
        uint64_t carry_h = 0, carry_v = 0;
        for (size_t k = 0; k < used; ++k) {
            uint64_t H = across[0][k] | across[1][k] | across[2][k];
            uint64_t V = down[0][k] | down[1][k];
            uint64_t V_next = down[0][k + 1] | down[1][k + 1];
            /* Bit x from x − 1 (the carries from the word before) and from x + 1. */
            uint64_t bits = H | H << 1 | carry_h | V | V << 1 | carry_v | V >> 1 | V_next << 63;
            carry_h = H >> 63;
            carry_v = V >> 63;
            if ((k + 1) * 64 > (size_t)w) bits &= (1ull << (size_t)w % 64) - 1;   /* the last, partial word */
            mine[k] = bits;
            for (; bits; bits &= bits - 1) {
                int32_t x = (int32_t)(k * 64) + __builtin_ctzll(bits);
                antialias_pixel(t, mesh, view, L, cache, x, row, out + 3 * (size_t)x);
            }
        }
        if (row > 0) write_back(t, row - 1, need[(row + 1) & 1], made[(row + 1) & 1], used);
        uint64_t *spare = across[0];
        across[0] = across[1]; across[1] = across[2]; across[2] = spare;
        spare = down[0];
        down[0] = down[1]; down[1] = spare;
    }
    if (h > 0) write_back(t, h - 1, need[(h - 1) & 1], made[(h - 1) & 1], used);
}
