"""`mopc` as a user meets it: exit status, what goes to stdout and stderr, and
outputs that are written whole or not at all."""

from __future__ import annotations

import json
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
