"""Golden-output tests for the MOP compiler: each folder in tests/golden/ holds a
program (`prog.mop`, its bodies in `_bodies/`) beside what the compiler must
make of it:

    expected.motion       the MOTION text (`mopc compile --emit motion`)
    expected.dis          the disassembly of its bytecode with the source map (-g)
    expected.diagnostics  every error, as `mopc check` prints them

`pytest --update-golden` rewrites them after an intended change; review the
diff. A mismatch writes `<file>.actual` beside the expected one."""

from __future__ import annotations

from pathlib import Path

import pytest

from mop.compile import analyse
from mop.runtime.bytecode import decode, encode
from mop.runtime.dis import disassemble

GOLDEN = Path(__file__).parent / "golden"
CASES = sorted(p for p in GOLDEN.iterdir() if (p / "prog.mop").is_file())


def outputs(case: Path) -> dict[str, str]:
    text = (case / "prog.mop").read_text(encoding="utf-8")
    result = analyse(text, "prog.mop", base=case)
    out = {"expected.diagnostics": "".join(e.format() + "\n" for e in result.errors)}
    if not result.errors:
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
        if want != got:
            actual.write_text(got if got is not None else "", encoding="utf-8")
            mismatched.append(name)
        elif actual.exists():
            actual.unlink()
    assert not mismatched, (f"{case.name}: {', '.join(mismatched)} differ; see the .actual files, "
                            "and run pytest --update-golden if the change is intended")
