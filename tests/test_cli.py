"""`mopc` as a user meets it: exit status, what goes to stdout and stderr, and
outputs that are written whole or not at all."""

from __future__ import annotations

import json
import os
import shutil

import pytest

from .conftest import EXAMPLES, run_mopc


@pytest.fixture
def work(tmp_path):
    for name in ("flaps.body", "flaps.motion"):
        shutil.copy(EXAMPLES / name, tmp_path / name)
    return tmp_path


def test_run_prints_the_query_answers(work):
    r = run_mopc("run", "flaps.motion", cwd=work)
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines() == [
        "ANGLE FLAP2 1 = 0",
        "TOGO FLAP2 1 CLOSE = 90",
        "ANGLE FLAP2 1 = 90",
        "WHERE FLAP2 = MOVE 0 0 0; ANGLES 1:90; POINT 1 AT 1 0 2",
        "TOGO FLAP2 1 CLOSE = 90",
    ]


def test_run_dump_state_writes_every_frame(work):
    r = run_mopc("run", "flaps.motion", "--dump-state", "s.jsonl", cwd=work)
    assert r.returncode == 0, r.stderr
    frames = [json.loads(line) for line in (work / "s.jsonl").read_text().splitlines()]
    assert [f["frame"] for f in frames] == [1, 2, 3, 4, 5]
    assert [f["objects"]["FLAP2"]["angles"]["1"] for f in frames] == pytest.approx([0, 30, 60, 90, 0])
    assert frames[3]["objects"]["FLAP2"]["points"]["1"] == pytest.approx([1, 0, 2])
    assert frames[0]["camera"]["width"] == 320


def test_run_frames_selects_a_range(work):
    r = run_mopc("run", "flaps.motion", "--frames", "2:3", "--dump-state", "s.jsonl", cwd=work)
    assert r.returncode == 0, r.stderr
    assert [json.loads(x)["frame"] for x in (work / "s.jsonl").read_text().splitlines()] == [2, 3]


def test_asm_dis_round_trip_and_run_the_bytecode(work):
    assert run_mopc("asm", "flaps.motion", "-o", "flaps.mob", cwd=work).returncode == 0
    dis = run_mopc("dis", "flaps.mob", cwd=work)
    assert dis.returncode == 0, dis.stderr
    assert dis.stdout.splitlines()[:3] == ['LOAD "flaps.body"', "RESOLUTION 320 240", "ANGLE FLAP2 1"]
    (work / "again.motion").write_text(dis.stdout)
    assert run_mopc("asm", "again.motion", "-o", "again.mob", cwd=work).returncode == 0
    assert (work / "again.mob").read_bytes() == (work / "flaps.mob").read_bytes()
    ran = run_mopc("run", "flaps.mob", cwd=work)
    assert ran.returncode == 0, ran.stderr
    assert ran.stdout == run_mopc("run", "flaps.motion", cwd=work).stdout


def test_bad_motion_is_file_line_col_with_caret(work):
    (work / "bad.motion").write_text('LOAD "flaps.body"\nROTATE FLAP2 one 90\n')
    r = run_mopc("run", "bad.motion", cwd=work)
    assert r.returncode == 1
    assert r.stderr.startswith("bad.motion:2:")
    assert ": error: " in r.stderr and "    ROTATE FLAP2 one 90\n" in r.stderr and "^" in r.stderr
    assert "Traceback" not in r.stderr


def test_runtime_error_in_bytecode_names_the_instruction(work):
    (work / "bad.motion").write_text('LOAD "flaps.body"\nROTATE FLAP9 1 90\n')
    assert run_mopc("asm", "bad.motion", "-o", "bad.mob", cwd=work).returncode == 0
    r = run_mopc("run", "bad.mob", cwd=work)
    assert r.returncode == 1
    assert r.stderr.startswith("bad.mob: instruction 2 (ROTATE): error: unknown object 'FLAP9'")


def test_corrupt_bytecode_names_the_offset(work):
    assert run_mopc("asm", "flaps.motion", "-o", "flaps.mob", cwd=work).returncode == 0
    data = (work / "flaps.mob").read_bytes()
    (work / "cut.mob").write_bytes(data[: len(data) // 2])
    r = run_mopc("dis", "cut.mob", cwd=work)
    assert r.returncode == 1
    assert r.stderr.startswith("cut.mob: error: at byte ")
    assert "Traceback" not in r.stderr


def test_failed_asm_leaves_no_output(work):
    (work / "bad.motion").write_text("ROTATE\n")
    r = run_mopc("asm", "bad.motion", "-o", "bad.mob", cwd=work)
    assert r.returncode == 1
    assert not (work / "bad.mob").exists()
    assert not [p for p in work.iterdir() if p.name.endswith(".part")]


def test_missing_input_file(work):
    r = run_mopc("run", "nothing.motion", cwd=work)
    assert r.returncode == 1
    assert r.stderr == "error: cannot read MOTION file 'nothing.motion': No such file or directory\n"


def test_a_mob_without_its_magic_is_still_read_as_bytecode(work):
    (work / "junk.mob").write_bytes(b"LOAD flaps\x00\xff" * 3)
    r = run_mopc("run", "junk.mob", cwd=work)
    assert r.returncode == 1
    assert r.stderr.startswith("junk.mob: error: at byte 0: not MOTION bytecode")


# ---------------------------------------------------------------- never over the user's work

FIRST = 'LOAD "hand.body"\nRESOLUTION 64, 48\n1, 24 POSITION "INDEX1", 1, "CLOSED"\n'


@pytest.fixture
def hand(work):
    shutil.copy(EXAMPLES / "hand.body", work / "hand.body")
    (work / "first.mop").write_text(FIRST)
    return work


def snapshot(folder) -> dict:
    """Every file under `folder` and its bytes (links as what they point to)."""
    return {str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None)
            for p in sorted(folder.rglob("*"))}


@pytest.mark.parametrize("how", ["same name", "hard link", "symbolic link"])
def test_compile_never_writes_over_its_program(hand, how):
    target = "first.mop"
    if how == "hard link":
        os.link(hand / "first.mop", hand / "first.mob")
        target = "first.mob"
    elif how == "symbolic link":
        os.symlink("first.mop", hand / "latest.mob")
        target = "latest.mob"
    before = snapshot(hand)
    r = run_mopc("compile", "first.mop", "-o", target, cwd=hand)
    assert r.returncode == 1
    said = "is the program" if how == "same name" else "is the same file as the program, 'first.mop'"
    assert r.stderr == f"error: -o '{target}' {said}: mopc never writes over an input; name another output\n"
    assert snapshot(hand) == before


def test_compile_never_writes_over_a_body_it_loads(hand):
    before = snapshot(hand)
    r = run_mopc("compile", "first.mop", "--emit", "motion", "-o", "hand.body", cwd=hand)
    assert r.returncode == 1
    assert r.stderr == ("error: -o 'hand.body' is a body the program loads: mopc never writes over an input; "
                        "name another output\n")
    assert snapshot(hand) == before


@pytest.mark.parametrize("args, message", [
    (["-o", "flaps.motion"], "-o 'flaps.motion' is the program"),
    (["-o", "flaps.body"], "-o 'flaps.body' is a body the program loads"),
    (["--dump-state", "flaps.body"], "--dump-state 'flaps.body' is a body the program loads"),
    (["--ids", "./"], "--ids './' holds the program, 'flaps.motion'"),
    (["-o", "film.gif", "--dump-state", "film.gif"], "-o and --dump-state both name 'film.gif'"),
    (["-o", "out/", "--ids", "out/"], "-o and --ids both name 'out/'"),
    (["-o", "out/", "--dump-state", "out/state.jsonl"],
     "--dump-state 'out/state.jsonl' is inside -o 'out/', a folder of frames that is replaced whole"),
    (["-o", "out/", "--ids", "out/ids/"], "--ids 'out/ids/' is inside -o 'out/'"),
])
def test_run_outputs_are_neither_inputs_nor_each_other(work, args, message):
    before = snapshot(work)
    r = run_mopc("run", "flaps.motion", *args, cwd=work)
    assert r.returncode == 1
    assert r.stderr.startswith(f"error: {message}") and r.stderr.count("\n") == 1
    assert r.stdout == ""  # refused before anything ran
    assert snapshot(work) == before


def test_a_file_a_program_reads_is_an_input(work):
    (work / "outer.motion").write_text('READ "flaps.motion"\n')
    os.link(work / "flaps.motion", work / "alias.gif")
    r = run_mopc("run", "outer.motion", "-o", "alias.gif", cwd=work)
    assert r.returncode == 1
    assert r.stderr.startswith("error: -o 'alias.gif' is the same file as a file the program READs, "
                               "'flaps.motion'")
    r = run_mopc("asm", "outer.motion", "-o", "flaps.body", cwd=work)  # named by the file it READs
    assert r.returncode == 1 and "'flaps.body' is a body the program loads" in r.stderr


def frames_in(folder) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def test_a_frame_folder_holds_exactly_the_last_run(work):
    assert run_mopc("run", "flaps.motion", "-o", "out/", cwd=work).returncode == 0
    assert frames_in(work / "out") == [".mopc-frames"] + [f"frame_000{n}.png" for n in range(1, 6)]
    r = run_mopc("run", "flaps.motion", "-o", "out/", "--frames", "2:3", cwd=work)
    assert r.returncode == 0, r.stderr
    assert r.stderr == "wrote out/ (2 frames)\n"
    assert frames_in(work / "out") == [".mopc-frames", "frame_0002.png", "frame_0003.png"]
    marker = (work / "out" / ".mopc-frames").read_text().splitlines()
    assert [line for line in marker if not line.startswith("#")] == ["frame_0002.png", "frame_0003.png"]
    assert not [p for p in work.iterdir() if p.name.startswith(".")]  # no temporary folders left


def test_the_id_folder_is_replaced_whole_too(work):
    assert run_mopc("run", "flaps.motion", "--ids", "ids/", cwd=work).returncode == 0
    r = run_mopc("run", "flaps.motion", "--ids", "ids/", "--frames", "5:5", cwd=work)
    assert r.returncode == 0, r.stderr
    assert frames_in(work / "ids") == [".mopc-frames", "frame_0005.npy"]
    assert r.stderr.splitlines()[-1] == "wrote ids/ (1 id buffer)"


def test_a_folder_mopc_did_not_make_is_never_replaced(work):
    (work / "mine").mkdir()
    (work / "mine" / "frame_0001.png").write_bytes(b"someone's picture")
    (work / "mine" / "notes.txt").write_text("keep me")
    before = snapshot(work)
    r = run_mopc("run", "flaps.motion", "-o", "mine/", cwd=work)
    assert r.returncode == 1
    assert r.stderr == ("error: 'mine/' is not empty and mopc did not make it (it holds 'frame_0001.png' and "
                        "1 more): a folder of frames is replaced whole, so write into a new or empty folder, "
                        "or one mopc made\n")
    assert r.stdout == ""  # refused before the film ran
    assert snapshot(work) == before
    (work / "empty").mkdir()
    assert run_mopc("run", "flaps.motion", "-o", "empty", cwd=work).returncode == 0
    assert len(frames_in(work / "empty")) == 6


def test_a_file_put_into_a_frame_folder_is_kept(work):
    assert run_mopc("run", "flaps.motion", "-o", "out/", cwd=work).returncode == 0
    (work / "out" / "notes.txt").write_text("my notes on the film")
    before = snapshot(work)
    r = run_mopc("run", "flaps.motion", "-o", "out/", cwd=work)
    assert r.returncode == 1
    assert r.stderr.startswith("error: 'out/' holds 'notes.txt', which mopc did not write there")
    assert snapshot(work) == before


def test_a_failed_run_leaves_the_old_film(work):
    assert run_mopc("run", "flaps.motion", "-o", "out/", cwd=work).returncode == 0
    (work / "bad.motion").write_text('LOAD "flaps.body"\nDISPLAY\nDISPLAY\nROTATE FLAP7 1 1\nDISPLAY\n')
    before = snapshot(work)
    r = run_mopc("run", "bad.motion", "-o", "out/", cwd=work)
    assert r.returncode == 1 and "unknown object 'FLAP7'" in r.stderr
    assert snapshot(work) == before  # the old frames, byte for byte, and no temporary folder


def test_nothing_to_draw_is_an_error_not_an_empty_film(work):
    (work / "still.motion").write_text('LOAD "flaps.body"\nROTATE FLAP2 1 10\n')
    r = run_mopc("run", "still.motion", "-o", "film.mp4", cwd=work)
    assert r.returncode == 1
    assert r.stderr == "still.motion: error: the film has no frames (no DISPLAY): nothing to write to -o 'film.mp4'\n"
    r = run_mopc("run", "flaps.motion", "-o", "out/", "--frames", "9:", cwd=work)
    assert r.returncode == 1
    assert r.stderr == "error: --frames 9: is past the film's last frame (5): nothing to write to -o 'out/'\n"
    assert not (work / "film.mp4").exists() and not (work / "out").exists()


def test_run_without_o_says_what_it_did(work):
    r = run_mopc("run", "flaps.motion", cwd=work)
    assert r.returncode == 0
    assert r.stderr == "flaps.motion: 5 frames, 16 instructions; nothing drawn (give -o FILM.mp4)\n"
    assert r.stdout.splitlines()[0] == "ANGLE FLAP2 1 = 0"  # the answers stay on standard output


def test_run_of_the_minute_without_o(tmp_path):
    for name in ("hand.body", "hand-minute.mop"):
        shutil.copy(EXAMPLES / name, tmp_path / name)
    r = run_mopc("run", "hand-minute.mop", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stderr == "hand-minute.mop: 1,440 frames, 13,215 instructions; nothing drawn (give -o FILM.mp4)\n"


def test_every_command_that_writes_says_where(hand):
    def said(*args):
        r = run_mopc(*args, cwd=hand)
        assert r.returncode == 0, r.stderr
        return r.stderr

    assert said("compile", "first.mop") == "wrote first.mob (24 frames, 50 instructions)\n"
    assert said("compile", "first.mop", "--emit", "motion", "-o", "first.motion") == \
        "wrote first.motion (24 frames, 50 instructions)\n"
    assert said("asm", "first.motion", "-o", "again.mob") == "wrote again.mob (24 frames, 50 instructions)\n"
    assert said("run", "first.mob", "-o", "first.gif", "--frames", "1:4") == "wrote first.gif (4 frames)\n"
    assert said("run", "first.mop", "--dump-state", "s.jsonl", "--ids", "ids/", "--frames", "1:2").splitlines() == [
        "first.mop: 24 frames, 50 instructions; nothing drawn (give -o FILM.mp4)",
        "wrote ids/ (2 id buffers)",
        "wrote s.jsonl (2 frames)",
    ]
    assert said("contact", "first.mop", "--frames", "3", "-o", "sheet.png") == \
        "wrote sheet.png (frames 1, 13, 24)\n"
    assert said("timeline", "first.mop", "-o", "map.svg") == "wrote map.svg (2 statement instances over 24 frames)\n"
    (hand / "messy.mop").write_text('LOAD   "hand.body"\n')
    assert said("fmt", "-i", "messy.mop") == "wrote messy.mop (formatted)\n"
    assert said("fmt", "-i", "messy.mop") == "messy.mop: already formatted; left as it was\n"
    for name in ("first.mob", "first.motion", "again.mob", "first.gif", "s.jsonl", "sheet.png", "map.svg"):
        assert (hand / name).stat().st_size > 0, name


def test_machine_output_stays_clean(hand):
    r = run_mopc("compile", "first.mop", "--emit", "motion", "-o", "-", cwd=hand)
    assert r.returncode == 0 and r.stderr == "" and r.stdout.startswith('LOAD "hand.body"\n')
    assert run_mopc("compile", "first.mop", cwd=hand).returncode == 0
    r = run_mopc("dis", "first.mob", cwd=hand)
    assert r.returncode == 0 and r.stderr == "" and r.stdout.count("DISPLAY") == 24


# ---------------------------------------------------------------- warnings

TYPO = FIRST + 'AMOUNT = 30\nTURN: 1, 10 ROTATE "PALM", 1, AMOUNTT\n'
TYPO_WARNING = ["typo.mop:5:31: warning: TURN is never called, so it never runs: it is a routine because no "
                "global binds 'AMOUNTT'; did you mean 'AMOUNT'?",
                '    TURN: 1, 10 ROTATE "PALM", 1, AMOUNTT',
                "                                  ^^^^^^^"]


def test_a_warning_is_shown_and_the_command_goes_on(hand):
    (hand / "typo.mop").write_text(TYPO)
    r = run_mopc("check", "typo.mop", cwd=hand)
    assert (r.returncode, r.stdout) == (0, "")
    assert r.stderr.splitlines() == [*TYPO_WARNING, "typo.mop: 1 warning"]
    r = run_mopc("compile", "typo.mop", cwd=hand)
    assert r.returncode == 0
    assert r.stderr.splitlines() == [*TYPO_WARNING, "wrote typo.mob (24 frames, 50 instructions)"]
    r = run_mopc("run", "typo.mop", cwd=hand)
    assert r.returncode == 0
    assert r.stderr.splitlines() == [*TYPO_WARNING,
                                     "typo.mop: 24 frames, 50 instructions; nothing drawn (give -o FILM.mp4)"]
    r = run_mopc("compile", "typo.mop", "--emit", "motion", "-o", "-", cwd=hand)
    assert r.returncode == 0 and r.stdout.startswith('LOAD "hand.body"\n')  # standard output stays clean
    assert r.stderr.splitlines() == TYPO_WARNING


def test_werror_makes_a_warning_fail_every_command_that_compiles(hand):
    (hand / "typo.mop").write_text(TYPO)
    failure = "typo.mop: error: 1 warning, and --werror makes warnings errors"
    for args in (["compile", "typo.mop"], ["run", "typo.mop", "-o", "film.gif"],
                 ["contact", "typo.mop", "--frames", "2", "-o", "sheet.png"], ["timeline", "typo.mop", "-o", "map.svg"]):
        r = run_mopc(*args, "--werror", cwd=hand)
        assert r.returncode == 1, args
        assert r.stderr.splitlines() == [*TYPO_WARNING, failure], args
    r = run_mopc("check", "typo.mop", "--werror", cwd=hand)
    assert r.returncode == 1
    assert r.stderr.splitlines() == [*TYPO_WARNING, "typo.mop: 1 warning (--werror makes warnings errors)"]
    assert not any((hand / name).exists() for name in ("typo.mob", "film.gif", "sheet.png", "map.svg"))
    # Without warnings, --werror changes nothing.
    r = run_mopc("compile", "first.mop", "--werror", cwd=hand)
    assert r.returncode == 0 and r.stderr == "wrote first.mob (24 frames, 50 instructions)\n"
