"""The teletype, driven as a person drives it: through a pipe and through a
pseudo-terminal. A bad line keeps the session's state; its log replays it."""

from __future__ import annotations

import os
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
    ]
    assert "*" not in r.stdout  # no prompts on a pipe


def test_log_replays_to_the_same_frames(work):
    (work / "logs").mkdir()
    r = run_mopc("repl", "flaps.body", "--log", "logs/session.motion", cwd=work, stdin=SESSION)
    assert r.returncode == 1
    log = (work / "logs" / "session.motion").read_text().splitlines()
    assert log[0] == 'LOAD "../flaps.body"'  # paths relative to the log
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
    assert (work / "pty.motion").read_text().splitlines() == [
        'LOAD "flaps.body"', "ROTATE FLAP2 1 30", "ANGLE FLAP2 1", "DISPLAY"]
