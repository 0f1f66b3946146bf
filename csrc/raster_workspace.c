/* raster_workspace.c — part of raster.c (included by it, one translation
 * unit): the caller's scratch memory cut into the arrays of a frame. */

#include "raster_internal.h"

#define ALIGN 64

/* The arrays, in the order they lie in the workspace. */
enum {
    W_VERTEX, W_EDGE, W_AEL, W_AEL_NEXT, W_FRESH, W_SPAN, W_ACTIVE, W_DEPTH, W_BUCKET, W_FILL, W_OPEN,
    W_RING_A, W_RING_B, W_BG_ROW, W_MONO, W_MONO_MADE, W_DEFERRED, W_MONO_BUCKET, W_MONO_FILL, W_MACT,
    W_MACT_NEXT, W_MFRESH,
    W_MSPAN, W_ASPAN, W_SOLID, W_BACK, W_AA_PLANE, W_AA_READY, W_AA_ROWS, W_AA_BITS, W_EXTENT, W_AA_IDS,
    W_PARTS
};

static int reserve(size_t *offset, size_t count, size_t elem, size_t *at)
{
    size_t start = (*offset + (ALIGN - 1)) & ~(size_t)(ALIGN - 1);
    if (start < *offset) return 0;
    if (count != 0 && elem > (SIZE_MAX - start) / count) return 0;
    *at = start;
    *offset = start + count * elem;
    return 1;
}

static size_t lay_out(layout_t *L, unsigned char *base, int32_t n_points, int32_t n_corners, int32_t n_polys,
                      int32_t max_poly_corners, int32_t n_solids, int32_t width, int32_t height)
{
    if (n_points < 0 || n_corners < 0 || n_polys < 0 || max_poly_corners < 0 || n_solids < 0 || width < 0 ||
        height < 0)
        return 0;
    const size_t points = (size_t)n_points, polys = (size_t)n_polys, rows = (size_t)height;
    size_t edge_cap = (size_t)CLIP_GROWTH * (size_t)n_corners + (size_t)CLIP_SLACK * polys;
    size_t span_cap = edge_cap; /* a span opens at a crossing at most */
    size_t ring_cap = (size_t)CLIP_GROWTH * (size_t)max_poly_corners + CLIP_SLACK;
    if (span_cap > SIZE_MAX - polys) return 0;
    const struct { size_t count, elem; } part[W_PARTS] = {
        [W_VERTEX] = {points, sizeof(vertex_t)},
        [W_EDGE] = {edge_cap, sizeof(edge_t)},
        [W_AEL] = {edge_cap, sizeof(active_edge_t)},
        [W_AEL_NEXT] = {edge_cap, sizeof(active_edge_t)},
        [W_FRESH] = {edge_cap, sizeof(active_edge_t)},
        [W_SPAN] = {span_cap, sizeof(span_t)},
        [W_ACTIVE] = {span_cap, sizeof(int32_t)},
        [W_DEPTH] = {span_cap, sizeof(double)},
        [W_BUCKET] = {rows + 2, sizeof(int32_t)},
        [W_FILL] = {rows, sizeof(int32_t)},
        [W_OPEN] = {polys, sizeof(int32_t)},
        [W_RING_A] = {ring_cap, sizeof(corner_t)},
        [W_RING_B] = {ring_cap, sizeof(corner_t)},
        [W_BG_ROW] = {(size_t)width, 3},
        [W_MONO] = {polys, sizeof(mono_t)},
        [W_MONO_MADE] = {polys, sizeof(mono_t)},
        [W_DEFERRED] = {polys, sizeof(int32_t)},
        [W_MONO_BUCKET] = {rows + 2, sizeof(int32_t)},
        [W_MONO_FILL] = {rows, sizeof(int32_t)},
        [W_MACT] = {polys, sizeof(mono_active_t)},
        [W_MACT_NEXT] = {polys, sizeof(mono_active_t)},
        [W_MFRESH] = {polys, sizeof(mono_active_t)},
        [W_MSPAN] = {polys, sizeof(span_t)},
        [W_ASPAN] = {span_cap + polys, sizeof(span_t)},
        [W_SOLID] = {(size_t)n_solids, sizeof(solid_t)},
        [W_BACK] = {polys, 1},
        [W_AA_PLANE] = {polys, sizeof(aa_plane_t)},
        [W_AA_READY] = {polys, 1},
        [W_AA_ROWS] = {2 * (size_t)width, 3},
        [W_AA_BITS] = {AA_BIT_ROWS * aa_words(width), sizeof(uint64_t)},
        [W_AA_IDS] = {(size_t)width * rows, sizeof(int32_t)},
        [W_EXTENT] = {2 * rows, sizeof(int32_t)},
    };
    size_t off = 0, at[W_PARTS];
    for (int k = 0; k < W_PARTS; ++k)
        if (!reserve(&off, part[k].count, part[k].elem, &at[k])) return 0;
    if (off > SIZE_MAX - ALIGN) return 0;
    if (base != NULL) {
        /* The offsets are aligned relative to b, the first aligned byte of base;
         * the ALIGN bytes added to the size below leave room for the shift. */
        unsigned char *b = base + (ALIGN - (uintptr_t)base % ALIGN) % ALIGN;
        L->vertex = (vertex_t *)(b + at[W_VERTEX]);
        L->edge = (edge_t *)(b + at[W_EDGE]);
        L->ael = (active_edge_t *)(b + at[W_AEL]);
        L->ael_next = (active_edge_t *)(b + at[W_AEL_NEXT]);
        L->fresh = (active_edge_t *)(b + at[W_FRESH]);
        L->span = (span_t *)(b + at[W_SPAN]);
        L->active = (int32_t *)(b + at[W_ACTIVE]);
        L->depth = (double *)(b + at[W_DEPTH]);
        L->bucket = (int32_t *)(b + at[W_BUCKET]);
        L->fill = (int32_t *)(b + at[W_FILL]);
        L->open = (int32_t *)(b + at[W_OPEN]);
        L->ring_a = (corner_t *)(b + at[W_RING_A]);
        L->ring_b = (corner_t *)(b + at[W_RING_B]);
        L->bg_row = (uint8_t *)(b + at[W_BG_ROW]);
        L->mono = (mono_t *)(b + at[W_MONO]);
        L->mono_made = (mono_t *)(b + at[W_MONO_MADE]);
        L->deferred = (int32_t *)(b + at[W_DEFERRED]);
        L->mono_bucket = (int32_t *)(b + at[W_MONO_BUCKET]);
        L->mono_fill = (int32_t *)(b + at[W_MONO_FILL]);
        L->mact = (mono_active_t *)(b + at[W_MACT]);
        L->mact_next = (mono_active_t *)(b + at[W_MACT_NEXT]);
        L->mfresh = (mono_active_t *)(b + at[W_MFRESH]);
        L->mspan = (span_t *)(b + at[W_MSPAN]);
        L->aspan = (span_t *)(b + at[W_ASPAN]);
        L->solid = (solid_t *)(b + at[W_SOLID]);
        L->back = (uint8_t *)(b + at[W_BACK]);
        L->aa_plane = (aa_plane_t *)(b + at[W_AA_PLANE]);
        L->aa_ready = (uint8_t *)(b + at[W_AA_READY]);
        L->aa_rows = (uint8_t *)(b + at[W_AA_ROWS]);
        L->aa_bits = (uint64_t *)(b + at[W_AA_BITS]);
        L->aa_words = aa_words(width);
        L->aa_ids = (int32_t *)(b + at[W_AA_IDS]);
        L->extent = (int32_t *)(b + at[W_EXTENT]);
        L->edge_cap = edge_cap;
        L->ring_cap = ring_cap;
    }
    return off + ALIGN;
}
