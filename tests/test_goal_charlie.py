"""The paper's line `IN FRAMES T TO T+400 WALK CHARLIE TO TABLE;`
(examples/charlie.mop), checked from the state `mopc run --dump-state`
writes: CHARLIE turns to face the table, walks with his feet taking turns,
and his reference point stops where the program says, 1 short of the
table's, within 1e-6 (docs/mop.md, "Going to a place")."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import EXAMPLES, run_mopc

T = 12  # as examples/charlie.mop binds it
TOLERANCE = 1e-6


@pytest.fixture(scope="module")
def film(tmp_path_factory) -> dict[int, dict]:
    out = tmp_path_factory.mktemp("charlie")
    done = run_mopc("run", EXAMPLES / "charlie.mop", "--size", "64x48", "--dump-state", out / "s.jsonl",
                    "-o", out / "frames")
    assert done.returncode == 0, done.stderr
    assert "warning" not in done.stderr
    rows = [json.loads(line) for line in (out / "s.jsonl").read_text().splitlines()]
    return {r["frame"]: r for r in rows}


def point(film, frame: int, obj: str, number: str) -> np.ndarray:
    return np.array(film[frame]["objects"][obj]["points"][number])


def test_the_papers_line_compiles_as_printed():
    text = (EXAMPLES / "charlie.mop").read_text(encoding="utf-8")
    assert "\nIN FRAMES T TO T+400 WALK CHARLIE TO TABLE;\n" in text
    done = run_mopc("check", EXAMPLES / "charlie.mop")
    assert done.returncode == 0 and done.stderr.strip().endswith("no problems"), done.stderr


def test_charlie_stops_short_of_the_table_at_frame_t_plus_400(film):
    assert max(film) == T + 400
    start, table = point(film, 1, "CHARLIE", "9"), point(film, T + 400, "TABLE", "41")
    way = table - start
    expected = start + way * (1 - 1 / np.linalg.norm(way))
    here = point(film, T + 400, "CHARLIE", "9")
    assert np.abs(here - expected).max() < TOLERANCE
    assert abs(np.linalg.norm(table - here) - 1) < TOLERANCE
    assert np.abs(point(film, T, "CHARLIE", "9") - start).max() == 0  # nothing moves him before T


def test_charlie_turns_to_face_the_table_before_he_walks(film):
    table = point(film, 1, "TABLE", "41")
    heading = math.degrees(math.atan2(table[1], table[0]))
    assert film[1]["objects"]["CHARLIE"]["angles"]["1"] == 0
    # WALK turns over its first 24 frames, T to T+23, and sets off on the next.
    assert film[T + 23]["objects"]["CHARLIE"]["angles"]["1"] == pytest.approx(heading, abs=1e-9)
    assert np.abs(point(film, T + 23, "CHARLIE", "9") - point(film, 1, "CHARLIE", "9")).max() < TOLERANCE
    assert np.abs(point(film, T + 24, "CHARLIE", "9") - point(film, 1, "CHARLIE", "9")).max() > 0.01


def test_the_feet_take_turns(film):
    start, table = point(film, 1, "CHARLIE", "9"), point(film, 1, "TABLE", "41")
    along = (table - start) / np.linalg.norm(table - start)
    ahead = []
    for f in range(T + 24, T + 401):
        lead = float((point(film, f, "LFOOT", "2") - point(film, f, "RFOOT", "2")) @ along)
        if abs(lead) > 0.1:  # one foot clearly before the other
            side = "L" if lead > 0 else "R"
            if not ahead or ahead[-1] != side:
                ahead.append(side)
    # A step each 16 frames: the feet lead in turn, step after step.
    assert len(ahead) >= 20
    assert all(a != b for a, b in zip(ahead, ahead[1:]))
    # And CHARLIE's reference point moves on at every step (the walk is one straight line).
    assert min(float(point(film, f + 16, "CHARLIE", "9") @ along - point(film, f, "CHARLIE", "9") @ along)
               for f in range(T + 24, T + 24 + 20 * 16, 16)) > 0.2


def test_the_demo_renders_the_second_film():
    makefile = (Path(__file__).parent.parent / "Makefile").read_text(encoding="utf-8")
    assert "examples/charlie.mop" in makefile and "out/charlie.mp4" in makefile
