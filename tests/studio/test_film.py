"""The studio's film: every frame's state is the VM's, bit for bit, so that
its pictures are `mopc run`'s; and the action map's rows."""

from __future__ import annotations


import numpy as np

from mop.runtime.vm import VM
from mop.studio.actionmap import action_map
from mop.studio.film import compile_film

from .conftest import EXAMPLES, hand_folder


class _States:
    def __init__(self):
        self.states = []

    def frame(self, frame):
        self.states.append((frame.scene.axis_angles.copy(), frame.scene.translations.copy(), frame.camera))


def test_every_frame_of_the_minute_film_has_the_vms_state_exactly():
    path = EXAMPLES / "hand-minute.mop"
    film, compiled, diagnostics = compile_film(path)
    assert film is not None and film.frames == 1440
    sink = _States()
    VM(sink=sink, teletype=lambda line: None, limits="off").run_program(compiled.instructions(), path)
    assert len(sink.states) == 1440
    for number, (angles, moves, camera) in enumerate(sink.states, 1):
        film._pose(number)
        assert np.array_equal(film._vm.scene.axis_angles, angles), number
        assert np.array_equal(film._vm.scene.translations, moves), number
        assert film._looks[number - 1].camera == camera, number


def test_a_program_with_errors_has_no_film_and_says_why(tmp_path):
    path = hand_folder(tmp_path, text='LOAD "hand.body"\n1, 10 ROTATE "PALMM", 1, 5\n')
    film, compiled, diagnostics = compile_film(path)
    assert film is None
    assert [str(d) for d in diagnostics] == [f"{path}:2:14: error: unknown object 'PALMM'; did you mean 'PALM'?"]


def test_the_minute_films_map_has_a_row_per_statement_of_the_plan_with_bound_values():
    film, compiled, _ = compile_film(EXAMPLES / "hand-minute.mop")
    rows, every = action_map(compiled)
    assert 25 <= len(rows) <= 40
    lines = [r.item.span.line for r in rows]
    assert lines == sorted(lines)
    paper = next(r for r in rows if r.label.startswith("889, 939 ROTFIN"))
    assert (paper.first, paper.last, paper.fixed) == (889, 939, None)
    assert [c.label for c in paper.children] == ['BEND "INDEX1", "INDEX2", "INDEX3", 45',
                                                 'BEND "MIDDLE1", "MIDDLE2", "MIDDLE3", 45',
                                                 'BEND "RING1", "RING2", "RING3", 50',
                                                 'BEND "LITTLE1", "LITTLE2", "LITTLE3", 60']
    assert paper.children[0].fixed.startswith("a part of ROTFIN")
    assert [c.label for c in paper.children[0].children] == ['ROTATE "INDEX1", 1, 45', 'ROTATE "INDEX2", 1, 45',
                                                             'ROTATE "INDEX3", 1, 0.8 * A']
