"""Retiming rewrites the characters of one period and nothing else; undo puts
the bytes back; a file changed since it was read is never written."""

from __future__ import annotations

import pytest

from mop.parse import parse
from mop.runtime.errors import MopError
from mop.studio.retime import Changed, Retimer, digest, retimed, why_fixed

TEXT = ('# a comment\r\nLOAD "hand.body"\r\n   169,312, B   ROTATE "PALM", 1, 180   # turn ✋\r\n'
        'N = 3\r\nN, N + 50 ROTATE "PALM", 2, 5\r\n')


def statement(text: str, line: int):
    program, errors = parse(text, "p.mop")
    return next(i for i in program.items if i.span.line == line)


def test_only_the_period_characters_change():
    st = statement(TEXT, 3)
    assert why_fixed(st) is None
    out = retimed(TEXT, st.period, 9, 1200)
    assert out == TEXT.replace("169,312, B", "9,1200, B")


def test_an_expression_period_says_why_it_cannot_be_dragged():
    assert why_fixed(statement(TEXT, 5)) == "its period is an expression, not frame numbers: edit it in the program"
    assert why_fixed(statement(TEXT, 2)).startswith("it has no frame period")


def test_a_period_must_run_forward_from_frame_1():
    with pytest.raises(MopError):
        retimed(TEXT, statement(TEXT, 3).period, 0, 10)
    with pytest.raises(MopError):
        retimed(TEXT, statement(TEXT, 3).period, 20, 10)


def test_retime_and_undo_step_by_step_byte_for_byte(tmp_path):
    path = tmp_path / "p.mop"
    original = b"\xef\xbb\xbf" + TEXT.encode()
    path.write_bytes(original)
    path.chmod(0o640)
    r = Retimer(path)
    st = statement(TEXT, 3)
    once = r.retime(digest(original), st.period, 170, 312)
    assert path.read_bytes() == once == original.replace(b"169,312", b"170,312")
    twice = r.retime(digest(once), statement(once.decode()[1:], 3).period, 170, 400)
    assert path.read_bytes() == original.replace(b"169,312", b"170,400")
    assert (path.stat().st_mode & 0o777) == 0o640
    assert r.undo_last(digest(twice)) == once and path.read_bytes() == once
    assert r.undo_last(digest(once)) == original and path.read_bytes() == original
    with pytest.raises(MopError, match="nothing to undo"):
        r.undo_last(digest(original))


def test_a_file_changed_since_it_was_read_is_not_written(tmp_path):
    path = tmp_path / "p.mop"
    path.write_bytes(TEXT.encode())
    seen = digest(path.read_bytes())
    path.write_bytes(TEXT.encode() + b"# another editor saved\n")
    with pytest.raises(Changed, match="has changed since the page read it"):
        Retimer(path).retime(seen, statement(TEXT, 3).period, 1, 2)
    assert path.read_bytes() == TEXT.encode() + b"# another editor saved\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.mop"]
