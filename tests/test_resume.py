"""`mopc run -o DIR/ --resume`: an interrupted render goes on where it
stopped, draws only missing or damaged frames, and ends with the folder a
render from scratch makes; a changed program, body or option is refused."""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.conftest import SHORT_FILM, files, run_mopc

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

FILM = SHORT_FILM


def frames(folder: Path) -> dict[str, bytes]:
    return files(folder, "frame_*.png")


@pytest.fixture
def fresh(film: Path) -> dict[str, bytes]:
    r = run_mopc("run", "film.mop", "-o", "fresh/", "--jobs", "1", cwd=film)
    assert r.returncode == 0, r.stderr
    return frames(film / "fresh")


def test_only_missing_and_damaged_frames_are_drawn(film: Path, fresh):
    r = run_mopc("run", "film.mop", "-o", "out/", "--resume", "--jobs", "1", cwd=film)
    assert (r.returncode, r.stderr) == (0, "wrote out/ (40 frames: 40 drawn now, 0 there already)\n")
    assert frames(film / "out") == fresh
    (film / "out" / "frame_0003.png").unlink()
    damaged = film / "out" / "frame_0017.png"
    damaged.write_bytes(damaged.read_bytes()[:100])
    for jobs in ("1", "2"):
        r = run_mopc("run", "film.mop", "-o", "out/", "--resume", "--jobs", jobs, cwd=film)
        drawn = 2 if jobs == "1" else 0
        assert (r.returncode, r.stderr) == (0, f"wrote out/ (40 frames: {drawn} drawn now, {40 - drawn} there already)\n")
        assert frames(film / "out") == fresh
    assert sorted(p.name for p in (film / "out").iterdir() if not p.name.startswith("frame_")) == [
        ".mopc-frames", ".mopc-resume"]


def test_a_folder_of_an_ordinary_render_is_drawn_again_in_place(film: Path, fresh):
    r = run_mopc("run", "film.mop", "-o", "fresh/", "--resume", cwd=film)
    assert (r.returncode, r.stderr) == (0, "wrote fresh/ (40 frames: 40 drawn now, 0 there already)\n")
    assert frames(film / "fresh") == fresh


@pytest.mark.parametrize("change, said", [
    (("program", FILM.replace("60", "61")), "the program's instructions"),
    (("body", None), "a body the program loads 'hand.body'"),
    (("option", ["--size", "80x60"]), "--size, --shading, --subdivide, --aa or --frames"),
    (("option", ["--frames", "2:40"]), "--size, --shading, --subdivide, --aa or --frames"),
])
def test_a_changed_render_is_refused(film: Path, change, said):
    r = run_mopc("run", "film.mop", "-o", "out/", "--resume", "--frames", "1:12", cwd=film)
    assert r.returncode == 0, r.stderr
    before = {p.name: p.read_bytes() for p in (film / "out").iterdir()}
    what, value = change
    extra = []
    if what == "program":
        (film / "film.mop").write_text(value)
    elif what == "body":
        (film / "hand.body").write_text((film / "hand.body").read_text() + "\n")
    if what != "option" or "--frames" not in value:
        extra = ["--frames", "1:12"]
    if what == "option":
        extra += value
    r = run_mopc("run", "film.mop", "-o", "out/", "--resume", *extra, cwd=film)
    assert r.returncode == 1
    assert r.stderr == (f"error: cannot resume 'out/': its frames were drawn by another render ({said} is not "
                        "the same); render it again without --resume, or into another folder\n")
    assert {p.name: p.read_bytes() for p in (film / "out").iterdir()} == before


def test_resume_needs_a_folder_and_no_other_output(film: Path):
    r = run_mopc("run", "film.mop", "-o", "film.mp4", "--resume", cwd=film)
    assert (r.returncode, r.stderr) == (1, "error: --resume goes on with a folder of frames: give -o DIR/\n")
    r = run_mopc("run", "film.mop", "-o", "out/", "--ids", "ids/", "--resume", cwd=film)
    assert r.returncode == 1
    assert "--ids and --dump-state want every frame" in r.stderr
    assert not (film / "out").exists() and not (film / "film.mp4").exists()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="a terminal's process group")
def test_an_interrupted_render_goes_on(tmp_path: Path):
    shutil.copy(EXAMPLES / "hand.body", tmp_path)
    shutil.copy(EXAMPLES / "hand-minute.mop", tmp_path)
    command = [sys.executable, "-m", "mop", "run", "hand-minute.mop", "--frames", "1:400", "--size", "160x120",
               "-o", "out/", "--resume", "--jobs", "2"]
    proc = subprocess.Popen(command, cwd=tmp_path, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while len(list((tmp_path / "out").glob("frame_*.png"))) < 20 and time.monotonic() < deadline:
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGINT)
        proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130
    kept = len(list((tmp_path / "out").glob("frame_*.png")))
    assert 20 <= kept < 400
    r = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    said = re.fullmatch(r"wrote out/ \(400 frames: (\d+) drawn now, (\d+) there already\)\n", r.stderr)
    assert said, r.stderr
    drawn, there = int(said[1]), int(said[2])
    # The frame being written as the signal came may be in place but not yet
    # in the manifest (runtime/resume.py renames, then records): it is not
    # vouched for, so it is drawn again.
    assert drawn + there == 400 and kept - 1 <= there <= kept
    whole = run_mopc("run", "hand-minute.mop", "--frames", "1:400", "--size", "160x120", "-o", "whole/",
                     "--jobs", "1", cwd=tmp_path)
    assert whole.returncode == 0, whole.stderr
    assert frames(tmp_path / "out") == frames(tmp_path / "whole")
