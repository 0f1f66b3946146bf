"""Conflicts in the editor, end to end over stdio: an axis out of its range
comes with the first diagnostics of an edit, at every statement that took
it there; objects passing into each other come in a second round, once the
typing stops, and a hover on a statement blamed tells the frames. The tests
wait on the server's notifications, never on a clock."""

from __future__ import annotations

import sys

import pytest
import pytest_lsp
from lsprotocol import types
from pygls.uris import from_fs_path
from pytest_lsp import ClientServerConfig, LanguageClient, client_capabilities

from ..test_contacts import CUBE, WALL
from ..test_limits import ARM
from .waiting import next_published, of_whole_text

pytestmark = pytest.mark.asyncio(loop_scope="module")


@pytest_lsp.fixture(scope="module", config=ClientServerConfig(server_command=[sys.executable, "-m", "mop.lsp"]))
async def client(lsp_client: LanguageClient, request):
    root = request.getfixturevalue("tmp_path_factory").mktemp("conflicts").resolve()
    (root / "arm.body").write_text(ARM, encoding="utf-8")
    (root / "boxes.body").write_text(WALL + CUBE, encoding="utf-8")
    lsp_client.root = root
    await lsp_client.initialize_session(types.InitializeParams(
        capabilities=client_capabilities("visual-studio-code"), root_uri=from_fs_path(str(root))))
    yield
    await lsp_client.shutdown_session()


async def published(client: LanguageClient, uri: str, version: int, ready=lambda d: True) -> list[types.Diagnostic]:
    """The first diagnostics published for a version of a document that `ready` accepts."""
    params = await next_published(client, lambda p: p.uri == uri and p.version == version and ready(p.diagnostics)
                                  and of_whole_text(p.diagnostics))
    return list(params.diagnostics)


def open_doc(client: LanguageClient, name: str, text: str) -> str:
    uri = from_fs_path(str(client.root / name))
    client.text_document_did_open(types.DidOpenTextDocumentParams(
        text_document=types.TextDocumentItem(uri=uri, language_id="mop", version=1, text=text)))
    return uri


async def test_an_axis_out_of_range_is_marked_at_every_statement_that_took_it_there(client):
    text = 'LOAD "arm.body"\n1,100 ROTATE "FORE",1,60\n51,150 ROTATE "FORE",1,60\n'
    uri = open_doc(client, "sum.mop", text)
    found = await published(client, uri, 1)
    assert [(d.range.start.line, d.severity) for d in found] == [(1, types.DiagnosticSeverity.Error),
                                                                 (2, types.DiagnosticSeverity.Error)]
    assert found[0].message == found[1].message
    assert found[0].message.startswith("FORE axis 1 reaches 120° at frame 150 (its range is 0° to 100°)")


async def test_objects_passing_into_each_other_come_in_a_second_round(client):
    text = 'LOAD "boxes.body"\n1,100 MOVE "CUBE",-25,0,0\n'
    uri = open_doc(client, "fly.mop", text)
    assert await published(client, uri, 1) == []  # the first round: nothing else is wrong
    (warning,) = await published(client, uri, 1, ready=lambda d: len(d) > 0)
    assert warning.severity == types.DiagnosticSeverity.Warning and warning.range.start.line == 1
    assert warning.message.startswith("frames 33–44: CUBE passes into WALL (deepest at frame 39")
    hover = await client.text_document_hover_async(types.HoverParams(
        text_document=types.TextDocumentIdentifier(uri=uri), position=types.Position(line=1, character=7)))
    assert "**warning**, frames 33–44 (worst at 39): CUBE passes into WALL" in hover.contents.value
    assert "**MOVE" in hover.contents.value  # and the statement's own hover


async def test_an_edit_starts_the_second_round_again(client):
    text = 'LOAD "boxes.body"\n1,100 MOVE "CUBE",-25,0,0\n'
    uri = open_doc(client, "edit.mop", text)
    await published(client, uri, 1, ready=lambda d: len(d) > 0)
    # Moved a unit higher than the wall: the first round of the edit, then no second.
    higher = 'LOAD "boxes.body"\nMOVE "CUBE",0,0,6\n1,100 MOVE "CUBE",-25,0,0\n'
    client.text_document_did_change(types.DidChangeTextDocumentParams(
        text_document=types.VersionedTextDocumentIdentifier(uri=uri, version=2),
        content_changes=[types.TextDocumentContentChangeWholeDocument(text=higher)]))
    assert await published(client, uri, 2) == []
    # Back through the wall, a frame later: the second round says so.
    later = 'LOAD "boxes.body"\n2,101 MOVE "CUBE",-25,0,0\n'
    client.text_document_did_change(types.DidChangeTextDocumentParams(
        text_document=types.VersionedTextDocumentIdentifier(uri=uri, version=3),
        content_changes=[types.TextDocumentContentChangeWholeDocument(text=later)]))
    (warning,) = await published(client, uri, 3, ready=lambda d: len(d) > 0)
    assert warning.message.startswith("frames 34–45: CUBE passes into WALL")
