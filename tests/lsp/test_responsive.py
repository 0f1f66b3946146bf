"""The language server answers while it analyses (docs/limits.md, "The
language server"): a long parse publishes the diagnostics of the lines it
has read and answers hovers about them; a hover asked while an edit is
analysed is answered from the analysis before; and the second round says
when the check for objects passing into each other stopped at its limit.

The server is the real one over stdio, started with a few of its internals
set for the test, as the other tests lower a limit: the check's limit of
pair-frames is 30, and a unit of the parse that holds `# HOLD UNTIL NAME`
waits until the test makes the file NAME (the analysis is caught in the
middle, whatever the machine's speed), while one that holds `# EVERY UNIT`
shows its progress after every unit. Nothing here is timed."""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import pytest
import pytest_lsp
from lsprotocol import types
from pygls.uris import from_fs_path
from pytest_lsp import ClientServerConfig, LanguageClient, client_capabilities

from ..test_contacts import A_BOX, B_BOX, C_IN_B
from .test_server import folder, hover_text, of_whole_text, wait_until

pytestmark = pytest.mark.asyncio(loop_scope="module")

GATES = Path(tempfile.mkdtemp(prefix="mop-lsp-gates-"))

SERVER = f"""
import os, re, time
import mop.lsp.incremental as incremental
import mop.runtime.contacts as contacts
from mop.lsp.server import main

contacts.MAX_PAIR_FRAMES = 30
Parser = incremental.Parser
parse_unit, show_progress, parse = Parser._parse_unit, Parser._show_progress, Parser.parse

def held(self, text, file):
    gate = re.search(r"# HOLD UNTIL (\\w+)", text)
    while gate and not os.path.exists(os.path.join({str(GATES)!r}, gate[1])) and not (self._stop and self._stop()):
        time.sleep(0.01)
    return parse_unit(self, text, file)

def shown(self, units, lines):
    show_progress(self, units, lines)
    if self.every_unit:
        self._progress_at = 0.0

def parsed(self, text, file, stop=None, progress=None):
    self.every_unit = "# EVERY UNIT" in text
    incremental.PROGRESS_SECONDS = 0.0 if self.every_unit else 0.25
    return parse(self, text, file, stop, progress)

Parser._parse_unit, Parser._show_progress, Parser.parse = held, shown, parsed
main()
"""


@pytest_lsp.fixture(scope="module", config=ClientServerConfig(server_command=[sys.executable, "-c", SERVER]))
async def client(lsp_client: LanguageClient, request):
    root = request.getfixturevalue("tmp_path_factory").mktemp("workspace").resolve()
    lsp_client.root = root
    await lsp_client.initialize_session(types.InitializeParams(
        capabilities=client_capabilities("visual-studio-code"), root_uri=from_fs_path(str(root))))
    yield
    await lsp_client.shutdown_session()


def program(held: str | None = None) -> str:
    """A correct program of 60 lines, with a syntax error on line 4; `held`
    puts a gate on line 30 and an unknown object on line 50."""
    lines = ['LOAD "finger.body"', "# EVERY UNIT", '1, 20 ROTATE "F1", 1, 30', "1, 5 ROTATE )"]
    lines += [f'{k}, {k + 10} ROTATE "F{k % 3 + 1}", 1, {k}' for k in range(5, 61)]
    if held is not None:
        lines[29] = f"# HOLD UNTIL {held}"
        lines[49] = '1, 5 ROTATE "THUMB", 1, 5'
    return "\n".join(lines) + "\n"


async def latest(client: LanguageClient, uri: str, ready) -> list[types.Diagnostic]:
    """The document's diagnostics once the latest published satisfy `ready`
    (read from the client's record: several may come in one read)."""
    await wait_until(client, lambda: uri in client.diagnostics and ready(client.diagnostics[uri]))
    return list(client.diagnostics[uri])


async def whole_analysis(client: LanguageClient, uri: str) -> None:
    """Once this returns, the analysis of the document's text is whole (its
    diagnostics go out before the rest of it is made): the outline waits for it."""
    await client.text_document_document_symbol_async(types.DocumentSymbolParams(
        text_document=types.TextDocumentIdentifier(uri=uri)))


async def opened_whole(client: LanguageClient, name: str) -> tuple[str, str]:
    """The test program (no line held) opened as `name`, once its analysis is
    whole: its one diagnostic, on line 4, is of the whole text."""
    text = program().replace("# EVERY UNIT", "# a comment")
    uri = from_fs_path(str(folder(client) / name))
    client.text_document_did_open(types.DidOpenTextDocumentParams(
        text_document=types.TextDocumentItem(uri=uri, language_id="mop", version=1, text=text)))
    assert [d.range.start.line for d in await latest(client, uri, of_whole_text)] == [3]
    await whole_analysis(client, uri)
    return uri, text


def says(needle: str):
    return lambda found: any(needle in d.message for d in found)


async def test_a_long_parse_publishes_the_lines_read_so_far_and_answers_about_them(client):
    text = program(held="opened")
    uri = from_fs_path(str(folder(client) / "long.mop"))
    client.text_document_did_open(types.DidOpenTextDocumentParams(
        text_document=types.TextDocumentItem(uri=uri, language_id="mop", version=1, text=text)))
    # The parse waits at line 30: it has shown the 29 lines before.
    found = await latest(client, uri, says("checked up to line 29 of"))
    by_line = {d.range.start.line: d for d in found}
    assert set(by_line) == {0, 3}
    assert by_line[0].severity == types.DiagnosticSeverity.Warning
    assert by_line[0].message == ("this program is still being read in the editor: its statements are checked "
                                  "up to line 29 of 61 so far, and the rest follow")
    assert by_line[3].severity == types.DiagnosticSeverity.Error and "unexpected" in by_line[3].message
    # A hover on a line read so far is answered now, and says what is not known yet.
    said = await hover_text(client, uri, text, "ROTATE", 2)
    assert said.startswith("**ROTATE ") and "still being read in the editor (line 29 of 61 so far)" in said
    (GATES / "opened").touch()
    # Then the whole text: the note is gone, and the names are checked (an unknown object on line 50).
    found = await latest(client, uri, of_whole_text)
    assert [d.range.start.line for d in found] == [3, 49]
    assert "THUMB" in found[1].message
    assert "frames 1–20" in await hover_text(client, uri, text, "ROTATE", 2)


async def test_a_hover_asked_while_an_edit_is_analysed_is_answered_from_the_analysis_before(client):
    uri, text = await opened_whole(client, "edit.mop")
    # An edit that keeps the line count: the angle on line 3 is left alone, line 50 names an unknown object.
    edited = program(held="edited").replace("# EVERY UNIT", "# a comment")
    client.text_document_did_change(types.DidChangeTextDocumentParams(
        text_document=types.VersionedTextDocumentIdentifier(uri=uri, version=2),
        content_changes=[types.TextDocumentContentChangeWholeDocument(text=edited)]))
    # The analysis of the edit waits at line 30; the hover on line 3 is answered from the one before.
    said = await hover_text(client, uri, edited, "ROTATE", 2)
    assert "frames 1–20" in said and "ROTATE F1 axis 1 by 30" in said
    (GATES / "edited").touch()
    found = await latest(client, uri, says("THUMB"))
    assert [d.range.start.line for d in found] == [3, 49]


async def test_the_second_round_says_where_the_check_for_objects_passing_into_each_other_stopped(client):
    where = folder(client)
    (where / "b.body").write_text(A_BOX + B_BOX + C_IN_B, encoding="utf-8")
    text = 'LOAD "b.body"\nFRAMES 15\n'
    uri = from_fs_path(str(where / "boxes.mop"))
    client.text_document_did_open(types.DidOpenTextDocumentParams(
        text_document=types.TextDocumentItem(uri=uri, language_id="mop", version=1, text=text)))
    # The first round has no conflicts; the second (once the typing stops) has three pairs and the limit.
    found = await latest(client, uri, says("not looked for"))
    [skipped] = [d for d in found if "not looked for" in d.message]
    assert skipped.severity == types.DiagnosticSeverity.Warning
    assert (skipped.range.start.line, skipped.range.start.character) == (0, 0)
    assert skipped.message == (
        "objects passing into each other were not looked for on frames 11–15: by then the check had looked at "
        "pairs of objects close enough to meet on 30 frames (a pair on a frame counts once), and it looks at no "
        "more than 30 (docs/limits.md)")
    passing = [d for d in found if "passes into" in d.message]
    assert len(passing) == 3 and all("frames 1–10" in d.message for d in passing), found


async def test_a_hover_below_new_lines_is_answered_from_the_analysis_before_at_the_moved_place(client):
    uri, text = await opened_whole(client, "moved.mop")
    # Two lines typed at the top, the first of which holds the analysis of the new text.
    edited = "# HOLD UNTIL moved\n\n" + text
    client.text_document_did_change(types.DidChangeTextDocumentParams(
        text_document=types.VersionedTextDocumentIdentifier(uri=uri, version=2),
        content_changes=[types.TextDocumentContentChangeWholeDocument(text=edited)]))
    at = types.Position(line=4, character=edited.split("\n")[4].index("ROTATE") + 2)  # line 3 before
    found = await client.text_document_hover_async(types.HoverParams(
        text_document=types.TextDocumentIdentifier(uri=uri), position=at))
    assert "frames 1–20" in found.contents.value
    assert (found.range.start.line, found.range.end.line) == (4, 4)
    assert found.range.start.character == edited.split("\n")[4].index("ROTATE")
    (GATES / "moved").touch()
    found = await latest(client, uri, lambda found: [d.range.start.line for d in found] == [5])
    assert found[0].severity == types.DiagnosticSeverity.Error
