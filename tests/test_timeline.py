"""The action map: a real picture, one bar per statement instance, where the
instance's frames are."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from mop.compile import analyse
from mop.timeline import LABEL_WIDTH, MARGIN, PLOT_WIDTH, layout

from .conftest import run_mopc

GOLDEN = Path(__file__).parent / "golden"


def bars_of(svg: str):
    root = ET.fromstring(svg)
    ns = "{http://www.w3.org/2000/svg}"
    return [r for r in root.iter(ns + "rect") if r.get("class") in ("bar", "setup")]


def test_svg_has_a_bar_per_instance_at_its_frames(tmp_path):
    case = GOLDEN / "recursive_walk"
    r = run_mopc("timeline", str(case / "prog.mop"), "-o", str(tmp_path / "map.svg"))
    assert r.returncode == 0, r.stderr
    bars = bars_of((tmp_path / "map.svg").read_text())
    result = analyse((case / "prog.mop").read_text(), "prog.mop", base=case)
    assert len(bars) == len(result.schedule.instances) == 6
    frames = result.schedule.frames
    starts = sorted(i.start for i in result.schedule.instances)
    xs = sorted(float(b.get("x")) for b in bars)
    assert xs == pytest.approx([MARGIN + LABEL_WIDTH + (s - 1) / frames * PLOT_WIDTH for s in starts], abs=0.1)
    assert "frames 1–3" in (tmp_path / "map.svg").read_text()  # each bar says its frames


def test_bars_are_grouped_under_the_call_that_made_them():
    case = GOLDEN / "paper_rotfin"
    result = analyse((case / "prog.mop").read_text(), "prog.mop", base=case)
    width, height, shapes = layout(result)
    texts = [s.text for s in shapes if hasattr(s, "text")]
    assert "N,N+50 ROTFIN 45,45,50,60  (line 5)" in texts
    assert sum(t.startswith("ROTFIN › ROTATE") for t in texts) == 4


def test_png_is_a_real_picture(tmp_path):
    case = GOLDEN / "group_members_own_periods"
    r = run_mopc("timeline", str(case / "prog.mop"), "-o", str(tmp_path / "map.png"))
    assert r.returncode == 0, r.stderr
    result = analyse((case / "prog.mop").read_text(), "prog.mop", base=case)
    width, height, _ = layout(result)
    image = np.asarray(Image.open(tmp_path / "map.png").convert("RGB"))
    assert image.shape == (height, width, 3)
    # Three bars, each a solid run of its group's colour in the plot area.
    plot = image[:, MARGIN + LABEL_WIDTH + 2:MARGIN + LABEL_WIDTH + PLOT_WIDTH - 2]
    bar_rows = [y for y in range(height) if (np.abs(plot[y].astype(int) - [78, 121, 167]).sum(axis=1) < 10).sum() > 50]
    runs = np.split(np.array(bar_rows), np.flatnonzero(np.diff(bar_rows) > 1) + 1)
    assert len(runs) == 3


def test_a_program_with_errors_has_no_map(tmp_path):
    r = run_mopc("timeline", str(GOLDEN / "err_arity" / "prog.mop"), "-o", str(tmp_path / "map.svg"))
    assert r.returncode == 1 and not (tmp_path / "map.svg").exists()
    assert "error: TURN takes 2 arguments" in r.stderr


def test_the_conflicts_are_marked_over_their_frames(tmp_path):
    # A unit cube flying through a wall, frames 33 to 44 (tests/test_contacts.py works them out).
    from .test_contacts import CUBE, WALL

    (tmp_path / "boxes.body").write_text(WALL + CUBE, encoding="utf-8")
    (tmp_path / "prog.mop").write_text('LOAD "boxes.body"\n1,100 MOVE "CUBE",-25,0,0\n', encoding="utf-8")
    r = run_mopc("timeline", "prog.mop", "-o", "map.svg", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    root = ET.fromstring((tmp_path / "map.svg").read_text())
    ns = "{http://www.w3.org/2000/svg}"
    rects = {kind: [e for e in root.iter(ns + "rect") if e.get("class") == kind]
             for kind in ("conflict", "conflict-frames")}
    (row,), (band,) = rects["conflict"], rects["conflict-frames"]
    x_of = lambda frame: MARGIN + LABEL_WIDTH + (frame - 1) / 100 * PLOT_WIDTH
    for mark in (row, band):
        assert float(mark.get("x")) == pytest.approx(x_of(33), abs=0.1)
        assert float(mark.get("width")) == pytest.approx(x_of(45) - x_of(33), abs=0.2)
    assert row.find(ns + "title").text.startswith("frames 33–44: CUBE passes into WALL (deepest at frame 39")
    assert band.get("fill-opacity") is not None  # the bars under it show through
    texts = [t.text for t in root.iter(ns + "text")]
    assert "CUBE passes into WALL" in texts and "action map: 100 frames, 1 instances, 1 conflict" in texts
