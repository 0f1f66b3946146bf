"""The language server end to end: `python -m mop.lsp` over stdio, driven by
pytest-lsp as an editor would. Each test has a folder of its own (its own
copy of the test body), and waits on the server's notifications — never on a
clock."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest
from lsprotocol import types
from pygls.exceptions import JsonRpcException
from pygls.uris import from_fs_path
from pytest_lsp import LanguageClient

from mop.lsp.tokens import TOKEN_TYPES

from .conftest import FINGER, HAND, place
from .waiting import next_published, of_whole_text

pytestmark = pytest.mark.asyncio(loop_scope="module")



_folders = iter(range(1_000_000))


def folder(client: LanguageClient) -> Path:
    """A fresh folder holding finger.body."""
    path = client.root / f"case{next(_folders)}"
    path.mkdir()
    shutil.copy(FINGER, path / "finger.body")
    return path


async def diagnostics_for(client: LanguageClient, uri: str, version: int | None = None) -> list[types.Diagnostic]:
    """The next diagnostics of the whole text published for a document the
    test just opened or changed (the server publishes a document's own
    before any other). Called at once after the open or the change."""
    params = await next_published(client, lambda p: p.uri == uri and (version is None or p.version == version)
                                  and of_whole_text(p.diagnostics))
    return list(params.diagnostics)


async def wait_until(client: LanguageClient, ready) -> None:
    """Wait for notifications until `ready()`: the client's record of
    diagnostics holds every notification handled so far, however many came
    in one read."""
    while not ready():
        await client.wait_for_notification(types.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)


async def open_doc(client: LanguageClient, path: Path, text: str, language: str = "mop"):
    uri = from_fs_path(str(path))
    client.text_document_did_open(types.DidOpenTextDocumentParams(
        text_document=types.TextDocumentItem(uri=uri, language_id=language, version=1, text=text)))
    return uri, await diagnostics_for(client, uri)


async def change_doc(client: LanguageClient, uri: str, text: str, version: int) -> list[types.Diagnostic]:
    client.text_document_did_change(types.DidChangeTextDocumentParams(
        text_document=types.VersionedTextDocumentIdentifier(uri=uri, version=version),
        content_changes=[types.TextDocumentContentChangeWholeDocument(text=text)]))
    return await diagnostics_for(client, uri, version)


def pos(text: str, needle: str, offset: int = 0, nth: int = 0) -> types.Position:
    line, col = place(text, needle, offset, nth)
    return types.Position(line=line - 1, character=col - 1)


def doc(uri: str) -> types.TextDocumentIdentifier:
    return types.TextDocumentIdentifier(uri=uri)


async def hover_text(client, uri, text, needle, offset=0, nth=0) -> str:
    h = await client.text_document_hover_async(types.HoverParams(text_document=doc(uri),
                                                                  position=pos(text, needle, offset, nth)))
    assert h is not None, needle
    return h.contents.value


# ---------------------------------------------------------------- diagnostics

async def test_a_good_program_has_no_diagnostics(client):
    _, found = await open_doc(client, folder(client) / "hand.mop", HAND)
    assert found == []


async def test_diagnostics_of_every_broken_statement_with_ranges(client):
    text = ('LOAD "finger.body"\n'
            '1, 2 ROTATE "F1", 1 30\n'
            '1, 2 ROTATE "F1", 1, 10\n'
            '1, 2 ROTATE "F9", 1, 10\n'
            '1, 2 ROTFIM 1\n')
    _, found = await open_doc(client, folder(client) / "broken.mop", text)
    by_line = {d.range.start.line: d for d in found}
    assert set(by_line) == {1, 3, 4}
    assert "expected ','" in by_line[1].message
    assert by_line[1].range == types.Range(start=types.Position(line=1, character=20),
                                           end=types.Position(line=1, character=22))
    assert "unknown object 'F9'" in by_line[3].message
    assert "undefined instruction or label 'ROTFIM'" in by_line[4].message
    assert all(d.severity == types.DiagnosticSeverity.Error and d.source == "mop" for d in found)


async def test_diagnostics_follow_changes(client):
    uri, found = await open_doc(client, folder(client) / "edit.mop", HAND)
    assert found == []
    broken = HAND.replace('ROTATE "PALM", 1, 30', 'ROTATE "PALM", 1')
    found = await change_doc(client, uri, broken, 2)
    assert len(found) == 1 and "ROTATE takes 3 arguments" in found[0].message
    assert found[0].range.start.line == 3
    assert await change_doc(client, uri, HAND, 3) == []


async def test_errors_in_a_loaded_body_are_published_for_the_body(client):
    where = folder(client)
    bad = FINGER.read_text(encoding="utf-8").replace("FATHER=F1", "FATHER=F7")
    (where / "bad.body").write_text(bad, encoding="utf-8")
    body_uri = from_fs_path(str(where / "bad.body"))
    text = 'LOAD "bad.body"\n1, 2 ROTATE "F1", 1, 10\n'
    uri = from_fs_path(str(where / "loads.mop"))
    client.text_document_did_open(types.DidOpenTextDocumentParams(
        text_document=types.TextDocumentItem(uri=uri, language_id="mop", version=1, text=text)))
    await wait_until(client, lambda: client.diagnostics.get(body_uri))
    found = client.diagnostics[body_uri]
    assert len(found) == 1 and "F7" in found[0].message
    line = bad.split("\n").index("FATHER=F7")
    assert found[0].range.start == types.Position(line=line, character=7)
    # Once the program no longer loads it, its diagnostics are withdrawn.
    client.text_document_did_change(types.DidChangeTextDocumentParams(
        text_document=types.VersionedTextDocumentIdentifier(uri=uri, version=2),
        content_changes=[types.TextDocumentContentChangeWholeDocument(text='LOAD "finger.body"\n')]))
    await wait_until(client, lambda: len(client.diagnostics[body_uri]) == 0)


async def test_a_body_file_is_checked_as_it_is_typed(client):
    where = folder(client)
    text = FINGER.read_text(encoding="utf-8")
    uri, found = await open_doc(client, where / "finger.body", text, "mop-body")
    assert found == []
    broken = text.replace("AXIS 1 1 ↑4 3", "AXIS 1 1 ↑4")
    found = await change_doc(client, uri, broken, 2)
    assert len(found) == 1 and found[0].range.start.line == broken.split("\n").index("AXIS 1 1 ↑4")
    symbols = await client.text_document_document_symbol_async(types.DocumentSymbolParams(text_document=doc(uri)))
    assert symbols == []  # a body with syntax errors has no statements to list
    await change_doc(client, uri, text, 3)
    symbols = await client.text_document_document_symbol_async(types.DocumentSymbolParams(text_document=doc(uri)))
    assert [s.name for s in symbols] == ["PALM", "F1", "F2", "F3"]
    assert [c.name for c in symbols[0].children] == ["AXIS 1", "AXIS 2"]


# ---------------------------------------------------------------- hover

async def test_hover_on_an_instruction_shows_its_frames_and_change(client):
    uri, _ = await open_doc(client, folder(client) / "hover.mop", HAND)
    text = await hover_text(client, uri, HAND, "ROTATE", 2)
    assert "frames 76–175 (100 frames)" in text
    assert "ROTATE PALM axis 1 by 30°" in text
    member = await hover_text(client, uri, HAND, 'ROTATE "F1"')
    assert "frames 10–60 (51 frames)" in member and "via ROTFIN at line 9" in member
    position = await hover_text(client, uri, HAND, "POSITION")
    assert "POSITION PALM axis 2 to TURNED: by 90°" in position


async def test_hover_on_routines_rates_objects_and_reserved_words(client):
    uri, _ = await open_doc(client, folder(client) / "hover2.mop", HAND)
    routine = await hover_text(client, uri, HAND, "ROTFIN 45")
    assert "**ROTFIN**(A, C)" in routine and "called at line 9" in routine
    label = await hover_text(client, uri, HAND, "ROTFIN(")
    assert label == routine
    rate = await hover_text(client, uri, HAND, "B ROTATE")
    assert "TABLE 0, .2, .6, 1, .6, .2, 0" in rate and "█" in rate and "▁" in rate
    builtin_text = 'LOAD "finger.body"\n1, 10, SINE ROTATE "F1", 1, 10\n'
    uri2, _ = await open_doc(client, folder(client) / "sine.mop", builtin_text)
    sine = await hover_text(client, uri2, builtin_text, "SINE")
    assert "sin(πT)" in sine and "█" in sine
    obj = await hover_text(client, uri, HAND, '"PALM"', 2)
    assert "father: none" in obj and "axis 1: FLAT = 0°, TILTED = 45°" in obj and "axis 2: OPEN = 0°" in obj
    f1 = await hover_text(client, uri, HAND, '"F1"', 1)
    assert "father: PALM" in f1
    load = await hover_text(client, uri, HAND, "LOAD")
    assert "**LOAD path**" in load
    table = await hover_text(client, uri, HAND, "TABLE")
    assert "TABLE v1, v2" in table


async def test_no_hover_on_blank_space(client):
    uri, _ = await open_doc(client, folder(client) / "blank.mop", HAND)
    h = await client.text_document_hover_async(types.HoverParams(
        text_document=doc(uri), position=types.Position(line=5, character=0)))
    assert h is None


# ---------------------------------------------------------------- completion

async def complete(client, uri, text, needle, offset=0) -> dict[str, types.CompletionItem]:
    result = await client.text_document_completion_async(types.CompletionParams(
        text_document=doc(uri), position=pos(text, needle, offset)))
    return {i.label: i for i in result.items}


async def test_completion_of_instructions_and_names(client):
    text = HAND + "1, 10 \n"
    uri, _ = await open_doc(client, folder(client) / "complete.mop", text)
    items = await complete(client, uri, text, "1, 10 \n", 6)
    for name in ("ROTATE", "MOVE", "POSITION", "BEGIN", "ROTFIN", "B", "SINE", "N", "SIN", "FIRST"):
        assert name in items, name
    assert "DISPLAY" not in items  # not a MOP statement
    assert items["ROTATE"].kind == types.CompletionItemKind.Keyword
    assert items["ROTATE"].sort_text < items["N"].sort_text  # an instruction goes here


async def test_completion_inside_strings_and_of_axes(client):
    # The axis line ends in a comma, so it goes on to the end of the text.
    text = HAND + '1, 10 ROTATE ""\n1, 10 POSITION "PALM", 1, ""\n1, 10 ROTATE "PALM", \n'
    uri, _ = await open_doc(client, folder(client) / "strings.mop", text)
    objects = await complete(client, uri, text, '1, 10 ROTATE ""', 14)
    assert set(objects) == {"PALM", "F1", "F2", "F3"}
    axes = await complete(client, uri, text, '1, 10 ROTATE "PALM", \n', 21)
    assert set(axes) == {"1", "2"}
    assert "FLAT" in (axes["1"].documentation or "")
    positions = await complete(client, uri, text, 'POSITION "PALM", 1, ""', 21)
    assert set(positions) == {"FLAT", "TILTED"}


# ---------------------------------------------------------------- navigation

async def test_definition_of_labels_globals_and_objects(client):
    where = folder(client)
    uri, _ = await open_doc(client, where / "nav.mop", HAND)
    found = await client.text_document_definition_async(types.DefinitionParams(
        text_document=doc(uri), position=pos(HAND, "ROTFIN 45")))
    assert [(d.uri, d.range.start.line) for d in found] == [(uri, 4)]
    found = await client.text_document_definition_async(types.DefinitionParams(
        text_document=doc(uri), position=pos(HAND, "N + 50")))
    assert [(d.uri, d.range.start.line) for d in found] == [(uri, 2)]
    found = await client.text_document_definition_async(types.DefinitionParams(
        text_document=doc(uri), position=pos(HAND, '"F1"', 1)))
    body_uri = from_fs_path(str(where / "finger.body"))
    assert [(d.uri, d.range.start.line, d.range.start.character) for d in found] == [(body_uri, 20, 5)]


async def test_references_and_rename(client):
    uri, _ = await open_doc(client, folder(client) / "refs.mop", HAND)
    found = await client.text_document_references_async(types.ReferenceParams(
        text_document=doc(uri), position=pos(HAND, "N ="),
        context=types.ReferenceContext(include_declaration=True)))
    assert sorted((r.range.start.line, r.range.start.character) for r in found) == [(2, 0), (8, 0), (8, 3)]
    edit = await client.text_document_rename_async(types.RenameParams(
        text_document=doc(uri), position=pos(HAND, "ROTFIN 45"), new_name="CURL"))
    edits = edit.changes[uri]
    assert sorted((e.range.start.line, e.range.start.character) for e in edits) == [(4, 0), (8, 10)]
    assert {e.new_text for e in edits} == {"CURL"}
    prepared = await client.text_document_prepare_rename_async(types.PrepareRenameParams(
        text_document=doc(uri), position=pos(HAND, "N =")))
    assert prepared is not None


async def test_rename_to_a_reserved_word_is_refused(client):
    uri, _ = await open_doc(client, folder(client) / "refuse.mop", HAND)
    with pytest.raises(Exception, match="reserved"):
        await client.text_document_rename_async(types.RenameParams(
            text_document=doc(uri), position=pos(HAND, "N ="), new_name="rotate"))


# ---------------------------------------------------------------- the rest

async def test_document_symbols(client):
    uri, _ = await open_doc(client, folder(client) / "symbols.mop", HAND)
    symbols = await client.text_document_document_symbol_async(types.DocumentSymbolParams(text_document=doc(uri)))
    kinds = {s.name: s.kind for s in symbols}
    assert kinds == {"B": types.SymbolKind.EnumMember, "N": types.SymbolKind.Variable,
                     "ROTFIN": types.SymbolKind.Function}


async def test_semantic_tokens(client):
    uri, _ = await open_doc(client, folder(client) / "tokens.mop", HAND)
    result = await client.text_document_semantic_tokens_full_async(types.SemanticTokensParams(text_document=doc(uri)))
    data = result.data
    assert data and len(data) % 5 == 0
    line = col = 0
    decoded = []
    lines = HAND.split("\n")
    for i in range(0, len(data), 5):
        dl, dc, length, kind, _ = data[i:i + 5]
        line += dl
        col = col + dc if dl == 0 else dc
        decoded.append((lines[line][col:col + length], TOKEN_TYPES[kind]))
    assert ("LOAD", "keyword") in decoded and ("ROTFIN", "function") in decoded
    assert ('"finger.body"', "string") in decoded and ("# turn the palm", "comment") in decoded
    assert ("B", "enumMember") in decoded and ("A", "parameter") in decoded and ("N", "variable") in decoded


async def test_inlay_hints(client):
    uri, _ = await open_doc(client, folder(client) / "hints.mop", HAND)
    hints = await client.text_document_inlay_hint_async(types.InlayHintParams(
        text_document=doc(uri), range=types.Range(start=types.Position(line=0, character=0),
                                                  end=types.Position(line=20, character=0))))
    labels = {(h.position.line, h.label) for h in hints}
    assert (8, "A:") in labels and (8, "C:") in labels
    assert (5, "frames 10–60") in labels and (6, "frames 10–15") in labels


async def test_formatting(client):
    messy = 'LOAD "finger.body"\nn=1;  1,n+2  rotate "F1",1,(30)  # turn\n'
    uri, _ = await open_doc(client, folder(client) / "fmt.mop", messy)
    edits = await client.text_document_formatting_async(types.DocumentFormattingParams(
        text_document=doc(uri), options=types.FormattingOptions(tab_size=2, insert_spaces=True)))
    assert len(edits) == 1
    assert edits[0].new_text == 'LOAD "finger.body"\nn = 1\n1, n + 2 ROTATE "F1", 1, 30  # turn\n'
    broken = messy + "1, 2 ROTATE (\n"
    await change_doc(client, uri, broken, 2)
    edits = await client.text_document_formatting_async(types.DocumentFormattingParams(
        text_document=doc(uri), options=types.FormattingOptions(tab_size=2, insert_spaces=True)))
    assert len(edits) == 0


async def test_a_failing_request_is_answered_with_an_error_and_the_server_goes_on(client):
    missing = from_fs_path(str(client.root / "never-opened" / "nothing.mop"))
    with pytest.raises(JsonRpcException):
        await client.text_document_hover_async(types.HoverParams(
            text_document=doc(missing), position=types.Position(line=0, character=0)))
    assert any("hover failed" in m.message for m in client.log_messages)
    uri, _ = await open_doc(client, folder(client) / "after.mop", HAND)
    assert "ROTATE PALM" in await hover_text(client, uri, HAND, "ROTATE", 2)


async def test_positions_are_counted_in_utf16_units(client):
    text = '1, 2 ROTATE "𝄞", 1 30\nN = 3\n1, 2 ROTATE "𝄞", 1, N\n'
    uri, found = await open_doc(client, folder(client) / "clef.mop", text)
    [d] = [d for d in found if d.range.start.line == 0]
    col = text.index("30")  # in characters; the clef is two UTF-16 units
    assert d.range.start == types.Position(line=0, character=col + 1)
    after = text.split("\n")[2].index("N") + 1
    h = await client.text_document_hover_async(types.HoverParams(
        text_document=doc(uri), position=types.Position(line=2, character=after)))
    assert h is not None and h.contents.value.startswith("**N** = 3")
    assert h.range.start == types.Position(line=2, character=after)


async def test_mopc_lsp_starts_the_same_server(client):
    import asyncio

    proc = await asyncio.create_subprocess_exec(sys.executable, "-m", "mop", "lsp", stdin=asyncio.subprocess.PIPE,
                                                stdout=asyncio.subprocess.PIPE)
    body = b'{"jsonrpc":"2.0","id":1,"method":"initialize","params":{"capabilities":{}}}'
    proc.stdin.write(b"Content-Length: %d\r\n\r\n%s" % (len(body), body))
    await proc.stdin.drain()
    header = await asyncio.wait_for(proc.stdout.readline(), 60)
    assert header.startswith(b"Content-Length:")
    proc.kill()
    await proc.wait()
