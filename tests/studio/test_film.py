"""The studio's film: every frame's state is the VM's, bit for bit, so that
its pictures are `mopc run`'s; and the action map's rows."""

from __future__ import annotations


import numpy as np

from mop.runtime.vm import VM
from mop.studio.actionmap import placed
from mop.studio.film import compile_film

from .conftest import EXAMPLES, hand_folder


class _States:
    def __init__(self):
        self.states = []

    def frame(self, frame):
        self.states.append((frame.scene.axis_angles.copy(), frame.scene.translations.copy(), frame.camera,
                            frame.settings, frame.colors, frame.scene.shape_weights.copy()))


def test_every_frame_of_the_minute_film_has_the_vms_state_exactly():
    path = EXAMPLES / "hand-minute.mop"
    film, compiled, diagnostics = compile_film(path)
    assert film is not None and film.frames == 1440
    sink = _States()
    VM(sink=sink, teletype=lambda line: None, limits="off").run_program(compiled.instructions(), path)
    assert len(sink.states) == 1440
    for number, (angles, moves, camera, settings, colors, weights) in enumerate(sink.states, 1):
        film._pose(number)
        assert np.array_equal(film._vm.scene.axis_angles, angles), number
        assert np.array_equal(film._vm.scene.translations, moves), number
        assert np.array_equal(film._vm.scene.shape_weights, weights), number
        look = film.look(number)
        assert (look.camera, look.settings, look.colors) == (camera, settings, colors), number


def test_a_look_set_part_way_through_holds_until_the_next_as_the_vm_runs_it(tmp_path):
    # The film takes a DISPLAY only where the settings change: every frame
    # between has the look of the last change before it.
    path = hand_folder(tmp_path, text='LOAD "hand.body"\nRESOLUTION 64, 48\n1, 30 ROTATE "PALM", 1, 30\n'
                       '10, 10 BACKGROUND 0.5, 0.25, 0\n20, 20 COLOR "PALM", 1, 0, 0\n'
                       '25, 28 CAMERA 40, -60, 30, 0, 0, 0\nFRAMES 40\n')
    film, compiled, diagnostics = compile_film(path)
    assert film is not None and diagnostics == []
    sink = _States()
    VM(sink=sink, teletype=lambda line: None, limits="off").run_program(compiled.instructions(), path)
    assert len(sink.states) == film.frames == 40
    seen = []
    for number, (_, _, camera, settings, colors, _) in enumerate(sink.states, 1):
        look = film.look(number)
        assert (look.camera, look.settings, look.colors) == (camera, settings, colors), number
        seen.append((settings.background, colors.get("PALM")))
    assert seen[8][0] == (0.0, 0.0, 0.0) and seen[9][0] == seen[39][0] == (0.5, 0.25, 0.0)
    assert seen[18][1] != (1.0, 0.0, 0.0) and seen[19][1] == seen[39][1] == (1.0, 0.0, 0.0)


def test_a_program_with_errors_has_no_film_and_says_why(tmp_path):
    path = hand_folder(tmp_path, text='LOAD "hand.body"\n1, 10 ROTATE "PALMM", 1, 5\n')
    film, compiled, diagnostics = compile_film(path)
    assert film is None
    assert [str(d) for d in diagnostics] == [f"{path}:2:14: error: unknown object 'PALMM'; did you mean 'PALM'?"]


def test_the_minute_films_map_names_every_row_and_says_which_can_be_dragged():
    film, compiled, _ = compile_film(EXAMPLES / "hand-minute.mop")
    model, rows, every = placed(compiled)
    assert len(rows) == len(model.rows) and 25 <= len(rows) <= 40
    assert sorted(every) == list(range(len(every)))
    paper = next(r for r in rows if r["line"] == 111)
    assert (paper["label"], paper["first"], paper["last"], paper["period"], paper["fixed"]) == \
        ("ROTFIN 45, 45, 50, 60", 889, 939, [889, 939], None)
    assert every[paper["id"]].item.span.line == 111
    bend = paper["children"][0]
    assert bend["label"] == 'BEND "INDEX1", "INDEX2", "INDEX3", 45'
    assert bend["fixed"] == "a part of ROTFIN: its frames come from the call, so drag the call's bar"
    assert "period" not in bend
    setup = next(r for r in rows if r["label"].startswith("RESOLUTION"))
    assert (setup["first"], setup["bars"], setup["setup"]) == (None, [], True)


def test_a_save_parses_only_the_statements_it_changed_and_the_program_is_the_uncached_parse():
    from mop.parse import StatementCache, parse, parse_statements

    text = (EXAMPLES / "hand-minute.mop").read_text()
    edited = text.replace('169, 312, B ROTATE "PALM", 1, 180', '169, 312, B ROTATE "PALM", 1, 170')
    assert edited != text
    cache = StatementCache()
    first = parse_statements(text, "hand-minute.mop", cache).items
    again = parse_statements(edited, "hand-minute.mop", cache).items
    assert again == parse_statements(edited, "hand-minute.mop").items
    assert len(again) == len(first) > 100
    # Every statement but the edited one is the tree the last parse made.
    assert sum(a is not b for a, b in zip(first, again)) == 1
    program, errors = parse(edited, "hand-minute.mop", cache)
    assert (program, errors) == parse(edited, "hand-minute.mop")
    # A broken statement: the whole text is parsed as without the cache, its error and all.
    broken = edited.replace('1, 170', '1, 170 +')
    program, errors = parse(broken, "hand-minute.mop", cache)
    assert (program, [str(e) for e in errors]) == \
        (lambda p, e: (p, [str(x) for x in e]))(*parse(broken, "hand-minute.mop"))
    assert errors
