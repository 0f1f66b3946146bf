"""The VS Code extension's TextMate grammars must name the same words as the
compiler: reserved words, functions, built-in rates and the names MOP binds
for MOP programs, and the keywords of grammar/body.lark for body files."""

from __future__ import annotations

import json
import re
from pathlib import Path

from mop.check import FRAME_NAMES, RESERVED
from mop.expr import CONSTANTS, FUNCTIONS
from mop.rates import BUILTIN
from mop.runtime.body import keywords

EXTENSION = Path(__file__).resolve().parents[2] / "editors" / "vscode"


def grammar(name: str) -> dict:
    return json.loads((EXTENSION / "syntaxes" / name).read_text(encoding="utf-8"))


def words(pattern: str) -> set[str]:
    """The alternatives of the first group of a word-list pattern: (A|B|C)."""
    m = re.search(r"\(([A-Za-z_|]+)\)", pattern)
    assert m, pattern
    return set(m.group(1).split("|"))


def test_the_mop_grammar_knows_the_reserved_words():
    repo = grammar("mop.tmLanguage.json")["repository"]
    assert words(repo["instructions"]["match"]) | words(repo["groups"]["match"]) == set(RESERVED)
    assert words(repo["groups"]["match"]) == {"BEGIN", "END"}
    assert repo["instructions"]["match"].startswith("(?i)")  # reserved words are case-insensitive


def test_the_mop_grammar_knows_the_functions_rates_and_bound_names():
    repo = grammar("mop.tmLanguage.json")["repository"]
    assert words(repo["functions"]["match"]) == set(FUNCTIONS)
    assert words(repo["rates"]["match"]) == set(BUILTIN)
    assert words(repo["language-variables"]["match"]) == set(CONSTANTS) | set(FRAME_NAMES) | {"T"}


def test_the_body_grammar_knows_the_body_keywords():
    repo = grammar("mop-body.tmLanguage.json")["repository"]
    found = set()
    for key in ("header", "sections", "axis", "end"):
        found |= words(repo[key]["match"])
    assert found == set(keywords())


def test_the_extension_contributes_both_languages():
    package = json.loads((EXTENSION / "package.json").read_text(encoding="utf-8"))
    languages = {lang["id"]: lang["extensions"] for lang in package["contributes"]["languages"]}
    assert languages == {"mop": [".mop"], "mop-body": [".body"]}
    grammars = {g["language"]: g["scopeName"] for g in package["contributes"]["grammars"]}
    assert grammars == {"mop": "source.mop", "mop-body": "source.mop-body"}
    settings = package["contributes"]["configuration"]["properties"]
    # Empty: the extension looks in the workspace's .venv, then on PATH.
    assert settings["mop.server.command"]["default"] == []
    assert settings["mop.trace.server"]["enum"] == ["messages", "verbose"]
    assert package["icon"].endswith(".png") and (EXTENSION / package["icon"]).is_file()
    assert package["engines"]["vscode"] == "^1.91.0"


def test_the_extension_is_versioned_with_the_toolchain():
    # The extension and the server it starts are released together, so the
    # version written once in mop/__init__.py is the extension's too.
    import mop

    package = json.loads((EXTENSION / "package.json").read_text(encoding="utf-8"))
    lock = json.loads((EXTENSION / "package-lock.json").read_text(encoding="utf-8"))
    assert package["version"] == lock["version"] == lock["packages"][""]["version"] == mop.__version__


def test_the_mop_grammar_knows_the_words_of_statements_in_words():
    from mop import natural

    repo = grammar("mop.tmLanguage.json")["repository"]
    define = re.findall(r"\(([A-Z]+)\)", repo["define"]["match"])
    assert words(repo["words"]["match"]) | set(define) == natural.WORDS - set(natural.ADVERBS)
    assert set(define) == set(natural.LABEL_WORDS)
    assert words(repo["adverbs"]["match"]) == set(natural.ADVERBS)
    assert repo["words"]["match"].startswith("(?i)") and repo["adverbs"]["match"].startswith("(?i)")
