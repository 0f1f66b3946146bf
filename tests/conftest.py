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


def pytest_addoption(parser):
    parser.addoption("--update-golden", action="store_true", default=False,
                     help="rewrite the expected files of tests/golden/ from what the compiler makes now")


@pytest.fixture
def update_golden(request) -> bool:
    return request.config.getoption("--update-golden")
