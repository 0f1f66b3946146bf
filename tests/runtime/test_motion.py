"""MOTION text: parsing, every error message at its place, the canonical form,
and the user documentation kept in step with the opcode table."""

from __future__ import annotations

import math
import re
import struct
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mop.runtime.dis import canonical, disassemble, format_instruction, format_name, format_number
from mop.runtime.errors import MopError, MopErrors, Span
from mop.runtime.motion import parse_motion, parse_motion_line, read_motion_file
from mop.runtime.opcodes import (BY_MNEMONIC, DISPLAY, LOAD, MAX_PIXELS, OPCODES, POSITION, READ,
                                 ROTATE, Instruction, SourceLoc)

DOCS = Path(__file__).resolve().parents[2] / "docs"


def only(text: str) -> Instruction:
    (instruction,) = parse_motion(text, "t.motion")
    return instruction


def errors_of(text: str, file: str = "t.motion") -> list[MopError]:
    with pytest.raises(MopErrors) as info:
        parse_motion(text, file)
    return info.value.errors


def one_error(text: str) -> MopError:
    (error,) = errors_of(text)
    return error


# ------------------------------------------------------------------ reading


def test_the_seed_line_parses_with_quotes_and_commas():
    assert only('ROTATE "PALM",1,30') == Instruction(ROTATE, ("PALM", 1, 30.0))


def test_keywords_are_case_insensitive_and_names_are_not():
    instruction = only("rotate Palm 1 30")
    assert instruction.op is ROTATE and instruction.args == ("Palm", 1, 30.0)
    assert only("Shading wire").args == (2,)
    assert only("display").op is DISPLAY


def test_separators_comments_and_blank_lines():
    text = "\n  # a comment\n\nROTATE A , 1 ,30   # why not\n\tMOVE A 1,2 3\n\n"
    program = parse_motion(text, "t.motion")
    assert [i.args for i in program] == [("A", 1, 30.0), ("A", 1.0, 2.0, 3.0)]
    assert parse_motion("", "t.motion") == []
    assert parse_motion("# only a comment", "t.motion") == []


def test_crlf_line_ends():
    program = parse_motion("ROTATE A 1 30\r\nDISPLAY\r\n", "t.motion")
    assert [i.op for i in program] == [ROTATE, DISPLAY]


def test_camera_form_is_chosen_by_the_count():
    codes = [only("CAMERA " + " ".join(["1"] * 3 + ["2"] * 3 + extra)).op.code
             for extra in ([], ["40"], ["40", "0", "0", "1"])]
    assert codes == [op.code for op in BY_MNEMONIC["CAMERA"]]


def test_numbers():
    values = only("MOVE A -0 .25 +1.").args[1:] + only("MOVE A 1e-3 6.02E14 -1e+15").args[1:]
    assert values == (0.0, 0.25, 1.0, 1e-3, 6.02e14, -1e15)
    assert math.copysign(1.0, values[0]) == -1.0
    assert only("ROTATE A 2.0 30").args[1] == 2 and isinstance(only("ROTATE A 2e0 1").args[1], int)


def test_names_bare_quoted_and_unicode():
    assert only('POSITION "LEFT ARM" 2 CLOSED').args == ("LEFT ARM", 2, "CLOSED")
    assert only("WHERE Daumen_2").args == ("Daumen_2",)
    assert only("WHERE 指").args == ("指",)
    assert only('WHERE "a#b, c"').args == ("a#b, c",)
    # A keyword is still a name where a name is expected.
    assert only("ROTATE FLAT 1 30").args == ("FLAT", 1, 30.0)


def test_paths_are_stored_as_written():
    assert only('LOAD "../bodies/hand.body"') == Instruction(LOAD, ("../bodies/hand.body",))
    assert only('READ "sub dir/close.motion"') == Instruction(READ, ("sub dir/close.motion",))


def test_annotations_fill_the_origin():
    instruction = only('ROTATE A 1 30  #@ hand.mop:12:5 #@ "my film.mop":40:3 #@"c:\\x.mop":1:1 # note')
    assert instruction.origin == (SourceLoc("hand.mop", 12, 5), SourceLoc("my film.mop", 40, 3),
                                  SourceLoc("c:\\x.mop", 1, 1))
    assert only("DISPLAY #@ a.mop:1:2").origin == (SourceLoc("a.mop", 1, 2),)
    assert only("DISPLAY # #@ a.mop:1:2").origin == ()


def test_each_instruction_has_the_span_of_its_text():
    program = parse_motion("\n  ROTATE A 1 30   # c\nDISPLAY #@ f:1:1\n", "t.motion")
    assert program[0].span == Span("t.motion", 2, 3, 2, 16)
    assert program[1].span == Span("t.motion", 3, 1, 3, 8)


def test_a_minute_of_film_parses_whole():
    # Its speed is measured by benchmarks/bytecode_bench.py, not here.
    lines = []
    for frame in range(1300):
        lines += [f"ROTATE FINGER{k} {1 + k % 3} {frame * 0.37 + k:.6g}  #@ hand.mop:{10 + k}:1"
                  for k in range(9)]
        lines.append("DISPLAY")
    program = parse_motion("\n".join(lines) + "\n", "film.motion")
    assert len(program) == 13_000
    assert program[-2].args == ("FINGER8", 3, 1299 * 0.37 + 8)
    assert [str(o) for o in program[-2].origin] == ["hand.mop:18:1"]


# ------------------------------------------------------------------ errors

# (line, message, column, end column): every message the text form can give.
BAD_LINES = [
    ("ROTAT A 1 30", "unknown instruction 'ROTAT'; did you mean 'ROTATE'?", 1, 6),
    ("dissplay", "unknown instruction 'dissplay'; did you mean 'DISPLAY'?", 1, 9),
    ("XYZZY", "unknown instruction 'XYZZY'", 1, 6),
    ("ROTATE A 1", "ROTATE expects object axis number (got 2 arguments)", 1, 11),
    ("ROTATE A 1 30 40", "ROTATE expects object axis number (got 4 arguments)", 15, 17),
    ("DISPLAY 3", "DISPLAY expects no arguments (got 1 argument)", 9, 10),
    ("CAMERA 1 2 3 4 5", "CAMERA expects 6, 7 or 10 numbers (got 5 arguments)", 1, 17),
    ("CAMERA 1 2 3 4 5 6 7 8", "CAMERA expects 6, 7 or 10 numbers (got 8 arguments)", 1, 23),
    ("ROTATE A 0 30", "axis must be a whole number from 1 to 255", 10, 11),
    ("ROTATE A 256 30", "axis must be a whole number from 1 to 255", 10, 13),
    ("ROTATE A 1.5 30", "axis must be a whole number from 1 to 255", 10, 13),
    ("ROTATE A X 30", "expected an axis number, got 'X'", 10, 11),
    ("RESOLUTION 0 480", f"pixels must be a whole number from 1 to {MAX_PIXELS}", 12, 13),
    ("RESOLUTION 640 16385", f"pixels must be a whole number from 1 to {MAX_PIXELS}", 16, 21),
    ('RESOLUTION "640" 480', 'expected a whole number of pixels, got "640"', 12, 17),
    ("ROTATE A 1 PALM", "expected a number, got 'PALM'", 12, 16),
    ('MOVE A 1 "2" 3', 'expected a number, got "2"', 10, 13),
    ("ROTATE 30 1 30", "expected an object name, got '30'", 8, 10),
    ("POSITION A 1 2", "expected a named position, got '2'", 14, 15),
    ("LOAD 3", "expected a file path, got '3'", 6, 7),
    ("SHADING PHONG", "expected a shading mode (SMOOTH, FLAT or WIRE), got 'PHONG'", 9, 14),
    ('SHADING "FLAT"', 'expected a shading mode (SMOOTH, FLAT or WIRE), got "FLAT"', 9, 15),
    # The rules of check_operands.
    ("ROTATE A 1 1e999", "numbers must be finite and at most 1e15 in size", 12, 17),
    ("ROTATE A 1 -1.5e300", "numbers must be finite and at most 1e15 in size", 12, 20),
    ('ROTATE "" 1 30', "names must be non-empty and hold no quote, newline or NUL", 8, 10),
    ('WHERE "a\0b"', "names must be non-empty and hold no quote, newline or NUL", 7, 12),
    ('LOAD ""', "names must be non-empty and hold no quote, newline or NUL", 6, 8),
    # The opcode checks, on the arguments.
    ("BACKGROUND 0 0 2", "colour components must lie between 0 and 1", 12, 17),
    ("COLOR A 0.5 -0.1 0", "colour components must lie between 0 and 1", 7, 19),
    ("SHAPE A CUPPED 1.5", "a shape's weight lies between 0 (the object as its POINTS give it) and 1 (the shape "
     "itself)", 7, 19),
    ("INTENSITY -1", "the value must not be negative", 11, 13),
    ("AMBIENT -0.5", "the value must not be negative", 9, 13),
    ("LIGHT 0 0 0", "the light direction must not be zero", 7, 12),
    ("CAMERA 1 2 3 1 2 3", "the eye and the centre of interest must differ", 8, 19),
    ("CAMERA 0 0 0 1 0 0 180", "the field of view must lie strictly between 0 and 180 degrees", 8, 23),
    ("CAMERA 0 0 0 1 0 0 30 0 0 0", "the up vector must not be zero", 8, 28),
    ("CAMERA 0 0 0 1 0 0 30 2 0 0", "the up vector must not be parallel to the line of sight", 8, 28),
    ("CLIP 10 1", "CLIP needs 0 < near < far", 6, 10),
    # Syntax.
    ("30 ROTATE", "a line starts with an instruction, not '30'", 1, 3),
    ('"PALM" 1 30', 'a line starts with an instruction, not "PALM"', 1, 7),
    (", DISPLAY", "a line starts with an instruction, not ','", 1, 2),
    ("ROTATE A,,1 30", "a comma must stand between two arguments", 10, 11),
    ("ROTATE ,A 1 30", "a comma must stand between two arguments", 8, 9),
    ("ROTATE A 1 30,", "a comma must stand between two arguments", 14, 15),
    ("ROTATE A 1 30, #@ f:1:1", "a comma must stand between two arguments", 16, 24),
    ("ROTATE A 1 3O", "malformed number '3O'", 12, 14),
    ("ROTATE A 1 1.2.3", "malformed number '1.2.3'", 12, 17),
    ("ROTATE LEFT-ARM 1 30", "'LEFT-ARM' is not a bare name; write it quoted: \"LEFT-ARM\"", 8, 16),
    ("ROTATE A 1 30 @", "unexpected character '@'", 15, 16),
    ('ROTATE "PALM 1 30', "unterminated quoted name: the closing quote is missing", 8, 18),
    ("#@ f.mop:1:1", "a source-map annotation must follow an instruction on its line", 1, 13),
    ("DISPLAY #@ f.mop:1:1 2", "only source-map annotations and a comment may follow a source-map annotation",
     22, 23),
    ("DISPLAY #@ a:1:1 #@ b:2:2 x", "only source-map annotations and a comment may follow a source-map annotation",
     27, 28),
    ("DISPLAY #@ f.mop:1", "malformed source-map annotation: expected #@ file:line:col", 9, 19),
    ("DISPLAY #@ f.mop:0:1", "source-map lines and columns run from 1 to 4294967295", 9, 21),
    ("DISPLAY #@ f.mop:1:4294967296", "source-map lines and columns run from 1 to 4294967295", 9, 30),
    ('DISPLAY #@ "":1:1', "names must be non-empty and hold no quote, newline or NUL", 9, 18),
]


@pytest.mark.parametrize("line, message, col, end_col", BAD_LINES, ids=[b[0] for b in BAD_LINES])
def test_each_error_on_its_token(line, message, col, end_col):
    error = one_error(f"DISPLAY\n{line}\nDISPLAY\n")
    assert error.message == message
    assert error.span == Span("t.motion", 2, col, 2, end_col)
    assert str(error) == f"t.motion:2:{col}: error: {message}"
    pad = " " * (col - 1)
    assert error.format() == f"t.motion:2:{col}: error: {message}\n    {line}\n    {pad}{'^' * (end_col - col)}"


def test_every_opcode_check_is_reported_from_text():
    covered = set()
    for line, message, _, _ in BAD_LINES:
        word, *arguments = line.split()
        for op in BY_MNEMONIC.get(word, ()):
            if op.check and len(op.operands) == len(arguments):
                args = tuple(float(a) if k == "F" else a for k, a in zip(op.operands, arguments))
                if op.check(args) == message:
                    covered.add(op.code)
    assert covered == {op.code for op in OPCODES if op.check}


def test_every_problem_is_reported_at_once_in_order():
    text = ("ROTAT A 1 30\n"        # 1: unknown
            "ROTATE A 1,,30\n"      # 2: syntax
            "DISPLAY\n"
            "ROTATE A 0 1e999\n"    # 4: two problems on one line
            'WHERE "open\n'         # 5: syntax
            "MOVE A 1 2 3\n")
    errors = errors_of(text)
    assert [(e.span.line, e.span.col) for e in errors] == [(1, 1), (2, 12), (4, 10), (4, 12), (5, 7)]
    report = MopErrors(errors).format().splitlines()
    assert report[0] == "t.motion:1:1: error: unknown instruction 'ROTAT'; did you mean 'ROTATE'?"
    assert len(report) == 3 * len(errors)


def test_errors_format_from_the_text_not_the_disk(tmp_path):
    error = one_error("ROTATE A 0 30")
    assert error.text == "ROTATE A 0 30"
    assert error.format().splitlines()[1:] == ["    ROTATE A 0 30", "             ^"]


def test_caret_under_a_tab():
    error = one_error("\tROTATE A 0 30")
    assert error.format().splitlines()[2] == "    \t         ^"


# ------------------------------------------------------------------ teletype and files


def test_teletype_lines():
    assert parse_motion_line("") is None
    assert parse_motion_line("   # just thinking") is None
    instruction = parse_motion_line("rotate PALM 1 30\n", lineno=7)
    assert instruction == Instruction(ROTATE, ("PALM", 1, 30.0))
    assert instruction.span == Span("<teletype>", 7, 1, 7, 17)


def test_teletype_errors_point_at_the_typed_line():
    with pytest.raises(MopError) as info:
        parse_motion_line("ROTATE PALM", lineno=4)
    assert info.value.format() == ("<teletype>:4:1: error: ROTATE expects object axis number "
                                   "(got 1 argument)\n    ROTATE PALM\n    ^^^^^^^^^^^")
    with pytest.raises(MopError):
        parse_motion_line("DISPLAY\nDISPLAY")


def test_read_motion_file(tmp_path):
    path = tmp_path / "film.motion"
    path.write_text("ROTATE PALM 1 30\nDISPLAY\n", encoding="utf-8")
    program = read_motion_file(path)
    assert [i.op for i in program] == [ROTATE, DISPLAY]
    assert program[0].span.file == str(path)


def test_read_motion_file_that_is_not_utf8(tmp_path):
    path = tmp_path / "bad.motion"
    path.write_bytes(b"DISPLAY\nWHERE \"ab\xffc\"\n")
    with pytest.raises(MopError) as info:
        read_motion_file(path)
    assert info.value.message == "not UTF-8 text: byte 0xff cannot be decoded"
    assert info.value.span == Span(str(path), 2, 10, 2, 11)
    assert info.value.format().splitlines()[0] == f"{path}:2:10: error: not UTF-8 text: byte 0xff cannot be decoded"


def test_read_motion_file_that_is_missing(tmp_path):
    with pytest.raises(MopError) as info:
        read_motion_file(tmp_path / "nowhere.motion")
    assert "cannot read" in info.value.message and "nowhere.motion" in info.value.message


def test_errors_in_a_file_name_the_file(tmp_path):
    path = tmp_path / "film.motion"
    path.write_text("DISPLAY\nROTATE PALM 0 30\n", encoding="utf-8")
    with pytest.raises(MopErrors) as info:
        read_motion_file(path)
    assert str(info.value) == f"{path}:2:13: error: axis must be a whole number from 1 to 255"


# ------------------------------------------------------------------ canonical form


@pytest.mark.parametrize("value, text", [
    (30.0, "30"), (-0.0, "-0"), (0.0, "0"), (0.1, "0.1"), (-2.5, "-2.5"), (1e16, "1e+16"),
    (123456789.0, "123456789"), (1e308, "1e+308"), (5e-324, "5e-324"), (1.7976931348623157e308,
                                                                          "1.7976931348623157e+308")])
def test_format_number(value, text):
    assert format_number(value) == text


@given(st.floats(min_value=-1e15, max_value=1e15))
def test_numbers_read_back_exactly(value):
    read = only(f"ROTATE A 1 {format_number(value)}").args[2]
    assert struct.pack("<d", read) == struct.pack("<d", value)


@pytest.mark.parametrize("name, text", [
    ("PALM", "PALM"), ("_x1", "_x1"), ("指", "指"), ("LEFT ARM", '"LEFT ARM"'), ("left-arm", '"left-arm"'),
    ("1st", '"1st"'), ("display", '"display"'), ("Flat", '"Flat"'), ("ﬂat", "ﬂat"), ("#", '"#"')])
def test_format_name(name, text):
    assert format_name(name) == text


@given(st.text(st.characters(exclude_categories=("Cs",), exclude_characters='"\n\r\0'), min_size=1))
def test_names_read_back_exactly(name):
    assert only(f"WHERE {format_name(name)}").args == (name,)


def test_format_instruction():
    assert format_instruction(Instruction(ROTATE, ("PALM", 1, 30.0))) == "ROTATE PALM 1 30"
    assert format_instruction(Instruction(LOAD, ("hand.body",))) == 'LOAD "hand.body"'
    assert format_instruction(Instruction(POSITION, ("LEFT ARM", 2, "CLOSED"))) == \
        'POSITION "LEFT ARM" 2 CLOSED'
    assert format_instruction(Instruction(DISPLAY, (), (SourceLoc("a.mop", 1, 2),
                                                        SourceLoc("my film.mop", 3, 4),
                                                        SourceLoc("c:x", 5, 6)))) == \
        'DISPLAY  #@ a.mop:1:2  #@ "my film.mop":3:4  #@ "c:x":5:6'
    assert format_instruction(only("shading smooth")) == "SHADING SMOOTH"


def test_canonical():
    text = '# film\n\nrotate "PALM" , 1,30.0 #@ "hand.mop":3:1\n  Display\nRESOLUTION 640.0 4.8e2\n'
    assert canonical(text, "t.motion") == 'ROTATE PALM 1 30  #@ hand.mop:3:1\nDISPLAY\nRESOLUTION 640 480\n'
    assert canonical("", "t.motion") == ""
    assert disassemble([]) == ""


@given(st.lists(st.sampled_from(["ROTATE A 1 30", "rotate a,2,-0", 'MOVE "b c" 1e3 .5 -7',
                                 "display  #@ f.mop:2:3", "SHADING flat", "# c", "",
                                 'LOAD "x.body"', "CAMERA 1 2 3 4 5 6 7"])))
def test_canonical_is_a_fixed_point(lines):
    text = "\n".join(lines)
    once = canonical(text, "t.motion")
    assert canonical(once, "t.motion") == once


# ------------------------------------------------------------------ documentation


def opcode_rows() -> list[str]:
    rows = []
    for op in OPCODES:
        rows.append(f"| `{' '.join([op.mnemonic, *op.names])}` | {op.doc} | `0x{op.code:02x}` |")
    return rows


def test_the_user_documentation_lists_every_instruction():
    text = (DOCS / "motion.md").read_text(encoding="utf-8")
    table = [line for line in text.splitlines() if re.match(r"\| `[A-Z]+[ `]", line)]
    assert table == opcode_rows()


# ------------------------------------------------------------------ any text at all

FRAGMENTS = st.sampled_from(["ROTATE", "display", "CAMERA", "SHADING", "flat", "A", "指", "1", "30", "-0",
                             "1e999", "3O", ".", "+", ",", '"', '"A B"', "#", "#@", " #@ f.mop:1:2",
                             '#@ "a b":3:4', ":", "@", " ", "\t", "\n", "\r\n", "\u00a0", "\f", "\x0b",
                             "\0", "\ufeff"])


@settings(max_examples=1000, deadline=None)
@given(st.one_of(st.lists(FRAGMENTS, max_size=25).map("".join), st.text(max_size=40)))
def test_any_text_parses_or_reports_errors_at_their_place(text):
    try:
        program = parse_motion(text, "t.motion")
    except MopErrors as errors:
        lines = text.split("\n")
        for error in errors.errors:
            assert error.span.file == "t.motion" and 1 <= error.span.line <= len(lines)
            assert 1 <= error.span.col <= len(lines[error.span.line - 1]) + 1
            assert error.format().startswith(str(error))
    else:
        assert canonical(disassemble(program), "t.motion") == disassemble(program)


def test_a_byte_order_mark_is_skipped(tmp_path):
    path = tmp_path / "bom.motion"
    path.write_bytes("\ufeffDISPLAY\n".encode("utf-8"))
    assert read_motion_file(path) == [Instruction(DISPLAY, ())]


def test_an_unknown_space_is_named():
    error = one_error("ROTATE A 1\u00a030")
    assert error.message == "unexpected character '\\xa0' (U+00A0)"
    assert (error.span.col, error.span.end_col) == (11, 12)


@given(st.text(st.characters(exclude_categories=("Cs",), exclude_characters='"\n\r\0'), min_size=1),
       st.integers(1, 2**32 - 1), st.integers(1, 2**32 - 1))
def test_annotations_read_back_exactly(file, line, col):
    loc = SourceLoc(file, line, col)
    assert only(format_instruction(Instruction(DISPLAY, (), (loc, loc)))).origin == (loc, loc)


def test_a_bare_name_too_long_for_the_bytecode():
    error = one_error("WHERE " + "a" * 70_000)
    assert error.message == "names must be at most 65535 bytes long in UTF-8"
    assert only("WHERE " + "é" * 30_000).args == ("é" * 30_000,)
