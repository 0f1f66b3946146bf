"""`mopc lsp` started as editors start it: the installed `mopc` with the
transport flag an LSP client appends (`--stdio` from vscode-languageclient,
`--socket=PORT` and `--pipe=NAME` for the transports where the client listens
and the server connects). Starting the server any other way once hid a server
that VS Code could never launch."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
from pathlib import Path

import pytest
import pytest_lsp
from lsprotocol import types
from pygls.uris import from_fs_path
from pytest_lsp import ClientServerConfig, LanguageClient, client_capabilities

from .conftest import FINGER
from .waiting import next_published, of_whole_text

MOPC = str(Path(sys.executable).with_name("mopc"))
BROKEN = 'LOAD "finger.body"\n1, 2 ROTATE "F9", 1, 10\n'


@pytest_lsp.fixture(config=ClientServerConfig(server_command=[MOPC, "lsp", "--stdio"]))
async def client(lsp_client: LanguageClient, tmp_path):
    await lsp_client.initialize_session(types.InitializeParams(
        capabilities=client_capabilities("visual-studio-code"), root_uri=from_fs_path(str(tmp_path))))
    yield
    await lsp_client.shutdown_session()


@pytest.mark.asyncio
async def test_mopc_lsp_stdio_is_what_vscode_starts(client: LanguageClient, tmp_path):
    (tmp_path / "finger.body").write_bytes(FINGER.read_bytes())
    uri = from_fs_path(str(tmp_path / "broken.mop"))
    client.text_document_did_open(types.DidOpenTextDocumentParams(
        text_document=types.TextDocumentItem(uri=uri, language_id="mop", version=1, text=BROKEN)))
    params = await next_published(client, lambda p: p.uri == uri and of_whole_text(p.diagnostics))
    [d] = params.diagnostics
    assert d.message.startswith("unknown object 'F9'")
    assert (d.range.start.line, d.range.start.character) == (1, 12)


# ---------------------------------------------------------------- the editor listens, the server connects

def send(conn: socket.socket, message: dict) -> None:
    body = json.dumps({"jsonrpc": "2.0", **message}).encode("utf-8")
    conn.sendall(b"Content-Length: %d\r\n\r\n" % len(body) + body)


def receive(stream) -> dict:
    length = None
    while True:
        line = stream.readline()
        assert line, "the server closed the connection"
        if line in (b"\r\n", b"\n"):
            break
        name, _, value = line.decode("ascii").partition(":")
        if name.lower() == "content-length":
            length = int(value)
    return json.loads(stream.read(length))


def receive_until(stream, test) -> dict:
    while True:
        message = receive(stream)
        if test(message):
            return message


def session(conn: socket.socket, folder: Path) -> list[dict]:
    """initialize, didOpen of a program with one error, its diagnostics,
    shutdown and exit, as an editor does them; the diagnostics."""
    stream = conn.makefile("rb")
    send(conn, {"id": 1, "method": "initialize",
                "params": {"processId": None, "rootUri": from_fs_path(str(folder)), "capabilities": {}}})
    reply = receive_until(stream, lambda m: m.get("id") == 1)
    assert "textDocumentSync" in reply["result"]["capabilities"]
    send(conn, {"method": "initialized", "params": {}})
    uri = from_fs_path(str(folder / "broken.mop"))
    send(conn, {"method": "textDocument/didOpen", "params": {"textDocument": {
        "uri": uri, "languageId": "mop", "version": 1, "text": BROKEN}}})
    # The server publishes the lines read so far if the parse takes long (on a
    # busy machine even this one's can); the test wants the whole text's.
    published = receive_until(stream, lambda m: m.get("method") == "textDocument/publishDiagnostics"
                              and m["params"]["uri"] == uri
                              and not any("still being read in the editor" in d["message"]
                                          for d in m["params"]["diagnostics"]))
    send(conn, {"id": 2, "method": "shutdown"})
    assert receive_until(stream, lambda m: m.get("id") == 2)["result"] is None
    send(conn, {"method": "exit"})
    return published["params"]["diagnostics"]


def serve_through(listener: socket.socket, flag: str, folder: Path) -> None:
    (folder / "finger.body").write_bytes(FINGER.read_bytes())
    # A generous bound on waiting for the server to connect, so that a server
    # that never does fails the test instead of hanging it.
    listener.settimeout(120)
    server = subprocess.Popen([MOPC, "lsp", flag], stdin=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        conn, _ = listener.accept()
        conn.settimeout(None)
        with conn:
            diagnostics = session(conn, folder)
        assert server.wait(timeout=120) == 0, server.stderr.read().decode()
    finally:
        if server.poll() is None:
            server.kill()
            server.wait()
        server.stderr.close()
    assert [d["message"].split(";")[0] for d in diagnostics] == ["unknown object 'F9'"]


def test_socket_connects_to_the_editor(tmp_path):
    with socket.create_server(("127.0.0.1", 0)) as listener:
        serve_through(listener, f"--socket={listener.getsockname()[1]}", tmp_path)


@pytest.mark.skipif(not hasattr(socket, "AF_UNIX"), reason="named pipes are Unix sockets only on Unix")
def test_pipe_connects_to_the_editor(tmp_path):
    path = tmp_path / "mop-lsp.sock"
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as listener:
        listener.bind(str(path))
        listener.listen(1)
        serve_through(listener, f"--pipe={path}", tmp_path)


# ---------------------------------------------------------------- refused, in words

def mopc_lsp(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([MOPC, "lsp", *args], stdin=subprocess.DEVNULL, capture_output=True, text=True,
                          timeout=120)


def test_node_ipc_is_refused_naming_the_flag():
    done = mopc_lsp("--node-ipc")
    assert done.returncode == 1
    assert done.stderr.startswith("mopc lsp: --node-ipc is not supported")
    assert "--stdio" in done.stderr and "Traceback" not in done.stderr


def test_a_socket_nobody_listens_on_is_an_error_naming_the_flag():
    with socket.create_server(("127.0.0.1", 0)) as probe:
        port = probe.getsockname()[1]  # free once closed: nothing listens there
    done = mopc_lsp(f"--socket={port}")
    assert done.returncode == 1
    assert done.stderr.startswith(f"mopc lsp: --socket={port}: cannot connect to the editor at 127.0.0.1:{port}")


def test_a_missing_pipe_is_an_error_naming_the_flag(tmp_path):
    done = mopc_lsp(f"--pipe={tmp_path / 'none.sock'}")
    assert done.returncode == 1
    assert done.stderr.startswith(f"mopc lsp: --pipe={tmp_path / 'none.sock'}: cannot connect")


def test_a_port_out_of_range_is_an_error():
    done = mopc_lsp("--socket=70000")
    assert (done.returncode, done.stderr) == (1, "mopc lsp: --socket=70000: a port is a number from 1 to 65535\n")


def test_stdio_with_the_client_process_id_ends_at_the_end_of_input():
    # --clientProcessId comes with Node-module servers; an empty input is a
    # client that went away at once.
    done = mopc_lsp("--stdio", "--clientProcessId=1")
    assert (done.returncode, done.stdout) == (0, "")
