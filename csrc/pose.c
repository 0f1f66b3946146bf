/* pose.c — the per-frame pose; pose.h says what it computes and how to call it.
 *
 * Transforms are handled as the top three rows of a 4×4 row-major matrix
 * (12 doubles): the bottom row of every transform here is 0 0 0 1, so it is
 * never multiplied, only written out once per world transform. */

#include "pose.h"

#include <math.h>
#include <stddef.h>

/* The same double as Python's math.pi / 180.0 (both correctly rounded). */
static const double DEGREE = 3.14159265358979323846 / 180.0;

int32_t mop_pose_abi_version(void) { return MOP_POSE_ABI_VERSION; }

/* ------------------------------------------------------------------ checks */

/* An offset table of n + 1 entries from 0 up to total, never decreasing: then
 * start[i] .. start[i+1] is a valid range of the table it indexes. */
static int offsets_ok(const int32_t *start, int32_t n, int32_t total)
{
    if (start[0] != 0 || start[n] != total)
        return 0;
    for (int32_t i = 0; i < n; i++)
        if (start[i + 1] < start[i])
            return 0;
    return 1;
}

static int indices_ok(const int32_t *index, int32_t n, int32_t limit)
{
    for (int32_t i = 0; i < n; i++)
        if (index[i] < 0 || index[i] >= limit)
            return 0;
    return 1;
}

int mop_pose_check(const mop_pose_model *m)
{
    if (m == NULL)
        return MOP_POSE_ERR_ARGUMENT;
    if (m->n_objects < 0 || m->n_axes < 0 || m->n_points < 0 || m->n_polys < 0
        || m->n_corners < 0 || m->n_incidences < 0)
        return MOP_POSE_ERR_ARGUMENT;
    /* The offset tables are never empty; the others may be NULL only when empty. */
    if (m->slot_axis_start == NULL || m->poly_start == NULL || m->vertex_start == NULL)
        return MOP_POSE_ERR_ARGUMENT;
    if ((m->n_objects && (m->slot_object == NULL || m->slot_father == NULL))
        || (m->n_axes && (m->slot_axes == NULL || m->axis_basis == NULL))
        || (m->n_points && (m->rest == NULL || m->point_object == NULL))
        || (m->n_corners && m->poly_vertices == NULL)
        || (m->n_incidences && m->vertex_polys == NULL))
        return MOP_POSE_ERR_ARGUMENT;

    if (!indices_ok(m->slot_object, m->n_objects, m->n_objects))
        return MOP_POSE_ERR_TREE;
    /* A father in an earlier slot has its world transform written before any
     * child reads it. */
    for (int32_t s = 0; s < m->n_objects; s++)
        if (m->slot_father[s] < -1 || m->slot_father[s] >= s)
            return MOP_POSE_ERR_TREE;
    if (!offsets_ok(m->slot_axis_start, m->n_objects, m->n_axes)
        || !indices_ok(m->slot_axes, m->n_axes, m->n_axes))
        return MOP_POSE_ERR_AXES;
    if (!indices_ok(m->point_object, m->n_points, m->n_objects))
        return MOP_POSE_ERR_POINTS;
    if (!offsets_ok(m->poly_start, m->n_polys, m->n_corners)
        || !indices_ok(m->poly_vertices, m->n_corners, m->n_points))
        return MOP_POSE_ERR_POLYGON;
    if (!offsets_ok(m->vertex_start, m->n_points, m->n_incidences)
        || !indices_ok(m->vertex_polys, m->n_incidences, m->n_polys))
        return MOP_POSE_ERR_INCIDENCE;
    return MOP_POSE_OK;
}

/* ------------------------------------------------------------------ posing */

/* out = a · b, all three the top rows of 4×4 transforms; out is neither. */
static void compose(const double *restrict a, const double *restrict b, double *restrict out)
{
    for (int i = 0; i < 3; i++) {
        const double *r = a + 4 * i;
        for (int j = 0; j < 4; j++)
            out[4 * i + j] = r[0] * b[j] + r[1] * b[4 + j] + r[2] * b[8 + j];
        out[4 * i + 3] += r[3];
    }
}

/* Rodrigues about the axis: B0 + sin θ·B1 + (1 − cos θ)·B2. */
static void axis_transform(const double *restrict basis, double degrees, double *restrict out)
{
    double theta = degrees * DEGREE;
    double s = sin(theta), omc = 1.0 - cos(theta);
    for (int j = 0; j < 12; j++)
        out[j] = basis[j] + s * basis[12 + j] + omc * basis[24 + j];
}

static void world_transforms(const mop_pose_model *m, const mop_pose_frame *f)
{
    for (int32_t s = 0; s < m->n_objects; s++) {
        int32_t object = m->slot_object[s];
        double local[12] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
        for (int32_t k = m->slot_axis_start[s]; k < m->slot_axis_start[s + 1]; k++) {
            int32_t a = m->slot_axes[k];
            double turn[12], product[12];
            axis_transform(m->axis_basis + 36 * (ptrdiff_t)a, f->angles[a], turn);
            compose(local, turn, product);
            for (int j = 0; j < 12; j++)
                local[j] = product[j];
        }
        /* T(d) · M only adds d to M's translation column. */
        const double *d = f->translations + 3 * (ptrdiff_t)object;
        local[3] += d[0];
        local[7] += d[1];
        local[11] += d[2];

        double *w = f->world + 16 * (ptrdiff_t)object;
        int32_t father = m->slot_father[s];
        if (father < 0) {
            for (int j = 0; j < 12; j++)
                w[j] = local[j];
        } else {
            compose(f->world + 16 * (ptrdiff_t)m->slot_object[father], local, w);
        }
        w[12] = 0.0;
        w[13] = 0.0;
        w[14] = 0.0;
        w[15] = 1.0;
    }
}

static void posed_points(const mop_pose_model *m, const mop_pose_frame *f)
{
    const double *rest = m->rest;
    double *out = f->points;
    for (int32_t i = 0; i < m->n_points; i++) {
        const double *w = f->world + 16 * (ptrdiff_t)m->point_object[i];
        const double *r = rest + 3 * (ptrdiff_t)i;
        double *p = out + 3 * (ptrdiff_t)i;
        for (int c = 0; c < 3; c++)
            p[c] = (w[4 * c] * r[0] + w[4 * c + 1] * r[1] + w[4 * c + 2] * r[2]) + w[4 * c + 3];
    }
}

/* v / |v|, or zero where |v| ≤ floor: a vector no longer than the rounding
 * of the sums that made it has no direction (pose.h), and a zero vector stays
 * zero; NaN fails the comparison and stays NaN.  One division and three
 * products rather than three divisions, which would take most of a frame's
 * time: the result differs from v / |v| by an ulp at most. */
static void unit_above(double x, double y, double z, double floor, double *out)
{
    double length = sqrt(x * x + y * y + z * z);
    if (length <= floor) {
        out[0] = out[1] = out[2] = 0.0;
        return;
    }
    double inverse = 1.0 / length;
    out[0] = x * inverse;
    out[1] = y * inverse;
    out[2] = z * inverse;
}

/* Newell: n_c = Σ (v_{c+1} − w_{c+1}) (v_{c+2} + w_{c+2}) over the edges v → w,
 * in the order the polygon lists them, the closing edge last.  Each term is
 * a product of coordinates, so its rounding grows with the squares of the
 * corners' coordinates, not with the polygon's area: the floor below which
 * the vector is that rounding is MOP_POSE_FLAT times Σ |corner|². */
static void polygon_normals(const mop_pose_model *m, const mop_pose_frame *f)
{
    const double *pts = f->points;
    const int32_t *corner = m->poly_vertices;
    for (int32_t p = 0; p < m->n_polys; p++) {
        int32_t first = m->poly_start[p], end = m->poly_start[p + 1];
        double nx = 0.0, ny = 0.0, nz = 0.0, size = 0.0;
        if (end > first) {
            /* Each corner is fetched once, as the end of one edge and kept as
             * the start of the next. */
            double x0 = pts[3 * (ptrdiff_t)corner[first]], y0 = pts[3 * (ptrdiff_t)corner[first] + 1],
                   z0 = pts[3 * (ptrdiff_t)corner[first] + 2];
            double vx = x0, vy = y0, vz = z0;
            size = x0 * x0 + y0 * y0 + z0 * z0;
            for (int32_t k = first + 1; k < end; k++) {
                const double *w = pts + 3 * (ptrdiff_t)corner[k];
                double wx = w[0], wy = w[1], wz = w[2];
                size += wx * wx + wy * wy + wz * wz;
                nx += (vy - wy) * (vz + wz);
                ny += (vz - wz) * (vx + wx);
                nz += (vx - wx) * (vy + wy);
                vx = wx, vy = wy, vz = wz;
            }
            nx += (vy - y0) * (vz + z0);
            ny += (vz - z0) * (vx + x0);
            nz += (vx - x0) * (vy + y0);
        }
        unit_above(nx, ny, nz, MOP_POSE_FLAT * size, f->poly_normals + 3 * (ptrdiff_t)p);
    }
}

/* A gather per vertex, each polygon once, in increasing polygon order.  The
 * sum of k unit normals that cancel (two polygons folded face to face) is
 * rounding, up to about k ulps long: below MOP_POSE_FLAT · k it is zero. */
static void vertex_normals(const mop_pose_model *m, const mop_pose_frame *f)
{
    const double *pn = f->poly_normals;
    const int32_t *poly = m->vertex_polys;
    for (int32_t i = 0; i < m->n_points; i++) {
        double x = 0.0, y = 0.0, z = 0.0;
        for (int32_t k = m->vertex_start[i]; k < m->vertex_start[i + 1]; k++) {
            const double *n = pn + 3 * (ptrdiff_t)poly[k];
            x += n[0];
            y += n[1];
            z += n[2];
        }
        unit_above(x, y, z, MOP_POSE_FLAT * (double)(m->vertex_start[i + 1] - m->vertex_start[i]),
                   f->normals + 3 * (ptrdiff_t)i);
    }
}

void mop_pose(const mop_pose_model *model, const mop_pose_frame *frame)
{
    world_transforms(model, frame);
    posed_points(model, frame);
    polygon_normals(model, frame);
    vertex_normals(model, frame);
}
