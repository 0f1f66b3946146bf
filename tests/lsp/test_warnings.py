"""Warnings in the editor, end to end as in `test_server.py`: the server
publishes a warning of the compiler's with the Warning severity beside the
errors, and a warning's "did you mean" has its quick fix as an error's does."""

from __future__ import annotations


import pytest
from lsprotocol import types

from .test_editing import apply, edits_of, quick_fixes
from .test_server import change_doc, folder, open_doc

pytestmark = pytest.mark.asyncio(loop_scope="module")



TYPO = '''\
LOAD "finger.body"
AMOUNT = 30
TURN: 1, 10 ROTATE "F1", 1, AMOUNTT
1, 4 ROTATE "F9", 1, 5
'''


async def test_a_warning_is_published_as_a_warning_and_its_suggestion_is_a_quick_fix(client):
    uri, found = await open_doc(client, folder(client) / "typo.mop", TYPO)
    by_line = {d.range.start.line: d for d in found}
    assert set(by_line) == {2, 3}
    warning, error = by_line[2], by_line[3]
    assert warning.severity == types.DiagnosticSeverity.Warning and error.severity == types.DiagnosticSeverity.Error
    assert warning.message == ("TURN is never called, so it never runs: it is a routine because no global "
                               "binds 'AMOUNTT'; did you mean 'AMOUNT'?")
    assert warning.range == types.Range(start=types.Position(line=2, character=28),
                                        end=types.Position(line=2, character=35))
    (fix,) = await quick_fixes(client, uri, warning)
    assert fix.title == "Change 'AMOUNTT' to 'AMOUNT'"
    fixed = apply(TYPO, edits_of(fix, uri))
    assert fixed.splitlines()[2] == 'TURN: 1, 10 ROTATE "F1", 1, AMOUNT'
    found = await change_doc(client, uri, fixed.replace('"F9"', '"F1"'), 2)
    assert found == []
