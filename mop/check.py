"""The checker: what every name in a MOP program refers to, and every problem
that can be seen before the frame loop runs, reported all at once.

It collects the definitions (labels, rates, globals, the bodies the program
LOADs), sorts statements into the paper's two lists — known statements, and
routines (the unknown list: statements and groups that use a variable no global
binds, or that some statement calls) — and checks each statement against the
instruction it names. The scheduler (`schedule.py`) then runs what is known and
reports what only shows when values are bound. The language server reuses both."""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from . import ast, bare
from .expr import CONSTANTS, FUNCTIONS, Poisoned, evaluate, poisoned, uses_query, variables
from .rates import BUILTIN, Rate, RateError, formula_rate, table_rate
from .runtime import opcodes as oc
from .runtime.errors import MopError, MopErrors, MopWarning, did_you_mean
from .runtime.scene import Scene

# The MOTION instructions a MOP statement may name, with the kind of each
# argument, derived from the opcode table: names are strings, the rest numbers.
_MOTION_WORDS = ("ROTATE", "MOVE", "POSITION", "SHAPE", "CAMERA", "RESOLUTION", "BACKGROUND", "INTENSITY",
                 "AMBIENT", "LIGHT", "CLIP", "SHADING", "SUBDIVIDE", "ANTIALIAS", "COLOR",
                 "LOAD")
_KIND = {k: ("string" if k in "OSHPMB" else "number") for k in oc.KIND_NAMES}
# The instructions whose first operand is an object, and those whose second is one of its axes.
OBJECT_FIRST = tuple(w for w in _MOTION_WORDS if oc.BY_MNEMONIC[w][0].operands[:1] == "O")
AXIS_SECOND = tuple(w for w in OBJECT_FIRST if oc.BY_MNEMONIC[w][0].operands[1:2] == "A")


@dataclass(frozen=True)
class Signature:
    word: str
    shapes: tuple[tuple[str, ...], ...]  # the kinds of the arguments, one tuple per accepted count
    names: tuple[str, ...]  # the arguments' names, as many as the most it takes
    doc: str  # what it does
    setup_only: bool = False  # no frame period, at top level only

    @property
    def counts(self) -> str:
        n = [str(len(s)) for s in self.shapes]
        return n[0] if len(n) == 1 else ", ".join(n[:-1]) + " or " + n[-1]

    @property
    def operands(self) -> str:
        """The arguments as messages name them: `object axis degrees`."""
        return " ".join(self.names)


def _motion_signature(word: str) -> Signature:
    """A MOTION instruction's signature, from the opcode table: one shape for
    each of its opcodes, whose docs (each adding to the one before) are read
    as one."""
    ops = oc.BY_MNEMONIC[word]
    return Signature(word, tuple(tuple(_KIND[k] for k in op.operands) for op in ops),
                     max((op.names for op in ops), key=len), ", ".join(op.doc for op in ops),
                     setup_only=(word == "LOAD"))


INSTRUCTIONS: dict[str, Signature] = {w: _motion_signature(w) for w in _MOTION_WORDS}
# MOTION's SHAPE sets a weight; MOP's changes it over the period, as ROTATE changes an angle (docs/mop.md, Shapes).
INSTRUCTIONS["SHAPE"] = Signature("SHAPE", INSTRUCTIONS["SHAPE"].shapes, ("object", "shape", "amount"),
                                  "changes how far the object is toward one of its shapes by the amount, spread "
                                  "over the period (each weight from 0, the object's POINTS, to 1, the shape)")
INSTRUCTIONS["TABLE"] = Signature("TABLE", (), ("v1", "v2", "…"), "a rate: samples at equal times, linear between")
INSTRUCTIONS["RATE"] = Signature("RATE", (("number",),), ("formula",), "a rate given by a formula, T from 0 to 1")
INSTRUCTIONS["FRAMES"] = Signature("FRAMES", (("number",),), ("n",), "the film has n frames", setup_only=True)
# MOP's own camera move, which MOTION needs no opcode for: the compiler writes
# it out as one CAMERA a frame (mop/schedule.py), so it takes CAMERA's operands.
INSTRUCTIONS["ORBIT"] = Signature("ORBIT", INSTRUCTIONS["CAMERA"].shapes, INSTRUCTIONS["CAMERA"].names,
                                  "over its period, takes the camera round its centre of interest to the eye "
                                  "given: direction and distance change, not the eye in a straight line")
# The conflict check's exemption (mop/conflicts.py): it moves nothing, so MOTION has no opcode for it.
INSTRUCTIONS["TOUCH"] = Signature("TOUCH", (("string", "string"),), ("object", "object"),
                                  "the two objects are meant to touch, over the period (at set-up, all film "
                                  "long): no conflict between them is reported")
# The words that MOP itself provides (the frame loop) or that belong to the teletype.
NOT_IN_MOP = {
    "DISPLAY": "the frame loop ends every frame with DISPLAY by itself",
    "READ": "MOP programs are one file; LOAD the bodies they move",
    "ANGLE": f"in MOP, ask in an expression: {FUNCTIONS['ANGLE'].signature}",
    "TOGO": f"in MOP, ask in an expression: {FUNCTIONS['TOGO'].signature}",
    "WHERE": "WHERE is a teletype query; ANGLE() and TOGO() work in expressions",
}
RESERVED = frozenset(INSTRUCTIONS) | {"BEGIN", "END"} | frozenset(NOT_IN_MOP)
MAX_FRAMES = 1_000_000  # eleven and a half hours of film at 24 frames a second
# Bound by a call with a frame period, never by a global.
FRAME_NAMES = ("FIRST", "LAST")


@dataclass
class Routine:
    """An entry of the unknown list (or a known statement or group, which a
    call may not name): its item, and the parameters a call binds."""

    name: str
    item: ast.Statement | ast.Group
    params: tuple[str, ...]
    declared: bool
    free: tuple[str, ...]  # every unbound variable it uses, in order of appearance
    called: bool = False

    @property
    def is_routine(self) -> bool:
        return self.called or bool(self.free)


@dataclass
class Definitions:
    file: str
    text: str
    labels: dict[str, Routine] = field(default_factory=dict)
    rates: dict[str, Rate] = field(default_factory=lambda: dict(BUILTIN))
    rate_items: dict[str, ast.Statement] = field(default_factory=dict)
    globals: dict[str, object] = field(default_factory=dict)
    global_items: dict[str, ast.Assign] = field(default_factory=dict)
    loads: list[tuple[Path, ast.Statement]] = field(default_factory=list)
    frames: int | None = None
    scene: Scene = field(default_factory=Scene)
    known: list[ast.Statement | ast.Group] = field(default_factory=list)
    setup: list[ast.Statement] = field(default_factory=list)  # LOAD, FRAMES, TABLE, RATE: done here
    bodies_ok: bool = True  # False: a body failed to load, so object names cannot be judged
    program: ast.Program | None = None  # as checked: bare names resolved (mop/bare.py)


def type_message(word: str, want: str, got) -> str:
    if want == "number":
        return f"{word} expects a number here, not the string \"{got}\""
    return f"{word} expects a string here (a name in quotes), not {got:g}"


def walk(items):
    """Every statement and group, members included, in source order."""
    for item in items:
        yield item
        if isinstance(item, ast.Group):
            yield from walk(item.members)


def statements_of(item):
    """The statements of an item: itself, or its members (nested)."""
    if isinstance(item, ast.Statement):
        yield item
    elif isinstance(item, ast.Group):
        for m in item.members:
            yield from statements_of(m)


def expressions_of(item: ast.Item) -> Iterator[ast.Expr]:
    """The expressions an item is run with: each period's ends and each
    statement's arguments, its members' included, in source order. A
    global's value is not one of them: it is worked out once, before."""
    if isinstance(item, ast.Assign):
        return
    if item.period is not None:
        yield item.period.start
        yield item.period.end
    if isinstance(item, ast.Statement):
        yield from item.args
    else:
        for m in item.members:
            yield from expressions_of(m)


def _free_variables(item, bound: set[str]) -> list[ast.Var]:
    """Variables an item uses that `bound` (globals, constants) does not bind,
    in order of first appearance, FIRST and LAST included."""
    seen: dict[str, ast.Var] = {}
    for expr in expressions_of(item):
        for v in variables(expr):
            if v.name not in bound and v.name not in seen:
                seen[v.name] = v
    return list(seen.values())


def check(program: ast.Program, base: Path | None = None) -> tuple[Definitions, list[MopError]]:
    """Collect the definitions of `program` and every problem visible before
    the frame loop. `base` is the folder LOAD paths are relative to."""
    text = program.text
    d = Definitions(program.file, text)
    errors: list[MopError] = []

    def error(message: str, span) -> None:
        errors.append(MopError(message, span, text=text))

    base = base if base is not None else Path(program.file).parent

    # -- bodies, which the object names are checked against and bare names resolved by
    for item in program.items:
        if isinstance(item, ast.Statement) and item.instruction.text.upper() == "LOAD":
            _load(d, item, base, errors)
    before = len(errors)
    load_bodies(d, errors)
    d.bodies_ok = len(errors) == before
    first_bindings: dict[str, ast.Assign] = {}
    for item in walk(program.items):
        if isinstance(item, ast.Assign):
            first_bindings.setdefault(item.name.text, item)
    program = d.program = bare.resolve(program, d.scene, first_bindings, errors)

    # -- definitions: labels, globals, set-up statements
    for item in walk(program.items):
        if isinstance(item, ast.Assign):
            name = item.name.text
            if name in d.global_items:
                error(f"'{name}' is already bound at line {d.global_items[name].span.line}", item.name.span)
            # T may be a global (the paper's `IN FRAMES T TO T+400`): in a RATE formula T is the time.
            elif name in CONSTANTS or name in FRAME_NAMES:
                error(f"'{name}' is a name MOP gives a value to; choose another", item.name.span)
            else:
                d.global_items[name] = item
            continue
        label = item.label
        if label is not None:
            name = label.name.text
            if name.upper() in RESERVED:
                error(f"'{name}' is a reserved word and cannot be a label", label.name.span)
            elif name in d.labels or name in d.rate_items:
                first = (d.labels.get(name) or d.rate_items.get(name))
                assert first is not None  # the name is in one of them
                first_line = first.item.span.line if isinstance(first, Routine) else first.span.line
                error(f"the label '{name}' is already used at line {first_line}", label.name.span)
            elif name in d.rates:
                error(f"'{name}' is a built-in rate and cannot be a label", label.name.span)
            elif isinstance(item, ast.Statement) and item.instruction.text.upper() in ("TABLE", "RATE"):
                d.rate_items[name] = item
            else:
                d.labels[name] = Routine(name, item, (), label.params is not None, ())

    # -- globals: evaluated in dependency order; a cycle is an error
    _evaluate_globals(d, errors)
    bound = set(d.globals) | set(CONSTANTS)

    # -- rates
    for name, st in d.rate_items.items():
        _define_rate(d, name, st, errors)

    # -- parameters and free variables of every labelled item
    for r in d.labels.values():
        free = _free_variables(r.item, bound)
        r.free = tuple(v.name for v in free)
        label = r.item.label
        assert label is not None  # a routine is a labelled item
        if label.params is not None:
            params = [p.text for p in label.params]
            for i, p in enumerate(label.params):
                if p.text in params[:i]:
                    error(f"the parameter '{p.text}' is declared twice", p.span)
                elif p.text in FRAME_NAMES:
                    error(f"'{p.text}' is bound by the caller's frame period; it cannot be a parameter", p.span)
            r.params = tuple(params)
            for v in free:
                if v.name not in params and v.name not in FRAME_NAMES:
                    error(f"'{v.name}' has no value: it is not a parameter of {r.name} nor a global"
                          + did_you_mean(v.name, [*params, *d.globals]), v.span)
        else:
            r.params = tuple(n for n in r.free if n not in FRAME_NAMES)

    for item in walk(program.items):
        if isinstance(item, ast.Group):
            for m in walk(item.members):
                if isinstance(m, ast.Statement) and m.instruction.text.upper() in ("LOAD", "FRAMES"):
                    error(f"{m.instruction.text.upper()} belongs at the top level of the program, not in a group",
                          m.instruction.span)

    # -- each statement against what it names
    for item in walk(program.items):
        if isinstance(item, ast.Statement):
            _check_statement(d, item, errors)
        if not isinstance(item, ast.Assign) and item.period is not None:
            _check_period(d, item.period, errors)

    # -- the two lists
    for item in program.items:
        if isinstance(item, ast.Assign):
            continue
        if isinstance(item, ast.Statement) and item.instruction.text.upper() in ("LOAD", "FRAMES", "TABLE", "RATE"):
            d.setup.append(item)
            continue
        if item.label is not None and item.label.name.text in d.labels:
            if d.labels[item.label.name.text].is_routine:
                continue
        elif _free_variables(item, bound):
            # Unlabelled and unbound: no call can ever give it values.
            for v in _free_variables(item, bound):
                error(f"'{v.name}' has no value" + did_you_mean(v.name, d.globals)
                      + ("" if v.name not in FRAME_NAMES else
                         ": FIRST and LAST are bound only when a routine is called with a frame period"), v.span)
            continue
        d.known.append(item)
    _routines_that_never_run(d, program, bound, errors)
    return d, errors


def _calls_in(d: Definitions, item) -> list[str]:
    """The labels an item's statements call, in source order."""
    return [st.instruction.text for st in statements_of(item) if st.instruction.text in d.labels]


def _routines_that_never_run(d: Definitions, program: ast.Program, bound: set[str],
                             errors: list[MopError]) -> None:
    """A routine runs only when a statement that runs calls it. One that no
    such statement calls is most often a typo (a variable misspelt makes a
    statement a routine): a warning says so, and what made it a routine.
    Routines called only by routines that never run are covered by the
    warning of the one that calls them, unless they only call each other."""
    reached: set[str] = set()
    work = [name for item in d.known for name in _calls_in(d, item)]
    while work:
        name = work.pop()
        if name not in reached:
            reached.add(name)
            work.extend(_calls_in(d, d.labels[name].item))
    idle = [item.label.name.text for item in program.items
            if not isinstance(item, ast.Assign) and item.label is not None
            and d.labels.get(item.label.name.text) is not None
            and d.labels[item.label.name.text].item is item
            and d.labels[item.label.name.text].is_routine and item.label.name.text not in reached]
    callers = {name: [c for c in idle if c != name and name in _calls_in(d, d.labels[c].item)] for name in idle}
    covered: set[str] = set()
    for name in sorted(idle, key=lambda n: bool(callers[n])):  # those nobody calls first
        if name in covered:
            continue
        work = [name]
        while work:
            n = work.pop()
            if n not in covered:
                covered.add(n)
                work.extend(c for c in _calls_in(d, d.labels[n].item) if c in callers)
        errors.append(_never_runs(d, d.labels[name], callers[name], bound))


def _never_runs(d: Definitions, r: Routine, callers: list[str], bound: set[str]) -> MopWarning:
    if callers:
        head = f"{r.name} is called only by {', '.join(dict.fromkeys(callers))}, which never runs, so it never runs"
    elif r.name in _calls_in(d, r.item):
        head = f"{r.name} is called only by itself, so it never runs"
    else:
        head = f"{r.name} is never called, so it never runs"
    assert r.item.label is not None  # a routine is a labelled item
    span = r.item.label.name.span
    free = [v for v in _free_variables(r.item, bound) if v.name not in FRAME_NAMES]
    frame_names = [n for n in FRAME_NAMES if n in r.free]
    reasons, suggestion = [], ""
    if r.declared:
        reasons.append(f"it has parameters ({', '.join(r.params)})" if r.params else "it declares parameters")
    elif free:
        # The name with a likely correction goes last: the suggestion names it (and the editor's quick fix reads it so).
        close = [(v, did_you_mean(v.name, d.globals)) for v in free]
        close.sort(key=lambda vs: bool(vs[1]))
        culprit, suggestion = close[-1] if close[-1][1] else (free[0], "")
        span = culprit.span
        names = [f"'{v.name}'" for v, _ in close]
        listed = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " or " + names[-1]
        reasons.append(f"no global binds {listed}")
    if frame_names and not r.declared:
        reasons.append(f"it uses {' and '.join(frame_names)}, which only a call with a frame period binds")
    why = f": it is a routine because {', and '.join(reasons)}" if reasons else ""
    return MopWarning(head + why + suggestion, span, text=d.text)


def _evaluate_globals(d: Definitions, errors: list[MopError]) -> None:
    """Each global evaluated after the globals it uses, by a walk with a
    stack of its own, so that a chain of thousands of globals is as good as
    a short one. A cycle is an error at the global that closes it; a global
    whose evaluation fails leaves every global waiting on it without a value
    (poisoned: they are not reported again)."""
    done: set[str] = set()

    def uses(name: str):
        return iter([v.name for v in variables(d.global_items[name].value) if v.name in d.global_items])

    for root in d.global_items:
        if root in done:
            continue
        frames = [(root, uses(root))]  # the chain being evaluated, root first
        on_chain = {root: 0}
        failure: Exception | None = None
        while frames and failure is None:
            name, pending = frames[-1]
            dep = next(pending, None)
            if dep is not None:
                if dep in on_chain:
                    cycle = " → ".join([*(f[0] for f in frames[on_chain[dep]:]), dep])
                    failure = MopError(f"the globals depend on each other in a cycle: {cycle}",
                                       d.global_items[dep].name.span, text=d.text)
                elif dep in done:
                    if dep not in d.globals:
                        failure = Poisoned()  # its own error is reported already
                else:
                    on_chain[dep] = len(frames)
                    frames.append((dep, uses(dep)))
                continue
            frames.pop()
            del on_chain[name]
            done.add(name)
            item = d.global_items[name]
            try:
                if uses_query(item.value):
                    raise MopError("a global cannot ask where things are (ANGLE, TOGO, X, DISTANCE…): ask in the statement that needs them",
                                   item.value.span, text=d.text)
                env = {v.name: d.globals[v.name] for v in variables(item.value) if v.name in d.global_items}
                d.globals[name] = evaluate(item.value, env, text=d.text)
            except MopError as err:
                failure = err
        done.update(f[0] for f in frames)
        if isinstance(failure, MopError) and not any(e.span == failure.span and e.message == failure.message
                                                     for e in errors):
            errors.append(failure)
    for name in d.global_items:
        if name not in d.globals:
            d.globals[name] = poisoned


def _define_rate(d: Definitions, name: str, st: ast.Statement, errors: list[MopError]) -> None:
    word = st.instruction.text.upper()
    if st.period is not None:
        errors.append(MopError(f"a {word} defines a rate and takes no frame period", st.period.span, text=d.text))
    try:
        if word == "TABLE":
            if not st.args:
                raise MopError("a TABLE needs at least one value", st.instruction.span, text=d.text)
            values = []
            for a in st.args:
                v = evaluate(a, d.globals, text=d.text)
                if isinstance(v, str):
                    raise MopError("TABLE values are numbers, not strings", a.span, text=d.text)
                values.append(v)
            d.rates[name] = table_rate(name, values)
        else:
            if len(st.args) != 1:
                raise MopError("RATE takes one formula in T", st.instruction.span, text=d.text)
            formula = st.args[0]
            for v in variables(formula):
                if v.name != "T" and v.name not in d.globals and v.name not in CONSTANTS:
                    raise MopError(f"'{v.name}' has no value: a RATE formula may use T, globals and PI"
                                   + did_you_mean(v.name, ["T", *d.globals]), v.span, text=d.text)
            if uses_query(formula):
                raise MopError("a RATE formula cannot ask where things are (ANGLE, TOGO, X, DISTANCE…)", formula.span, text=d.text)
            env = dict(d.globals)

            def r(t, formula=formula, env=env):
                value = evaluate(formula, {**env, "T": t}, vector=True, text=d.text)
                if isinstance(value, str):
                    raise MopError("a RATE formula is a number, not a string", formula.span, text=d.text)
                return value

            d.rates[name] = formula_rate(name, r)
    except RateError as err:
        errors.append(MopError(f"invalid rate '{name}': {err}", st.span, text=d.text))
    except MopError as err:
        errors.append(err)


def _load(d: Definitions, st: ast.Statement, base: Path, errors: list[MopError]) -> None:
    if st.period is not None:
        errors.append(MopError("LOAD takes no frame period: bodies are loaded before frame 1",
                               st.period.span, text=d.text))
        return
    if len(st.args) != 1 or not isinstance(st.args[0], ast.String):
        errors.append(MopError('LOAD takes the path of a body file in quotes: LOAD "hand.body"',
                               st.instruction.span, text=d.text))
        return
    path = base / st.args[0].value
    d.loads.append((path, st))


def scene_of(program: ast.Program, base: Path) -> Scene | None:
    """The bodies a program LOADs, or None if one of them cannot be loaded
    (the formatter judges bare names by them)."""
    d = Definitions(program.file, program.text)
    errors: list[MopError] = []
    for item in program.items:
        if isinstance(item, ast.Statement) and item.instruction.text.upper() == "LOAD":
            _load(d, item, base, errors)
    load_bodies(d, errors)
    return None if errors else d.scene


def load_bodies(d: Definitions, errors: list[MopError]) -> None:
    """Load the bodies in the order of their paths, so that the order of the
    LOAD statements never matters."""
    for path, st in sorted(d.loads, key=lambda ps: str(ps[0])):
        written = st.args[0]
        assert isinstance(written, ast.String)  # _load keeps only a LOAD of one quoted path
        try:
            d.scene.load_body(path)
        except MopError as err:
            for e in (err.errors if isinstance(err, MopErrors) else [err]):
                # A body that cannot be read is the LOAD statement's problem, named as written.
                errors.append(e if e.span else MopError(e.message.replace(str(path), written.value),
                                                        written.span, text=d.text))


def _check_period(d: Definitions, period: ast.Period, errors: list[MopError]) -> None:
    # A rate that is defined but invalid has its own error, at its definition.
    if period.rate is not None and period.rate.text not in d.rates and period.rate.text not in d.rate_items:
        errors.append(MopError(f"undefined rate '{period.rate.text}'"
                               + did_you_mean(period.rate.text, [*d.rates]), period.rate.span, text=d.text))
    for e in (period.start, period.end):
        if isinstance(e, ast.String):
            errors.append(MopError("a frame number is a number, not a string", e.span, text=d.text))
        elif uses_query(e):
            errors.append(MopError("a frame period cannot ask where things are (ANGLE, TOGO, X, DISTANCE…): frames are fixed before the "
                                   "film runs", e.span, text=d.text))
    _check_order(d, period, errors)


def _check_order(d: Definitions, period: ast.Period, errors: list[MopError]) -> None:
    """A period of fixed frames that ends before it starts would never run.
    One that depends on a call (FIRST, LAST, a parameter) may: that is how a
    routine that calls itself ends, so the call expansion lets it be."""
    if any(v.name not in d.globals for e in (period.start, period.end) for v in variables(e)):
        return
    try:
        start, end = (evaluate(e, d.globals, text=d.text) for e in (period.start, period.end))
    except (MopError, Poisoned):
        return  # reported where the period is expanded
    if isinstance(start, str) or isinstance(end, str) or not end < start:
        return
    errors.append(MopError(f"this period ends at frame {end:g}, before it starts (frame {start:g}), so "
                           "nothing would run: a period is the first frame, then the last", period.span,
                           text=d.text))


def _check_statement(d: Definitions, st: ast.Statement, errors: list[MopError]) -> None:
    word = st.instruction.text
    upper = word.upper()

    def error(message: str, span) -> None:
        errors.append(MopError(message, span, text=d.text))

    if upper in NOT_IN_MOP:
        error(f"{upper} is not a MOP statement: {NOT_IN_MOP[upper]}", st.instruction.span)
        return
    if upper in ("TABLE", "RATE"):
        if st.label is None:
            error(f"a {upper} needs a label to name the rate: B: {upper} …", st.instruction.span)
        return
    if upper == "FRAMES":
        if st.period is not None:
            error("FRAMES takes no frame period", st.period.span)
        if len(st.args) != 1:
            error("FRAMES takes one number: FRAMES 1440", st.instruction.span)
            return
        try:
            n = evaluate(st.args[0], d.globals, text=d.text)
        except MopError as err:
            errors.append(err)
            return
        if isinstance(n, str) or n != int(n) or not 1 <= n <= MAX_FRAMES:
            error(f"FRAMES is a whole number of frames, from 1 to {MAX_FRAMES}", st.args[0].span)
        elif d.frames is not None:
            error("FRAMES is given twice", st.instruction.span)
        else:
            d.frames = int(n)
        return
    if upper in INSTRUCTIONS:
        sig = INSTRUCTIONS[upper]
        if upper == "LOAD":
            return
        counts = [len(s) for s in sig.shapes]
        if upper == "POSITION" and len(st.args) == 2:
            return  # an axis mop/bare.py found or reported, or a place: judged when the sweep binds it
        if upper == "POSITION" and len(st.args) == 3 and isinstance(st.args[1], ast.String) and \
                not isinstance(st.args[2], ast.String):
            return  # MOVE obj TO place SHORT BY d: the place is judged by the sweep, with its values
        if len(st.args) not in counts:
            error(f"{upper} takes {sig.counts} arguments ({sig.operands}), not {len(st.args)}", st.instruction.span)
            return
        shape = sig.shapes[counts.index(len(st.args))]
        for arg, kind in zip(st.args, shape):
            # Literals only: the scheduler judges every value, with these same words.
            if kind == "number" and isinstance(arg, ast.String):
                error(type_message(upper, "number", arg.value), arg.span)
            elif kind == "string" and isinstance(arg, ast.Number):
                error(type_message(upper, "string", arg.value), arg.span)
        _check_names(d, st, upper, errors)
        return
    # A call.
    routine = d.labels.get(word)
    if routine is None:
        if word in d.rate_items or word in d.rates:
            error(f"'{word}' is a rate, not a routine: use it as the rate of a frame period", st.instruction.span)
        elif word in d.global_items:
            error(f"'{word}' is a variable, not a routine", st.instruction.span)
        else:
            error(f"undefined instruction or label '{word}'"
                  + did_you_mean(word, [*d.labels, *INSTRUCTIONS]), st.instruction.span)
        return
    routine.called = True
    if len(st.args) != len(routine.params):
        params = ", ".join(routine.params) or "none"
        error(f"{word} takes {len(routine.params)} argument{'s' if len(routine.params) != 1 else ''} "
              f"({params}), not {len(st.args)}", st.instruction.span)
    fixed = fixed_frames(d, routine.item) if st.period is not None else None
    if fixed is not None:
        assert st.period is not None and fixed.period is not None  # a statement of fixed frames has a period
        error(f"{word} runs in frames of its own — every statement of it has a period of fixed frames "
              f"(line {fixed.span.line}: {_source_text(d, fixed.period.span)}) — so the frames of this call "
              f"would not apply: call it without a frame period, or write its periods from FIRST and LAST",
              st.period.span)


# Statements that define rather than run: they take no frames from a call.
_DEFINING = ("TABLE", "RATE", "LOAD", "FRAMES")


def fixed_frames(d: Definitions, item, fixed=None):
    """The statement or group whose period shows that `item` runs in frames
    of its own whatever calls it: every statement of it has, or takes from
    its group, a period that uses nothing but globals. None when some
    statement takes its frames from the call (no period, or one that uses
    FIRST, LAST or a parameter)."""
    if item.period is not None:
        if any(v.name not in d.globals for e in (item.period.start, item.period.end) for v in variables(e)):
            return None
        fixed = fixed or item
    if isinstance(item, ast.Statement):
        return fixed
    members = [m for m in item.members
               if not isinstance(m, ast.Assign) and not (isinstance(m, ast.Statement)
                                                         and m.instruction.text.upper() in _DEFINING)]
    found = [fixed_frames(d, m, fixed) for m in members]
    return found[0] if members and all(f is not None for f in found) else None


def _source_text(d: Definitions, span) -> str:
    """The words a span covers on its line, as written."""
    line = d.text.split("\n")[span.line - 1]
    end = span.end_col if span.end_line == span.line and span.end_col else len(line) + 1
    return " ".join(line[span.col - 1:end - 1].split())


def _check_names(d: Definitions, st: ast.Statement, word: str, errors: list[MopError]) -> None:
    """Object, axis and named-position literals against the loaded bodies."""
    # With no bodies (or bodies that failed to load), the names cannot be judged.
    if not d.scene.objects or word not in OBJECT_FIRST:
        return
    obj = st.args[0]
    if not isinstance(obj, ast.String):
        return
    names = [o.name for o in d.scene.objects]
    if obj.value not in names:
        errors.append(MopError(f"unknown object '{obj.value}'" + did_you_mean(obj.value, names), obj.span,
                               text=d.text))
        return
    if word == "SHAPE" and isinstance(st.args[1], ast.String):
        try:
            d.scene.shape(obj.value, st.args[1].value)
        except MopError as err:
            errors.append(MopError(err.message, st.args[1].span, text=d.text))
        return
    if word in AXIS_SECOND:
        axis_arg = st.args[1]
        if not isinstance(axis_arg, ast.Number) or not math.isfinite(axis_arg.value):
            return  # a number too large is the scheduler's to report, at the number
        axes = d.scene.get(obj.value).axes
        k = axis_arg.value
        if k != int(k) or not 1 <= k <= len(axes):
            have = f"axes 1 to {len(axes)}" if len(axes) > 1 else ("axis 1" if axes else "no axes")
            errors.append(MopError(f"'{obj.value}' has {have}; there is no axis {k:g}", axis_arg.span, text=d.text))
            return
        if word == "POSITION" and isinstance(st.args[2], ast.String):
            try:
                d.scene.named_position(obj.value, int(k), st.args[2].value)
            except MopError as err:
                errors.append(MopError(err.message, st.args[2].span, text=d.text))
