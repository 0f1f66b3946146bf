/* raster.c — the Watkins scan-line renderer declared in raster.h.
 *
 * A frame goes through four stages, all in this one call:
 *   1. points:   clip coordinates, an outcode, the screen position and (for
 *                SMOOTH) the lit intensity of every point, once per point;
 *   2. polygons: trivial rejection by outcodes, corner colours, near-plane
 *                clipping in homogeneous space, the perspective divide, a 2-D
 *                guard-band clip for absurdly large screen coordinates, and
 *                one edge record per edge that crosses a row centre (a
 *                counting pass, then a filling pass).  A y-monotone polygon
 *                (every triangle, and nearly every quad after projection)
 *                becomes one record at its first scan line, with its left
 *                and right chains of edges; any other polygon's edges are
 *                stored with the others that start on the same scan line;
 *   3. lines:    the monotone polygons: each has exactly one span a line,
 *                between the current edges of its two chains, which step on
 *                (edge DDA) or pass to the chain's next edge; the list of
 *                active ones is kept in x order from line to line (those
 *                starting on the line, sorted, merge in; the rest are
 *                sorted by insertion in the same pass, as they rarely
 *                cross).  The other polygons go through the general
 *                active edge list, kept the same way, whose crossings pair
 *                even-odd into spans.  Spans are clamped once to the image
 *                and to the far plane, and the two lists merge by their
 *                first pixel;
 *   4. segments: the line is swept left to right and cut only where the
 *                visible span changes (a span ends, starts in front, or
 *                crosses in front in depth); each pixel is written once.
 *
 * Invariants that make seams exact: an edge's crossings are computed only
 * from its two endpoints, ordered by y, and its first line, so two polygons
 * that share an edge get bit-identical crossings; clipped vertices are
 * always interpolated from the inside endpoint, so they are identical too;
 * spans are half-open on the right and edges half-open at the bottom.
 * build_c.py turns off fused multiply-add contraction so that the same
 * expression compiles the same way everywhere. */

#include "raster_internal.h"

#include "raster_workspace.c"
#include "raster_checks.c"
#include "raster_points.c"
#include "raster_back_faces.c"
#include "raster_edge_table.c"
#include "raster_segments.c"
#include "raster_paint.c"
#include "raster_wire.c"

int32_t mop_abi_version(void) { return MOP_RASTER_ABI_VERSION; }

size_t mop_workspace_size(int32_t n_points, int32_t n_corners, int32_t n_polys,
                          int32_t max_poly_corners, int32_t n_solids, int32_t width, int32_t height)
{
    return lay_out(NULL, NULL, n_points, n_corners, n_polys, max_poly_corners, n_solids, width, height);
}

const char *mop_status_text(int status)
{
    switch (status) {
    case MOP_OK: return "ok";
    case MOP_ERR_ARGUMENT: return "a missing buffer, a negative count or an unknown shading mode";
    case MOP_ERR_SIZE: return "the picture size is outside 1..16384 or its stride is narrower than its width";
    case MOP_ERR_BUFFER: return "the picture or id buffer is smaller than the picture";
    case MOP_ERR_POLYGON: return "the polygon offsets do not start at 0, rise, and end at the corner count";
    case MOP_ERR_INDEX: return "a polygon refers to a point that does not exist";
    case MOP_ERR_WORKSPACE: return "the workspace is smaller than mop_workspace_size() asks for";
    case MOP_ERR_SOLID: return "a polygon names a closed surface that does not exist";
    case MOP_ERR_NONFINITE: return "a point, normal or polygon colour is not a finite number";
    default: return "unknown status";
    }
}

/* ---------------------------------------------------------------- spans */

/* Closes span s, both of whose crossings are in: pixel columns whose
 * centres lie in [xl, xr), clamped once to the image and to the far plane.
 * An empty span gets i0 = i1 = 0.  Returns SPAN_KEPT unless it is empty,
 * plus SPAN_MOVED when the far plane moved the left end, which may break the
 * order of the spans by i0 (from local values: testing the stored i0 < i1
 * would wait on the stores). */
enum { SPAN_KEPT = 1, SPAN_MOVED = 2 };
static MOP_ALWAYS_INLINE int close_span(span_t *s, double width)
{
    int moved = 0;
    const double xl = s->end[0][END_X], zl = s->end[0][END_Z];
    const double xr = s->end[1][END_X], zr = s->end[1][END_Z];
    double a, b;
#if MOP_SSE2
    {
        /* ceil_bounded() of both ends at once; the crossings lie within the
         * guard band, so 32-bit integers hold them exactly. */
        const __m128d x = _mm_sub_pd(_mm_setr_pd(xl, xr), _mm_set1_pd(0.5));
        const __m128d t = _mm_cvtepi32_pd(_mm_cvttpd_epi32(x));
        const __m128d c = _mm_add_pd(t, _mm_and_pd(_mm_cmplt_pd(t, x), _mm_set1_pd(1.0)));
        a = _mm_cvtsd_f64(c);
        b = _mm_cvtsd_f64(_mm_unpackhi_pd(c, c));
    }
#else
    a = ceil_bounded(xl - 0.5);
    b = ceil_bounded(xr - 0.5);
#endif
    if (a < 0.0) a = 0.0;
    if (b > width) b = width;
    s->i0 = s->i1 = 0;
    if (!(a < b)) return 0;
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

/* One end of a span: the crossing x of edge e at the row centre yc, its
 * depth and colour there. */
static inline void span_end(span_t *s, int side, const edge_t *e, double x, double yc)
{
    double dy = yc - e->y0;
    s->end[side][END_X] = x;
    s->end[side][END_Z] = e->z0 + dy * e->dzdy;
    s->edge[side] = e;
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

/* Stage 3 and 4 for every row. */
static void scan(const target_t *t, const layout_t *L, const edge_table_t *T, int32_t n_polys)
{
    mono_active_t *mact = L->mact, *mact_next = L->mact_next, *mfresh = L->mfresh;
    const mono_t *mono = T->mono;
    span_t *mspan = L->mspan;
    size_t n_mact = 0;
    active_edge_t *ael = L->ael, *ael_next = L->ael_next, *fresh = L->fresh;
    span_t *span = L->span;
    int32_t *open = L->open;
    const edge_t *edge = T->edge;
    const double width = (double)t->width;
    size_t n_ael = 0;
    for (int32_t p = 0; p < n_polys; ++p) open[p] = -1;
    int32_t blank_from = -1;   /* the first of the background rows not yet painted */

    for (int32_t row = 0; row < t->height; ++row) {
        const double yc = (double)row + 0.5;
        /* Edges starting on this row, sorted among themselves. */
        size_t n_fresh = 0;
        for (int32_t i = L->bucket[row], i_end = L->bucket[row + 1]; i < i_end; ++i) {
            fresh[n_fresh].x = edge[i].x0 + (yc - edge[i].y0) * edge[i].dxdy;
            fresh[n_fresh].dxdy = edge[i].dxdy;
            fresh[n_fresh].row_end = edge[i].row_end;
            fresh[n_fresh].edge = i;
            n_fresh++;
        }
        sort_by_x(fresh, ael_next, n_fresh); /* ael_next is free until the merge */
        /* One pass over the list of the row above: drop the edges that
         * ended, step x by dxdy, merge in the new edges, and sort by
         * insertion as it goes (edges cross rarely, so little moves).  An
         * edge shared by two polygons starts on the same row with the same x
         * and step in both, so its crossings stay identical. */
        size_t m = 0, j = 0;
        /* The x of the list's last entry, kept in a register: most edges
         * land at the end, and reading it back from the entry just stored
         * would wait on that store every time. */
        double last = -HUGE_VAL;
        for (size_t k = 0; k < n_ael; ++k) {
            if (ael[k].row_end <= row) continue;
            active_edge_t v = ael[k];
            v.x += v.dxdy;
            while (j < n_fresh && fresh[j].x < v.x) {
                last = fresh[j].x;
                ael_next[m++] = fresh[j++];
            }
            if (!(last > v.x)) {
                last = v.x;
                ael_next[m++] = v;
                continue;
            }
            size_t i = m++;
            while (i > 0 && ael_next[i - 1].x > v.x) {
                ael_next[i] = ael_next[i - 1];
                i--;
            }
            ael_next[i] = v;   /* the last entry is still the one that was last */
        }
        while (j < n_fresh) ael_next[m++] = fresh[j++];
        active_edge_t *swap = ael;
        ael = ael_next;
        ael_next = swap;
        n_ael = m;

        /* The monotone polygons: those starting on this row, sorted among
         * themselves, merge into the list of the row above, whose chains
         * step on (or pass to their next edge), kept in order of xl. */
        size_t n_mf = 0;
        for (int32_t i = T->mono_start[row], i_end = T->mono_start[row + 1]; i < i_end; ++i) {
            const mono_t *mp = &mono[i];
            const edge_t *ea = &edge[mp->edge], *eb = &edge[mp->edge + mp->na];
            mono_active_t *f = &mfresh[n_mf++];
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
        sort_mono(mfresh, mact_next, n_mf);
        /* Each polygon's span is made as it joins the new list, so the spans
         * come out in order of xl, hence of i0, except where a polygon had
         * to move back in the list or the far plane moved a left end: each
         * new span steps back past any with a larger i0 (rarely more than
         * one compare).  Empty ones are left out (the sweep would skip them). */
        int n_ms = 0;
#define MONO_SPAN(V)                                                                         \
    do {                                                                                     \
        const mono_active_t *v_ = (V);                                                       \
        if (v_->xa != v_->xb) {                                                              \
            int a_left = v_->xa < v_->xb;                                                    \
            const edge_t *el = &edge[a_left ? v_->ea : v_->eb], *er = &edge[a_left ? v_->eb : v_->ea]; \
            span_t *sp = &mspan[n_ms];                                                       \
            span_end(sp, 0, el, a_left ? v_->xa : v_->xb, yc);                               \
            span_end(sp, 1, er, a_left ? v_->xb : v_->xa, yc);                               \
            sp->poly = v_->poly;                                                             \
            if (close_span(sp, width) & SPAN_KEPT) {                                         \
                int at_ = n_ms++;                                                            \
                if (at_ > 0 && mspan[at_ - 1].i0 > sp->i0) {                                 \
                    span_t moved_ = *sp;                                                     \
                    for (; at_ > 0 && mspan[at_ - 1].i0 > moved_.i0; --at_) mspan[at_] = mspan[at_ - 1]; \
                    mspan[at_] = moved_;                                                     \
                }                                                                            \
            }                                                                                \
        }                                                                                    \
    } while (0)
        m = 0;
        j = 0;
        last = -HUGE_VAL;
        /* The xl of the next polygon to merge in, or +inf: one compare a
         * polygon on the many rows where none or no more start. */
        double next_fresh = n_mf > 0 ? mfresh[0].xl : HUGE_VAL;
        for (size_t k = 0; k < n_mact; ++k) {
            if (mact[k].row_last <= row) continue;
            mono_active_t v = mact[k];
            if (v.enda <= row) {
                const edge_t *e = &edge[++v.ea];
                v.xa = e->x0 + (yc - e->y0) * e->dxdy;
                v.dxa = e->dxdy;
                v.enda = e->row_end;
            } else {
                v.xa += v.dxa;
            }
            if (v.endb <= row) {
                const edge_t *e = &edge[++v.eb];
                v.xb = e->x0 + (yc - e->y0) * e->dxdy;
                v.dxb = e->dxdy;
                v.endb = e->row_end;
            } else {
                v.xb += v.dxb;
            }
            v.xl = v.xa < v.xb ? v.xa : v.xb;
            while (next_fresh < v.xl) {
                last = next_fresh;
                MONO_SPAN(&mfresh[j]);
                mact_next[m++] = mfresh[j++];
                next_fresh = j < n_mf ? mfresh[j].xl : HUGE_VAL;
            }
            MONO_SPAN(&v);
            if (!(last > v.xl)) {
                last = v.xl;
                mact_next[m++] = v;
                continue;
            }
            size_t i = m++;
            while (i > 0 && mact_next[i - 1].xl > v.xl) {
                mact_next[i] = mact_next[i - 1];
                i--;
            }
            mact_next[i] = v;
        }
        for (; j < n_mf; ++j) {
            MONO_SPAN(&mfresh[j]);
            mact_next[m++] = mfresh[j];
        }
#undef MONO_SPAN
        {
            mono_active_t *ms = mact;
            mact = mact_next;
            mact_next = ms;
        }
        n_mact = m;
        if (n_ael == 0 && n_mact == 0) {
            if (blank_from < 0) blank_from = row;
            continue;
        }
        if (blank_from >= 0) {
            paint_background_rows(t, L->bg_row, blank_from, row);
            blank_from = -1;
        }

        /* Pair each polygon's crossings even-odd.  A span takes its slot when
         * it opens, so the slots come out sorted by their left ends.  Whether
         * a crossing opens or closes its polygon's span follows how the
         * polygons interleave along the line, which no branch predictor
         * guesses: so both cases are one path that writes the crossing into
         * end 0 of a new slot or end 1 of the open one, and the spans are
         * closed in a second loop. */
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
        /* Both kinds of span into one list by i0. */
        const span_t *line = span;
        int n_line = n_spans;
        if (n_ms > 0 && n_spans == 0) {
            line = mspan;
            n_line = n_ms;
        } else if (n_ms > 0) {
            span_t *all = L->aspan;
            int a = 0, b = 0, o = 0;
            while (a < n_spans && b < n_ms) all[o++] = mspan[b].i0 < span[a].i0 ? mspan[b++] : span[a++];
            while (a < n_spans) all[o++] = span[a++];
            while (b < n_ms) all[o++] = mspan[b++];
            line = all;
            n_line = o;
        }
        sweep(t, L->bg_row, row, line, n_line, L->active, L->depth);
    }
    if (blank_from >= 0) paint_background_rows(t, L->bg_row, blank_from, t->height);
}

/* ---------------------------------------------------------------- entry */

static uint8_t to_byte(double c) { return (uint8_t)(255.0 * clamp01(c) + 0.5); }

int mop_render(mop_canvas canvas, const mop_mesh *mesh, const mop_view *view, mop_workspace workspace)
{
    int status = check_frame(&canvas, mesh, view, &workspace);
    if (status != MOP_OK) return status;
    int32_t max_corners = 0;
    status = check_mesh(mesh, view->shading, &max_corners);
    if (status != MOP_OK) return status;
    layout_t L;
    size_t need = lay_out(NULL, NULL, mesh->n_points, mesh->n_corners, mesh->n_polys, max_corners,
                          mesh->n_solids, canvas.width, canvas.height);
    if (need == 0 || workspace.size < need) return MOP_ERR_WORKSPACE;
    lay_out(&L, (unsigned char *)workspace.base, mesh->n_points, mesh->n_corners, mesh->n_polys, max_corners,
            mesh->n_solids, canvas.width, canvas.height);

    target_t t = {canvas.rgb, canvas.ids, canvas.width, canvas.height, canvas.stride,
                  {to_byte(view->background[0]), to_byte(view->background[1]), to_byte(view->background[2])},
                  0, view->shading == MOP_SMOOTH};
    t.bg_grey = t.bg[0] == t.bg[1] && t.bg[1] == t.bg[2];
    fill_rgb(L.bg_row, canvas.width, t.bg[0], t.bg[1], t.bg[2]);
    const double width = (double)canvas.width, height = (double)canvas.height;
    transform_points(mesh, view, L.vertex, width, height);

    if (view->shading == MOP_WIRE) {
        for (int32_t row = 0; row < canvas.height; ++row) paint_background(&t, L.bg_row, row, 0, canvas.width);
        draw_wire(&t, mesh, L.vertex);
        return MOP_OK;
    }
    if (mesh->poly_solid != NULL)
        find_back_faces(mesh, &L);
    else
        memset(L.back, 0, (size_t)mesh->n_polys);
    edge_table_t T;
    status = build_edge_table(mesh, view, &L, &T, canvas.width, canvas.height);
    if (status != MOP_OK) {
        /* Unreachable with a workspace of the size asked for; the canvas is
         * left as the background, never half-drawn. */
        for (int32_t row = 0; row < canvas.height; ++row) paint_background(&t, L.bg_row, row, 0, canvas.width);
        return status;
    }
    scan(&t, &L, &T, mesh->n_polys);
    return MOP_OK;
}
