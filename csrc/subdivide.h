/* Catmull–Clark subdivision, the per-frame part (runtime/subdivide.py works
 * out the rules once per polygon table: docs/renderer.md, "Subdivision").
 *
 * A level's rule is a sparse matrix in CSR form: new point r is the sum of
 * weights[k] * old point cols[k] for k from indptr[r] to indptr[r + 1].  The
 * rules are made by MOP itself, never read from a file, and checked once
 * when they are made (cols inside the old points, indptr rising from 0), so
 * these functions trust them and check nothing per frame.  Sums run in
 * entry order with contraction off (build_c.py), so a frame's points are
 * the same on every run. */

#ifndef MOP_SUBDIVIDE_H
#define MOP_SUBDIVIDE_H

#include <stdint.h>

#define MOP_SUBDIVIDE_ABI_VERSION 1

int32_t mop_subdivide_abi_version(void);

/* out (n_rows × 3) = rule · in (points × 3). */
void mop_subdivide_apply(int32_t n_rows, const int32_t *indptr, const int32_t *cols, const double *weights,
                         const double *in, double *out);

/* Vertex normals of a mesh of quadrilaterals (quads: n_quads × 4 point
 * numbers below n_points): each point gets the sum of the vector areas,
 * half the cross product of the diagonals, of the quads around it; a point
 * on none gets zero.  Not unit length: the renderer normalises. */
void mop_quad_normals(int32_t n_quads, const int32_t *quads, int32_t n_points, const double *points,
                      double *out);

#endif
