"""Going from a name to where it is defined and used: definitions,
references, renames, and the links from each LOAD to its body file.

A name's definition may be in the program (a label, a rate, a global, a
routine's parameter) or in a body file (an object's NAME line, a named
position's line); references and renames follow the symbol table, so they
find a routine's calls and a global's uses wherever they are."""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

from ..check import FRAME_NAMES, RESERVED
from ..expr import CONSTANTS
from ..rates import BUILTIN
from ..runtime.body import AxisLine, NameLine, PositionLine, parse_body, read_body_text
from ..runtime.errors import MopError, Span
from .document import Document
from .positions import string_inner
from .symbols import Ref

NAME_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


@dataclass(frozen=True, slots=True)
class Location:
    """A place in a file: this program's, or a body's."""

    file: str
    span: Span


class RenameError(ValueError):
    """A rename that cannot be done, with the reason in words."""


def definition(doc: Document, line: int, col: int) -> list[Location]:
    r = doc.ref_at(line, col)
    if r is None:
        return []
    d = doc.definitions
    if r.kind in ("label", "call", "rate"):
        item = d.labels[r.name].item if r.name in d.labels else d.rate_items.get(r.name)
        if item is None:
            return []
        assert item.label is not None, "the checker files routines and rates by their labels"
        return [Location(doc.file, item.label.name.span)]
    if r.kind == "global" and r.name in d.global_items:
        return [Location(doc.file, d.global_items[r.name].name.span)]
    if r.kind == "param":
        first = next((x for x in doc.refs if x.kind == "param" and x.scope == r.scope and x.name == r.name), None)
        return [Location(doc.file, first.span)] if first else []
    if r.kind == "object":
        obj = doc.object(r.name)
        return [Location(obj.file, obj.span)] if obj is not None and obj.span else []
    if r.kind == "position":
        found = _position_line(doc, r)
        return [found] if found else []
    if r.kind == "shape":
        obj = doc.object(r.extra[0]) if r.extra and r.extra[0] else None
        shape = obj.shapes.get(r.name) if obj is not None else None
        return [Location(obj.file, shape.span)] if obj is not None and shape is not None and shape.span else []
    if r.kind == "file":
        path = Path(r.extra[0])
        # os.path's test, not Path's: Path.is_file raises for a name too long to look up.
        return [Location(str(path), Span(str(path), 1, 1, 1, 1))] if os.path.isfile(path) else []
    return []


def _position_line(doc: Document, r: Ref) -> Location | None:
    """Where a named position is defined: its line in the body file."""
    obj_name, axis = r.extra or (None, None)
    obj = doc.object(obj_name) if obj_name else None
    if obj is None:
        return None
    try:
        statements = parse_body(read_body_text(obj.file), obj.file)
    except MopError:
        return None
    inside, current_axis = False, None
    for st in statements:
        if isinstance(st, NameLine):
            inside, current_axis = st.name == obj.name, None
        elif inside and isinstance(st, AxisLine):
            current_axis = st.number
        elif inside and isinstance(st, PositionLine) and st.name == r.name:
            if axis is None or current_axis == axis:
                return Location(obj.file, st.name_span)
    return None


def _same(doc: Document, r: Ref):
    """The test for the other occurrences of what `r` names."""
    if r.kind in ("label", "call") or (r.kind == "rate" and r.name in doc.definitions.rate_items):
        return lambda x: x.kind in ("label", "call", "rate") and x.name == r.name
    if r.kind == "rate":
        return lambda x: x.kind == "rate" and x.name == r.name
    if r.kind in ("param", "variable"):
        return lambda x: x.kind == r.kind and x.name == r.name and x.scope == r.scope
    if r.kind in ("position", "shape"):
        return lambda x: x.kind == r.kind and x.name == r.name and x.extra[:1] == r.extra[:1]
    if r.kind in ("global", "object", "frame", "constant", "function"):
        return lambda x: x.kind == r.kind and x.name == r.name
    if r.kind == "instruction":
        return lambda x: x.kind == "instruction" and x.name == r.name
    return None


def references(doc: Document, line: int, col: int, include_declaration: bool = True) -> list[Location]:
    r = doc.ref_at(line, col)
    if r is None:
        return []
    same = _same(doc, r)
    if same is None:
        return []
    out = [Location(doc.file, x.span) for x in doc.refs
           if same(x) and (include_declaration or not x.definition)]
    if r.kind == "object" and include_declaration:
        obj = doc.object(r.name)
        if obj is not None and obj.span:
            out.insert(0, Location(obj.file, obj.span))
    return out


def prepare_rename(doc: Document, line: int, col: int) -> Ref | None:
    r = doc.ref_at(line, col)
    if r is None:
        return None
    d = doc.definitions
    if r.kind in ("label", "call", "rate") and (r.name in d.labels or r.name in d.rate_items):
        return r
    if r.kind == "global" and r.name in d.global_items:
        return r
    return None


def rename(doc: Document, line: int, col: int, new_name: str) -> dict[str, list[tuple[Span, str]]]:
    """The edits that rename the label, rate or global at a place."""
    r = prepare_rename(doc, line, col)
    if r is None:
        raise RenameError("only labels, rates and globals defined in this program can be renamed")
    if not NAME_RE.match(new_name):
        raise RenameError(f"'{new_name}' is not a name: a letter or _, then letters, digits or _")
    if new_name.upper() in RESERVED:
        raise RenameError(f"'{new_name}' is a reserved word")
    if new_name in BUILTIN or new_name in CONSTANTS or new_name in FRAME_NAMES or new_name == "T":
        raise RenameError(f"'{new_name}' is a name MOP gives a meaning to")
    if new_name != r.name and any(x.name == new_name for x in doc.refs
                                  if x.kind not in ("string", "object", "position", "shape", "number", "instruction")):
        raise RenameError(f"'{new_name}' is already used in this program")
    same = _same(doc, r)
    return {doc.file: [(x.span, new_name) for x in doc.refs if same(x)]}


def document_links(doc: Document) -> list[tuple[Span, str]]:
    """The path of each LOAD (inside its quotes) and the body file it names."""
    return [(string_inner(r.span), str(Path(r.extra[0]).resolve()))
            for r in doc.refs if r.kind == "file" and os.path.isfile(r.extra[0])]
