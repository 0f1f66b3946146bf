/* raster.h — MOP's picture processor: a Watkins scan-line hidden-surface
 * renderer with Gouraud shading (docs/design.md, Camera, projection and light; docs/renderer.md).
 *
 * WHAT
 *   One call, mop_render(), turns a posed frame into pixels: it lights every
 *   point, transforms it to clip space, clips each polygon against the near
 *   plane, and then scans the picture line by line.  A y-monotone polygon
 *   (most of them) has one span a line, between its left and right chains
 *   of edges, which are walked as the line moves down; other polygons'
 *   edges are bucketed by their first scan line and kept in an active edge
 *   list, their crossings at the pixel-centre y paired even-odd into spans.
 *   The line is cut into segments at span ends and at depth crossings, and
 *   each segment is painted by the nearest polygon.  It is not a z-buffer:
 *   no depth is stored per pixel.
 *
 *   Shading (mop_view.shading):
 *     MOP_SMOOTH  Gouraud: a colour per vertex, interpolated along the edges
 *                 and then along each span (linearly in screen space).
 *     MOP_FLAT    one colour per polygon, lit with its Newell normal.
 *     MOP_WIRE    the polygon edges only, 1 px wide, in the object colour at
 *                 full intensity, with no hidden-line removal.
 *   Vertex (or polygon) colour = clamp(AMBIENT + INTENSITY·max(0, n·l)) ×
 *   polygon colour, each channel clamped to 0..1; n is flipped when it faces
 *   away from the eye (two-sided lighting).
 *
 *   Coverage: a pixel belongs to a polygon when its centre lies inside the
 *   projected polygon (even-odd rule), with the top-left rule for centres
 *   that fall exactly on an edge, so two polygons that share an edge never
 *   both draw, nor both miss, a pixel of the seam.  Screen x = (ndc_x+1)/2·W,
 *   y = (1−ndc_y)/2·H, row 0 at the top; depth is NDC z, smaller is nearer,
 *   and a pixel whose depth is beyond the far plane (z > 1) is not covered.
 *
 * HOW IT IS BUILT
 *   By cffi, from `pip install .` (or `pip install -e .`): setup.py names
 *   csrc/build_c.py:raster in cffi_modules, which compiles raster.c into
 *   the extension mop.runtime._raster with -O2.  raster.c includes the
 *   files of the renderer's stages (raster_*.c, raster_internal.h), so the
 *   renderer is one translation unit.  The declarations cffi sees are in
 *   raster.cdef (kept in step with this header; cffi checks every struct
 *   and constant against it at compile time).  MOP_ASAN=1 in the
 *   environment adds AddressSanitizer and UBSan (`make asan`);
 *   MOP_NO_SIMD=1 builds the scalar code that CPUs without SSE2 get, which
 *   paints the same bytes (`make scalar`).  Never build it by hand.
 *
 * HOW TO USE IT
 *   The caller owns every buffer: C allocates nothing.
 *
 *       size_t need = mop_workspace_size(n_points, n_corners, n_polys,
 *                                        max_poly_corners, n_solids, width, height);
 *       mop_workspace ws = { malloc(need), need };
 *       mop_canvas canvas = { rgb, ids_or_NULL, width, height, width,
 *                             rgb_bytes, ids_count };
 *       int status = mop_render(canvas, &mesh, &view, ws);
 *       if (status != MOP_OK) puts(mop_status_text(status));
 *
 *   The workspace can be reused for every frame whose counts are no larger.
 *   Every pixel of the canvas (and of the id buffer) is written, so it need
 *   not be cleared.  mop_render() checks the polygon table (offsets and
 *   point indices; once, if mop_prepare_mesh() sealed it), that every
 *   number given is finite, and every buffer length before it writes
 *   anything, and returns a status code instead of writing outside a
 *   buffer; non-finite results of the arithmetic (from absurd but finite
 *   coordinates) drop the polygon.  runtime/raster.py is the Python
 *   wrapper: it leaves the number checks to C on every frame and, when C
 *   refuses one, finds the exact fault for its MopError.
 */
#ifndef MOP_RASTER_H
#define MOP_RASTER_H

#include <stddef.h>
#include <stdint.h>

/* Bumped whenever a struct or a signature below changes; runtime/raster.py
 * refuses to run against a module built from another version. */
#define MOP_RASTER_ABI_VERSION 5

/* The largest width or height accepted. */
#define MOP_MAX_SIZE 16384

enum mop_status {
    MOP_OK = 0,
    MOP_ERR_ARGUMENT = 1,   /* a NULL pointer, a negative count, an unknown shading,
                             * anti-aliasing without an id buffer in a picture whose
                             * stride is not its width */
    MOP_ERR_SIZE = 2,       /* width or height outside 1..MOP_MAX_SIZE, or stride < width */
    MOP_ERR_BUFFER = 3,     /* the rgb or id buffer is smaller than height × stride */
    MOP_ERR_POLYGON = 4,    /* poly_start is not 0, non-decreasing, ending at n_corners */
    MOP_ERR_INDEX = 5,      /* a polygon names a point outside 0..n_points−1 */
    MOP_ERR_WORKSPACE = 6,  /* the workspace is smaller than mop_workspace_size() */
    MOP_ERR_SOLID = 7,      /* poly_solid names a surface outside −1..n_solids−1 */
    MOP_ERR_NONFINITE = 8   /* a point, normal or colour is an infinity or a NaN */
};

enum mop_shading { MOP_SMOOTH = 0, MOP_FLAT = 1, MOP_WIRE = 2 };

/* The picture: `height` rows of `stride` pixels, 3 bytes (r, g, b) a pixel;
 * the optional id buffer has the same shape with one int32 a pixel: the
 * index of the visible polygon, or −1 for the background.  Passed by value. */
typedef struct mop_canvas {
    uint8_t *rgb;
    int32_t *ids;           /* NULL: no id buffer */
    int32_t width, height, stride;
    size_t rgb_size;        /* bytes available at rgb */
    size_t ids_size;        /* int32 elements available at ids */
} mop_canvas;

/* The posed scene, in world coordinates.  Polygon p's corners are the points
 * poly_vertices[poly_start[p]] .. poly_vertices[poly_start[p+1] − 1].
 *
 * poly_solid (optional) names, for each polygon, the closed surface it belongs
 * to (0..n_solids−1), or −1.  A closed surface is a set of polygons, each
 * with three or more distinct corners, in which every edge a→b of one
 * polygon is the edge b→a of exactly one other: closed and consistently
 * oriented (either way round).  Its back faces are never seen, so they are
 * not scanned (raster_back_faces.c) whenever the whole surface is in
 * front of the near plane; the picture is the same as with every face drawn,
 * as long as the surface does not pass through itself.  runtime/solids.py
 * finds them; a wrong table gives a wrong picture, never a crash.
 *
 * A film renders one polygon table frame after frame: mop_prepare_mesh()
 * checks the table (poly_vertices, poly_start, poly_solid and the counts)
 * once and seals the struct, and mop_render() then checks only the frame's
 * own numbers (points, normals, colours).  The seal is a hash of the table's
 * pointers and counts, so a struct whose table was swapped or recounted
 * since is checked in full again; the arrays themselves must not change
 * while sealed (runtime/raster.py's Mesh owns read-only copies).  A struct
 * that was never prepared (max_corners and seal zero) is checked in full on
 * every call. */
typedef struct mop_mesh {
    const double *points;         /* n_points × 3 */
    const double *normals;        /* n_points × 3 vertex normals; may be NULL unless MOP_SMOOTH */
    const int32_t *poly_vertices; /* n_corners point indices */
    const int32_t *poly_start;    /* n_polys + 1 offsets into poly_vertices */
    const double *poly_colors;    /* n_polys × 3, r g b */
    int32_t n_points, n_corners, n_polys;
    const int32_t *poly_solid;    /* n_polys entries in −1..n_solids−1; may be NULL */
    int32_t n_solids;
    int32_t max_corners;          /* set by mop_prepare_mesh: the most corners of any polygon */
    uint64_t seal;                /* set by mop_prepare_mesh; 0: not prepared */
} mop_mesh;

/* How the frame is seen and lit. */
typedef struct mop_view {
    double clip_from_world[16];   /* projection · view, row-major: clip = M · (x, y, z, 1) */
    double eye[3];                /* for two-sided lighting */
    double light[3];              /* unit vector toward the light */
    double ambient, intensity;
    double background[3];         /* r g b in 0..1 (clamped) */
    int32_t shading;              /* enum mop_shading */
    int32_t antialias;            /* nonzero: edges by exact pixel coverage (not in WIRE);
                                   * it reads the scan's ids, in the canvas's id buffer
                                   * or, without one (stride = width), in the workspace */
} mop_view;

/* Scratch memory owned by the caller. */
typedef struct mop_workspace {
    void *base;
    size_t size;
} mop_workspace;

int32_t mop_abi_version(void);

/* Bytes of workspace mop_render() needs for a scene of these counts
 * (max_poly_corners: the most corners of any one polygon; n_solids: the
 * mesh's); 0 when a count is negative or the size does not fit in a size_t. */
size_t mop_workspace_size(int32_t n_points, int32_t n_corners, int32_t n_polys,
                          int32_t max_poly_corners, int32_t n_solids, int32_t width, int32_t height);

/* Check the mesh's polygon table and seal it (see mop_mesh); returns MOP_OK
 * or the status mop_render() would give for that table, and leaves the seal
 * 0 on an error.  The frame's numbers need not be set yet. */
int mop_prepare_mesh(mop_mesh *mesh);

/* Render one frame; returns MOP_OK or an enum mop_status code.  On an error
 * nothing has been written to the canvas. */
int mop_render(mop_canvas canvas, const mop_mesh *mesh, const mop_view *view,
               mop_workspace workspace);

/* A picture of `height` rows of `stride` pixels, 3 bytes (r, g, b) each
 * (rgb_size bytes in all), as a movie's H.264 encoder takes it: yuv420p,
 * BT.601 limited range, the Y plane then Cb then Cr, each colour plane the
 * mean of 2×2 blocks, written one after the other at `planes`.  An odd width
 * or height is padded to even by repeating the last column or row, so the
 * planes hold w2·h2 + 2·(w2/2)·(h2/2) bytes, w2 and h2 the padded sizes.
 * Returns MOP_OK, MOP_ERR_ARGUMENT (a NULL pointer), MOP_ERR_SIZE or
 * MOP_ERR_BUFFER (a buffer too small); on an error nothing is written. */
int mop_yuv420p(const uint8_t *rgb, int32_t width, int32_t height, int32_t stride, size_t rgb_size,
                uint8_t *planes, size_t planes_size);

/* A one-line English description of a status code. */
const char *mop_status_text(int status);

#endif /* MOP_RASTER_H */
