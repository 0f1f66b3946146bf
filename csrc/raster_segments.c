/* raster_segments.c — part of raster.c (included by it, one translation
 * unit): stage 4, the visible segments of one scan line.  The line's spans,
 * sorted by their first pixel, are swept from left to right; the line is
 * cut only where the visible span changes, and each segment is painted
 * (raster_paint.c) as soon as it is known, so every pixel is written once,
 * from left to right.  Depth is NDC z, smaller is nearer; ties go to the
 * polygon listed first, as in a z-buffer that draws in polygon order. */

#include "raster_internal.h"

static double depth_at(const span_t *s, double x) { return s->z + (x - s->first) * s->dz; }

/* The first pixel of (lo, hi) at which span s, diff = z_s(lo) − z_t(lo) ≥ 0
 * behind span t at lo, comes in front of t; hi when it does not.  Depths
 * are linear in x, so s comes in front only if it is in front at hi − 1,
 * and then first at lo + j for the least j > diff / (dz_t − dz_s). */
static int overtakes(double diff, double dz_s, double dz_t, int lo, int hi)
{
    double closing = dz_t - dz_s;
    /* One branch, not three: each test alone is a coin toss (is s's slope
     * steeper?), while all three together are almost always false. */
    int meets = (closing > 0.0) & (hi - lo >= 2) & (diff < (double)(hi - 1 - lo) * closing);
    if (!meets) return hi;
    double j = floor(diff / closing) + 1.0;
    if (!(j >= 1.0)) j = 1.0;
    return j < (double)(hi - lo) ? lo + (int)j : hi;
}

/* The spans over pixel a: those of active[0..*n_active) that have not
 * ended stay, in order, with their depths at a in depth[].  Returns the
 * index in active[] of the nearest (*zbest its depth), or −1 for none. */
static MOP_ALWAYS_INLINE int nearest_at(const span_t *span, int32_t *active, double *depth, int *n_active, int a,
                                        double *zbest)
{
    const double at = (double)a;
    int m = 0, nearest = -1;
    double zmin = HUGE_VAL;
    int32_t pbest = INT32_MAX;
    for (int k = 0; k < *n_active; ++k) {
        const span_t *s = &span[active[k]];
        if (s->i1 <= a) continue;
        double z = depth_at(s, at);
        /* Selects rather than branches: which span is nearest is data,
         * not a pattern the branch predictor can learn. */
        int better = (z < zmin) | ((z == zmin) & (s->poly < pbest));
        nearest = better ? m : nearest;
        zmin = better ? z : zmin;
        pbest = better ? s->poly : pbest;
        depth[m] = z;
        active[m++] = active[k];
    }
    *n_active = m;
    *zbest = zmin;
    return nearest;
}

/* How far active[nearest], the nearest span at a (depth zbest), stays
 * visible: until it ends, until another span over a crosses in front of it,
 * or until one of the spans from `next` on starts in front of it or crosses
 * in front later. */
static MOP_ALWAYS_INLINE int visible_until(const span_t *span, int n_spans, int next, const int32_t *active,
                                           const double *depth, int n_active, int nearest, double zbest, int a)
{
    const span_t *best = &span[active[nearest]];
    int end = best->i1;
    for (int k = 0; k < n_active; ++k) {
        if (k == nearest) continue;
        const span_t *s = &span[active[k]];
        int hi = s->i1 < end ? s->i1 : end;
        int c = overtakes(depth[k] - zbest, s->dz, best->dz, a, hi);
        if (c < hi) end = c;
    }
    for (int k = next; k < n_spans && span[k].i0 < end; ++k) {
        const span_t *s = &span[k];
        if (s->i1 <= s->i0) continue;
        double x = (double)s->i0;
        double diff = s->z - depth_at(best, x);
        if (diff < 0.0 || (diff == 0.0 && s->poly < best->poly)) {
            end = s->i0;   /* s starts in front */
            break;
        }
        int hi = s->i1 < end ? s->i1 : end;
        int c = overtakes(diff, s->dz, best->dz, s->i0, hi);
        if (c < hi) end = c;
    }
    return end;
}

/* A cluster of spans that overlap one another (sorted by i0; empty ones have
 * i0 = i1 = 0), over pixels [a, width).  At a, the nearest of the spans
 * there paints until visible_until(); a run of one span across several cuts
 * is painted in one piece. */
static void sweep_cluster(const target_t *t, const uint8_t *bg_row, int32_t row, const span_t *span,
                          int n_spans, int a, int width, int32_t *active, double *depth)
{
    int next = 0, n_active = 0;
    const span_t *run = NULL;     /* the span painting [run_start, a) */
    int run_start = 0;
    while (a < width) {
        while (next < n_spans && span[next].i0 <= a) {
            if (span[next].i1 > a) active[n_active++] = next;
            next++;
        }
        double zbest;
        int nearest = nearest_at(span, active, depth, &n_active, a, &zbest);
        if (nearest < 0) {
            int b = next < n_spans ? span[next].i0 : width;
            if (run) paint_span(t, row, run_start, a, run);
            run = NULL;
            paint_background(t, bg_row, row, a, b);
            a = b;
            continue;
        }
        const span_t *best = &span[active[nearest]];
        int end = visible_until(span, n_spans, next, active, depth, n_active, nearest, zbest, a);
        if (run != best) {
            if (run) paint_span(t, row, run_start, a, run);
            run = best;
            run_start = a;
        }
        a = end;
    }
    if (run) paint_span(t, row, run_start, width, run);
}

/* Stage 4 for a whole line: its spans (sorted by i0) fall into clusters,
 * runs of spans that overlap one another, separated by background or
 * abutting.  A cluster of one span (most of them, once back faces are gone)
 * is painted straight away; only where spans overlap does sweep_cluster
 * weigh depths.  The cuts, the runs and so every pixel are those of one
 * sweep over the whole line: a span never reaches into another cluster. */
static void sweep(const target_t *t, const uint8_t *bg_row, int32_t row, const span_t *span, int n_spans,
                  int32_t *active, double *depth, int32_t *extent)
{
    int x = 0, k = 0;             /* the line is painted up to x */
    extent[0] = extent[1] = 0;
    while (k < n_spans) {
        const span_t *s = &span[k];
        if (s->i1 <= s->i0) {     /* an empty span */
            k++;
            continue;
        }
        int end = s->i1, j = k + 1;
        for (; j < n_spans && span[j].i0 < end; ++j)
            end = span[j].i1 > end ? span[j].i1 : end;
        if (x < s->i0 && extent[1] == 0)
            paint_margin(t, bg_row, row, x, s->i0);
        else if (x < s->i0)
            paint_background(t, bg_row, row, x, s->i0);
        if (extent[1] == 0) extent[0] = s->i0;
        extent[1] = end;
        if (j == k + 1)
            paint_span(t, row, s->i0, s->i1, s);
        else
            sweep_cluster(t, bg_row, row, s, j - k, s->i0, end, active, depth);
        x = end;
        k = j;
    }
    if (x < t->width) paint_margin(t, bg_row, row, x, t->width);
}
