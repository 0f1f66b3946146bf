"""What an editor user expects beyond diagnostics, end to end through the
server as in `test_server.py`: a quick fix for every "did you mean"
diagnostic, folding of BEGIN … END, LOAD paths as links, and hovers and
definitions on the object names and named positions a program passes to its
routines."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from lsprotocol import types
from pygls.uris import from_fs_path
from pytest_lsp import LanguageClient

from .conftest import FINGER, HAND
from .test_server import change_doc, doc, folder, open_doc, pos

pytestmark = pytest.mark.asyncio(loop_scope="module")

EXAMPLES = Path(__file__).resolve().parent.parent.parent / "examples"



def apply(text: str, edits: list[types.TextEdit]) -> str:
    """The text after the edits (ASCII text: characters are UTF-16 units)."""
    lines = text.split("\n")
    offsets = [0]
    for line in lines:
        offsets.append(offsets[-1] + len(line) + 1)

    def at(p: types.Position) -> int:
        return offsets[p.line] + p.character

    unique = {(at(e.range.start), at(e.range.end)): e.new_text for e in edits}
    for (start, end), new in sorted(unique.items(), reverse=True):
        text = text[:start] + new + text[end:]
    return text


async def quick_fixes(client: LanguageClient, uri: str, d: types.Diagnostic, only=None) -> list[types.CodeAction]:
    found = await client.text_document_code_action_async(types.CodeActionParams(
        text_document=doc(uri), range=d.range, context=types.CodeActionContext(diagnostics=[d], only=only)))
    return list(found or [])


def edits_of(action: types.CodeAction, uri: str) -> list[types.TextEdit]:
    assert action.kind == types.CodeActionKind.QuickFix
    assert set(action.edit.changes) == {uri}
    return list(action.edit.changes[uri])


# ---------------------------------------------------------------- quick fixes

# Every kind of "did you mean" the checker and the scheduler give: a name
# that has no value, in a routine, a statement and a RATE; a rate; an
# instruction or label; an object and a named position, as literals, inside
# ANGLE and TOGO, and given to routines (straight, through a second routine,
# and through a global).
MISSPELT = '''\
LOAD "finger.body"
SPEED = 3
W = "CLOSEDD"
B: TABLE 0, 1, 0
ROTFIN(A, C): BEGIN
  ROTATE "F1", 1, AA + C
END
BEND(P, A): ROTATE P, 1, A
TOPOS(P, WHERE): POSITION P, 1, WHERE
ALL(WHERE): BEGIN
  TOPOS "F2", WHERE
  TOPOS "F3", WHERE
END
1, 2 ROTATE "F1", 1, SPEDE
R: RATE T * SPEDE
1, 5, BB ROTATE "F1", 1, 3
1, 5 ROTFIX 1, 2
1, 5 ROTATE "PALMM", 1, 3
1, 5 POSITION "PALM", 2, "TURNEDD"
1, 5 ROTATE "F1", 1, ANGLE("PALMM", 1)
1, 5 ROTATE "F1", 1, TOGO("PALM", 2, "TURNEDD")
1, 5 ROTATF "F1", 1, 3
1, 5 BEND "F11", 30
6, 9 TOPOS "F1", "CLOSEDD"
6, 9 ALL "CLOSEDD"
6, 9 TOPOS "F3", W
'''
FIXED = (MISSPELT.replace("AA", "A").replace("SPEDE", "SPEED").replace("BB", "B").replace("ROTFIX", "ROTFIN")
         .replace("PALMM", "PALM").replace("TURNEDD", "TURNED").replace("ROTATF", "ROTATE")
         .replace("F11", "F1").replace("CLOSEDD", "CLOSED"))


async def test_every_did_you_mean_diagnostic_has_a_quick_fix_and_taking_them_all_fixes_the_program(client):
    uri, found = await open_doc(client, folder(client) / "misspelt.mop", MISSPELT)
    suggesting = [d for d in found if "did you mean" in d.message]
    assert len(suggesting) == 15, [d.message for d in found]
    # ROTFIX is not ROTFIN, so ROTFIN never runs: a warning, which the fixes also mend.
    assert [d.message for d in found if d not in suggesting] == [
        "ROTFIN is never called, so it never runs: it is a routine because it has parameters (A, C)"]
    edits = []
    for d in suggesting:
        actions = await quick_fixes(client, uri, d)
        assert actions, d.message
        for action in actions:
            assert list(action.diagnostics) == [d]
            edits += edits_of(action, uri)
    assert apply(MISSPELT, edits) == FIXED
    assert await change_doc(client, uri, FIXED, 2) == []


async def test_the_fix_replaces_the_name_only_even_inside_a_query(client):
    text = 'LOAD "finger.body"\n1, 5 ROTATE "F1", 1, TOGO("PALM", 2, "TURNEDD")\n'
    uri, [d] = await open_doc(client, folder(client) / "togo.mop", text)
    assert d.message == "axis 2 of 'PALM' has no named position 'TURNEDD'; did you mean 'TURNED'?"
    [action] = await quick_fixes(client, uri, d)
    assert action.title == "Change 'TURNEDD' to 'TURNED'"
    assert action.is_preferred
    [edit] = edits_of(action, uri)
    start = text.split("\n")[1].index("TURNEDD")
    assert edit.range == types.Range(start=types.Position(line=1, character=start),
                                     end=types.Position(line=1, character=start + 7))
    assert edit.new_text == "TURNED"


async def test_a_value_given_by_calls_is_fixed_at_the_call_the_diagnostic_names(client):
    text = ('LOAD "finger.body"\nBEND(P, A): ROTATE P, 1, A\n'
            '1, 5 BEND "F11", 30\n6, 9 BEND "F22", 30\n')
    uri, found = await open_doc(client, folder(client) / "calls.mop", text)
    by_message = {d.message: d for d in found}
    d = by_message["unknown object 'F22'; did you mean 'F2'? (in BEND called at line 4)"]
    assert d.range.start.line == 1  # where BEND uses it
    [action] = await quick_fixes(client, uri, d)
    assert action.title == "Change 'F22' to 'F2' at line 4"
    [edit] = edits_of(action, uri)
    assert (edit.range.start, edit.new_text) == (types.Position(line=3, character=11), "F2")


async def test_a_client_that_drops_the_data_still_gets_the_fix(client):
    text = 'LOAD "finger.body"\n1, 5 ROTATE "PALMM", 1, 3\n'
    uri, [d] = await open_doc(client, folder(client) / "nodata.mop", text)
    assert d.data is not None
    bare = types.Diagnostic(range=d.range, message=d.message, severity=d.severity, source=d.source)
    [action] = await quick_fixes(client, uri, bare)
    assert edits_of(action, uri)[0].new_text == "PALM"


async def test_no_quick_fix_without_a_suggestion_nor_when_other_kinds_are_asked_for(client):
    text = 'LOAD "finger.body"\n1, 5 ROTATE "PALMM", 1, 3\n1, 5 ROTATE "XYZ", 1, 3\n'
    uri, found = await open_doc(client, folder(client) / "none.mop", text)
    by_line = {d.range.start.line: d for d in found}
    assert "did you mean" not in by_line[2].message
    assert await quick_fixes(client, uri, by_line[2]) == []
    assert await quick_fixes(client, uri, by_line[1], only=[types.CodeActionKind.Refactor]) == []
    assert len(await quick_fixes(client, uri, by_line[1], only=[types.CodeActionKind.QuickFix])) == 1


async def test_a_body_file_gets_quick_fixes_too(client):
    path = folder(client) / "finger.body"
    text = FINGER.read_text(encoding="utf-8").replace("FATHER=F1\n", "FATHER=F11\n").replace("POINTS\n", "POINT\n", 1)
    uri, found = await open_doc(client, path, text, language="mop-body")
    suggesting = [d for d in found if "did you mean" in d.message]
    assert [d.message for d in suggesting] == ["unknown keyword 'POINT'; did you mean 'POINTS'?"]
    [action] = await quick_fixes(client, uri, suggesting[0])
    fixed = apply(text, edits_of(action, uri))
    found = await change_doc(client, uri, fixed, 2)
    assert [d.message for d in found] == ["unknown father 'F11'; did you mean 'F1'?"]
    [action] = await quick_fixes(client, uri, found[0])
    assert apply(fixed, edits_of(action, uri)) == FINGER.read_text(encoding="utf-8")


# ---------------------------------------------------------------- folding

async def test_begin_end_groups_and_comment_runs_fold_leaving_end_in_sight(client):
    text = ("# the hand\n# closes\nLOAD \"finger.body\"\n" + HAND.split("\n", 1)[1]
            + "OUTER: BEGIN\n  INNER: BEGIN\n    1, 2 ROTATE \"F1\", 1, 3\n    3, 4 ROTATE \"F1\", 1, 3\n"
              "  END\n  5, 6 ROTATE \"F2\", 1, 3\nEND\n")
    uri, found = await open_doc(client, folder(client) / "fold.mop", text)
    assert found == []
    folds = await client.text_document_folding_range_async(types.FoldingRangeParams(text_document=doc(uri)))
    rows = text.split("\n")
    got = [(f.start_line, f.end_line, f.kind) for f in folds]
    rotfin, outer, inner = (rows.index(r) for r in ("ROTFIN(A, C): BEGIN", "OUTER: BEGIN", "  INNER: BEGIN"))
    assert got == [(0, 1, types.FoldingRangeKind.Comment), (rotfin, rotfin + 2, None),
                   (outer, outer + 5, None), (inner, inner + 2, None)]
    assert rows[rotfin + 3] == rows[outer + 6] == "END" and rows[inner + 3] == "  END"


async def test_a_body_folds_by_object_and_by_block(client):
    path = folder(client) / "finger.body"
    text = FINGER.read_text(encoding="utf-8")
    uri, _ = await open_doc(client, path, text, language="mop-body")
    folds = await client.text_document_folding_range_async(types.FoldingRangeParams(text_document=doc(uri)))
    rows = text.split("\n")
    palm = [(f.start_line, f.end_line) for f in folds if f.start_line == rows.index("NAME=PALM")]
    assert palm == [(rows.index("NAME=PALM"), rows.index("END PALM") - 1)]
    points = rows.index("POINTS")
    assert (points, points + 5) in [(f.start_line, f.end_line) for f in folds]
    assert folds[0].kind == types.FoldingRangeKind.Comment and (folds[0].start_line, folds[0].end_line) == (0, 2)


# ---------------------------------------------------------------- LOAD paths

async def test_a_load_path_is_a_link_with_a_definition_and_a_hover(client):
    where = folder(client)
    uri, _ = await open_doc(client, where / "hand.mop", HAND)
    body = from_fs_path(str((where / "finger.body").resolve()))
    [link] = await client.text_document_document_link_async(types.DocumentLinkParams(text_document=doc(uri)))
    assert link.target == body
    assert link.range == types.Range(start=types.Position(line=0, character=6),
                                     end=types.Position(line=0, character=17))
    [loc] = await client.text_document_definition_async(types.DefinitionParams(
        text_document=doc(uri), position=pos(HAND, "finger.body", 3)))
    assert loc.uri == body and loc.range.start == types.Position(line=0, character=0)
    h = await client.text_document_hover_async(types.HoverParams(text_document=doc(uri),
                                                                  position=pos(HAND, "finger.body")))
    assert h.contents.value.startswith("**finger.body** — body file (")
    assert h.contents.value.endswith("4 objects: PALM, F1, F2, F3")


async def test_a_missing_body_is_no_link(client):
    text = 'LOAD "nowhere.body"\n'
    uri, found = await open_doc(client, folder(client) / "missing.mop", text)
    assert found
    links = await client.text_document_document_link_async(types.DocumentLinkParams(text_document=doc(uri)))
    assert list(links) == []
    h = await client.text_document_hover_async(types.HoverParams(text_document=doc(uri), position=pos(text, "nowhere")))
    assert h.contents.value.startswith("**nowhere.body** — body file, not found")


# ---------------------------------------------------------------- names given to routines

async def test_an_object_given_to_a_routine_has_its_hover_and_definition(client):
    where = folder(client)
    for name in ("hand-minute.mop", "hand.body"):
        shutil.copy(EXAMPLES / name, where / name)
    text = (where / "hand-minute.mop").read_text(encoding="utf-8")
    uri, found = await open_doc(client, where / "hand-minute.mop", text)
    assert found == []
    at = pos(text, 'BEND "INDEX1"', 6)
    h = await client.text_document_hover_async(types.HoverParams(text_document=doc(uri), position=at))
    assert h is not None
    assert h.contents.value.startswith("**INDEX1** — object (hand.body, line ")
    assert "father: PALM" in h.contents.value
    assert h.range == types.Range(start=types.Position(line=at.line, character=at.character - 1),
                                  end=types.Position(line=at.line, character=at.character + 7))
    [loc] = await client.text_document_definition_async(types.DefinitionParams(text_document=doc(uri), position=at))
    body_rows = (where / "hand.body").read_text(encoding="utf-8").split("\n")
    assert loc.uri == from_fs_path(str((where / "hand.body").resolve()))
    assert body_rows[loc.range.start.line] == "NAME=INDEX1"


async def test_a_named_position_given_through_two_routines_is_known(client):
    text = ('LOAD "finger.body"\n'
            'TOPOS(P, WHERE): POSITION P, 1, WHERE\n'
            'ALL(WHERE): BEGIN\n  TOPOS "F2", WHERE\nEND\n'
            '1, 5 TOPOS "F3", "CLOSED"\n'
            '6, 9 ALL "CLOSED"\n')
    where = folder(client)
    uri, found = await open_doc(client, where / "positions.mop", text)
    assert found == []
    body_rows = (where / "finger.body").read_text(encoding="utf-8").split("\n")
    for needle, want, obj in (('"F3", "CLOSED"', "**CLOSED** = 80° — named position of F3 axis 1", "NAME=F3"),
                              ('ALL "CLOSED"', "**CLOSED** = 100° — named position of F2 axis 1", "NAME=F2")):
        at = pos(text, needle, len(needle) - 3)
        h = await client.text_document_hover_async(types.HoverParams(text_document=doc(uri), position=at))
        assert h.contents.value == want
        [loc] = await client.text_document_definition_async(types.DefinitionParams(text_document=doc(uri),
                                                                                   position=at))
        line = loc.range.start.line
        assert body_rows[line].startswith("CLOSED=") and body_rows.index(obj) < line
    at = pos(text, '"F3"', 1)
    h = await client.text_document_hover_async(types.HoverParams(text_document=doc(uri), position=at))
    assert h.contents.value.startswith("**F3** — object (finger.body, line ")


async def test_references_of_an_object_include_the_calls_that_pass_it(client):
    text = 'LOAD "finger.body"\nBEND(P, A): ROTATE P, 1, A\n1, 5 BEND "F2", 30\n6, 9 ROTATE "F2", 1, 5\n'
    uri, _ = await open_doc(client, folder(client) / "refs.mop", text)
    found = await client.text_document_references_async(types.ReferenceParams(
        text_document=doc(uri), position=pos(text, '"F2"', 1), context=types.ReferenceContext(include_declaration=False)))
    assert sorted((r.range.start.line, r.range.start.character) for r in found) == [(2, 10), (3, 12)]
