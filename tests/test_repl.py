"""The teletype, driven as a person drives it: through a pipe and through a
pseudo-terminal. A bad line keeps the session's state; its log replays it;
a later session loses nothing of an earlier one."""

from __future__ import annotations

import os
import re
import shutil
import sys

import numpy as np
import pytest
from PIL import Image

from .conftest import EXAMPLES, run_mopc

SESSION = "\n".join([
    "ROTATE FLAP2 1 30",
    "ANGLE FLAP2 1",
    "ROTATE FLAP9 1 10",          # an error in the middle
    "ROTATE FLAP2 1 15",
    "ANGLE FLAP2 1",
    "DISPLAY",
    "MOVE FLAP1 0 0 1",
    "TOGO FLAP2 1 CLOSE",
    "DISPLAY",
]) + "\n"


@pytest.fixture
def work(tmp_path):
    shutil.copy(EXAMPLES / "flaps.body", tmp_path / "flaps.body")
    return tmp_path


def test_piped_session_keeps_its_state_through_an_error(work):
    r = run_mopc("repl", "flaps.body", "--log", "session.motion", cwd=work, stdin=SESSION)
    assert r.returncode == 1  # a script with an error says so
    assert r.stdout.splitlines() == [
        "ANGLE FLAP2 1 = 30",
        "ANGLE FLAP2 1 = 45",
        "frame 1: display_0001.png",
        "TOGO FLAP2 1 CLOSE = 45",
        "frame 2: display_0002.png",
    ]
    assert r.stderr.splitlines() == [
        "<teletype>:3:1: error: unknown object 'FLAP9'; did you mean 'FLAP2'?",
        "    ROTATE FLAP9 1 10",
        "    ^^^^^^^^^^^^^^^^^",
        "wrote session.motion (9 instructions)",
    ]
    assert "*" not in r.stdout  # no prompts on a pipe


def test_log_replays_to_the_same_frames(work):
    (work / "logs").mkdir()
    r = run_mopc("repl", "flaps.body", "--log", "logs/session.motion", cwd=work, stdin=SESSION)
    assert r.returncode == 1
    log = (work / "logs" / "session.motion").read_text().splitlines()
    assert log[0].startswith("# session ")
    assert log[1] == 'LOAD "../flaps.body"'  # paths relative to the log
    assert "ROTATE FLAP9 1 10" not in log  # only accepted instructions
    replay = run_mopc("run", "logs/session.motion", "-o", "replay/", cwd=work)
    assert replay.returncode == 0, replay.stderr
    assert replay.stdout.splitlines() == ["ANGLE FLAP2 1 = 30", "ANGLE FLAP2 1 = 45", "TOGO FLAP2 1 CLOSE = 45"]
    for n in (1, 2):
        shown = np.asarray(Image.open(work / f"display_{n:04d}.png"))
        replayed = np.asarray(Image.open(work / "replay" / f"frame_{n:04d}.png"))
        assert np.array_equal(shown, replayed)


def test_quit_and_help(work):
    r = run_mopc("repl", cwd=work, stdin="HELP\nQUIT\nANGLE FLAP2 1\n")
    assert r.returncode == 0
    assert "ROTATE object axis number" in r.stdout and "ANGLE FLAP2" not in r.stdout


def test_a_bad_body_on_the_command_line(work):
    (work / "bad.body").write_text("NAME=A\nPOINTS\n1 0 0\nEND A\n")
    r = run_mopc("repl", "bad.body", cwd=work, stdin="")
    assert r.returncode == 1 and r.stderr.startswith("bad.body:3:")


def test_completion_knows_the_scene(work):
    from mop.repl import Completer
    from mop.runtime.vm import VM

    vm = VM()
    vm.scene.load_body(work / "flaps.body")
    c = Completer(vm)
    assert "ROTATE" in c.candidates("") and "POSITION" in c.candidates("POS")
    assert c.candidates("ROTATE ") == ["FLAP1", "FLAP2"]
    assert c.candidates("ROTATE FLAP2 ") == ["1"]
    assert c.candidates("POSITION FLAP2 1 ") == ["FLAT", "CLOSE"]
    assert c.candidates("SHADING ") == ["SMOOTH", "FLAT", "WIRE"]


def test_terminal_session_through_a_pseudo_terminal(work):
    import pexpect

    env = dict(os.environ, TERM="xterm-256color", COLORTERM="truecolor", PROMPT_TOOLKIT_NO_CPR="1")
    child = pexpect.spawn(sys.executable, ["-m", "mop", "repl", "flaps.body", "--log", "pty.motion"],
                          cwd=str(work), env=env, encoding="utf-8", timeout=30, dimensions=(40, 100))
    prompt = r"\*(?:\x08\x1b\[2C| )"
    child.expect(prompt)
    child.sendline("ROTATE FLAP2 1 30")
    child.expect(prompt)
    child.sendline("ROTAT FLAP2 1 30")
    child.expect("did you mean 'ROTATE'")
    child.expect(prompt)
    child.send("ANG\t")  # completion of the instruction word
    child.send(" FLAP2 1\r")
    child.expect("ANGLE FLAP2 1 = 30")
    child.expect(prompt)
    child.sendline("DISPLAY")
    child.expect("frame 1: display_0001.png")
    assert "▀" in child.before  # drawn inline in 24-bit colour
    child.expect(prompt)
    child.sendeof()
    child.expect(pexpect.EOF)
    mark, *lines = (work / "pty.motion").read_text().splitlines()
    assert re.fullmatch(r"# session \d{4}-\d\d-\d\dT\d\d:\d\d:\d\d[+-]\d\d:\d\d", mark)
    assert lines == ['LOAD "flaps.body"', "ROTATE FLAP2 1 30", "ANGLE FLAP2 1", "DISPLAY"]


# ---------------------------------------------------------------- sessions after sessions


def pixels(path) -> np.ndarray:
    return np.asarray(Image.open(path))


def test_a_second_session_goes_on_from_the_journal(work):
    first = run_mopc("repl", "flaps.body", "--log", "j.motion", cwd=work,
                     stdin="ROTATE FLAP2 1 30\nDISPLAY\nANGLE FLAP2 1\nDISPLAY\n")
    assert first.returncode == 0, first.stderr
    second = run_mopc("repl", "flaps.body", "--log", "j.motion", cwd=work,
                      stdin="ROTATE FLAP2 1 30\nANGLE FLAP2 1\nDISPLAY\n")
    assert second.returncode == 0, second.stderr
    # The scene is as the first session left it: the flap goes on turning, frames are numbered on.
    assert second.stdout.splitlines() == ["ANGLE FLAP2 1 = 60", "frame 3: display_0003.png"]
    assert second.stderr.splitlines() == [
        "j.motion: going on from 1 earlier session (2 frames); new lines are appended",
        "flaps.body: already loaded by the journal",
        "wrote j.motion (3 instructions appended as session 2)",
    ]
    log = (work / "j.motion").read_text().splitlines()
    marks = [n for n, line in enumerate(log) if line.startswith("# session ")]
    assert marks == [0, 6]
    assert log[1:6] == ['LOAD "flaps.body"', "ROTATE FLAP2 1 30", "DISPLAY", "ANGLE FLAP2 1", "DISPLAY"]
    assert log[7:] == ["ROTATE FLAP2 1 30", "ANGLE FLAP2 1", "DISPLAY"]
    # The journal replays both sessions, frame for frame, answer for answer.
    replay = run_mopc("run", "j.motion", "-o", "replay/", cwd=work)
    assert replay.returncode == 0, replay.stderr
    assert replay.stdout.splitlines() == ["ANGLE FLAP2 1 = 30", "ANGLE FLAP2 1 = 60"]
    for n in (1, 2, 3):
        assert np.array_equal(pixels(work / f"display_{n:04d}.png"), pixels(work / "replay" / f"frame_{n:04d}.png"))
    assert not np.array_equal(pixels(work / "display_0002.png"), pixels(work / "display_0003.png"))


def test_pictures_of_an_earlier_session_are_kept(work):
    (work / "display_0007.png").write_bytes(b"an earlier session's picture")
    r = run_mopc("repl", "flaps.body", cwd=work, stdin="DISPLAY\nDISPLAY\n")
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines() == ["frame 1: display_0008.png", "frame 2: display_0009.png"]
    assert (work / "display_0007.png").read_bytes() == b"an earlier session's picture"
    again = run_mopc("repl", "flaps.body", cwd=work, stdin="DISPLAY\n")
    assert again.stdout.splitlines() == ["frame 1: display_0010.png"]


def test_overwrite_names_pictures_by_frame(work):
    (work / "display_0001.png").write_bytes(b"an earlier session's picture")
    r = run_mopc("repl", "flaps.body", "--overwrite", cwd=work, stdin="DISPLAY\n")
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines() == ["frame 1: display_0001.png"]
    assert pixels(work / "display_0001.png").ndim == 3  # a picture now, not the bytes it replaced
    assert sorted(p.name for p in work.glob("display_*")) == ["display_0001.png"]


def test_the_log_is_never_an_input(work):
    before = (work / "flaps.body").read_bytes()
    r = run_mopc("repl", "flaps.body", "--log", "flaps.body", cwd=work, stdin="DISPLAY\n")
    assert r.returncode == 1
    assert r.stderr == ("error: --log 'flaps.body' is a body on the command line: mopc never writes over an "
                        "input; name another output\n")
    (work / "prog.mop").write_text('LOAD "flaps.body"\n')
    r = run_mopc("repl", "--log", "prog.mop", cwd=work, stdin="DISPLAY\n")
    assert r.returncode == 1
    assert r.stderr == "error: the log is MOTION text: name it FILE.motion, not 'prog.mop'\n"
    assert (work / "flaps.body").read_bytes() == before
    assert (work / "prog.mop").read_text() == 'LOAD "flaps.body"\n'
    assert not list(work.glob("display_*"))


def test_a_journal_that_does_not_replay_is_left_alone(work):
    (work / "old.motion").write_text('LOAD "flaps.body"\nROTATE FLAP7 1 10\n')
    r = run_mopc("repl", "--log", "old.motion", cwd=work, stdin="DISPLAY\n")
    assert r.returncode == 1
    assert r.stderr.splitlines()[0] == "old.motion:2:1: error: unknown object 'FLAP7'; did you mean 'FLAP2'?"
    assert r.stderr.splitlines()[-1] == ("error: the journal 'old.motion' does not replay, so this session cannot "
                                         "go on from it: mend it, or give another --log")
    assert (work / "old.motion").read_text() == 'LOAD "flaps.body"\nROTATE FLAP7 1 10\n'


def test_a_journal_without_a_last_newline(work):
    (work / "hand.motion").write_text('LOAD "flaps.body"\nROTATE FLAP2 1 5')
    r = run_mopc("repl", "--log", "hand.motion", cwd=work, stdin="ANGLE FLAP2 1\n")
    assert r.returncode == 0, r.stderr
    assert r.stdout == "ANGLE FLAP2 1 = 5\n"
    lines = (work / "hand.motion").read_text().splitlines()
    assert lines[:2] == ['LOAD "flaps.body"', "ROTATE FLAP2 1 5"]
    assert lines[2].startswith("# session ") and lines[3:] == ["ANGLE FLAP2 1"]


def test_a_log_that_cannot_be_written_is_said_at_once(work):
    r = run_mopc("repl", "flaps.body", "--log", "no/such/folder/j.motion", cwd=work, stdin="DISPLAY\n")
    assert r.returncode == 1
    assert r.stderr == "error: cannot write the log 'no/such/folder/j.motion': No such file or directory\n"
    assert r.stdout == "" and not list(work.glob("display_*"))


def test_a_session_that_journals_nothing_adds_no_mark(work):
    assert run_mopc("repl", "--log", "j.motion", cwd=work, stdin="ROTAT FLAP2 1 1\n").returncode == 1
    assert (work / "j.motion").read_text() == ""
    r = run_mopc("repl", "flaps.body", "--log", "j.motion", cwd=work, stdin="DISPLAY\n")
    assert r.returncode == 0 and "going on" not in r.stderr  # an empty journal is a new one
    assert [line.startswith("# session ") for line in (work / "j.motion").read_text().splitlines()] == \
        [True, False, False]
