"""The action map as `mopc timeline` draws it: a real picture, a row per
statement or call in the program's order, opened to --depth, its bars where
the frames are on which something changes, frame numbers that never meet."""

from __future__ import annotations

import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from mop.compile import analyse
from mop.timeline import AXIS_HEIGHT, LABEL_WIDTH, MARGIN, PLOT_WIDTH, ROW, layout

from .conftest import EXAMPLES, run_mopc

GOLDEN = Path(__file__).parent / "golden"


def bars_of(svg: str):
    root = ET.fromstring(svg)
    ns = "{http://www.w3.org/2000/svg}"
    return [r for r in root.iter(ns + "rect") if r.get("class") in ("bar", "setup")]


def texts_of(svg: str, kind: str | None = None):
    root = ET.fromstring(svg)
    ns = "{http://www.w3.org/2000/svg}"
    return [t.text for t in root.iter(ns + "text") if kind is None or t.get("class") == kind]


def x_of(frame: float, frames: int) -> float:
    return MARGIN + LABEL_WIDTH + (frame - 1) / frames * PLOT_WIDTH


def test_a_routine_that_calls_itself_is_a_row_and_opens_to_a_bar_each_time_round(tmp_path):
    case = GOLDEN / "recursive_walk"
    r = run_mopc("timeline", str(case / "prog.mop"), "-o", str(tmp_path / "map.svg"))
    assert r.returncode == 0, r.stderr
    (bar,) = bars_of((tmp_path / "map.svg").read_text())  # the call, 1-18
    assert float(bar.get("x")) == pytest.approx(x_of(1, 18), abs=0.1)
    assert float(bar.get("width")) == pytest.approx(x_of(19, 18) - x_of(1, 18), abs=0.1)
    r = run_mopc("timeline", str(case / "prog.mop"), "-o", str(tmp_path / "open.svg"), "--depth", "2")
    assert r.returncode == 0, r.stderr
    svg = (tmp_path / "open.svg").read_text()
    bars = bars_of(svg)
    # The call's bar, then each of its two statements with a bar each of the three times round.
    assert len(bars) == 1 + 6
    starts = sorted(round((float(b.get("x")) - MARGIN - LABEL_WIDTH) / PLOT_WIDTH * 18) + 1 for b in bars[1:])
    assert starts == [1, 4, 7, 10, 13, 16]
    assert texts_of(svg)[-6:] == ["STEP", "1-18", 'ROTATE "F1", 1, 30', "1-15", 'ROTATE "F1", 1, -30', "4-18"]
    titles = [b.find("{http://www.w3.org/2000/svg}title").text for b in bars]
    assert titles[1] == f'ROTATE "F1", 1, 30: frames 1–3 ({case / "prog.mop"}:5)'  # its frames and its line


def test_rows_are_labelled_with_the_values_bound():
    case = GOLDEN / "paper_rotfin"
    result = analyse((case / "prog.mop").read_text(), "prog.mop", base=case)
    width, height, shapes = layout(result, depth=2)
    texts = [s.text for s in shapes if hasattr(s, "text")]
    assert texts[texts.index("ROTFIN 45, 45, 50, 60"):] == [
        "ROTFIN 45, 45, 50, 60", "5-55", 'ROTATE "PALM", 2, 45', "5-55", 'ROTATE "F1", 1, 45', "5-55",
        'ROTATE "F2", 1, 50', "5-55", 'ROTATE "F3", 1, 60', "5-55"]


def test_the_minute_film_fits_a_screen_and_opens_deeper_on_demand(tmp_path):
    minute = EXAMPLES / "hand-minute.mop"
    heights = {}
    for depth in (None, "2", "9"):
        out = tmp_path / f"map{depth}.svg"
        r = run_mopc("timeline", str(minute), "-o", str(out), *(["--depth", depth] if depth else []))
        assert r.returncode == 0, r.stderr
        svg = out.read_text()
        root = ET.fromstring(svg)
        heights[depth] = int(root.get("height"))
        labels = texts_of(svg)
        if depth is None:
            assert "ROTFIN 45, 45, 50, 60" in labels and not any("›" in t for t in labels)
            assert not any(t.startswith("BEND") for t in labels)
        if depth == "9":
            assert 'BEND "INDEX1", "INDEX2", "INDEX3", 80' in labels and 'ROTATE "INDEX3", 1, 64' in labels
    rows = lambda h: (h - 2 * MARGIN - AXIS_HEIGHT - 4) // ROW  # noqa: E731
    assert rows(heights[None]) == 28
    assert rows(heights[None]) < rows(heights["2"]) < rows(heights["9"])


def test_a_motion_that_changes_nothing_has_no_bar(tmp_path):
    (tmp_path / "p.mop").write_text('LOAD "finger.body"\nTURN(A): BEGIN\n  ROTATE "F1", 1, A\n  ROTATE "F2", 1, 0\n'
                                    'END\n1, 10 TURN 0\n11, 20 TURN 5\n1, 5 MOVE "F1", 0, 0, 0\n')
    shutil.copy(GOLDEN / "_bodies" / "finger.body", tmp_path)
    r = run_mopc("timeline", "p.mop", "-o", "map.svg", "--depth", "2", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    svg = (tmp_path / "map.svg").read_text()
    titles = [b.find("{http://www.w3.org/2000/svg}title").text for b in bars_of(svg)]
    assert titles == ["TURN 5: frames 11–20 (p.mop:7)", 'ROTATE "F1", 1, 5: frames 11–20 (p.mop:3)']
    labels = texts_of(svg)
    assert labels[labels.index("TURN 0") + 1] == "no change"
    assert labels[labels.index('MOVE "F1", 0, 0, 0') + 1] == "no change"


@pytest.mark.parametrize("frames", [1, 2, 7, 24, 99, 100, 101, 999, 1009, 1440, 9999, 10001, 12345, 99999,
                                    123457, 999999, 1000000])
def test_frame_numbers_along_the_top_never_meet(frames):
    from PIL import ImageFont

    from mop.timeline import FONT_SIZE, text_width, ticks

    font = ImageFont.load_default(size=FONT_SIZE)  # the PNG's face; the SVG's is held to text_width
    numbers = ticks(frames)
    assert numbers[0] == 1 and numbers[-1] == frames and numbers == sorted(set(numbers))
    assert len(numbers) >= min(frames, 5)
    for measure in (lambda t: font.getlength(t), text_width):
        extents = [(x_of(f, frames) - measure(str(f)) / 2, x_of(f, frames) + measure(str(f)) / 2) for f in numbers]
        assert all(a[1] + 2 <= b[0] for a, b in zip(extents, extents[1:])), extents


def test_a_map_too_tall_for_a_png_is_refused_and_its_svg_is_written(tmp_path):
    shutil.copy(GOLDEN / "_bodies" / "finger.body", tmp_path)
    (tmp_path / "p.mop").write_text('LOAD "finger.body"\n' + "".join(f'{i}, {i + 1} ROTATE "F1", 1, 1\n'
                                                                      for i in range(1, 1000)))
    r = run_mopc("timeline", "p.mop", "-o", "map.png", cwd=tmp_path)
    assert r.returncode == 1 and not (tmp_path / "map.png").exists()
    assert "error: this action map would be 18,040 pixels tall, and a PNG of it at most 16,384" in r.stderr
    r = run_mopc("timeline", "p.mop", "-o", "map.svg", cwd=tmp_path)
    assert r.returncode == 0, r.stderr


def test_png_is_a_real_picture(tmp_path):
    case = GOLDEN / "group_members_own_periods"
    r = run_mopc("timeline", str(case / "prog.mop"), "-o", str(tmp_path / "map.png"), "--depth", "2")
    assert r.returncode == 0, r.stderr
    result = analyse((case / "prog.mop").read_text(), "prog.mop", base=case)
    width, height, _ = layout(result, depth=2)
    image = np.asarray(Image.open(tmp_path / "map.png").convert("RGB"))
    assert image.shape == (height, width, 3)
    # Four bars, each a solid run of the group's colour in the plot area: the group's, then its three members'.
    plot = image[:, MARGIN + LABEL_WIDTH + 2:MARGIN + LABEL_WIDTH + PLOT_WIDTH - 2]
    bar_rows = [y for y in range(height) if (np.abs(plot[y].astype(int) - [78, 121, 167]).sum(axis=1) < 10).sum() > 50]
    runs = np.split(np.array(bar_rows), np.flatnonzero(np.diff(bar_rows) > 1) + 1)
    assert len(runs) == 4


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
