"""The language server's answers without a client: `mop.lsp.analysis`, on the
golden programs and on a program that uses every kind of name."""

from __future__ import annotations

import random
from dataclasses import dataclass
from pathlib import Path

import pytest

from mop.check import RESERVED
from mop.compile import analyse as compiler_analyse
from mop.expr import ARITY, FUNCTIONS
from mop.lsp.analysis import analyse
from mop.lsp.bodies import analyse_body
from mop.lsp.incremental import Parser, shifted
from mop.lsp.navigation import RenameError
from mop.lsp.positions import Lines
from mop.lsp.vocabulary import STATEMENT_WORDS, signature, sparkline
from mop.parse import parse
from mop.rates import BUILTIN
from mop.runtime.dis import disassemble
from mop.runtime.errors import Span

from .conftest import FINGER, HAND, PROGRAMS, place


def same_parse(text: str, parser: Parser | None = None) -> None:
    parser = parser or Parser()
    program, errors, _ = parser.parse(text, "prog.mop")
    want, want_errors = parse(text, "prog.mop")
    assert program.items == want.items
    assert [(e.message, e.span) for e in errors] == [(e.message, e.span) for e in want_errors]


@pytest.fixture
def hand(work: Path):
    return analyse(HAND, str(work / "hand.mop"))


# ---------------------------------------------------------------- the incremental parse

@pytest.mark.parametrize("case", PROGRAMS, ids=[p.parent.name for p in PROGRAMS])
def test_the_incremental_parse_is_the_compilers(case: Path):
    same_parse(case.read_text(encoding="utf-8"))


@pytest.mark.parametrize("case", PROGRAMS, ids=[p.parent.name for p in PROGRAMS])
def test_the_analysis_is_the_compilers(case: Path):
    text = case.read_text(encoding="utf-8")
    mine = analyse(text, "prog.mop", case.parent).compiled
    theirs = compiler_analyse(text, "prog.mop", case.parent)
    assert [(e.message, e.span) for e in mine.errors] == [(e.message, e.span) for e in theirs.errors]
    if not theirs.errors:
        assert disassemble(mine.instructions()) == disassemble(theirs.instructions())


def test_edits_reuse_the_cache_and_still_parse_as_the_compiler_does():
    text = "\n".join(p.read_text(encoding="utf-8") for p in PROGRAMS[:12])
    parser = Parser()
    rng = random.Random(7)
    for _ in range(40):
        lines = text.split("\n")
        i = rng.randrange(len(lines))
        choice = rng.random()
        if choice < 0.3:
            lines.insert(i, rng.choice(["", "# note", "X = 1,", "1, 2 ROTATE \"F1\", 1, 5", "BEGIN", "END"]))
        elif choice < 0.6:
            del lines[i]
        else:
            lines[i] = lines[i] + rng.choice([",", " + 1", ";", " (", '"'])
        text = "\n".join(lines)
        same_parse(text, parser)


def test_a_continued_line_makes_one_unit():
    parser = Parser()
    text = "1, 2,\n\n  # a comment between\n  SINE ROTATE \"F1\", 1,\n  30\nN = 1\n"
    _, errors, units = parser.parse(text, "p.mop")
    assert errors == []
    assert [(u.start, u.end) for u in units if u.items] == [(1, 5), (6, 6)]


def test_places_move_by_the_fields_of_any_node():
    # A node class the parser does not have yet: its spans move with no change to the shifter.
    @dataclass(frozen=True, slots=True)
    class Note:
        text: str
        span: Span
        about: tuple
        extra: object = None

    inner = parse("A = 1 + B\n", "p.mop")[0].items[0]
    note = Note("n", Span("p.mop", 1, 1, 1, 4), (inner,), Span("p.mop", 2, 3))
    moved = shifted(note, 10)
    assert (moved.span.line, moved.span.end_line, moved.extra.line, moved.extra.end_line) == (11, 11, 12, None)
    assert moved.about == (parse("\n" * 10 + "A = 1 + B\n", "p.mop")[0].items[0],)
    assert moved.text == "n" and note.span.line == 1


# ---------------------------------------------------------------- positions

def test_lines_convert_to_utf16_and_back():
    lines = Lines('A = 1  # 𝄞 and ↑\n"𝄞" x')
    assert lines.to_lsp(1, 10) == (0, 9)
    assert lines.to_lsp(1, 11) == (0, 11)  # past the clef: two UTF-16 units
    assert lines.from_lsp(0, 11) == (1, 11)
    assert lines.to_lsp(2, 5) == (1, 5)
    assert Lines("𝄞x", "utf-8").to_lsp(1, 2) == (0, 4)
    assert Lines("𝄞x", "utf-32").from_lsp(0, 1) == (1, 2)


# ---------------------------------------------------------------- hovers

def test_hover_on_an_instruction(hand):
    text = hand.hover(*place(HAND, "ROTATE", 2))
    assert text.startswith("**ROTATE object, axis, degrees**")
    assert "- frames 76–175 (100 frames) at rate B, ROTATE PALM axis 1 by 30°" in text


def test_hover_on_routine_members_names_the_call(hand):
    text = hand.hover(*place(HAND, 'ROTATE "F2"'))
    assert "frames 10–15 (6 frames), ROTATE F2 axis 1 by 50° — via ROTFIN at line 9" in text


def test_hover_on_a_routine_that_no_call_reaches(work):
    text = 'LOAD "finger.body"\nR(X): ROTATE "F1", 1, X\n'
    a = analyse(text, str(work / "r.mop"))
    assert "not called" in a.hover(*place(text, "R("))
    assert "Never runs" in a.hover(*place(text, "ROTATE"))


def test_hover_on_rates(hand, work):
    text = hand.hover(*place(HAND, "B ROTATE"))
    assert "B: TABLE 0, .2, .6, 1, .6, .2, 0" in text
    line = 'R: RATE T\n1, 9, R ROTATE "F1", 1, 1\n1, 9, SLOWOUT ROTATE "F1", 1, 1\n'
    a = analyse('LOAD "finger.body"\n' + line, str(work / "r.mop"))
    rising = a.hover(3, 7)
    assert "`▁" in rising and "█`" in rising
    assert "1 − T" in a.hover(4, 8)


def test_sparkline_follows_the_curve():
    assert sparkline(BUILTIN["LINEAR"], 8) == "████████"
    sine = sparkline(BUILTIN["SINE"], 9)
    assert sine[0] == sine[-1] and sine[0] in "▁▂" and sine[4] == "█"


def test_hover_on_objects_positions_globals_and_parameters(hand):
    palm = hand.hover(*place(HAND, '"PALM"', 2))
    assert "**PALM** — object (finger.body, line 4)" in palm and "axis 2: OPEN = 0°, TURNED = 90°" in palm
    assert hand.hover(*place(HAND, '"TURNED"', 3)) == "**TURNED** = 90° — named position of PALM axis 2"
    assert hand.hover(*place(HAND, "N + 50")) == "**N** = 10 — global (line 3)"
    assert "parameter 2 of ROTFIN" in hand.hover(*place(HAND, "C\n"))
    assert "first frame" in hand.hover(*place(HAND, "FIRST"))


def test_signatures_come_from_the_checkers_table():
    assert signature("ROTATE") == "ROTATE object, axis, degrees"
    assert signature("CAMERA") == "CAMERA ex, ey, ez, cx, cy, cz [, fov [, ux, uy, uz]]"
    assert signature("begin").startswith("[label:] [period] BEGIN")
    assert set(STATEMENT_WORDS) | {"DISPLAY", "READ", "ANGLE", "TOGO", "WHERE"} == set(RESERVED)
    assert set(FUNCTIONS) == set(ARITY)


# ---------------------------------------------------------------- completion

def labels(items) -> set[str]:
    return {c.label for c in items}


def test_completion_in_an_instruction_slot(work):
    text = HAND + "1, 10 R"
    a = analyse(text, str(work / "c.mop"))
    items = a.completion(*place(text, "1, 10 R", 7))
    assert {"ROTATE", "ROTFIN", "RATE", "N", "B", "SINE", "PI"} <= labels(items)
    first = {c.label for c in items if c.sort == "0"}
    assert "ROTATE" in first and "ROTFIN" in first and "N" not in first


def test_completion_of_rates_after_the_period(work):
    text = HAND + "1, 10, "
    a = analyse(text, str(work / "c.mop"))
    assert labels(a.completion(*place(text, "1, 10, ", 7))) == {"LINEAR", "SINE", "SLOWIN", "SLOWOUT", "B"}


def test_completion_inside_strings(work):
    text = HAND + 'X = ANGLE("'
    a = analyse(text, str(work / "c.mop"))
    assert labels(a.completion(*place(text, 'ANGLE("', 7))) == {"PALM", "F1", "F2", "F3"}
    text = HAND + 'SHADING "'
    a = analyse(text, str(work / "c.mop"))
    assert labels(a.completion(*place(text, 'SHADING "', 9))) == {"SMOOTH", "FLAT", "WIRE"}
    text = HAND + 'ANTIALIAS "'
    a = analyse(text, str(work / "c.mop"))
    assert labels(a.completion(*place(text, 'ANTIALIAS "', 11))) == {"ON", "OFF"}
    text = 'LOAD "'
    a = analyse(text, str(work / "c.mop"))
    assert labels(a.completion(1, 7)) == {"finger.body"}
    text = HAND + '1, 2 POSITION "F2", 1, "C'
    a = analyse(text, str(work / "c.mop"))
    assert labels(a.completion(*place(text, '"C', 2))) == {"OPEN", "CLOSED"}


def test_completion_of_axes_and_nothing_in_comments(work):
    text = HAND + '1, 2 ROTATE "PALM", '
    a = analyse(text, str(work / "c.mop"))
    axes = a.completion(*place(text, '"PALM", ', 8, nth=2))
    assert labels(axes) == {"1", "2"}
    assert a.completion(*place(HAND, "# turn", 3)) == []


def test_completion_offers_the_parameters_of_the_routine_around(hand):
    assert {"A", "C"} <= labels(hand.completion(*place(HAND, "A\n")))
    assert "A" not in labels(hand.completion(*place(HAND, "30\n")))


# ---------------------------------------------------------------- navigation

def test_definitions(hand, work):
    [d] = hand.definition(*place(HAND, "ROTFIN 45"))
    assert (d.span.line, d.span.col) == (5, 1)
    [d] = hand.definition(*place(HAND, "B ROTATE"))
    assert (d.span.line, d.span.col) == (2, 1)
    [d] = hand.definition(*place(HAND, "A\n"))
    assert (d.span.line, d.span.col) == (5, 8)
    [d] = hand.definition(*place(HAND, '"F2"', 1))
    assert Path(d.file) == work / "finger.body" and d.span.line == 33
    [d] = hand.definition(*place(HAND, '"TURNED"', 1))
    assert Path(d.file) == work / "finger.body" and d.span.line == 19


def test_references(hand, work):
    found = hand.references(*place(HAND, '"PALM"', 1))
    assert [(Path(r.file).name, r.span.line) for r in found] == [("finger.body", 4), ("hand.mop", 4), ("hand.mop", 10)]
    assert [r.span.line for r in hand.references(*place(HAND, "B:"), include_declaration=False)] == [4]


def test_rename_labels_and_globals(hand):
    edits = hand.rename(*place(HAND, "ROTFIN 45"), "CURL")[hand.file]
    assert sorted((s.line, s.col) for s, _ in edits) == [(5, 1), (9, 11)]
    edits = hand.rename(*place(HAND, "N, N"), "START")[hand.file]
    assert sorted((s.line, s.col) for s, _ in edits) == [(3, 1), (9, 1), (9, 4)]
    for bad, why in (("ROTATE", "reserved"), ("2X", "not a name"), ("A", "already used"), ("SINE", "meaning")):
        with pytest.raises(RenameError, match=why):
            hand.rename(*place(HAND, "N ="), bad)
    with pytest.raises(RenameError):
        hand.rename(*place(HAND, '"PALM"', 1), "HAND")


def test_a_parameter_hides_a_global_of_the_same_name(work):
    text = 'LOAD "finger.body"\nA = 5\nR(A): ROTATE "F1", 1, A\n1, 2 R 3\n1, 2 ROTATE "F2", 1, A\n'
    a = analyse(text, str(work / "p.mop"))
    edits = a.rename(*place(text, "A ="), "G")[a.file]
    assert sorted((s.line, s.col) for s, _ in edits) == [(2, 1), place(text, "1, A", 3, nth=1)]


# ---------------------------------------------------------------- the rest

def test_symbols(hand, work):
    assert [(s.name, s.kind) for s in hand.symbols()] == [("B", "rate"), ("N", "global"), ("ROTFIN", "routine")]
    text = 'LOAD "finger.body"\nBEGIN\n  L: 1, 2 ROTATE "F1", 1, 1\nEND\n'
    [group] = analyse(text, str(work / "g.mop")).symbols()
    assert group.kind == "group" and [c.name for c in group.children] == ["L"]


def test_semantic_tokens_cover_broken_statements_too(work):
    text = HAND + '1, 2 ROTATE "F1", 1 30  # broken\n'
    a = analyse(text, str(work / "t.mop"))
    tokens = {(t.line, t.col): (t.type, t.modifiers) for t in a.semantic_tokens()}
    line = HAND.count("\n") + 1
    assert tokens[(line, 6)] == ("keyword", ())
    assert tokens[(line, 25)][0] == "comment"
    assert tokens[place(HAND, "ROTFIN(")] == ("function", ("declaration",))
    assert tokens[place(HAND, "B ROTATE")] == ("enumMember", ())
    assert tokens[place(HAND, "BEGIN")] == ("keyword", ())
    data = a.encoded_semantic_tokens()
    assert len(data) == 5 * len(tokens)


def test_inlay_hints(hand):
    hints = {(h.line, h.label) for h in hand.inlay_hints()}
    assert hints == {(9, "A:"), (9, "C:"), (6, "frames 10–60"), (7, "frames 10–15")}
    assert hand.inlay_hints(1, 5) == []


def test_hints_of_a_recursive_routine_are_summed_up():
    case = next(p for p in PROGRAMS if p.parent.name == "recursive_walk")
    text = case.read_text(encoding="utf-8")
    a = analyse(text, "prog.mop", case.parent)
    hints = [h.label for h in a.inlay_hints() if h.kind == "frames"]
    assert hints[0] == "frames 1–3, 7–9, 13–15"


def test_bodies():
    text = FINGER.read_text(encoding="utf-8")
    b = analyse_body(text, "finger.body")
    assert b.errors == []
    assert [(s.name, [c.name for c in s.children]) for s in b.symbols()][:2] == [
        ("PALM", ["AXIS 1", "AXIS 2"]), ("F1", ["AXIS 1"])]
    broken = analyse_body(text.replace("FATHER=F2", "FATHER=F9"), "finger.body")
    assert [e.message for e in broken.errors] == ["unknown father 'F9'"]


def test_a_compiler_failure_is_kept_to_the_analysis(monkeypatch, work):
    import mop.lsp.analysis as analysis

    def boom(*args):
        raise RuntimeError("boom")

    monkeypatch.setattr(analysis, "schedule", boom)
    a = analyse(HAND, str(work / "hand.mop"))
    assert a.internal_error == "RuntimeError: boom"
    assert [s.name for s in a.symbols()] == ["B", "N", "ROTFIN"]
    assert "frames" not in a.hover(*place(HAND, "ROTATE", 2))


def test_the_quick_fixes_read_the_suggestion_the_checker_writes():
    from mop.runtime.errors import did_you_mean as suggest
    from mop.lsp.fixes import suggestion

    assert suggestion("unknown object 'PALMM'" + suggest("PALMM", ["PALM", "F1"])) == ("PALMM", "PALM")
    assert suggestion("axis 2 of 'PALM' has no named position 'TURNEDD'" + suggest("TURNEDD", ["TURNED"])
                      + " (in TOPOS called at line 3)") == ("TURNEDD", "TURNED")
    assert suggestion("unknown object 'XYZ'" + suggest("XYZ", ["PALM"])) is None


def test_a_syntax_only_analysis_keeps_its_names_and_tokens_from_one_edit_to_the_next(work, monkeypatch):
    # Past the size of a full analysis the table of names and the tokens are kept statement by
    # statement (document.Memos); after any edit they must equal those worked out afresh.
    import mop.lsp.analysis as analysis
    from mop.lsp.document import Memos

    monkeypatch.setattr(analysis, "FULL_ANALYSIS_CHARACTERS", 100)
    file = str(work / "hand.mop")
    parser, memos = Parser(), Memos()
    rng = random.Random(18)
    text = HAND + "".join(PROGRAMS[i].read_text(encoding="utf-8") for i in range(3))
    edits = [lambda t: t, lambda t: t.replace("30", "31", 1), lambda t: "\n" + t,
             lambda t: t.replace("END", "", 1), lambda t: t.replace("END", "END\nEND", 1),
             lambda t: t.replace("ROTATE", "ROTATE )", 1), lambda t: "X = 1\n" + t[:len(t) // 2] + "\n" + t[len(t) // 2:]]
    for step in range(12):
        text = edits[step % len(edits)](text) if step < len(edits) else \
            "\n".join(rng.sample(text.split("\n"), len(text.split("\n"))))
        kept = analyse(text, file, work, parser, memos=memos)
        fresh = analyse(text, file, work, Parser())
        assert kept.partial and fresh.partial
        assert kept.refs == fresh.refs
        assert kept.encoded_semantic_tokens() == fresh.encoded_semantic_tokens()  # the latter has no memo: whole
        lines = text.split("\n")
        for line in range(1, len(lines) + 1):
            for col in range(1, len(lines[line - 1]) + 2):
                assert kept.ref_at(line, col) == fresh.ref_at(line, col)
