"""The MOTION VM end to end on the flaps: instructions in, frames and teletype
answers out, errors pointing at the instruction that caused them."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from mop.runtime.errors import MopError
from mop.runtime.motion import parse_motion
from mop.runtime.vm import VM, Frame, format_number


class Collect:
    def __init__(self):
        self.frames: list[dict] = []
        self.points: list[np.ndarray] = []

    def frame(self, frame: Frame) -> None:
        self.frames.append(frame.to_json())
        self.points.append(frame.pose.points.copy())


def run_text(text: str, folder: Path, name: str = "t.motion"):
    (folder / name).write_text(text, encoding="utf-8")
    answers: list[str] = []
    sink = Collect()
    vm = VM(sink=sink, teletype=answers.append)
    vm.run_file(folder / name)
    return vm, sink, answers


@pytest.fixture
def work(tmp_path, flaps_body):
    shutil.copy(flaps_body, tmp_path / "flaps.body")
    return tmp_path


def test_rotate_flap2_moves_its_point_and_leaves_flap1(work):
    _, sink, _ = run_text('LOAD "flaps.body"\nDISPLAY\nROTATE FLAP2 1 90\nDISPLAY\n', work)
    before, after = sink.frames
    assert after["frame"] == 2
    assert after["objects"]["FLAP2"]["points"]["1"] == pytest.approx([1.0, 0.0, 2.0], abs=1e-12)
    assert after["objects"]["FLAP1"]["points"] == before["objects"]["FLAP1"]["points"]
    assert after["objects"]["FLAP2"]["angles"] == {"1": 90.0}


def test_queries_answer_on_the_teletype(work):
    _, _, answers = run_text(
        'LOAD "flaps.body"\nPOSITION FLAP2 1 CLOSE\nANGLE FLAP2 1\nTOGO FLAP2 1 FLAT\nWHERE FLAP2\n', work)
    assert answers[0] == "ANGLE FLAP2 1 = 90"
    assert answers[1] == "TOGO FLAP2 1 FLAT = -90"
    assert answers[2] == "WHERE FLAP2 = MOVE 0 0 0; ANGLES 1:90; POINT 1 AT 1 0 2"


def test_frames_are_numbered_from_one_and_carry_the_camera(work):
    _, sink, _ = run_text('LOAD "flaps.body"\nRESOLUTION 320 200\nDISPLAY\nDISPLAY\nDISPLAY\n', work)
    assert [f["frame"] for f in sink.frames] == [1, 2, 3]
    cam = sink.frames[0]["camera"]
    assert (cam["width"], cam["height"], cam["fov"], cam["up"]) == (320, 200, 30.0, [0.0, 0.0, 1.0])
    # The default camera looks at the middle of the scene's box from outside it.
    assert cam["center"] == pytest.approx([1.0, 0.5, 0.5])
    assert np.linalg.norm(np.subtract(cam["eye"], cam["center"])) > 2.0
    assert 0 < cam["near"] < cam["far"]


def test_default_camera_is_fixed_at_the_first_frame(work):
    _, sink, _ = run_text('LOAD "flaps.body"\nDISPLAY\nMOVE FLAP1 10 0 0\nDISPLAY\n', work)
    assert sink.frames[0]["camera"] == sink.frames[1]["camera"]


def test_camera_and_clip_as_given(work):
    _, sink, _ = run_text('LOAD "flaps.body"\nCAMERA 0 -10 0 0 0 0 45 0 0 1\nCLIP 0.5 50\nDISPLAY\n', work)
    cam = sink.frames[0]["camera"]
    assert cam["eye"] == [0.0, -10.0, 0.0] and cam["center"] == [0.0, 0.0, 0.0]
    assert (cam["fov"], cam["near"], cam["far"]) == (45.0, 0.5, 50.0)


def test_move_is_in_the_fathers_frame(work):
    _, sink, _ = run_text('LOAD "flaps.body"\nMOVE FLAP1 0 0 1\nROTATE FLAP2 1 90\nDISPLAY\n', work)
    objects = sink.frames[0]["objects"]
    assert objects["FLAP1"]["move"] == [0.0, 0.0, 1.0]
    assert objects["FLAP1"]["points"]["1"] == pytest.approx([0.0, 0.0, 2.0])
    assert objects["FLAP2"]["points"]["1"] == pytest.approx([1.0, 0.0, 3.0])


def test_read_runs_a_file_in_place_relative_to_the_reader(work):
    (work / "sub").mkdir()
    (work / "sub" / "close.motion").write_text("ROTATE FLAP2 1 45\nDISPLAY\n")
    _, sink, answers = run_text('LOAD "flaps.body"\nREAD "sub/close.motion"\nANGLE FLAP2 1\n', work)
    assert len(sink.frames) == 1
    assert answers == ["ANGLE FLAP2 1 = 45"]


def test_read_cycle_is_an_error_at_the_read(work):
    (work / "a.motion").write_text('READ "b.motion"\n')
    (work / "b.motion").write_text('DISPLAY\nREAD "a.motion"\n')
    with pytest.raises(MopError) as info:
        VM().run_file(work / "a.motion")
    assert "READ cycle: a.motion → b.motion → a.motion" in info.value.message
    assert (info.value.span.file, info.value.span.line) == (str(work / "b.motion"), 2)


def test_unknown_object_points_at_the_instruction(work):
    with pytest.raises(MopError) as info:
        run_text('LOAD "flaps.body"\n\nROTATE FLAP3 1 10\n', work)
    err = info.value
    assert "unknown object 'FLAP3'" in err.message
    assert (err.span.line, err.span.col) == (3, 1)
    assert "ROTATE FLAP3 1 10" in err.format()


def test_load_of_a_missing_body_is_a_clear_error(work):
    with pytest.raises(MopError) as info:
        run_text('LOAD "nothing.body"\n', work)
    assert "nothing.body" in str(info.value)
    assert info.value.span.line == 1


def test_settings_and_colour(work):
    vm, _, _ = run_text('LOAD "flaps.body"\nBACKGROUND 0.1 0.2 0.3\nINTENSITY 0.5\nAMBIENT 0.1\n'
                        'LIGHT 0 0 1\nSHADING WIRE\nCOLOR FLAP2 1 0 0\n', work)
    s = vm.settings
    assert (s.background, s.intensity, s.ambient, s.light, s.shading) == ((0.1, 0.2, 0.3), 0.5, 0.1, (0.0, 0.0, 1.0), "WIRE")
    assert vm.colors == {"FLAP2": (1.0, 0.0, 0.0)}


def test_step_keeps_state_between_lines(work):
    vm = VM(teletype=(answers := []).append)
    base = work / "session.motion"
    for line in ['LOAD "flaps.body"', "ROTATE FLAP2 1 20", "ROTATE FLAP2 1 25", "ANGLE FLAP2 1"]:
        for ins in parse_motion(line, str(base)):
            vm.step(ins, base)
    assert answers == ["ANGLE FLAP2 1 = 45"]


def test_size_override_wins_over_resolution(work):
    (work / "t.motion").write_text('LOAD "flaps.body"\nRESOLUTION 100 100\nDISPLAY\n')
    sink = Collect()
    VM(sink=sink, overrides={"width": 64, "height": 48}).run_file(work / "t.motion")
    assert (sink.frames[0]["camera"]["width"], sink.frames[0]["camera"]["height"]) == (64, 48)


def test_state_dump_lines_are_json(work):
    from mop.runtime.sinks import StateDump

    (work / "t.motion").write_text('LOAD "flaps.body"\nDISPLAY\nROTATE FLAP2 1 90\nDISPLAY\n')
    with StateDump(work / "s.jsonl") as dump:
        VM(sink=dump).run_file(work / "t.motion")
    lines = (work / "s.jsonl").read_text().splitlines()
    assert [json.loads(line)["frame"] for line in lines] == [1, 2]
    assert set(json.loads(lines[0])) == {"frame", "camera", "objects"}


def test_state_dump_is_not_written_when_the_run_fails(work):
    from mop.runtime.sinks import StateDump

    (work / "t.motion").write_text('LOAD "flaps.body"\nDISPLAY\nROTATE NOBODY 1 90\n')
    with pytest.raises(MopError):
        with StateDump(work / "s.jsonl") as dump:
            VM(sink=dump).run_file(work / "t.motion")
    assert sorted(p.name for p in work.iterdir()) == ["flaps.body", "t.motion"]


@pytest.mark.parametrize("value, text", [(90.00000000000001, "90"), (-0.0, "0"), (0.1 + 0.2, "0.3"), (-12.5, "-12.5")])
def test_format_number(value, text):
    assert format_number(value) == text


from hypothesis import given, settings
from hypothesis import strategies as st

_FRAME_CHANGES = st.lists(
    st.one_of(
        st.tuples(st.just("ROTATE"), st.sampled_from(["FLAP2"]), st.just(1), st.floats(-720, 720)),
        st.tuples(st.just("MOVE"), st.sampled_from(["FLAP1", "FLAP2"]), st.floats(-50, 50), st.floats(-50, 50),
                  st.floats(-50, 50)),
    ),
    min_size=1, max_size=12)


@given(changes=_FRAME_CHANGES, order=st.randoms(use_true_random=False))
@settings(max_examples=60, deadline=None)
def test_one_frames_instructions_in_any_order_give_the_same_frame(changes, order):
    from ..conftest import EXAMPLES

    def frame_of(lines):
        text = f'LOAD "{EXAMPLES / "flaps.body"}"\n' + "\n".join(" ".join(map(str, c)) for c in lines) + "\nDISPLAY\n"
        sink = Collect()
        VM(sink=sink).execute(parse_motion(text, "frame.motion"), "frame.motion")
        return sink.points[0], sink.frames[0]["objects"]

    shuffled = list(changes)
    order.shuffle(shuffled)
    points_a, state_a = frame_of(changes)
    points_b, state_b = frame_of(shuffled)
    assert np.allclose(points_a, points_b, atol=1e-9)
    for name in state_a:
        assert state_a[name]["move"] == pytest.approx(state_b[name]["move"], abs=1e-9)
        assert state_a[name]["angles"] == pytest.approx(state_b[name]["angles"], abs=1e-9)


class RefusesTheCamera:
    """A sink that finds the camera of frame 2 unusable, as the renderer would."""

    def frame(self, frame: Frame) -> None:
        from mop.runtime.camera import CameraError

        if frame.number == 2:
            raise CameraError("the camera's position is too far out to project")


def test_a_camera_the_picture_refuses_is_named_at_the_camera_that_set_it(work):
    text = 'LOAD "flaps.body"\nCAMERA 5 -5 5 0 0 0\nDISPLAY\nCAMERA 6 -6 6 0 0 0\nDISPLAY\n'
    with pytest.raises(MopError) as caught:
        VM(sink=RefusesTheCamera()).execute(parse_motion(text, "t.motion"), work / "t.motion")
    assert str(caught.value) == "t.motion:4:1: error: at frame 2: the camera's position is too far out to project"


def test_a_compiled_program_names_the_mop_statement_of_the_camera(tmp_path):
    from mop.compile import analyse

    body = Path(__file__).parents[1] / "golden" / "_bodies" / "finger.body"
    text = 'LOAD "finger.body"\nCAMERA 0, -20, 5, 0, 0, 0\n1, 2 CAMERA 0, -30, 5, 0, 0, 0\n'
    instructions = analyse(text, "prog.mop", base=body.parent).instructions(origins=True)
    with pytest.raises(MopError) as caught:
        VM(sink=RefusesTheCamera()).execute(instructions, body.parent / "prog.mop")
    assert str(caught.value) == "prog.mop:3:1: error: at frame 2: the camera's position is too far out to project"
