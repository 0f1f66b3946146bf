"""Objects passing into each other: every stretch of frames, its deepest
frame and the statements to blame, checked on boxes whose frames can be
worked out by hand, on the hand (a finger curled into the palm), on the skin
across a joint, and on pairs exempted by TOUCH. Positions keep a margin of a
tenth of a unit or more from touching, so that no last bit decides a test."""

from __future__ import annotations

from pathlib import Path

import pytest

from mop.compile import analyse
from mop.conflicts import Policy

from .conftest import EXAMPLES, checked, compile_refused, run_mopc


def box(name: str, lo, hi, extra: str = "") -> str:
    """A closed box from corner `lo` to corner `hi`, its faces turned outward."""
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    corners = [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0),
               (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]
    points = "\n".join(f"{i} {x:g} {y:g} {z:g}" for i, (x, y, z) in enumerate(corners, start=1))
    faces = "1 4 3 2\n5 6 7 8\n1 2 6 5\n2 3 7 6\n3 4 8 7\n4 1 5 8"
    return f"NAME={name}\n{extra}POINTS\n{points}\nPOLYGONS\n{faces}\nEND {name}\n"


# A wall 2 thick in x and 10 across, and a unit cube to its right that a MOVE
# takes through it: x from 10.1 − f/4 to 11.1 − f/4 on frame f.
WALL = box("WALL", (0, -5, -5), (2, 5, 5))
CUBE = box("CUBE", (10.1, -0.5, -0.5), (11.1, 0.5, 0.5))


def compile_in(folder: Path, bodies: dict[str, str], program: str, policy: Policy = Policy()):
    for name, text in bodies.items():
        (folder / name).write_text(text, encoding="utf-8")
    loads = "".join(f'LOAD "{name}"\n' for name in bodies)
    text = loads + program
    (folder / "prog.mop").write_text(text, encoding="utf-8")
    return analyse(text, str(folder / "prog.mop"), policy=policy)


def contacts(compiled):
    return [c for c in compiled.conflicts if c.kind == "contact"]


def test_two_boxes_that_pass_through_each_other_over_known_frames(tmp_path):
    c = compile_in(tmp_path, {"boxes.body": WALL + CUBE}, '1,100 MOVE "CUBE",-25,0,0\n')
    # In the wall while 10.1 − f/4 < 2 and 11.1 − f/4 > 0: frames 33 to 44.
    (conflict,) = contacts(c)
    assert (conflict.first, conflict.last) == (33, 44)
    assert conflict.objects == ("CUBE", "WALL")
    # Deepest where a point of the cube's surface comes nearest the middle of
    # the wall (x = 1): the centre of a side triangle, two thirds of the way
    # along, at x = 0.35 + 2/3 on frame 39, 0.98 from either face.
    assert conflict.worst == 39
    assert [d.message for d in c.diagnostics] == [
        'frames 33–44: CUBE passes into WALL (deepest at frame 39, 0.98 inside); moved there by line 2 '
        '(MOVE "CUBE",-25,0,0)']
    assert [d.severity for d in c.diagnostics] == ["warning"] and not c.errors


def test_nothing_is_reported_where_nothing_is_wrong(tmp_path):
    # The same move a unit higher than the wall: it passes 0.5 over it.
    high = box("CUBE", (10.1, -0.5, 5.5), (11.1, 0.5, 6.5))
    c = compile_in(tmp_path, {"boxes.body": WALL + high}, '1,100 MOVE "CUBE",-25,0,0\n')
    assert c.conflicts == [] and c.diagnostics == []
    for program in (EXAMPLES / "hand-minute.mop", EXAMPLES / "figure2.mop"):
        assert analyse(program.read_text(encoding="utf-8"), str(program)).conflicts == []


def test_a_box_inside_another_without_crossing_is_still_in_it(tmp_path):
    # The cube passes through the middle of a big hollow box; while it is
    # wholly inside, no surface crosses, and the stretch goes on unbroken.
    big = box("BIG", (0, -5, -5), (6, 5, 5))
    c = compile_in(tmp_path, {"boxes.body": big + CUBE}, '1,100 MOVE "CUBE",-25,0,0\n')
    (conflict,) = contacts(c)
    # In the box while 10.1 − f/4 < 6 and 11.1 − f/4 > 0: frames 17 to 44.
    assert (conflict.first, conflict.last) == (17, 44)


def test_a_finger_that_closes_into_the_palm(tmp_path):
    (tmp_path / "hand.body").write_text((EXAMPLES / "hand.body").read_text(encoding="utf-8"), encoding="utf-8")
    program = ('CURL(A): BEGIN\n  ROTATE "LITTLE1", 1, A\n  ROTATE "LITTLE2", 1, A\n  ROTATE "LITTLE3", 1, 0.8 * A\n'
               'END\n1, 40 CURL 100\n41, 60 CURL -100\n')
    c = compile_in(tmp_path, {}, 'LOAD "hand.body"\n' + program)
    (conflict,) = contacts(c)
    assert conflict.objects == ("LITTLE3", "PALM")
    assert (conflict.first, conflict.last, conflict.worst) == (40, 40, 40)
    # The call that curls it is blamed; the one that uncurls it starts after the deepest frame.
    assert [b.line for b in conflict.blamed] == [7]
    assert conflict.message.endswith("moved there by line 7 (CURL 100)")
    assert conflict.diagnostic().span.line == 7
    # Within its fist's CLOSED, the finger stays clear of the palm.
    c = compile_in(tmp_path, {}, 'LOAD "hand.body"\n1, 40 POSITION "LITTLE1", 1, "CLOSED"\n'
                                 '1, 40 POSITION "LITTLE2", 1, "CLOSED"\n1, 40 POSITION "LITTLE3", 1, "CLOSED"\n')
    assert c.conflicts == []


def test_the_skin_across_a_joint_is_where_the_joint_puts_it(tmp_path):
    # FLAP2's square borrows two points of FLAP1, so it is soft: it folds up
    # with the joint. A post stands where it lies after a quarter turn, and
    # nowhere near where it lies flat.
    flaps = (EXAMPLES / "flaps.body").read_text(encoding="utf-8")
    post = box("POST", (1.3, 0.4, 1.3), (1.5, 0.6, 1.6))
    c = compile_in(tmp_path, {"flaps.body": flaps, "post.body": post}, '1,10 ROTATE "FLAP2",1,90\n')
    (conflict,) = contacts(c)
    # The square turns about the line x = 1, z = 1, 9° a frame; it cuts the
    # post's side (x 1.3 to 1.5, z 1.3 to 1.6) while its angle is from 31°
    # to 63.4°: frames 4 (36°) to 7 (63°).
    assert (conflict.first, conflict.last) == (4, 7)
    assert set(conflict.objects) == {"FLAP2", "POST"}


def test_a_touch_exempts_the_pair_over_its_frames_only(tmp_path):
    c = compile_in(tmp_path, {"boxes.body": WALL + CUBE},
                   '1,100 MOVE "CUBE",-25,0,0\n36,40 TOUCH "WALL", "CUBE"\n')
    assert [(k.first, k.last) for k in contacts(c)] == [(33, 35), (41, 44)]
    routine = 'HOLD: TOUCH "CUBE", "WALL"\n36,40 HOLD\n'
    c = compile_in(tmp_path, {"boxes.body": WALL + CUBE}, '1,100 MOVE "CUBE",-25,0,0\n' + routine)
    assert [(k.first, k.last) for k in contacts(c)] == [(33, 35), (41, 44)]
    c = compile_in(tmp_path, {"boxes.body": WALL + CUBE}, '1,100 MOVE "CUBE",-25,0,0\nTOUCH "CUBE", "WALL"\n')
    assert c.conflicts == [] and c.diagnostics == []


def test_a_body_file_says_which_objects_are_meant_to_touch(tmp_path):
    cube = box("CUBE", (10.1, -0.5, -0.5), (11.1, 0.5, 0.5), extra="TOUCH=WALL\n")
    c = compile_in(tmp_path, {"boxes.body": WALL + cube}, '1,100 MOVE "CUBE",-25,0,0\n')
    assert c.conflicts == []


def test_a_touch_of_an_unknown_object_or_of_one_object_twice(tmp_path):
    c = compile_in(tmp_path, {"boxes.body": WALL + CUBE},
                   'TOUCH "WALL", "CUBEE"\n1,10 TOUCH "WALL", "WALL"\nTOUCH "WALL", 3\nTOUCH "WALL"\n')
    assert [f"{e.span.line}:{e.span.col}: {e.message}" for e in c.errors] == [
        "2:15: TOUCH names an unknown object 'CUBEE'; did you mean 'CUBE'?",
        "3:1: TOUCH names 'WALL' twice: it exempts two objects from each other",
        "4:15: TOUCH expects a string here (a name in quotes), not 3",
        "5:1: TOUCH takes 2 arguments (object object), not 1",
    ]


def test_objects_in_each_other_at_rest_blame_no_statement(tmp_path):
    inside = box("CUBE", (0.5, -0.5, -0.5), (1.5, 0.5, 0.5))
    c = compile_in(tmp_path, {"boxes.body": WALL + inside}, 'FRAMES 5\n')
    (conflict,) = contacts(c)
    assert (conflict.first, conflict.last) == (1, 5)
    assert conflict.message.endswith("no statement moves them there: they are so at rest, as the body files have them")


def test_a_father_carries_both_alike_and_is_not_blamed(tmp_path):
    # Two cubes hang from one BASE; turning the base moves both alike, and
    # only the statement that moves one relative to the other is blamed.
    base = box("BASE", (-20, -20, -20), (-19, -19, -19))
    left = box("LEFT", (0, 0, 0), (1, 1, 1), extra="FATHER=BASE\n")
    right = box("RIGHT", (3.1, 0, 0), (4.1, 1, 1), extra="FATHER=BASE\n")
    c = compile_in(tmp_path, {"boxes.body": base + left + right},
                   '1,20 MOVE "BASE",0,0,5\n1,20 MOVE "RIGHT",-4,0,0\n')
    (conflict,) = contacts(c)
    # RIGHT's left face at 3.1 − f/5 passes LEFT's right face (1) at frame 11.
    assert (conflict.first, conflict.last) == (11, 20)
    assert [b.line for b in conflict.blamed] == [3]


# ---------------------------------------------------------------- through the command line

def test_check_prints_the_conflicts_and_their_table(tmp_path):
    (tmp_path / "boxes.body").write_text(WALL + CUBE, encoding="utf-8")
    assert checked(tmp_path, 'LOAD "boxes.body"\n1,100 MOVE "CUBE",-25,0,0\n', 0) == [
        'prog.mop:2:1: warning: frames 33–44: CUBE passes into WALL (deepest at frame 39, 0.98 inside); moved '
        'there by line 2 (MOVE "CUBE",-25,0,0)',
        '    1,100 MOVE "CUBE",-25,0,0',
        '    ^^^^^^^^^^^^^^^^^^^^^^^^^',
        "1 conflict in the film:",
        "           frames  worst  conflict               statements",
        "  warning  33–44   39     CUBE passes into WALL  line 2",
        "prog.mop: 1 warning",
    ]
    assert run_mopc("check", "prog.mop", "--contacts", "error", cwd=tmp_path).returncode == 1
    assert run_mopc("check", "prog.mop", "--werror", cwd=tmp_path).returncode == 1
    r = run_mopc("check", "prog.mop", "--contacts", "off", cwd=tmp_path)
    assert r.returncode == 0 and r.stderr == "prog.mop: no problems\n"
    compile_refused(tmp_path, "--contacts", "error")


# ---------------------------------------------------------------- the limit of the check

# Three boxes at rest: B and C each stand in A; whether B and C meet decides
# whether two pairs or three meet on every frame.
A_BOX = box("A", (0, 0, 0), (4, 1, 1))
B_BOX = box("B", (0.5, 0.1, 0.1), (1.5, 0.9, 1.9))
C_APART = box("C", (2.5, 0.1, 0.1), (3.5, 0.9, 1.9))
C_IN_B = box("C", (1.2, 0.1, 0.1), (2.2, 0.9, 1.9))


@pytest.fixture
def limit_of_30(monkeypatch):
    """The check's limit of pair-frames, brought down from 2,000,000 so that
    a film of a few frames reaches it."""
    from mop.runtime import contacts as runtime_contacts

    monkeypatch.setattr(runtime_contacts, "MAX_PAIR_FRAMES", 30)


def test_at_its_limit_the_check_looks_at_every_frame(tmp_path, limit_of_30):
    # Two pairs meet on each of 15 frames: 30 pair-frames, the limit itself.
    c = compile_in(tmp_path, {"b.body": A_BOX + B_BOX + C_APART}, "FRAMES 15\n")
    assert [(k.objects, k.first, k.last) for k in contacts(c)] == [(("B", "A"), 1, 15), (("C", "A"), 1, 15)]
    assert [d.severity for d in c.diagnostics] == ["warning", "warning"]


def test_past_its_limit_the_check_says_which_frames_it_did_not_look_at(tmp_path, limit_of_30):
    # Three pairs meet on each frame: frames 1 to 10 are 30 pair-frames, frame 11 would pass the limit.
    c = compile_in(tmp_path, {"b.body": A_BOX + B_BOX + C_IN_B}, "FRAMES 15\n")
    assert [(k.first, k.last) for k in contacts(c)] == [(1, 10)] * 3
    (skipped,) = [d for d in c.diagnostics if "not looked for" in d.message]
    assert skipped.severity == "warning" and skipped.span is None
    assert str(skipped) == (
        f"{tmp_path / 'prog.mop'}: warning: objects passing into each other were not looked for on frames 11–15: "
        "by then the check had looked at pairs of objects close enough to meet on 30 frames (a pair on a frame "
        "counts once), and it looks at no more than 30 (docs/limits.md)")


def test_past_its_limit_mopc_check_warns_and_still_succeeds(tmp_path, limit_of_30, monkeypatch, capsys):
    from mop.cli import main

    (tmp_path / "b.body").write_text(A_BOX + B_BOX + C_IN_B, encoding="utf-8")
    (tmp_path / "prog.mop").write_text('LOAD "b.body"\nFRAMES 11\n', encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    assert main(["check", "prog.mop"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err[0] == ("prog.mop: warning: objects passing into each other were not looked for on frame 11: by then "
                      "the check had looked at pairs of objects close enough to meet on 30 frames (a pair on a frame "
                      "counts once), and it looks at no more than 30 (docs/limits.md)")
    assert err[-1] == "prog.mop: 4 warnings"
    assert main(["check", "prog.mop", "--werror"]) == 1


def test_a_scene_of_many_objects_tests_only_the_pairs_whose_boxes_meet(tmp_path):
    # 400 cubes 3 apart on a grid, at rest but for two moved into their
    # neighbours: of the 79,800 pairs that may meet, only those two meet.
    from mop.conflicts import contact_check

    cubes = "".join(box(f"K{i}", (3 * (i % 20), 3 * (i // 20), 0), (3 * (i % 20) + 1, 3 * (i // 20) + 1, 1))
                    for i in range(400))
    c = compile_in(tmp_path, {"cubes.body": cubes}, '1, 10 MOVE "K0", 2.5, 0, 0\n1, 10 MOVE "K399", 0, -2.5, 0\n')
    # K0's right face at 1 + f/4 reaches K1's left face (3) at frame 8.
    assert [(set(k.objects), k.first, k.last) for k in contacts(c)] == [({"K0", "K1"}, 8, 10),
                                                                        ({"K399", "K379"}, 8, 10)]
    check = contact_check(c.definitions, c.schedule)
    check.run()
    assert check.check.pair_count == 400 * 399 // 2 and check.check.pair_frames == 6
