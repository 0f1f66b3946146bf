"""Camera moves, orbits and fades as the compiler writes them out: every
frame's value, the ends exact, and the paths that are refused — at the
statement, with the frame (mop/paths.py, mop/schedule.py)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from mop.compile import analyse

from .conftest import run_mopc

BODIES = Path(__file__).parent / "golden" / "_bodies"


def compile_text(text: str):
    result = analyse('LOAD "finger.body"\n' + text, "prog.mop", base=BODIES)
    assert not result.errors, "\n".join(e.format() for e in result.errors)
    return result


def errors(text: str) -> list[tuple[int, str]]:
    result = analyse('LOAD "finger.body"\n' + text, "prog.mop", base=BODIES)
    return [(e.span.line, e.message) for e in result.errors]


def per_frame(result, mnemonic: str, obj: str | None = None) -> dict[int, tuple]:
    """frame → the operands of the `mnemonic` instruction written before that frame's DISPLAY."""
    frame, out = 1, {}
    for ins in result.instructions():
        if ins.op.mnemonic == "DISPLAY":
            frame += 1
        elif ins.op.mnemonic == mnemonic and (obj is None or ins.args[0] == obj):
            out[frame] = ins.args
    return out


# ---------------------------------------------------------------- ORBIT

def test_an_orbit_to_the_other_side_keeps_height_and_distance_and_ends_exactly():
    cams = per_frame(compile_text("CAMERA 0, -20, 5, 0, 0, 0\n1, 24, SINE ORBIT 0, 20, 5, 0, 0, 0\n"), "CAMERA")
    assert sorted(cams) == list(range(1, 25))
    for args in cams.values():
        eye = np.array(args[0:3])
        assert math.hypot(*eye) == pytest.approx(math.hypot(20, 5), rel=1e-12)
        assert eye[2] == pytest.approx(5.0, rel=1e-12)
    # The ends are exactly opposite: the eye sets off to its right (+x), counter-clockwise seen from above.
    assert all(cams[f][0] > 0 for f in range(1, 24))
    assert cams[24][:6] == (0.0, 20.0, 5.0, 0.0, 0.0, 0.0)


def test_an_orbit_turns_at_its_rate_and_goes_the_shorter_way():
    cams = per_frame(compile_text("CAMERA 10, 0, 0, 0, 0, 0\n1, 4 ORBIT 0, -10, 0, 0, 0, 0\n"), "CAMERA")
    azimuths = [math.degrees(math.atan2(cams[f][1], cams[f][0])) for f in range(1, 5)]
    assert azimuths == pytest.approx([-22.5, -45, -67.5, -90])


def test_an_orbit_moves_the_centre_and_the_distance_in_straight_lines():
    cams = per_frame(compile_text("CAMERA 10, 0, 0, 0, 0, 0\n1, 2 ORBIT 0, 24, 0, 0, 4, 0, 50\n"), "CAMERA")
    eye, centre, fov = np.array(cams[1][0:3]), np.array(cams[1][3:6]), cams[1][6]
    assert centre.tolist() == pytest.approx([0, 2, 0])
    assert np.linalg.norm(eye - centre) == pytest.approx(15.0)
    assert fov == pytest.approx(40.0)


def test_orbits_that_cannot_be_made_are_errors_at_their_statement():
    assert errors("CAMERA 0, -20, 5, 0, 0, 0\n1, 10 ORBIT 0, 0, 20, 0, 0, 0\n") == [
        (3, "the camera at frame 10 cannot take a picture: it looks along its up vector "
            "(eye 0, 0, 20, centre 0, 0, 0, up 0, 0, 1)")]
    assert [m.split(":")[0] for _, m in errors("ORBIT 20, 0, 5, 0, 0, 0\n")] == ["ORBIT goes round over a frame period"]
    assert errors("1, 10 ORBIT 20, 0, 5, 0, 0, 0, 30, 1, 0, 0\n")[0][1].startswith(
        "ORBIT: an ORBIT turns about the camera's up vector, so it cannot change it")


# ---------------------------------------------------------------- every frame's camera is checked

SWING = "CAMERA 0, -20, 5, 0, 0, 0\n1, 24 CAMERA 0, 20, 5, 0, 0, 0\n"


def test_a_camera_move_over_the_subject_is_an_error_naming_the_frame():
    assert errors(SWING) == [(3, "the camera at frame 12 cannot take a picture: it looks along its up vector "
                                 "(eye 0, 0, 5, centre 0, 0, 0, up 0, 0, 1); a CAMERA move takes the eye in a "
                                 "straight line, an ORBIT goes round the centre")]
    # Between frames, it turns the picture over from one frame to the next.
    (line, message), = errors("CAMERA 0, -20, 5, 0, 0, 0\n1, 11 CAMERA 0, 20, 5, 0, 0, 0\n")
    assert line == 3 and message.startswith("between frames 5 and 6 the camera passes over or under its centre")
    # A cut (one frame) to the other side is no move over anything.
    compile_text("CAMERA 0, -20, 5, 0, 0, 0\n10, 10 CAMERA 0, 20, 5, 0, 0, 0\n")


def test_a_camera_looking_along_the_default_up_vector_is_an_error():
    assert errors("CAMERA 0, 0, 10, 0, 0, 0\n") == [
        (2, "the camera looks along the default up vector (0, 0, 1): give CAMERA an up vector "
            "(ex ey ez cx cy cz fov ux uy uz)")]
    compile_text("CAMERA 0, 0, 10, 0, 0, 0, 30, 0, 1, 0\n")


def test_check_and_contact_refuse_the_swing_with_the_statement(tmp_path):
    (tmp_path / "finger.body").write_bytes((BODIES / "finger.body").read_bytes())
    prog = tmp_path / "swing.mop"
    prog.write_text('LOAD "finger.body"\n' + SWING, encoding="utf-8")
    for args in (("check", prog), ("contact", prog, "--frames", "4", "-o", tmp_path / "sheet.png")):
        done = run_mopc(*args)
        assert done.returncode == 1
        assert done.stderr.startswith(f"{prog}:3:1: error: the camera at frame 12 cannot take a picture")
        assert "Traceback" not in done.stderr
    assert not (tmp_path / "sheet.png").exists()


# ---------------------------------------------------------------- fades

def test_a_fade_goes_from_the_value_in_force_to_the_goal_at_its_rate():
    result = compile_text("INTENSITY 0.2\n11, 20, SINE INTENSITY 1\n")
    values = {f: a[0] for f, a in per_frame(result, "INTENSITY").items()}
    assert values.pop(1) == 0.2  # the set-up's, before frame 1
    assert sorted(values) == list(range(11, 21))
    assert values[20] == 1.0  # exactly, not to within rounding
    steps = np.diff([0.2] + [values[f] for f in range(11, 21)])
    assert steps.sum() == pytest.approx(0.8)
    assert steps[0] < steps[4] and steps[9] < steps[5]  # slow in, slow out


def test_a_fade_of_each_object_colour_starts_from_its_body_colour():
    result = compile_text('1, 2 COLOR "F1", 0, 0, 0\n')
    assert per_frame(result, "COLOR") == {1: ("F1", 0.5, 0.5, 0.5), 2: ("F1", 0.0, 0.0, 0.0)}


def test_a_fade_runs_in_the_vm_to_the_value_given(tmp_path):
    from mop.runtime.vm import VM

    seen = []

    class Settings:
        def frame(self, frame):
            seen.append((frame.settings.ambient, frame.settings.background))

    result = compile_text("1, 4 AMBIENT 0.6\n3, 4 BACKGROUND 1, 1, 1\n")
    VM(sink=Settings()).execute(result.instructions(), BODIES / "prog.mop")
    assert seen[-1] == (0.6, (1.0, 1.0, 1.0))
    assert [a for a, _ in seen] == pytest.approx([0.3, 0.4, 0.5, 0.6])


def test_overlapping_fades_of_one_setting_are_an_error_naming_both():
    assert errors("1, 10 AMBIENT 0\n5, 15 AMBIENT 1\n1, 10 COLOR \"F1\", 1, 0, 0\n1, 10 COLOR \"F2\", 1, 0, 0\n") == [
        (3, "two AMBIENT fades overlap at frame 5 (the other is at line 2); which value either starts from "
            "would be undecided")]


# ---------------------------------------------------------------- rounding (mop/expr.py)

@pytest.mark.parametrize("text, value", [
    ("ROUND(2.5)", 3.0), ("ROUND(-2.5)", -3.0), ("ROUND(3.5)", 4.0), ("ROUND(0.49999999999999994)", 0.0),
    ("ROUND(-0.2)", 0.0), ("FLOOR(-2.5)", -3.0), ("CEIL(-2.5)", -2.0), ("CEIL(-0.5)", 0.0), ("FLOOR(7/2)", 3.0),
])
def test_rounding_takes_halves_away_from_zero(text, value):
    from mop.expr import evaluate
    from mop.parse import parse

    program, _ = parse(f"X = {text}\n")
    got = evaluate(program.items[0].value, {})
    assert got == value and math.copysign(1.0, got) == math.copysign(1.0, value) and isinstance(got, float)
    # The same in a RATE formula, where T is an array.
    assert not errors(f"R: RATE 1 + 0 * {text}\n1, 3, R ROTATE \"F1\", 1, 10\n")


def test_a_routine_splits_an_odd_period_with_floor():
    result = compile_text('H: BEGIN\n  FIRST, FIRST + FLOOR((LAST - FIRST) / 2) ROTATE "F1", 1, 30\nEND\n1, 6 H\n')
    assert sorted(per_frame(result, "ROTATE")) == [1, 2, 3]
    (line, message), = errors('H: BEGIN\n  FIRST, FIRST + (LAST - FIRST) / 2 ROTATE "F1", 1, 30\nEND\n1, 6 H\n')
    assert message.startswith("frame numbers are whole numbers, not 3.5 (FLOOR, CEIL or ROUND make one)")
