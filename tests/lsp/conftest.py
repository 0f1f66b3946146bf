"""Fixtures of the language server's tests: a folder with the test body
(PALM with two axes, F1–F3 with one each) and programs that load it."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest
import pytest_lsp
from lsprotocol import types
from pygls.uris import from_fs_path
from pytest_lsp import ClientServerConfig, LanguageClient, client_capabilities

GOLDEN = Path(__file__).resolve().parent.parent / "golden"
FINGER = GOLDEN / "_bodies" / "finger.body"
PROGRAMS = sorted(p for p in GOLDEN.glob("*/prog.mop"))

# A program that uses every kind of name: rates, globals, routines, groups, calls.
HAND = '''\
LOAD "finger.body"
B: TABLE 0, .2, .6, 1, .6, .2, 0
N = 10
76, 175, B ROTATE "PALM", 1, 30
ROTFIN(A, C): BEGIN
  ROTATE "F1", 1, A
  FIRST, FIRST + 5 ROTATE "F2", 1, C
END
N, N + 50 ROTFIN 45, 50
1, 20 POSITION "PALM", 2, "TURNED"  # turn the palm
'''


def place(text: str, needle: str, offset: int = 0, nth: int = 0) -> tuple[int, int]:
    """The (line, col) of the nth occurrence of `needle`, 1-based, plus offset columns."""
    at = -1
    for _ in range(nth + 1):
        at = text.index(needle, at + 1)
    line = text.count("\n", 0, at) + 1
    col = at - (text.rfind("\n", 0, at) + 1) + 1
    return line, col + offset


@pytest.fixture
def work(tmp_path: Path) -> Path:
    shutil.copy(FINGER, tmp_path / "finger.body")
    (tmp_path / "hand.mop").write_text(HAND, encoding="utf-8")
    return tmp_path


# One server a test module, started as the editor starts it and opened on an
# empty workspace folder that the module's tests fill (lsp_client.root).
@pytest_lsp.fixture(scope="module", config=ClientServerConfig(server_command=[sys.executable, "-m", "mop.lsp"]))
async def client(lsp_client: LanguageClient, request):
    root = request.getfixturevalue("tmp_path_factory").mktemp("workspace").resolve()
    lsp_client.root = root
    await lsp_client.initialize_session(types.InitializeParams(
        capabilities=client_capabilities("visual-studio-code"), root_uri=from_fs_path(str(root)),
        workspace_folders=[types.WorkspaceFolder(uri=from_fs_path(str(root)), name="workspace")]))
    yield
    await lsp_client.shutdown_session()
