/* raster_spans.c — part of raster.c (included by it, one translation
 * unit): stage 3, the active lists and the spans of each scan line, and the
 * loop over the scan lines that hands each line's spans to stage 4.
 *
 * Each list is updated by one pass a line: the entries that start on the
 * line, sorted among themselves, merge into the list of the line above,
 * whose entries step on by their slopes and are put back in x order by
 * insertion in the same pass.  Entries cross rarely from one line to the
 * next, so little moves, and there is no sort of the whole line. */

#include "raster_internal.h"

/* ---------------------------------------------------------------- spans */

/* One end of a span: the crossing x of edge e at the row centre yc, its
 * depth there, and the edge, for its colour when it is painted. */
static inline void span_end(span_t *s, int side, const edge_t *e, double x, double yc)
{
    double dy = yc - e->y0;
    s->end[side][END_X] = x;
    s->end[side][END_Z] = e->z0 + dy * e->dzdy;
    s->edge[side] = e;
}

/* ceil_bounded(xl − ½) and ceil_bounded(xr − ½): the first pixel of a span
 * whose crossings are xl and xr, and the pixel after its last. */
static MOP_ALWAYS_INLINE void pixel_bounds(double xl, double xr, double *a, double *b)
{
#if MOP_SSE2
    /* Both at once; the crossings lie within the guard band, so 32-bit
     * integers hold them exactly. */
    const __m128d x = _mm_sub_pd(_mm_setr_pd(xl, xr), _mm_set1_pd(0.5));
    const __m128d t = _mm_cvtepi32_pd(_mm_cvttpd_epi32(x));
    const __m128d c = _mm_add_pd(t, _mm_and_pd(_mm_cmplt_pd(t, x), _mm_set1_pd(1.0)));
    *a = _mm_cvtsd_f64(c);
    *b = _mm_cvtsd_f64(_mm_unpackhi_pd(c, c));
#else
    *a = ceil_bounded(xl - 0.5);
    *b = ceil_bounded(xr - 0.5);
#endif
}

enum { SPAN_KEPT = 1, SPAN_MOVED = 2 };

/* The pixel columns [*a, *b) whose centres lie in [xl, xr), clamped to the
 * image: whether there are any. */
static MOP_ALWAYS_INLINE int span_pixels(double xl, double xr, double width, double *a, double *b)
{
    pixel_bounds(xl, xr, a, b);
    if (*a < 0.0) *a = 0.0;
    if (*b > width) *b = width;
    return *a < *b;
}

/* close_span() once its pixels [a, b) are known not to be empty. */
static MOP_ALWAYS_INLINE int finish_span(span_t *s, double a, double b)
{
    int moved = 0;
    const double xl = s->end[0][END_X], zl = s->end[0][END_Z];
    const double xr = s->end[1][END_X], zr = s->end[1][END_Z];
    int kept = SPAN_KEPT;
    double inv_dx = 1.0 / (xr - xl);
    double dz = (zr - zl) * inv_dx;
    double za = zl + (a + 0.5 - xl) * dz;
    double zb = za + (b - 1.0 - a) * dz;
    if (za > 1.0 || zb > 1.0) {
        if (za > 1.0 && zb > 1.0) return 0;
        if (za > 1.0) {          /* dz < 0: the far plane cuts the left end */
            double skip = ceil((za - 1.0) / -dz);
            if (!(skip < b - a)) return 0;
            a += skip;
            moved = SPAN_MOVED;
        } else {                 /* dz > 0: it cuts the right end */
            double keep = floor((1.0 - za) / dz) + 1.0;
            if (keep < b - a) b = a + keep;
        }
        za = zl + (a + 0.5 - xl) * dz;
    }
    s->i0 = (int32_t)a;
    s->i1 = (int32_t)b;
    s->first = a;
    s->z = za;
    s->dz = dz;
    s->inv_dx = inv_dx;
    return moved | kept;
}

/* Closes span s, both of whose crossings are in: pixel columns whose
 * centres lie in [xl, xr), clamped once to the image and to the far plane.
 * An empty span gets i0 = i1 = 0.  Returns SPAN_KEPT unless it is empty,
 * plus SPAN_MOVED when the far plane moved the left end, which may break the
 * order of the spans by i0 (from local values: testing the stored i0 < i1
 * would wait on the stores). */
static MOP_ALWAYS_INLINE int close_span(span_t *s, double width)
{
    double a, b;
    s->i0 = s->i1 = 0;
    if (!span_pixels(s->end[0][END_X], s->end[1][END_X], width, &a, &b)) return 0;
    return finish_span(s, a, b);
}

/* Restores the order of spans by i0 after the far plane moved left ends. */
static void sort_spans_by_i0(span_t *span, int n_spans)
{
    for (int k = 1; k < n_spans; ++k) {
        span_t v = span[k];
        int j = k;
        while (j > 0 && span[j - 1].i0 > v.i0) {
            span[j] = span[j - 1];
            j--;
        }
        span[j] = v;
    }
}

/* A stable sort by a key, with `tmp` (n entries) as scratch.  The entries
 * that start on one row come in polygon order, not in x: on a dense mesh a
 * row starts a hundred or more of them, where an insertion sort's n²/4 moves
 * cost more than all the rest of the row.  So: insertion sort on runs of
 * SORT_RUN, then bottom-up merges.  Stability keeps ties in exactly the
 * order the plain insertion sort gave (the bucket's order), so the lists,
 * and with them every pixel, are the same.  Made once for each of the two
 * kinds of entry that join a row: edges (by x) and monotone polygons (by xl). */
#define SORT_RUN 16
#define DEFINE_STABLE_SORT(name, type, key)                                                  \
    static void insertion_##name(type *list, size_t n)                                        \
    {                                                                                         \
        for (size_t k = 1; k < n; ++k) {                                                      \
            type v = list[k];                                                                 \
            size_t j = k;                                                                     \
            while (j > 0 && list[j - 1].key > v.key) {                                        \
                list[j] = list[j - 1];                                                        \
                j--;                                                                          \
            }                                                                                 \
            list[j] = v;                                                                      \
        }                                                                                     \
    }                                                                                         \
    static void name(type *list, type *tmp, size_t n)                                         \
    {                                                                                         \
        if (n <= SORT_RUN) {                                                                  \
            insertion_##name(list, n);                                                        \
            return;                                                                           \
        }                                                                                     \
        for (size_t k = 0; k < n; k += SORT_RUN)                                              \
            insertion_##name(list + k, n - k < SORT_RUN ? n - k : SORT_RUN);                  \
        type *src = list, *dst = tmp;                                                         \
        for (size_t width = SORT_RUN; width < n; width *= 2) {                                \
            for (size_t lo = 0; lo < n; lo += 2 * width) {                                    \
                size_t mid = lo + width < n ? lo + width : n;                                 \
                size_t hi = lo + 2 * width < n ? lo + 2 * width : n;                          \
                size_t i = lo, j = mid, o = lo;                                               \
                /* Take from the right run only when strictly smaller: stable. */             \
                while (i < mid && j < hi) dst[o++] = src[j].key < src[i].key ? src[j++] : src[i++]; \
                while (i < mid) dst[o++] = src[i++];                                          \
                while (j < hi) dst[o++] = src[j++];                                           \
            }                                                                                 \
            type *t = src; src = dst; dst = t;                                                \
        }                                                                                     \
        if (src != list) memcpy(list, src, n * sizeof *list);                                 \
    }

DEFINE_STABLE_SORT(sort_by_x, active_edge_t, x)
DEFINE_STABLE_SORT(sort_mono, mono_active_t, xl)

/* ---------------------------------------------------------------- the active edge list */

/* The edges that start on `row`, at its centre yc, sorted by x (`tmp`: as
 * many entries of scratch). */
static size_t edges_joining(active_edge_t *fresh, active_edge_t *tmp, const edge_table_t *T, int32_t row,
                            double yc)
{
    const edge_t *edge = T->edge;
    size_t n_fresh = 0;
    for (int32_t i = T->start[row], i_end = T->start[row + 1]; i < i_end; ++i) {
        fresh[n_fresh].x = edge[i].x0 + (yc - edge[i].y0) * edge[i].dxdy;
        fresh[n_fresh].dxdy = edge[i].dxdy;
        fresh[n_fresh].row_end = edge[i].row_end;
        fresh[n_fresh].edge = i;
        n_fresh++;
    }
    sort_by_x(fresh, tmp, n_fresh);
    return n_fresh;
}

/* The active edge list of `row` into `next`, in x order, from the list of
 * the row above: one pass drops the edges that ended, steps x by dxdy,
 * merges in the edges that start on the row, and sorts by insertion as it
 * goes.  An edge shared by two polygons starts on the same row with the
 * same x and step in both, so its crossings stay identical.  Returns the
 * length of the new list. */
static size_t step_edges(active_edge_t *next, const active_edge_t *list, size_t n, const active_edge_t *fresh,
                         size_t n_fresh, int32_t row)
{
    size_t m = 0, j = 0;
    /* The x of the list's last entry, kept in a register: most edges land
     * at the end, and reading it back from the entry just stored would wait
     * on that store every time. */
    double last = -HUGE_VAL;
    for (size_t k = 0; k < n; ++k) {
        if (list[k].row_end <= row) continue;
        active_edge_t v = list[k];
        v.x += v.dxdy;
        while (j < n_fresh && fresh[j].x < v.x) {
            last = fresh[j].x;
            next[m++] = fresh[j++];
        }
        if (!(last > v.x)) {
            last = v.x;
            next[m++] = v;
            continue;
        }
        size_t i = m++;
        while (i > 0 && next[i - 1].x > v.x) {
            next[i] = next[i - 1];
            i--;
        }
        next[i] = v;   /* the last entry is still the one that was last */
    }
    while (j < n_fresh) next[m++] = fresh[j++];
    return m;
}

/* The spans of the active edge list: each polygon's crossings paired
 * even-odd, in order of their left ends, clamped (close_span).  Returns
 * their count. */
static int pair_crossings(span_t *span, int32_t *open, const active_edge_t *ael, size_t n_ael, const edge_t *edge,
                          double yc, double width)
{
    /* A span takes its slot when it opens, so the slots come out sorted by
     * their left ends.  Whether a crossing opens or closes its polygon's
     * span follows how the polygons interleave along the line, which no
     * branch predictor guesses: so both cases are one path that writes the
     * crossing into end 0 of a new slot or end 1 of the open one, and the
     * spans are closed in a second loop. */
    int n_spans = 0, n_open = 0, far_cut = 0;
    for (size_t k = 0; k < n_ael; ++k) {
        const edge_t *e = &edge[ael[k].edge];
        int32_t p = e->poly;
        int32_t o = open[p];
        int side = o >= 0;
        int32_t slot = side ? o : n_spans;
        span_t *s = &span[slot];
        span_end(s, side, e, ael[k].x, yc);
        s->poly = p;
        s->closed = side;
        open[p] = side ? -1 : slot;
        n_spans += 1 - side;
        n_open += 1 - 2 * side;
    }
    for (int k = 0; k < n_spans; ++k) {
        if (span[k].closed) {
            far_cut |= close_span(&span[k], width) & SPAN_MOVED;
        } else {
            /* An odd crossing count cannot happen for closed rings; stay safe. */
            span[k].i0 = span[k].i1 = 0;
        }
    }
    if (n_open != 0)
        for (int k = 0; k < n_spans; ++k) open[span[k].poly] = -1;
    /* The far-plane cut may move a left end: then restore the order by i0. */
    if (far_cut) sort_spans_by_i0(span, n_spans);
    return n_spans;
}

/* ---------------------------------------------------------------- the active monotone polygons */

/* How many rows ahead the edges of the monotone polygons that join are
 * fetched into the cache. */
#define JOIN_AHEAD 2

/* Asks for the edges of chain A and the first of chain B of the monotone
 * polygons that start on `row`: they were made in polygon order, so those that join on a
 * row lie all over the table (a few MB on a subdivided surface), and each
 * would otherwise wait for memory when it joins. */
static MOP_ALWAYS_INLINE void fetch_joining(const edge_table_t *T, int32_t row)
{
#if defined(__GNUC__)
    if (row >= T->height) return;
    for (int32_t i = T->mono_start[row], i_end = T->mono_start[row + 1]; i < i_end; ++i) {
        /* Chain A's edges, then chain B's first: one after the other. */
        const mono_t *mp = &T->mono[i];
        const char *from = (const char *)&T->edge[mp->edge], *to = (const char *)&T->edge[mp->edge + mp->na + 1];
        for (; from < to; from += 64) __builtin_prefetch(from);
        __builtin_prefetch(to - 1);
    }
#else
    (void)T; (void)row;
#endif
}

/* The monotone polygons that start on `row`, at its centre yc, sorted by xl
 * (`tmp`: as many entries of scratch). */
static size_t monos_joining(mono_active_t *fresh, mono_active_t *tmp, const edge_table_t *T, int32_t row,
                            double yc)
{
    const edge_t *edge = T->edge;
    size_t n_fresh = 0;
    for (int32_t i = T->mono_start[row], i_end = T->mono_start[row + 1]; i < i_end; ++i) {
        const mono_t *mp = &T->mono[i];
        const edge_t *ea = &edge[mp->edge], *eb = &edge[mp->edge + mp->na];
        mono_active_t *f = &fresh[n_fresh++];
        f->ea = mp->edge;
        f->xa = ea->x0 + (yc - ea->y0) * ea->dxdy;
        f->dxa = ea->dxdy;
        f->enda = ea->row_end;
        f->eb = mp->edge + mp->na;
        f->xb = eb->x0 + (yc - eb->y0) * eb->dxdy;
        f->dxb = eb->dxdy;
        f->endb = eb->row_end;
        f->xl = f->xa < f->xb ? f->xa : f->xb;
        f->row_last = mp->row_last;
        f->poly = ea->poly;
    }
    sort_mono(fresh, tmp, n_fresh);
    return n_fresh;
}

/* Appends the span of active monotone polygon v to the line's n_ms spans,
 * unless it is empty; returns their new count.  The spans come in order of
 * xl, hence of i0, except where a polygon had to move back in the list or
 * the far plane moved a left end: so the new span steps back past any with
 * a larger i0 (rarely more than one compare). */
static MOP_ALWAYS_INLINE int add_mono_span(span_t *mspan, int n_ms, const mono_active_t *v, const edge_t *edge,
                                           double yc, double width)
{
    if (v->xa == v->xb) return n_ms;
    int a_left = v->xa < v->xb;
    const double xl = a_left ? v->xa : v->xb, xr = a_left ? v->xb : v->xa;
    /* Whether it covers a pixel centre first: on a subdivided surface a
     * quarter of the spans cover none, and need no depths. */
    double a, b;
    if (!span_pixels(xl, xr, width, &a, &b)) return n_ms;
    const edge_t *el = &edge[a_left ? v->ea : v->eb], *er = &edge[a_left ? v->eb : v->ea];
    span_t *sp = &mspan[n_ms];
    span_end(sp, 0, el, xl, yc);
    span_end(sp, 1, er, xr, yc);
    sp->poly = v->poly;
    if (!(finish_span(sp, a, b) & SPAN_KEPT)) return n_ms;
    int at = n_ms++;
    if (at > 0 && mspan[at - 1].i0 > sp->i0) {
        span_t moved = *sp;
        for (; at > 0 && mspan[at - 1].i0 > moved.i0; --at) mspan[at] = mspan[at - 1];
        mspan[at] = moved;
    }
    return n_ms;
}

/* One chain of an active monotone polygon steps to `row`: on along its edge,
 * or to the chain's next edge when this one has ended. */
static MOP_ALWAYS_INLINE void step_chain(const edge_t *edge, int32_t *e, double *x, double *dx, int32_t *end,
                                         int32_t row, double yc)
{
    if (*end <= row) {
        const edge_t *n = &edge[++*e];
        *x = n->x0 + (yc - n->y0) * n->dxdy;
        *dx = n->dxdy;
        *end = n->row_end;
    } else {
        *x += *dx;
    }
}

/* The active monotone polygons of `row` into `next`, in order of xl, from
 * the list of the row above, as step_edges() does for edges; each polygon's
 * span is made as it joins the new list (add_mono_span), into mspan[]
 * (*n_ms spans).  Returns the length of the new list. */
static size_t step_monos(mono_active_t *next, const mono_active_t *list, size_t n, const mono_active_t *fresh,
                         size_t n_fresh, const edge_t *edge, int32_t row, double yc, double width, span_t *mspan,
                         int *n_ms)
{
    size_t m = 0, j = 0;
    int spans = 0;
    double last = -HUGE_VAL;
    /* The xl of the next polygon to merge in, or +inf: one compare a
     * polygon on the many rows where none or no more start. */
    double next_fresh = n_fresh > 0 ? fresh[0].xl : HUGE_VAL;
    for (size_t k = 0; k < n; ++k) {
        if (list[k].row_last <= row) continue;
        mono_active_t v = list[k];
        step_chain(edge, &v.ea, &v.xa, &v.dxa, &v.enda, row, yc);
        step_chain(edge, &v.eb, &v.xb, &v.dxb, &v.endb, row, yc);
        v.xl = v.xa < v.xb ? v.xa : v.xb;
        while (next_fresh < v.xl) {
            last = next_fresh;
            spans = add_mono_span(mspan, spans, &fresh[j], edge, yc, width);
            next[m++] = fresh[j++];
            next_fresh = j < n_fresh ? fresh[j].xl : HUGE_VAL;
        }
        spans = add_mono_span(mspan, spans, &v, edge, yc, width);
        if (!(last > v.xl)) {
            last = v.xl;
            next[m++] = v;
            continue;
        }
        size_t i = m++;
        while (i > 0 && next[i - 1].xl > v.xl) {
            next[i] = next[i - 1];
            i--;
        }
        next[i] = v;
    }
    for (; j < n_fresh; ++j) {
        spans = add_mono_span(mspan, spans, &fresh[j], edge, yc, width);
        next[m++] = fresh[j];
    }
    *n_ms = spans;
    return m;
}

/* ---------------------------------------------------------------- the scan lines */

/* Both kinds of span into one list by i0 (`all`: room for both); returns
 * the list, of *n_line spans. */
static const span_t *merge_spans(span_t *all, const span_t *span, int n_spans, const span_t *mspan, int n_ms,
                                 int *n_line)
{
    if (n_ms == 0) {
        *n_line = n_spans;
        return span;
    }
    if (n_spans == 0) {
        *n_line = n_ms;
        return mspan;
    }
    int a = 0, b = 0, o = 0;
    while (a < n_spans && b < n_ms) all[o++] = mspan[b].i0 < span[a].i0 ? mspan[b++] : span[a++];
    while (a < n_spans) all[o++] = span[a++];
    while (b < n_ms) all[o++] = mspan[b++];
    *n_line = o;
    return all;
}

/* Stages 3 and 4 for every row: the active lists step on, their spans are
 * made, and sweep() paints the row; background rows are painted in
 * stretches. */
static void scan(const target_t *t, const layout_t *L, const edge_table_t *T, int32_t n_polys)
{
    active_edge_t *ael = L->ael, *ael_next = L->ael_next;
    mono_active_t *mact = L->mact, *mact_next = L->mact_next;
    size_t n_ael = 0, n_mact = 0;
    const double width = (double)t->width;
    for (int32_t p = 0; p < n_polys; ++p) L->open[p] = -1;
    int32_t blank_from = -1;   /* the first of the background rows not yet painted */

    for (int32_t row = 0; row < t->height; ++row) {
        const double yc = (double)row + 0.5;
        /* The lists for this row go to the `next` halves, which are free
         * until then: scratch for the sorts of those joining. */
        size_t n_fresh = edges_joining(L->fresh, ael_next, T, row, yc);
        n_ael = step_edges(ael_next, ael, n_ael, L->fresh, n_fresh, row);
        active_edge_t *swap_edges = ael;
        ael = ael_next;
        ael_next = swap_edges;

        int n_ms = 0;
        fetch_joining(T, row + JOIN_AHEAD);
        size_t n_mfresh = monos_joining(L->mfresh, mact_next, T, row, yc);
        n_mact = step_monos(mact_next, mact, n_mact, L->mfresh, n_mfresh, T->edge, row, yc, width, L->mspan, &n_ms);
        mono_active_t *swap_monos = mact;
        mact = mact_next;
        mact_next = swap_monos;

        if (n_ael == 0 && n_mact == 0) {
            L->extent[2 * (size_t)row] = L->extent[2 * (size_t)row + 1] = 0;
            if (blank_from < 0) blank_from = row;
            continue;
        }
        if (blank_from >= 0) {
            paint_background_rows(t, L->bg_row, blank_from, row);
            blank_from = -1;
        }
        int n_spans = pair_crossings(L->span, L->open, ael, n_ael, T->edge, yc, width);
        int n_line;
        const span_t *line = merge_spans(L->aspan, L->span, n_spans, L->mspan, n_ms, &n_line);
        sweep(t, L->bg_row, row, line, n_line, L->active, L->depth, L->extent + 2 * (size_t)row);
    }
    if (blank_from >= 0) paint_background_rows(t, L->bg_row, blank_from, t->height);
}
