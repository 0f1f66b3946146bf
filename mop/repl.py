"""The teletype: MOTION instructions typed one line at a time, as the paper's
MOTION took them from a teletype.

On a terminal it edits lines, keeps a history and completes instruction words,
object names and named positions (prompt_toolkit). From a pipe it reads lines
with no prompts, so a script of instructions just runs. Queries print their
answers; DISPLAY draws the current state into display_NNNN.png and, on a
terminal with 24-bit colour, inline in half-block characters. A bad line
prints its error and the session goes on, its state untouched; so does an
instruction that would turn an axis out of its RANGE (runtime/limits.py).

Nothing of an earlier session is lost. Pictures are numbered on after the
highest display_NNNN.png in the folder (`--overwrite` names them by frame
number instead). With a log, every accepted instruction is journalled; a
session that finds its journal goes on from where the journal left off, so
the journal stays one MOTION program and `mopc run LOG.motion` replays all
its sessions frame for frame."""

from __future__ import annotations

import os
import re
import sys
from datetime import datetime
from pathlib import Path
from collections.abc import Iterable, Iterator
from typing import IO

import numpy as np

from .runtime import opcodes as oc
from .runtime.dis import format_instruction
from .runtime.errors import MopError
from .runtime.motion import parse_motion, parse_motion_line
from .runtime.source import read_source
from .runtime.opcodes import Instruction
from .runtime.vm import VM, Frame

PROMPT = "* "
# Words of the teletype itself, not MOTION instructions: never journalled.
LEAVE = frozenset({"QUIT", "EXIT", "BYE"})
HELP = frozenset({"HELP", "?"})


def half_blocks(rgb, columns: int) -> str:
    """A picture as text for a 24-bit colour terminal: each character is two
    pixels, the upper as the foreground of '▀', the lower as its background."""
    from PIL import Image

    h, w = rgb.shape[:2]
    columns = max(1, min(columns, w))
    rows = max(1, round(h * columns / w / 2))
    small = Image.fromarray(rgb).resize((columns, rows * 2), Image.Resampling.BOX)
    px = np.asarray(small).tolist()  # rows of pixels, each [r, g, b]
    lines = []
    for r in range(rows):
        cells = []
        for c in range(columns):
            (r1, g1, b1), (r2, g2, b2) = px[2 * r][c], px[2 * r + 1][c]
            cells.append(f"\x1b[38;2;{r1};{g1};{b1}m\x1b[48;2;{r2};{g2};{b2}m▀")
        lines.append("".join(cells) + "\x1b[0m")
    return "\n".join(lines) + "\n"


def truecolor(stream: IO) -> bool:
    return stream.isatty() and os.environ.get("COLORTERM", "").lower() in ("truecolor", "24bit")


PICTURE = re.compile(r"display_(\d+)\.png")


def highest_picture(folder: Path) -> int:
    """The highest NNNN of the display_NNNN.png in `folder` (0 if none)."""
    try:
        names = os.listdir(folder)
    except OSError:
        return 0
    return max((int(m[1]) for m in map(PICTURE.fullmatch, names) if m), default=0)


class Display:
    """The teletype's DISPLAY: a PNG a frame in `folder`, and the terminal
    picture. A picture never replaces an earlier one: it takes the number
    after the highest display_NNNN.png already there, unless `overwrite` asks
    for pictures named by frame number."""

    def __init__(self, folder: Path, out: IO, inline: bool, overwrite: bool = False):
        from .runtime.raster import Renderer

        self.folder, self.out, self.inline, self.overwrite = folder, out, inline, overwrite
        self.renderer = Renderer()
        self.next = highest_picture(folder) + 1

    def frame(self, frame: Frame) -> None:
        from .runtime.picture import render

        rgb, _ = render(frame, self.renderer)
        path = self._save(frame.number, _png(rgb))
        if self.inline:
            width = os.get_terminal_size(self.out.fileno()).columns if self.out.isatty() else 80
            self.out.write(half_blocks(rgb, min(width - 1, 100)))
        shown = path.name if self.folder.resolve() == Path.cwd().resolve() else path
        self.out.write(f"frame {frame.number}: {shown}\n")
        self.out.flush()

    def _save(self, number: int, data: bytes) -> Path:
        from .runtime.atomic import atomic_output

        if self.overwrite:
            path = self.folder / f"display_{number:04d}.png"
            with atomic_output(path) as f:
                f.write(data)
            return path
        while True:
            # Another session may take a number at the same time: then the next.
            path = self.folder / f"display_{self.next:04d}.png"
            self.next += 1
            try:
                with atomic_output(path, replace=False) as f:
                    f.write(data)
                return path
            except FileExistsError:
                continue


def _png(rgb) -> bytes:
    from io import BytesIO

    from PIL import Image

    buffer = BytesIO()
    Image.fromarray(rgb).save(buffer, format="PNG")
    return buffer.getvalue()


class Journal:
    """`--log FILE.motion`: the accepted instructions, in canonical form, flushed
    line by line so that a session that ends badly keeps what it did. Paths in
    LOAD and READ are rewritten to be relative to the log's folder.

    The journal is appended to, never truncated: each session's lines follow a
    `# session <ISO time>` comment. A session that finds the journal first
    replays it (`resume`), quietly and without pictures, and goes on from the
    scene it leaves: so the whole journal is one MOTION program whose replay
    shows every session's frames, numbered on, as they were shown."""

    MARK = "# session "

    def __init__(self, path: Path | None):
        self.path = path
        self.file: IO | None = None
        self.written = 0
        self.earlier = 0  # sessions already in the journal
        self.began = datetime.now().astimezone().isoformat(timespec="seconds")
        self._mark = ""  # written before this session's first line, so that an idle session adds none
        if path is not None and path.suffix.lower() != ".motion":
            raise MopError(f"the log is MOTION text: name it FILE.motion, not '{path}'")
        if path is not None and path.exists() and not path.is_file():
            # Appending to a FIFO would wait for a reader forever, and a folder cannot be appended to.
            raise MopError(f"the log '{path}' is not a regular file: give --log a file to append to")

    def resume(self, vm: VM) -> tuple[int, int] | None:
        """Replay the journal's earlier sessions into `vm`; returns how many
        sessions and frames it held, or None for a new (or empty) journal."""
        if self.path is None or not self.path.exists():
            return None
        # Through the checked opener: a journal that is a FIFO or a device is refused, not waited on.
        text = read_source(self.path, "log")
        if not text:
            return None
        instructions = parse_motion(text, str(self.path))
        sink, teletype = vm.sink, vm.teletype
        vm.sink, vm.teletype = None, lambda answer: None
        try:
            vm.run_program(instructions, self.path)
        finally:
            vm.sink, vm.teletype = sink, teletype
        marks = sum(1 for line in text.splitlines() if line.startswith(self.MARK))
        self.earlier = max(marks, 1 if instructions else 0)
        return self.earlier, vm.frame_number

    def open(self) -> None:
        """Open the journal for appending, before the session starts, so that
        a log that cannot be written is said at once."""
        if self.path is None:
            return
        try:
            ends_a_line = True
            if self.path.exists() and self.path.stat().st_size:
                with open(self.path, "rb") as f:
                    f.seek(-1, os.SEEK_END)
                    ends_a_line = f.read(1) == b"\n"
            self.file = open(self.path, "a", encoding="utf-8")
        except OSError as err:
            raise MopError(f"cannot write the log '{self.path}': {err.strerror or err}") from None
        self._mark = ("" if ends_a_line else "\n") + f"{self.MARK}{self.began}\n"

    def write(self, ins: Instruction, base: Path = Path()) -> None:
        """Journal an instruction whose paths are relative to `base` (the
        folder the teletype runs in, or that of the file a READ ran it from)."""
        if self.file is None:
            return
        if ins.op.operands == "P":
            assert self.path is not None  # the journal's file is open only on its path
            target = os.path.relpath(Path.cwd() / base / ins.args[0], self.path.resolve().parent)
            ins = Instruction(ins.op, (Path(target).as_posix(),))
        self.file.write(self._mark + format_instruction(ins) + "\n")
        self.file.flush()
        self._mark = ""
        self.written += 1

    def close(self) -> None:
        if self.file is not None:
            self.file.close()


class Completer:
    """Completes the word under the cursor from what the session knows now:
    instruction words first, then object names, axis numbers and positions."""

    def __init__(self, vm: VM):
        self.vm = vm

    def candidates(self, before: str) -> list[str]:
        words = before.replace(",", " ").split()
        typing_new = before.endswith((" ", ","))
        index = len(words) if typing_new else len(words) - 1
        if index <= 0:
            return sorted(oc.MNEMONICS) + sorted(LEAVE | {"HELP"})
        mnemonic = words[0].upper()
        ops = oc.BY_MNEMONIC.get(mnemonic)
        if not ops:
            return []
        kinds = max((op.operands for op in ops), key=len)
        if index - 1 >= len(kinds):
            return []
        kind = kinds[index - 1]
        scene = self.vm.scene
        if kind == "O":
            return [o.name for o in scene.objects]
        if kind == "A" and len(words) >= 2:
            name = words[1].strip('"')
            obj = next((o for o in scene.objects if o.name == name), None)
            return [str(a.number) for a in obj.axes] if obj else []
        if kind == "S" and len(words) >= 3:
            name = words[1].strip('"')
            obj = next((o for o in scene.objects if o.name == name), None)
            try:
                return list(obj.axes[int(words[2]) - 1].positions) if obj else []
            except (ValueError, IndexError):
                return []
        if kind == "H" and len(words) >= 2:
            name = words[1].strip('"')
            obj = next((o for o in scene.objects if o.name == name), None)
            return list(obj.shapes) if obj else []
        if kind == "M":
            return list(oc.SHADING_MODES)
        return []

    def as_prompt_toolkit(self):
        from prompt_toolkit.completion import Completer as PtCompleter, Completion

        outer = self

        class _Completer(PtCompleter):
            def get_completions(self, document, complete_event):
                word = document.get_word_before_cursor(WORD=True)
                for candidate in outer.candidates(document.text_before_cursor):
                    if candidate.upper().startswith(word.strip('"').upper()):
                        yield Completion(candidate, start_position=-len(word))

        return _Completer()


def _terminal_lines(vm: VM) -> Iterator[str]:
    from prompt_toolkit import PromptSession
    from prompt_toolkit.history import InMemoryHistory

    session: PromptSession[str] = PromptSession(history=InMemoryHistory(), completer=Completer(vm).as_prompt_toolkit(),
                            complete_while_typing=False)
    while True:
        try:
            yield session.prompt(PROMPT)
        except KeyboardInterrupt:
            continue  # Ctrl-C abandons the line, as in a shell
        except EOFError:
            return


def _help() -> str:
    rows = [f"  {op.signature:32s} {op.doc}" for op in oc.OPCODES]
    return "MOTION instructions:\n" + "\n".join(dict.fromkeys(rows)) + "\n  QUIT                             end the session\n"


def _journal(vm: VM, bodies: list[Path], log: Path | None, err: IO) -> Journal | None:
    """The session's journal, opened, with its earlier sessions replayed into
    `vm`; None (the reason written to `err`) when the session cannot start."""
    from .runtime.atomic import refuse_overwrites

    try:
        refuse_overwrites([("a body on the command line", body) for body in bodies], [("--log", log, False)])
        journal = Journal(log)
    except MopError as e:
        err.write(e.format() + "\n")
        return None
    try:
        resumed = journal.resume(vm)
    except MopError as e:
        err.write(e.format() + "\n")
        err.write(f"error: the journal '{log}' does not replay, so this session cannot go on from it: "
                  "mend it, or give another --log\n")
        return None
    try:
        journal.open()
    except MopError as e:
        err.write(e.format() + "\n")
        return None
    if resumed:
        sessions, frames = resumed
        err.write(f"{log}: going on from {sessions} earlier session{'s' if sessions != 1 else ''} "
                  f"({frames} frame{'s' if frames != 1 else ''}); new lines are appended\n")
    return journal


def run(bodies: Iterable[Path], log: Path | None, lines: Iterable[str] | None = None,
        out: IO = sys.stdout, err: IO = sys.stderr, folder: Path | None = None,
        overwrite: bool = False) -> int:
    """Run a session. `lines` defaults to the terminal (when standard input is
    one) or to standard input's lines. Returns the exit status: 0, or 1 when a
    piped script had errors."""
    bodies = list(bodies)
    folder = folder or Path.cwd()
    # An instruction that would turn an axis out of its RANGE is refused, as a bad line is.
    def teletype(answer: str) -> None:
        out.write(answer + "\n")
        out.flush()

    vm = VM(teletype=teletype, limits="refuse")
    journal = _journal(vm, bodies, log, err)
    if journal is None:
        return 1
    vm.sink = Display(folder, out, inline=truecolor(out), overwrite=overwrite)
    interactive = lines is None and sys.stdin.isatty() and out.isatty()
    if lines is None:
        lines = _terminal_lines(vm) if interactive else (line.rstrip("\n") for line in sys.stdin)
    loaded = {os.path.realpath(o.file) for o in vm.scene.objects}
    failed = False
    try:
        for body in bodies:
            if os.path.realpath(body) in loaded:
                err.write(f"{body}: already loaded by the journal\n")
                continue
            load = Instruction(oc.LOAD, (os.fspath(body),))
            try:
                vm.step(load)
                journal.write(load)
            except MopError as e:
                err.write(e.format() + "\n")
                return 1
        for number, line in enumerate(lines, start=1):
            word = line.strip().upper()
            if word in LEAVE:
                break
            if word in HELP:
                out.write(_help())
                continue
            ran: list[tuple[Instruction, Path]] = []
            try:
                ins = parse_motion_line(line, "<teletype>", number)
                if ins is None:
                    continue
                vm.executed = (lambda done, base, ran=ran: ran.append((done, base))) if ins.op is oc.READ else None
                vm.step(ins)
            except MopError as e:
                failed = True
                if e.span is not None and e.span.file == "<teletype>" and e.text is None:
                    e.text = "\n" * (number - 1) + line  # the typed line, for the caret
                err.write(e.format() + "\n")
                # A READ that failed halfway keeps what it did before the error:
                # the journal holds exactly that, so that it replays the session.
                for done, base in ran:
                    journal.write(done, base)
                if ran:
                    err.write(f"the {len(ran)} instruction{'s' if len(ran) != 1 else ''} before the error "
                              "stay done" + (" and are journalled" if journal.file else "") + "\n")
                err.flush()
                continue
            finally:
                vm.executed = None
            journal.write(ins)
    finally:
        journal.close()
        if journal.written:
            count = f"{journal.written} instruction{'s' if journal.written != 1 else ''}"
            err.write(f"wrote {log} ({count} appended as session {journal.earlier + 1})\n" if journal.earlier
                      else f"wrote {log} ({count})\n")
    return 1 if failed and not interactive else 0
