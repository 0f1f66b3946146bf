"""Motion toward a goal (docs/mop.md, "Asking where things are" and
"Going to a place"): the pose functions X, Y, Z, DISTANCE and HEADING, an
object's reference point (docs/bodies.md, REFERENCE=), and `MOVE obj TO
place [SHORT BY d]`, which brings the reference point there at the end of
its period whatever else moves the object — all through the real `mopc`."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from tests.conftest import run_mopc

# A box whose reference point (5) is off its turning axis, and a spot 3 across and 4 along from it.
BODY = """\
NAME=BOX
REFERENCE=5
POINTS
1 0 0 0
2 1 0 0
3 1 1 0
4 0 1 1
5 0.5 0.5 0
POLYGONS
1 2 3 4
AXIS 1 2 1 3
CLOSED=40
END BOX
NAME=SPOT
POINTS
1 3.5 4.5 0
2 4.5 4.5 0
3 4.5 5.5 0
POLYGONS
1 2 3
END SPOT
NAME=DIAL
POINTS
1 -9 -9 0
2 -8 -9 0
3 -8 -8 0
POLYGONS
1 2 3
AXIS 1 2 1 3
END DIAL
"""


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    (tmp_path / "box.body").write_text(BODY, encoding="utf-8")
    return tmp_path


def write(folder: Path, program: str) -> Path:
    path = folder / "p.mop"
    path.write_text('LOAD "box.body"\n' + program, encoding="utf-8")
    return path


def motion(folder: Path, program: str) -> list[str]:
    done = run_mopc("compile", write(folder, program), "--contacts", "off", "--emit", "motion", "-o", "-")
    assert done.returncode == 0, done.stderr
    return done.stdout.splitlines()


def states(folder: Path, program: str) -> dict[int, dict]:
    path = write(folder, program)
    done = run_mopc("run", path, "--contacts", "off", "--dump-state", folder / "s.jsonl", "-o", folder / "out")
    assert done.returncode == 0, done.stderr
    rows = [json.loads(line) for line in (folder / "s.jsonl").read_text().splitlines()]
    return {r["frame"]: r for r in rows}


def turned(lines: list[str]) -> list[float]:
    return [float(line.split()[-1]) for line in lines if line.startswith("ROTATE")]


def test_pose_functions_answer_where_things_are_at_the_start_of_the_period(folder):
    lines = motion(folder, """\
AT FRAME 1 ROTATE DIAL 1 BY DISTANCE(BOX, SPOT)
AT FRAME 2 ROTATE DIAL 1 BY HEADING(BOX, SPOT)
AT FRAME 3 ROTATE DIAL 1 BY X(SPOT) + 10 * Y(SPOT, 2) + 100 * Z(SPOT)
IN FRAMES 4 TO 5 MOVE SPOT BY 1, 0, 0
AT FRAME 6 ROTATE DIAL 1 BY X(SPOT)
""")
    values = turned(lines)
    assert values[0] == pytest.approx(5.0, abs=1e-12)  # 3 across, 4 along
    assert values[1] == pytest.approx(math.degrees(math.atan2(4, 3)), abs=1e-9)
    assert values[2] == pytest.approx(3.5 + 45.0, abs=1e-12)
    assert values[3] == pytest.approx(4.5, abs=1e-12)  # after the move of frames 4 and 5


def test_heading_is_counted_counter_clockwise_from_x_seen_from_above(folder):
    lines = motion(folder, """\
IN FRAMES 1 TO 2 MOVE SPOT BY -7, -4, 0
AT FRAME 3 ROTATE DIAL 1 BY HEADING(BOX, SPOT)
""")
    # SPOT's reference point is now at (-3.5, 0.5): straight along -X from the box's.
    assert turned(lines)[0] == pytest.approx(180.0, abs=1e-9)


def test_move_to_an_object_arrives_at_its_reference_point_whatever_else_moves_it(folder):
    s = states(folder, """\
IN FRAMES 1 TO 10 ROTATE BOX 1 BY 90
IN FRAMES 5 TO 20 SMOOTHLY MOVE BOX TO SPOT
IN FRAMES 8 TO 30 ROTATE BOX 1 BY 45
IN FRAMES 12 TO 16 MOVE BOX BY 0, 0, 2
""")
    box, spot = s[20]["objects"]["BOX"]["points"]["5"], s[20]["objects"]["SPOT"]["points"]["1"]
    assert math.dist(box, spot) < 1e-9
    assert math.dist(s[19]["objects"]["BOX"]["points"]["5"], spot) > 1e-3  # it arrives on the last frame


def test_short_by_stops_that_far_short_on_the_line_to_the_target(folder):
    s = states(folder, "IN FRAMES 1 TO 8 MOVE BOX TO SPOT SHORT BY 2\n")
    box, spot = s[8]["objects"]["BOX"]["points"]["5"], s[8]["objects"]["SPOT"]["points"]["1"]
    assert math.dist(box, spot) == pytest.approx(2.0, abs=1e-9)
    assert box == pytest.approx([0.5 + 3 * 3 / 5, 0.5 + 4 * 3 / 5, 0.0], abs=1e-9)


def test_the_classic_spelling_is_a_position_of_a_place(folder):
    words = motion(folder, "IN FRAMES 1 TO 8 MOVE BOX TO SPOT SHORT BY 2\n")
    assert motion(folder, '1, 8 POSITION "BOX", "SPOT", 2\n') == words
    path = write(folder, "IN FRAMES 1 TO 8 MOVE BOX TO SPOT SHORT BY 2\nIN FRAMES 9 TO 10 MOVE BOX TO SPOT\n")
    classic = run_mopc("fmt", "--style", "classic", path)
    assert classic.stdout.splitlines()[1:] == ['1, 8 POSITION "BOX", "SPOT", 2', '9, 10 POSITION "BOX", "SPOT"']
    path.write_text(classic.stdout, encoding="utf-8")
    natural = run_mopc("fmt", "--style", "natural", path)
    assert natural.stdout.splitlines()[1:] == ["IN FRAMES 1 TO 8 MOVE BOX TO SPOT SHORT BY 2",
                                               "IN FRAMES 9 TO 10 MOVE BOX TO SPOT"]


def test_a_routine_takes_an_object_and_a_target_or_a_named_position(folder):
    s = states(folder, """\
DEFINE GO OF WHO, WHERE AS MOVE WHO TO WHERE
IN FRAMES 1 TO 10 GO BOX TO SPOT
IN FRAMES 11 TO 20 GO BOX TO "CLOSED"
""")
    last = s[20]["objects"]
    assert last["BOX"]["angles"]["1"] == pytest.approx(40.0, abs=1e-9)
    assert math.dist(s[10]["objects"]["BOX"]["points"]["5"], last["SPOT"]["points"]["1"]) < 1e-9


def test_a_target_that_is_no_place_lists_what_is_known(folder):
    done = run_mopc("check", write(folder, "IN FRAMES 1 TO 8 MOVE BOX TO NOWHERE\n"))
    assert done.returncode == 1
    assert "p.mop:2:30: error: MOVE BOX TO 'NOWHERE': 'NOWHERE' is neither an object to go to nor a named " \
           "position of 'BOX'; the objects are SPOT, DIAL, and the named positions of 'BOX' CLOSED" in done.stderr
    assert "    IN FRAMES 1 TO 8 MOVE BOX TO NOWHERE\n                                 ^^^^^^^" in done.stderr
    assert "Traceback" not in done.stderr + done.stderr
    misspelt = run_mopc("check", write(folder, "IN FRAMES 1 TO 8 MOVE BOX TO SPTO\n"))
    assert misspelt.returncode == 1 and "did you mean 'SPOT'?" in misspelt.stderr


def test_a_target_passed_to_a_routine_is_judged_where_it_is_bound(folder):
    done = run_mopc("check", write(folder, 'DEFINE GO OF WHO, WHERE AS MOVE WHO TO WHERE\n'
                                           'IN FRAMES 1 TO 8 GO BOX, "TABLE"\n'))
    assert done.returncode == 1
    assert "p.mop:2:40: error: MOVE BOX TO 'TABLE': 'TABLE' is neither an object to go to nor a named position " \
           "of 'BOX'; the objects are SPOT, DIAL, and the named positions of 'BOX' CLOSED (in GO called at line 3)" \
           in done.stderr


def test_two_goals_on_one_object_at_once_are_a_conflict_naming_both(folder):
    done = run_mopc("check", write(folder, "IN FRAMES 1 TO 10 MOVE BOX TO SPOT\n"
                                           "IN FRAMES 8 TO 30 MOVE BOX TO SPOT SHORT BY 1\n"))
    assert done.returncode == 1
    assert "p.mop:3:1: error: this MOVE BOX TO SPOT and the MOVE BOX TO SPOT at line 2 both take 'BOX' " \
           "somewhere on frames 8 to 10" in done.stderr
    after = run_mopc("check", "--contacts", "off", write(folder, "IN FRAMES 1 TO 10 MOVE BOX TO SPOT\n"
                                                                 "IN FRAMES 11 TO 30 MOVE BOX TO SPOT SHORT BY 1\n"))
    assert after.returncode == 0, after.stderr


def test_a_reference_point_must_be_a_point_of_the_object(folder):
    (folder / "box.body").write_text(BODY.replace("REFERENCE=5", "REFERENCE=9"), encoding="utf-8")
    done = run_mopc("check", write(folder, ""))
    assert done.returncode == 1
    assert "box.body:2:11: error: REFERENCE=9: 'BOX' has no point 9 of its own (its points are 1 to 5)" in done.stderr


def test_without_reference_the_first_point_is_the_reference_point(folder):
    (folder / "box.body").write_text(BODY.replace("REFERENCE=5\n", ""), encoding="utf-8")
    s = states(folder, "IN FRAMES 1 TO 4 MOVE BOX TO SPOT\n")
    assert s[4]["objects"]["BOX"]["points"]["1"] == pytest.approx(s[4]["objects"]["SPOT"]["points"]["1"], abs=1e-9)


def test_t_may_be_a_global_and_a_rate_keeps_its_own_t(folder):
    lines = motion(folder, "T = 3\nDEFINE UP AS RATE T\nIN FRAMES T TO T+1 WITH UP ROTATE BOX 1 BY 10\n")
    frames = [i for i, line in enumerate(lines) if line == "DISPLAY"]
    assert len(frames) == 4  # the film runs to frame T+1 = 4
    values = turned(lines)
    assert sum(values) == pytest.approx(10.0, abs=1e-12) and values[0] < values[1]  # slow in: T is the time


def test_the_editor_knows_the_pose_functions(folder):
    from mop.lsp.analysis import analyse

    text = 'LOAD "box.body"\nAT FRAME 1 ROTATE DIAL 1 BY HEADING(BOX, SPOT)\nQ = DISTANCE("'
    a = analyse(text, str(folder / "c.mop"))
    hover = a.hover(2, 30)
    assert hover is not None and hover.startswith('**HEADING**("A", "B")') and "counter-clockwise from +X" in hover
    objects = {c.label for c in a.completion(3, 15)}
    assert objects == {"BOX", "SPOT", "DIAL"}


def test_a_turn_that_asks_after_the_goal_began_cannot_be_counted(folder):
    done = run_mopc("check", "--contacts", "off", write(folder, "IN FRAMES 1 TO 10 MOVE BOX TO SPOT\n"
                                                                "IN FRAMES 5 TO 8 ROTATE BOX 1 BY X(SPOT)\n"))
    assert done.returncode == 1
    assert "p.mop:3:1: error: this ROTATE moves 'BOX' within the MOVE BOX TO SPOT at line 2 (frames 1 to 10), " \
           "which must count it; but it asks where things are at frame 5" in done.stderr
    ahead = run_mopc("check", "--contacts", "off", write(folder, "IN FRAMES 1 TO 10 MOVE BOX TO SPOT\n"
                                                                 "IN FRAMES 1 TO 8 ROTATE BOX 1 BY X(SPOT)\n"
                                                                 "IN FRAMES 5 TO 8 ROTATE DIAL 1 BY X(SPOT)\n"))
    assert ahead.returncode == 0, ahead.stderr


def test_a_misspelt_word_of_the_goal_is_named(folder):
    done = run_mopc("check", write(folder, "IN FRAMES 5 TO 20 MOVE BOX TO SPOT SHROT BY 2\n"))
    assert done.returncode == 1
    assert "p.mop:2:36: error: MOVE in words is `MOVE object BY dx, dy, dz` or `MOVE object TO position` or " \
           "`MOVE object axis TO position` or `MOVE object TO place SHORT BY distance`: expected the word SHORT " \
           "here, not 'SHROT'; did you mean 'SHORT'?" in done.stderr
