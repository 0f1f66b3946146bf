"""Hovers: what the word under the cursor is, in Markdown.

An instruction shows its signature, what it does and — from the compiler's
schedule — every frame it runs in and what it changes there; a routine its
parameters and callers; a rate its definition and its curve; an object its
axes and named positions; a shape its object and the points it moves; a
global its value. On a statement blamed for a
conflict (mop/conflicts.py), the hover also tells the conflict's frames.
Everything comes from the compiler's own check and schedule of the program."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .. import ast
from ..check import INSTRUCTIONS, Routine
from ..expand import Instance
from ..expr import CONSTANTS, FUNCTIONS
from ..format import format_statement
from ..parse import token_place
from ..rates import BUILTIN
from ..runtime import opcodes as oc
from .document import Document
from .symbols import Ref
from .vocabulary import WORD_DOCS, in_words, instruction_doc, number_text, rate_doc, signature, sparkline


def hover(doc: Document, line: int, col: int) -> str | None:
    """Markdown about what is at a place, or None."""
    said = _word(doc, line, col)
    conflicts = _conflicts(doc, line, col)
    if said is None:
        return conflicts
    return f"{said}\n\n{conflicts}" if conflicts else said


def _conflicts(doc: Document, line: int, col: int) -> str | None:
    """The conflicts blamed on the statement at a place: when, and what."""
    found = []
    for c in doc.conflicts:
        for b in c.blamed:
            s = b.statement.span
            if (s.line, s.col) <= (line, col) and (line, col) <= (s.end_line or s.line, s.end_col or s.col):
                found.append(c)
                break
    if not found:
        return None
    lines = [f"- **{c.severity}**, {_frames(c)}: {c.summary}; {c.moved_by()}" for c in found]
    return "**Conflicts this statement takes part in**\n\n" + "\n".join(lines)


def _frames(c) -> str:
    frames = f"frame {c.first}" if c.first == c.last else f"frames {c.first}–{c.last}"
    return f"{frames} (worst at {c.worst})" if c.first != c.last else frames


def _word(doc: Document, line: int, col: int) -> str | None:
    r = doc.ref_at(line, col)
    if r is None:
        return _words_word(doc, line, col)
    d = doc.definitions
    if r.kind == "instruction":
        return _instruction(doc, r)
    if doc.partial and r.kind not in ("function", "constant", "frame"):
        return f"**{r.name}**\n\n_Not analysed: {doc.partial}._"
    if r.kind in ("label", "call"):
        if r.name in d.labels:
            return _routine(doc, d.labels[r.name])
        if r.name in d.rate_items or r.name in d.rates:
            return _rate(doc, r.name)
        return f"**{r.name}**: no statement has this label"
    if r.kind == "rate":
        return _rate(doc, r.name)
    if r.kind == "object":
        return _object(doc, r.name)
    if r.kind == "position":
        return _position(doc, r)
    if r.kind == "shape":
        return _shape(doc, r)
    if r.kind == "file":
        return _file(doc, r)
    if r.kind == "global":
        item = d.global_items.get(r.name)
        value = d.globals.get(r.name)
        shown = number_text(value) if isinstance(value, (int, float, str)) else "no value (see the diagnostics)"
        where = f" (line {item.span.line})" if item else ""
        return f"**{r.name}** = {shown} — global{where}"
    if r.kind == "param":
        routine = d.labels.get(r.scope) if r.scope is not None else None
        k = routine.params.index(r.name) + 1 if routine and r.name in routine.params else 0
        how = "declared" if routine and routine.declared else "implicit, in order of first use"
        return f"**{r.name}** — parameter {k} of {r.scope} ({how}): bound by each call"
    if r.kind == "frame":
        which = "first" if r.name == "FIRST" else "last"
        return f"**{r.name}** — the {which} frame of the call's period (bound only by a call with a period)"
    if r.kind == "constant":
        if r.name == "T":
            return "**T** — time within the period, from 0 at its start to 1 at its end"
        return f"**{r.name}** = {CONSTANTS[r.name]:.10g}"
    if r.kind == "function":
        f = FUNCTIONS.get(r.name)
        return f"**{f.name}**({f.params}) — {f.doc}" if f else f"**{r.name}**(x) — unknown function"
    if r.kind == "variable":
        return f"**{r.name}** — bound by no global" + (f"; a parameter of {r.scope}?" if r.scope else "")
    return None


def _words_word(doc: Document, line: int, col: int) -> str | None:
    """A word of a statement written in words (IN, BY, SMOOTHLY …): what it says."""
    u = doc.unit_at(line)
    if u is None:
        return None
    at = line - u.start + 1
    for t in u.parsed.tokens:
        if t.type == "KEYWORD" and t.line == at and token_place(t)[1] <= col <= token_place(t)[3]:
            return f"**{t.value.upper()}** (in words)\n\n{WORD_DOCS.get(t.value.upper(), '')}".rstrip()
    return None


def _instruction(doc: Document, r: Ref) -> str:
    word = r.name
    parts = [f"**{signature(word)}**"]
    words = in_words(word)
    if words:
        parts.append(f"In words: {words}")
    what = instruction_doc(word)
    if what:
        parts.append(what)
    st = r.item
    if isinstance(st, ast.Statement) and word in INSTRUCTIONS and word not in ("TABLE", "RATE", "LOAD", "FRAMES"):
        parts.append(_runs(doc, st))
    return "\n\n".join(parts)


def _runs(doc: Document, st: ast.Statement) -> str:
    found = doc.instances.get(id(st), [])
    if not found:
        if doc.partial:
            return f"_Not scheduled: {doc.partial}._"
        if doc.compiled.schedule is None:
            return "_Not scheduled: the bodies did not load (see the diagnostics)._"
        return "_Never runs: it is part of a routine that no call reaches, or its period is empty._"
    shown = found[:12]
    lines = [f"- {describe_instance(i)}" for i in shown]
    if len(found) > len(shown):
        lines.append(f"- … and {len(found) - len(shown)} more ({len(found)} instances)")
    return "\n".join(lines)


def _routine(doc: Document, routine: Routine) -> str:
    params = ", ".join(routine.params)
    head = f"**{routine.name}**({params})" if routine.params or routine.declared else f"**{routine.name}**"
    what = "group" if isinstance(routine.item, ast.Group) else "statement"
    if routine.is_routine:
        kind = (f"routine ({what}); parameters declared" if routine.declared else
                f"routine ({what}); " + ("parameters in order of first use" if routine.params else "no parameters"))
    else:
        kind = f"known {what}: it runs in its own period"
    callers = doc.table.callers(routine.name)
    if callers:
        lines = sorted({c.span.line for c in callers})
        called = "called at line" + ("s " if len(lines) > 1 else " ") + ", ".join(map(str, lines))
    else:
        called = "not called"
    return f"{head} — {kind}\n\n{called}"


def _rate(doc: Document, name: str) -> str:
    d = doc.definitions
    rate = d.rates.get(name)
    if name in BUILTIN:
        head = f"**{name}** — built-in rate: {rate_doc(name)}"
    elif name in d.rate_items:
        st = d.rate_items[name]
        head = f"**{name}** — rate (line {st.span.line})\n\n```mop\n{format_statement(st, doc.text)}\n```"
    else:
        return f"**{name}**: undefined rate"
    if rate is None:
        return head + "\n\n_Invalid: see the diagnostics._"
    return f"{head}\n\n`{sparkline(rate)}` r(T) from T = 0 to 1"


def _object(doc: Document, name: str) -> str:
    obj = doc.object(name)
    if obj is None:
        return f"**{name}**: no object of that name in the loaded bodies"
    where = f"{Path(obj.file).name}" + (f", line {obj.span.line}" if obj.span else "")
    lines = [f"**{obj.name}** — object ({where})",
             f"father: {obj.father.name if obj.father else 'none'}"
             + (f" · brother: {obj.brother.name}" if obj.brother else "")]
    for a in obj.axes:
        positions = ", ".join(f"{k} = {v:g}°" for k, v in a.positions.items()) or "no named positions"
        lines.append(f"- axis {a.number}: {positions}")
    if not obj.axes:
        lines.append("- no axes")
    return "\n\n".join(lines[:2]) + "\n\n" + "\n".join(lines[2:])


def _file(doc: Document, r: Ref) -> str:
    path = Path(r.extra[0])
    # os.path's test, not Path's: Path.is_file raises for a name too long to look up.
    if not os.path.isfile(path):
        return f"**{r.name}** — body file, not found (looked for {path})"
    try:
        names = [o.name for o in doc.scene.objects if Path(o.file).resolve() == path.resolve()]
    except OSError:
        names = []
    objects = (f"{len(names)} object{'s' if len(names) != 1 else ''}: {', '.join(names)}" if names
               else "no objects loaded from it (see the diagnostics)")
    return f"**{r.name}** — body file ({path.resolve()})\n\n{objects}"


def _position(doc: Document, r: Ref) -> str:
    obj_name, axis = r.extra or (None, None)
    obj = doc.object(obj_name) if obj_name else None
    if obj is None:
        return f"**{r.name}** — a named position"
    for a in obj.axes:
        if (axis is None or a.number == axis) and r.name in a.positions:
            return f"**{r.name}** = {a.positions[r.name]:g}° — named position of {obj.name} axis {a.number}"
    return f"**{r.name}**: {obj.name} has no such named position" + (f" on axis {axis}" if axis else "")


def _shape(doc: Document, r: Ref) -> str:
    obj = doc.object(r.extra[0]) if r.extra and r.extra[0] else None
    if obj is None:
        owners = [o for o in doc.scene.objects if r.name in o.shapes]
        if len(owners) != 1:
            return f"**{r.name}** — a shape"
        obj = owners[0]
    shape = obj.shapes.get(r.name)
    if shape is None:
        have = ", ".join(obj.shapes) or "none"
        return f"**{r.name}**: {obj.name} has no such shape (its shapes: {have})"
    where = f" ({Path(obj.file).name}, line {shape.span.line})" if shape.span else ""
    points = f"{shape.count} point{'s' if shape.count != 1 else ''}"
    return (f"**{r.name}** — shape of {obj.name}{where}: moves {points} of its {obj.count}; "
            "weight 0 is the object as its POINTS give it, 1 the shape")


def describe_instance(inst: Instance) -> str:
    """When an instance runs and what it changes, in a line."""
    if inst.start is None:
        when = "set-up, before frame 1"
    elif inst.frames == 1:
        when = f"frame {inst.start}"
    else:
        when = f"frames {inst.start}–{inst.end} ({inst.frames} frames)"
    if inst.start is not None and inst.rate.name != "LINEAR":
        when += f" at rate {inst.rate.name}"
    text = f"{when}, {_change(inst)}"
    if inst.calls:
        call = inst.calls[-1]
        text += f" — via {call.instruction.text} at line {call.span.line}"
    return text


def _change(inst: Instance) -> str:
    st = inst.statement
    word = st.instruction.text.upper()
    total = inst.total
    if total is None:
        return f"{word}: did not run (see the diagnostics)"
    if total.kind == "ROTATE":
        assert isinstance(total.target, tuple), "a turn's target is (object, axis)"
        (obj, k), value = total.target, total.value
        if word == "POSITION":
            target = st.args[2].value if len(st.args) > 2 and isinstance(st.args[2], ast.String) else "its position"
            return f"POSITION {obj} axis {k} to {target}: by {value:.6g}°"
        return f"ROTATE {obj} axis {k} by {value:.6g}°"
    if total.kind == "MOVE":
        assert isinstance(total.value, np.ndarray), "a move's total is (dx, dy, dz)"
        v = [float(x) for x in total.value]
        return f"MOVE {total.target} by ({', '.join(f'{x:.6g}' for x in v)})"
    if total.kind == "SHAPE":
        assert isinstance(total.target, tuple), "a shape's target is (object, shape)"
        (obj, shape), value = total.target, total.value
        return f"SHAPE {obj} toward {shape} by {value:+.6g}"
    assert isinstance(total.value, tuple), "a setting's total is its operands"
    args = list(total.value)
    if word == "SHADING" and args:
        args = [oc.SHADING_MODES[int(args[0])]]
    if word == "ANTIALIAS" and args:
        args = [oc.SWITCHES[int(args[0])]]
    shown = ", ".join(a if isinstance(a, str) else f"{a:.6g}" for a in args)
    return f"{word} {shown}"
