/* raster_edge_table.c — part of raster.c (included by it, one translation
 * unit): stage 2, every polygon into the edge table.  Clipping, the tests
 * of a ring's shape (is it y-monotone, has it an area rounding cannot
 * tip), the edge records, then the pass over the polygons (and the second
 * one over the few that are not y-monotone). */

#include "raster_internal.h"

/* ---------------------------------------------------------------- clipping */

enum { PLANE_NEAR, PLANE_LEFT, PLANE_RIGHT, PLANE_TOP, PLANE_BOTTOM };

/* Signed distance of a corner from a clip plane: ≥ 0 inside. */
static double plane_distance(const corner_t *c, int plane, double width, double height)
{
    switch (plane) {
    case PLANE_NEAR: return c->z + c->w;
    case PLANE_LEFT: return c->x + GUARD;
    case PLANE_RIGHT: return width + GUARD - c->x;
    case PLANE_TOP: return c->y + GUARD;
    default: return height + GUARD - c->y;
    }
}

/* The point where the edge from inside corner a to outside corner b meets
 * the plane; always from the inside end, so a shared edge clips identically
 * in both of its polygons. */
static corner_t intersect(const corner_t *a, double da, const corner_t *b, double db, int plane,
                          double width, double height)
{
    double t = da / (da - db);
    double s = 1.0 - t;
    corner_t c = {s * a->x + t * b->x, s * a->y + t * b->y, s * a->z + t * b->z, s * a->w + t * b->w,
                  s * a->r + t * b->r, s * a->g + t * b->g, s * a->b + t * b->b, 0};
    switch (plane) {
    case PLANE_LEFT: c.x = -GUARD; break;
    case PLANE_RIGHT: c.x = width + GUARD; break;
    case PLANE_TOP: c.y = -GUARD; break;
    case PLANE_BOTTOM: c.y = height + GUARD; break;
    default: break;
    }
    return c;
}

/* Sutherland–Hodgman against one plane; returns the new corner count, or −1
 * if it would not fit in cap (which the CLIP_GROWTH bound rules out). */
static int clip_ring(const corner_t *in, int n, corner_t *out, size_t cap, int plane,
                     double width, double height)
{
    int m = 0;
    if (n == 0) return 0;
    const corner_t *prev = &in[n - 1];
    double dprev = plane_distance(prev, plane, width, height);
    for (int k = 0; k < n; ++k) {
        const corner_t *cur = &in[k];
        double dcur = plane_distance(cur, plane, width, height);
        if ((dcur >= 0.0) != (dprev >= 0.0)) {
            if ((size_t)m >= cap) return -1;
            out[m++] = dcur >= 0.0 ? intersect(cur, dcur, prev, dprev, plane, width, height)
                                   : intersect(prev, dprev, cur, dcur, plane, width, height);
        }
        if (dcur >= 0.0) {
            if ((size_t)m >= cap) return -1;
            out[m++] = *cur;
        }
        prev = cur;
        dprev = dcur;
    }
    return m;
}

/* ---------------------------------------------------------------- the shape of a ring */

/* A polygon's ring of screen positions: its corners after clipping, or
 * before it the points vertex[index[k]].  The shape tests are written once
 * for both; `clipped` is a constant at every call, so each inlines into
 * code for one kind. */
typedef struct {
    const corner_t *corner;
    const vertex_t *vertex;
    const int32_t *index;
    int clipped;
} ring_t;

static MOP_ALWAYS_INLINE double ring_x(ring_t r, int k) { return r.clipped ? r.corner[k].x : r.vertex[r.index[k]].sx; }
static MOP_ALWAYS_INLINE double ring_y(ring_t r, int k) { return r.clipped ? r.corner[k].y : r.vertex[r.index[k]].sy; }

/* Whether the ring is y-monotone: its y rises and falls (ignoring flat
 * steps) at most once each way around it. */
static MOP_ALWAYS_INLINE int monotone(ring_t r, int n)
{
    int first = 0, prev = 0, changes = 0;
    if (n <= 3) return 1; /* a triangle always is */
    for (int k = 0; k < n; ++k) {
        double d = ring_y(r, k + 1 < n ? k + 1 : 0) - ring_y(r, k);
        int sign = (d > 0.0) - (d < 0.0);
        if (sign == 0) continue;
        if (first == 0) first = sign;
        else if (sign != prev && ++changes > 2) return 0;
        prev = sign;
    }
    if (first != 0 && prev != first) changes++;
    return changes <= 2;
}

static int monotone_ring(const corner_t *ring, int n)
{
    const ring_t r = {ring, NULL, NULL, 1};
    return monotone(r, n);
}

static int monotone_points(const vertex_t *vertex, const int32_t *index, int n)
{
    const ring_t r = {NULL, vertex, index, 0};
    return monotone(r, n);
}

/* Whether a ring has an area that rounding
 * cannot make or unmake: Σ|2A| > E·(2⁻²⁴·E + 2⁻⁴⁰·S), the sum over the fan
 * triangles from its first corner (so a twisted quad, whose signed area may
 * cancel, still counts; the sum is 0 only when every corner lies on one
 * line through the first), E the larger side of
 * its bounding box, S = max(1, its largest |coordinate|).  The second term
 * is far above what rounding the projection can give a polygon that is flat
 * on the screen (about E·S·2⁻⁵⁰), and the first drops only polygons thinner
 * than one part in 16 million of their length, which cannot cover a pixel
 * centre except by exact alignment; so a zero-area polygon and a copy
 * nudged by rounding (or by 1e−12) both cover nothing, on every CPU. */
static MOP_ALWAYS_INLINE int resolvable(ring_t r, int n)
{
    double x0 = ring_x(r, 0), y0 = ring_y(r, 0), twice = 0.0;
    double xlo = x0, xhi = x0, ylo = y0, yhi = y0;
    for (int k = 1; k < n; ++k) {
        double x = ring_x(r, k), y = ring_y(r, k);
        xlo = x < xlo ? x : xlo; xhi = x > xhi ? x : xhi;
        ylo = y < ylo ? y : ylo; yhi = y > yhi ? y : yhi;
        if (k + 1 < n) twice += fabs((x - x0) * (ring_y(r, k + 1) - y0) - (ring_x(r, k + 1) - x0) * (y - y0));
    }
    double extent = xhi - xlo > yhi - ylo ? xhi - xlo : yhi - ylo;
    /* Selects, not fmax(), which is a library call: the coordinates are
     * finite (unclipped points are not BAD; a clipped ring is checked). */
    double ax = fabs(xlo) > fabs(xhi) ? fabs(xlo) : fabs(xhi), ay = fabs(ylo) > fabs(yhi) ? fabs(ylo) : fabs(yhi);
    double size = ax > ay ? ax : ay;
    size = size > 1.0 ? size : 1.0;
    return twice > extent * (0x1p-24 * extent + 0x1p-40 * size);
}

static int resolvable_ring(const corner_t *ring, int n)
{
    const ring_t r = {ring, NULL, NULL, 1};
    return resolvable(r, n);
}

static int resolvable_points(const vertex_t *vertex, const int32_t *index, int n)
{
    const ring_t r = {NULL, vertex, index, 0};
    return resolvable(r, n);
}

static int all_finite(const corner_t *ring, int n)
{
    for (int k = 0; k < n; ++k)
        if (!(isfinite(ring[k].x) && isfinite(ring[k].y) && isfinite(ring[k].z))) return 0;
    return 1;
}

/* ---------------------------------------------------------------- edges */

/* The rows [*first, *last) whose centres edge a–b crosses, within the
 * image: [ceil(y_top − ½), ceil(y_bottom − ½)) (top-left rule); 0 when none. */
static MOP_ALWAYS_INLINE int edge_rows(double ya, double yb, int32_t height, int32_t *first, int32_t *last)
{
    if (ya == yb) return 0;
    double f = ceil_bounded((ya < yb ? ya : yb) - 0.5);
    double l = ceil_bounded((ya < yb ? yb : ya) - 0.5);
    if (f < 0.0) f = 0.0;
    if (l > (double)height) l = (double)height;
    if (!(f < l)) return 0;
    *first = (int32_t)f;
    *last = (int32_t)l;
    return 1;
}

/* The record of edge a–b of polygon `poly`, which crosses the row centres
 * before row `last`: taken from its top end, so that both polygons of a
 * shared edge make the same record. */
static MOP_ALWAYS_INLINE void make_edge(edge_t *e, const corner_t *a, const corner_t *b, int32_t poly, int32_t last)
{
    const corner_t *top = a->y < b->y ? a : b;
    const corner_t *bot = a->y < b->y ? b : a;
    double dy = bot->y - top->y;
    e->x0 = top->x;
    e->y0 = top->y;
    e->z0 = top->z;
    e->c0[0] = top->r;
    e->c0[1] = top->g;
    e->c0[2] = top->b;
#if MOP_SSE2
    /* The five quotients two at a time (the same quotients). */
    const __m128d d = _mm_set1_pd(dy);
    const __m128d xz = _mm_div_pd(_mm_setr_pd(bot->x - top->x, bot->z - top->z), d);
    const __m128d rg = _mm_div_pd(_mm_setr_pd(bot->r - top->r, bot->g - top->g), d);
    _mm_storel_pd(&e->dxdy, xz);
    _mm_storeh_pd(&e->dzdy, xz);
    _mm_storeu_pd(e->dcdy, rg);
    e->dcdy[2] = (bot->b - top->b) / dy;
#else
    e->dxdy = (bot->x - top->x) / dy;
    e->dzdy = (bot->z - top->z) / dy;
    e->dcdy[0] = (bot->r - top->r) / dy;
    e->dcdy[1] = (bot->g - top->g) / dy;
    e->dcdy[2] = (bot->b - top->b) / dy;
#endif
    e->poly = poly;
    e->row_end = last;
}

/* Records the edge a–b of polygon `poly` if it crosses a row centre of the
 * image.  A row's slice is filled from its end, so it lists its edges in
 * the reverse of the order they were made: the order the rows' linked
 * lists had, which decides ties in x. */
static int add_edge(edge_table_t *T, const corner_t *a, const corner_t *b, int32_t poly)
{
    int32_t row, last;
    if (!edge_rows(a->y, b->y, T->height, &row, &last)) return 1;
    if (T->counting) {
        if (T->count + T->mono_edges >= T->cap) return 0; /* keeps the counts in range, too */
        T->count++;
        T->start[row + 1]++;
        return 1;
    }
    if (T->fill[row] <= T->start[row]) return 0; /* more than counted: cannot happen */
    make_edge(&T->edge[--T->fill[row]], a, b, poly, last);
    return 1;
}

static int add_ring(edge_table_t *T, const corner_t *ring, int n, int32_t poly)
{
    for (int k = 0; k < n; ++k)
        if (!add_edge(T, &ring[k], &ring[k + 1 < n ? k + 1 : 0], poly)) return 0;
    return 1;
}

/* One chain of a monotone ring: its edges from the top corner kmin, going
 * forward (or backward) round the ring until y turns up, those that cross
 * row centres made into the table after the monotone polygons' edges made
 * so far.  unclipped: as for add_mono(). */
static MOP_ALWAYS_INLINE int add_chain(edge_table_t *T, const corner_t *ring, int n, int kmin, int forward,
                                       int32_t poly, int unclipped)
{
    int k = kmin;
    for (int step = 0; step < n; ++step) {
        int o = forward ? (k + 1 < n ? k + 1 : 0) : (k > 0 ? k - 1 : n - 1);
        if (ring[o].y < ring[k].y) break;
        int32_t row, last;
        int has;
        if (unclipped) {
            int32_t ra = ring[k].row, rb = ring[o].row;
            has = ra != rb;
            last = ra < rb ? rb : ra;
        } else {
            has = edge_rows(ring[k].y, ring[o].y, T->height, &row, &last);
        }
        if (has) {
            /* The other polygons' edges counted so far keep their room. */
            if (T->mono_edges + T->count >= T->cap) return 0;
            make_edge(&T->edge[T->mono_edges++], &ring[k], &ring[o], poly, last);
        }
        k = o;
    }
    return 1;
}

/* A monotone ring (after clipping) as one record, in polygon order, and its
 * two chains.  unclipped: the corners' rows are their points' rows, which
 * give each edge's rows without a ceil. */
static int add_mono(edge_table_t *T, const corner_t *ring, int n, int32_t poly, int unclipped)
{
    int kmin = 0;
    double ymin = ring[0].y, ymax = ring[0].y;
    for (int k = 1; k < n; ++k) {
        if (ring[k].y < ymin) { ymin = ring[k].y; kmin = k; }
        if (ring[k].y > ymax) ymax = ring[k].y;
    }
    double f = ceil_bounded(ymin - 0.5), l = ceil_bounded(ymax - 0.5);
    if (f < 0.0) f = 0.0;
    if (l > (double)T->height) l = (double)T->height;
    if (!(f < l)) return 1;
    int32_t first = (int32_t)f;
    mono_t *m = &T->mono_made[T->n_mono++];   /* at most one a polygon: n_polys of room */
    T->mono_start[first + 1]++;
    m->edge = (int32_t)T->mono_edges;
    m->row_first = first;
    m->row_last = (int32_t)l;
    if (!add_chain(T, ring, n, kmin, 1, poly, unclipped)) return 0;
    m->na = (int32_t)T->mono_edges - m->edge;
    return add_chain(T, ring, n, kmin, 0, poly, unclipped);
}

/* ---------------------------------------------------------------- polygons */

/* The first pass for a polygon that needs no clipping and is not
 * y-monotone: its edges counted by the row they start on.  Its edges join
 * the corners' screen positions, and ceil is monotonic, so an edge's rows
 * run from the smaller of its ends' rows to the larger, exactly as
 * edge_rows() finds them (equal rows, horizontal edges included: none).
 * Counted without a branch on whether the edge has rows.  0: no room. */
static int count_unclipped(edge_table_t *T, const vertex_t *vertex, const int32_t *index, int n)
{
    if (T->cap - T->count - T->mono_edges < (size_t)n) return 0;
    int32_t prev = vertex[index[n - 1]].row;
    for (int k = 0; k < n; ++k) {
        int32_t cur = vertex[index[k]].row;
        int32_t lo = cur < prev ? cur : prev, hi = cur < prev ? prev : cur;
        int has = lo < hi;
        T->count += (size_t)has;
        T->start[lo + 1] += has;   /* lo ≤ height: start has height + 2 entries */
        prev = cur;
    }
    return 1;
}

/* Polygon p's corners with their colours (0..255): in screen space, or in
 * clip space when it crosses the near plane. */
static void polygon_corners(corner_t *ring, const mop_mesh *mesh, const mop_view *view, const vertex_t *vertex,
                            int32_t p, int near)
{
    int32_t s = mesh->poly_start[p], e = mesh->poly_start[p + 1];
    /* Read once: the stores into the ring might alias the view's, the
     * mesh's and the colour's numbers. */
    const int32_t *index = mesh->poly_vertices + s;
    const double *color = mesh->poly_colors + 3 * (size_t)p;
    const double red = color[0], green = color[1], blue = color[2];
    const int flat_shaded = view->shading == MOP_FLAT;
    double flat = flat_shaded ? lit_polygon(view, mesh, s, e) : 0.0;
#if MOP_SSE2
    /* clamp01() as MAXPD with 0 first (it gives its second operand, 0, for
     * a NaN), then MINPD with 1: the same numbers, red and green at once. */
    const __m128d rg = _mm_setr_pd(red, green), zero = _mm_setzero_pd(), one = _mm_set1_pd(1.0);
    const __m128d full = _mm_set1_pd(255.0);
#endif
    for (int k = 0; k < e - s; ++k) {
        const vertex_t *v = &vertex[index[k]];
        double light = flat_shaded ? flat : v->light;
        corner_t *c = &ring[k];
        if (near) {
            c->x = v->cx; c->y = v->cy; c->z = v->cz; c->w = v->cw;
        } else {
            c->x = v->sx; c->y = v->sy; c->z = v->sz; c->w = 1.0;
            c->row = v->row;
        }
#if MOP_SSE2
        __m128d lit_rg = _mm_mul_pd(_mm_set1_pd(light), rg);
        lit_rg = _mm_mul_pd(full, _mm_min_pd(_mm_max_pd(lit_rg, zero), one));
        _mm_storel_pd(&c->r, lit_rg);
        _mm_storeh_pd(&c->g, lit_rg);
#else
        c->r = 255.0 * clamp01(light * red);
        c->g = 255.0 * clamp01(light * green);
#endif
        c->b = 255.0 * clamp01(light * blue);
    }
}

/* The ring of n corners at L->ring_a (outcodes OR-ed in `any`) clipped to
 * the near plane and divided through, then clipped to the guard band when
 * its screen coordinates are absurd.  Returns the corner count and sets
 * *ring to the corners; 0 when nothing that can cover a pixel is left;
 * −1 when they would not fit (which CLIP_GROWTH rules out). */
static int clip_polygon(const layout_t *L, corner_t **ring, int n, uint32_t any, double width, double height)
{
    corner_t *r = L->ring_a;
    if (any & OUT_NEAR) {
        n = clip_ring(L->ring_a, n, L->ring_b, L->ring_cap, PLANE_NEAR, width, height);
        if (n < 0) return -1;
        r = L->ring_b;
        int guard = 0;
        for (int k = 0; k < n; ++k) {
            corner_t *c = &r[k];
            if (!(c->w > 0.0)) { n = 0; break; }
            double inv = 1.0 / c->w;
            c->x = (c->x * inv + 1.0) * 0.5 * width;
            c->y = (1.0 - c->y * inv) * 0.5 * height;
            c->z = c->z * inv;
            if (!(c->x >= -GUARD && c->x <= width + GUARD && c->y >= -GUARD && c->y <= height + GUARD))
                guard = 1;
        }
        if (!all_finite(r, n)) return 0;
        if (guard) any |= NEEDS_GUARD;
    }
    if (any & NEEDS_GUARD) {
        corner_t *other = r == L->ring_a ? L->ring_b : L->ring_a;
        for (int plane = PLANE_LEFT; plane <= PLANE_BOTTOM && n > 0; ++plane) {
            n = clip_ring(r, n, other, L->ring_cap, plane, width, height);
            if (n < 0) return -1;
            corner_t *t = r; r = other; other = t;
        }
        if (!all_finite(r, n)) return 0;
    }
    if (n < 3 || !resolvable_ring(r, n)) return 0;
    *ring = r;
    return n;
}

/* The ring of polygon p, which is drawn: its corners (into L->ring_a),
 * clipped when it needs it.  Returns the corner count (0: nothing left
 * that can cover a pixel; −1: no room, which CLIP_GROWTH rules out) and
 * sets *ring to the corners. */
static int drawn_ring(const mop_mesh *mesh, const mop_view *view, const layout_t *L, int32_t p, uint32_t any,
                      int n, corner_t **ring, double width, double height)
{
    *ring = L->ring_a;
    polygon_corners(L->ring_a, mesh, view, L->vertex, p, (any & OUT_NEAR) != 0);
    if (any & (OUT_NEAR | NEEDS_GUARD)) return clip_polygon(L, ring, n, any, width, height);
    return n;
}

/* The first pass of stage 2 over the polygons: the monotone ones made, the
 * others' edges counted and the polygons noted for the second pass. */
static int build_edges(const mop_mesh *mesh, const mop_view *view, const layout_t *L,
                       edge_table_t *T, double width, double height)
{
    const vertex_t *vertex = L->vertex;
    for (int32_t p = 0; p < mesh->n_polys; ++p) {
        int32_t s = mesh->poly_start[p], e = mesh->poly_start[p + 1];
        int n = (int)(e - s);
        if (n < 3) continue;
        /* A back face first: half of a closed surface's faces, skipped
         * without reading their points. */
        if (L->back[p]) continue;
        const int32_t *index = mesh->poly_vertices + s;
        uint32_t all = ~0u, any = 0;
        for (int k = 0; k < n; ++k) {
            uint32_t code = vertex[index[k]].code;
            all &= code;
            any |= code;
        }
        if ((all & OUTSIDE) || (any & BAD)) continue;
        int clipped = (any & (OUT_NEAR | NEEDS_GUARD)) != 0;
        /* Unclipped, the tests see the points; clipped, the ring
         * (clip_polygon).  A quadrilateral's are unrolled: every face of a
         * subdivided surface is one. */
        const ring_t points = {NULL, vertex, index, 0};
        if (!clipped && !(n == 4 ? resolvable(points, 4) : resolvable_points(vertex, index, n))) continue;
        if (!clipped && !(n == 4 ? monotone(points, 4) : monotone_points(vertex, index, n))) {
            if (!count_unclipped(T, vertex, index, n)) return MOP_ERR_WORKSPACE;
            T->deferred[T->n_deferred++] = p;
            continue;
        }
        corner_t *ring;
        n = drawn_ring(mesh, view, L, p, any, n, &ring, width, height);
        if (n < 0) return MOP_ERR_WORKSPACE;
        if (n == 0) continue;
        if (!clipped || monotone_ring(ring, n)) {
            if (!add_mono(T, ring, n, p, !clipped)) return MOP_ERR_WORKSPACE;
        } else {
            if (!add_ring(T, ring, n, p)) return MOP_ERR_WORKSPACE;
            T->deferred[T->n_deferred++] = p;
        }
    }
    return MOP_OK;
}

/* The second pass: the edges of the polygons that are not monotone, into
 * their rows' slices, in polygon order as they were counted. */
static int fill_deferred(const mop_mesh *mesh, const mop_view *view, const layout_t *L, edge_table_t *T,
                         double width, double height)
{
    for (int32_t d = 0; d < T->n_deferred; ++d) {
        int32_t p = T->deferred[d];
        int32_t s = mesh->poly_start[p];
        int n = (int)(mesh->poly_start[p + 1] - s);
        const int32_t *index = mesh->poly_vertices + s;
        uint32_t any = 0;
        for (int k = 0; k < n; ++k) any |= L->vertex[index[k]].code;
        corner_t *ring;
        n = drawn_ring(mesh, view, L, p, any, n, &ring, width, height);
        if (n <= 0 || !add_ring(T, ring, n, p)) return MOP_ERR_WORKSPACE;   /* as in the first pass: cannot happen */
    }
    return MOP_OK;
}

/* After the first pass: each row's slice of the edge table, after the
 * monotone polygons' edges, from the counts; and the monotone polygons
 * moved into their rows' slices, in the order they were made. */
static int start_slices(const layout_t *L, edge_table_t *T)
{
    size_t total = T->mono_edges;
    L->bucket[0] = (int32_t)total;
    for (int32_t row = 0; row < T->height; ++row) {
        total += (size_t)L->bucket[row + 1];
        if (total > L->edge_cap) return MOP_ERR_WORKSPACE;
        L->bucket[row + 1] = (int32_t)total;
        L->fill[row] = (int32_t)total;
    }
    T->counting = 0;
    int32_t monos = 0;
    for (int32_t row = 0; row < T->height; ++row) {
        monos += L->mono_bucket[row + 1];   /* at most n_polys: no overflow */
        L->mono_bucket[row + 1] = monos;
        L->mono_fill[row] = L->mono_bucket[row];
    }
    for (int32_t i = 0; i < T->n_mono; ++i) {
        const mono_t *m = &T->mono_made[i];
        T->mono[L->mono_fill[m->row_first]++] = *m;
    }
    return MOP_OK;
}

/* Stage 2: the edge table (see edge_table_t). */
static int build_edge_table(const mop_mesh *mesh, const mop_view *view, const layout_t *L, edge_table_t *T,
                            int32_t width, int32_t height)
{
    *T = (edge_table_t){.edge = L->edge, .start = L->bucket, .fill = L->fill, .cap = L->edge_cap,
                        .height = height, .counting = 1,
                        .mono = L->mono, .mono_made = L->mono_made, .mono_start = L->mono_bucket,
                        .deferred = L->deferred};
    memset(L->bucket, 0, ((size_t)height + 2) * sizeof *L->bucket);
    memset(L->mono_bucket, 0, ((size_t)height + 2) * sizeof *L->mono_bucket);
    int status = build_edges(mesh, view, L, T, (double)width, (double)height);
    if (status == MOP_OK) status = start_slices(L, T);
    if (status == MOP_OK) status = fill_deferred(mesh, view, L, T, (double)width, (double)height);
    return status;
}
