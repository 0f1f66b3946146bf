"""docs/tutorial.md, done as a reader does it: in an empty folder, every
command typed as shown, every file written as shown, and every line the page
shows compared with what the command printed. Nothing else is put in the
folder: what the reader has, `mopc new` gave them or they typed.

The page follows a strict convention, which this test enforces (and the
tutorial explains to its reader):

```console``` — commands, each on a line that starts with "$ ", run by the
    shell (`sh -c`) in the folder. The lines under a command, up to the next
    one, are everything it prints, standard output and standard error as a
    terminal interleaves them (the output is unbuffered, so they arrive in
    the order they are written); standard input is empty. The command must
    exit with status 0, unless the last line shown is "(exit status N)".
    `cd DIR` moves the rest of the tutorial into DIR.
    Under `mopc repl …`, lines that start with "* " are the teletype's
    prompt and what is typed after it: the session runs on a pseudo-terminal,
    as when a reader types it, and the whole transcript, prompts, typed lines
    and answers, must be as shown.

```console setup``` — the installation: not run. The test runs in the
    environment those commands make: the bin folder of the Python running the
    tests first on PATH, as `activate` puts it, so `mopc` is the one installed
    there. (tests/test_wheel.py installs the wheel into a new environment.)

```body```, ```motion```, ```mop``` — a file, named by the paragraph before
    the block, which must end in one of:
      "Save this as `NAME`:"  the reader writes the block into NAME;
      "`NAME` holds:"         NAME is there already and is exactly the block;
      "From `NAME`:"          NAME is there already and holds the block's
                              lines, each run between lines of "…" as it
                              stands, in that order.
    The block's language must be that of NAME's suffix. A file the reader
    writes must be used later: named in a later command or file.

Any other block is an error, so nothing on the page goes untested.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from .conftest import ROOT

TUTORIAL = ROOT / "docs" / "tutorial.md"
FENCE = re.compile(r"^```([^\n`]*)\n(.*?)^```[ \t]*$", re.MULTILINE | re.DOTALL)
STATUS = re.compile(r"^\(exit status (\d+)\)$")
LANGUAGE = {".body": "body", ".motion": "motion", ".mop": "mop"}
INTRO = re.compile(r"(?:Save this as `(?P<save>[^`]+)`|`(?P<holds>[^`]+)` holds|From `(?P<from_>[^`]+)`):$")
ELIDED = "…"
PROMPT = "* "
ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


@dataclass
class Block:
    info: list[str]
    text: str
    line: int  # where the block starts in the tutorial
    intro: str  # the paragraph before it, on one line

    def where(self) -> str:
        return f"docs/tutorial.md:{self.line} ({' '.join(self.info) or 'plain'} block)"


@dataclass
class Command:
    line: str
    typed: list[str] = field(default_factory=list)  # teletype lines, in order
    shown: list[str] = field(default_factory=list)  # the whole output, as shown
    status: int = 0

    @property
    def teletype(self) -> bool:
        return self.line.split()[:2] == ["mopc", "repl"]


def blocks(markdown: str) -> list[Block]:
    out = []
    for m in FENCE.finditer(markdown):
        paragraphs = re.split(r"\n[ \t]*\n", markdown[:m.start()].strip())
        intro = " ".join(paragraphs[-1].split())
        out.append(Block(m[1].split(), m[2], markdown[:m.start()].count("\n") + 1, intro))
    return out


def commands(block: Block) -> list[Command]:
    found: list[Command] = []
    for line in block.text.splitlines():
        if line.startswith("$ "):
            found.append(Command(line[2:]))
            continue
        assert found, f"{block.where()}: output before any command"
        command = found[-1]
        assert command.status == 0, f"{block.where()}: lines after the exit status of $ {command.line}"
        if STATUS.match(line):
            command.status = int(STATUS.match(line)[1])
        else:
            command.shown.append(line)
            if command.teletype and line.startswith(PROMPT):
                command.typed.append(line[len(PROMPT):])
    assert found, f"{block.where()}: no commands"
    return found


def environment() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env["PYTHONUNBUFFERED"] = "1"
    return env


def run_shell(command: Command, cwd: Path) -> tuple[int, list[str]]:
    r = subprocess.run(["sh", "-c", command.line], cwd=cwd, env=environment(), stdin=subprocess.DEVNULL,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=600)
    return r.returncode, r.stdout.splitlines()


def run_teletype(command: Command, cwd: Path) -> tuple[int, list[str]]:
    """The session on a pseudo-terminal, typed a line at each prompt. A dumb
    terminal keeps prompt_toolkit to plain text (no colours, no completion
    menus) and keeps pictures out of the transcript."""
    import pexpect

    env = environment()
    env.pop("COLORTERM", None)
    env.update(TERM="dumb", PROMPT_TOOLKIT_NO_CPR="1")
    child = pexpect.spawn("sh", ["-c", command.line], cwd=str(cwd), env=env, encoding="utf-8", timeout=60,
                          dimensions=(50, 200))
    transcript = ""
    for typed in command.typed:
        child.expect_exact(PROMPT)
        transcript += child.before + PROMPT
        child.sendline(typed)
    child.expect(pexpect.EOF)
    transcript += child.before
    child.close()
    # The terminal echoes each typed line, ending it with \r\r\n; answers end in \r\n.
    lines = ANSI.sub("", transcript).replace("\r", "").splitlines()
    return child.exitstatus if child.exitstatus is not None else -(child.signalstatus or 0), lines


def run_block(block: Block, cwd: Path) -> tuple[Path, list[str]]:
    """Run a console block; returns the folder it leaves the reader in and the commands."""
    for command in commands(block):
        words = command.line.split()
        if words[0] == "cd":
            assert len(words) == 2 and not command.shown, f"{block.where()}: $ {command.line}"
            cwd = cwd / words[1]
            assert cwd.is_dir(), f"{block.where()}: $ {command.line}: no such folder"
            continue
        status, lines = (run_teletype if command.teletype else run_shell)(command, cwd)
        what = f"{block.where()}: $ {command.line}"
        shown = "\n".join(lines)
        assert status == command.status, f"{what}: exit status {status}, not {command.status}\n{shown}"
        assert to_ten_digits(lines) == to_ten_digits(command.shown), (
                                        f"{what}: the output differs from what the tutorial shows\n"
                                        f"--- printed:\n{shown}\n--- shown:\n" + "\n".join(command.shown))
    return cwd, [c.line for c in commands(block)]


def to_ten_digits(lines: list[str]) -> list[str]:
    """The lines with every number of more than ten significant digits
    rounded to ten: a full-precision number from a sine or a power may differ
    in its last digits from one CPU to another (docs/testing.md); every other
    character must match."""
    long_number = re.compile(r"-?\d+\.\d{10,}(?:e[-+]?\d+)?")
    return [long_number.sub(lambda m: f"{float(m[0]):.10g}", line) for line in lines]


def runs(block: Block) -> list[list[str]]:
    """The block's lines as runs between "…" lines."""
    out: list[list[str]] = [[]]
    for line in block.text.splitlines():
        if line.strip() == ELIDED:
            out.append([])
        else:
            out[-1].append(line)
    assert all(out), f"{block.where()}: an empty run between {ELIDED} lines"
    return out


def check_excerpt(path: Path, block: Block) -> None:
    lines = path.read_text(encoding="utf-8").splitlines()
    at = 0
    for run in runs(block):
        starts = [i for i in range(at, len(lines) - len(run) + 1) if lines[i:i + len(run)] == run]
        assert starts, f"{block.where()}: these lines are not in {path.name} as shown (in order):\n" + "\n".join(run)
        at = starts[0] + len(run)


def file_of(block: Block) -> tuple[str, str]:
    """(what, NAME) of a file block, from the paragraph that introduces it."""
    m = INTRO.search(block.intro)
    assert m, f"{block.where()}: a file block must follow a paragraph ending in \"Save this as `NAME`:\", " \
              f"\"`NAME` holds:\" or \"From `NAME`:\", not {block.intro[-80:]!r}"
    what = next(k for k, v in m.groupdict().items() if v)
    name = m[what]
    assert LANGUAGE.get(Path(name).suffix) == block.info[0], f"{block.where()}: {name} is not {block.info[0]}"
    return what, name


def test_every_block_follows_the_convention():
    found = blocks(TUTORIAL.read_text(encoding="utf-8"))
    assert len(found) > 20
    for b in found:
        if b.info == ["console"]:
            commands(b)
        elif b.info == ["console", "setup"]:
            assert b is found[0], f"{b.where()}: the installation comes first"
            assert [c.line.split()[:2] for c in commands(b)] == [["python3", "-m"], [".", "~/mop/bin/activate"],
                                                                  ["pip", "install"]]
        elif len(b.info) == 1 and b.info[0] in LANGUAGE.values():
            file_of(b)
        else:
            pytest.fail(f"{b.where()}: a block the test does not know how to do")


def test_the_tutorial_runs(tmp_path):
    cwd = tmp_path
    assert not any(tmp_path.iterdir())
    written: dict[str, tuple[Block, int]] = {}
    used: list[str] = []  # everything that may name a file, in order: commands and files
    for b in blocks(TUTORIAL.read_text(encoding="utf-8")):
        if b.info == ["console", "setup"]:
            continue
        if b.info[0] == "console":
            cwd, done = run_block(b, cwd)
            used += done
            continue
        what, name = file_of(b)
        path = cwd / name
        if what == "save":
            assert not path.exists(), f"{b.where()}: {name} is already there"
            path.write_text(b.text, encoding="utf-8")
            written[name] = (b, len(used))
        elif what == "holds":
            assert path.read_text(encoding="utf-8") == b.text, f"{b.where()}: {name} is not as shown"
        else:
            check_excerpt(path, b)
        used.append(b.text)
    for name, (b, at) in written.items():
        assert any(name in text for text in used[at + 1:]), f"{b.where()}: {name} is written but never used"
    # What the tutorial says it makes.
    for made in ("flaps.gif", "folded.png", "session.gif", "display_0002.png", "first.gif", "figure2.png",
                 "figure2.gif", "minute.png", "hand-minute.mp4", "state.jsonl"):
        assert (cwd / made).stat().st_size > 0, made
    assert sorted(p.name for p in (cwd / "frames").glob("frame_*.png")) == [f"frame_000{i}.png" for i in range(1, 6)]
    assert len(list((cwd / "stretch").glob("frame_*.png"))) == 4
    assert len((cwd / "state.jsonl").read_text().splitlines()) == 24
