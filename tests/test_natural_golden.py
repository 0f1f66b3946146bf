"""Every golden case in words: each folder of tests/golden/ whose program
parses holds `prog.natural.mop`, the program as `mopc fmt --style natural`
writes it (`pytest --update-golden` rewrites it; a reviewer reads it beside
`prog.mop`). The two spellings must be one program: the same syntax tree
once names are resolved, the same bytecode (or the same diagnostics, place
for place apart), and the classic text comes back from the natural one byte
for byte — the case as written when it is in canonical layout, else its
canonical layout."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from mop import ast
from mop.compile import analyse
from mop.format import format_program
from mop.parse import parse

GOLDEN = Path(__file__).parent / "golden"
CASES = sorted(p for p in GOLDEN.iterdir() if (p / "prog.mop").is_file())
PARSING = [c for c in CASES if not parse((c / "prog.mop").read_text(encoding="utf-8"), "prog.mop")[1]]
TWIN = "prog.natural.mop"


def test_most_cases_have_a_twin():
    assert len(PARSING) >= 40
    # Cases with syntax errors cannot be formatted, so have none.
    for case in set(CASES) - set(PARSING):
        assert not (case / TWIN).exists(), case.name


def mopc(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mop", *args], cwd=cwd, capture_output=True, text=True)


@pytest.mark.parametrize("case", PARSING, ids=[c.name for c in PARSING])
def test_natural_twin(case: Path, update_golden: bool):
    classic = (case / "prog.mop").read_text(encoding="utf-8")
    words = format_program(classic, str(case / "prog.mop"), style="natural")
    twin = case / TWIN
    if update_golden:
        twin.write_text(words, encoding="utf-8")
    assert twin.read_text(encoding="utf-8") == words, f"{case.name}: run pytest --update-golden"

    # One program in two spellings.
    a = analyse(classic, "prog.mop", base=case)
    b = analyse(words, TWIN, base=case)
    assert ast.without_places(a.program.items) == ast.without_places(b.program.items)
    # Messages may quote the source and name lines, which the spellings place differently.
    assert [(e.severity, e.message.split()[:3]) for e in a.diagnostics] == \
        [(e.severity, e.message.split()[:3]) for e in b.diagnostics]
    if not a.errors:
        assert a.bytecode() == b.bytecode()

    # And back, byte for byte.
    back = format_program(words, str(twin), style="classic")
    assert back == format_program(classic, str(case / "prog.mop"), style="classic")
    if format_program(classic, str(case / "prog.mop")) == classic:
        assert back == classic


def test_the_command_line_converts_both_ways(tmp_path: Path):
    case = GOLDEN / "paper_rotfin"
    words = mopc("fmt", "--style", "natural", "prog.mop", cwd=case)
    assert words.returncode == 0, words.stderr
    assert "IN FRAMES N TO N + 50 ROTFIN 45, 45, 50, 60" in words.stdout
    assert "DEFINE ROTFIN OF A, B, C, D AS BEGIN" in words.stdout
    assert "  ROTATE F1 1 BY B" in words.stdout
    twin = case / TWIN
    back = mopc("fmt", "--style", "classic", TWIN, cwd=case)
    assert back.returncode == 0, back.stderr
    assert back.stdout == format_program((case / "prog.mop").read_text(encoding="utf-8"), "prog.mop",
                                         style="classic", base=case)
    assert twin.read_text(encoding="utf-8") == words.stdout
