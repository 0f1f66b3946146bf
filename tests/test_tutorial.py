"""docs/tutorial.md, run: every snippet in it, in order, in an empty folder.

The tutorial's fenced code blocks say by their info string what the test does
with them, and every block must say one of these:

```body file=NAME``` / ```motion file=NAME``` / ```mop file=NAME```
    Write the block's text to NAME in the folder.

```mop from=examples/NAME```
    An excerpt of a file of the MOP sources: every non-blank line of the block
    must appear in that file, in the same order, and the file is copied into
    the folder (as NAME's last component) for the commands that follow.

```console```
    Commands, each on a line that starts with "$ ". The lines under a command,
    up to the next one, are output it must print (standard output and standard
    error together): each of them must be one of its output lines, in the
    order shown; lines of output not shown are allowed. The command must exit
    with status 0, unless the last line shown is "(exit status N)".
    A command is `mopc ARGS` (run as `python -m mop ARGS`), optionally piped
    through one of `| head -n N`, `| grep -c WORD`, `| wc -l` (done here).

```teletype args="ARGS"```
    A session of `mopc repl ARGS`: the lines that start with "* " are typed
    (the prompt and a space, then the line), fed to its standard input; the
    other lines are output it must print, as for a console block, and
    "(exit status N)" likewise.

Before the first block the folder gets the bodies of examples/ (the tutorial
tells the reader to copy hand.body). Every file a block writes must be used
later: named in a later command or session, or in a later file.
"""

from __future__ import annotations

import re
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from .conftest import EXAMPLES, ROOT

TUTORIAL = ROOT / "docs" / "tutorial.md"
FENCE = re.compile(r"^```([^\n`]*)\n(.*?)^```[ \t]*$", re.MULTILINE | re.DOTALL)
STATUS = re.compile(r"^\(exit status (\d+)\)$")
PIPES = {
    "head": lambda lines, args: lines[:int(args[args.index("-n") + 1])] if "-n" in args else lines[:10],
    "grep": lambda lines, args: [str(sum(1 for line in lines if args[-1] in line))],
    "wc": lambda lines, args: [str(len(lines))],
}


@dataclass
class Block:
    kind: str
    options: dict[str, str]
    text: str
    line: int  # where the block starts in the tutorial

    def where(self) -> str:
        return f"docs/tutorial.md:{self.line} ({self.kind} block)"


def blocks(markdown: str) -> list[Block]:
    out = []
    for m in FENCE.finditer(markdown):
        info = shlex.split(m[1])
        kind = info[0] if info else ""
        options = dict(word.split("=", 1) for word in info[1:])
        out.append(Block(kind, options, m[2], markdown[:m.start()].count("\n") + 1))
    return out


def mopc(args: list[str], cwd: Path, stdin: str | None = None) -> tuple[int, list[str]]:
    r = subprocess.run([sys.executable, "-m", "mop", *args], cwd=cwd, input=stdin, text=True,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=300)
    return r.returncode, r.stdout.splitlines()


def run_command(command: str, cwd: Path) -> tuple[int, list[str]]:
    stages = [shlex.split(stage) for stage in command.split("|")]
    first, rest = stages[0], stages[1:]
    assert first[0] == "mopc", f"the tutorial runs mopc commands only, not {command!r}"
    status, lines = mopc(first[1:], cwd)
    for stage in rest:
        assert stage[0] in PIPES, f"unknown pipe {stage[0]!r} in {command!r}"
        lines = PIPES[stage[0]](lines, stage[1:])
    return status, lines


def check_output(what: str, status: int, lines: list[str], expected: list[str]) -> None:
    want_status = 0
    if expected and STATUS.match(expected[-1]):
        want_status = int(STATUS.match(expected[-1])[1])
        expected = expected[:-1]
    shown = "\n".join(lines)
    assert status == want_status, f"{what}: exit status {status}, not {want_status}\n{shown}"
    at = 0
    for want in expected:
        try:
            at = lines.index(want, at) + 1
        except ValueError:
            raise AssertionError(f"{what}: expected the line\n    {want}\nin order, in the output\n{shown}") from None


def console(block: Block, cwd: Path) -> list[str]:
    """Run a console block; returns the commands it ran."""
    commands: list[tuple[str, list[str]]] = []
    for line in block.text.splitlines():
        if line.startswith("$ "):
            commands.append((line[2:], []))
        elif line.strip():
            assert commands, f"{block.where()}: output before any command"
            commands[-1][1].append(line)
    assert commands, f"{block.where()}: no commands"
    for command, expected in commands:
        status, lines = run_command(command, cwd)
        check_output(f"{block.where()}: $ {command}", status, lines, expected)
    return [c for c, _ in commands]


def teletype(block: Block, cwd: Path) -> str:
    typed, expected = [], []
    for line in block.text.splitlines():
        if line.startswith("* "):
            typed.append(line[2:])
        elif line.strip():
            expected.append(line)
    status, lines = mopc(["repl", *shlex.split(block.options.get("args", ""))], cwd, "\n".join(typed) + "\n")
    check_output(f"{block.where()}: mopc repl", status, lines, expected)
    return block.options.get("args", "") + "\n" + "\n".join(typed)


def excerpt(block: Block, cwd: Path) -> None:
    source = ROOT / block.options["from"]
    lines = source.read_text(encoding="utf-8").splitlines()
    at = 0
    for want in (line for line in block.text.splitlines() if line.strip()):
        try:
            at = lines.index(want, at) + 1
        except ValueError:
            raise AssertionError(f"{block.where()}: the line\n    {want}\nis not in {block.options['from']} "
                                 "(in this order)") from None
    shutil.copy(source, cwd / source.name)


def test_every_block_says_what_to_do_with_it():
    found = blocks(TUTORIAL.read_text(encoding="utf-8"))
    assert len(found) > 20
    for b in found:
        if b.kind in ("body", "motion", "mop") and "file" in b.options:
            assert set(b.options) == {"file"}, b.where()
        elif b.kind == "mop" and "from" in b.options:
            assert set(b.options) == {"from"} and (ROOT / b.options["from"]).is_file(), b.where()
        elif b.kind == "console":
            assert not b.options, b.where()
        elif b.kind == "teletype":
            assert set(b.options) <= {"args"}, b.where()
        else:
            pytest.fail(f"{b.where()}: a snippet the test does not know how to run ({b.kind!r})")


def test_the_tutorial_runs(tmp_path):
    for body in EXAMPLES.glob("*.body"):
        shutil.copy(body, tmp_path / body.name)
    written: dict[str, Block] = {}
    used: list[str] = []  # everything that may name a file: commands, sessions, later files
    for b in blocks(TUTORIAL.read_text(encoding="utf-8")):
        if "file" in b.options:
            (tmp_path / b.options["file"]).write_text(b.text, encoding="utf-8")
            written[b.options["file"]] = b
            used.append(b.text)
        elif "from" in b.options:
            excerpt(b, tmp_path)
        elif b.kind == "console":
            used += console(b, tmp_path)
        elif b.kind == "teletype":
            used.append(teletype(b, tmp_path))
    for name, b in written.items():
        later = used[used.index(b.text) + 1:]
        assert any(name in text for text in later), f"{b.where()}: {name} is written but never used"
    # What the tutorial promised to make.
    for made in ("flaps.gif", "session.gif", "first.gif", "figure2.png", "figure2.gif", "minute.png",
                 "hand-minute.mp4", "state.jsonl"):
        assert (tmp_path / made).stat().st_size > 0, made
    assert len(list((tmp_path / "stretch").glob("frame_*.png"))) == 4
