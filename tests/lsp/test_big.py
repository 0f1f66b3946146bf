"""The language server on documents that are large, or hostile in their
text: it answers what it can, says plainly what it does not analyse, and is
never stuck on one document (docs/limits.md, "The language server").

Driven over stdio as an editor drives it; nothing here is timed: each test
asserts what the protocol says (an answer, a diagnostic, a message)."""

from __future__ import annotations

import pytest
from lsprotocol import types

from mop.lsp.sizes import FULL_ANALYSIS_CHARACTERS, STATEMENT_CHARACTERS

from .conftest import HAND
from .test_server import change_doc, diagnostics_for, doc, folder, hover_text, open_doc, pos

pytestmark = pytest.mark.asyncio(loop_scope="module")


def big_program(characters: int) -> str:
    """A correct program of more than `characters` characters."""
    lines = ['LOAD "finger.body"', "B: TABLE 0, .2, .6, 1, .6, .2, 0"]
    k = 0
    while sum(map(len, lines)) + len(lines) <= characters:
        k += 1
        lines.append(f'{k}, {k + 20}, B ROTATE "F{k % 3 + 1}", 1, {k % 7 + 1}')
    return "\n".join(lines) + "\n"


async def completion_labels(client, uri: str, text: str, needle: str, offset: int = 0) -> set[str]:
    found = await client.text_document_completion_async(types.CompletionParams(
        text_document=doc(uri), position=pos(text, needle, offset)))
    return {c.label for c in found.items}


async def test_a_lone_surrogate_in_the_text_fails_no_request(client):
    # JSON can carry a lone UTF-16 surrogate, and an editor may send one (half of a pasted emoji).
    text = HAND + '# half an emoji: \ud83d\n1, 5 ROTATE "F\ud83d", 1, 5\n'
    uri, found = await open_doc(client, folder(client) / "surrogate.mop", text)
    [d] = [d for d in found if d.range.start.line == text.count("\n") - 1]
    assert "no object" in d.message.lower() or "unknown object" in d.message.lower(), d.message
    # the surrogate counts as one UTF-16 unit: the string starts at character 11 of its line
    assert d.range.start.character == text.split("\n")[-2].index('"F')
    assert "ROTATE" in await hover_text(client, uri, text, "ROTATE", 2, nth=2)
    tokens = await client.text_document_semantic_tokens_full_async(types.SemanticTokensParams(text_document=doc(uri)))
    assert len(tokens.data) % 5 == 0 and tokens.data
    assert "ROTATE" in await completion_labels(client, uri, text, 'ROTATE "F\ud83d')
    folds = await client.text_document_folding_range_async(types.FoldingRangeParams(text_document=doc(uri)))
    assert any(f.start_line == 4 for f in folds)  # the BEGIN … END group


async def test_a_program_too_large_for_full_analysis_is_said_so_and_still_answered(client):
    text = big_program(FULL_ANALYSIS_CHARACTERS + 1000)
    uri, found = await open_doc(client, folder(client) / "big.mop", text)
    [d] = found  # the program is correct: the one diagnostic says what was not done
    assert d.range.start.line == 0 and d.severity == types.DiagnosticSeverity.Warning
    assert "too large for full analysis" in d.message and f"{len(text):,} characters" in d.message
    assert "mopc check" in d.message
    assert any("only checked for syntax" in m.message and "big.mop" in m.message for m in client.messages)
    said = await hover_text(client, uri, text, "ROTATE", 2, nth=100)
    assert said.startswith("**ROTATE ") and "Not scheduled: the program is too large for full analysis" in said
    assert {"ROTATE", "MOVE", "POSITION"} <= await completion_labels(client, uri, text, "ROTATE")
    # a syntax error is still found, at its line
    broken = text.replace("1, 21, B ROTATE", "1, 21, B ROTATE )", 1)
    found = await change_doc(client, uri, broken, 2)
    assert len(found) == 2 and found[1].range.start.line == 2 and found[1].severity == types.DiagnosticSeverity.Error
    # and once it is small again, the full analysis comes back: an unknown object is found
    small = HAND + '1, 5 ROTATE "THUMB", 1, 5\n'
    found = await change_doc(client, uri, small, 3)
    assert [d.range.start.line for d in found] == [HAND.count("\n")]
    assert "PALM" in await hover_text(client, uri, small, "ROTATE", 2)


async def test_a_statement_too_long_to_parse_is_said_so_and_the_rest_is_checked(client):
    long = "N = " + " + ".join(["1"] * (STATEMENT_CHARACTERS // 4 + 10))
    text = HAND + long + "\n1, 5 ROTATE )\n"
    uri, found = await open_doc(client, folder(client) / "long.mop", text)
    line = HAND.count("\n")
    by_line = {d.range.start.line: d for d in found}
    assert set(by_line) == {line, line + 1}
    assert "too long to check in the editor" in by_line[line].message
    assert f"{len(long):,} characters" in by_line[line].message
    assert by_line[line + 1].severity == types.DiagnosticSeverity.Error
    assert "ROTATE" in await hover_text(client, uri, text, "ROTATE", 2)


async def test_a_program_larger_than_mopc_reads_is_not_analysed(client):
    text = "# " + "x" * (1024 * 1024) + "\n"
    uri, found = await open_doc(client, folder(client) / "huge.mop", text)
    [d] = found
    assert d.range.start.line == 0 and "larger than 1 MiB" in d.message
    symbols = await client.text_document_document_symbol_async(types.DocumentSymbolParams(text_document=doc(uri)))
    assert symbols == []


async def test_a_burst_of_changes_ends_with_the_diagnostics_of_the_last_text(client):
    text = big_program(FULL_ANALYSIS_CHARACTERS // 2)
    uri, found = await open_doc(client, folder(client) / "burst.mop", text)
    assert found == []
    lines = text.split("\n")
    for version in range(2, 22):  # keystrokes, sent without waiting for an answer
        lines[version] = lines[version].replace('"F', '"G', 1)
        client.text_document_did_change(types.DidChangeTextDocumentParams(
            text_document=types.VersionedTextDocumentIdentifier(uri=uri, version=version),
            content_changes=[types.TextDocumentContentChangeWholeDocument(text="\n".join(lines))]))
    found = await diagnostics_for(client, uri, 21)
    assert sorted(d.range.start.line for d in found) == list(range(2, 22))
