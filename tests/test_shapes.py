"""Shapes between extremes (docs/bodies.md, "Shapes"): a body's SHAPE sections,
MOTION's SHAPE instruction and MOP's SHAPE statement, tried as a user meets
them — through `mopc run`, `mopc compile`, `mopc check` and the teletype's
answers — and against the pose the scene makes."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from hypothesis import given, settings
from hypothesis import strategies as st

from mop.compile import analyse
from mop.emit import columns
from mop.runtime.bytecode import decode, encode, pack
from mop.runtime.dis import disassemble
from mop.runtime.motion import parse_motion
from mop.runtime.scene import Scene

from .conftest import run_mopc

# A square palm whose point 3 lifts in shape UP and whose point 2 slides out in
# shape OUT; its axis 1 runs through point 2 along −z. A finger borrows the
# palm's points 3 and 4 (and nothing of its own moves in the palm's shapes).
BODY = """\
NAME=A
POINTS
1 0 0 0
2 1 0 0
3 1 1 0
4 0 1 0
POLYGONS
1 2 3 4
AXIS 1 1 2 4
SHAPE UP
3 1 1 2
SHAPE OUT
2 3 0 0
3 1 1 -1
END A
NAME=B
FATHER=A
POINTS
1 1 2 0
2 0 2 0
POLYGONS
^4 ^3 1 2
END B
"""


@pytest.fixture
def work(tmp_path):
    (tmp_path / "a.body").write_text(BODY)
    return tmp_path


def dump(work, motion: str) -> list[dict]:
    (work / "t.motion").write_text('LOAD "a.body"\n' + motion)
    r = run_mopc("run", "t.motion", "--dump-state", "s.jsonl", cwd=work)
    assert r.returncode == 0, r.stderr
    return [json.loads(line) for line in (work / "s.jsonl").read_text().splitlines()]


def rotated_about_axis(p, degrees):
    """Point p turned about A's axis 1: through (1, 0, 0) along −z."""
    t = math.radians(degrees)
    x, y = p[0] - 1.0, p[1]
    # A right-hand turn about −z is a clockwise turn seen from +z.
    return [1.0 + x * math.cos(t) + y * math.sin(t), -x * math.sin(t) + y * math.cos(t), p[2]]


# ---------------------------------------------------------------- blending, in MOTION

def test_half_a_shape_is_the_midpoint_and_turns_with_the_object(work):
    frames = dump(work, "SHAPE A UP 0.5\nDISPLAY\nROTATE A 1 90\nDISPLAY\n")
    still, turned = (f["objects"]["A"] for f in frames)
    assert still["points"]["3"] == pytest.approx([1, 1, 1], abs=1e-12)  # halfway from z=0 to z=2
    assert still["points"]["4"] == pytest.approx([0, 1, 0], abs=1e-12)  # not in the shape: at rest
    assert still["shapes"] == {"UP": 0.5, "OUT": 0.0}
    # Blended first, then turned: the midpoint (1, 1, 1) turned 90° about the axis.
    assert turned["points"]["3"] == pytest.approx(rotated_about_axis([1, 1, 1], 90), abs=1e-12)
    assert turned["points"]["3"] == pytest.approx([2, 0, 1], abs=1e-12)


def test_two_shapes_add_their_offsets(work):
    (f,) = dump(work, "SHAPE A UP 0.5\nSHAPE A OUT 0.25\nDISPLAY\n")
    points = f["objects"]["A"]["points"]
    # Point 3: rest (1, 1, 0) + 0.5·(0, 0, 2) + 0.25·(0, 0, −1).
    assert points["3"] == pytest.approx([1, 1, 0.75], abs=1e-12)
    assert points["2"] == pytest.approx([1.5, 0, 0], abs=1e-12)  # only OUT moves point 2
    assert points["1"] == pytest.approx([0, 0, 0], abs=1e-12)


def test_a_weight_is_set_not_added_and_zero_is_the_rest_pose(work):
    frames = dump(work, "SHAPE A UP 1\nSHAPE A UP 1\nDISPLAY\nSHAPE A UP 0\nDISPLAY\n")
    assert frames[0]["objects"]["A"]["points"]["3"] == pytest.approx([1, 1, 2], abs=1e-12)
    assert frames[1]["objects"]["A"]["points"]["3"] == pytest.approx([1, 1, 0], abs=1e-12)


def test_borrowed_points_follow_the_shape_of_the_object_that_owns_them(work):
    scene = Scene()
    scene.load_body(work / "a.body")
    finger = scene.get("B")
    corners = scene.pose().poly_vertices[scene.pose().poly_start[finger.polygons.start]:][:4]
    scene.set_shape("A", "UP", 0.5)
    scene.rotate("A", 1, 90)
    pose = scene.pose()
    borrowed = pose.points[corners[1]]  # B's ^3 is A's point 3
    assert borrowed == pytest.approx(pose.points[scene.get("A").point_index[3]])
    assert borrowed == pytest.approx([2, 0, 1], abs=1e-12)


def test_a_scene_without_weights_poses_as_before(work):
    scene = Scene()
    scene.load_body(work / "a.body")
    rest = scene.pose().points.copy()
    scene.set_shape("A", "OUT", 0.75)
    assert not np.array_equal(scene.pose().points, rest)
    scene.set_shape("A", "OUT", 0.0)
    assert np.array_equal(scene.pose().points, rest)


def test_where_answers_the_weights(work):
    (work / "t.motion").write_text('LOAD "a.body"\nSHAPE A OUT 0.5\nWHERE A\nWHERE B\n')
    r = run_mopc("run", "t.motion", cwd=work)
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[:2] == [
        "WHERE A = MOVE 0 0 0; ANGLES 1:0; SHAPES UP:0 OUT:0.5; POINT 1 AT 0 0 0",
        "WHERE B = MOVE 0 0 0; ANGLES -; POINT 1 AT 1 2 0",  # B has no shapes: nothing more said
    ]


def test_a_dump_of_an_object_without_shapes_has_no_shapes_entry(work):
    (f,) = dump(work, "DISPLAY\n")
    assert "shapes" not in f["objects"]["B"]
    assert f["objects"]["A"]["shapes"] == {"UP": 0.0, "OUT": 0.0}


# ---------------------------------------------------------------- MOTION text and bytecode

def test_text_and_bytecode_round_trip(work):
    text = 'LOAD "a.body"\nSHAPE A UP 0.5\nSHAPE A OUT 1\nDISPLAY\nSHAPE A UP 0\nDISPLAY\n'
    (work / "t.motion").write_text(text)
    assert run_mopc("asm", "t.motion", "-o", "t.mob", cwd=work).returncode == 0
    dis = run_mopc("dis", "t.mob", cwd=work)
    assert dis.returncode == 0, dis.stderr
    assert dis.stdout == text
    data = (work / "t.mob").read_bytes()
    assert encode(parse_motion(disassemble(decode(data)), "t.motion")) == data
    assert data[data.index(b"\x58"):].startswith(b"\x58")  # SHAPE is opcode 0x58


@pytest.mark.parametrize("line, message", [
    ("SHAPE A UP 1.5", "a shape's weight lies between 0 (the object as its POINTS give it) and 1 (the shape itself)"),
    ("SHAPE A UP -0.25", "a shape's weight lies between 0 (the object as its POINTS give it) and 1 (the shape "
                         "itself)"),
    ("SHAPE A UPP 1", "'A' has no shape 'UPP'; did you mean 'UP'?"),
    ("SHAPE B UP 1", "'B' has no shape 'UP' (it has no SHAPE in its body file)"),
    ("SHAPE C UP 1", "unknown object 'C'"),
])
def test_a_bad_shape_instruction_is_refused_at_its_line(work, line, message):
    (work / "t.motion").write_text(f'LOAD "a.body"\n{line}\nDISPLAY\n')
    r = run_mopc("run", "t.motion", "--dump-state", "s.jsonl", cwd=work)
    assert r.returncode == 1
    assert "t.motion:2:" in r.stderr and f"error: {message}" in r.stderr
    assert f"    {line}\n" in r.stderr and "^" in r.stderr
    assert "Traceback" not in r.stderr
    assert not (work / "s.jsonl").exists()  # written whole or not at all


def test_a_weight_out_of_range_in_bytecode_is_refused_by_the_loader(work):
    (work / "t.motion").write_text('LOAD "a.body"\nSHAPE A UP 0.5\nDISPLAY\n')
    assert run_mopc("asm", "t.motion", "-o", "t.mob", cwd=work).returncode == 0
    data = bytearray((work / "t.mob").read_bytes())
    at = data.index(np.float64(0.5).tobytes())
    data[at:at + 8] = np.float64(1.5).tobytes()
    (work / "bad.mob").write_bytes(bytes(data))
    r = run_mopc("run", "bad.mob", cwd=work)
    assert r.returncode == 1
    assert f"at byte {at}: instruction 2 (SHAPE): a shape's weight lies between 0" in r.stderr
    assert "Traceback" not in r.stderr


# ---------------------------------------------------------------- body files

# Eight lines of an object; its shapes start on line 9.
SQUARE = "NAME=A\nPOINTS\n1 0 0 0\n2 1 0 0\n3 1 1 0\n4 0 1 0\nPOLYGONS\n1 2 3\n"


@pytest.mark.parametrize("lines, message, caret", [
    ("SHAPE UP\n9 0 0 0\n", "shape UP of 'A' gives point 9, but 'A' has no point 9 of its own (its points are 1 "
                            "to 4); a shape moves only the object's own points", "9"),
    ("SHAPE UP\n3 0 0 0\n3 1 1 1\n", "point 3 is given twice in shape UP of 'A' (first on line 10)", "3"),
    ("SHAPE OUT\n2 2 0 0\nSHAPE OUT\n1 0 0 0\n",
     "'A' already has a shape OUT (line 9); each shape of an object has a name of its own", "OUT"),
    ("SHAPE\n", "expected SHAPE and the shape's name (one word), alone on its line; its points follow it, one a "
                "line; found the end of the line", None),
    ("SHAPE UP\n^3 0 0 0\n", "expected a point number and three coordinates; found '^3'", "^3"),
])
def test_body_errors_are_reported_at_their_place(work, lines, message, caret):
    body = SQUARE + lines + "END A\n"
    (work / "bad.body").write_text(body)
    (work / "t.motion").write_text('LOAD "bad.body"\nDISPLAY\n')
    r = run_mopc("run", "t.motion", cwd=work)
    assert r.returncode == 1
    assert "Traceback" not in r.stderr
    first = r.stderr.splitlines()[0]
    assert first.startswith("bad.body:") and first.endswith(f"error: {message}"), r.stderr
    if caret is not None:
        line, col = map(int, first.split(":")[1:3])
        assert body.splitlines()[line - 1][col - 1:].startswith(caret)
        assert r.stderr.splitlines()[2] == "    " + " " * (col - 1) + "^" * len(caret)


def test_a_shape_outside_an_object_is_an_error(work):
    (work / "bad.body").write_text("SHAPE UP\n1 0 0 0\n")
    (work / "t.motion").write_text('LOAD "bad.body"\n')
    r = run_mopc("run", "t.motion", cwd=work)
    assert r.returncode == 1
    assert "bad.body:1:1: error: SHAPE UP is outside an object; an object begins with NAME= and ends with END" \
        in r.stderr


# ---------------------------------------------------------------- MOP

def compiled_weights(work, program: str) -> list[str]:
    (work / "p.mop").write_text('LOAD "a.body"\n' + program)
    r = run_mopc("compile", "p.mop", "--emit", "motion", "-o", "p.motion", cwd=work)
    assert r.returncode == 0, r.stderr
    return (work / "p.motion").read_text().splitlines()


def test_a_rate_table_spreads_a_weight_and_reaches_its_total_exactly(work):
    lines = compiled_weights(work, "UP: TABLE 0, 1, 3, 1\n1, 4, UP SHAPE A, UP, 1\n5, 7 SHAPE A TOWARD UP BY -0.3\n")
    weights = [float(line.split()[-1]) for line in lines if line.startswith("SHAPE A UP")]
    # The table's area to t = i/4 over its whole area (4/3 · 3 = 4 … see docs/mop.md, Rates): 1/16, 5/18, 17/24, 1.
    assert weights[:4] == pytest.approx([1 / 16, 5 / 18, 17 / 24, 1.0], abs=1e-12)
    assert weights[3] == 1.0  # exactly: a weight that misses 1 in the last bit would be out of range
    assert weights[4:] == pytest.approx([0.9, 0.8, 0.7], abs=1e-12)
    assert lines.count("DISPLAY") == 7


def test_two_statements_of_one_shape_add_up_in_any_order(work):
    a = compiled_weights(work, "1, 4 SHAPE A, UP, 0.5\n3, 6, SINE SHAPE A, UP, 0.5\nSHAPE A, OUT, 0.25\n")
    b = compiled_weights(work, "SHAPE A, OUT, 0.25\n3, 6, SINE SHAPE A, UP, 0.5\n1, 4 SHAPE A, UP, 0.5\n")
    assert a == b
    assert a[1] == "SHAPE A OUT 0.25"  # the set-up's weight, before frame 1
    assert [x for x in a if x.startswith("SHAPE A UP")][-1] == "SHAPE A UP 1"


def test_a_shape_blended_by_mop_renders_the_same_pose_as_by_hand(work):
    (work / "p.mop").write_text('LOAD "a.body"\n1, 2 SHAPE A, UP, 1\n1, 2 ROTATE A, 1, 90\n')
    assert run_mopc("compile", "p.mop", "-o", "p.mob", cwd=work).returncode == 0
    r = run_mopc("run", "p.mob", "--dump-state", "s.jsonl", cwd=work)
    assert r.returncode == 0, r.stderr
    first, last = (json.loads(x)["objects"]["A"] for x in (work / "s.jsonl").read_text().splitlines())
    assert first["points"]["3"] == pytest.approx(rotated_about_axis([1, 1, 1], 45), abs=1e-9)
    assert last["points"]["3"] == pytest.approx([2, 0, 2], abs=1e-9)


def test_weight_and_place_queries_see_the_shapes(work):
    lines = compiled_weights(work, "1, 2 SHAPE A, UP, 0.5\n3, 3 SHAPE A, OUT, WEIGHT(A, UP)\n"
                                   "4, 4 ROTATE A, 1, Z(A, 3)\n")
    assert "SHAPE A OUT 0.5" in lines
    # At frame 4, point 3 is at z = 0.5·2 + 0.5·(−1) = 0.5.
    assert "ROTATE A 1 0.5" in lines


@pytest.mark.parametrize("statement, message", [
    ("1, 10 SHAPE A, UP, 0.75\n5, 10 SHAPE A, UP, 0.5\n",
     "3:1: error: this SHAPE takes the weight of shape UP of 'A' to 1.09167 at frame 9; a shape's weight lies "
     "between 0 (the object as its POINTS give it) and 1 (the shape itself)"),
    ("SHAPE A, UP, -0.5\n", "2:1: error: this SHAPE takes the weight of shape UP of 'A' to -0.5 at set-up"),
    ("SHAPE A, UPP, 1\n", "2:10: error: 'A' has no shape 'UPP'; did you mean 'UP'?"),
    ("SHAPE B, UP, 1\n", "2:10: error: 'B' has no shape 'UP' (it has no SHAPE in its body file)"),
    ("SHAPE C, UP, 1\n", "2:7: error: unknown object 'C'"),
])
def test_mop_errors(work, statement, message):
    (work / "p.mop").write_text('LOAD "a.body"\n' + statement)
    r = run_mopc("check", "p.mop", cwd=work)
    assert r.returncode == 1
    assert f"p.mop:{message}" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr


def test_the_natural_form_is_the_same_program(work):
    (work / "p.mop").write_text('LOAD "a.body"\n10, 40, SINE SHAPE "A", "OUT", 1\n')
    r = run_mopc("fmt", "--style", "natural", "p.mop", cwd=work)
    assert r.returncode == 0, r.stderr
    assert r.stdout == 'LOAD "a.body"\nIN FRAMES 10 TO 40 SMOOTHLY SHAPE A TOWARD OUT BY 1\n'
    (work / "n.mop").write_text(r.stdout)
    back = run_mopc("fmt", "--style", "classic", "n.mop", cwd=work)
    assert back.stdout == 'LOAD "a.body"\n10, 40, SINE SHAPE "A", "OUT", 1\n'
    for name in ("p", "n"):
        assert run_mopc("compile", f"{name}.mop", "-o", f"{name}.mob", cwd=work).returncode == 0
    assert (work / "p.mob").read_bytes() == (work / "n.mob").read_bytes()


def test_the_studio_draws_a_frame_with_its_weights(work):
    from PIL import Image

    from mop.studio.film import compile_film

    program = 'LOAD "a.body"\nRESOLUTION 64, 48\nCAMERA 0.5, -4, 3, 0.5, 0.5, 0.5\n1, 4 SHAPE A, UP, 1\n'
    (work / "p.mop").write_text(program)
    film, _, errors = compile_film(work / "p.mop")
    assert film is not None, errors
    r = run_mopc("run", "p.mop", "-o", "frames/", cwd=work)
    assert r.returncode == 0, r.stderr
    for n in (2, 4):
        drawn = np.asarray(Image.open(work / "frames" / f"frame_{n:04d}.png").convert("RGB"))
        assert np.array_equal(film.picture(n), drawn)
    assert not np.array_equal(film.picture(1), film.picture(4))  # the shape shows


def test_the_teletype_completes_shapes_and_refuses_a_weight_out_of_range(work):
    from mop.repl import Completer
    from mop.runtime.vm import VM

    vm = VM()
    vm.scene.load_body(work / "a.body")
    c = Completer(vm)
    assert c.candidates("SHAPE ") == ["A", "B"]
    assert c.candidates("SHAPE A ") == ["UP", "OUT"]
    assert c.candidates("SHAPE B ") == []
    r = run_mopc("repl", "a.body", cwd=work, stdin="SHAPE A UP 0.5\nSHAPE A UP 2\nWHERE A\nQUIT\n")
    assert r.returncode == 1  # read from a pipe, a session with an error fails, as a script would
    assert "<teletype>:2:7: error: a shape's weight lies between 0" in r.stderr
    assert "SHAPES UP:0.5 OUT:0" in r.stdout  # the refused line left the weight as it was


# The golden case's statements, whose order must not change a bit of the film.
SHAPE_LINES = ['LOAD "palm.body"', "FRAMES 8", "UP: TABLE 0, 1, 3, 1", 'SHAPE "PALM", "SPREAD", 0.25',
               '1, 4, UP SHAPE "PALM", "CUPPED", 1', '5, 8 SHAPE "PALM", "CUPPED", -0.5',
               '3, 6, SINE SHAPE "PALM", "SPREAD", 0.75', '2, 8 SHAPE "FINGER", "CURLED", WEIGHT("PALM", "SPREAD")',
               '1, 8 ROTATE "PALM", 1, 40']
BODIES = Path(__file__).parent / "golden" / "_bodies"


def shape_bytecode(lines: list[str]) -> bytes:
    result = analyse("\n".join(lines) + "\n", "prog.mop", base=BODIES)
    assert not result.errors, [e.format() for e in result.errors]
    data = encode(list(result.instructions()))
    assert pack(*columns(result.schedule)) == data  # the whole-film emitter makes the same bytes
    return data


@given(st.randoms(use_true_random=False))
@settings(max_examples=10, deadline=None)
def test_shuffled_shape_statements_give_identical_bytecode(rnd):
    lines = list(SHAPE_LINES)
    rnd.shuffle(lines)
    assert shape_bytecode(lines) == shape_bytecode(SHAPE_LINES)


def test_a_shape_of_a_few_far_apart_points_blends_as_one_of_neighbours(tmp_path):
    # Points 1 and 12 of twelve: the shape is kept point by point, not as a run
    # of twelve offsets; both ways give the same points.
    points = "".join(f"{n} {n} 0 0\n" for n in range(1, 13))
    body = f"NAME=R\nPOINTS\n{points}SHAPE FAR\n1 1 0 4\n12 12 0 -4\nSHAPE NEAR\n5 5 0 4\n6 6 0 -4\nEND R\n"
    scene = Scene()
    scene.load_body("r.body", text=body)
    far, near = scene.shape("R", "FAR"), scene.shape("R", "NEAR")
    assert far.run_offsets is None and near.run_offsets is not None
    scene.set_shape("R", "FAR", 0.25)
    scene.set_shape("R", "NEAR", 0.5)
    z = scene.pose().points[:, 2]
    assert z.tolist() == [1.0, 0, 0, 0, 2.0, -2.0, 0, 0, 0, 0, 0, -1.0]
