"""Shared fixtures: where the examples are, and a helper that runs `mopc`."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import settings

# The machines are shared and their speed swings: a property test is judged by
# what it finds, never by how long an example took.
settings.register_profile("mop", deadline=None)
settings.load_profile("mop")

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"


@pytest.fixture
def flaps_body() -> Path:
    return EXAMPLES / "flaps.body"


def run_mopc(*args: str, cwd: Path | None = None, stdin: str | None = None) -> subprocess.CompletedProcess:
    """`mopc` as a user runs it: a separate process, its exit status and output."""
    return subprocess.run([sys.executable, "-m", "mop", *map(str, args)], cwd=cwd, input=stdin,
                          capture_output=True, text=True, timeout=120)


def checked(folder: Path, program: str, returncode: int) -> list[str]:
    """`mopc check prog.mop` of `program`, written into `folder` beside its
    bodies: its exit status asserted, the lines it wrote to stderr."""
    (folder / "prog.mop").write_text(program, encoding="utf-8")
    r = run_mopc("check", "prog.mop", cwd=folder)
    assert r.returncode == returncode, r.stderr
    return r.stderr.splitlines()


def compile_refused(folder: Path, *options: str) -> None:
    """`mopc compile prog.mop` with `options` fails and writes no film."""
    r = run_mopc("compile", "prog.mop", *options, cwd=folder)
    assert r.returncode == 1 and not (folder / "prog.mob").exists(), r.stderr


def pytest_addoption(parser):
    parser.addoption("--update-golden", action="store_true", default=False,
                     help="rewrite the expected files of tests/golden/ from what the compiler makes now")


@pytest.fixture
def update_golden(request) -> bool:
    return request.config.getoption("--update-golden")


# A short film of the hand (40 frames at 160×120) for the tests that render
# one film several ways and compare the bytes: parallel, resumed, on a cluster.
SHORT_FILM = """\
LOAD "hand.body"
RESOLUTION 160, 120
1, 40 POSITION "INDEX1", 1, "CLOSED"
10, 30 ROTATE "PALM", 2, 60
"""


@pytest.fixture
def film(tmp_path: Path) -> Path:
    """A folder holding hand.body and SHORT_FILM as film.mop."""
    (tmp_path / "hand.body").write_bytes((EXAMPLES / "hand.body").read_bytes())
    (tmp_path / "film.mop").write_text(SHORT_FILM)
    return tmp_path


def files(folder: Path, pattern: str = "*") -> dict[str, bytes]:
    """The bytes of every file in a folder (or those matching pattern), by name."""
    return {p.name: p.read_bytes() for p in sorted(folder.glob(pattern))}

