/* raster.c — the Watkins scan-line renderer declared in raster.h.
 *
 * mop_render() makes a frame in four stages; each has a file of its own,
 * included below, and raster_internal.h holds what they hand on:
 *
 *   1. Points (raster_points.c): every point once — its clip coordinates,
 *      an outcode, its screen position and, in SMOOTH, its lit intensity.
 *      The back faces of closed surfaces are marked to be left out
 *      (raster_back_faces.c).
 *   2. The edge table (raster_edge_table.c): a polygon is rejected by its
 *      outcodes, lit at its corners, clipped against the near plane in
 *      homogeneous space and divided through, clipped in 2-D to a guard
 *      band when its screen coordinates are absurd, and dropped when it has
 *      no area that rounding cannot tip.  A y-monotone polygon (every
 *      triangle, nearly every quad) becomes one record at its first scan
 *      line, with its left and right chains of edges; any other polygon's
 *      edges are bucketed by the line they start on.  The table is made in
 *      one pass (the others' edges are counted in it and written in a
 *      second pass over just those polygons), and each line's entries are
 *      read from one stretch of memory.
 *   3. Active lists and spans (raster_spans.c), line by line: the monotone
 *      polygons that start on the line join the list of active ones, whose
 *      chains step on by their slopes, and each gives one span between its
 *      two crossings; the other polygons' edges join the active edge list,
 *      whose crossings pair up even-odd into spans.  Both lists stay in x
 *      order from line to line.  Each span is clamped once to the image and
 *      to the far plane, and the two kinds merge by their first pixel.
 *   4. Visible segments (raster_segments.c): the line is swept from left to
 *      right and cut only where the visible span changes — a span ends,
 *      starts in front, or crosses in front in depth — and each segment is
 *      painted at once (raster_paint.c), Gouraud-shaded in fixed point, so
 *      every pixel is written once.  It is not a z-buffer: no depth is kept
 *      per pixel.
 *
 *   5. Anti-aliasing (raster_coverage.c), when asked for: each pixel whose
 *      neighbouring centres show more than one polygon is remade from the
 *      exact areas of the pixel those polygons cover, nearest first.
 *
 * WIRE draws every edge as a line instead of stages 2–5 (raster_wire.c).
 * mop_yuv420p() converts a finished picture for a movie's encoder
 * (raster_yuv.c).
 * C checks everything it is given before it writes (raster_checks.c), and
 * allocates nothing: the caller's workspace is cut into the arrays above
 * (raster_workspace.c).
 *
 * Invariants that make seams exact: an edge's crossings are computed only
 * from its two endpoints, ordered by y, and its first line, so two polygons
 * that share an edge get bit-identical crossings; clipped vertices are
 * always interpolated from the inside endpoint, so they are identical too;
 * spans are half-open on the right and edges half-open at the bottom.
 * build_c.py turns off fused multiply-add contraction so that the same
 * expression compiles the same way everywhere.
 *
 * The stage files are not compiled alone: this file includes them, so the
 * renderer is one translation unit (a unity build) and the compiler inlines
 * across stages as it must for speed (docs/renderer.md, "The source"). */

#include "raster_internal.h"

#include "raster_workspace.c"
#include "raster_checks.c"
#include "raster_points.c"
#include "raster_back_faces.c"
#include "raster_edge_table.c"
#include "raster_spans.c"
#include "raster_segments.c"
#include "raster_paint.c"
#include "raster_coverage.c"
#include "raster_wire.c"
#include "raster_yuv.c"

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
    case MOP_ERR_ARGUMENT: return "a missing buffer, a negative count, an unknown shading mode or anti-aliasing without an id buffer in a picture whose stride is not its width";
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

static uint8_t to_byte(double c) { return (uint8_t)(255.0 * clamp01(c) + 0.5); }

static void paint_all_background(const target_t *t, const uint8_t *bg_row)
{
    for (int32_t row = 0; row < t->height; ++row) paint_background(t, bg_row, row, 0, t->width);
}

int mop_render(mop_canvas canvas, const mop_mesh *mesh, const mop_view *view, mop_workspace workspace)
{
    int status = check_frame(&canvas, mesh, view, &workspace);
    if (status != MOP_OK) return status;
    int32_t max_corners = 0;
    status = check_mesh(mesh, view->shading, MOP_POINTS_CHECKED, &max_corners);
    if (status != MOP_OK) return status;
    layout_t L;
    size_t need = lay_out(NULL, NULL, mesh->n_points, mesh->n_corners, mesh->n_polys, max_corners,
                          mesh->n_solids, canvas.width, canvas.height);
    if (need == 0 || workspace.size < need)
        /* A number that is not finite is reported first, as ever. */
        return MOP_POINTS_CHECKED && !points_finite(mesh) ? MOP_ERR_NONFINITE : MOP_ERR_WORKSPACE;
    lay_out(&L, (unsigned char *)workspace.base, mesh->n_points, mesh->n_corners, mesh->n_polys, max_corners,
            mesh->n_solids, canvas.width, canvas.height);

    target_t t = {canvas.rgb, canvas.ids, canvas.width, canvas.height, canvas.stride,
                  {to_byte(view->background[0]), to_byte(view->background[1]), to_byte(view->background[2])},
                  0, view->shading == MOP_SMOOTH, 1};
    t.bg_grey = t.bg[0] == t.bg[1] && t.bg[1] == t.bg[2];
    if (view->antialias && view->shading != MOP_WIRE && canvas.ids == NULL) {
        /* Anti-aliasing reads an id buffer: its own, where it marks only the
         * background it reads, not the whole picture's. */
        t.ids = L.aa_ids;
        t.ids_margins = 0;
    }
    fill_rgb(L.bg_row, canvas.width, t.bg[0], t.bg[1], t.bg[2]);

    /* 1. */
    if (!transform_points(mesh, view, L.vertex, (double)canvas.width, (double)canvas.height))
        return MOP_ERR_NONFINITE;   /* nothing is painted yet */
    if (view->shading == MOP_WIRE) {
        paint_all_background(&t, L.bg_row);
        draw_wire(&t, mesh, L.vertex);
        return MOP_OK;
    }
    if (mesh->poly_solid != NULL)
        find_back_faces(mesh, &L);
    else
        memset(L.back, 0, (size_t)mesh->n_polys);
    /* 2. */
    edge_table_t T;
    status = build_edge_table(mesh, view, &L, &T, canvas.width, canvas.height);
    if (status != MOP_OK) {
        /* Unreachable with a workspace of the size asked for; the canvas is
         * left as the background, never half-drawn. */
        paint_all_background(&t, L.bg_row);
        return status;
    }
    /* 3 and 4. */
    scan(&t, &L, &T, mesh->n_polys);
    /* 5. */
    if (view->antialias) antialias(&t, mesh, view, &L);
    return MOP_OK;
}
