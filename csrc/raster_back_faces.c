/* raster_back_faces.c — part of raster.c (included by it, one translation
 * unit): the back faces of closed surfaces, left out of stage 2.
 *
 * Why it is exact: a closed surface that does not pass through itself, seen
 * from outside, is crossed by every line of sight first where the line
 * enters it, on a face turned toward the eye; its back faces always lie
 * behind one of its front faces, so they never show.  Rendering works in
 * screen space (x, y and NDC depth), where the lines of sight are parallel
 * to the depth axis, every face keeps its straight edges, and the surface is
 * still closed.  So the test is done there, for a surface only when all of
 * its corners project (none behind the near plane, which would cut it open
 * and let the eye look inside; none dropped as non-finite; none so far out
 * that the guard band clips it).  Which way round "outward" is comes from the
 * sign of the surface's volume, summed over fan triangles of its faces in the
 * same coordinates, so a body listed inside-out is handled too; a volume too
 * small to trust (a flat or two-sided sheet) drops nothing.  A face is
 * dropped only when its projection is convex and winds once the back way
 * round (every turn at a corner has that sign, or is straight; a triangle or
 * quad then winds once, a longer ring must also be y-monotone), so every
 * point of it faces away; anything else is drawn. */

#include "raster_internal.h"

/* Which way a projection turns at every corner (1: left, 2: right), or 0
 * when it is not convex and winding once, from whether some corner turns
 * left and some right. */
static MOP_ALWAYS_INLINE int turn_of(int left, int right) { return left == right ? 0 : left ? 1 : 2; }

/* add_face() for a quadrilateral (every face of a subdivided surface), the
 * loops unrolled: each difference is taken once and shared by the turns and
 * the fan triangles that use it, so every product is the same number. */
static MOP_ALWAYS_INLINE int add_quad(solid_t *d, const vertex_t *vertex, const int32_t *index)
{
    const vertex_t *a = &vertex[index[0]], *b = &vertex[index[1]], *c = &vertex[index[2]], *e = &vertex[index[3]];
    if (!d->seen) {
        d->zref = a->sz;
        d->seen = 1;
    }
    /* The sides a→b, b→c, c→e, e→a, and the diagonals from a. */
    const double abx = b->sx - a->sx, aby = b->sy - a->sy, bcx = c->sx - b->sx, bcy = c->sy - b->sy;
    const double cex = e->sx - c->sx, cey = e->sy - c->sy, eax = a->sx - e->sx, eay = a->sy - e->sy;
    const double acx = c->sx - a->sx, acy = c->sy - a->sy, aex = e->sx - a->sx, aey = e->sy - a->sy;
    const double za = a->sz - d->zref, zb = b->sz - d->zref, zc = c->sz - d->zref, ze = e->sz - d->zref;
    double volume = (abx * acy - acx * aby) * ((za + zb) + zc);
    volume += (acx * aey - aex * acy) * ((za + zc) + ze);
    d->volume += volume;
    d->scale += fabs(volume);
    const double ta = eax * aby - eay * abx, tb = abx * bcy - aby * bcx;
    const double tc = bcx * cey - bcy * cex, te = cex * eay - cey * eax;
    int left = (ta > 0.0) | (tb > 0.0) | (tc > 0.0) | (te > 0.0);
    int right = (ta < 0.0) | (tb < 0.0) | (tc < 0.0) | (te < 0.0);
    return turn_of(left, right);
}

/* Adds a face's fan triangles to its surface's volume; returns which way its
 * projection turns at every corner (1: left, 2: right), or 0 when it is not
 * convex and winding once. */
static int add_face(solid_t *d, const vertex_t *vertex, const int32_t *index, int n)
{
    const vertex_t *o = &vertex[index[0]];
    if (!d->seen) {
        d->zref = o->sz;
        d->seen = 1;
    }
    double volume = 0.0, twice_area = 0.0;
    for (int k = 1; k + 1 < n; ++k) {
        const vertex_t *b = &vertex[index[k]], *c = &vertex[index[k + 1]];
        twice_area = (b->sx - o->sx) * (c->sy - o->sy) - (c->sx - o->sx) * (b->sy - o->sy);
        volume += twice_area * ((o->sz - d->zref) + (b->sz - d->zref) + (c->sz - d->zref));
    }
    d->volume += volume;
    d->scale += fabs(volume);
    /* A triangle turns the way its area goes, at every corner. */
    int left = n == 3 && twice_area > 0.0, right = n == 3 && twice_area < 0.0;
    for (int k = 0; k < (n == 3 ? 0 : n); ++k) {
        const vertex_t *a = &vertex[index[k > 0 ? k - 1 : n - 1]], *b = &vertex[index[k]],
                       *c = &vertex[index[k + 1 < n ? k + 1 : 0]];
        double turn = (b->sx - a->sx) * (c->sy - b->sy) - (b->sy - a->sy) * (c->sx - b->sx);
        left |= turn > 0.0;
        right |= turn < 0.0;
    }
    int turns = turn_of(left, right);
    if (turns && n > 4 && !monotone_points(vertex, index, n)) turns = 0;
    return turns;
}

/* Marks in L->back the back faces of the closed surfaces that may be dropped. */
static void find_back_faces(const mop_mesh *mesh, const layout_t *L)
{
    const vertex_t *vertex = L->vertex;
    solid_t *solid = L->solid;
    uint8_t *back = L->back;
    for (int32_t q = 0; q < mesh->n_solids; ++q) {
        solid[q].zref = solid[q].volume = solid[q].scale = 0.0;
        solid[q].codes = 0;
        solid[q].seen = 0;
    }
    for (int32_t p = 0; p < mesh->n_polys; ++p) {
        back[p] = 0;
        int32_t q = mesh->poly_solid[p];
        if (q < 0) continue;
        solid_t *d = &solid[q];
        int32_t s = mesh->poly_start[p], e = mesh->poly_start[p + 1];
        int n = (int)(e - s);
        const int32_t *index = mesh->poly_vertices + s;
        uint32_t codes = 0;
        for (int k = 0; k < n; ++k) codes |= vertex[index[k]].code;
        d->codes |= codes | (n < 3 ? BAD : 0);
        if (d->codes & (OUT_NEAR | NEEDS_GUARD | BAD)) continue;   /* it will draw every face */
        back[p] = (uint8_t)(n == 4 ? add_quad(d, vertex, index) : add_face(d, vertex, index, n));
    }
    for (int32_t p = 0; p < mesh->n_polys; ++p) {
        int32_t q = mesh->poly_solid[p];
        if (q < 0 || !back[p]) continue;
        const solid_t *d = &solid[q];
        /* V > 0: outward by the right-hand rule in (x, y, depth), so a face
         * whose outward normal points away from the eye (toward larger depth)
         * turns left (positive) on the screen; V < 0: the other way. */
        int drop = !(d->codes & (OUT_NEAR | NEEDS_GUARD | BAD)) && isfinite(d->volume) &&
                   fabs(d->volume) > 1e-9 * d->scale && back[p] == (d->volume > 0.0 ? 1 : 2);
        back[p] = (uint8_t)drop;
    }
}
