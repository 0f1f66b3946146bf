"""Golden-output tests for the MOP compiler: each folder in tests/golden/ holds a
program (`prog.mop`, its bodies in `_bodies/`) beside what the compiler must
make of it:

    expected.motion       the MOTION text (`mopc compile --emit motion`)
    expected.dis          the disassembly of its bytecode with the source map (-g)
    expected.diagnostics  every error and warning, as `mopc check` prints them

`pytest --update-golden` rewrites them after an intended change; review the
diff. A mismatch writes `<file>.actual` beside the expected one.

The MOTION text spells every number exactly (dis must round-trip), so a value
that went through `cos` or numpy's BLAS shows its last bits, and those differ
from CPU to CPU (docs/testing.md). Numbers are therefore compared to ten
significant digits, as the teletype prints them; every other character of the
text, and every number of the diagnostics, must be the same."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from mop.compile import analyse
from mop.runtime.bytecode import decode, encode
from mop.runtime.dis import disassemble

GOLDEN = Path(__file__).parent / "golden"
CASES = sorted(p for p in GOLDEN.iterdir() if (p / "prog.mop").is_file())

# Rounding noise seen when another CPU's cos or BLAS was simulated is below
# 1e-14 of a value; a change of the compiler's arithmetic is far above this.
TOLERANCE = 1e-10


def same_up_to_rounding(want: str, got: str) -> bool:
    """The same text, word for word, except that numbers may differ by
    TOLERANCE (relative, or absolute near zero)."""
    want_lines, got_lines = want.splitlines(), got.splitlines()
    if len(want_lines) != len(got_lines):
        return False
    for a, b in zip(want_lines, got_lines):
        words_a, words_b = a.split(" "), b.split(" ")
        if len(words_a) != len(words_b):
            return False
        for x, y in zip(words_a, words_b):
            if x == y:
                continue
            try:
                fx, fy = float(x), float(y)
            except ValueError:
                return False
            if not math.isclose(fx, fy, rel_tol=TOLERANCE, abs_tol=TOLERANCE):
                return False
    return True


def agrees(name: str, want: str | None, got: str | None) -> bool:
    if want == got:
        return True
    return name != "expected.diagnostics" and want is not None and got is not None \
        and same_up_to_rounding(want, got)


def outputs(case: Path) -> dict[str, str]:
    text = (case / "prog.mop").read_text(encoding="utf-8")
    result = analyse(text, "prog.mop", base=case)
    out = {"expected.diagnostics": "".join(e.format() + "\n" for e in result.diagnostics)}
    if not result.errors:  # a program with warnings only compiles
        out["expected.motion"] = disassemble(result.instructions())
        out["expected.dis"] = disassemble(decode(encode(result.instructions(origins=True))))
    return out


def test_there_are_enough_cases():
    assert len(CASES) >= 30


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_golden(case: Path, update_golden: bool):
    produced = outputs(case)
    if update_golden:
        for name in ("expected.motion", "expected.dis", "expected.diagnostics"):
            path = case / name
            if name in produced:
                path.write_text(produced[name], encoding="utf-8")
            elif path.exists():
                path.unlink()
        return
    mismatched = []
    for name in ("expected.motion", "expected.dis", "expected.diagnostics"):
        path = case / name
        want = path.read_text(encoding="utf-8") if path.exists() else None
        got = produced.get(name)
        actual = path.with_name(name + ".actual")
        if not agrees(name, want, got):
            actual.write_text(got if got is not None else "", encoding="utf-8")
            mismatched.append(name)
        elif actual.exists():
            actual.unlink()
    assert not mismatched, (f"{case.name}: {', '.join(mismatched)} differ; see the .actual files, "
                            "and run pytest --update-golden if the change is intended")


def test_numbers_may_differ_only_by_rounding_noise():
    want = "ROTATE F1 1 2.202456766718091  #@ prog.mop:5:1\nDISPLAY\n"
    # The last digits as another CPU's cos gives them: the same program.
    assert agrees("expected.motion", want, want.replace("2.202456766718091", "2.202456766718086"))
    assert agrees("expected.dis", "MOVE A 0 1e-17 0\n", "MOVE A 0 -1e-17 0\n")
    # A change the compiler's arithmetic would make, or any other change of the text, is not.
    for changed in (want.replace("2.202456766718091", "2.2024567"), want.replace("F1 1", "F1 2"),
                    want.replace("F1", "F2"), want.replace("5:1", "6:1"), want + "DISPLAY\n",
                    want.replace("  #@", " #@")):
        assert not agrees("expected.motion", want, changed), changed
    assert not agrees("expected.diagnostics", "value 1 is -1\n", "value 1 is -1.0000000000000002\n")
    assert not agrees("expected.motion", want, None)
