"""The MOP compiler's behaviour that golden files cannot state as well: exact
totals, the integration rule, order-independence, and robustness on any input."""

from __future__ import annotations

import math
import random
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mop.compile import analyse
from mop.rates import BUILTIN, formula_rate, table_rate
from mop.runtime.bytecode import encode

from .conftest import run_mopc

BODIES = Path(__file__).parent / "golden" / "_bodies"


def compile_text(text: str, base: Path = BODIES):
    result = analyse(text, "prog.mop", base=base)
    assert not result.errors, "\n".join(e.format() for e in result.errors)
    return result


def rotations(result, obj: str, axis: int) -> dict[int, float]:
    """frame → the ROTATE of (obj, axis) on that frame, read from the MOTION program."""
    frame, out = 1, {}
    for ins in result.instructions():
        if ins.op.mnemonic == "DISPLAY":
            frame += 1
        elif ins.op.mnemonic == "ROTATE" and ins.args[:2] == (obj, axis):
            out[frame] = out.get(frame, 0.0) + ins.args[2]
    return out


def test_paper_line_rotates_palm_exactly_30_over_its_period():
    result = compile_text('LOAD "finger.body"\nB: TABLE 0, .2, .6, 1, .6, .2, 0\n76,175,B ROTATE "PALM",1,30\n')
    per_frame = rotations(result, "PALM", 1)
    assert set(per_frame) == set(range(76, 176))
    assert math.fsum(per_frame.values()) == pytest.approx(30.0, abs=1e-9)
    # B's area, integrated independently: trapezoids of a piecewise-linear rate.
    v = np.array([0, .2, .6, 1, .6, .2, 0])
    fine = np.linspace(0, 1, 600_001)
    r = np.interp(fine, np.linspace(0, 1, len(v)), v)
    area = np.concatenate([[0], np.cumsum((r[1:] + r[:-1]) / 2 * np.diff(fine))])
    c = np.interp(np.arange(101) / 100, fine, area / area[-1])
    expected = 30 * np.diff(c)
    assert [per_frame[f] for f in range(76, 176)] == pytest.approx(expected, abs=1e-7)


def test_nothing_moves_outside_the_period():
    result = compile_text('LOAD "finger.body"\n5, 9 ROTATE "F1", 1, 10\n')
    assert set(rotations(result, "F1", 1)) == {5, 6, 7, 8, 9}
    assert result.schedule.frames == 9


@pytest.mark.parametrize("name", sorted(BUILTIN))
@given(total=st.floats(-1e4, 1e4, allow_nan=False), n=st.integers(1, 3000))
@settings(max_examples=40, deadline=None)
def test_builtin_rates_sum_to_the_total(name, total, n):
    changes = BUILTIN[name].changes(total, n)
    assert len(changes) == n
    assert math.fsum(changes) == pytest.approx(total, abs=1e-9 * max(1.0, abs(total)))


@given(values=st.lists(st.floats(0, 100), min_size=1, max_size=30).filter(lambda v: sum(v) > 1e-3),
       total=st.floats(-1e3, 1e3), n=st.integers(1, 2000))
@settings(max_examples=60, deadline=None)
def test_table_rates_sum_to_the_total_and_follow_the_samples(values, total, n):
    rate = table_rate("B", values)
    changes = rate.changes(total, n)
    assert math.fsum(changes) == pytest.approx(total, abs=1e-9 * max(1.0, abs(total)))
    c = rate.fractions(n)
    assert np.all(np.diff(c) >= -1e-15)  # a rate ≥ 0 never runs backwards


@given(dip=st.floats(0.01, 0.9), values=st.lists(st.floats(0, 100), min_size=1, max_size=20).filter(
    lambda v: sum(v) > 1.0), total=st.floats(-1e3, 1e3), n=st.integers(1, 2000))
@settings(max_examples=60, deadline=None)
def test_rates_that_dip_below_zero_still_sum_to_the_total(dip, values, total, n):
    from mop.rates import OVERSHOOT, RateError

    try:
        rate = table_rate("WINDUP", [-dip * max(values), *values])
    except RateError as err:
        assert "too deep" in str(err) or "outweighs" in str(err)
        return
    changes = rate.changes(total, n)
    assert math.fsum(changes) == pytest.approx(total, abs=1e-9 * max(1.0, abs(total)))
    c = rate.fractions(n)
    assert c.min() >= -OVERSHOOT - 1e-12 and c.max() <= 1 + OVERSHOOT + 1e-12


def test_a_formula_rate_may_dip_but_not_too_far():
    from mop.rates import RateError

    rate = formula_rate("R", lambda t: (t - 0.2) * (1 - t))
    c = rate.fractions(100)
    area = lambda t: -t ** 3 / 3 + 0.6 * t ** 2 - 0.2 * t  # of r = (t - 0.2)(1 - t)
    assert c[1] < 0 and c.min() == pytest.approx(area(0.2) / area(1.0), rel=1e-9)
    assert math.fsum(rate.changes(90, 100)) == pytest.approx(90, abs=1e-9)
    with pytest.raises(RateError, match="too deep: at T = 0.49 the change has gone back by 12 times itself"):
        formula_rate("R", lambda t: t - 0.49)


@given(k=st.integers(0, 7), n=st.integers(1, 500), total=st.floats(-500, 500))
@settings(max_examples=40, deadline=None)
def test_formula_rates_match_their_closed_form(k, n, total):
    rate = formula_rate("R", lambda t: t ** k)
    exact = total * np.diff((np.arange(n + 1) / n) ** (k + 1))
    assert rate.changes(total, n) == pytest.approx(exact, abs=1e-9 * max(1.0, abs(total)))


@given(k=st.floats(0.05, 1.0), n=st.integers(1, 500))
@settings(max_examples=40, deadline=None)
def test_steep_formula_rates_are_close_to_their_closed_form(k, n):
    rate = formula_rate("R", lambda t: t ** k)
    exact = 100 * np.diff((np.arange(n + 1) / n) ** (k + 1))
    assert rate.changes(100, n) == pytest.approx(exact, abs=1e-4)


def test_sine_rate_is_slow_in_fast_slow_out():
    d = BUILTIN["SINE"].changes(90, 11)
    assert d[0] < d[2] < d[5] and d[5] > d[8] > d[10]
    assert d == pytest.approx(d[::-1])


PROGRAM_LINES = [
    'LOAD "finger.body"',
    'B: TABLE 0, 1, 3, 1, 0',
    'R: RATE T * (1 - T)',
    'K = 12',
    '76,175,B ROTATE "PALM",1,30',
    'LAB: FIRST,FIRST+50,B ROTATE "PALM",1,30',
    '10, 30 LAB',
    'N = 40',
    'N,N+50 ROTFIN 45,45,50,60;',
    'ROTFIN(A, B, C, D): BEGIN\n  ROTATE "PALM", 2, A\n  ROTATE "F1", 1, B\n  ROTATE "F2", 1, C\n  ROTATE "F3", 1, D\nEND',
    '1, 20, SINE ROTATE "F1", 1, K',
    '15, 25, R ROTATE "F1", 1, -K/2',
    '5, 60 MOVE "PALM", 1, 2, 3',
    '100, 120 POSITION "F2", 1, "CLOSED"',
    '130, 140 ROTATE "F3", 1, ANGLE("F2", 1) / 4',
    'MOVE "PALM", 0, 0, 1',
    'CAMERA 0, -20, 5, 1, 3, 0',
    '150, 170, SLOWOUT CAMERA 10, -10, 5, 1, 3, 0, 40',
    '60, 60 BACKGROUND 0.2, 0.2, 0.2',
    '61, 80, SINE BACKGROUND 0.1, 0.3, 0.2',
    '40, 90 COLOR "F1", 1, 0.5, 0',
    '40, 90 COLOR "F2", 0, 0.5, 1',
    '20, 30 LIGHT 1, 1, 1',
    '171, 199, SINE ORBIT -10, 5, 8, 1, 3, 0',
    'STEP: BEGIN\n  FIRST, FIRST+2 ROTATE "F1", 1, 5\n  FIRST+3, LAST STEP\nEND',
    '180, 200 STEP',
]


@given(st.randoms(use_true_random=False))
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_shuffled_statements_give_identical_bytecode(rnd):
    reference = encode(compile_text("\n".join(PROGRAM_LINES) + "\n").instructions())
    lines = list(PROGRAM_LINES)
    rnd.shuffle(lines)
    assert encode(compile_text("\n".join(lines) + "\n").instructions()) == reference


# Random programs made of MOP's own pieces, right and wrong: the compiler must
# answer each with a result or diagnostics, never an exception.
_WORDS = ["ROTATE", "MOVE", "POSITION", "CAMERA", "LAB", "ROTFIN", "STEP", "BEGIN", "END", "TABLE",
          "RATE", "FRAMES", "LOAD", "SHADING", "COLOR", "DISPLAY", "X", "FIRST", "LAST", "B", "SINE"]
_ATOMS = ['"PALM"', '"F1"', '"F9"', '"CLOSED"', "1", "2", "0", "-3", "1e9", "1e400", "X", "N", "FIRST",
          "LAST", "T", "ANGLE(\"F1\", 1)", "TOGO(\"F1\", 1, \"OPEN\")", "SIN(X)", "(1", ")", "1/0", "SQRT(-1)",
          "MAX()", '"finger.body"', "2^2000"]


def _random_statement(r: random.Random) -> str:
    parts = []
    if r.random() < 0.3:
        parts.append(r.choice(["LAB", "ROTFIN", "STEP", "B", "X", "SINE"]) + r.choice([":", "(A, B):", "(A):"]))
    if r.random() < 0.6:
        parts.append(", ".join(r.choice(_ATOMS) for _ in range(r.choice([1, 2, 2, 3]))))
    parts.append(r.choice(_WORDS))
    parts.append(", ".join(r.choice(_ATOMS) for _ in range(r.randint(0, 5))))
    return " ".join(parts)


@given(st.randoms(use_true_random=False), st.integers(1, 25))
@settings(max_examples=200, deadline=None)
def test_random_programs_give_diagnostics_not_exceptions(rnd, size):
    text = 'LOAD "finger.body"\n' + "\n".join(_random_statement(rnd) for _ in range(size)) + "\n"
    result = analyse(text, "prog.mop", base=BODIES)
    for e in result.errors:
        assert e.span is None or e.span.line >= 1
        e.format()


@given(st.text(max_size=300))
@settings(max_examples=300, deadline=None)
def test_random_text_gives_diagnostics_not_exceptions(text):
    # Each error points into the text (a line it has, a column on that line
    # or just past its end) and is reported there, with the line and a caret.
    result = analyse(text, "prog.mop", base=BODIES)
    lines = text.split("\n")
    for e in result.errors:
        assert e.span is not None, e.message
        assert 1 <= e.span.line <= len(lines) and 1 <= e.span.col <= len(lines[e.span.line - 1]) + 1, \
            (e.span, e.message, text)
        report = e.format()
        assert report.startswith(f"prog.mop:{e.span.line}:{e.span.col}: error: {e.message}"), report
        assert report.split("\n")[-1].strip().startswith("^"), report


# The golden cases that compile (those with an expected MOTION text).
GOLDEN_PROGRAMS = sorted(p.parent / "prog.mop" for p in (Path(__file__).parent / "golden").glob("*/expected.motion"))


@pytest.mark.parametrize("prog", GOLDEN_PROGRAMS, ids=[p.parent.name for p in GOLDEN_PROGRAMS])
def test_column_emitter_writes_the_same_bytes_as_encode(prog):
    result = compile_text(prog.read_text(), base=prog.parent)
    assert result.bytecode() == encode(result.instructions())


def test_column_emitter_on_a_busy_program():
    text = "\n".join(PROGRAM_LINES) + "\nFRAMES 400\n"
    result = compile_text(text)
    assert result.bytecode() == encode(result.instructions())
    assert result.bytecode(origins=True) == encode(result.instructions(origins=True))


def test_all_problems_are_reported_at_once():
    text = 'LOAD "finger.body"\n1, 2 ROTAT "F1", 1, 2\n1, 2 ROTATE "F1", 1\nA = B\nB = A\n1,2,Q ROTATE "F1", 1, 3\n'
    result = analyse(text, "prog.mop", base=BODIES)
    assert [e.span.line for e in result.errors] == [2, 3, 4, 6]


# -- the command line

@pytest.fixture
def work(tmp_path):
    shutil.copy(BODIES / "finger.body", tmp_path / "finger.body")
    (tmp_path / "prog.mop").write_text('LOAD "finger.body"\n1, 4, SINE ROTATE "F1", 1, 40\n'
                                       'ANGLEQ: 5, 5 ROTATE "F2", 1, ANGLE("F1", 1)\n')
    return tmp_path


def test_compile_writes_bytecode_that_runs(work):
    r = run_mopc("compile", "prog.mop", cwd=work)
    assert r.returncode == 0, r.stderr
    assert (work / "prog.mob").read_bytes()[:4] == b"\x1bMOB"
    dump = run_mopc("run", "prog.mob", "--dump-state", "s.jsonl", cwd=work)
    assert dump.returncode == 0, dump.stderr
    import json
    frames = [json.loads(x) for x in (work / "s.jsonl").read_text().splitlines()]
    assert len(frames) == 5
    assert frames[-1]["objects"]["F1"]["angles"]["1"] == pytest.approx(40.0)
    assert frames[-1]["objects"]["F2"]["angles"]["1"] == pytest.approx(40.0)


def test_compile_emit_motion_to_stdout_and_into_another_folder(work):
    r = run_mopc("compile", "prog.mop", "--emit", "motion", "-o", "-", cwd=work)
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[0] == 'LOAD "finger.body"'
    (work / "build").mkdir()
    r = run_mopc("compile", "prog.mop", "--emit", "motion", "-o", "build/prog.motion", cwd=work)
    assert r.returncode == 0, r.stderr
    # Bodies are named from where the output is read.
    assert (work / "build" / "prog.motion").read_text().splitlines()[0] == 'LOAD "../finger.body"'
    assert run_mopc("run", "build/prog.motion", cwd=work).returncode == 0


def test_run_a_mop_program_directly(work):
    r = run_mopc("run", "prog.mop", "--dump-state", "s.jsonl", cwd=work)
    assert r.returncode == 0, r.stderr
    assert len((work / "s.jsonl").read_text().splitlines()) == 5


def test_check_reports_every_error_with_caret_and_exit_1(work):
    (work / "bad.mop").write_text('LOAD "finger.body"\n1, 2 ROTATE "F11", 1, 2\n1, 2, NOPE ROTATE "F1", 1, 2\n')
    r = run_mopc("check", "bad.mop", cwd=work)
    assert r.returncode == 1
    assert "Traceback" not in r.stderr
    lines = r.stderr.splitlines()
    assert lines[0] == "bad.mop:2:13: error: unknown object 'F11'; did you mean 'F1'?"
    assert lines[1] == '    1, 2 ROTATE "F11", 1, 2'
    assert lines[2] == "                ^^^^^"
    assert lines[3].startswith("bad.mop:3:7: error: undefined rate 'NOPE'")
    assert lines[-1] == "bad.mop: 2 errors"
    ok = run_mopc("check", "prog.mop", cwd=work)
    assert (ok.returncode, ok.stdout, ok.stderr) == (0, "", "prog.mop: no problems\n")


def test_failed_compile_writes_nothing(work):
    (work / "bad.mop").write_text('1, 2 ROTATE\n')
    r = run_mopc("compile", "bad.mop", cwd=work)
    assert r.returncode == 1 and not (work / "bad.mob").exists()


def test_a_walk_that_calls_itself_runs_for_any_length():
    text = ('LOAD "finger.body"\nSTEP: BEGIN\n  FIRST, FIRST+11, SINE ROTATE "F1", 1, 30\n'
            '  FIRST+12, FIRST+23, SINE ROTATE "F1", 1, -30\n  FIRST+24, LAST STEP\nEND\n1, 30000 STEP\n')
    result = compile_text(text)
    per_frame = rotations(result, "F1", 1)
    assert len(per_frame) == 30000 and result.schedule.frames == 30000
    assert math.fsum(per_frame[f] for f in range(1, 25)) == pytest.approx(0.0, abs=1e-9)
    assert [inst.statement.span.line for inst in result.schedule.instances][:2] == [3, 4]
    deepest = max(len(inst.calls) for inst in result.schedule.instances)
    assert deepest == 1250


WAVE = ('LOAD "finger.body"\nWAVE(A): BEGIN\n  FIRST, FIRST + 11, SINE ROTATE "F1", 1, A\n'
        '  FIRST + 12, FIRST + 35, SINE ROTATE "F1", 1, -2 * A\n  FIRST + 36, FIRST + 47, SINE ROTATE "F1", 1, A\n'
        '  FIRST + 48, LAST WAVE A\nEND\n')


def test_a_call_bounds_its_recursion_and_cuts_the_last_cycle_where_it_stands():
    result = analyse(WAVE + "1, 100 WAVE 15\n", "prog.mop", base=BODIES)
    assert not result.errors
    assert [w.format().splitlines()[0] for w in result.warnings] == [
        "prog.mop:8:1: warning: the last cycle of WAVE is cut at frame 100, where this call ends: its statements "
        "would run to frame 144"]
    per_frame = rotations(result, "F1", 1)
    assert result.schedule.frames == 100 and max(per_frame) == 100
    # Two whole waves end where they began; the third's first stride (97-108, SINE) stops
    # at frame 100, 4 of its 12 frames in: (1 - cos(pi/3)) / 2 = 1/4 of its 15 degrees.
    assert math.fsum(per_frame[f] for f in range(1, 97)) == pytest.approx(0.0, abs=1e-9)
    assert math.fsum(per_frame[f] for f in range(97, 101)) == pytest.approx(15 / 4, abs=1e-9)
    # Cut, not compressed: the frames it runs are those of the whole stride.
    whole = analyse(WAVE + "1, 144 WAVE 15\n", "prog.mop", base=BODIES)
    assert not whole.diagnostics
    assert [per_frame[f] for f in range(97, 101)] == [rotations(whole, "F1", 1)[f] for f in range(97, 101)]


def test_a_call_inside_a_routine_is_cut_by_its_callers_frames_once_for_all_its_calls():
    text = ('LOAD "finger.body"\nFLICK(A): BEGIN\n  FIRST, FIRST + 3 ROTATE "F2", 1, A\n'
            '  FIRST + 4, FIRST + 7 ROTATE "F2", 1, -A\nEND\n'
            'RIPPLE: BEGIN\n  FIRST, FIRST + 7 FLICK 10\n  FIRST + 6, LAST RIPPLE\nEND\n1, 20 RIPPLE\n')
    result = analyse(text, "prog.mop", base=BODIES)
    assert not result.errors
    assert [w.message for w in result.warnings] == [
        "the last cycle of RIPPLE is cut at frame 20, where this call ends: its statements would run to frame 26"]
    # Flicks start at 1, 7, 13 and 19: the last one's first stride (19-22) moves on 19 and 20 only.
    assert result.schedule.frames == 20
    assert math.fsum(rotations(result, "F2", 1).values()) == pytest.approx(5.0, abs=1e-9)


def test_frames_n_names_the_motions_it_cuts():
    text = (WAVE + "FRAMES 60\n1, 144 WAVE 15\n1, 40 ROTATE \"F2\", 1, 5\n50, 70 MOVE \"PALM\", 1, 0, 0\n"
            "80, 90 RESOLUTION 10, 10\n")
    result = analyse(text, "prog.mop", base=BODIES)
    assert [w.format().splitlines()[0] for w in result.warnings] == [
        "prog.mop:8:1: warning: FRAMES 60 ends the film while these run: WAVE called at line 9 (to frame 144), "
        "MOVE at line 11 (to frame 70), RESOLUTION at line 12 (to frame 90)"]
    assert result.schedule.frames == 60
    assert not analyse(WAVE + "FRAMES 200\n1, 144 WAVE 15\n", "prog.mop", base=BODIES).diagnostics


def test_a_call_with_a_period_of_a_routine_in_frames_of_its_own_is_an_error():
    text = 'LOAD "finger.body"\nLAB: 1, 10 ROTATE "F1", 1, 60\n50, 60 LAB\nLAB\n'
    result = analyse(text, "prog.mop", base=BODIES)
    assert [(e.span.line, e.span.col) for e in result.diagnostics] == [(3, 1)]
    assert result.errors[0].message.startswith("LAB runs in frames of its own")
    ok = compile_text('LOAD "finger.body"\nLAB: 1, 10 ROTATE "F1", 1, 60\nLAB\n')
    assert math.fsum(rotations(ok, "F1", 1).values()) == pytest.approx(60.0)


def angle_after(result, obj: str, axis: int, frame: int) -> float:
    """The angle of (obj, axis) on `frame` (set-up included), from the MOTION program."""
    total, shown = 0.0, 0
    for ins in result.instructions():
        if ins.op.mnemonic == "DISPLAY":
            shown += 1
            if shown == frame:
                return total
        elif ins.op.mnemonic == "ROTATE" and ins.args[:2] == (obj, axis):
            total += ins.args[2]
    raise AssertionError(f"the film has no frame {frame}")


_RATES = ["LINEAR", "SINE", "SLOWIN", "SLOWOUT", "B"]


@given(st.data())
@settings(max_examples=60, deadline=None)
def test_a_position_reaches_its_named_angle_on_its_last_frame_whatever_else_turns_the_axis(data):
    """Goals and turns of one axis at random: every POSITION is at CLOSED (90) on its last frame."""
    lines = ['LOAD "finger.body"', "B: TABLE 0, 1, 3, 1, 0", 'ROTATE "F1", 1, ' + str(data.draw(st.integers(-40, 40)))]
    goals = []
    for _ in range(data.draw(st.integers(1, 3), label="goals")):
        s = data.draw(st.integers(1, 40))
        e = data.draw(st.integers(s, 60))
        goals.append(e)
        lines.append(f'{s}, {e}, {data.draw(st.sampled_from(_RATES))} POSITION "F1", 1, "CLOSED"')
    for _ in range(data.draw(st.integers(0, 4), label="turns")):
        s = data.draw(st.integers(1, 50))
        e = data.draw(st.integers(s, 70))
        lines.append(f'{s}, {e}, {data.draw(st.sampled_from(_RATES))} ROTATE "F1", 1, {data.draw(st.integers(-90, 90))}')
    result = analyse("\n".join(lines) + "\n", "prog.mop", base=BODIES)
    if result.errors:
        # Only goals whose constraints cannot all hold (a rate done before its end) may be refused.
        assert all("cannot all reach" in e.message for e in result.errors), [e.message for e in result.errors]
        return
    for e in goals:
        assert angle_after(result, "F1", 1, e) == pytest.approx(90.0, abs=1e-7)


GOAL_LINES = ['LOAD "finger.body"', 'B: TABLE 0, 1, 3, 1, 0', '1, 20 POSITION "F3", 1, "CLOSED"',
              '11, 30, SINE POSITION "F3", 1, "CLOSED"', '21, 30 ROTATE "F3", 1, 10', 'POSITION "F2", 1, "CLOSED"',
              'ROTATE "F2", 1, -10', '1, 20, B POSITION "F1", 1, "CLOSED"', '1, 20, B POSITION "F1", 1, "CLOSED"',
              '5, 15, SLOWIN ROTATE "F1", 1, 10', '25, 40 POSITION "F1", 1, "OPEN"', '30, 35 ROTATE "F1", 1, 7',
              'TOPOS(P, W): POSITION P, 1, W', '41, 50 TOPOS "F1", "CLOSED"', '45, 50 TOPOS "F1", "CLOSED"']


@given(st.randoms(use_true_random=False))
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_shuffled_goals_give_identical_bytecode(rnd):
    reference = encode(compile_text("\n".join(GOAL_LINES) + "\n").instructions())
    lines = list(GOAL_LINES)
    rnd.shuffle(lines)
    assert encode(compile_text("\n".join(lines) + "\n").instructions()) == reference


def test_goals_of_one_axis_that_overlap_with_different_targets_are_an_error_naming_both():
    text = ('LOAD "finger.body"\nARM: BEGIN\n  FIRST, FIRST + 19 POSITION "F1", 1, "CLOSED"\nEND\n'
            '1, 30 ARM\n10, 30 POSITION "F1", 1, "OPEN"\n5, 15 ROTATE "F1", 1, 10\n')
    result = analyse(text, "prog.mop", base=BODIES)
    assert [e.format().splitlines()[0] for e in result.errors] == [
        "prog.mop:6:1: error: this POSITION turns axis 1 of 'F1' to 'OPEN' while the one at line 3 turns it to "
        "'CLOSED', on frames 10 to 20: the axis cannot reach both"]


def test_recursion_over_the_same_frames_is_runaway():
    result = analyse('LOAD "finger.body"\nR: BEGIN\n  1, 2 ROTATE "F1", 1, 1\n  FIRST, LAST R\nEND\n1, 9 R\n',
                     "prog.mop", base=BODIES)
    assert [(e.span.line, e.message.split(":")[0]) for e in result.errors] == [(4, "runaway recursion")]


@pytest.mark.parametrize("text, messages", [
    # Found by fuzzing the language server.
    ('LOAD "finger.body"\nA = MAX( 3)\n1, 1 ROTATE "F1", 1, A\n', []),
    ('LOAD "finger.body"\nA = B + 1\nD = C * 2\nC = A\n1, 2 ROTATE "F1", 1, A\n', ["'B' has no value here"]),
])
def test_regressions(text, messages):
    result = analyse(text, "prog.mop", base=BODIES)
    assert [e.message for e in result.errors] == messages


def test_the_documentation_describes_each_built_in_rate_as_the_compiler_does():
    text = (Path(__file__).resolve().parents[1] / "docs" / "mop.md").read_text(encoding="utf-8")
    rows = {m[1]: (m[2], m[3]) for m in
            re.finditer(r"^\| `([A-Z]+)`(?: \(the default\))? \| (.+?) \| (.+?) \|$", text, re.M)}
    assert {name: rows.get(name) for name in BUILTIN} == {name: (r.formula, r.feel) for name, r in BUILTIN.items()}
