"""Generate `examples/hand.body`: a right hand organised as the paper's.

    python examples/make_hand.py > examples/hand.body
    python examples/make_hand.py -o examples/hand.body

Catmull's hand had "some 270 corner points … about 350 polygons" in sixteen
parts: the palm, and three parts for the thumb and for each finger, in a tree
(PALM → INDEX1 → INDEX2 → INDEX3, and so on; part 1 is the knuckle). This
script builds a body of that organisation and about that size from a few
measurements, so that the hand is a program rather than a table of numbers,
and writes it in the paper's body format (docs/bodies.md).

Where the hand is. Units are about a centimetre. At rest the hand lies flat,
palm down: +y runs from the wrist (y = 0) to the fingertips (the middle
finger's tip is at y ≈ 18.9), +z is the back of the hand, and the thumb is on
the −x side: a right hand seen from above. The middle finger lies along the
y axis.

The surface is closed. Every edge of every polygon is shared by exactly two
polygons, and each polygon's points run counter-clockwise seen from outside,
so every normal points out (`orient` turns polygons round until they agree,
`check_closed` checks the result). Every quadrilateral is planar (`check_planar`):
a twisted quad draws as two creased halves whose fold the renderer cannot
know, and showed through as a bright sliver.

* Each digit is a tube of rings of six points, rounded: a hexagon with a
  point on the back and one on the palm side, whose four other points stand
  out from the ellipse toward a rounded rectangle. Six points are few enough
  to keep the hand at the paper's size, and subdivided twice a hexagonal
  tube draws round. All the rings of a digit have one profile at different
  scales, and that is what keeps the quadrilaterals flat: two rings of one
  part lie in parallel planes, one a scaled copy of the other about a point
  on the digit's line, so the lines joining their points meet in that point
  and each quad between them is planar. Across a joint, the child's first ring is the mirror image of the
  father's last one in the plane that halves the joint, so the quads across
  the joint are planar too, even where the thumb's parts turn back at rest.
  These bands across the joints borrow the father's ring (`↑n`): when the part
  turns, they stretch, and the skin of the knuckle flexes as the paper's did.
  The palm's rings, which the digits grow from, have eight points, to meet
  the palm's wider loop (below); the first band of each digit narrows from
  eight to six (`narrowing`), in triangles and in quads flat or halved.
* The last part of each digit closes beyond its last ring in a fingertip
  with a nail (`fingertip`). The nail is a flat quad of its own on the back,
  from the ring's two upper side points to its free edge a little before the
  tip; the ring's back point stands behind it as a ridge of skin, the
  cuticle, so the nail shows as a plate set into the finger. Below, a pad
  point fuller and further back; three triangles meet in the tip.
* The palm is a tube of two cross-sections of 26 points (at the wrist and in
  the middle of the palm), joined to the loop that the four finger rings and
  the webs between them make behind the knuckles, and closed at the wrist by
  a ladder of quads across it. Its back arches across the hand and its palm
  side is hollow between the ball of the thumb and the heel of the hand. The
  wrist's cross-section is a scaled copy of the middle one, so the quads
  between them are flat. On the radial side three of those quads are left
  out, and a collar joins that hole to the thumb's ring: the ball of the
  thumb, the thenar pad, bulging on the palm side. A quad that cannot be
  flat, one whose corners are fixed by a smooth palm on one side and by the
  finger rings on the other (under the knuckles, the webs, the collar), is
  cut into two triangles along its shorter diagonal (`flat_or_halved`):
  moving the palm's points until those quads are flat would ridge the palm.

The palm has a shape, CUPPED (docs/bodies.md, "Shapes"): bent across the
hand round a line along it below the palm side, so that its sides come down
and the hollow deepens; the rings of the digits go a little of the way, so
that the knuckles' skin stretches to digits that do not bend with it. The
minute film cups it as the hand makes a fist.

The axes. Every joint turns about an axis through the joint's centre: a point
of the father that no polygon uses (as the paper's FLAP1 has point 5 only for
FLAP2's axis). AXIS 1 of each part is its flexion, perpendicular to the plane
of the joint's centre p2, the part's own palm-side point p1 and its father's
palm-side point p3 (docs/design.md, Pose: direction normalize((p1 − p2) × (p3 − p2)), a
positive angle turns p1 toward p3), so positive angles curl the digit toward
the palm; named positions OPEN=0 and CLOSED (a fist). The first part of each
finger, and THUMB1, have AXIS 2, the spread: for a finger, about the palm's
normal through the knuckle (defined by the next joint's centre and the
neighbour's knuckle), positive toward the little finger; for the thumb, away
from the index finger. Named positions TOGETHER=0 and SPREAD. The palm has
three axes through the centre of the wrist: TURN about the middle finger's
line (DOWN=0 palm down, SIDE=90 thumb up, UP=180 palm up), the bend of the
wrist (STRAIGHT, BENT, BACK) and its swing from side to side (STRAIGHT,
RADIAL, ULNAR). Every axis is checked here against the direction it is meant
to have. Every axis has a RANGE, the angles a real hand's joint can reach
(FINGER_RANGES and the others below): the compiler, the VM and the teletype
refuse to bend a finger backwards or a wrist past what it can do.

Point 1 of every part is its far end (the centre of its next joint, or the
fingertip), so `WHERE INDEX3` tells where the index fingertip is; point 1 of
the palm is the centre of the wrist.

The output is deterministic: the same text on every run and every machine
(the arithmetic is IEEE additions, products, square roots and the C
library's sines and cosines, in a fixed order; no linear algebra library,
whose kernels differ from one CPU to another, is used).
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, field

import numpy as np

SKIN = (0.93, 0.75, 0.63)
RING = 8   # points round each ring of the palm that a digit grows from
TUBE = 6   # points round each ring of a digit
LOOP = 26  # points round each cross-section of the palm
X, Y, Z = np.eye(3)
# How far the diagonal points of a ring stand out from the ellipse through the
# others: 1 is an ellipse, √2 a rectangle.
ROUNDING = 1.1
# A quad is planar when its corners lie within this fraction of its longer
# diagonal of the plane through their centre across the two diagonals.
PLANAR = 0.002

# ---------------------------------------------------------------- the measurements


@dataclass(frozen=True)
class Finger:
    name: str
    x: float                             # across the hand, at the knuckle
    knuckle: float                       # y of the knuckle (the first joint's centre)
    lengths: tuple[float, float, float]  # knuckle → second joint → third joint → tip
    width: tuple[float, float]           # half width at the knuckle and at the tip
    depth: float                         # half thickness over half width (one profile a digit)
    closed: tuple[float, float, float]   # CLOSED of each part's flexion, degrees
    spread: float                        # SPREAD of the first part (positive: toward the little finger)
    splay: float                         # how far the finger points outward at rest, degrees


FINGERS = (
    Finger("INDEX", -2.04, 9.45, (4.0, 2.4, 1.9), (0.97, 0.75), 0.78, (88, 100, 70), -15, -2.0),
    Finger("MIDDLE", 0.0, 9.75, (4.4, 2.7, 2.0), (1.0, 0.77), 0.78, (90, 102, 70), -5, 0.0),
    Finger("RING", 1.99, 9.4, (4.1, 2.6, 1.95), (0.94, 0.72), 0.78, (92, 100, 68), 10, 1.5),
    Finger("LITTLE", 3.8, 8.6, (3.2, 1.9, 1.75), (0.81, 0.63), 0.79, (89, 91, 62), 20, 4.0),
)

# The thumb: the centre of its joint with the wrist (inside the ball of the
# thumb), its direction at rest, the way its pad faces (the way it closes),
# the lengths of its parts, how far each part is turned back from the one
# before at rest, and the half width at each joint and the tip (its half
# thickness is THUMB_DEPTH times that).
THUMB_BASE = np.array([-2.0, 2.0, -0.75])
THUMB_DIRECTION = np.array([-0.6, 0.78, -0.14])
THUMB_PAD = np.array([0.8, 0.2, -0.6])
THUMB_LENGTHS = (3.7, 2.7, 2.3)
THUMB_BACK = (0.0, 8.0, 6.0)
THUMB_WIDTH = (1.3, 0.97, 0.9, 0.77)
THUMB_DEPTH = 0.86
THUMB_CLOSED = (35, 45, 65)
THUMB_SPREAD = 20
THUMB_RING_OUT = 2.0  # how far along the thumb from its joint's centre the palm's thumb ring is

# How far each joint can turn (its RANGE), in degrees, as a real hand's do.
# A finger's joints straighten and go a few degrees past straight, no more;
# each bends somewhat past its CLOSED, the middle joint furthest. The knuckles
# spread a little either way. The thumb's joints have their own ranges (its
# last joint bends back further than a finger's), and the wrist turns the
# palm from down to up, bends and swings as a forearm and a wrist can.
FINGER_RANGES = ((-5, 100), (-5, 110), (-5, 90))
FINGER_SPREAD_RANGE = (-25, 25)
THUMB_RANGES = ((-15, 50), (-10, 60), (-15, 80))
THUMB_SPREAD_RANGE = (-10, 50)
WRIST_RANGES = ((-10, 185), (-70, 80), (-35, 20))  # turn, bend, swing

# The ring before a joint and the ring after it stand this far from the joint's
# centre, as a fraction of the digit's half thickness there: the skin that stretches.
JOINT_GAP = 0.55
# The palm's rings for the fingers stand across the hand at this y, behind
# the knuckles, so that the webs between them face forward.
PALM_RINGS = 8.2
# A digit's hexagonal ring (TUBE_PROFILE): where its four side points stand,
# across and up, as fractions of the half width and the half thickness.
HEX_ACROSS, HEX_UP = 1.0, 0.62
# The fingertip: where the free edge of the nail and the pad stand before the
# tip, and how far out from the digit's line, as fractions of the half
# thickness (back from the tip, up toward the back) and of the half width
# (across). The nail's corners at the last ring sit below the ring's back
# point, so a ridge of skin, the cuticle, stands behind the flat nail.
NAIL_EDGE = (0.22, 0.8, 0.85)  # back from the tip, up, half across
PAD = (0.5, -0.9)              # the pad: fuller and further back

# The palm's cross-sections: y; x of the radial and the ulnar edge; z of the
# back and of the palm side; how much the back arches down toward the edges;
# how hollow the palm side is in its middle; how far the ball of the thumb
# stands out below the palm side on the radial side.
MIDDLE_SECTION = (3.5, -3.05, 4.45, 1.25, -1.4, 0.3, 0.35, 0.45)
# The wrist's cross-section is the middle one scaled by WRIST_SCALE about
# WRIST_CENTRE, which puts it at y = 0.
WRIST_SCALE = 0.78
WRIST_CENTRE = np.array([0.4, -3.5 * WRIST_SCALE / (1.0 - WRIST_SCALE), -0.1])
# How far the palm's columns are drawn from their places in the knuckle row
# toward even spacing across the hand.
EVEN = 0.7
# The palm's shape CUPPED: the palm bent across the hand round a line along
# it, CUP_RADIUS below the palm side at x = CUP_MIDDLE, so that its sides come
# down toward the palm side; fully from the wrist to the middle of the palm,
# and by CUP_AT_KNUCKLES at the rings of the fingers and the thumb, which
# stay joined to digits that do not bend with it.
CUP_RADIUS = 5.5
CUP_MIDDLE = 0.4
CUP_AT_KNUCKLES = 0.45
# The columns near either edge of a cross-section are drawn in this much
# toward the middle of the section's thickness, to round the sides.
EDGE_ROUND = 0.8

# ---------------------------------------------------------------- vectors, in plain IEEE arithmetic

def dot(a, b) -> float:
    return float(a[0] * b[0] + a[1] * b[1] + a[2] * b[2])


def cross(a, b) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def norm(v) -> float:
    return math.sqrt(dot(v, v))


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / norm(v)


def turn(v, axis, degrees) -> np.ndarray:
    """v turned about the unit axis by degrees (right-hand rule)."""
    t = math.radians(degrees)
    return v * math.cos(t) + cross(axis, v) * math.sin(t) + axis * dot(axis, v) * (1 - math.cos(t))


def lerp(a, b, t):
    return a + (b - a) * t


def mirror(p, centre, normal) -> np.ndarray:
    """p reflected in the plane through `centre` across the unit `normal`."""
    return p - normal * (2.0 * dot(p - centre, normal))


def planarity(ps) -> float:
    """How far a quad's corners lie from the plane through their centre
    across its two diagonals, as a fraction of its longer diagonal (0: flat)."""
    d1, d2 = ps[2] - ps[0], ps[3] - ps[1]
    n = unit(cross(d1, d2))
    c = (ps[0] + ps[1] + ps[2] + ps[3]) / 4.0
    return max(abs(dot(p - c, n)) for p in ps) / max(norm(d1), norm(d2))


# ---------------------------------------------------------------- a little mesh builder

Handle = tuple[str, int]  # (object, point number)

# A ring's profile: (across, up) for each of its points, point 0 on the back,
# point 2 on the side toward s = u × n, point 4 on the palm side.
_D = ROUNDING * math.sqrt(0.5)
PROFILE = ((0.0, 1.0), (_D, _D), (1.0, 0.0), (_D, -_D), (0.0, -1.0), (-_D, -_D), (-1.0, 0.0), (-_D, _D))
# A digit's ring: a hexagon with a point on the back (0) and one on the palm
# side (3), its four others outside the ellipse through those two and as far
# across as the side points of the palm's octagonal rings, so that a digit is
# as wide as the ring it grows from.
_H = (HEX_ACROSS, HEX_UP)
TUBE_PROFILE = ((0.0, 1.0), _H, (_H[0], -_H[1]), (0.0, -1.0), (-_H[0], -_H[1]), (-_H[0], _H[1]))


@dataclass
class Part:
    name: str
    father: str | None
    points: list[np.ndarray] = field(default_factory=list)
    polygons: list[list[Handle]] = field(default_factory=list)
    # (p1, p2, p3), the named positions, the range
    axes: list[tuple[tuple[Handle, Handle, Handle], list[tuple[str, float]], tuple[float, float]]] = \
        field(default_factory=list)
    shapes: dict[str, dict[int, np.ndarray]] = field(default_factory=dict)  # name: {point number: place}

    def add(self, p) -> Handle:
        self.points.append(np.asarray(p, dtype=float))
        return (self.name, len(self.points))

    def ring(self, centre, u, n, width, depth, profile=PROFILE) -> list[Handle]:
        """A ring of points round `centre` in the given profile, across the
        direction u, half `width` across and half `depth` up (toward the back n)."""
        s = cross(u, n)
        return [self.add(centre + width * a * s + depth * b * n) for a, b in profile]


def band(part: Part, a: list[Handle], b: list[Handle]) -> None:
    """Quads joining two rings of equal length, point j to point j."""
    k = len(a)
    for j in range(k):
        part.polygons.append([a[j], a[(j + 1) % k], b[(j + 1) % k], b[j]])


def narrowing(hand: Hand, part: Part, a: list[Handle], b: list[Handle]) -> None:
    """Join a palm's ring of RING points to a digit's ring of TUBE: back to
    back and palm side to palm side, each side point of the octagon fanned to
    the hexagon's side. The quads are flat or halved (`flat_or_halved`): the
    two rings are not copies of one another."""
    assert (len(a), len(b)) == (RING, TUBE)
    quads = [[a[0], a[1], b[1], b[0]], [a[3], a[4], b[3], b[2]], [a[4], a[5], b[4], b[3]], [a[7], a[0], b[0], b[5]]]
    triangles = [[a[1], a[2], b[1]], [a[2], b[2], b[1]], [a[2], a[3], b[2]],
                 [a[5], a[6], b[4]], [a[6], b[5], b[4]], [a[6], a[7], b[5]]]
    for quad in quads:
        part.polygons += flat_or_halved(hand, quad)
    part.polygons += triangles


class Hand:
    def __init__(self) -> None:
        self.parts: dict[str, Part] = {}

    def part(self, name: str, father: str | None = None) -> Part:
        self.parts[name] = Part(name, father)
        return self.parts[name]

    def pos(self, h: Handle) -> np.ndarray:
        return self.parts[h[0]].points[h[1] - 1]

    def place(self, h: Handle, p) -> None:
        self.parts[h[0]].points[h[1] - 1] = np.asarray(p, dtype=float)

    def axis(self, part: Part, p1: Handle, p2: Handle, p3: Handle, want, positions, limits) -> None:
        """An AXIS through p2 that must lie along `want`: p1 and p3 are
        swapped if need be, so that a positive angle turns the way `want` says;
        `limits` is its RANGE."""
        d = unit(cross(self.pos(p1) - self.pos(p2), self.pos(p3) - self.pos(p2)))
        want = unit(want)
        if dot(d, want) < 0:
            p1, p3, d = p3, p1, -d
        assert dot(d, want) > 0.9999, (part.name, d, want)
        assert all(limits[0] <= v <= limits[1] for _, v in positions), (part.name, positions, limits)
        part.axes.append(((p1, p2, p3), positions, limits))


# ---------------------------------------------------------------- the hand

# The far end of the palm, round the back from the radial edge and back along
# the palm side: which point of which finger's ring each column is. The
# points left out (2 of the first three rings, 6 of the last three) are the
# webs' middles.
FAR_LOOP = (("INDEX", 6), ("INDEX", 7), ("INDEX", 0), ("INDEX", 1), ("MIDDLE", 7), ("MIDDLE", 0), ("MIDDLE", 1),
            ("RING", 7), ("RING", 0), ("RING", 1), ("LITTLE", 7), ("LITTLE", 0), ("LITTLE", 1), ("LITTLE", 2),
            ("LITTLE", 3), ("LITTLE", 4), ("LITTLE", 5), ("RING", 3), ("RING", 4), ("RING", 5), ("MIDDLE", 3),
            ("MIDDLE", 4), ("MIDDLE", 5), ("INDEX", 3), ("INDEX", 4), ("INDEX", 5))
RADIAL_EDGE, ULNAR_EDGE = 0, 13     # the columns at the sides of the hand
NEAR_EDGE = (1, 12, 14, 25)          # the columns beside them
THUMB_HOLE = (24, 25, 0)             # the quads between the wrist and the middle left out for the thumb


def build() -> Hand:
    hand = Hand()
    palm = hand.part("PALM")
    wrist = palm.add([0.0, 0.0, 0.0])  # point 1: the centre of the wrist
    # Two points that only the wrist's axes use, a unit up and across from its centre.
    up, across = palm.add([0.0, 0.0, 1.0]), palm.add([1.0, 0.0, 0.0])

    # The palm holds the centre of each digit's first joint, and its first ring.
    knuckles: dict[str, Handle] = {}
    rings: dict[str, list[Handle]] = {}
    frames: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for f in FINGERS:
        frames[f.name] = (turn(Y, -Z, f.splay), Z)
        knuckles[f.name] = palm.add([f.x, f.knuckle, 0.0])
    thumb_u = unit(THUMB_DIRECTION)
    thumb_n = unit(-THUMB_PAD - thumb_u * dot(-THUMB_PAD, thumb_u))  # the way the thumbnail faces
    knuckles["THUMB"] = palm.add(THUMB_BASE)
    for f in FINGERS:
        u, n = frames[f.name]
        c = hand.pos(knuckles[f.name])
        w, d = f.width[0], f.width[0] * f.depth
        rings[f.name] = palm.ring(c - u * ((c[1] - PALM_RINGS) / u[1]), u, n, w, d)
    rings["THUMB"] = palm.ring(THUMB_BASE + thumb_u * THUMB_RING_OUT, thumb_u, thumb_n,
                               THUMB_WIDTH[0], THUMB_WIDTH[0] * THUMB_DEPTH)

    # The far end of the palm: the finger rings and the webs between them make
    # one loop, which the palm's middle cross-section joins.
    far = [rings[f][j] for f, j in FAR_LOOP]
    assert len(far) == LOOP
    webs = []
    for a, b in zip(FINGERS, FINGERS[1:]):
        ra, rb = rings[a.name], rings[b.name]
        webs += [[ra[1], ra[2], rb[6], rb[7]], [ra[2], ra[3], rb[5], rb[6]]]

    far_pos = [hand.pos(h) for h in far]
    lo, hi = far_pos[RADIAL_EDGE][0], far_pos[ULNAR_EDGE][0]

    def section(y, x0, x1, top, bottom, arch, hollow, pad) -> list[Handle]:
        """LOOP points at height y, a column for each point of the far loop:
        its x scaled from the knuckle row onto [x0, x1] (x = 0, the middle
        finger's line, stays); on the back at z = top, arched down toward
        the edges; on the palm side at z = bottom, hollow toward the middle
        and lower by `pad` under the ball of the thumb; the sides rounded."""
        out = []
        middle = 0.5 * (top + bottom)
        for j, p in enumerate(far_pos):
            # Across the hand: the column's place in the knuckle row, drawn
            # toward even spacing so that the palm shows no ridges.
            even = j / ULNAR_EDGE if j <= ULNAR_EDGE else (LOOP - j) / ULNAR_EDGE
            t = lerp((p[0] - lo) / (hi - lo), even, EVEN)
            x = lerp(x0, x1, t)
            across = (2.0 * t - 1.0) ** 2
            if j in (RADIAL_EDGE, ULNAR_EDGE):
                z = middle
            elif j < ULNAR_EDGE:
                z = top * (1.0 - arch * across)
            else:
                z = bottom + hollow * (1.0 - across) - pad * max(0.0, 1.0 - t / 0.4)
            if j in NEAR_EDGE:
                z = middle + EDGE_ROUND * (z - middle)
            out.append(palm.add([x, y, z]))
        return out

    middle_loop = section(*MIDDLE_SECTION)
    wrist_loop = [palm.add(hand.pos(h)) for h in middle_loop]  # placed below

    # The wrist is closed by a ladder of quads across it, back to palm side,
    # with a triangle at either edge; it is flat, so each of them is.
    cap = [[wrist_loop[RADIAL_EDGE], wrist_loop[1], wrist_loop[LOOP - 1]],
           [wrist_loop[ULNAR_EDGE - 1], wrist_loop[ULNAR_EDGE], wrist_loop[ULNAR_EDGE + 1]]]
    cap += [[wrist_loop[j], wrist_loop[j + 1], wrist_loop[LOOP - j - 1], wrist_loop[LOOP - j]]
            for j in range(1, ULNAR_EDGE - 1)]
    tube = [[wrist_loop[j], wrist_loop[(j + 1) % LOOP], middle_loop[(j + 1) % LOOP], middle_loop[j]]
            for j in range(LOOP) if j not in THUMB_HOLE]
    knuckle_band = [[middle_loop[j], middle_loop[(j + 1) % LOOP], far[(j + 1) % LOOP], far[j]] for j in range(LOOP)]
    h0, h1 = THUMB_HOLE[0], (THUMB_HOLE[-1] + 1) % LOOP
    columns = list(range(h0, LOOP)) + list(range(0, h1 + 1))
    hole = [wrist_loop[j] for j in columns] + [middle_loop[j] for j in reversed(columns)]

    # The wrist's cross-section is a scaled copy of the middle one, seen from
    # a point far down the forearm, so that the quads between the two are
    # flat (the lines joining their points meet there).
    for at_wrist, at_middle in zip(wrist_loop, middle_loop):
        hand.place(at_wrist, WRIST_CENTRE + (hand.pos(at_middle) - WRIST_CENTRE) * WRIST_SCALE)
    thenar = collar(hand, hole, rings["THUMB"], thumb_u)
    palm.polygons += cap
    for quad in tube + knuckle_band + thenar + webs:
        palm.polygons += flat_or_halved(hand, quad)
    palm.shapes["CUPPED"] = cupped(hand, palm, wrist_loop + middle_loop, [h for r in rings.values() for h in r])

    # The fingers, and the thumb, whose parts turn back a little at rest.
    for f in FINGERS:
        u, n = frames[f.name]
        total = sum(f.lengths)
        at = (0.0, f.lengths[0], f.lengths[0] + f.lengths[1], total)
        widths = [lerp(f.width[0], f.width[1], a / total) for a in at]
        digit(hand, f.name, knuckles[f.name], rings[f.name], [(u, n)] * 3, f.lengths, widths, f.depth,
              f.closed, FINGER_RANGES)
    side = cross(thumb_u, thumb_n)
    thumb_frames = []
    back = 0.0
    for turned in THUMB_BACK:
        back += turned
        thumb_frames.append((turn(thumb_u, side, back), turn(thumb_n, side, back)))
    digit(hand, "THUMB", knuckles["THUMB"], rings["THUMB"], thumb_frames, THUMB_LENGTHS,
          THUMB_WIDTH, THUMB_DEPTH, THUMB_CLOSED, THUMB_RANGES, one_ring_first=True)

    # The palm's axes, through the centre of the wrist (all in the plane y = 0,
    # or on the middle finger's line x = 0, so that each is exact).
    middle = knuckles["MIDDLE"]
    turning, bending, swinging = WRIST_RANGES
    hand.axis(palm, up, wrist, across, Y, [("DOWN", 0), ("SIDE", 90), ("UP", 180)], turning)
    hand.axis(palm, middle, wrist, up, -X, [("STRAIGHT", 0), ("BENT", 50), ("BACK", -40)], bending)
    hand.axis(palm, middle, wrist, knuckles["INDEX"], Z, [("STRAIGHT", 0), ("RADIAL", 15), ("ULNAR", -25)], swinging)
    # The spreads: each finger about the palm's normal through its knuckle.
    names = [f.name for f in FINGERS]
    for i, f in enumerate(FINGERS):
        part = hand.parts[f"{f.name}1"]
        other = knuckles[names[i + 1] if i + 1 < len(names) else names[i - 1]]
        hand.axis(part, (part.name, 1), knuckles[f.name], other, -Z, [("TOGETHER", 0), ("SPREAD", f.spread)],
                  FINGER_SPREAD_RANGE)
    t1 = hand.parts["THUMB1"]
    away = -cross(thumb_u, hand.pos(knuckles["INDEX"]) - THUMB_BASE)
    hand.axis(t1, (t1.name, 1), knuckles["THUMB"], knuckles["INDEX"], away,
              [("TOGETHER", 0), ("SPREAD", THUMB_SPREAD)], THUMB_SPREAD_RANGE)
    return hand


def cupped(hand: Hand, palm: Part, sections: list[Handle], rings: list[Handle]) -> dict[int, np.ndarray]:
    """The palm's points in its shape CUPPED (those that move): bent round a
    line along the hand below the palm side, the cross-sections fully and
    the digits' rings by CUP_AT_KNUCKLES."""
    out = {}
    for handles, share in ((sections, 1.0), (rings, CUP_AT_KNUCKLES)):
        for h in handles:
            x, y, z = hand.pos(h)
            angle = (x - CUP_MIDDLE) / CUP_RADIUS
            bent = np.array([CUP_MIDDLE + (CUP_RADIUS + z) * math.sin(angle), y,
                             (CUP_RADIUS + z) * math.cos(angle) - CUP_RADIUS])
            place = hand.pos(h) + (bent - hand.pos(h)) * share
            if any(_number(a) != _number(b) for a, b in zip(place, hand.pos(h))):
                out[h[1]] = place
    return out


def collar(hand: Hand, hole: list[Handle], ring: list[Handle], outward) -> list[list[Handle]]:
    """Quads joining the boundary of a hole to a ring of as many points, the
    ring taken in the direction and from the point that twist it least."""
    hp = [hand.pos(h) for h in hole]
    rp = [hand.pos(h) for h in ring]

    def winding(ps) -> float:
        total = np.zeros(3)
        for a, b in zip(ps, ps[1:] + ps[:1]):
            total = total + cross(a, b)
        return dot(total, outward)

    if (winding(hp) > 0) != (winding(rp) > 0):
        ring, rp = ring[::-1], rp[::-1]
    k = len(hole)
    best = min(range(k), key=lambda s: sum(dot(hp[j] - rp[(j + s) % k], hp[j] - rp[(j + s) % k]) for j in range(k)))
    ring = ring[best:] + ring[:best]
    return [[hole[j], hole[(j + 1) % k], ring[(j + 1) % k], ring[j]] for j in range(k)]


def flat_or_halved(hand: Hand, quad: list[Handle]) -> list[list[Handle]]:
    """The quad, if it is flat; otherwise its two triangles across its shorter diagonal."""
    ps = [hand.pos(h) for h in quad]
    if planarity(ps) <= PLANAR / 4:  # with room for the file's four decimals
        return [quad]
    a, b, c, d = quad
    if norm(ps[2] - ps[0]) <= norm(ps[3] - ps[1]):
        return [[a, b, c], [a, c, d]]
    return [[a, b, d], [b, c, d]]


def digit(hand: Hand, name: str, knuckle: Handle, base_ring: list[Handle], frames, lengths,
          widths, depth, closed, ranges, one_ring_first: bool = False) -> None:
    """The three parts of a digit, growing from the palm's ring `base_ring`
    and turning first about the joint centre `knuckle`, a point of the palm.
    `frames` gives each part's direction u and its back n; `widths` the half
    widths at each joint and at the tip, `depth` the half thickness over the
    half width, `ranges` the RANGE of each part's flexion. With
    `one_ring_first`, the first part has a single ring, before its far joint
    (the thumb's first part, whose near end is the palm's collar)."""
    father, father_ring, joint = "PALM", base_ring, knuckle
    centre = hand.pos(knuckle)
    u_before = frames[0][0]
    for k, (u, n) in enumerate(frames):
        part = hand.part(f"{name}{k + 1}", father)
        end = centre + u * lengths[k]
        far_end = part.add(end)  # point 1: the next joint's centre, or the fingertip
        if k == 0 and one_ring_first:
            near = father_ring
        elif k == 0:  # just past the knuckle, narrowing from the palm's ring
            near = part.ring(centre + u * (JOINT_GAP * depth * widths[0]), u, n, widths[0], depth * widths[0],
                             TUBE_PROFILE)
            narrowing(hand, part, father_ring, near)  # across the joint
        else:         # the father's last ring mirrored in the plane that halves the joint
            m = unit(u_before + u)
            near = [part.add(mirror(hand.pos(h), centre, m)) for h in father_ring]
            band(part, father_ring, near)  # across the joint
        if k < 2:
            w = widths[k + 1]
            far = part.ring(end - u * (JOINT_GAP * depth * w), u, n, w, depth * w, TUBE_PROFILE)
            if near is father_ring:
                narrowing(hand, part, near, far)
            else:
                band(part, near, far)
        else:
            fingertip(hand, part, near, far_end, end, u, n, widths[3], depth * widths[3])
            far = near
        # Flexion: through the joint's centre, turning this part's palm-side
        # point toward its father's, about −s: positive curls toward the palm.
        flexing = near if near is not father_ring else far
        hand.axis(part, flexing[len(flexing) // 2], joint, father_ring[len(father_ring) // 2], -cross(u, n),
                  [("OPEN", 0), ("CLOSED", closed[k])], ranges[k])
        father, father_ring, joint, centre, u_before = part.name, far, far_end, end, u


def fingertip(hand: Hand, part: Part, ring: list[Handle], tip: Handle, end, u, n, width, depth) -> None:
    """Close a digit beyond its last ring with a nail on its back and a pad
    below: the nail is a flat quad of its own from the ring's two upper side
    points to the nail's free edge, with the ring's back point, the cuticle,
    standing behind it in a triangle; the tip (the part's point 1) and the
    pad close the rest."""
    s = cross(u, n)
    edge = end - u * (NAIL_EDGE[0] * depth) + n * (NAIL_EDGE[1] * depth)
    left = part.add(edge - s * (NAIL_EDGE[2] * width))
    right = part.add(edge + s * (NAIL_EDGE[2] * width))
    pad = part.add(end - u * (PAD[0] * depth) + n * (PAD[1] * depth))
    back, up_right, down_right, palm, down_left, up_left = ring
    part.polygons += [[up_left, back, up_right], [up_left, up_right, right, left], [left, right, tip],
                      [right, pad, tip], [left, tip, pad], [down_right, palm, pad], [palm, down_left, pad]]
    for quad in ([up_right, down_right, pad, right], [down_left, up_left, left, pad]):
        part.polygons += flat_or_halved(hand, quad)


# ---------------------------------------------------------------- orienting, checking, writing

def _edges(poly):
    return list(zip(poly, poly[1:] + poly[:1]))


def orient(hand: Hand) -> None:
    """Turn polygons round until each edge is run in opposite directions by
    its two polygons, and then all of them if the normals point in."""
    polys = [(part, i) for part in hand.parts.values() for i in range(len(part.polygons))]
    by_edge: dict[frozenset, list[int]] = {}
    for index, (part, i) in enumerate(polys):
        for a, b in _edges(part.polygons[i]):
            by_edge.setdefault(frozenset((a, b)), []).append(index)
    bad = [sorted(e) for e, ps in by_edge.items() if len(ps) != 2]
    assert not bad, f"edges not shared by exactly two polygons: {bad[:3]}"
    done = [False] * len(polys)
    for seed in range(len(polys)):
        if done[seed]:
            continue
        done[seed] = True
        stack = [seed]
        while stack:
            part, i = polys[stack.pop()]
            for a, b in _edges(part.polygons[i]):
                for j in by_edge[frozenset((a, b))]:
                    if done[j]:
                        continue
                    other, oi = polys[j]
                    if (a, b) in _edges(other.polygons[oi]):  # runs the same way: turn it round
                        other.polygons[oi] = other.polygons[oi][::-1]
                    done[j] = True
                    stack.append(j)
    volume = 0.0
    for part, i in polys:
        ps = [hand.pos(h) for h in part.polygons[i]]
        volume += sum(dot(ps[0], cross(a, b)) for a, b in zip(ps[1:-1], ps[2:])) / 6.0
    if volume < 0:
        for part in hand.parts.values():
            part.polygons = [p[::-1] for p in part.polygons]


def check_closed(hand: Hand) -> None:
    """Every directed edge once, and its reverse once."""
    edges = [e for part in hand.parts.values() for poly in part.polygons for e in _edges(poly)]
    assert len(edges) == len(set(edges)), "an edge is run twice in the same direction"
    present = set(edges)
    assert all((b, a) in present for a, b in edges), "an edge belongs to one polygon only"


def check_planar(hand: Hand) -> None:
    """Every quad flat."""
    for part in hand.parts.values():
        for poly in part.polygons:
            if len(poly) == 4:
                assert planarity([hand.pos(h) for h in poly]) <= PLANAR / 4, (part.name, poly)


def _number(v: float) -> str:
    text = f"{v:.4f}"
    return "0.0000" if text == "-0.0000" else text


def body_text(hand: Hand) -> str:
    n_points = sum(len(p.points) for p in hand.parts.values())
    n_polys = sum(len(p.polygons) for p in hand.parts.values())
    out = [
        "# A right hand after Catmull (1972): the palm, and three parts for the",
        f"# thumb and for each finger; {n_points} points, {n_polys} polygons, one closed surface.",
        "# Generated by examples/make_hand.py, which explains how; do not edit it by",
        "# hand, but change the generator and run",
        "#     python examples/make_hand.py -o examples/hand.body",
        "",
    ]
    for part in hand.parts.values():
        def ref(h: Handle, part: Part = part) -> str:
            if h[0] == part.name:
                return str(h[1])
            assert h[0] == part.father, (part.name, h)
            return f"↑{h[1]}"

        out.append(f"NAME={part.name}")
        if part.father:
            out.append(f"FATHER={part.father}")
        out.append("COLOR=" + " ".join(f"{c:g}" for c in SKIN))
        out.append("POINTS")
        out += [f"{i} {_number(p[0])} {_number(p[1])} {_number(p[2])}" for i, p in enumerate(part.points, start=1)]
        out.append("POLYGONS")
        out += [" ".join(ref(h) for h in poly) for poly in part.polygons]
        for name, places in part.shapes.items():
            out.append(f"SHAPE {name}")
            out += [f"{i} {_number(p[0])} {_number(p[1])} {_number(p[2])}" for i, p in sorted(places.items())]
        for number, (refs, positions, limits) in enumerate(part.axes, start=1):
            out.append(f"AXIS {number} " + " ".join(ref(h) for h in refs))
            out.append(f"RANGE {limits[0]:g} {limits[1]:g}")
            out += [f"{k}={v:g}" for k, v in positions]
        out += [f"END {part.name}", ""]
    return "\n".join(out)


def hand_body_text() -> str:
    hand = build()
    orient(hand)
    check_closed(hand)
    check_planar(hand)
    return body_text(hand)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", help="write the body here (default: standard output)")
    args = parser.parse_args(argv)
    text = hand_body_text()
    if args.output:
        with open(args.output, "w", encoding="utf-8") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
