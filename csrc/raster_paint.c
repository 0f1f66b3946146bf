/* raster_paint.c — part of raster.c (included by it, one translation
 * unit): painting, the last step of stage 4.  A visible segment is a run of
 * pixels of one span, Gouraud-shaded in 16.16 fixed point: the colour at its
 * first pixel, then a step a pixel.  On x86-64 the run is painted sixteen
 * pixels at a time with SSE2; other CPUs (and `make scalar`) build the
 * scalar code, whose bytes are the same.
 *
 * The fixed point cannot wrap: two pixel centres inside a span put its
 * crossings more than a pixel apart, so a run of n ≥ 2 pixels has |step| <
 * 255·2^16.  The step is truncated toward zero and the colour at every
 * pixel centre of a span lies in 0..255 (it interpolates corner colours
 * that do), so the running value stays in ½..255½ and the byte never
 * wraps. */

#include "raster_internal.h"

#define PAINT_BLOCK 16

/* n pixels of one colour: four pixels are three 32-bit words. */
static void fill_rgb(uint8_t *dst, int n, uint8_t r, uint8_t g, uint8_t b)
{
    if (r == g && g == b) {
        memset(dst, r, (size_t)n * 3);
        return;
    }
    const uint8_t four[12] = {r, g, b, r, g, b, r, g, b, r, g, b};
    uint32_t w[3];
    memcpy(w, four, sizeof w);
    for (; n >= 4; n -= 4, dst += 12) {
        memcpy(dst, &w[0], 4);
        memcpy(dst + 4, &w[1], 4);
        memcpy(dst + 8, &w[2], 4);
    }
    for (; n > 0; --n, dst += 3) {
        dst[0] = r; dst[1] = g; dst[2] = b;
    }
}

static void fill_ids(int32_t *dst, int n, int32_t id)
{
    if (id == -1) { /* the background: all bits set */
        memset(dst, 0xff, (size_t)n * sizeof *dst);
        return;
    }
    for (int k = 0; k < n; ++k) dst[k] = id;
}

#if MOP_SSE2

/* ---------------------------------------------------------------- a run, with SSE2 */

/* The colour of span s at the centre of pixel a of row `row` and its step a
 * pixel (none for a single pixel), in 16.16 fixed point: lanes r, g, b and
 * 0.  The arithmetic of span_colour() below, channel for channel (r and g in
 * one register, b in another), so every byte is the same; it only spares
 * the moves between scalar and vector registers. */
static MOP_ALWAYS_INLINE void span_colour_sse2(const target_t *t, int32_t row, int a, int n, const span_t *s,
                                               __m128i *colour, __m128i *step)
{
    /* The colours at the two crossings, worked out only now: many spans are
     * never painted.  The same expressions as for the depth, so a seam's
     * colours are the same in both of its polygons. */
    const edge_t *el = s->edge[0], *er = s->edge[1];
    __m128d l01 = _mm_loadu_pd(el->c0), l2 = _mm_load_sd(el->c0 + 2);
    __m128d r01 = _mm_loadu_pd(er->c0), r2 = _mm_load_sd(er->c0 + 2);
    if (t->smooth) {
        const double yc = (double)row + 0.5;
        const __m128d dyl = _mm_set1_pd(yc - el->y0), dyr = _mm_set1_pd(yc - er->y0);
        l01 = _mm_add_pd(l01, _mm_mul_pd(dyl, _mm_loadu_pd(el->dcdy)));
        l2 = _mm_add_pd(l2, _mm_mul_pd(dyl, _mm_load_sd(el->dcdy + 2)));
        r01 = _mm_add_pd(r01, _mm_mul_pd(dyr, _mm_loadu_pd(er->dcdy)));
        r2 = _mm_add_pd(r2, _mm_mul_pd(dyr, _mm_load_sd(er->dcdy + 2)));
    }
    const __m128d inv = _mm_set1_pd(s->inv_dx), k = _mm_set1_pd((double)a + 0.5 - s->end[0][END_X]);
    const __m128d scale = _mm_set1_pd(65536.0);
    const __m128d d01 = _mm_mul_pd(_mm_sub_pd(r01, l01), inv), d2 = _mm_mul_pd(_mm_sub_pd(r2, l2), inv);
    /* fixed(): max with 0 first (MAXPD gives its second operand for a NaN),
     * then min with 255, then to 16.16 rounded. */
    __m128d v01 = _mm_add_pd(l01, _mm_mul_pd(k, d01)), v2 = _mm_add_pd(l2, _mm_mul_pd(k, d2));
    const __m128d zero = _mm_setzero_pd(), top = _mm_set1_pd(255.0), half = _mm_set1_pd(32768.0);
    v01 = _mm_min_pd(_mm_max_pd(v01, zero), top);
    v2 = _mm_min_pd(_mm_max_pd(v2, zero), top);
    *colour = _mm_unpacklo_epi64(_mm_cvttpd_epi32(_mm_add_pd(_mm_mul_pd(v01, scale), half)),
                                 _mm_cvttpd_epi32(_mm_add_pd(_mm_mul_pd(v2, scale), half)));
    /* Lane 3 is 0: b's upper lane holds zeros. */
    __m128i st = _mm_unpacklo_epi64(_mm_cvttpd_epi32(_mm_mul_pd(d01, scale)),
                                    _mm_cvttpd_epi32(_mm_mul_pd(d2, scale)));
    *step = _mm_and_si128(st, _mm_set1_epi32(-(int32_t)(n >= 2)));
}

/* Sixteen bytes from four registers of 16.16 lanes, one byte a lane. */
static MOP_ALWAYS_INLINE __m128i pack4(__m128i a, __m128i b, __m128i c, __m128i d)
{
    return _mm_packus_epi16(_mm_packs_epi32(_mm_srli_epi32(a, 16), _mm_srli_epi32(b, 16)),
                            _mm_packs_epi32(_mm_srli_epi32(c, 16), _mm_srli_epi32(d, 16)));
}

/* Sixteen pixels from the lanes of pixels 0–3 (see paint_run_sse2). */
static MOP_ALWAYS_INLINE void store_block(uint8_t *dst, __m128i c0, __m128i c1, __m128i c2, __m128i four0,
                                          __m128i four1, __m128i four2)
{
    __m128i c3 = _mm_add_epi32(c0, four0), c4 = _mm_add_epi32(c1, four1), c5 = _mm_add_epi32(c2, four2);
    __m128i c6 = _mm_add_epi32(c3, four0), c7 = _mm_add_epi32(c4, four1), c8 = _mm_add_epi32(c5, four2);
    __m128i c9 = _mm_add_epi32(c6, four0), c10 = _mm_add_epi32(c7, four1), c11 = _mm_add_epi32(c8, four2);
    _mm_storeu_si128((__m128i *)dst, pack4(c0, c1, c2, c3));
    _mm_storeu_si128((__m128i *)(dst + 16), pack4(c4, c5, c6, c7));
    _mm_storeu_si128((__m128i *)(dst + 32), pack4(c8, c9, c10, c11));
}

/* The last n ≥ 1 pixels of a run that ends too near the right edge for a
 * block: one pixel at a time from lanes (r, g, b, ·) stepping by `step`,
 * stored as 4 bytes whose fourth the next pixel overwrites; the last pixel
 * as 3 bytes, so nothing is written past the row. */
static MOP_ALWAYS_INLINE void paint_tail_sse2(uint8_t *dst, int n, __m128i v, __m128i step)
{
    v = _mm_and_si128(v, _mm_setr_epi32(-1, -1, -1, 0));
    step = _mm_and_si128(step, _mm_setr_epi32(-1, -1, -1, 0));
    for (int i = 0; i < n - 1; ++i) {
        __m128i w = _mm_srli_epi32(v, 16);
        w = _mm_packs_epi32(w, w);
        w = _mm_packus_epi16(w, w);
        uint32_t px = (uint32_t)_mm_cvtsi128_si32(w);
        memcpy(dst, &px, 4);
        dst += 3;
        v = _mm_add_epi32(v, step);
    }
    __m128i w = _mm_srli_epi32(v, 16);
    dst[0] = (uint8_t)_mm_cvtsi128_si32(w);
    dst[1] = (uint8_t)_mm_cvtsi128_si32(_mm_shuffle_epi32(w, 1));
    dst[2] = (uint8_t)_mm_cvtsi128_si32(_mm_shuffle_epi32(w, 2));
}

/* n pixels from dst, `room` pixels before the end of the row: the colour
 * lanes (r, g, b, 0) stepping by `step` (lanes sr, sg, sb, 0). */
static MOP_ALWAYS_INLINE void paint_run_sse2(uint8_t *dst, int n, int room, __m128i rgb, __m128i st)
{
    /* One colour (a single pixel, or FLAT): blocks too, unless the run is long. */
    if (n > PAINT_BLOCK && _mm_movemask_epi8(_mm_cmpeq_epi32(st, _mm_setzero_si128())) == 0xFFFF) {
        fill_rgb(dst, n, (uint8_t)(_mm_cvtsi128_si32(rgb) >> 16),
                 (uint8_t)(_mm_cvtsi128_si32(_mm_shuffle_epi32(rgb, 1)) >> 16),
                 (uint8_t)(_mm_cvtsi128_si32(_mm_shuffle_epi32(rgb, 2)) >> 16));
        return;
    }
    /* Sixteen pixels at a time: the 48 bytes they fill, one 32-bit lane
     * each (byte j is channel j mod 3 of pixel j / 3), in twelve registers
     * that shift, pack and store as three 16-byte words.  The lanes add 16
     * steps a block, so every byte gets exactly c + i·step and the same
     * saturating packs as one pixel at a time.  Pixels 0–3 fill lanes 0–11:
     * c0 = (r, g, b, r + sr), c1 = (g + sg, b + sb, r + 2sr, g + 2sg), c2 =
     * (b + 2sb, r + 3sr, g + 3sg, b + 3sb); lane q + 3 holds the same
     * channels four pixels on as lane q.  Only pixels 0–3 are carried from
     * block to block; the other nine lanes are derived each time, which
     * keeps everything in registers. */
    const __m128i p0 = _mm_shuffle_epi32(st, _MM_SHUFFLE(0, 2, 1, 0));
    const __m128i p1 = _mm_shuffle_epi32(st, _MM_SHUFFLE(1, 0, 2, 1));
    const __m128i p2 = _mm_shuffle_epi32(st, _MM_SHUFFLE(2, 1, 0, 2));
    const __m128i four0 = _mm_slli_epi32(p0, 2), four1 = _mm_slli_epi32(p1, 2), four2 = _mm_slli_epi32(p2, 2);
    const __m128i inc0 = _mm_slli_epi32(p0, 4), inc1 = _mm_slli_epi32(p1, 4), inc2 = _mm_slli_epi32(p2, 4);
    __m128i c0 = _mm_add_epi32(_mm_shuffle_epi32(rgb, _MM_SHUFFLE(0, 2, 1, 0)),
                               _mm_and_si128(p0, _mm_setr_epi32(0, 0, 0, -1)));
    __m128i c1 = _mm_add_epi32(_mm_add_epi32(_mm_shuffle_epi32(rgb, _MM_SHUFFLE(1, 0, 2, 1)), p1),
                               _mm_and_si128(p1, _mm_setr_epi32(0, 0, -1, -1)));
    __m128i c2 = _mm_add_epi32(_mm_add_epi32(_mm_shuffle_epi32(rgb, _MM_SHUFFLE(2, 1, 0, 2)), _mm_slli_epi32(p2, 1)),
                               _mm_and_si128(p2, _mm_setr_epi32(0, -1, -1, -1)));
    /* A run of five pixels or fewer (most of them on a subdivided surface,
     * whose faces are a few pixels across): the first sixteen bytes of a
     * block, pixels 0–4 and a byte of pixel 5, which is painted over next. */
    if (n <= 5 && room >= 6) {
        _mm_storeu_si128((__m128i *)dst, pack4(c0, c1, c2, _mm_add_epi32(c0, four0)));
        return;
    }
    int i = 0;
    for (; i + PAINT_BLOCK < n; i += PAINT_BLOCK, dst += 3 * PAINT_BLOCK) {
        store_block(dst, c0, c1, c2, four0, four1, four2);
        c0 = _mm_add_epi32(c0, inc0);
        c1 = _mm_add_epi32(c1, inc1);
        c2 = _mm_add_epi32(c2, inc2);
    }
    /* 1 to 16 pixels are left.  The line is painted from left to right, so
     * a whole block may run past the end of the run when it stays in the
     * row: what it writes beyond is painted over next.  Most runs are
     * short, and this spares them a loop whose length no branch predictor
     * guesses. */
    if (i + PAINT_BLOCK <= room)
        store_block(dst, c0, c1, c2, four0, four1, four2);
    else
        paint_tail_sse2(dst, n - i, c0, p0);
}

#else

/* ---------------------------------------------------------------- a run, in scalar C */

/* A colour in 0..255 as 16.16 fixed point, rounded (the + ½); NaN → 0. */
static int32_t fixed(double c)
{
    c = c > 0.0 ? c : 0.0;
    c = c < 255.0 ? c : 255.0;
    return (int32_t)(c * 65536.0 + 32768.0);
}

/* The colour of span s at the centre of pixel a of row `row` and its step a
 * pixel (none for a single pixel), in 16.16 fixed point. */
static MOP_ALWAYS_INLINE void span_colour(const target_t *t, int32_t row, int a, int n, const span_t *s,
                                          int32_t colour[3], int32_t step[3])
{
    /* The colours at the two crossings, worked out only now: many spans are
     * never painted.  The same expressions as for the depth, so a seam's
     * colours are the same in both of its polygons. */
    const edge_t *el = s->edge[0], *er = s->edge[1];
    double l[3], rt[3];
    if (t->smooth) {
        const double yc = (double)row + 0.5;
        double dyl = yc - el->y0, dyr = yc - er->y0;
        for (int c = 0; c < 3; ++c) {
            l[c] = el->c0[c] + dyl * el->dcdy[c];
            rt[c] = er->c0[c] + dyr * er->dcdy[c];
        }
    } else {
        for (int c = 0; c < 3; ++c) {
            l[c] = el->c0[c];
            rt[c] = er->c0[c];
        }
    }
    double k = (double)a + 0.5 - s->end[0][END_X];
    for (int c = 0; c < 3; ++c) {
        double d = (rt[c] - l[c]) * s->inv_dx;
        colour[c] = fixed(l[c] + k * d);
        step[c] = n >= 2 ? (int32_t)(d * 65536.0) : 0;
    }
}

/* n pixels from dst: the colour, stepping by `step`. */
static MOP_ALWAYS_INLINE void paint_run(uint8_t *dst, int n, const int32_t colour[3], const int32_t step[3])
{
    int32_t r = colour[0], g = colour[1], b = colour[2];
    if ((step[0] | step[1] | step[2]) == 0) {
        fill_rgb(dst, n, (uint8_t)(r >> 16), (uint8_t)(g >> 16), (uint8_t)(b >> 16));
        return;
    }
    for (int i = 0; i < n; ++i) {
        dst[0] = (uint8_t)(r >> 16);
        dst[1] = (uint8_t)(g >> 16);
        dst[2] = (uint8_t)(b >> 16);
        dst += 3;
        r += step[0]; g += step[1]; b += step[2];
    }
}

#endif

/* ---------------------------------------------------------------- runs and the background */

/* Pixels [a, b) of row `row`, painted by span s. */
static void paint_span(const target_t *t, int32_t row, int a, int b, const span_t *s)
{
    uint8_t *dst = t->rgb + ((size_t)row * (size_t)t->stride + (size_t)a) * 3;
    int n = b - a;
#if MOP_SSE2
    __m128i colour, step;
    span_colour_sse2(t, row, a, n, s, &colour, &step);
    paint_run_sse2(dst, n, t->width - a, colour, step);
#else
    int32_t colour[3], step[3];
    span_colour(t, row, a, n, s, colour, step);
    paint_run(dst, n, colour, step);
#endif
    if (t->ids) {
        int32_t *ids = t->ids + (size_t)row * (size_t)t->stride + (size_t)a;
#if MOP_SSE2
        /* As the colours: the ids past a short run are painted over next. */
        if (n <= 4 && t->width - a >= 4)
            _mm_storeu_si128((__m128i *)ids, _mm_set1_epi32(s->poly));
        else
#endif
            fill_ids(ids, n, s->poly);
    }
}

static void background_rgb(const target_t *t, const uint8_t *bg_row, int32_t row, int a, int b)
{
    uint8_t *dst = t->rgb + ((size_t)row * (size_t)t->stride + (size_t)a) * 3;
    if (b - a <= 16 && a + 16 <= t->width)
        /* A gap between spans: sixteen pixels in three moves rather than a
         * call; the line is painted left to right, so the pixels past b are
         * painted over next (as paint_run_sse2's last block is). */
        memcpy(dst, bg_row + (size_t)a * 3, 48);
    else if (t->bg_grey)   /* black, white or grey: only stores, no reads */
        memset(dst, t->bg[0], (size_t)(b - a) * 3);
    else
        memcpy(dst, bg_row + (size_t)a * 3, (size_t)(b - a) * 3);
}

static void paint_background(const target_t *t, const uint8_t *bg_row, int32_t row, int a, int b)
{
    background_rgb(t, bg_row, row, a, b);
    if (t->ids) fill_ids(t->ids + (size_t)row * (size_t)t->stride + (size_t)a, b - a, -1);
}

/* The background before a row's first span or after its last. */
static void paint_margin(const target_t *t, const uint8_t *bg_row, int32_t row, int a, int b)
{
    background_rgb(t, bg_row, row, a, b);
    if (t->ids && t->ids_margins) fill_ids(t->ids + (size_t)row * (size_t)t->stride + (size_t)a, b - a, -1);
}

/* Rows [first, last) wholly background: one stretch of memory when the rows
 * lie end to end, as they do in every picture Python asks for. */
static void paint_background_rows(const target_t *t, const uint8_t *bg_row, int32_t first, int32_t last)
{
    if (first >= last) return;
    if (t->stride == t->width && t->bg_grey) {
        size_t pixels = (size_t)(last - first) * (size_t)t->width;
        memset(t->rgb + (size_t)first * (size_t)t->width * 3, t->bg[0], pixels * 3);
        if (t->ids && t->ids_margins) memset(t->ids + (size_t)first * (size_t)t->width, 0xff, pixels * sizeof *t->ids);
        return;
    }
    for (int32_t row = first; row < last; ++row) paint_margin(t, bg_row, row, 0, t->width);
}
