"""A run's memory does not grow with its film (docs/limits.md, Films).

Each test runs `mopc` as the user does, in a process of its own, under a cap
on its address space (RLIMIT_AS) that a run of the same film needs only a
part of when it streams, and that a run holding the film whole — every
instruction as an object, every GIF frame until the end, as mopc once did —
exceeds: each of these films once failed under it with a MemoryError. No
time is measured; benchmarks/memory_bench.py measures the peaks (of a .mob
too)."""

from __future__ import annotations

import json
import os
import resource
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from PIL import Image

from mop.runtime.sinks import gif_delays

from .conftest import EXAMPLES

# The caps, in MiB of address space: mopc itself (Python, numpy, Pillow, the
# renderer) takes about 170 of it with one BLAS thread. A streamed film of
# 200,000 frames takes about 205 compiled, 187 as MOTION text; the same film
# held whole took 373 compiled and 281 as text.
CAP_MB = 300
TEXT_CAP_MB = 250
FRAMES = 200_000


def capped(*args: str, cwd: Path, cap_mb: int = CAP_MB) -> subprocess.CompletedProcess:
    def cap() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (cap_mb << 20, cap_mb << 20))

    # Each BLAS thread reserves address space of its own: one, as the cap assumes.
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    r = subprocess.run([sys.executable, "-m", "mop", *args], cwd=cwd, env=env, preexec_fn=cap,
                       capture_output=True, text=True, stdin=subprocess.DEVNULL, timeout=600)
    assert "Traceback" not in r.stderr and "MemoryError" not in r.stderr, r.stderr[-2000:]
    assert r.returncode == 0, r.stderr[-2000:]
    return r


@pytest.fixture
def films(tmp_path: Path) -> Path:
    """The flaps turning over a long film, as MOP and as MOTION text."""
    shutil.copy(EXAMPLES / "flaps.body", tmp_path / "flaps.body")
    (tmp_path / "long.mop").write_text(f'LOAD "flaps.body"\nFRAMES {FRAMES}\n1, {FRAMES} ROTATE "FLAP2", 1, 90\n')
    step = 90 / FRAMES  # 0.00045: exact enough in text for the test's tolerance
    (tmp_path / "long.motion").write_text('LOAD "flaps.body"\n' + f"ROTATE FLAP2 1 {step}\nDISPLAY\n" * FRAMES)
    return tmp_path


def _last_states(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def _check_end(states: list[dict]) -> None:
    """The film's last three frames, the flap closed at its end."""
    assert [s["frame"] for s in states] == [FRAMES - 2, FRAMES - 1, FRAMES]
    assert abs(states[-1]["objects"]["FLAP2"]["angles"]["1"] - 90) < 1e-6


@pytest.mark.parametrize("program, cap_mb", [("long.mop", CAP_MB), ("long.motion", TEXT_CAP_MB)])
def test_a_long_film_runs_under_the_cap(films, program, cap_mb):
    r = capped("run", program, "--size", "4x4", "--frames", f"{FRAMES - 2}:", "--dump-state", "end.jsonl",
               cwd=films, cap_mb=cap_mb)
    assert "wrote end.jsonl (3 frames)" in r.stderr
    _check_end(_last_states(films / "end.jsonl"))


def test_a_long_film_runs_under_the_cap_on_two_workers(films):
    capped("run", "long.mop", "--size", "4x4", "--frames", f"{FRAMES - 2}:", "-o", "end/", "--jobs", "2",
           "--dump-state", "end.jsonl", cwd=films)
    frames = sorted(p.name for p in (films / "end").iterdir() if not p.name.startswith("."))
    assert frames == [f"frame_{n}.png" for n in range(FRAMES - 2, FRAMES + 1)]
    _check_end(_last_states(films / "end.jsonl"))


def test_a_gif_of_many_frames_is_written_under_the_cap(films):
    """5,000 frames of 128×128: 240 MB held until the end, once."""
    (films / "gif.mop").write_text('LOAD "flaps.body"\nFRAMES 5000\n1, 5000 ROTATE "FLAP2", 1, 90\n')
    r = capped("run", "gif.mop", "--size", "128x128", "-o", "film.gif", "--fps", "25", cwd=films)
    assert "wrote film.gif (5,000 frames)" in r.stderr
    gif = Image.open(films / "film.gif")
    total = 0
    for k in range(gif.n_frames):
        gif.seek(k)
        total += gif.info["duration"]
    assert total == 10 * sum(gif_delays(5000, 25)) == 200_000  # 200 seconds, however frames merged
    assert gif.size == (128, 128) and gif.n_frames > 1000
