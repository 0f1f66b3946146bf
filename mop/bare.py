"""Bare names: `ROTATE PALM 1 BY 30` for `ROTATE "PALM", 1, 30`.

A word written without quotes is a variable to the parser, which knows no
bodies. The checker knows them, so here, once the program's bodies are
loaded, a variable that no global or parameter binds and that the bodies
know is made the string it names: an object's name anywhere; where a named
position goes (a POSITION's last operand, TOGO's third), a named position of
an axis; a shape of an object after SHAPE's object; a shading mode after
SHADING. The program that comes out is the one
its quoted spelling would have made, so nothing after the checker sees a
difference. A bare word that is both a variable and a name of the bodies is
an error: which one was meant cannot be told.

`POSITION obj, NAME` (in words `MOVE obj TO NAME`) gets its axis here too:
the one of the object's axes that has a position of that name."""

from __future__ import annotations

import dataclasses

from . import ast
from .expr import CONSTANTS, OBJECT_ARGS, PLACE_QUERIES, SHAPE_QUERIES
from .runtime import opcodes as oc
from .runtime.errors import MopError, did_you_mean
from .runtime.scene import Scene

# The scope of a statement outside every labelled item: no call binds its names.
_TOP: dict[str, str] = {}
# The instructions whose first operand is an object, from the opcode table (as the checker's), and TOUCH.
OBJECT_FIRST = frozenset({*(w for w, ops in oc.BY_MNEMONIC.items() if ops[0].operands[:1] == "O"), "TOUCH"})
# Names MOP binds itself; a bare word that is one of them is that value.
BOUND_BY_MOP = frozenset({*CONSTANTS, "FIRST", "LAST", "T"})


# The operands that name one of a few fixed words, by the slot they fill: the
# statement they belong to, and the words.
SLOT_OF = {"SHADING": "mode", "ANTIALIAS": "switch"}
CHOICES = {"mode": oc.SHADING_MODES, "switch": oc.SWITCHES}

class _Names:
    def __init__(self, program: ast.Program, scene: Scene, globals_: dict, errors: list[MopError],
                 find_axes: bool = True, misspelt: bool = True):
        self.find_axes = find_axes
        self.misspelt = misspelt
        self.text = program.text
        self.errors = errors
        self.globals = globals_
        self.objects = {o.name: o for o in scene.objects}
        self.positions = {p for o in scene.objects for a in o.axes for p in a.positions}
        self.shapes = {sh for o in scene.objects for sh in o.shapes}

    def error(self, message: str, span) -> None:
        self.errors.append(MopError(message, span, text=self.text))

    def variable(self, name: str, params: dict[str, str]) -> str | None:
        """What binds a name as a variable in this scope, said for a message."""
        if name in params:
            return f"a parameter of {params[name]}"
        if name in self.globals:
            return f"a global (line {self.globals[name].span.line})"
        if name in BOUND_BY_MOP:
            return "a name MOP gives a value to"
        return None

    def expr(self, e, params: dict[str, str], slot: str = ""):
        """The expression with its bare names made strings; `slot` says what
        the operand is ("position", "mode", "switch") where more than objects may go."""
        if isinstance(e, ast.Var):
            name = e.name
            known = name in self.objects or (slot == "position" and name in self.positions) or \
                (slot == "shape" and name in self.shapes) or name.upper() in CHOICES.get(slot, ())
            if not known:
                # Outside routines no call can bind it: in a name's place, it is a misspelt name
                # (the checker then says which it is close to).
                if self.misspelt and slot in ("object", "position", "shape") and params is _TOP and self.objects and \
                        self.variable(name, params) is None:
                    return ast.String(name, e.span)
                return e
            bound = self.variable(name, params)
            if bound is not None:
                what = "an object of the loaded bodies" if name in self.objects else \
                    "a named position of the loaded bodies" if slot == "position" else \
                    "a shape of the loaded bodies" if slot == "shape" else \
                    "a shading mode" if slot == "mode" else "a switch"
                self.error(f"'{name}' is both {what} and {bound}: write the name in quotes (\"{name}\") "
                           "or give the variable another name", e.span)
                return e
            return ast.String(name.upper() if slot in CHOICES and name not in self.objects else name, e.span)
        if isinstance(e, ast.Func):
            args = tuple(self.expr(a, params, "position" if e.name == "TOGO" and i == 2 else
                                   "shape" if e.name in SHAPE_QUERIES and i == 1 else
                                   "object" if i in OBJECT_ARGS.get(e.name, ()) and e.name in PLACE_QUERIES else "")
                         for i, a in enumerate(e.args))
            return e if all(a is b for a, b in zip(args, e.args)) else dataclasses.replace(e, args=args)
        if isinstance(e, ast.Unary):
            operand = self.expr(e.operand, params)
            return e if operand is e.operand else dataclasses.replace(e, operand=operand)
        if isinstance(e, ast.Binary):
            left, right = self.expr(e.left, params), self.expr(e.right, params)
            return e if left is e.left and right is e.right else dataclasses.replace(e, left=left, right=right)
        return e

    def period(self, p: ast.Period | None, params):
        if p is None:
            return None
        start, end = self.expr(p.start, params), self.expr(p.end, params)
        return p if start is p.start and end is p.end else dataclasses.replace(p, start=start, end=end)

    def statement(self, st: ast.Statement, params):
        word = st.instruction.text.upper()
        args = []
        for i, a in enumerate(st.args):
            slot = ("position" if word == "POSITION" and (i == len(st.args) - 1 and i >= 1 or
                                                           i == 1 and len(st.args) == 3 and _is_name(a)) else
                    "shape" if word == "SHAPE" and i == 1 else
                    SLOT_OF[word] if word in SLOT_OF else
                    "object" if i == 0 and word in OBJECT_FIRST or word == "TOUCH" else "")
            args.append(self.expr(a, params, slot))
        if word == "POSITION" and len(args) == 2 and self.find_axes:
            args = self.axis_of(st, args)
        period = self.period(st.period, params)
        if len(args) == len(st.args) and all(a is b for a, b in zip(args, st.args)) and period is st.period:
            return st
        return dataclasses.replace(st, args=tuple(args), period=period)

    def axis_of(self, st: ast.Statement, args: list) -> list:
        """`POSITION obj, NAME`: the axis is the one of obj's with a position NAME."""
        obj, name = args
        if not isinstance(obj, ast.String) or not isinstance(name, ast.String):
            return args  # a routine's parameters: the scheduler finds the axis, or the place, once they are bound
        if name.value in self.objects:
            return args  # MOVE obj TO another object: a goal in space (mop/goals.py, PlaceGoal)
        o = self.objects.get(obj.value)
        if o is None:
            self.error(f"unknown object '{obj.value}'" + did_you_mean(obj.value, self.objects) if self.objects else
                       "a POSITION without an axis finds it in the loaded bodies, and none is loaded", obj.span)
            return args
        axes = [k for k, a in enumerate(o.axes, 1) if name.value in a.positions]
        if len(axes) == 1:
            return [obj, ast.Number(float(axes[0]), name.span), name]
        if not axes:
            known = sorted({p for a in o.axes for p in a.positions})
            places = [n for n in self.objects if n != obj.value]
            if did_you_mean(name.value, known):
                self.error(f"'{obj.value}' has no named position '{name.value}' on any axis"
                           + did_you_mean(name.value, known), name.span)
                return args
            listed = (f"; the objects are {', '.join(places[:12])}{' …' if len(places) > 12 else ''}"
                      if places else "; there is no other object")
            listed += f", and the named positions of '{obj.value}' {', '.join(known)}" if known else \
                f", and '{obj.value}' has no named positions"
            self.error(f"MOVE {obj.value} TO '{name.value}': '{name.value}' is neither an object to go to nor a "
                       f"named position of '{obj.value}'" + (did_you_mean(name.value, places) or listed),
                       name.span)
        else:
            self.error(f"'{name.value}' is a named position of axes {', '.join(map(str, axes[:-1]))} and {axes[-1]} of "
                       f"'{obj.value}': say which (MOVE {obj.value} {axes[0]} TO {name.value})", name.span)
        return args

    def item(self, item, params: dict[str, str]):
        if isinstance(item, ast.Assign):
            value = self.expr(item.value, params)
            return item if value is item.value else dataclasses.replace(item, value=value)
        if item.label is not None:
            params = {**params, **{p.text: item.label.name.text for p in item.label.params or ()}}
        if isinstance(item, ast.Statement):
            return self.statement(item, params)
        members = tuple(self.item(m, params) for m in item.members)
        period = self.period(item.period, params)
        if period is item.period and all(a is b for a, b in zip(members, item.members)):
            return item
        return dataclasses.replace(item, members=members, period=period)


def _is_name(e) -> bool:
    return isinstance(e, (ast.Var, ast.String))


def resolve(program: ast.Program, scene: Scene, globals_: dict[str, ast.Assign],
            errors: list[MopError], find_axes: bool = True, misspelt: bool = True) -> ast.Program:
    """The program with its bare names of objects, named positions and
    shading modes made strings, and (with `find_axes`) each POSITION without
    an axis given its axis; errors added for names that are also variables.
    With `misspelt`, a bare word in an object's or a position's place outside
    routines, which nothing else can make of, is taken as a (misspelt) name.
    The formatter resolves with neither, to write what was written."""
    names = _Names(program, scene, globals_, errors, find_axes, misspelt)
    items = tuple(names.item(item, _TOP) for item in program.items)
    if all(a is b for a, b in zip(items, program.items)):
        return program
    return dataclasses.replace(program, items=items)
