"""MOP in words (docs/mop.md, "Statements in words"): each spelling reads
into the same statement as its classic twin, both mix in one program, bare
names are the quoted ones where the bodies know them, and mistakes in words
are reported at the word, through the real `mopc` command line."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from mop import ast
from mop.compile import analyse
from mop.format import format_program
from mop.parse import parse

BODIES = Path(__file__).parent / "golden" / "_bodies"
LOAD = 'LOAD "finger.body"\n'

# (in words, classic): the examples and one of every form.
PAIRS = [
    ("IN FRAMES 76 TO 175 WITH B ROTATE PALM 1 BY 30;", '76,175,B ROTATE "PALM",1,30'),
    ("IN FRAMES 1 TO 20 SLOWLY MOVE F1 TO CLOSED", '1, 20, SLOWIN POSITION "F1", 1, "CLOSED"'),
    ("IN FRAMES N TO N+50 ROTFIN 45, 45, 50, 60", "N,N+50 ROTFIN 45,45,50,60"),
    ("DEFINE LAB AS IN FRAMES FIRST TO FIRST+50 WITH B ROTATE PALM 1 BY 30",
     'LAB: FIRST,FIRST+50,B ROTATE "PALM",1,30'),
    ("DEFINE ROTFIN OF A, B2, C, D AS BEGIN", "ROTFIN(A, B2, C, D): BEGIN"),
    ("DEFINE B AS TABLE 0, .2, .6, 1, .6, .2, 0", "B: TABLE 0, .2, .6, 1, .6, .2, 0"),
    ("AT FRAME 10 SMOOTHLY INTENSITY 1", "10, 10, SINE INTENSITY 1"),
    ("IN FRAMES 1 TO 9 QUICKLY MOVE F3 BY 1, -2, 0.5", '1, 9, SLOWOUT MOVE "F3", 1, -2, 0.5'),
    ("IN FRAMES 1 TO 9 STEADILY MOVE F2 1 TO OPEN", '1, 9, LINEAR POSITION "F2", 1, "OPEN"'),
    ("CAMERA AT 0, -20, 5 TOWARD 0, 0, 0 FOV 40 UP 0, 0, 1", "CAMERA 0, -20, 5, 0, 0, 0, 40, 0, 0, 1"),
    ("IN FRAMES 1 TO 6 ORBIT AT 0, 20, 5 TOWARD 0, 0, 0", "1, 6 ORBIT 0, 20, 5, 0, 0, 0"),
    ("RESOLUTION 64 BY 48", "RESOLUTION 64, 48"),
    ("LIGHT FROM 1, -1, 2", "LIGHT 1, -1, 2"),
    ("CLIP 0.5 TO 100", "CLIP 0.5, 100"),
    ("COLOR PALM 0.9, 0.8, 0.7", 'COLOR "PALM", 0.9, 0.8, 0.7'),
    ("TOUCH PALM AND F3", 'TOUCH "PALM", "F3"'),
    ("SHADING FLAT", 'SHADING "FLAT"'),
    ("IN FRAMES 1 TO 9 ROTATE F1 1 BY TOGO(F1, 1, CLOSED) / 2", '1, 9 ROTATE "F1", 1, TOGO("F1", 1, "CLOSED") / 2'),
    ("IN FRAMES 1 TO 9 W F1 TO F2", '1, 9 W "F1", "F2"'),
    ("IN FRAMES 1 TO 9 FIST TO F2", '1, 9 FIST "F2"'),
]
# Enough around each line that it compiles: the rates, globals and routines it names.
CONTEXT = "\n".join([
    'N = 5',
    'B: TABLE 0, 1, 0',
    'ROTFIN(A, B2, C, D): BEGIN', 'ROTATE "PALM", 2, A', 'ROTATE "F1", 1, B2', 'END',
    'W(X, Y): TOUCH X, Y',
    'FIST(X): ROTATE X, 1, 10',
    'LAB: ROTATE "F1", 1, 1',
    '1, 200 LAB',
])


def resolved(text: str, tmp_path: Path) -> tuple:
    (tmp_path / "finger.body").write_text((BODIES / "finger.body").read_text())
    result = analyse(text, str(tmp_path / "p.mop"), base=tmp_path)
    return result, ast.without_places(result.program.items)


@pytest.mark.parametrize("words, classic", PAIRS, ids=[w for w, _ in PAIRS])
def test_words_read_as_the_classic_statement(words: str, classic: str, tmp_path: Path):
    if words.endswith("BEGIN"):
        words, classic = words + "\nROTATE PALM 2 BY A\nEND", classic + '\nROTATE "PALM", 2, A\nEND'
        context = CONTEXT.replace('ROTFIN(A, B2, C, D): BEGIN\nROTATE "PALM", 2, A\nROTATE "F1", 1, B2\nEND\n', "")
    elif words.startswith(("DEFINE LAB", "DEFINE B ")):
        context = "\n".join(line for line in CONTEXT.split("\n") if not line.startswith(words.split()[1] + ":"))
    else:
        context = CONTEXT
    a, tree_a = resolved(f"{LOAD}{context}\n{words}\n", tmp_path)
    b, tree_b = resolved(f"{LOAD}{context}\n{classic}\n", tmp_path)
    assert not a.errors, [e.format() for e in a.errors]
    assert tree_a == tree_b
    assert a.bytecode() == b.bytecode()


def test_both_spellings_mix_in_one_statement():
    one, errors = parse('76, 175, B ROTATE "PALM" 1 BY 30\nIN FRAMES 76 TO 175 WITH B ROTATE "PALM", 1, 30\n')
    assert not errors
    assert ast.without_places(one.items[0]) == ast.without_places(one.items[1])


def test_a_statement_in_words_spans_from_its_first_word():
    program, _ = parse("IN FRAMES 1 TO 20 ROTATE PALM 1 BY 30\nDEFINE B AS TABLE 0, 1\n")
    assert (program.items[0].span.col, program.items[0].span.end_col) == (1, 38)
    assert program.items[1].span.col == 1


def test_the_words_are_names_elsewhere():
    # A global called TO and a routine called BY keep working.
    program, errors = parse("TO = 3\nBY: ROTATE \"F1\", 1, TO\n1, 10 BY\n")
    assert not errors
    assert program.items[1].args[2] == ast.Var("TO", program.items[1].args[2].span)


def mopc(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mop", *args], cwd=cwd, capture_output=True, text=True)


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    shutil.copy(BODIES / "finger.body", tmp_path)
    return tmp_path


MISTAKES = [
    ("IN FRAMES 1 TO 20 ROTATE PALM 1 BI 30",
     "p.mop:2:33: error: ROTATE in words is `ROTATE object axis BY degrees`: expected the word BY here, not 'BI'; "
     "did you mean 'BY'?", "                                ^^"),
    ("IN FRAMS 1 TO 20 ROTATE F1 1 BY 30",
     "p.mop:2:4: error: a frame period in words is `IN FRAMES start TO end` or `AT FRAME n`: expected the word "
     "FRAMES here, not 'FRAMS'; did you mean 'FRAMES'?", "   ^^^^^"),
    ("IN FRAMES 1 20 ROTATE F1 1 BY 30",
     "p.mop:2:13: error: a frame period in words is `IN FRAMES start TO end`: expected the word TO here, not '20'",
     "            ^^"),
    ("DEFINE X OF A AZ ROTATE F1 1 BY A",
     "p.mop:2:15: error: DEFINE name [OF parameters] AS statement: expected the word AS here, not 'AZ'; "
     "did you mean 'AS'?", "              ^^"),
    ("ROTATE PALM 1 BY",
     "p.mop:2:17: error: ROTATE in words is `ROTATE object axis BY degrees`: the statement ends before the degrees",
     "                ^"),
    ("IN FRAMES 1 TO 20 ROTATE PALMM 1 BY 30",
     "p.mop:2:26: error: unknown object 'PALMM'; did you mean 'PALM'?", "                         ^^^^^"),
    ("IN FRAMES 1 TO 20 MOVE F1 TO OPN",
     "p.mop:2:30: error: 'F1' has no named position 'OPN' on any axis; did you mean 'OPEN'?",
     "                             ^^^"),
    ("F2 = 3\nIN FRAMES 1 TO 20 ROTATE F2 1 BY 30",
     "p.mop:3:26: error: 'F2' is both an object of the loaded bodies and a global (line 2): write the name in "
     "quotes (\"F2\") or give the variable another name", "                         ^^"),
]


@pytest.mark.parametrize("line, message, caret", MISTAKES, ids=[m[0] for m in MISTAKES])
def test_mistakes_in_words_are_reported_at_the_word(line: str, message: str, caret: str, folder: Path):
    (folder / "p.mop").write_text(LOAD + line + "\n")
    out = mopc(["check", "p.mop"], folder)
    assert out.returncode == 1
    assert "Traceback" not in out.stderr
    lines = out.stderr.split("\n")
    assert message in lines, out.stderr
    at = lines.index(message)
    assert lines[at + 1] == "    " + line.split("\n")[-1]
    assert lines[at + 2] == "    " + caret


def test_a_position_on_several_axes_needs_its_axis(folder: Path):
    body = (folder / "finger.body").read_text().replace("TURNED=90", "TURNED=90\nFLAT=0")
    (folder / "finger.body").write_text(body)
    (folder / "p.mop").write_text(LOAD + "IN FRAMES 1 TO 9 MOVE PALM TO FLAT\n")
    out = mopc(["check", "p.mop"], folder)
    assert out.returncode == 1
    assert "p.mop:2:31: error: 'FLAT' is a named position of axes 1 and 2 of 'PALM': say which " \
           "(MOVE PALM 1 TO FLAT)" in out.stderr


def test_fmt_keeps_each_statement_in_its_form_unless_told(folder: Path):
    text = LOAD + 'IN FRAMES 1 TO 9   ROTATE PALM 1 BY 30\n1,9 ROTATE "F1",1,30\n'
    (folder / "p.mop").write_text(text)
    out = mopc(["fmt", "p.mop"], folder)
    assert out.stdout == LOAD + 'IN FRAMES 1 TO 9 ROTATE PALM 1 BY 30\n1, 9 ROTATE "F1", 1, 30\n'
    out = mopc(["fmt", "--style", "natural", "p.mop"], folder)
    assert out.stdout == LOAD + "IN FRAMES 1 TO 9 ROTATE PALM 1 BY 30\nIN FRAMES 1 TO 9 ROTATE F1 1 BY 30\n"
    out = mopc(["fmt", "--style", "classic", "p.mop"], folder)
    assert out.stdout == LOAD + '1, 9 ROTATE "PALM", 1, 30\n1, 9 ROTATE "F1", 1, 30\n'


def test_words_that_would_read_back_otherwise_stay_classic(folder: Path):
    # F1 is also a parameter's name: bare, it would be the parameter. A sign after
    # a bare object would read as a subtraction.
    text = LOAD + 'W(F1): ROTATE "F1", 1, F1\n1, 9 W 3\n1, 9 COLOR "F2", -1 + 1, 0, 0\n'
    out = format_program(text, str(folder / "p.mop"), style="natural")
    assert 'DEFINE W OF F1 AS ROTATE "F1" 1 BY F1' in out
    assert 'IN FRAMES 1 TO 9 COLOR "F2", -1 + 1, 0, 0' in out or 'COLOR "F2" -1 + 1, 0, 0' not in out
    back = format_program(out, str(folder / "p.mop"), style="classic")
    assert back == format_program(text, str(folder / "p.mop"), style="classic")


def test_antialias_takes_its_switch_bare_or_quoted_and_refuses_others(tmp_path):
    body = Path(__file__).resolve().parent / "golden" / "_bodies" / "finger.body"
    words = tmp_path / "words.mop"
    words.write_text(f'LOAD "{body}"\nANTIALIAS ON\nFRAMES 2\n2, 2 ANTIALIAS OFF\n')
    quoted = tmp_path / "quoted.mop"
    quoted.write_text(f'LOAD "{body}"\nANTIALIAS "ON"\nFRAMES 2\n2, 2 ANTIALIAS "OFF"\n')
    outs = []
    for prog in (words, quoted):
        r = subprocess.run([sys.executable, "-m", "mop", "compile", str(prog), "--emit", "motion", "-o", "-"],
                           capture_output=True, text=True, cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        outs.append(r.stdout)
    assert outs[0] == outs[1] and "ANTIALIAS ON" in outs[0] and "ANTIALIAS OFF" in outs[0]
    bad = tmp_path / "bad.mop"
    bad.write_text(f'LOAD "{body}"\nANTIALIAS "MAYBE"\n')
    r = subprocess.run([sys.executable, "-m", "mop", "check", str(bad)], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 1
    assert f'{bad}:2:11: error: ANTIALIAS is "ON" or "OFF"' in r.stderr
