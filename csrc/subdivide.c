/* The per-frame work of Catmull–Clark subdivision: one sparse product a
 * level, then the vertex normals of the subdivided quadrilaterals
 * (subdivide.h says what each function takes). */

#include <string.h>

#include "subdivide.h"

int32_t mop_subdivide_abi_version(void) { return MOP_SUBDIVIDE_ABI_VERSION; }

void mop_subdivide_apply(int32_t n_rows, const int32_t *indptr, const int32_t *cols, const double *weights,
                         const double *in, double *out)
{
    for (int32_t r = 0; r < n_rows; r++) {
        double x = 0.0, y = 0.0, z = 0.0;
        for (int32_t k = indptr[r]; k < indptr[r + 1]; k++) {
            const double *p = in + 3 * (int64_t)cols[k];
            double w = weights[k];
            x += w * p[0];
            y += w * p[1];
            z += w * p[2];
        }
        out[3 * (int64_t)r] = x;
        out[3 * (int64_t)r + 1] = y;
        out[3 * (int64_t)r + 2] = z;
    }
}

void mop_quad_normals(int32_t n_quads, const int32_t *quads, int32_t n_points, const double *points,
                      double *out)
{
    memset(out, 0, sizeof(double) * 3 * (size_t)n_points);
    for (int32_t q = 0; q < n_quads; q++) {
        const int32_t *v = quads + 4 * (int64_t)q;
        const double *a = points + 3 * (int64_t)v[0], *b = points + 3 * (int64_t)v[1];
        const double *c = points + 3 * (int64_t)v[2], *d = points + 3 * (int64_t)v[3];
        double d1[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        double d2[3] = {d[0] - b[0], d[1] - b[1], d[2] - b[2]};
        double n[3] = {0.5 * (d1[1] * d2[2] - d1[2] * d2[1]),
                       0.5 * (d1[2] * d2[0] - d1[0] * d2[2]),
                       0.5 * (d1[0] * d2[1] - d1[1] * d2[0])};
        for (int i = 0; i < 4; i++) {
            double *o = out + 3 * (int64_t)v[i];
            o[0] += n[0];
            o[1] += n[1];
            o[2] += n[2];
        }
    }
}
