"""Body files: the paper's listing loads verbatim, every error of docs/bodies.md is
reported at its token with every other problem in the file, and a failed load
changes nothing."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mop.runtime.body import _parser, keywords
from mop.runtime.errors import MopError, MopErrors
from mop.runtime.scene import Scene

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

FLAP1 = """\
NAME=FLAP1
POINTS
1 0. 0. 1.
2 1. 0. 1.
3 1. 1. 1.
4 0. 1. 1.
5 1. 0. 0.
POLYGONS
1 2 3 4
END FLAP1
"""


def load(text: str, scene: Scene | None = None, path: str = "t.body") -> Scene:
    scene = scene if scene is not None else Scene()
    scene.load_body(path, text)
    return scene


def problems(text: str, scene: Scene | None = None, path: str = "t.body") -> list[str]:
    """Every error of a failed load as `file:line:col: message`."""
    with pytest.raises(MopErrors) as info:
        load(text, scene, path)
    return [f"{e.span}: {e.message}" if e.span else e.message for e in info.value.errors]


def one_problem(text: str, scene: Scene | None = None) -> str:
    found = problems(text, scene)
    assert len(found) == 1, found
    return found[0]


# ---------------------------------------------------------------- the paper's listing

def test_flaps_example_is_the_papers_listing_verbatim():
    text = (EXAMPLES / "flaps.body").read_text(encoding="utf-8")
    assert "1 2: ↑3 ↑2\n" in text and "AXIS 1 ↑1 ↑2 ↑5\n" in text
    assert text.startswith("NAME=FLAP1\nPOINTS\n1  0.  0.  1.\n")
    assert text.rstrip().endswith("FLAT=0\nCLOSE=90\nEND FLAP2")


def test_flaps_load_into_two_objects():
    scene = Scene()
    flap1, flap2 = scene.load_body(EXAMPLES / "flaps.body")
    assert scene.objects == [flap1, flap2]
    assert (flap1.name, flap1.index, flap1.father, flap1.brother) == ("FLAP1", 0, None, None)
    assert (flap2.name, flap2.index, flap2.father) == ("FLAP2", 1, flap1)
    assert flap1.point_numbers == [1, 2, 3, 4, 5] and (flap1.first, flap1.count) == (0, 5)
    assert flap2.point_numbers == [1, 2] and (flap2.first, flap2.count) == (5, 2)
    assert flap1.color == flap2.color == (1.0, 1.0, 1.0)
    assert (flap1.polygons, flap2.polygons) == (slice(0, 1), slice(1, 2))
    assert flap1.axes == []
    (axis,) = flap2.axes
    assert axis.number == 1 and axis.positions == {"FLAT": 0.0, "CLOSE": 90.0}
    # Through FLAP1's point 2, along (p1 - p2) × (p3 - p2) = (-1,0,0) × (0,0,-1).
    np.testing.assert_array_equal(axis.origin, [1.0, 0.0, 1.0])
    np.testing.assert_allclose(axis.direction, [0.0, -1.0, 0.0], atol=1e-15)
    pose = scene.pose()
    # The stray ':' is ignored; ↑3 and ↑2 are FLAP1's points 3 and 2 (global 2 and 1).
    assert pose.poly_vertices.tolist() == [0, 1, 2, 3, 5, 6, 2, 1]
    assert pose.poly_start.tolist() == [0, 4, 8]
    assert pose.poly_object.tolist() == [0, 1]


def test_the_parser_is_built_once():
    assert _parser() is _parser()


def test_keywords_come_from_the_grammar():
    assert set(keywords()) == {"NAME", "FATHER", "BROTHER", "COLOR", "TOUCH", "REFERENCE", "POINTS", "POLYGONS", "SHAPE", "AXIS",
                               "RANGE", "END"}


# ---------------------------------------------------------------- what a body may say

def test_keywords_are_case_insensitive_names_are_not():
    scene = load("name=Flap\ncolor=0.5\npoints\n1 0 0 0\n2 1 0 0\n3 0 1 0\npolygons\n1 2 3\n"
                 "Axis 1 1 2 3\nOpen=0\nend Flap\n")
    (obj,) = scene.objects
    assert obj.name == "Flap" and obj.color == (0.5, 0.5, 0.5)
    assert obj.axes[0].positions == {"Open": 0.0}
    assert one_problem("NAME=A\nFATHER=flap\nEND A\n", scene) == \
        "t.body:2:8: unknown father 'flap'; did you mean 'Flap'?"


def test_point_references_numbers_comments_and_blank_lines():
    text = """\
# a father, a brother and a child that borrows from both

NAME=F          # the father
COLOR=0.25 0.5 1
POINTS
1 -1.5 +2. 1e-3
2 .5 0 -2E+1
3 0. 0. 7
POLYGONS
1 2 3
END F
NAME=B
FATHER=F
POINTS
1 0 0 0
END B
NAME=C
FATHER=F
BROTHER=B
POINTS
4 9 9 9
POLYGONS
↑1 ^2 +3 -1 4    # ↑, ^ and + all name the father's points
AXIS 1 ↑1 ↑2 ↑3
END C
"""
    scene = load(text)
    f, b, c = scene.objects
    assert f.color == (0.25, 0.5, 1.0)
    assert (c.father, c.brother, b.father) == (f, b, f)
    np.testing.assert_array_equal(scene.pose().points[:3], [[-1.5, 2.0, 1e-3], [0.5, 0.0, -20.0],
                                                            [0.0, 0.0, 7.0]])
    start, end = scene.pose().poly_start[1:3]
    assert scene.pose().poly_vertices[start:end].tolist() == [0, 1, 2, b.first, c.first]


def test_crlf_line_ends_and_no_final_newline():
    scene = load(FLAP1.replace("\n", "\r\n").rstrip())
    assert scene.objects[0].point_numbers == [1, 2, 3, 4, 5]


def test_father_may_come_later_in_the_file_or_from_an_earlier_body():
    scene = load("NAME=CHILD\nFATHER=FLAP1\nPOINTS\n1 5 5 5\nEND CHILD\n" + FLAP1)
    child, flap1 = scene.objects
    assert child.father is flap1 and (child.index, flap1.index) == (0, 1)
    load("NAME=GRANDCHILD\nFATHER=CHILD\nPOLYGONS\n↑1 1 2\nPOINTS\n1 0 0 0\n2 1 1 1\nEND GRANDCHILD\n",
         scene, "later.body")
    assert scene.get("GRANDCHILD").father is child


def test_an_object_without_points_or_polygons():
    scene = load("NAME=EMPTY\nEND EMPTY\n")
    assert scene.objects[0].count == 0
    assert len(scene.pose().points) == 0


# ---------------------------------------------------------------- every error of docs/bodies.md

def test_unknown_father_with_did_you_mean():
    assert one_problem(FLAP1 + "NAME=F2\nFATHER=FLAPP1\nEND F2\n") == \
        "t.body:12:8: unknown father 'FLAPP1'; did you mean 'FLAP1'?"


def test_unknown_brother():
    assert one_problem("NAME=A\nBROTHER=NOBODY\nEND A\n") == "t.body:2:9: unknown brother 'NOBODY'"


def test_father_cycle():
    text = "NAME=A\nFATHER=C\nEND A\nNAME=B\nFATHER=A\nEND B\nNAME=C\nFATHER=B\nEND C\n"
    assert one_problem(text) == "t.body:2:8: father cycle: 'A' → 'C' → 'B' → 'A'"
    assert one_problem("NAME=A\nFATHER=A\nEND A\n") == "t.body:2:8: father cycle: 'A' → 'A'"


def test_duplicate_names_in_the_file_and_in_the_scene():
    assert one_problem(FLAP1 + "NAME=FLAP1\nEND FLAP1\n") == \
        "t.body:11:6: duplicate object name 'FLAP1' (first on line 1)"
    scene = load(FLAP1, path="first.body")
    assert one_problem("# again\nNAME=FLAP1\nEND FLAP1\n", scene) == \
        "t.body:2:6: an object named 'FLAP1' is already in the scene (from first.body:1:6)"


def test_reference_to_a_point_that_does_not_exist():
    assert one_problem("NAME=A\nPOINTS\n1 0 0 0\n2 1 0 0\nPOLYGONS\n1 2 7\nEND A\n") == \
        "t.body:6:5: 'A' has no point 7"
    assert one_problem(FLAP1 + "NAME=B\nFATHER=FLAP1\nPOINTS\n1 0 0 0\nPOLYGONS\n1 ↑2 ↑6\nEND B\n") == \
        "t.body:16:6: the father 'FLAP1' has no point 6"
    assert one_problem(FLAP1 + "NAME=B\nBROTHER=FLAP1\nPOINTS\n1 0 0 0\nPOLYGONS\n1 -2 -9\nEND B\n") == \
        "t.body:16:6: the brother 'FLAP1' has no point 9"


def test_father_point_in_an_object_without_a_father():
    assert one_problem("NAME=A\nPOINTS\n1 0 0 0\n2 1 0 0\nPOLYGONS\n1 2 ^3\nEND A\n") == \
        "t.body:6:5: ^3 refers to the father, but 'A' has no FATHER="


def test_brother_point_in_an_object_without_a_brother():
    assert one_problem("NAME=A\nPOINTS\n1 0 0 0\n2 1 0 0\nPOLYGONS\n1 -1 2\nEND A\n") == \
        "t.body:6:3: -1 refers to the brother, but 'A' has no BROTHER="


def test_polygon_of_fewer_than_three_distinct_points():
    assert one_problem("NAME=A\nPOINTS\n1 0 0 0\n2 1 0 0\nPOLYGONS\n1 2 1 2\nEND A\n") == \
        "t.body:6:1: a polygon needs at least 3 distinct points; this one has 2"


def test_axis_whose_points_are_collinear():
    text = FLAP1 + "NAME=B\nFATHER=FLAP1\nAXIS 1 ↑1 ↑2 1\nPOINTS\n1 3 0 1\nEND B\n"
    assert one_problem(text) == \
        "t.body:13:1: the three points of axis 1 of 'B' lie on one line, so they define no axis"


def test_end_that_does_not_match():
    assert one_problem("NAME=A\nEND B\n") == "t.body:2:5: END B does not match NAME=A (line 1)"


def test_missing_end_at_the_end_of_the_file():
    assert one_problem("NAME=A\nPOINTS\n1 0 0 0\n\n# the end\n") == \
        "t.body:5:10: missing END A at the end of the file ('A' begins on line 1)"


def test_missing_end_before_the_next_object():
    assert one_problem("NAME=A\nNAME=B\nEND B\n") == \
        "t.body:2:1: 'A' has no END before NAME=B; end it with END A"


def test_named_position_outside_an_axis():
    assert one_problem("NAME=A\nPOINTS\n1 0 0 0\nOPEN=0\nEND A\n") == \
        "t.body:4:1: the named position OPEN is outside an AXIS; " \
        "named positions follow the AXIS line they belong to"


def test_lines_outside_any_object():
    assert problems("POINTS\n1 0 0 0\n" + FLAP1 + "AXIS 1 1 2 3\n") == [
        "t.body:1:1: POINTS is outside an object; an object begins with NAME= and ends with END",
        "t.body:13:1: AXIS 1 is outside an object; an object begins with NAME= and ends with END",
    ]


def test_duplicate_point_numbers():
    assert one_problem("NAME=A\nPOINTS\n1 0 0 0\n2 1 0 0\n1 0 1 0\nEND A\n") == \
        "t.body:5:1: point 1 of 'A' is defined twice (first on line 3)"


def test_axes_numbered_in_order():
    text = FLAP1.replace("END FLAP1", "AXIS 1 1 2 3\nAXIS 3 1 2 4\nEND FLAP1")
    assert one_problem(text) == \
        "t.body:11:6: axis 3 of 'FLAP1' is out of order: axes are numbered 1, 2, 3… and the next one is 2"


def test_duplicate_named_positions_on_one_axis():
    text = FLAP1.replace("END FLAP1", "AXIS 1 1 2 3\nOPEN=0\nSHUT=90\nOPEN=10\nEND FLAP1")
    assert one_problem(text) == \
        "t.body:13:1: axis 1 of 'FLAP1' already has a named position OPEN (line 11)"


# ---------------------------------------------------------------- ranges and objects meant to touch

def test_a_range_gives_the_axis_its_limits_and_range_alone_spans_the_named_positions():
    text = FLAP1.replace("END FLAP1", "AXIS 1 1 2 3\nRANGE -5 110\nOPEN=0\nCLOSED=100\n"
                                      "AXIS 2 1 2 4\nOPEN=-10\nrange\nCLOSED=30\nAXIS 3 1 2 5\nEND FLAP1")
    (obj,) = load(text).objects
    assert [a.range for a in obj.axes] == [(-5.0, 110.0), (-10.0, 30.0), None]


def test_a_range_whose_low_end_is_above_its_high_end():
    text = FLAP1.replace("END FLAP1", "AXIS 1 1 2 3\nRANGE 100 0\nEND FLAP1")
    assert one_problem(text) == ("t.body:11:7: the range of axis 1 of 'FLAP1' runs from its lowest angle to its "
                                 "highest: 100 is above 0 (RANGE 0 100 says it)")


def test_a_range_with_no_axis_to_belong_to():
    assert one_problem(FLAP1.replace("END FLAP1", "RANGE 0 90\nEND FLAP1")) == (
        "t.body:10:1: RANGE is outside an AXIS: a range follows the AXIS line it belongs to, beside its named "
        "positions (it has no AXIS line yet in 'FLAP1')")
    text = FLAP1.replace("END FLAP1", "AXIS 1 1 2 3\nPOLYGONS\n1 2 4\nRANGE 0 90\nEND FLAP1")
    assert one_problem(text) == (
        "t.body:13:1: RANGE is outside an AXIS: a range follows the AXIS line it belongs to, beside its named "
        "positions (a line other than a named position comes between in 'FLAP1')")


def test_range_twice_range_alone_without_positions_and_positions_outside_the_range():
    text = FLAP1.replace("END FLAP1", "AXIS 1 1 2 3\nRANGE 0 90\nRANGE 0 80\nAXIS 2 1 2 4\nOPEN=0\nRANGE\n"
                                      "AXIS 3 1 2 5\nRANGE 0 90\nCLOSED=120\nEND FLAP1")
    assert problems(text) == [
        "t.body:12:1: axis 1 of 'FLAP1' already has a RANGE (line 11)",
        "t.body:15:1: RANGE alone runs from the least to the greatest named position of the axis, and axis 2 "
        "of 'FLAP1' has only OPEN; give the angles: RANGE low high",
        "t.body:18:1: the named position CLOSED=120 lies outside the range of axis 3 of 'FLAP1' (0° to 90°, "
        "line 17)",
    ]


def test_a_range_is_two_numbers_or_none():
    for line in ("RANGE 5", "RANGE 1 2 3", "RANGE=5"):
        (found,) = problems(FLAP1.replace("END FLAP1", f"AXIS 1 1 2 3\n{line}\nEND FLAP1"))
        assert "expected RANGE and the lowest and highest angle of the axis (RANGE -5 110), or RANGE alone" in found


def test_touch_names_objects_meant_to_touch():
    scene = load(FLAP1)
    (cup,) = load("NAME=CUP\nTOUCH=FLAP1\ntouch=SAUCER\nTOUCH=FLAP1\nEND CUP\nNAME=SAUCER\nEND SAUCER\n",
                  scene).objects[1:2]
    assert cup.touches == ("FLAP1", "SAUCER")


def test_touch_of_an_unknown_object_or_of_itself():
    assert problems("NAME=CUP\nTOUCH=SAUCR\nTOUCH=CUP\nEND CUP\nNAME=SAUCER\nEND SAUCER\n") == [
        "t.body:2:7: TOUCH= names an unknown object 'SAUCR' (it must be in this file or in a body loaded "
        "before it); did you mean 'SAUCER'?",
        "t.body:3:7: 'CUP' cannot be meant to touch itself",
    ]


def test_header_given_twice_and_colour_out_of_range():
    text = "NAME=A\nCOLOR=1\nCOLOR=0.5\nFATHER=A\nFATHER=B\nEND A\nNAME=B\nCOLOR=0 1.5 -1\nEND B\n"
    assert problems(text) == [
        "t.body:3:1: COLOR= is given twice for 'A' (first on line 2)",
        "t.body:4:8: father cycle: 'A' → 'A'",
        "t.body:5:1: FATHER= is given twice for 'A' (first on line 4)",
        "t.body:8:9: colour components lie between 0 and 1",
        "t.body:8:13: colour components lie between 0 and 1",
    ]


def test_every_problem_in_a_file_is_reported_in_order():
    text = """\
NAME=A
FATHER=Q
POINTS
1 0 0 0
1 1 1 1
2 1 0 0
POLYGONS
1 2 -3
END B
"""
    assert problems(text) == [
        "t.body:2:8: unknown father 'Q'",
        "t.body:5:1: point 1 of 'A' is defined twice (first on line 4)",
        "t.body:8:5: -3 refers to the brother, but 'A' has no BROTHER=",
        "t.body:9:5: END B does not match NAME=A (line 1)",
    ]


# ---------------------------------------------------------------- syntax errors

def test_syntax_errors_are_friendly_and_all_reported():
    text = """\
NAME=A
POINTS
1 0 0
2 0 0 0 0
3 0. 0. 0.
POLYGONS
1 2.5 3
AXIS 1
POINT
OPEN 3
COLOR=1 1
END A B
"""
    assert problems(text) == [
        "t.body:3:6: expected a point number and three coordinates; found the end of the line",
        "t.body:4:9: expected a point number and three coordinates; found '0'",
        "t.body:7:4: expected point numbers: n for the object's own point, ↑n (or ^n, +n) "
        "for the father's, -n for the brother's; found '.5'",
        "t.body:8:7: expected AXIS, the axis number and three point references; found the end of the line",
        "t.body:9:1: unknown keyword 'POINT'; did you mean 'POINTS'?",
        "t.body:10:6: a named position is NAME=degrees, on a line of its own; found '3'",
        "t.body:11:10: expected COLOR=r g b (each 0 to 1) or COLOR=w (one whiteness value); "
        "found the end of the line",
        "t.body:12:7: expected END and the object's name; found 'B'",
    ]


@pytest.mark.parametrize("text, expected", [
    ("NAME\n", "t.body:1:5: expected NAME=the object's name (one word); found the end of the line"),
    ("NAME=A\nFATHER=\nEND A\n",
     "t.body:2:8: expected FATHER=the father's name (one word); found the end of the line"),
    ("NAME=A\nBROTHER=X Y\nEND A\n",
     "t.body:2:11: expected BROTHER=the brother's name (one word); found 'Y'"),
    ("NAME=A\nPOINTS 3\nEND A\n",
     "t.body:2:8: POINTS stands alone on its line; the points follow it, one a line; found '3'"),
    ("NAME=A\nPOLYGONS 3\nEND A\n",
     "t.body:2:10: POLYGONS stands alone on its line; the polygons follow it, one a line; found '3'"),
    ("NAME=A\n1 0 0 0\nEND A\n",
     "t.body:2:1: a line of numbers must follow POINTS (points) or POLYGONS (polygons); found '1'"),
    ("NAME=A\nAXIS 1 1 2 3\nname=90\nEND A\n",
     "t.body:3:6: NAME is a keyword, so it cannot name a position; NAME= takes a name"),
    ("NAME=A\nPOINTS\n1 0 0 0 @\nEND A\n",
     "t.body:3:9: expected a point number and three coordinates; found the character '@'"),
])
def test_syntax_error_messages(text, expected):
    assert one_problem(text) == expected


def test_a_bad_section_line_does_not_hide_its_section():
    # The POINTS line is reported; its points still count, so nothing else is.
    assert problems("NAME=A\nPOINTS please\n1 0 0 0\n2 1 0 0\n3 0 1 0\nPOLYGONS\n1 2 3\nEND A\n") == [
        "t.body:2:8: POINTS stands alone on its line; the points follow it, one a line; found 'please'",
    ]


def test_format_shows_the_line_and_a_caret():
    with pytest.raises(MopErrors) as info:
        load(FLAP1 + "NAME=F2\nFATHER=FLAPP1\nEND F2\n")
    assert info.value.format() == (
        "t.body:12:8: error: unknown father 'FLAPP1'; did you mean 'FLAP1'?\n"
        "    FATHER=FLAPP1\n"
        "           ^^^^^^"
    )


def test_unreadable_file(tmp_path):
    missing = tmp_path / "missing.body"
    with pytest.raises(MopError) as info:
        Scene().load_body(missing)
    assert info.value.span is None
    assert info.value.message == f"cannot read body file '{missing}': No such file or directory"


def test_file_that_is_not_utf8(tmp_path):
    path = tmp_path / "latin1.body"
    path.write_bytes(b"NAME=A\n# caf\xe9\nEND A\n")
    with pytest.raises(MopErrors) as info:
        Scene().load_body(path)
    (error,) = info.value.errors
    assert str(error) == f"{path}:2:6: error: not UTF-8 text: byte 0xe9 cannot be decoded"


def test_a_failed_load_leaves_the_scene_unchanged():
    scene = load(FLAP1)
    scene.move("FLAP1", 1, 2, 3)
    before = (list(scene.objects), scene.translations.copy(), scene.axis_angles.copy(),
              scene.pose().points.copy())
    bad = "NAME=GOOD\nPOINTS\n1 0 0 0\nEND GOOD\nNAME=BAD\nFATHER=NOBODY\nEND BAD\n"
    with pytest.raises(MopErrors):
        scene.load_body("bad.body", bad)
    assert scene.objects == before[0]
    np.testing.assert_array_equal(scene.translations, before[1])
    np.testing.assert_array_equal(scene.axis_angles, before[2])
    np.testing.assert_array_equal(scene.pose().points, before[3])
    with pytest.raises(MopError, match="unknown object 'GOOD'"):
        scene.get("GOOD")
    # The names of the failed body are free for the next one.
    load(bad.replace("FATHER=NOBODY", "FATHER=FLAP1"), scene)
    assert [o.name for o in scene.objects] == ["FLAP1", "GOOD", "BAD"]


def test_a_polygon_of_colons_alone_is_an_error_at_its_first_colon():
    # It was a traceback from the tree's transformer: a polygon line with no point in it.
    text = "NAME=A\nPOINTS\n1 0 0 0\n2 1 0 0\n3 0 1 0\nPOLYGONS\n1 2 3\n  : :\nEND A\n"
    assert problems(text) == ["t.body:8:3: a polygon needs at least 3 distinct points; this one has 0"]


def test_a_body_parsed_before_is_not_parsed_again_small_or_large():
    # mopc run loads a body in its compile, again in its VM, and forked workers inherit the parse.
    from mop.runtime.body import PARSED_TEXT_BYTES, parse_body

    for text in (FLAP1, FLAP1 + "# " + "x" * PARSED_TEXT_BYTES + "\n"):
        first, again = parse_body(text, "t.body"), parse_body(text, "t.body")
        assert first == again and all(a is b for a, b in zip(first, again))
