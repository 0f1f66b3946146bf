/* raster_checks.c — part of raster.c (included by it, one translation
 * unit): C never trusts its input.  Every buffer length, the polygon table,
 * the closed-surface numbers and the finiteness of every number given are
 * checked before anything is written (the points' and normals' as stage 1
 * reads them, before a pixel is painted); a table sealed by mop_prepare_mesh()
 * is checked when it is sealed instead of on every frame. */

#include "raster_internal.h"

static int check_frame(const mop_canvas *canvas, const mop_mesh *mesh, const mop_view *view,
                       const mop_workspace *workspace)
{
    if (mesh == NULL || view == NULL || canvas->rgb == NULL || workspace->base == NULL) return MOP_ERR_ARGUMENT;
    if (view->shading != MOP_SMOOTH && view->shading != MOP_FLAT && view->shading != MOP_WIRE)
        return MOP_ERR_ARGUMENT;
    /* Without an id buffer, anti-aliasing reads the workspace's, whose rows
     * are the picture's width. */
    if (view->antialias && view->shading != MOP_WIRE && canvas->ids == NULL && canvas->stride != canvas->width)
        return MOP_ERR_ARGUMENT;
    if (canvas->width < 1 || canvas->width > MOP_MAX_SIZE || canvas->height < 1 || canvas->height > MOP_MAX_SIZE ||
        canvas->stride < canvas->width || canvas->stride > MOP_MAX_SIZE)
        return MOP_ERR_SIZE;
    size_t pixels = (size_t)canvas->height * (size_t)canvas->stride;
    if (canvas->rgb_size / 3 < pixels || (canvas->ids != NULL && canvas->ids_size < pixels)) return MOP_ERR_BUFFER;
    return MOP_OK;
}

/* Whether none of the n doubles is an infinity or a NaN: their exponent bits
 * are all ones.  Tested on the bits, so the loop has no branch and the
 * compiler can vectorise it. */
static int all_finite_doubles(const double *v, size_t n)
{
    /* The exponent field plus one overflows into the top bit exactly when
     * it is all ones. */
    const uint64_t exponent = 0x7ff0000000000000u, one = 0x0010000000000000u;
    uint64_t bad = 0;
    size_t i = 0;
#if MOP_SSE2
    const __m128i e2 = _mm_set1_epi64x((long long)exponent), o2 = _mm_set1_epi64x((long long)one);
    __m128i acc = _mm_setzero_si128();
    for (; i + 2 <= n; i += 2)
        acc = _mm_or_si128(acc, _mm_add_epi64(_mm_and_si128(_mm_loadu_si128((const __m128i *)(v + i)), e2), o2));
    uint64_t lanes[2];
    _mm_storeu_si128((__m128i *)lanes, acc);
    bad = lanes[0] | lanes[1];
#endif
    for (; i < n; ++i) {
        uint64_t bits;
        memcpy(&bits, &v[i], sizeof bits);
        bad |= (bits & exponent) + one;
    }
    return (bad >> 63) == 0;
}

/* The polygon table: counts, offsets, point indices and closed-surface
 * numbers, and the most corners of any polygon. */
static int check_table(const mop_mesh *mesh, int32_t *max_corners)
{
    if (mesh->n_points < 0 || mesh->n_corners < 0 || mesh->n_polys < 0) return MOP_ERR_ARGUMENT;
    if (mesh->poly_start == NULL) return MOP_ERR_ARGUMENT;
    if (mesh->n_corners > 0 && mesh->poly_vertices == NULL) return MOP_ERR_ARGUMENT;
    if (mesh->poly_start[0] != 0 || mesh->poly_start[mesh->n_polys] != mesh->n_corners) return MOP_ERR_POLYGON;
    /* Each check is a reduction with no branch inside, which the compiler
     * vectorises: a table of 60,000 corners is checked in microseconds. */
    int64_t most = 0;
    uint32_t falls = 0;
    for (int32_t p = 0; p < mesh->n_polys; ++p) {
        int64_t n = (int64_t)mesh->poly_start[p + 1] - mesh->poly_start[p];   /* no overflow in 64 bits */
        falls |= (uint32_t)(n < 0);
        most = n > most ? n : most;
    }
    if (falls) return MOP_ERR_POLYGON;
    /* start[0] = 0, start[n_polys] = n_corners and no fall: every offset, and
     * so every difference above, lies in 0..n_corners. */
    uint32_t outside = 0;
    for (int32_t k = 0; k < mesh->n_corners; ++k)
        outside |= (uint32_t)((uint32_t)mesh->poly_vertices[k] >= (uint32_t)mesh->n_points);
    if (outside) return MOP_ERR_INDEX;
    if (mesh->n_solids < 0 || (mesh->n_solids > 0 && mesh->poly_solid == NULL)) return MOP_ERR_ARGUMENT;
    if (mesh->poly_solid != NULL) {
        uint32_t wrong = 0;
        for (int32_t p = 0; p < mesh->n_polys; ++p)   /* −1..n_solids−1, as one unsigned compare */
            wrong |= (uint32_t)((uint32_t)mesh->poly_solid[p] + 1u > (uint32_t)mesh->n_solids);
        if (wrong) return MOP_ERR_SOLID;
    }
    *max_corners = (int32_t)most;
    return MOP_OK;
}

/* Whether the points, and their normals when given, are finite numbers. */
static int points_finite(const mop_mesh *mesh)
{
    return all_finite_doubles(mesh->points, 3 * (size_t)mesh->n_points) &&
           (mesh->normals == NULL || all_finite_doubles(mesh->normals, 3 * (size_t)mesh->n_points));
}

/* The frame's own numbers: present where needed, and finite.  points_later:
 * the points, and in SMOOTH their normals, are tested as stage 1 reads them
 * (transform_points), which spares a pass over them; the rest here. */
static int check_numbers(const mop_mesh *mesh, int shading, int points_later)
{
    if ((mesh->n_points > 0 && mesh->points == NULL) ||
        (mesh->n_points > 0 && shading == MOP_SMOOTH && mesh->normals == NULL) ||
        (mesh->n_polys > 0 && mesh->poly_colors == NULL))
        return MOP_ERR_ARGUMENT;
    int finite;
    if (!points_later)
        finite = points_finite(mesh);
    else
        finite = shading == MOP_SMOOTH || mesh->normals == NULL ||
                 all_finite_doubles(mesh->normals, 3 * (size_t)mesh->n_points);
    if (!finite || !all_finite_doubles(mesh->poly_colors, 3 * (size_t)mesh->n_polys)) return MOP_ERR_NONFINITE;
    return MOP_OK;
}

static uint64_t mix64(uint64_t h, uint64_t v)
{
    /* splitmix64's finaliser over the running value: every input bit moves
     * every output bit, so a changed pointer or count cannot keep the seal. */
    h ^= v + 0x9e3779b97f4a7c15u + (h << 6) + (h >> 2);
    h ^= h >> 30; h *= 0xbf58476d1ce4e5b9u;
    h ^= h >> 27; h *= 0x94d049bb133111ebu;
    return h ^ (h >> 31);
}

/* The seal of a checked table: a hash of what check_table() read the table
 * through (its pointers and counts) and of what it found, never 0. */
static uint64_t mesh_seal(const mop_mesh *mesh)
{
    uint64_t h = 0x6d6f702d6d657368u;   /* "mop-mesh" */
    h = mix64(h, (uint64_t)(uintptr_t)mesh->poly_vertices);
    h = mix64(h, (uint64_t)(uintptr_t)mesh->poly_start);
    h = mix64(h, (uint64_t)(uintptr_t)mesh->poly_solid);
    h = mix64(h, (uint64_t)(uint32_t)mesh->n_points);
    h = mix64(h, (uint64_t)(uint32_t)mesh->n_corners);
    h = mix64(h, (uint64_t)(uint32_t)mesh->n_polys);
    h = mix64(h, (uint64_t)(uint32_t)mesh->n_solids);
    h = mix64(h, (uint64_t)(uint32_t)mesh->max_corners);
    return h != 0 ? h : 1;
}

/* The whole mesh: its table once if it is sealed, else every time; its
 * numbers every time (points_later: as for check_numbers). */
static int check_mesh(const mop_mesh *mesh, int shading, int points_later, int32_t *max_corners)
{
    if (mesh->seal != 0 && mesh->seal == mesh_seal(mesh)) {
        *max_corners = mesh->max_corners;
    } else {
        int status = check_table(mesh, max_corners);
        if (status != MOP_OK) return status;
    }
    return check_numbers(mesh, shading, points_later);
}

int mop_prepare_mesh(mop_mesh *mesh)
{
    if (mesh == NULL) return MOP_ERR_ARGUMENT;
    mesh->seal = 0;
    int32_t most = 0;
    int status = check_table(mesh, &most);
    if (status != MOP_OK) return status;
    mesh->max_corners = most;
    mesh->seal = mesh_seal(mesh);
    return MOP_OK;
}
