"""The fuzz targets: one for each parser (body, MOTION text, MOP, bytecode),
one for the language server's analysis, one for the renderer's input checks.

Each takes one input and a folder that holds the seed bodies, drives the
tools as a user does, and raises BrokenPromise (harness.py) when the input
breaks what README.md promises. Besides "no traceback, a located error, exit
0 or 1", each checks what a user relies on next: that text MOP writes reads
back, that `dis` and `asm` agree, that a state dump is JSON."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .harness import BrokenPromise, bounded, call, files_in, finite_json_lines, kept, no_leftovers


def _clean(folder: Path, keep: set[str]) -> None:
    """Everything an example wrote, removed, so the next starts as this one did."""
    for p in sorted(folder.rglob("*"), key=lambda p: len(p.parts), reverse=True):
        if str(p.relative_to(folder)) not in keep:
            p.rmdir() if p.is_dir() and not p.is_symlink() else p.unlink()


def _attempt(folder: Path, argv: list[str]):
    """One command; if it fails, it must have written nothing."""
    before = files_in(folder)
    outcome = kept(call(argv))
    if outcome.status == 1:
        no_leftovers(before, folder, argv)
    return outcome


def body_target(data: bytes, folder: Path) -> None:
    """A body, loaded by a MOTION program that draws it and dumps its state."""
    keep = files_in(folder)
    body, motion = folder / "fuzz.body", folder / "fuzz.motion"
    body.write_bytes(data)
    motion.write_text('LOAD "fuzz.body"\nDISPLAY\n', encoding="utf-8")
    state = folder / "state.jsonl"
    try:
        ran = _attempt(folder, ["run", str(motion), "--dump-state", str(state), "--size", "24x18",
                                "-o", str(folder / "frame.png")])
        if ran.status == 0:
            finite_json_lines(state)
    finally:
        _clean(folder, keep)


def motion_target(data: bytes, folder: Path) -> None:
    """MOTION text: assembled (and the bytecode disassembled and assembled
    again, to the same text), and run for its first frames."""
    keep = files_in(folder)
    motion = folder / "fuzz.motion"
    motion.write_bytes(data)
    try:
        if _attempt(folder, ["asm", str(motion), "-o", str(folder / "out.mob")]).status == 0:
            _round_trip(folder, folder / "out.mob")
        state = folder / "state.jsonl"
        ran = _attempt(folder, ["run", str(motion), "--frames", "1:3", "--size", "24x18",
                                "--dump-state", str(state), "-o", str(folder / "frames/")])
        if ran.status == 0:
            finite_json_lines(state)
    finally:
        _clean(folder, keep)


def _round_trip(folder: Path, mob: Path) -> None:
    """Bytecode that disassembles assembles again, and to bytecode that
    disassembles to the same text."""
    shown = kept(call(["dis", str(mob)]))
    if shown.status != 0:
        raise BrokenPromise(f"mopc dis refused bytecode that mopc made:\n{shown.stderr[:2000]}")
    text = folder / "again.motion"
    text.write_text(shown.stdout, encoding="utf-8")
    again = kept(call(["asm", str(text), "-o", str(folder / "again.mob")]))
    if again.status != 0:
        raise BrokenPromise(f"mopc asm refused the text mopc dis wrote:\n{again.stderr[:2000]}")
    if kept(call(["dis", str(folder / "again.mob")])).stdout != shown.stdout:
        raise BrokenPromise("dis, asm, dis does not give the text back")


def mop_target(data: bytes, folder: Path) -> None:
    """A MOP program: checked, compiled to MOTION text that must read back,
    and formatted into a program that formats to itself."""
    keep = files_in(folder)
    prog = folder / "fuzz.mop"
    prog.write_bytes(data)
    try:
        checked = _attempt(folder, ["check", str(prog)])
        out = folder / "out.motion"
        compiled = _attempt(folder, ["compile", str(prog), "--emit", "motion", "-o", str(out)])
        if compiled.status != checked.status:
            raise BrokenPromise(f"check exits {checked.status} but compile {compiled.status}:\n"
                                f"{checked.stderr[:1000]}\n---\n{compiled.stderr[:1000]}")
        if compiled.status == 0:
            back = kept(call(["asm", str(out), "-o", str(folder / "out.mob")]))
            if back.status != 0:
                raise BrokenPromise(f"the MOTION text that compile wrote does not read back:\n{back.stderr[:2000]}")
        formatted = _attempt(folder, ["fmt", str(prog)])
        if formatted.status == 0:
            again = folder / "formatted.mop"
            again.write_text(formatted.stdout, encoding="utf-8")
            twice = kept(call(["fmt", str(again)]))
            if twice.status != 0 or twice.stdout != formatted.stdout:
                raise BrokenPromise(f"fmt of fmt's output differs (exit {twice.status}):\n{twice.stderr[:1000]}")
    finally:
        _clean(folder, keep)


def mob_target(data: bytes, folder: Path) -> None:
    """Bytecode: disassembled (and round-tripped when it is valid), and run."""
    keep = files_in(folder)
    mob = folder / "fuzz.mob"
    mob.write_bytes(data)
    try:
        if _attempt(folder, ["dis", str(mob)]).status == 0:
            _round_trip(folder, mob)
        state = folder / "state.jsonl"
        ran = _attempt(folder, ["run", str(mob), "--frames", "1:3", "--size", "24x18",
                                "--dump-state", str(state), "-o", str(folder / "frames/")])
        if ran.status == 0:
            finite_json_lines(state)
    finally:
        _clean(folder, keep)


# ------------------------------------------------------------ the server

def _units(line: str) -> int:
    return len(line.encode("utf-16-le", "surrogatepass")) // 2


def _in_text(rng, lines: list[str], what) -> None:
    (l0, c0), (l1, c1) = rng
    if not (l0, c0) <= (l1, c1):
        raise BrokenPromise(f"{what}: a range that ends before it starts: {rng}")
    for line, char in rng:
        if not (0 <= line < len(lines) and 0 <= char <= _units(lines[line])):
            raise BrokenPromise(f"{what}: the range {rng} is not in the text")


def lsp_target(data: bytes, folder: Path) -> None:
    """The language server's analysis of an editor's text (which may hold
    lone surrogates: the protocol's JSON can), as a program and as a body,
    and every question an editor asks of it, at places taken from the input."""
    from mop.lsp.analysis import analyse
    from mop.lsp.bodies import analyse_body

    text = data.decode("utf-8", "surrogateescape")
    file = str(folder / "prog.mop")
    with bounded():
        a = analyse(text, file, folder)
        if a.internal_error is not None:
            raise BrokenPromise(f"the analysis failed inside: {a.internal_error}")
        lines = a.text.split("\n")
        for e in a.diagnostics()[file]:
            _in_text(a.lines.range(e.span), lines, e.message)
            a.quick_fixes(e)
        symbols = list(a.symbols())
        while symbols:
            s = symbols.pop()
            _in_text(a.lines.range(s.span), lines, s.name)
            _in_text(a.lines.range(s.selection), lines, s.name)
            symbols.extend(s.children)
        if len(a.encoded_semantic_tokens()) % 5:
            raise BrokenPromise("semantic tokens do not come in fives")
        a.semantic_tokens()
        a.inlay_hints()
        a.folding_ranges()
        a.document_links()
        a.formatted()
        step = max(1, len(text) // 8)
        for at in range(0, len(text) + 1, step):
            line = text.count("\n", 0, at) + 1
            col = at - (text.rfind("\n", 0, at) + 1) + 1
            a.hover(line, col)
            a.completion(line, col)
            a.definition(line, col)
            a.references(line, col)
            a.prepare_rename(line, col)
        body = analyse_body(text, str(folder / "fuzz.body"))
        body_lines = text.split("\n")
        for e in body.errors:
            if e.span is not None:
                _in_text(body.lines.range(e.span), body_lines, e.message)
        body.symbols()
        body.folding_ranges()


# ---------------------------------------------------------- the renderer

def raster_target(frame: dict) -> None:
    """Two frames through one Renderer (the second reuses its workspace):
    each is drawn, or refused with a MopError; nothing else."""
    from mop.runtime.errors import MopError
    from mop.runtime.raster import Renderer

    renderer = Renderer()
    with bounded():
        for points in (frame["points"], frame["points2"]):
            try:
                rgb, ids = renderer.render(points, frame["normals"], frame["poly_vertices"], frame["poly_start"],
                                           frame["poly_colors"], frame["camera"], light=frame["light"],
                                           ambient=frame["ambient"], intensity=frame["intensity"],
                                           background=frame["background"], shading=frame["shading"],
                                           ids=frame["ids"], cull=frame["cull"])
            except MopError:
                continue
            _a_picture(frame, rgb, ids)


def _a_picture(frame: dict, rgb, ids) -> None:
    camera = frame["camera"]
    shape = (camera.height, camera.width)
    if not (isinstance(rgb, np.ndarray) and rgb.dtype == np.uint8 and rgb.shape == (*shape, 3)):
        raise BrokenPromise(f"the picture is {getattr(rgb, 'shape', rgb)}, not {shape}")
    if frame["ids"]:
        polygons = len(frame["poly_start"]) - 1
        if ids.shape != shape or ids.dtype != np.int32 or ids.min() < -1 or ids.max() >= polygons:
            raise BrokenPromise(f"polygon ids outside -1..{polygons - 1}: {np.unique(ids)[:10]}")
