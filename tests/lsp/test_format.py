"""The canonical formatter (`mop.format`, `mopc fmt`, the server's
formatting): idempotent, and never a change to the compiled film."""

from __future__ import annotations

from pathlib import Path

import pytest

from mop.compile import analyse
from mop.format import format_program, is_formatted
from mop.runtime.dis import disassemble
from mop.runtime.errors import MopErrors

from ..conftest import run_mopc
from .conftest import PROGRAMS

CLEAN = [p for p in PROGRAMS if not analyse(p.read_text(encoding="utf-8"), "prog.mop", p.parent).errors]


def test_there_are_clean_golden_programs():
    assert len(CLEAN) >= 20


@pytest.mark.parametrize("case", CLEAN, ids=[p.parent.name for p in CLEAN])
def test_formatting_is_idempotent_and_keeps_the_film(case: Path):
    text = case.read_text(encoding="utf-8")
    once = format_program(text, "prog.mop")
    assert format_program(once, "prog.mop") == once
    before = analyse(text, "prog.mop", case.parent)
    after = analyse(once, "prog.mop", case.parent)
    assert after.errors == []
    assert disassemble(after.instructions()) == disassemble(before.instructions())


MESSY = '''\
# header comment

load "finger.body"   # the hand
b: table 0,.2 , 1e-1,
   1   # continued
n=(2+3)*4;m = -2^2 ; k = (-2)^2^3 - (1-2) - -3
fan: 1,40,SINE begin # the group
      rotate "F1",1,sin(PI/2)*60


  10,40 rotate "F2",1,60;   rotate "F3", 1, (60)
   # before end
end   # done
CURL(A,B):BEGIN
rotate "F1",1,a+b*(a-b)/(2^a)
END
1, n CURL 3, 4


# tail
'''

CANONICAL = '''\
# header comment

LOAD "finger.body"  # the hand
b: TABLE 0, .2, 1e-1, 1  # continued
n = (2 + 3) * 4
m = -2^2
k = (-2)^2^3 - (1 - 2) - -3
fan: 1, 40, SINE BEGIN  # the group
  ROTATE "F1", 1, SIN(PI / 2) * 60

  10, 40 ROTATE "F2", 1, 60
  ROTATE "F3", 1, 60
  # before end
END  # done
CURL(A, B): BEGIN
  ROTATE "F1", 1, a + b * (a - b) / 2^a
END
1, n CURL 3, 4

# tail
'''


def test_the_canonical_layout():
    assert format_program(MESSY) == CANONICAL
    assert is_formatted(CANONICAL)


def test_expressions_keep_their_tree():
    from mop.parse import parse

    for expr in ("-2^2", "(-2)^2", "2^-x", "2^3^4", "(2^3)^4", "a - (b - c)", "a - b - c", "a / (b * c)",
                 "-(a + b)", "+a", "MAX(1, 2, a * 3)", "--a"):
        text = f"X = {expr}\n"
        formatted = format_program(text)
        assert parse(formatted)[0].items[0].value.__class__ is parse(text)[0].items[0].value.__class__
        assert _tree(parse(formatted)[0].items[0].value) == _tree(parse(text)[0].items[0].value), expr


def _tree(e):
    """An expression without its places."""
    fields = {k: getattr(e, k) for k in e.__slots__ if k not in ("span", "name_span")}
    return (type(e).__name__, tuple((k, _tree(v) if hasattr(v, "span") else
                                     tuple(_tree(a) for a in v) if isinstance(v, tuple) else v)
                                    for k, v in fields.items()))


def test_a_program_with_syntax_errors_is_not_formatted():
    with pytest.raises(MopErrors) as err:
        format_program('1, 2 ROTATE "F1", 1 30\n', "p.mop")
    assert "expected ','" in str(err.value)


def test_mopc_fmt(tmp_path: Path):
    prog = tmp_path / "p.mop"
    prog.write_text(MESSY, encoding="utf-8")
    r = run_mopc("fmt", prog)
    assert r.returncode == 0 and r.stdout == CANONICAL
    r = run_mopc("fmt", "--check", prog)
    assert r.returncode == 1 and "not formatted" in r.stderr
    r = run_mopc("fmt", "-i", prog)
    assert r.returncode == 0 and r.stdout == ""
    assert prog.read_text(encoding="utf-8") == CANONICAL
    assert run_mopc("fmt", "--check", prog).returncode == 0


def test_mopc_fmt_refuses_a_broken_program(tmp_path: Path):
    prog = tmp_path / "p.mop"
    prog.write_text("1, 2 ROTATE (\n", encoding="utf-8")
    r = run_mopc("fmt", "-i", prog)
    assert r.returncode == 1
    assert "p.mop:1:14: error: the statement ends too soon" in r.stderr
    assert prog.read_text(encoding="utf-8") == "1, 2 ROTATE (\n"
