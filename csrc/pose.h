/* pose.h — the per-frame pose of docs/design.md (Pose) in C: world transforms, posed
 * points, polygon normals and vertex normals, in one call a frame.
 *
 * WHAT
 *   mop_pose() turns the state of a scene (a translation per object, an angle
 *   per axis) into its pose, in four passes over precomputed tables:
 *
 *     1. objects, fathers before children: each axis transform from its
 *        Rodrigues basis, A = B0 + sin θ·B1 + (1 − cos θ)·B2; the local
 *        transform L = T(d)·A1·A2·…·Ak; the world transform W = W(father)·L;
 *     2. points: W(object of the point) · rest;
 *     3. polygons: Newell's normal, summed edge by edge around the polygon,
 *        scaled to unit length; zero for a polygon with no facing, one whose
 *        Newell vector is no longer than MOP_POSE_FLAT · Σ |corner|²;
 *     4. vertices: the sum of the unit normals of the k distinct polygons
 *        that use the vertex, gathered through a vertex → polygon incidence
 *        list (so no vertex is written by two polygons), scaled to unit
 *        length; zero where that sum is no longer than MOP_POSE_FLAT · k,
 *        so zero for a point in no polygon.
 *
 *   Unit length means v / |v|, with |v| the square root of the sum of the
 *   squares: the rule of docs/design.md (Vertex normals), which
 *   tests/reference/numpy_pose.py computes the same way.
 *
 * HOW IT IS BUILT
 *   By cffi, from `pip install .` (or `pip install -e .`): setup.py names
 *   csrc/build_c.py:pose in cffi_modules, which compiles pose.c
 *   into the extension mop.runtime._pose with -O2.  The declarations cffi
 *   sees are in pose.cdef (kept in step with this header; cffi checks every
 *   struct and constant against it at compile time).  MOP_ASAN=1 in the
 *   environment adds AddressSanitizer and UBSan (`make asan`).  Never build
 *   it by hand.
 *
 * HOW TO USE IT
 *   The caller owns every buffer: C allocates nothing.  A model is built once
 *   per scene and checked once; then every frame is one call:
 *
 *       mop_pose_model model = { counts, tables... };
 *       if (mop_pose_check(&model) != MOP_POSE_OK) refuse the model;
 *       mop_pose_frame frame = { translations, angles,
 *                                world, points, poly_normals, normals };
 *       mop_pose(&model, &frame);      once a frame
 *
 *   mop_pose() checks nothing, so that a frame costs no more than its
 *   arithmetic: it must only be given a model that mop_pose_check() accepted
 *   and a frame whose buffers have the lengths written beside the fields of
 *   mop_pose_frame.  Then every index it follows is in range, and it reads
 *   and writes only inside those buffers.  runtime/pose.py (PoseModel) builds
 *   the tables, validates its input in Python, calls mop_pose_check() and
 *   turns a refusal into an exception.
 */
#ifndef MOP_POSE_H
#define MOP_POSE_H

#include <stdint.h>

/* Bumped whenever a struct or a signature below changes; runtime/pose.py
 * refuses to run against a module built from another version. */
#define MOP_POSE_ABI_VERSION 1

/* A polygon squashed flat still sums to a Newell vector of rounding noise,
 * pointing anywhere, and it would tilt the smooth normals of its corners.
 * The noise is a few ulps (1e-16) of Σ |corner|² per corner; a vector
 * shorter than 1e-12 of it, ten thousand times that, is taken as no facing
 * at all.  A real polygon that small against its distance from the origin
 * would have a normal rounded by a percent or more anyway. */
#define MOP_POSE_FLAT 1e-12

enum mop_pose_status {
    MOP_POSE_OK = 0,
    MOP_POSE_ERR_ARGUMENT = 1,  /* a NULL pointer or a negative count */
    MOP_POSE_ERR_TREE = 2,      /* an object slot out of range, or a father not in an earlier slot */
    MOP_POSE_ERR_AXES = 3,      /* slot_axis_start not 0, non-decreasing, ending at n_axes; an axis out of range */
    MOP_POSE_ERR_POINTS = 4,    /* a point's object out of range */
    MOP_POSE_ERR_POLYGON = 5,   /* poly_start not 0, non-decreasing, ending at n_corners; a corner out of range */
    MOP_POSE_ERR_INCIDENCE = 6  /* vertex_start likewise for n_incidences; a polygon out of range */
};

/* The static half of a scene, laid out for the passes above.  Objects are
 * visited in slots, an order in which every father comes before its children
 * (runtime/pose.py sorts by depth in the tree).  [n] is an array's length. */
typedef struct mop_pose_model {
    int32_t n_objects, n_axes, n_points, n_polys, n_corners, n_incidences;

    const int32_t *slot_object;      /* [n_objects] the object in each slot: a permutation */
    const int32_t *slot_father;      /* [n_objects] the slot of its father (< this slot), or -1 */
    const int32_t *slot_axis_start;  /* [n_objects + 1] slot s has slot_axes[start[s]:start[s+1]] */
    const int32_t *slot_axes;        /* [n_axes] axis numbers, each object's in its order */
    const double *axis_basis;        /* [n_axes × 3 × 12] rows B0, B1, B2 of each axis, each the
                                        top three rows of a 4×4 transform, row-major:
                                        B0 = [I | 0], B1 = [K | −K·p], B2 = [K² | −K²·p] for the
                                        axis through p with unit direction k, K·v = k × v */

    const double *rest;              /* [n_points × 3] rest coordinates */
    const int32_t *point_object;     /* [n_points] the object that poses each point */

    const int32_t *poly_start;       /* [n_polys + 1] polygon p is poly_vertices[start[p]:start[p+1]] */
    const int32_t *poly_vertices;    /* [n_corners] point numbers */

    const int32_t *vertex_start;     /* [n_points + 1] point i is in vertex_polys[start[i]:start[i+1]] */
    const int32_t *vertex_polys;     /* [n_incidences] polygon numbers, distinct for each point */
} mop_pose_model;

/* One frame: the state in, the pose out.  Objects and axes are numbered as
 * the caller numbers them (slot_object, slot_axes map onto these numbers). */
typedef struct mop_pose_frame {
    const double *translations;      /* [n_objects × 3] d of each object, in its father's frame */
    const double *angles;            /* [n_axes] θ of each axis, in degrees */
    double *world;                   /* [n_objects × 16] out: W of each object, row-major 4×4 */
    double *points;                  /* [n_points × 3] out: posed points */
    double *poly_normals;            /* [n_polys × 3] out: unit Newell normals */
    double *normals;                 /* [n_points × 3] out: unit vertex normals */
} mop_pose_frame;

/* MOP_POSE_ABI_VERSION of the built module, for the import-time check. */
int32_t mop_pose_abi_version(void);

/* MOP_POSE_OK if mop_pose() may be called with this model, else the first
 * broken rule found.  Reads every table once; writes nothing. */
int mop_pose_check(const mop_pose_model *model);

/* Pose one frame (see WHAT).  Only for a model mop_pose_check() accepted. */
void mop_pose(const mop_pose_model *model, const mop_pose_frame *frame);

#endif
