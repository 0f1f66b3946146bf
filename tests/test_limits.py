"""Joint limits: an axis's RANGE, checked by the compiler over the whole film
(each stretch of frames outside, its worst frame, the statements to blame),
by the VM at each DISPLAY of MOTION text and bytecode, and by the teletype,
which refuses the instruction. Frames and angles are chosen well away from
the ends of the ranges, so that no last bit decides a test."""

from __future__ import annotations

import pytest

from mop.compile import analyse
from mop.conflicts import Policy, conflict_table

from .conftest import checked, compile_refused, run_mopc

# An upper arm and a forearm that bends at the elbow, 0° to 100°.
ARM = """\
NAME=UPPER
POINTS
1 0 0 0
2 1 0 0
3 1 1 0
4 1 0 1
POLYGONS
1 2 3
END UPPER
NAME=FORE
FATHER=UPPER
POINTS
1 2 0 0
2 2 1 0
POLYGONS
1 2 ↑3 ↑2
AXIS 1 ↑1 ↑2 ↑4
RANGE 0 100
STRAIGHT=0
BENT=90
END FORE
"""


@pytest.fixture
def work(tmp_path):
    (tmp_path / "arm.body").write_text(ARM, encoding="utf-8")
    return tmp_path


def compile_text(work, body: str, policy: Policy = Policy()):
    text = 'LOAD "arm.body"\n' + body
    (work / "prog.mop").write_text(text, encoding="utf-8")
    return analyse(text, str(work / "prog.mop"), policy=policy)


def reported(compiled) -> list[str]:
    return [f"{e.span.line}: {e.severity}: {e.message}" for e in compiled.diagnostics]


def test_a_limit_crossed_on_purpose(work):
    c = compile_text(work, '1,100 ROTATE "FORE",1,150\n')
    # 1.5° a frame: past 100° from frame 67 (100.5°), worst at the last frame.
    assert reported(c) == [
        '2: error: FORE axis 1 reaches 150° at frame 100 (its range is 0° to 100°); out from frame 67, to the end '
        'of the film; moved there by line 2 (ROTATE "FORE",1,150: +150°)']
    (conflict,) = c.conflicts
    assert (conflict.kind, conflict.first, conflict.last, conflict.worst) == ("limit", 67, 100, 100)


def test_a_limit_reached_by_the_sum_of_two_overlapping_statements(work):
    c = compile_text(work, '1,100 ROTATE "FORE",1,60\n51,150 ROTATE "FORE",1,60\n151,160 ROTATE "FORE",1,-45\n')
    # Neither alone leaves the range; together they pass 100° at frame 117
    # (100.2°), reach 120° at frame 150, and the turn back is inside at 155 (97.5°).
    (conflict,) = c.conflicts
    assert (conflict.first, conflict.last, conflict.worst) == (117, 154, 150)
    assert reported(c) == [
        '3: error: FORE axis 1 reaches 120° at frame 150 (its range is 0° to 100°); out from frame 117, back in '
        'range at frame 155; moved there by line 2 (ROTATE "FORE",1,60: +60°) and line 3 (ROTATE "FORE",1,60: '
        '+60°)']
    assert [b.line for b in conflict.blamed] == [3, 2]  # equal turns: the later one first, where the error stands
    assert [e.span.line for e in conflict.diagnostics()] == [3, 2]


def test_nothing_is_reported_where_nothing_is_wrong(work):
    # Up to the end of the range exactly, in floating point, and back; and an axis with no range at all.
    c = compile_text(work, '1,37,SINE ROTATE "FORE",1,100\n38,100 POSITION "FORE",1,"STRAIGHT"\n'
                           '1,50 MOVE "UPPER",1,0,0\n')
    assert c.conflicts == [] and c.diagnostics == []


def test_a_close_and_an_open_leave_nothing_standing(work):
    c = compile_text(work, '1,10 ROTATE "FORE",1,90\n11,20 ROTATE "FORE",1,-90\n21,30 ROTATE "FORE",1,105\n')
    (conflict,) = c.conflicts
    assert (conflict.first, conflict.last, conflict.worst) == (30, 30, 30)
    assert [b.line for b in conflict.blamed] == [4]
    assert conflict.when == "out at frame 30 only, to the end of the film"


def test_a_routine_is_blamed_by_its_call_and_the_set_up_says_so(work):
    c = compile_text(work, 'FRAMES 20\nROTATE "FORE",1,50\nBEND(A): ROTATE "FORE",1,A\n1,10 BEND 70\n')
    (conflict,) = c.conflicts
    assert (conflict.first, conflict.last, conflict.worst) == (8, 20, 10)
    assert conflict.message.endswith(
        'moved there by line 3 (ROTATE "FORE",1,50: +50°, at set-up) and line 5 (BEND 70: +70°)')
    assert conflict.blamed[0].line == 5  # the call turned it furthest


def test_below_the_low_end(work):
    c = compile_text(work, '1,10 ROTATE "FORE",1,-30\n11,20 ROTATE "FORE",1,30\n')
    (conflict,) = c.conflicts
    assert conflict.what == "FORE axis 1 reaches -30° at frame 10 (its range is 0° to 100°)"
    assert (conflict.first, conflict.last) == (1, 19)
    assert conflict.message.endswith('moved there by line 2 (ROTATE "FORE",1,-30: −30°)')


def test_a_warning_or_nothing_when_asked(work):
    body = '1,10 ROTATE "FORE",1,130\n'
    warned = compile_text(work, body, Policy(limits="warning"))
    assert [e.severity for e in warned.diagnostics] == ["warning"] and not warned.errors
    assert warned.instructions()  # the film is made
    assert compile_text(work, body, Policy(limits="off")).diagnostics == []


def test_the_summary_table(work):
    # Back at 114° at frame 21, and below 0° from frame 29 (−14°).
    c = compile_text(work, '1,10 ROTATE "FORE",1,130\n21,30 ROTATE "FORE",1,-160\n')
    assert conflict_table(c.conflicts).splitlines() == [
        "2 conflicts in the film:",
        "         frames  worst  conflict                                     statements",
        "  error  8–21    10     FORE axis 1 reaches 130° (range 0° to 100°)  line 2",
        "  error  29–30   30     FORE axis 1 reaches -30° (range 0° to 100°)  line 3",
    ]


# ---------------------------------------------------------------- through the command line

def test_check_and_compile_report_and_fail(work):
    assert checked(work, 'LOAD "arm.body"\n1,20 ROTATE "FORE",1,400\n', 1) == [
        'prog.mop:2:1: error: FORE axis 1 reaches 400° at frame 20 (its range is 0° to 100°); out from frame 6, '
        'to the end of the film; moved there by line 2 (ROTATE "FORE",1,400: +400°)',
        '    1,20 ROTATE "FORE",1,400',
        '    ^^^^^^^^^^^^^^^^^^^^^^^^',
        "1 conflict in the film:",
        "         frames  worst  conflict                                     statements",
        "  error  6–20    20     FORE axis 1 reaches 400° (range 0° to 100°)  line 2",
        "prog.mop: 1 error",
    ]
    compile_refused(work)
    r = run_mopc("compile", "prog.mop", "--limits", "warning", cwd=work)
    assert r.returncode == 0 and "warning: FORE axis 1 reaches 400°" in r.stderr
    assert run_mopc("compile", "prog.mop", "--limits", "warning", "--werror", "-o", "x.mob", cwd=work).returncode == 1


MOTION = """\
LOAD "arm.body"
ROTATE FORE 1 60
DISPLAY
ROTATE FORE 1 60
DISPLAY
ROTATE FORE 1 -60
DISPLAY
"""


def test_the_vm_checks_motion_text_at_each_display(work):
    (work / "film.motion").write_text(MOTION, encoding="utf-8")
    r = run_mopc("run", "film.motion", cwd=work)
    assert r.returncode == 1
    assert r.stderr.splitlines() == [
        "film.motion:4:1: error: at frame 2, FORE axis 1 is at 120°, outside its range (0° to 100°)",
        "    ROTATE FORE 1 60",
        "    ^^^^^^^^^^^^^^^^",
    ]
    r = run_mopc("run", "film.motion", "--limits", "warning", cwd=work)
    assert r.returncode == 0
    assert r.stderr.splitlines()[:3] == [
        "film.motion:4:1: warning: FORE axis 1 reaches 120° at frame 2 (its range is 0° to 100°); out at frame 2 "
        "only, back in range at frame 3",
        "    ROTATE FORE 1 60",
        "    ^^^^^^^^^^^^^^^^",
    ]
    assert run_mopc("run", "film.motion", "--limits", "off", cwd=work).returncode == 0


def test_the_vm_checks_bytecode_and_names_the_mop_statement(work):
    (work / "prog.mop").write_text('LOAD "arm.body"\n1,4 ROTATE "FORE",1,200\n5,8 ROTATE "FORE",1,-200\n',
                                   encoding="utf-8")
    assert run_mopc("compile", "prog.mop", "-g", "--limits", "warning", cwd=work).returncode == 0
    r = run_mopc("run", "prog.mob", cwd=work)
    assert r.returncode == 1
    # 50° a frame: frame 3 is the first outside, and the source map names line 2.
    assert r.stderr.splitlines()[0] == \
        "prog.mop:2:1: error: at frame 3, FORE axis 1 is at 150°, outside its range (0° to 100°)"
    (work / "film.motion").write_text(MOTION, encoding="utf-8")
    assert run_mopc("asm", "film.motion", cwd=work).returncode == 0
    r = run_mopc("run", "film.mob", cwd=work)
    assert r.returncode == 1
    assert r.stderr.splitlines() == [
        "film.mob: instruction 5 (DISPLAY): error: at frame 2, FORE axis 1 is at 120°, outside its range "
        "(0° to 100°); the last instruction to turn it was ROTATE FORE 1 60.0"]


def test_the_teletype_refuses_and_keeps_its_state(work):
    session = "ROTATE FORE 1 60\nROTATE FORE 1 60\nANGLE FORE 1\nPOSITION FORE 1 BENT\nROTATE FORE 1 -95\n" \
              "ANGLE FORE 1\n"
    r = run_mopc("repl", "arm.body", "--log", "s.motion", cwd=work, stdin=session)
    assert r.returncode == 1
    assert r.stdout.splitlines() == ["ANGLE FORE 1 = 60", "ANGLE FORE 1 = 90"]
    assert r.stderr.splitlines() == [
        "<teletype>:2:1: error: refused: this would turn FORE axis 1 to 120°, outside its range (0° to 100°); "
        "it stays at 60°",
        "    ROTATE FORE 1 60",
        "    ^^^^^^^^^^^^^^^^",
        "<teletype>:5:1: error: refused: this would turn FORE axis 1 to -5°, outside its range (0° to 100°); "
        "it stays at 90°",
        "    ROTATE FORE 1 -95",
        "    ^^^^^^^^^^^^^^^^^",
        "wrote s.motion (5 instructions)",
    ]
    journal = (work / "s.motion").read_text(encoding="utf-8")
    assert "ROTATE FORE 1 -95" not in journal and journal.count("ROTATE FORE 1 60") == 1
