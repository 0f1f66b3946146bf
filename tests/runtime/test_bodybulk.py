"""A body's bulk read without lark (runtime/bodybulk.py) is read exactly as
lark reads it: the same statements, spans and all, for every body that loads,
and for every other text the same errors, because such a text is parsed whole."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from lark.exceptions import VisitError

from mop.runtime.body import _parse_body, check_body, parse_body_whole
from mop.runtime.bodybulk import parse_bulk
from mop.runtime.errors import MopErrors
from mop.runtime.scene import Scene
from tests.fuzz.harness import mutated

ROOT = Path(__file__).resolve().parents[2]
BODIES = sorted((ROOT / "examples").glob("*.body")) + sorted((ROOT / "tests" / "fuzz" / "seeds" / "body").iterdir())
sys.path.insert(0, str(ROOT / "benchmarks"))


def outcome(parse, text: str):
    """The statements, or every error as `file:line:col: message`."""
    try:
        return ("parsed", parse(text, "t.body"))
    except MopErrors as e:
        return ("refused", [f"{x.span}: {x.message}" for x in e.errors])
    except VisitError as e:  # a bug of the grammar's tree, the same one both ways
        return ("bug", repr(e.orig_exc))


def same_both_ways(text: str) -> None:
    assert outcome(_parse_body, text) == outcome(parse_body_whole, text)
    fast = parse_bulk(text, "t.body")
    if fast is not None:
        assert fast == parse_body_whole(text, "t.body")


@pytest.mark.parametrize("path", BODIES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_example_body_reads_the_same_without_lark(path):
    text = path.read_text(encoding="utf-8")
    assert parse_bulk(text, "t.body") is not None, "the example has points or polygons to read"
    same_both_ways(text)


def test_the_torus_of_the_benchmarks_reads_the_same_and_loads_the_same_scene():
    from render_bench import torus_body_text

    text = torus_body_text(12, 10)
    fast = parse_bulk(text, "torus.body")
    assert fast is not None and fast == parse_body_whole(text, "torus.body")
    a, b = Scene(), Scene()
    a.load_body("torus.body", text)
    b._add(check_body(parse_body_whole(text, "torus.body"), "torus.body", text, b), "torus.body")
    a.axis_angles[:] = b.axis_angles[:] = 40.0
    assert (a.pose().points == b.pose().points).all()
    assert (a._poly_vertices == b._poly_vertices).all() and (a._poly_start == b._poly_start).all()


# Lines the grammar reads in ways a quick look might not: each is read alike both ways.
ODD_LINES = [
    "1 0.5-3 2",          # lark: 0.5 and -3, two numbers with no space between
    "1 1.2.3 4",          # 1.2 and .3
    "1 1e5 -2.5E-3 +.5",
    "1  0.  0.  1.  # a comment",
    "1 0 0 0#a comment with no space",
    "\t 7 \f 1 \r 2 3 \r",
    "٣ ３.５ 0 0",          # digits beyond ASCII: lark's \d reads them, and so does int()
    "1 0 0",
    "1 0 0 0 0",
    "1 2 3",
    "1 2 3 4",
    "1-2:3 ↑4",
    "1 2: ↑3 ↑2",
    ": 1 2 3",
    ":",
    ": :",
    "1 2 3 :",
    "^1 +2 -3",
    "1 - 2 3",
    "1 2 3 # 45 67",
    "1 2.5 3",
    "-1 0 0 0",
    "0001 0 0 0",
    "9999999999 1 2 3",
    "1" * 30 + " 0 0 0",
    "1 nan 0 0",
    "1 1e999 0 0",
    "POINTS",
    "polygons",
    "Shape S",
    "SHAPE S T",
    "POINTS 1",
    "AXIS 1 1 2 3",
    "OPEN=0",
    "END A",
    "NAME=B",
    "",
    "# only a comment",
    "1 0 0 0\v",
]


@pytest.mark.parametrize("line", ODD_LINES)
@pytest.mark.parametrize("section", ["POINTS", "POLYGONS", "SHAPE S", "AXIS 1 1 2 3", ""])
def test_an_odd_line_in_any_section_reads_alike(section, line):
    head = f"NAME=A\n{section}\n" if section else "NAME=A\n"
    for text in (f"{head}1 0 0 0\n{line}\n2 1 1 1\nEND A\n", f"{head}{line}\nEND A\n", f"{line}\n{head}1 2 3\nEND A",
                 f"NAME=A\nPOINTS\n1 0 0 0\n2 1 0 0\n3 0 1 0\nPOLYGONS\n1 2 3\n{section}\n{line}\nEND A\r\n"):
        same_both_ways(text)


def test_crlf_and_a_missing_last_newline_read_alike():
    text = "NAME=A\r\nPOINTS\r\n1 0 0 0\r\n2 1 0 0\r\n3 0 1 0\r\nPOLYGONS\r\n1 2 3\r\nEND A"
    assert parse_bulk(text, "t.body") is not None
    same_both_ways(text)


# Lines made of the characters that matter to the bulk's lines.
_piece = st.sampled_from(["1", "2", "12", "0.5", ".5", "5.", "1e3", "-", "+", "^", "↑", ":", "#", " ", "\t", "\r",
                          "e", "E", ".", "9" * 12, "A", "POINTS", "POLYGONS", "SHAPE S", "END A", "=", "\v", "٣"])
_line = st.lists(_piece, max_size=8).map("".join)


@settings(max_examples=300, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(_line, max_size=6), st.integers(0, 20), st.sampled_from(BODIES))
def test_odd_lines_dropped_into_an_example_read_alike(lines, where, path):
    body = path.read_text(encoding="utf-8").split("\n")
    at = where % (len(body) + 1)
    same_both_ways("\n".join(body[:at] + lines + body[at:]))


@settings(max_examples=300, suppress_health_check=[HealthCheck.too_slow])
@given(mutated("body"))
def test_mutated_bodies_read_alike(data):
    same_both_ways(data.decode("utf-8", errors="replace"))
