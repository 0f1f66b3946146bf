/* raster_internal.h — what the stages of raster.c hand one another: the
 * records of points, corners, edges, polygons and spans, the workspace they
 * live in, and the functions by which one stage calls the next.
 *
 * Only raster.c includes it, with the stage files, into one translation
 * unit: every function here is static, and nothing but raster.h's `mop_`
 * functions is exported. */
#ifndef MOP_RASTER_INTERNAL_H
#define MOP_RASTER_INTERNAL_H

#include "raster.h"

#include <math.h>
#include <string.h>

/* SSE2, which every x86-64 CPU has, unless the build asks for the scalar
 * code that other CPUs get (MOP_NO_SIMD, `make scalar`): both give the same
 * bytes. */
#if defined(__SSE2__) && !defined(MOP_NO_SIMD)
#define MOP_SSE2 1
#include <emmintrin.h>
#else
#define MOP_SSE2 0
#endif

/* For the small helpers called once a span or an edge from more than one
 * place, which the compiler would otherwise leave as calls. */
#if defined(__GNUC__)
#define MOP_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define MOP_ALWAYS_INLINE inline
#endif

/* Outcodes of a point in clip space.  A polygon whose points share a bit
 * other than NEEDS_GUARD or BAD cannot show; BAD (a non-finite coordinate, or
 * a point that projects through w ≤ 0) drops the polygon. */
enum {
    OUT_LEFT = 1, OUT_RIGHT = 2, OUT_BOTTOM = 4, OUT_TOP = 8,
    OUT_NEAR = 16, OUT_FAR = 32, NEEDS_GUARD = 64, BAD = 128,
    OUTSIDE = OUT_LEFT | OUT_RIGHT | OUT_BOTTOM | OUT_TOP | OUT_NEAR | OUT_FAR
};

/* Screen coordinates are kept within GUARD pixels of the image, so every
 * later product and difference stays finite and precise. */
#define GUARD 1048576.0

/* Per-polygon clipping may multiply the corner count by at most 1.5 for each
 * of the 5 planes (near and four guard lines): 1.5^5 < 8. */
#define CLIP_GROWTH 8
#define CLIP_SLACK 8

/* ---------------------------------------------------------------- stage 1: points */

typedef struct {
    double cx, cy, cz, cw;    /* clip coordinates */
    double sx, sy, sz;        /* screen x, y and NDC depth, when not OUT_NEAR or BAD */
    double light;             /* lit intensity before the polygon colour (SMOOTH) */
    uint32_t code;
    int32_t row;              /* ceil(sy − ½) clamped to 0..height, when code has no
                               * OUT_NEAR, NEEDS_GUARD or BAD: edge_rows() of a
                               * polygon that needs no clipping, without a ceil */
} vertex_t;

/* A closed surface's sums for the frame (see find_back_faces). */
typedef struct {
    double zref;            /* the depth of its first corner: volumes are summed relative to it */
    double volume, scale;   /* six times its signed volume in screen space, and Σ|terms| */
    uint32_t codes;         /* the outcodes of its corners, OR-ed */
    int32_t seen;
} solid_t;

/* ---------------------------------------------------------------- stage 2: the edge table */

/* A polygon corner on its way through clipping: clip coordinates, or after
 * the divide screen x, y, NDC depth (w unused); colour in 0..255. */
typedef struct {
    double x, y, z, w;
    double r, g, b;
    int32_t row;          /* the point's row, for a polygon that needs no clipping */
} corner_t;

/* An edge from its top endpoint (x0, y0) down to row_end; at a row centre yc
 * its crossing is x0 + (yc − y0)·dxdy, and likewise for depth and colour. */
typedef struct {
    double x0, y0, dxdy;
    double z0, dzdy;
    double c0[3], dcdy[3];
    int32_t poly, row_end;
} edge_t;

/* A y-monotone polygon: every scan line it crosses meets it in exactly two
 * crossings, one on each of its two chains of edges (the ring from its top
 * corner forward, and backward, to its bottom).  Its edges that cross row
 * centres are stored top to bottom, chain A at [edge, edge + na), chain B
 * right after it, each chain's edges covering the rows [row_first,
 * row_last) once and in order. */
typedef struct {
    int32_t edge, na;
    int32_t row_first, row_last;
} mono_t;

/* The edge table is made in one pass over the polygons, with a second only
 * for the few that are not y-monotone.  A monotone polygon's record and its
 * chains' edges are written as soon as it is met (the edges one after the
 * other from the start of `edge`, the records in polygon order into
 * `mono_made`), while the records are counted by first row; once every
 * polygon is seen, the records move into their rows' slices of `mono`,
 * which keeps polygon order within a row.  The other polygons' edges are
 * only counted by the row they start on in the first pass, and written
 * into their row's slice, after the monotone polygons' edges, in a second
 * pass over just those polygons (`deferred`).  So the entries that join the
 * scan on a row are read in order from one stretch of memory, and those
 * active together lie near each other, instead of being chased one by one
 * through a linked list across the whole table (on the 20,000-polygon
 * benchmark torus the table is ~6 MB, more than the L2 cache). */
typedef struct {
    edge_t *edge;
    int32_t *start;         /* height + 2: the first edge of each row's slice */
    int32_t *fill;          /* height: the next free slot of each slice, from its end */
    size_t count, cap;      /* count: the other polygons' edges, counted */
    int32_t height;
    int counting;           /* first pass: count the other polygons' edges into start[row + 1] only */
    mono_t *mono;           /* the monotone polygons: bucketed by first row like the edges */
    mono_t *mono_made;      /* the same, in the order they were made (polygon order) */
    int32_t *mono_start;    /* height + 2 */
    size_t mono_edges;      /* edges of monotone polygons, from the start of `edge` */
    int32_t n_mono;
    int32_t *deferred;      /* n_polys: the polygons of the second pass */
    int32_t n_deferred;
} edge_table_t;

/* ---------------------------------------------------------------- stage 3: active lists and spans */

/* An entry of the active edge list: what the per-row update and the sort
 * need, next to each other. */
typedef struct {
    double x, dxdy;
    int32_t row_end, edge;
} active_edge_t;

/* An active monotone polygon: the current edge of each chain, its crossing
 * at this row's centre and its step; the list is kept in order of xl, the
 * smaller of the two crossings. */
typedef struct {
    double xl;
    double xa, dxa, xb, dxb;
    int32_t ea, enda, eb, endb;
    int32_t row_last, poly;
} mono_active_t;

/* A span of one polygon on the current line: its two crossings (x, depth
 * and colour of the left end, then of the right), then the pixel columns
 * [i0, i1) it covers and its depth at i0's centre and per pixel.  The
 * colour steps are worked out only for the runs that get painted: many
 * spans are hidden. */
enum { END_X, END_Z, END_FIELDS };
typedef struct {
    double end[2][END_FIELDS];   /* [0]: the left crossing, [1]: the right */
    const edge_t *edge[2];       /* their edges, for the colours at the crossings */
    double inv_dx;               /* 1 / (xr − xl) */
    double z, dz;
    double first;                /* i0 as a double, for depth_at() */
    int32_t i0, i1;
    int32_t poly, closed;        /* closed: the right crossing came */
} span_t;

/* ---------------------------------------------------------------- stage 5: anti-aliasing */

/* A polygon's depth on the screen, z = a·x + b·y + c (raster_coverage.c). */
typedef struct {
    double a, b, c;
} aa_plane_t;

/* The rows of bits the anti-aliasing keeps as it goes down the picture:
 * three of pairs side by side, two of pairs one above the other, and the
 * pixels remade in two rows. */
#define AA_BIT_ROWS 7

/* 64-bit words a row of bits takes, with one to spare at its end. */
static inline size_t aa_words(int32_t width) { return (size_t)width / 64 + 2; }

/* ---------------------------------------------------------------- the frame */

/* The workspace, laid out by lay_out() (raster_workspace.c). */
typedef struct {
    vertex_t *vertex;       /* n_points */
    solid_t *solid;         /* n_solids */
    uint8_t *back;          /* n_polys: nonzero for a back face to drop (find_back_faces) */
    edge_t *edge;           /* edge_cap */
    active_edge_t *ael;     /* edge_cap each: the active edge list, its merge target, */
    active_edge_t *ael_next;
    active_edge_t *fresh;   /* and the edges that join it on a row */
    span_t *span;           /* span_cap */
    int32_t *active;        /* span_cap: spans under the sweep */
    double *depth;          /* span_cap: their depths at the sweep's pixel */
    int32_t *bucket;        /* height + 2: where each row's edges start in the edge table
                             * (the last entry only absorbs counts of edges with no rows) */
    int32_t *fill;          /* height: filling those slices */
    int32_t *open;          /* n_polys: the span a polygon has open on this line, or −1 */
    mono_t *mono;           /* n_polys: the monotone polygons, by first row */
    mono_t *mono_made;      /* n_polys: the same in polygon order, as they are made */
    int32_t *deferred;      /* n_polys: the polygons whose edges the edge table's second pass makes */
    int32_t *mono_bucket;   /* height + 2: where each row's monotone polygons start */
    int32_t *mono_fill;     /* height */
    mono_active_t *mact;    /* n_polys each: the active monotone polygons, the merge */
    mono_active_t *mact_next; /* target, and those that join on a row */
    mono_active_t *mfresh;
    span_t *mspan;          /* n_polys: the monotone polygons' spans on this line */
    span_t *aspan;          /* span_cap + n_polys: both kinds of span, merged by i0 */
    corner_t *ring_a;       /* ring_cap each: clipping ping-pong */
    corner_t *ring_b;
    uint8_t *bg_row;        /* width × 3: the background, for memcpy */
    aa_plane_t *aa_plane;   /* n_polys: depth planes, made when first needed in a frame */
    uint8_t *aa_ready;      /* n_polys: which of them are made */
    uint8_t *aa_rows;       /* 2 × width × 3: the scan's rows above and at the pixel */
    int32_t *extent;        /* height × 2: the columns [first, last) of each row that
                             * are not background, as the scan paints them */
    uint64_t *aa_bits;      /* AA_BIT_ROWS × aa_words: where neighbouring centres show
                             * things that do not join (raster_coverage.c) */
    int32_t *aa_ids;        /* width × height: the id buffer anti-aliasing reads when
                             * the caller asked for none (rows of `width` ids) */
    size_t aa_words;
    size_t edge_cap, ring_cap;
} layout_t;

/* Where the frame is painted. */
typedef struct {
    uint8_t *rgb;
    int32_t *ids;
    int32_t width, height, stride;
    uint8_t bg[3];
    int bg_grey;            /* the three bytes of bg are equal */
    int smooth;
    int ids_margins;        /* 0: the background left and right of each row's painted
                             * columns (and wholly background rows) gets no ids — the
                             * anti-aliasing's own buffer, which marks only the few
                             * it reads (raster_coverage.c) */
} target_t;

/* ---------------------------------------------------------------- helpers */

/* ceil() for |v| < 2^62, which every screen coordinate is after the guard
 * clip: inline, where the library call is not (no SSE4.1 in the baseline). */
static inline double ceil_bounded(double v)
{
    double t = (double)(int64_t)v;
    /* Added, not branched on: whether a crossing rounds up is data that the
     * branch predictor cannot learn, and a miss costs more than the add. */
    return t + (t < v ? 1.0 : 0.0);
}

static inline double clamp01(double v)
{
    return v > 0.0 ? (v < 1.0 ? v : 1.0) : 0.0; /* NaN → 0 */
}

/* ---------------------------------------------------------------- how the stages call one another */

/* raster_workspace.c: lays the workspace out from `base` (NULL: only
 * measures); returns the bytes needed, or 0 when a count is negative or the
 * total overflows. */
static size_t lay_out(layout_t *L, unsigned char *base, int32_t n_points, int32_t n_corners, int32_t n_polys,
                      int32_t max_poly_corners, int32_t n_solids, int32_t width, int32_t height);

/* raster_checks.c: MOP_OK, or the status of the first fault found. */
static int check_frame(const mop_canvas *canvas, const mop_mesh *mesh, const mop_view *view,
                       const mop_workspace *workspace);
static int check_mesh(const mop_mesh *mesh, int shading, int points_later, int32_t *max_corners);
static int points_finite(const mop_mesh *mesh);

/* raster_points.c: stage 1, and the FLAT colour of a polygon.
 * transform_points() returns whether the points, and in SMOOTH their
 * normals, are finite numbers; with MOP_POINTS_CHECKED 0 it does not look
 * (they were checked before) and returns 1. */
#define MOP_POINTS_CHECKED MOP_SSE2
static int transform_points(const mop_mesh *mesh, const mop_view *view, vertex_t *vertex,
                             double width, double height);
static double lit_polygon(const mop_view *view, const mop_mesh *mesh, int32_t s, int32_t e);

/* raster_back_faces.c: marks in L->back the back faces of closed surfaces. */
static void find_back_faces(const mop_mesh *mesh, const layout_t *L);

/* raster_edge_table.c: stage 2; and whether a polygon is y-monotone. */
static int build_edge_table(const mop_mesh *mesh, const mop_view *view, const layout_t *L, edge_table_t *T,
                            int32_t width, int32_t height);
static int monotone_points(const vertex_t *vertex, const int32_t *index, int n);

/* raster_spans.c: stages 3 and 4 (through sweep()) for every scan line. */
static void scan(const target_t *t, const layout_t *L, const edge_table_t *T, int32_t n_polys);

/* raster_segments.c: stage 4 for one line's spans, sorted by i0. */
static void sweep(const target_t *t, const uint8_t *bg_row, int32_t row, const span_t *span, int n_spans,
                  int32_t *active, double *depth, int32_t *extent);

/* raster_paint.c: pixels [a, b) of a row, from a span or the background. */
static void fill_rgb(uint8_t *dst, int n, uint8_t r, uint8_t g, uint8_t b);
static void paint_span(const target_t *t, int32_t row, int a, int b, const span_t *s);
static void paint_background(const target_t *t, const uint8_t *bg_row, int32_t row, int a, int b);
static void paint_margin(const target_t *t, const uint8_t *bg_row, int32_t row, int a, int b);
static void paint_background_rows(const target_t *t, const uint8_t *bg_row, int32_t first, int32_t last);

/* raster_coverage.c: stage 5, anti-aliasing the scan's picture with its id buffer. */
static void antialias(const target_t *t, const mop_mesh *mesh, const mop_view *view, const layout_t *L);

/* raster_wire.c: WIRE, in place of stages 2–4. */
static void draw_wire(const target_t *t, const mop_mesh *mesh, const vertex_t *vertex);

#endif /* MOP_RASTER_INTERNAL_H */
