"""The promise every fuzz target checks, and the mutations it feeds them.

README.md promises that bad input of any kind ends in our own message at its
place (`file:line:col: error: …`, or a byte offset for bytecode) with exit
status 1, and that no input makes a tool raise a traceback, warn from numpy,
hang, fill memory or leave a half-written file behind. A fuzz target hands
`mopc` one mutated input and checks exactly that, in-process, through the
command line's own `main()`:

* the exit status is 0 or 1 (argparse's 2 included as a failure);
* with 1, standard error starts with a located error;
* no exception escapes, and every warning is an error (so a numpy
  `RuntimeWarning` fails the example at the operation that raised it);
* each call finishes within `MOP_FUZZ_SECONDS` (SIGALRM) and within
  `MOP_FUZZ_MEMORY` MiB of address space more than it started with (a soft
  RLIMIT_AS, put back afterwards), so a hang or a runaway allocation is a
  finding like any other;
* a command that fails leaves no file behind in the folder it wrote to.

The inputs are seeds (tests/fuzz/seeds/, copied from examples/ and the golden
cases) changed by a short list of byte mutations that hypothesis draws and
shrinks: a failure comes out as the seed and the few edits that break it."""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import resource
import shutil
import signal
import warnings
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from hypothesis import strategies as st

from mop.check import INSTRUCTIONS
from mop.expr import CONSTANTS, FUNCTIONS
from mop.rates import BUILTIN
from mop.runtime.opcodes import OPCODES, SHADING_MODES

SEEDS = Path(__file__).parent / "seeds"
FOUND = Path(__file__).parent / "found"

# A mutated input is kept this small: every tool must handle a few kilobytes in
# seconds, and a bigger input only makes each example slower.
MAX_INPUT = 64 * 1024


def seconds_per_call() -> float:
    return float(os.environ.get("MOP_FUZZ_SECONDS", "30"))


def memory_per_call() -> int:
    """Bytes of address space a call may add to the process."""
    return int(float(os.environ.get("MOP_FUZZ_MEMORY", "1536")) * 1024 * 1024)


class BrokenPromise(AssertionError):
    """What a fuzz target found: the input broke the promise."""


class TooSlow(BaseException):
    """Raised by the alarm inside the call that overran; a BaseException so
    that no `except Exception` on the way out can swallow it."""


# ------------------------------------------------------------------ seeds

@cache
def seeds(kind: str) -> tuple[bytes, ...]:
    """The seed inputs of a kind ("body", "motion", "mop"), in a fixed order."""
    return tuple(p.read_bytes() for p in sorted((SEEDS / kind).iterdir()) if p.is_file())


BODIES = ("flaps.body", "finger.body", "hand.body", "palm.body")


def bodies_into(folder: Path) -> None:
    """The bodies that the seed programs load, beside them."""
    for name in BODIES:
        shutil.copy(SEEDS / "body" / name, folder / name)


# -------------------------------------------------------------- mutations

def _words(names) -> list[bytes]:
    return sorted({n.encode() for n in names})


# Tokens that reach the corners of the languages (their words taken from the
# tables that define them, so that a new instruction is fuzzed too): numbers at and past every
# limit, the characters the lexers care about, words that open and close.
COMMON_TOKENS = [
    b"1e308", b"1e309", b"5e-324", b"1e-320", b"-1e308", b"1e999", b"1e15", b"1e16", b"nan", b"NaN", b"inf", b"-inf", b"0",
    b"-0", b"0.0", b"-1", b"1000000", b"1000001", b"2147483648", b"4294967296", b"9" * 40, b"9" * 4400,
    b"0x10", b"1_000", b"1e", b".", b"..", b"+", b"-", b"*", b"/", b"^", b"(", b")", b",", b";", b":",
    b"=", b'"', b"#", b"\n", b"\r\n", b"\r", b"\t", b" ", b"\x00", b"\xff", b"\xef\xbb\xbf",
    b"\xed\xa0\x80", b"\xe2\x86\x91", b"^", b"\xf0\x9d\x84\x9e", b"\x0c", b"\x85",
]
TOKENS = {
    "body": COMMON_TOKENS + [
        b"NAME=", b"FATHER=", b"BROTHER=", b"COLOR=", b"TOUCH=", b"POINTS", b"POLYGONS", b"AXIS", b"END",
        b"END FLAP1", b"FLAP1", b"FLAP2", b"\xe2\x86\x913", b"^1", b"+1", b"-1", b"1 2 3", b"1 1 1",
        b"AXIS 1 1F", b"999999999", b"1000000000", b"CLOSE=1e999", b"NAME=FLAP1\n",
    ],
    "motion": COMMON_TOKENS + _words(op.mnemonic for op in OPCODES) + _words(SHADING_MODES) + [
        b"ON", b"OFF", b"FLAP2", b"F1", b'"flaps.body"', b'"finger.body"',
        b'"/dev/zero"', b'"."', b'"fuzz.motion"', b"#@ 1:1", b"#@", b"MOVE FLAP2 1e308 0 0\n",
        b"RESOLUTION 16384 16384", b"RESOLUTION 0 1", b"CLIP 0 1", b"CAMERA 0 0 0 0 0 0",
    ],
    "mop": COMMON_TOKENS + _words(INSTRUCTIONS) + _words(BUILTIN) + _words(CONSTANTS)
    + [f"{name}(".encode() for name in FUNCTIONS] + [
        b"BEGIN", b"END", b"BEGIN\n", b"\nEND\n", b"FRAMES 1000000", b"T", b"FIRST", b"LAST",
        b'"finger.body"', b'"hand.body"', b'"F1"', b'"PALM"', b"FADE",
        b"1,10 ", b"1, 1000000 ", b"A:", b"A", b"B", b"LAB:", b"LAB", b"(A, B)", b"SIN(1e308*10)",
        b"1+" * 60, b"(" * 60, b"SIN(" * 60, b"X: BEGIN\n" * 10,
    ],
}
TOKENS["mob"] = [b"\x00", b"\xff", b"\x7f", b"\x80", b"\x00\x00\x00\x00", b"\xff\xff\xff\xff",
                 b"\x00\x00\x80\x7f", b"\x00\x00\xc0\x7f", b"\x00\x00\x00\x00\x00\x00\xf0\x7f",
                 b"\x00\x00\x00\x00\x00\x00\xf8\x7f", b"MOB", b"\x01\x00", b"\xff\xff\xff\x7f"]


@dataclass(frozen=True)
class Edit:
    """One change to an input: `kind` at `at` (taken modulo the length)."""

    kind: str
    at: int
    size: int
    piece: bytes


EDIT_KINDS = ("insert", "delete", "replace", "flip", "duplicate", "truncate", "splice")


def edits(kind: str) -> st.SearchStrategy[list[Edit]]:
    token = st.sampled_from(TOKENS[kind])
    edit = st.builds(Edit, st.sampled_from(EDIT_KINDS), st.integers(0, 1 << 20), st.integers(1, 64),
                     st.one_of(token, st.binary(min_size=1, max_size=8)))
    return st.lists(edit, min_size=1, max_size=8)


def apply(data: bytes, change: list[Edit], others: tuple[bytes, ...] = ()) -> bytes:
    """The seed after the edits, cut to MAX_INPUT."""
    for e in change:
        at = e.at % (len(data) + 1)
        if e.kind == "insert":
            data = data[:at] + e.piece + data[at:]
        elif e.kind == "delete":
            data = data[:at] + data[at + e.size:]
        elif e.kind == "replace":
            data = data[:at] + e.piece + data[at + len(e.piece):]
        elif e.kind == "flip" and data:
            at = e.at % len(data)
            data = data[:at] + bytes([data[at] ^ (1 << (e.size % 8))]) + data[at + 1:]
        elif e.kind == "duplicate":
            data = data[:at] + data[at:at + e.size * 8] * (1 + e.size % 4) + data[at:]
        elif e.kind == "truncate":
            data = data[:at]
        elif e.kind == "splice" and others:
            other = others[e.size % len(others)]
            start = e.at % (len(other) + 1)
            data = data[:at] + other[start:start + e.size * 4] + data[at:]
        data = data[:MAX_INPUT]
    return data


def mutated(kind: str) -> st.SearchStrategy[bytes]:
    """A seed of `kind` with a few edits; seeds first, so shrinking ends at a
    seed and the fewest, smallest edits that still break the promise."""
    language = "mop" if kind == "lsp" else kind
    pool = mob_seeds() if kind == "mob" else seeds(language)
    return st.tuples(st.sampled_from(pool), edits(language)).map(lambda drawn: apply(*drawn, pool))


@cache
def mob_seeds() -> tuple[bytes, ...]:
    """Bytecode seeds: the MOTION seeds assembled, and a few MOP seeds
    compiled with their source maps, by the tools themselves (so they follow
    the format of the day)."""
    import tempfile

    out = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        bodies_into(folder)
        for i, text in enumerate(seeds("motion")):
            (folder / f"s{i}.motion").write_bytes(text)
            if call(["asm", str(folder / f"s{i}.motion"), "-o", str(folder / f"s{i}.mob")]).status == 0:
                out.append((folder / f"s{i}.mob").read_bytes())
        for name in ("paper_rotfin.mop", "camera_orbit.mop", "fades.mop"):
            shutil.copy(SEEDS / "mop" / name, folder / name)
            if call(["compile", "-g", str(folder / name), "-o", str(folder / f"{name}.mob")]).status == 0:
                out.append((folder / f"{name}.mob").read_bytes())
    assert out, "no bytecode seed could be made"
    return tuple(out)


# ----------------------------------------------------------------- a call

@dataclass
class Outcome:
    argv: list[str]
    status: int
    stdout: str
    stderr: str


@contextlib.contextmanager
def bounded():
    """Time and memory bounds around one call, and every warning an error."""
    seconds, extra = seconds_per_call(), memory_per_call()

    def overran(signum, frame):
        raise TooSlow(f"took longer than {seconds:g} s")

    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    with open("/proc/self/statm") as f:
        in_use = int(f.read().split()[0]) * resource.getpagesize()
    limit = in_use + extra if hard == resource.RLIM_INFINITY else min(hard, in_use + extra)
    old = signal.signal(signal.SIGALRM, overran)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
        signal.signal(signal.SIGALRM, old)


def call(argv: list[str]) -> Outcome:
    """`mopc ARGV` in this process, as bounded(); an exception that escapes
    main() is a BrokenPromise naming it."""
    from mop.cli import main

    out, err = io.StringIO(), io.StringIO()
    try:
        with bounded(), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            status = main(argv)
    except SystemExit as stop:  # argparse's usage errors
        status = stop.code if isinstance(stop.code, int) else 1
    except TooSlow as slow:
        raise BrokenPromise(f"mopc {' '.join(argv)}: {slow}") from None
    except MemoryError:
        raise BrokenPromise(f"mopc {' '.join(argv)}: used more than {memory_per_call() >> 20} MiB") from None
    except BaseException as exc:
        raise BrokenPromise(f"mopc {' '.join(argv)} raised {type(exc).__name__}: {exc}\n{err.getvalue()}") from exc
    return Outcome(argv, status, out.getvalue(), err.getvalue())


# A report's first line names its place: file:line:col; in a bytecode file,
# the byte that fails the loader or the instruction that fails at run time;
# or — for a fault of the whole input, such as a film with no frame to draw —
# the input file itself; then `error:` and the message.
LOCATED = re.compile(r"^(?:.+?:\d+:\d+: error: \S|.+?: error: at byte \d+: \S"
                     r"|.+?: instruction \d+(?: \([A-Z]+\))?: error: \S)")


def _located(line: str, argv: list[str]) -> bool:
    return bool(LOCATED.match(line)) or (len(argv) > 1 and line.startswith(f"{argv[1]}: error: "))


def kept(outcome: Outcome) -> Outcome:
    """The promise on the outcome of one call; the outcome if it holds."""
    said = f"mopc {' '.join(outcome.argv)} (exit {outcome.status}):\n{outcome.stderr[:2000]}"
    if outcome.status not in (0, 1):
        raise BrokenPromise(f"exit status {outcome.status}, not 0 or 1: {said}")
    if "Traceback" in outcome.stderr:
        raise BrokenPromise(f"a traceback: {said}")
    if outcome.status == 1:
        first = next((line for line in outcome.stderr.splitlines() if ": error: " in line), "")
        if not _located(first, outcome.argv):
            raise BrokenPromise(f"exit 1 without a located error: {said}")
    return outcome


def files_in(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


def no_leftovers(before: set[str], folder: Path, argv: list[str]) -> None:
    """A failed command writes nothing: no output, no hidden part file."""
    left = files_in(folder) - before
    if left:
        raise BrokenPromise(f"mopc {' '.join(argv)} failed but left {sorted(left)}")


def finite_json_lines(path: Path) -> None:
    """A state dump is JSON, one object a line, and holds no Infinity or NaN."""
    def refuse(constant):
        raise BrokenPromise(f"{path.name} holds {constant}, which is not JSON")

    for line in path.read_text(encoding="utf-8").splitlines():
        json.loads(line, parse_constant=refuse)


def save(target: str, data: bytes, why: str, suffix: str) -> Path:
    """A finding, as a file under tests/fuzz/found/ beside a note of what it broke."""
    import hashlib

    FOUND.mkdir(exist_ok=True)
    name = f"{target}-{hashlib.sha1(data).hexdigest()[:12]}{suffix}"
    (FOUND / name).write_bytes(data)
    (FOUND / (name + ".txt")).write_text(why + "\n", encoding="utf-8")
    return FOUND / name


# ------------------------------------------------------------- shrinking

def signature(exc: BaseException) -> str:
    """What kind of failure an exception is, so that shrinking keeps to one
    failure and does not wander into another: its class, the promise broken,
    and the exception the tool raised, if it raised one."""
    text = str(exc)
    raised = re.search(r"raised (\w+)", text)
    head = re.sub(r"mopc [^:]*: ", "", text.splitlines()[0] if text else "")
    # Which message came without its place: the words of its first error.
    said = re.search(r"error: ([^'\d]{0,40})", text.split("\n", 1)[1]) if "\n" in text else None
    return (f"{type(exc).__name__}|{head.split(':')[0][:40]}|{raised[1] if raised else ''}|"
            f"{said[1] if said and 'without a located error' in head else ''}")


def minimize(data: bytes, fails, seconds: float = 60.0) -> bytes:
    """A smaller input that still fails the same way (`fails(candidate)` says
    whether it does): whole lines, then ever smaller runs of bytes, taken out
    while the failure stays — delta debugging, within `seconds`."""
    import time

    until = time.monotonic() + seconds

    def pieces_out(parts: list[bytes]) -> list[bytes]:
        chunk = max(1, len(parts) // 2)
        while chunk >= 1 and time.monotonic() < until:
            i, changed = 0, False
            while i < len(parts) and time.monotonic() < until:
                candidate = parts[:i] + parts[i + chunk:]
                if fails(b"".join(candidate)):
                    parts, changed = candidate, True
                else:
                    i += chunk
            if not changed:
                chunk //= 2
        return parts

    data = b"".join(pieces_out(data.splitlines(keepends=True)))
    return b"".join(pieces_out([bytes([b]) for b in data]))
