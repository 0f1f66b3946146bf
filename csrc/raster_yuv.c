/* raster_yuv.c — a frame's picture as an H.264 encoder takes it: yuv420p.
 *
 * Every frame of a movie is converted from the renderer's RGB to BT.601
 * limited-range Y'CbCr with its colour planes at half the size each way.
 * FFmpeg's swscale did it in 1.3–1.7 ms a 640×480 frame, more than the
 * frame took to draw (docs/performance.md, "Several cores and a cluster");
 * this does it from the frame buffer in one pass over two rows at a time.
 *
 * The arithmetic is fixed point with FFmpeg's own coefficients (15 bits), so
 * the planes agree with swscale's within one level per sample wherever its
 * colour planes are filtered as ours are, by the mean of each 2×2 block of
 * pixels (its SWS_AREA; its default bilinear filter reaches a row further):
 *
 *     Y  = 16  + ( 8414 R + 16519 G +  3208 B) / 2^15
 *     Cb = 128 + (−4857 R −  9535 G + 14392 B) / 2^15   of the block's mean
 *     Cr = 128 + (14392 R − 12052 G −  2340 B) / 2^15   of the block's mean
 *
 * each rounded half up. Every sum is offset to be positive before it is
 * shifted, so no right shift of a negative number (whose meaning C leaves
 * to the compiler) is ever taken. A picture of odd width or height is
 * padded by repeating its last column or row, as the encoder needs even
 * sizes. The SSE2 path and the scalar one compute the same integers, so
 * both give the same bytes (tests/runtime/test_raster_builds.py). */

enum {
    YUV_SHIFT = 15,
    Y_R = 8414, Y_G = 16519, Y_B = 3208,
    U_R = -4857, U_G = -9535, U_B = 14392,
    V_R = 14392, V_G = -12052, V_B = -2340,
    /* 16 and the half for rounding, in Y's fixed point */
    Y_OFFSET = (16 << YUV_SHIFT) + (1 << (YUV_SHIFT - 1)),
    /* 128 and the half, for the sum of four pixels (two more bits) */
    UV_OFFSET = (128 << (YUV_SHIFT + 2)) + (1 << (YUV_SHIFT + 1))
};

static MOP_ALWAYS_INLINE uint8_t luma(const uint8_t *p)
{
    return (uint8_t)((Y_R * p[0] + Y_G * p[1] + Y_B * p[2] + Y_OFFSET) >> YUV_SHIFT);
}

/* One pixel of each colour plane from the sums of a 2×2 block's channels. */
static MOP_ALWAYS_INLINE void chroma(int32_t r, int32_t g, int32_t b, uint8_t *u, uint8_t *v)
{
    *u = (uint8_t)((U_R * r + U_G * g + U_B * b + UV_OFFSET) >> (YUV_SHIFT + 2));
    *v = (uint8_t)((V_R * r + V_G * g + V_B * b + UV_OFFSET) >> (YUV_SHIFT + 2));
}

/* Pixels x0.. of rows a and b (b may be a again, for an odd last row):
 * their Y, and the colour of each pair of columns. x1 is the picture's
 * width; a last odd column is paired with itself. */
static void yuv_rows_scalar(const uint8_t *a, const uint8_t *b, int32_t x0, int32_t width,
                            uint8_t *ya, uint8_t *yb, uint8_t *u, uint8_t *v)
{
    for (int32_t x = x0; x < width; x += 2) {
        int32_t x2 = x + 1 < width ? x + 1 : x;
        const uint8_t *p = a + 3 * x, *q = a + 3 * x2, *s = b + 3 * x, *t = b + 3 * x2;
        ya[x] = luma(p);
        ya[x + 1] = luma(q);
        yb[x] = luma(s);
        yb[x + 1] = luma(t);
        chroma(p[0] + q[0] + s[0] + t[0], p[1] + q[1] + s[1] + t[1], p[2] + q[2] + s[2] + t[2],
               u + x / 2, v + x / 2);
    }
}

#if MOP_SSE2

/* 16 pixels of RGB (48 bytes) as three vectors of their R, G and B bytes:
 * four rounds of interleaving the low and high halves untangle the channels
 * (SSE2 has no byte shuffle). */
static MOP_ALWAYS_INLINE void load_rgb16(const uint8_t *p, __m128i *r, __m128i *g, __m128i *b)
{
    __m128i t0 = _mm_loadu_si128((const __m128i *)p);
    __m128i t1 = _mm_loadu_si128((const __m128i *)(p + 16));
    __m128i t2 = _mm_loadu_si128((const __m128i *)(p + 32));
    for (int round = 0; round < 4; ++round) {
        __m128i s0 = _mm_unpacklo_epi8(t0, _mm_unpackhi_epi64(t1, t1));
        __m128i s1 = _mm_unpacklo_epi8(_mm_unpackhi_epi64(t0, t0), t2);
        __m128i s2 = _mm_unpacklo_epi8(t1, _mm_unpackhi_epi64(t2, t2));
        t0 = s0, t1 = s1, t2 = s2;
    }
    *r = t0, *g = t1, *b = t2;
}

/* c0·x + c1·y + c2·z + offset for eight 16-bit lanes, as two vectors of
 * four 32-bit lanes (low then high), by multiply-adds of interleaved pairs. */
static MOP_ALWAYS_INLINE void weigh(__m128i x, __m128i y, __m128i z, __m128i c01, __m128i c2, __m128i offset,
                                    __m128i *lo, __m128i *hi)
{
    const __m128i zero = _mm_setzero_si128();
    *lo = _mm_add_epi32(_mm_add_epi32(_mm_madd_epi16(_mm_unpacklo_epi16(x, y), c01),
                                      _mm_madd_epi16(_mm_unpacklo_epi16(z, zero), c2)), offset);
    *hi = _mm_add_epi32(_mm_add_epi32(_mm_madd_epi16(_mm_unpackhi_epi16(x, y), c01),
                                      _mm_madd_epi16(_mm_unpackhi_epi16(z, zero), c2)), offset);
}

/* The Y of 16 pixels whose channels are r, g, b. */
static MOP_ALWAYS_INLINE __m128i luma16(__m128i r, __m128i g, __m128i b)
{
    const __m128i zero = _mm_setzero_si128();
    const __m128i c01 = _mm_set_epi16(Y_G, Y_R, Y_G, Y_R, Y_G, Y_R, Y_G, Y_R);
    const __m128i c2 = _mm_set_epi16(0, Y_B, 0, Y_B, 0, Y_B, 0, Y_B);
    const __m128i offset = _mm_set1_epi32(Y_OFFSET);
    __m128i l0, l1, h0, h1;
    weigh(_mm_unpacklo_epi8(r, zero), _mm_unpacklo_epi8(g, zero), _mm_unpacklo_epi8(b, zero), c01, c2, offset,
          &l0, &l1);
    weigh(_mm_unpackhi_epi8(r, zero), _mm_unpackhi_epi8(g, zero), _mm_unpackhi_epi8(b, zero), c01, c2, offset,
          &h0, &h1);
    __m128i lo = _mm_packs_epi32(_mm_srai_epi32(l0, YUV_SHIFT), _mm_srai_epi32(l1, YUV_SHIFT));
    __m128i hi = _mm_packs_epi32(_mm_srai_epi32(h0, YUV_SHIFT), _mm_srai_epi32(h1, YUV_SHIFT));
    return _mm_packus_epi16(lo, hi);
}

/* The sums of each 2×2 block of 16 columns of two rows, one channel: eight
 * 16-bit lanes of at most 1020. */
static MOP_ALWAYS_INLINE __m128i block_sums(__m128i a, __m128i b)
{
    const __m128i zero = _mm_setzero_si128();
    const __m128i ones = _mm_set1_epi16(1);
    __m128i lo = _mm_add_epi16(_mm_unpacklo_epi8(a, zero), _mm_unpacklo_epi8(b, zero));
    __m128i hi = _mm_add_epi16(_mm_unpackhi_epi8(a, zero), _mm_unpackhi_epi8(b, zero));
    return _mm_packs_epi32(_mm_madd_epi16(lo, ones), _mm_madd_epi16(hi, ones));
}

/* One colour plane's eight pixels from the blocks' sums. */
static MOP_ALWAYS_INLINE __m128i chroma8(__m128i r, __m128i g, __m128i b, __m128i c01, __m128i c2)
{
    __m128i lo, hi;
    weigh(r, g, b, c01, c2, _mm_set1_epi32(UV_OFFSET), &lo, &hi);
    __m128i w = _mm_packs_epi32(_mm_srai_epi32(lo, YUV_SHIFT + 2), _mm_srai_epi32(hi, YUV_SHIFT + 2));
    return _mm_packus_epi16(w, w);
}

/* As yuv_rows_scalar, 16 columns at a time while 16 whole pixels are left
 * in both rows; returns the first column it left for the scalar loop. */
static int32_t yuv_rows_sse2(const uint8_t *a, const uint8_t *b, int32_t width,
                             uint8_t *ya, uint8_t *yb, uint8_t *u, uint8_t *v)
{
    const __m128i cu01 = _mm_set_epi16(U_G, U_R, U_G, U_R, U_G, U_R, U_G, U_R);
    const __m128i cu2 = _mm_set_epi16(0, U_B, 0, U_B, 0, U_B, 0, U_B);
    const __m128i cv01 = _mm_set_epi16(V_G, V_R, V_G, V_R, V_G, V_R, V_G, V_R);
    const __m128i cv2 = _mm_set_epi16(0, V_B, 0, V_B, 0, V_B, 0, V_B);
    int32_t x = 0;
    for (; x + 16 <= width; x += 16) {
        __m128i ra, ga, ba, rb, gb, bb;
        load_rgb16(a + 3 * x, &ra, &ga, &ba);
        load_rgb16(b + 3 * x, &rb, &gb, &bb);
        _mm_storeu_si128((__m128i *)(ya + x), luma16(ra, ga, ba));
        _mm_storeu_si128((__m128i *)(yb + x), luma16(rb, gb, bb));
        __m128i sr = block_sums(ra, rb), sg = block_sums(ga, gb), sb = block_sums(ba, bb);
        _mm_storel_epi64((__m128i *)(u + x / 2), chroma8(sr, sg, sb, cu01, cu2));
        _mm_storel_epi64((__m128i *)(v + x / 2), chroma8(sr, sg, sb, cv01, cv2));
    }
    return x;
}

#endif

int mop_yuv420p(const uint8_t *rgb, int32_t width, int32_t height, int32_t stride, size_t rgb_size,
                uint8_t *planes, size_t planes_size)
{
    if (rgb == NULL || planes == NULL) return MOP_ERR_ARGUMENT;
    if (width < 1 || height < 1 || width > MOP_MAX_SIZE || height > MOP_MAX_SIZE || stride < width)
        return MOP_ERR_SIZE;
    size_t w2 = (size_t)width + (size_t)(width & 1), h2 = (size_t)height + (size_t)(height & 1);
    if (rgb_size / 3 / (size_t)stride < (size_t)height || planes_size < w2 * h2 + 2 * (w2 / 2) * (h2 / 2))
        return MOP_ERR_BUFFER;
    uint8_t *y_plane = planes, *u_plane = planes + w2 * h2, *v_plane = u_plane + (w2 / 2) * (h2 / 2);
    for (int32_t row = 0; row < height; row += 2) {
        const uint8_t *a = rgb + (size_t)row * (size_t)stride * 3;
        const uint8_t *b = row + 1 < height ? a + (size_t)stride * 3 : a;
        uint8_t *ya = y_plane + (size_t)row * w2, *yb = ya + w2;
        uint8_t *u = u_plane + (size_t)(row / 2) * (w2 / 2), *v = v_plane + (size_t)(row / 2) * (w2 / 2);
        int32_t x = 0;
#if MOP_SSE2
        x = yuv_rows_sse2(a, b, width, ya, yb, u, v);
#endif
        yuv_rows_scalar(a, b, x, width, ya, yb, u, v);
    }
    return MOP_OK;
}
