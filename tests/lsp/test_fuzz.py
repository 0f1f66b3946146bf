"""Robustness: random edits (deletions, insertions of random characters,
truncations) of the golden programs, and after each one every question the
editor asks — first of `analysis.py` directly (many edits, fast), then
through the server (fewer), which must go on answering. Every diagnostic
must point at a place that exists in the text the editor holds, and every
answer must be one the editor can use."""

from __future__ import annotations

import random
import shutil
import sys

import pytest
import pytest_lsp
from hypothesis import given, settings
from hypothesis import strategies as st
from lsprotocol import types
from pygls.uris import from_fs_path
from pytest_lsp import ClientServerConfig, LanguageClient, client_capabilities

from mop.lsp.analysis import analyse
from mop.lsp.incremental import Parser

from .conftest import FINGER, PROGRAMS
from .waiting import next_published

ALPHABET = 'abcXYZ019 ,;:()+-*/^="#\n\t\r.@↑𝄞BEGINEND ROTATE FIRST'


def mutate(text: str, rng: random.Random) -> str:
    choice = rng.random()
    if not text or choice < 0.35:
        at = rng.randrange(len(text) + 1)
        piece = "".join(rng.choice(ALPHABET) for _ in range(rng.randint(1, 6)))
        if rng.random() < 0.3:
            piece = rng.choice(["BEGIN", "END", "ROTATE", "FIRST", "(", '"', "\n", ",", "LOAD \"finger.body\"\n"])
        return text[:at] + piece + text[at:]
    if choice < 0.8:
        at = rng.randrange(len(text))
        return text[:at] + text[at + rng.randint(1, 12):]
    return text[:rng.randrange(len(text))]


def units(line: str) -> int:
    """The length of a line in UTF-16 code units, as the protocol counts it."""
    return len(line.encode("utf-16-le")) // 2


def check_range(start: tuple[int, int], end: tuple[int, int], lines: list[str], what) -> None:
    """A protocol range that lies in the text: start before end, both on lines
    the text has and no further along them than their ends."""
    assert start <= end, what
    for line, char in (start, end):
        assert 0 <= line < len(lines) and 0 <= char <= units(lines[line]), (what, lines[line:line + 1])


def check_diagnostics(a) -> None:
    lines = a.text.split("\n")
    for e in a.diagnostics()[a.file]:
        check_range(*a.lines.range(e.span), lines, e.message)


def ask_everything(a, rng: random.Random) -> None:
    check_diagnostics(a)
    a.symbols()
    a.semantic_tokens()
    a.encoded_semantic_tokens()
    a.inlay_hints()
    a.folding_ranges()
    a.document_links()
    for e in a.compiled.errors:
        a.quick_fixes(e)
    lines = a.text.split("\n")
    for _ in range(4):
        line = rng.randrange(len(lines)) + 1
        col = rng.randrange(len(lines[line - 1]) + 2) + 1
        a.hover(line, col)
        a.completion(line, col)
        a.definition(line, col)
        a.references(line, col)
        a.prepare_rename(line, col)


@pytest.mark.parametrize("seed", range(10))
def test_random_edits_never_break_the_analysis(seed: int, tmp_path):
    rng = random.Random(seed)
    shutil.copy(FINGER, tmp_path / "finger.body")
    parser = Parser()
    for case in rng.sample(PROGRAMS, 4):
        text = case.read_text(encoding="utf-8").replace("../_bodies/", "")
        for _ in range(40):
            text = mutate(text, rng)
            a = analyse(text, str(tmp_path / "prog.mop"), tmp_path, parser)
            assert a.internal_error is None, (a.internal_error, text)
            ask_everything(a, rng)


@given(st.text(max_size=300))
@settings(max_examples=200, deadline=None)
def test_random_text_gets_diagnostics_in_the_text_and_every_answer(text):
    # Any text at all, not a mutated program: every diagnostic's range lies in
    # the text, and every request after it is answered.
    a = analyse(text, str(FINGER.parent / "prog.mop"), FINGER.parent)
    assert a.internal_error is None, (a.internal_error, text)
    ask_everything(a, random.Random(len(text)))


# Inputs on which the compiler itself once raised: the analysis keeps the
# failure to itself and every other answer still comes.
COMPILER_FAILURES = [
    'LOAD "finger.body"\nA = MAX( 3)\n1, 1 ROTATE "F1", 1, A\n',
    'LOAD "finger.body"\nA = B + 1\nD = C * 2\nC = A\n1, 2 ROTATE "F1", 1, A\n',
]


@pytest.mark.parametrize("text", COMPILER_FAILURES)
def test_a_compiler_failure_leaves_the_other_answers(text: str, tmp_path):
    shutil.copy(FINGER, tmp_path / "finger.body")
    a = analyse(text, str(tmp_path / "prog.mop"), tmp_path)
    ask_everything(a, random.Random(1))
    assert [s.name for s in a.symbols()][:1] == ["A"]
    assert a.hover(*_place(text, "ROTATE")) is not None


def _place(text: str, needle: str) -> tuple[int, int]:
    at = text.index(needle)
    return text.count("\n", 0, at) + 1, at - (text.rfind("\n", 0, at) + 1) + 1


pytestmark_e2e = pytest.mark.asyncio(loop_scope="module")


@pytest_lsp.fixture(scope="module", config=ClientServerConfig(server_command=[sys.executable, "-m", "mop.lsp"]))
async def client(lsp_client: LanguageClient, request):
    root = request.getfixturevalue("tmp_path_factory").mktemp("fuzz").resolve()
    shutil.copy(FINGER, root / "finger.body")
    lsp_client.root = root
    await lsp_client.initialize_session(types.InitializeParams(
        capabilities=client_capabilities("visual-studio-code"), root_uri=from_fs_path(str(root))))
    yield
    await lsp_client.shutdown_session()


@pytestmark_e2e
async def test_the_server_answers_after_every_random_edit(client):
    rng = random.Random(11)
    case = next(p for p in PROGRAMS if p.parent.name == "paper_rotfin")
    text = case.read_text(encoding="utf-8").replace("../_bodies/", "")
    uri = from_fs_path(str(client.root / "prog.mop"))
    client.text_document_did_open(types.DidOpenTextDocumentParams(
        text_document=types.TextDocumentItem(uri=uri, language_id="mop", version=1, text=text)))
    await next_published(client, lambda p: p.uri == uri)
    doc = types.TextDocumentIdentifier(uri=uri)
    for version in range(2, 42):
        text = mutate(text, rng)
        client.text_document_did_change(types.DidChangeTextDocumentParams(
            text_document=types.VersionedTextDocumentIdentifier(uri=uri, version=version),
            content_changes=[types.TextDocumentContentChangeWholeDocument(text=text)]))
        params = await next_published(client, lambda p, version=version: p.uri == uri and p.version == version)
        lines = text.split("\n")
        for d in params.diagnostics:
            check_range(place(d.range.start), place(d.range.end), lines, d.message)
        line = rng.randrange(len(lines))
        at = types.Position(line=line, character=rng.randrange(len(lines[line]) + 1))
        # Each request is answered, not failed (a failure raises here), with an answer that fits the text.
        hover = await client.text_document_hover_async(types.HoverParams(text_document=doc, position=at))
        if hover is not None and hover.range is not None:
            check_range(place(hover.range.start), place(hover.range.end), lines, "hover")
        completions = await client.text_document_completion_async(types.CompletionParams(text_document=doc,
                                                                                        position=at))
        assert completions is not None and all(item.label for item in completions.items)
        symbols = await client.text_document_document_symbol_async(types.DocumentSymbolParams(text_document=doc))
        for s in symbols:
            check_range(place(s.range.start), place(s.range.end), lines, s.name)
        tokens = await client.text_document_semantic_tokens_full_async(types.SemanticTokensParams(text_document=doc))
        assert len(tokens.data) % 5 == 0
        folds = await client.text_document_folding_range_async(types.FoldingRangeParams(text_document=doc))
        assert all(0 <= f.start_line <= f.end_line < len(lines) for f in folds)
        links = await client.text_document_document_link_async(types.DocumentLinkParams(text_document=doc))
        for link in links or ():
            check_range(place(link.range.start), place(link.range.end), lines, link.target)
        actions = await client.text_document_code_action_async(types.CodeActionParams(
            text_document=doc, range=types.Range(start=at, end=at),
            context=types.CodeActionContext(diagnostics=list(params.diagnostics))))
        assert actions is not None
    assert not [m for m in client.log_messages if m.type == types.MessageType.Error]


def place(position: types.Position) -> tuple[int, int]:
    return position.line, position.character
