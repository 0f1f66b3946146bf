"""The action map's rows (mop/actionmap.py): one per statement or call of the
program in its order, labelled with the values bound, folded open to the
routine's statements, with bars only where something changes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mop.actionmap import DEFAULT_DEPTH, build
from mop.compile import analyse

from .conftest import EXAMPLES

BODIES = Path(__file__).parent / "golden" / "_bodies"


def action_map(text: str, base: Path = BODIES):
    compiled = analyse(text, "prog.mop", base=base)
    assert not compiled.errors, compiled.errors
    return build(compiled)


def spans(row):
    return [(b.first, b.last) for b in row.bars]


@pytest.fixture(scope="module")
def minute():
    compiled = analyse((EXAMPLES / "hand-minute.mop").read_text(), str(EXAMPLES / "hand-minute.mop"))
    return build(compiled)


def test_the_minute_film_has_a_row_per_statement_of_its_plan_in_order(minute):
    rows = minute.shown(DEFAULT_DEPTH)
    assert len(rows) == 28  # 3 set-up statements and the plan's 25 bars
    assert [r.line for r in rows] == sorted(r.line for r in rows)
    assert [r.label for r in rows[:6]] == [
        "RESOLUTION 480, 360", "BACKGROUND 0.1, 0.12, 0.18", "CAMERA -4, 8, 70, 0, 8.5, 0, 30, 0, 1, 0",
        "SWAY", "CAMERA -6, 6, 46, 0, 9, 0, 32, 0, 1, 0", 'SPREAD "SPREAD"']
    assert rows[0].setup and spans(rows[0]) == [(None, None)]
    fist = next(r for r in rows if r.label == "FIST")
    assert (fist.kind, fist.line, fist.frames, spans(fist)) == ("call", 103, (216, 312), [(216, 312)])


def test_calls_open_to_the_routines_statements_with_their_values_bound(minute):
    count = next(r for r in minute.rows if r.label == "COUNT")
    assert [c.label for c in count.children] == [
        "ROTFIN 80, 0, 0, 0", "ROTFIN 0, 80, 0, 0", "ROTFIN 0, 0, 80, 0", "ROTFIN 0, 0, 0, 80",
        "ROTFIN -80, -80, -80, -80"]
    first = count.children[0]
    # The level between is kept: ROTFIN calls BEND calls ROTATE.
    assert [c.label for c in first.children] == [
        'BEND "INDEX1", "INDEX2", "INDEX3", 80', 'BEND "MIDDLE1", "MIDDLE2", "MIDDLE3", 0',
        'BEND "RING1", "RING2", "RING3", 0', 'BEND "LITTLE1", "LITTLE2", "LITTLE3", 0']
    index = first.children[0]
    assert index.params == {"P1": "INDEX1", "P2": "INDEX2", "P3": "INDEX3", "A": 80.0}
    assert [c.label for c in index.children] == ['ROTATE "INDEX1", 1, 80', 'ROTATE "INDEX2", 1, 80',
                                                 'ROTATE "INDEX3", 1, 64']
    assert [(c.line, c.depth, spans(c)) for c in index.children] == [(13, 4, [(745, 768)]), (14, 4, [(745, 768)]),
                                                                     (15, 4, [(745, 768)])]
    assert index.children[2].totals == {"INDEX3 axis 1": pytest.approx(64.0)}


def test_a_motion_that_changes_nothing_has_a_row_and_no_bar(minute):
    count = next(r for r in minute.rows if r.label == "COUNT")
    middle = count.children[0].children[1]
    assert middle.label.endswith(", 0") and middle.bars == [] and middle.frames is None
    assert all(c.bars == [] for c in middle.children)
    assert middle.instances == 3


def test_a_routine_that_calls_itself_is_one_row_with_a_bar_each_time_round(minute):
    wave = next(r for r in minute.rows if r.label == "WAVE 15")
    assert [c.label for c in wave.children] == ['ROTATE "PALM", 3, 15', 'ROTATE "PALM", 3, -30',
                                                'ROTATE "PALM", 3, 15']
    assert spans(wave.children[0]) == [(529, 540), (577, 588), (625, 636), (673, 684)]
    assert spans(wave) == [(529, 720)]
    assert wave.totals == {"PALM axis 3": pytest.approx(0.0, abs=1e-9)}


def test_a_call_cut_by_its_frames_shows_the_frames_it_moves_on():
    text = (Path(__file__).parent / "golden" / "call_bounds" / "prog.mop").read_text()
    m = action_map(text, Path(__file__).parent / "golden" / "call_bounds")
    step, lead = m.rows
    assert step.label == "STEP" and [c.label for c in step.children] == ['ROTATE "F1", 1, 30', 'ROTATE "F1", 1, -30']
    assert spans(step.children[1]) == [(4, 6), (10, 10)]  # the second cycle cut at frame 10
    assert step.children[1].totals == {"F1 axis 1": pytest.approx(-40.0)}
    assert spans(lead.children[0]) == [(5, 6)]


def test_groups_are_rows_with_their_members_under_them():
    m = action_map('LOAD "finger.body"\nSHOW: BEGIN\n  1, 10 ROTATE "F1", 1, 30\n  BEGIN\n'
                   '    11, 20 ROTATE "F2", 1, 0\n    15, 30 ROTATE "F3", 1, 5\n  END\nEND\n')
    (show,) = m.rows
    assert (show.kind, show.label, spans(show)) == ("group", "SHOW: BEGIN … END", [(1, 10), (15, 30)])
    inner = show.children[1]
    assert inner.kind == "group" and [c.label for c in inner.children] == ['ROTATE "F2", 1, 0', 'ROTATE "F3", 1, 5']
    assert [r.depth for r in m.shown(9)] == [1, 2, 2, 3, 3]
    assert len(m.shown(1)) == 1 and len(m.shown(2)) == 3


def test_the_model_is_json(minute):
    data = json.loads(json.dumps(minute.to_json()))
    assert data["frames"] == 1440 and len(data["rows"]) == 28
    fist = next(r for r in data["rows"] if r["label"] == "FIST")
    assert fist["frames"] == [216, 312] and fist["line"] == 103 and fist["kind"] == "call"
    topos = fist["children"][0]
    assert topos["label"] == 'TOPOS "INDEX1", "INDEX2", "INDEX3", "CLOSED"'
    assert topos["children"][0]["bars"][0] == {"first": 216, "last": 312, "label": 'POSITION "INDEX1", 1, "CLOSED"',
                                               "line": 26, "total": pytest.approx(88.0)}
