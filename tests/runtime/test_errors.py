"""How a diagnostic reads: an error and a warning share the form
`file:line:col: severity: message` with the line and a caret, and a report
counts them the way `mopc check` ends."""

from __future__ import annotations

from mop.runtime.errors import MopError, MopErrors, MopWarning, Span, errors_of, tally, warnings_of

TEXT = 'LOAD "finger.body"\nTURN: ROTATE "F1", 1, AMOUNTT\n'


def test_a_warning_reads_as_an_error_does_with_its_own_word():
    w = MopWarning("TURN never runs", Span("prog.mop", 2, 1, 2, 5), text=TEXT)
    e = MopError("TURN never runs", Span("prog.mop", 2, 1, 2, 5), text=TEXT)
    assert w.format().splitlines() == ["prog.mop:2:1: warning: TURN never runs",
                                       '    TURN: ROTATE "F1", 1, AMOUNTT', "    ^^^^"]
    assert e.format().splitlines()[0] == "prog.mop:2:1: error: TURN never runs"
    assert e.format().splitlines()[1:] == w.format().splitlines()[1:]
    assert str(MopWarning("no place", place="prog.mop")) == "prog.mop: warning: no place"


def test_errors_and_warnings_are_told_apart_and_counted():
    found = [MopError("a"), MopWarning("b"), MopError("c")]
    assert [d.message for d in errors_of(found)] == ["a", "c"]
    assert [d.message for d in warnings_of(found)] == ["b"]
    assert tally(found) == "2 errors, 1 warning"
    assert tally([MopWarning("b")] * 2) == "2 warnings"
    assert tally([MopError("a")]) == "1 error"
    assert tally([]) == "no problems"
    assert str(MopErrors(found)) == "error: a\nwarning: b\nerror: c"
