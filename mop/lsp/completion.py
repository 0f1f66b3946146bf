"""Completion: what may be typed at the cursor, from what is written before
it in the statement — an instruction or a routine where the instruction goes,
a rate after a period's second comma, the names a routine's parameters and
the program's globals where an expression goes, and inside strings the
objects, named positions, body files and shading modes that fit the operand;
after SHAPE and its object (or WEIGHT and its object), the object's shapes.

The statement before the cursor is lexed and classified by the parser's own
functions (`mop.parse.lex`, `classify`), so completion agrees with how the
compiler will read the finished line."""

from __future__ import annotations

from dataclasses import dataclass

from lark import Token

from ..check import AXIS_SECOND, FRAME_NAMES
from ..expr import AXIS_QUERIES, CONSTANTS, FUNCTIONS, SHAPE_QUERIES
from ..parse import classify, lex, token_place
from ..runtime import opcodes as oc
from ..runtime.scene import SceneObject
from .document import Document
from .. import natural
from .vocabulary import STATEMENT_WORDS, WORD_DOCS, instruction_doc, number_text, rate_doc, signature


@dataclass(frozen=True, slots=True)
class Completion:
    label: str
    kind: str  # keyword, routine, rate, global, param, constant, function, object, position, shape, axis, file, mode
    detail: str = ""
    documentation: str = ""
    sort: str = "5"


def _prefix(doc: Document, line: int, col: int) -> tuple[list[Token], bool]:
    """The tokens of the statement the cursor is in, up to the cursor, and
    whether the cursor is inside a comment."""
    u = doc.unit_at(line)
    if u is None:
        return [], False
    rows = u.text.split("\n")[:line - u.start + 1]
    rows[-1] = rows[-1][:col - 1]
    tokens, comments = lex("\n".join(rows))
    in_comment = any(c.line == line - u.start + 1 for c in comments)
    current: list[Token] = []
    for t in tokens:
        if t.type == "_SEP":
            if t.value == ";":
                current = []
            continue
        current.append(t)
    return current, in_comment


def completion(doc: Document, line: int, col: int) -> list[Completion]:
    """What may be typed at a place: names inside strings (objects, named
    positions, body files, shading modes), axis numbers after an object,
    and otherwise the instructions and every name the program defines."""
    tokens, in_comment = _prefix(doc, line, col)
    if in_comment:
        return []
    end = (line, col)
    partial = None
    if tokens:
        last = tokens[-1]
        u = doc.unit_at(line)
        _, _, end_line, end_col = token_place(last)
        at_end = u is not None and (end_line + u.start - 1, end_col) == end
        if at_end and last.type in ("NAME", "NUMBER", "BAD_STRING"):
            partial = last
            tokens = tokens[:-1]
    context, arg, args = _argument_context(tokens)
    owner = _shape_owner(context, arg, args, tokens)
    if owner is not None:
        shapes = _shape_completions(doc, owner)
        if shapes:
            return shapes
    if partial is not None and partial.type == "BAD_STRING":
        return _string_completions(doc, context, arg, args)
    if (context in AXIS_SECOND or context in AXIS_QUERIES) and arg == 1 and args and args[0][:1] and \
            args[0][0].type == "STRING" and len(args[0]) == 1:
        axes = _axis_completions(doc, args[0][0].value[1:-1])
        if axes:
            return axes
    return _general_completions(doc, tokens, partial, line)


def _string_completions(doc: Document, context: str | None, arg: int,
                        args: list[list[Token]]) -> list[Completion]:
    objects = doc.scene.objects
    if context == "LOAD":
        found = sorted({p.relative_to(doc.base).as_posix()
                        for pattern in ("*.body", "*/*.body")
                        for p in doc.base.glob(pattern)})[:100]
        return [Completion(f, "file", "body file") for f in found]
    if context == "SHADING":
        return [Completion(m, "mode", "shading mode") for m in oc.SHADING_MODES]
    if context == "ANTIALIAS":
        return [Completion(m, "switch", "anti-aliased edges") for m in oc.SWITCHES]
    if context in ("POSITION", "TOGO") and arg == 2:
        name = _literal(args[0]) if args else None
        axis = _literal(args[1]) if len(args) > 1 else None
        obj = doc.object(name) if isinstance(name, str) else None
        out = []
        for o in ([obj] if obj else objects):
            for a in o.axes:
                if isinstance(axis, float) and a.number != axis and obj is not None:
                    continue
                for k, v in a.positions.items():
                    out.append(Completion(k, "position", f"{o.name} axis {a.number}: {v:g}°"))
        unique: dict[str, Completion] = {}
        for c in out:
            unique.setdefault(c.label, c)
        return list(unique.values())
    return [Completion(o.name, "object", _object_detail(o)) for o in objects]


def _shape_owner(context: str | None, arg: int, args: list[list[Token]], tokens: list[Token]) -> str | None:
    """The object whose shapes go at the cursor: after SHAPE's (or WEIGHT's)
    object and a comma, or after `SHAPE obj TOWARD` in words."""
    def name(group: list[Token]) -> str | None:
        if len(group) == 1 and group[0].type in ("STRING", "NAME"):
            return group[0].value[1:-1] if group[0].type == "STRING" else group[0].value
        return None

    if context in ("SHAPE", *SHAPE_QUERIES) and arg == 1 and args:
        return name(args[0])
    if context == "SHAPE" and arg == 0 and len(tokens) >= 3 and tokens[-1].type == "NAME" and \
            tokens[-1].value.upper() == "TOWARD" and tokens[-3].value.upper() == "SHAPE":
        return name(tokens[-2:-1])
    return None


def _shape_completions(doc: Document, name: str) -> list[Completion]:
    obj = doc.object(name)
    if obj is None:
        return []
    return [Completion(sh.name, "shape", f"shape of {obj.name}: {sh.count} point{'s' if sh.count != 1 else ''}",
                       sort="0") for sh in obj.shapes.values()]


def _axis_completions(doc: Document, name: str) -> list[Completion]:
    obj = doc.object(name)
    if obj is None:
        return []
    out = []
    for a in obj.axes:
        positions = ", ".join(f"{k}={v:g}" for k, v in a.positions.items())
        out.append(Completion(str(a.number), "axis", f"axis {a.number} of {obj.name}", positions, sort="0"))
    return out


def _general_completions(doc: Document, tokens: list[Token], partial: Token | None,
                         line: int) -> list[Completion]:
    d = doc.definitions
    slot = _slot(tokens, partial)
    first = {"instruction": ("keyword", "routine"), "rate": ("rate",)}.get(slot, ("param", "global", "constant",
                                                                                   "function"))
    out: list[Completion] = []
    if slot != "rate":
        for w in STATEMENT_WORDS:
            out.append(Completion(w, "keyword", signature(w), instruction_doc(w)))
        if slot == "instruction" and not tokens:
            for w in ("IN FRAMES", "AT FRAME", "DEFINE"):
                out.append(Completion(w, "keyword", "in words", WORD_DOCS[w.split()[0]]))
        for name, r in d.labels.items():
            detail = "(" + ", ".join(r.params) + ")" if r.params else ""
            out.append(Completion(name, "routine", f"{name}{detail}" + (" — routine" if r.is_routine else "")))
    for name in d.rates:
        out.append(Completion(name, "rate", rate_doc(name) or "rate"))
    if slot == "instruction" and tokens:
        for adverb, rate in natural.ADVERBS.items():  # a rate in words, after a period in words
            out.append(Completion(adverb, "rate", f"the rate {rate}", WORD_DOCS[adverb]))
    if slot == "rate":
        return [_sorted(c, first) for c in out]
    for name in d.global_items:
        value = d.globals.get(name)
        shown = f"= {number_text(value)}" if isinstance(value, (int, float, str)) else "global"
        out.append(Completion(name, "global", shown))
    for r in d.labels.values():
        if r.item.span.line <= line <= (r.item.span.end_line or r.item.span.line):
            for p in r.params:
                out.append(Completion(p, "param", f"parameter of {r.name}"))
    for f in FUNCTIONS.values():
        out.append(Completion(f.name, "function", f.signature, f.doc))
    for o in doc.scene.objects:  # an object's name may be written bare (docs/mop.md)
        out.append(Completion(o.name, "object", _object_detail(o)))
    for name in (*CONSTANTS, *FRAME_NAMES):
        out.append(Completion(name, "constant", "the caller's frame" if name in FRAME_NAMES else "constant"))
    return [_sorted(c, first) for c in out]


def _sorted(c: Completion, first: tuple[str, ...]) -> Completion:
    return Completion(c.label, c.kind, c.detail, c.documentation, "0" if c.kind in first else "5")


def _object_detail(o: SceneObject) -> str:
    axes = len(o.axes)
    return f"object, {axes} ax{'es' if axes != 1 else 'is'}" + (f", father {o.father.name}" if o.father else "")


def _literal(tokens: list[Token]):
    if len(tokens) != 1:
        return None
    t = tokens[0]
    if t.type == "STRING":
        return t.value[1:-1]
    if t.type == "NUMBER":
        return float(t.value)
    return None


def _argument_context(tokens: list[Token]) -> tuple[str | None, int, list[list[Token]]]:
    """Which instruction or function the cursor gives an argument to, which
    argument (from 0), and the tokens of the arguments before it."""
    stack: list[int] = []
    for i, t in enumerate(tokens):
        if t.type == "LPAR":
            stack.append(i)
        elif t.type == "RPAR" and stack:
            stack.pop()
    if stack:
        i = stack[-1]
        if i > 0 and tokens[i - 1].type == "NAME":
            return tokens[i - 1].value.upper(), *_split_args(tokens[i + 1:])
        return None, 0, []
    classified = classify(list(tokens)) if tokens else None
    if not classified:
        return None, 0, []
    for i, t in enumerate(classified):
        if t.type == "INSTR":
            return t.value.upper(), *_split_args(tokens[i + 1:])
    return None, 0, []


def _split_args(tokens: list[Token]) -> tuple[int, list[list[Token]]]:
    args: list[list[Token]] = [[]]
    depth = 0
    for t in tokens:
        if t.type == "LPAR":
            depth += 1
        elif t.type == "RPAR":
            depth -= 1
        if t.type == "COMMA" and depth == 0:
            args.append([])
        else:
            args[-1].append(t)
    return len(args) - 1, args[:-1]


def _slot(tokens: list[Token], partial: Token | None) -> str:
    """What the word at the cursor would be: the instruction, the rate of the
    period, or part of an expression."""
    if any(t.type == "EQUAL" for t in tokens[:2]):
        return "expression"
    word = partial if partial is not None and partial.type == "NAME" else Token("NAME", "_")
    if not tokens:
        return "instruction"
    probe = classify([*tokens, word])
    if probe is None:
        commas = sum(1 for t in tokens if t.type == "COMMA")
        return "rate" if commas == 2 and tokens[-1].type == "COMMA" else "expression"
    kind = probe[-1].type
    return {"INSTR": "instruction", "RATE": "rate"}.get(kind, "expression")
