"""MOP in words: `IN FRAMES 76 TO 175 WITH B ROTATE PALM 1 BY 30` for
`76,175,B ROTATE "PALM",1,30`.

The paper's last word on MOP is that it "does not have a very natural
syntax". Every classic statement has a spelling in words here, and each is
the classic statement with its punctuation replaced by words: a frame period
`IN FRAMES start TO end`, its rate `WITH rate` or an adverb, a label `DEFINE
name [OF params] AS`, and for each instruction the words between its
operands (the table FORMS). So one table says both how a statement in words
is read and how it is written, and reading it is a rewriting of its tokens
into the classic tokens, which the one grammar then parses: the two forms
make the same syntax tree by construction, and may be mixed freely — even
within one statement.

Object names written bare (`PALM` for `"PALM"`) are a separate matter, for
the checker, which knows the loaded bodies (`mop/bare.py`)."""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cached_property

from lark import Token

from .runtime.errors import MopError, Span, did_you_mean

# Built-in rates said as adverbs: each says how the change sets off.
ADVERBS = {"STEADILY": "LINEAR", "SMOOTHLY": "SINE", "SLOWLY": "SLOWIN", "QUICKLY": "SLOWOUT"}
ADVERB_OF = {rate: adverb for adverb, rate in ADVERBS.items()}


@dataclass(frozen=True)
class Form:
    """How an instruction is written in words: the verb, then its operands
    with the words between them. In `pattern`, `<name>` is an operand
    (`<object>`: one word, the object's name), `,` a comma, a word in
    capitals a word of the form, and `[…]` an optional tail."""

    instruction: str
    verb: str
    pattern: str

    @cached_property
    def parts(self) -> tuple:
        parts, _ = _pattern_parts(re.findall(r"<[^>]+>|\[|\]|,|[A-Z]+", self.pattern), 0)
        return parts

    @cached_property
    def words(self) -> frozenset[str]:
        return frozenset(w for w in re.findall(r"(?<![<\w])[A-Z]+(?![\w>])", self.pattern))

    @cached_property
    def counts(self) -> tuple[int, ...]:
        """The numbers of operands it may take (one more for each optional tail)."""
        counts, n = [], 0
        for part in _flat(self.parts):
            if part == "[":
                counts.append(n)
            elif part[0] == "value":
                n += 1
        return (*counts, n)

    def __str__(self) -> str:
        return self.verb + " " + self.pattern.replace("<", "").replace(">", "")


def _pattern_parts(items: list[str], i: int) -> tuple[tuple, int]:
    parts: list[tuple] = []
    while i < len(items):
        item = items[i]
        if item == "[":
            inner, i = _pattern_parts(items, i + 1)
            parts.append(("optional", inner))
        elif item == "]":
            return tuple(parts), i + 1
        elif item == ",":
            parts.append(("comma",))
        elif item.startswith("<"):
            parts.append(("value", item[1:-1]))
        else:
            parts.append(("word", item))
        i += 1
    return tuple(parts), i


def _flat(parts):
    for part in parts:
        if part[0] == "optional":
            yield "["
            yield from _flat(part[1])
        else:
            yield part


# The instructions whose operands take words between them; the others are
# written in words as they are classic, with names bare (`SHADING FLAT`).
_CAMERA = "AT <ex>, <ey>, <ez> TOWARD <cx>, <cy>, <cz> [FOV <fov> [UP <ux>, <uy>, <uz>]]"
FORMS: tuple[Form, ...] = (
    Form("ROTATE", "ROTATE", "<object> <axis> BY <degrees>"),
    Form("MOVE", "MOVE", "<object> BY <dx>, <dy>, <dz>"),
    Form("POSITION", "MOVE", "<object> TO <position>"),
    Form("POSITION", "MOVE", "<object> <axis> TO <position>"),
    Form("POSITION", "MOVE", "<object> TO <place> SHORT BY <distance>"),
    Form("SHAPE", "SHAPE", "<object> TOWARD <shape> BY <amount>"),
    Form("CAMERA", "CAMERA", _CAMERA),
    Form("ORBIT", "ORBIT", _CAMERA),
    Form("RESOLUTION", "RESOLUTION", "<width> BY <height>"),
    Form("LIGHT", "LIGHT", "FROM <x>, <y>, <z>"),
    Form("CLIP", "CLIP", "<near> TO <far>"),
    Form("COLOR", "COLOR", "<object> <r>, <g>, <b>"),
    Form("TOUCH", "TOUCH", "<object> AND <object>"),
)
# A word that reads as a form of another instruction: POSITION is written as a MOVE … TO.
_READ_AS = {"POSITION": "MOVE"}
FORMS_BY_VERB: dict[str, tuple[Form, ...]] = {}
for _f in FORMS:
    FORMS_BY_VERB[_f.verb] = FORMS_BY_VERB.get(_f.verb, ()) + (_f,)
for _word, _verb in _READ_AS.items():
    FORMS_BY_VERB[_word] = tuple(f for f in FORMS_BY_VERB[_verb] if f.instruction == _word)
FORMS_OF: dict[str, tuple[Form, ...]] = {}
for _f in FORMS:
    FORMS_OF[_f.instruction] = FORMS_OF.get(_f.instruction, ()) + (_f,)

# The words of the forms of statements, periods and labels. They are words
# only where a form puts them: anywhere else they are names as any other.
PERIOD_WORDS = ("IN", "FRAMES", "AT", "FRAME", "TO", "WITH")
LABEL_WORDS = ("DEFINE", "OF", "AS")
CALL_WORDS = ("TO",)
WORDS = frozenset(PERIOD_WORDS) | frozenset(LABEL_WORDS) | frozenset(ADVERBS) | \
    frozenset(w for f in FORMS for w in f.words)

# Tokens that can end an expression, and those that can start one: one right
# after the other, with no operator or comma between, ends the first.
_ENDS = frozenset({"NUMBER", "NAME", "RPAR", "STRING"})
_STARTS = frozenset({"NUMBER", "NAME", "STRING", "LPAR"})


def juxtaposed(before: Token, tok: Token) -> bool:
    """Whether `tok` starts a new phrase after `before` (`1 BY`, `PALM 1`);
    a name before `(` is a function called, not two phrases."""
    return before.type in _ENDS and tok.type in _STARTS and not (before.type == "NAME" and tok.type == "LPAR")


def _is(tok: Token, word: str) -> bool:
    return tok.type == "NAME" and tok.value.upper() == word


def _synthetic(kind: str, value: str, at: Token) -> Token:
    return Token.new_borrow_pos(kind, value, at)


def _near(word: str, candidates: list[str]) -> str:
    """"; did you mean 'X'?" — also for the short words of the forms, where
    one letter wrong is too much for a ratio of likeness (BI for BY)."""
    hint = did_you_mean(word, candidates)
    if hint:
        return hint
    for c in candidates:
        if len(c) == len(word) and sum(a != b for a, b in zip(c, word)) == 1:
            return f"; did you mean '{c}'?"
    return ""


def _span(tok: Token, file: str) -> Span:
    # The lexer positions every token it makes, so none of these is None.
    return Span(file, tok.line or 0, tok.column or 0, tok.end_line or 0, tok.end_column or 0)


def _after(tok: Token, file: str) -> Span:
    return Span(file, tok.end_line or 0, tok.end_column or 0, tok.end_line or 0, (tok.end_column or 0) + 1)


class _Mismatch(Exception):
    def __init__(self, at: int, wanted: str):
        self.at = at
        self.wanted = wanted  # a word of the form, or an operand's name


# ------------------------------------------------------------------ reading

@dataclass
class Read:
    """A statement's tokens as the classic grammar reads them, and the words
    of the natural form that were in them (typed KEYWORD, for the editor)."""

    tokens: list[Token]
    keywords: list[Token]
    natural: bool  # some part of it was written in words


def _expression_end(toks: list[Token], i: int, words: frozenset[str]) -> int:
    """Where the expression starting at `i` ends: at a comma, or where a new
    phrase starts (juxtaposed). A word of the form cannot start one."""
    if i < len(toks) and toks[i].type == "NAME" and toks[i].value.upper() in words:
        return i
    depth, j = 0, i
    while j < len(toks):
        t = toks[j]
        if depth == 0 and (t.type == "COMMA" or (j > i and juxtaposed(toks[j - 1], t))):
            break
        if t.type == "LPAR":
            depth += 1
        elif t.type == "RPAR":
            depth -= 1
        j += 1
    return j


def _match(parts, toks: list[Token], i: int, words, values: list, seps: list) -> int:
    for part in parts:
        kind = part[0]
        if kind == "optional":
            inner = part[1]
            if i < len(toks) and inner and inner[0][0] == "word" and _is(toks[i], inner[0][1]):
                i = _match(inner, toks, i, words, values, seps)
            continue
        if kind == "value":
            if part[1] == "object":
                if i >= len(toks) or toks[i].type not in ("NAME", "STRING") or \
                        (toks[i].type == "NAME" and toks[i].value.upper() in words):
                    raise _Mismatch(i, "the object")
                values.append(toks[i:i + 1])
                i += 1
            else:
                j = _expression_end(toks, i, words)
                if j == i:
                    raise _Mismatch(i, f"the {part[1]}")
                values.append(toks[i:j])
                i = j
            if len(seps) < len(values) - 1:
                seps.append(None)  # juxtaposed: no word between
            continue
        if i >= len(toks):
            raise _Mismatch(i, "','" if kind == "comma" else part[1])
        if kind == "comma" and toks[i].type == "COMMA" or kind == "word" and _is(toks[i], part[1]):
            seps.append(toks[i])
            i += 1
            continue
        raise _Mismatch(i, "','" if kind == "comma" else part[1])
    return i


def _joined(values: list[list[Token]], seps: list) -> list[Token]:
    out: list[Token] = []
    for k, value in enumerate(values):
        if k:
            sep = seps[k - 1]
            out.append(_synthetic("COMMA", ",", sep if sep is not None else value[0]))
        out.extend(value)
    return out


def _mismatch_error(verb: str, forms: tuple[Form, ...], miss: _Mismatch, toks: list[Token],
                    instr: Token, file: str, text: str) -> MopError:
    shown = " or ".join(f"`{f}`" for f in forms)
    head = f"{verb} in words is {shown}"
    if miss.at >= len(toks):
        last = toks[-1] if toks else instr
        return MopError(f"{head}: the statement ends before {miss.wanted}", _after(last, file), text=text)
    tok = toks[miss.at]
    if miss.wanted == "end":
        return MopError(f"{head}: nothing more is expected here, not '{tok.value}'", _span(tok, file), text=text)
    hint = _near(tok.value.upper(), [miss.wanted]) if tok.type == "NAME" and miss.wanted.isupper() else ""
    wanted = miss.wanted if not miss.wanted.isupper() else f"the word {miss.wanted}"
    return MopError(f"{head}: expected {wanted} here, not '{tok.value}'{hint}", _span(tok, file), text=text)


def _uses_form(forms: tuple[Form, ...], toks: list[Token]) -> bool:
    """Whether an instruction's operands are written in words: a word of one
    of its forms stands between phrases, or the object is followed by the
    next operand with no comma. Classic operands never are (a missing comma
    in them keeps its classic message)."""
    words = frozenset().union(*(f.words for f in forms))
    depth = 0
    for j, t in enumerate(toks):
        if t.type == "LPAR":
            depth += 1
        elif t.type == "RPAR":
            depth -= 1
        elif depth == 0 and t.type == "NAME" and t.value.upper() in words and \
                (j == 0 or juxtaposed(toks[j - 1], t)):
            return True
    objects_first = any(f.parts[:1] == (("value", "object"),) for f in forms)
    return objects_first and len(toks) > 1 and toks[0].type in ("NAME", "STRING") and juxtaposed(toks[0], toks[1])


def read_operands(instr: Token, toks: list[Token], reserved: frozenset[str], file: str, text: str,
                  errors: list[MopError]) -> tuple[Token, list[Token], list[Token]] | None:
    """An instruction and its operands, read from words if they are written
    in words: the instruction (retyped, as POSITION for a MOVE … TO), the
    classic operand tokens and the words of the form. None, with the error
    added, when they follow no form."""
    word = instr.value.upper()
    forms = FORMS_BY_VERB.get(word)
    if forms is None:
        if word in reserved:
            return instr, toks, []
        return _read_call(instr, toks, file, text, errors)
    if not _uses_form(forms, toks):
        return instr, toks, []
    best: _Mismatch | None = None
    for form in forms:
        values: list = []
        seps: list = []
        words = form.words
        try:
            end = _match(form.parts, toks, 0, words, values, seps)
            if end != len(toks):
                raise _Mismatch(end, "end")
        except _Mismatch as miss:
            # Of two forms that fail at one word, the one that wanted a word there says more.
            if best is None or miss.at > best.at or (miss.at == best.at and best.wanted == "end"):
                best = miss
            continue
        keywords = [_synthetic("KEYWORD", s.value, s) for s in seps if s is not None and s.type == "NAME"]
        named = instr if form.instruction == word else _synthetic(instr.type, form.instruction, instr)
        return named, _joined(values, seps), keywords
    assert best is not None   # every form was tried and each failed with a mismatch
    errors.append(_mismatch_error(word, forms, best, toks, instr, file, text))
    return None


def _read_call(instr: Token, toks: list[Token], file: str, text: str,
               errors: list[MopError]) -> tuple[Token, list[Token], list[Token]] | None:
    """A call's arguments: separated by commas, the last of them may follow
    TO instead (`WALK CHARLIE TO TABLE`)."""
    depth = 0
    for j, t in enumerate(toks):
        if t.type == "LPAR":
            depth += 1
        elif t.type == "RPAR":
            depth -= 1
        elif depth == 0 and _is(t, "TO") and (j == 0 or juxtaposed(toks[j - 1], t)) and \
                (j + 1 == len(toks) or juxtaposed(t, toks[j + 1])):
            rest = toks[j + 1:]
            if not rest:
                errors.append(MopError(f"{instr.value} … TO: the statement ends before the last argument",
                                       _after(t, file), text=text))
                return None
            if any(r.type == "COMMA" for r in rest) or any(juxtaposed(a, b) for a, b in zip(rest, rest[1:])):
                bad = next(r for r in rest if r.type == "COMMA") if any(r.type == "COMMA" for r in rest) \
                    else next(b for a, b in zip(rest, rest[1:]) if juxtaposed(a, b))
                errors.append(MopError("TO comes before the last argument of a call: nothing more is "
                                       f"expected here, not '{bad.value}'", _span(bad, file), text=text))
                return None
            head = [*toks[:j], _synthetic("COMMA", ",", t)] if j else []
            return instr, [*head, *rest], [_synthetic("KEYWORD", t.value, t)]
    return instr, toks, []


def read_head(toks: list[Token], file: str, text: str, errors: list[MopError]) -> Read | None:
    """A statement's label and frame period read from words, if they are in
    words (`DEFINE name [OF p, …] AS`, `IN FRAMES s TO e [WITH r | adverb]`,
    `AT FRAME f …`): the statement's tokens with them made classic. None,
    with the error added, when a form is begun and not followed."""
    out = list(toks)
    keywords: list[Token] = []
    natural = False
    p = 0
    if len(out) >= 3 and _is(out[0], "DEFINE") and out[1].type == "NAME" and out[2].type == "NAME":
        label = _read_label(out, file, text, errors)
        if label is None:
            return None
        head, p, words = label
        keywords += words
        out = head + out[p:]
        p = len(head)
        natural = True
    elif len(out) >= 2 and out[0].type == "NAME" and out[1].type == "COLON":
        p = 2
    elif out and out[0].type == "NAME" and out[0].value.upper() != "DEFINE":
        # NAME(params): — a classic label with parameters
        j = 1
        if j < len(out) and out[j].type == "LPAR":
            while j < len(out) and out[j].type != "RPAR":
                j += 1
            if j + 1 < len(out) and out[j + 1].type == "COLON":
                p = j + 2
    period = _read_period(out, p, file, text, errors)
    if period is False:
        return None
    if period is not None:
        tokens, words = period
        out = out[:p] + tokens
        keywords += words
        natural = True
    return Read(out, keywords, natural)


def _read_label(toks: list[Token], file: str, text: str, errors: list[MopError]):
    """`DEFINE name [OF p1, p2, …] AS` → `name(p1, p2, …):`."""
    name = toks[1]
    words = [_synthetic("KEYWORD", toks[0].value, toks[0])]
    j = 2
    params: list[Token] = []
    if _is(toks[j], "OF"):
        words.append(_synthetic("KEYWORD", toks[j].value, toks[j]))
        j += 1
        while True:
            if j >= len(toks) or toks[j].type != "NAME":
                at = toks[j] if j < len(toks) else None
                errors.append(MopError("DEFINE name OF parameters AS: expected a parameter's name here"
                                       + (f", not '{at.value}'" if at else ""),
                                       _span(at, file) if at else _after(toks[-1], file), text=text))
                return None
            params.append(toks[j])
            j += 1
            if j < len(toks) and toks[j].type == "COMMA":
                params.append(toks[j])
                j += 1
                continue
            break
    if j >= len(toks) or not _is(toks[j], "AS"):
        at = toks[j] if j < len(toks) else None
        got = f", not '{at.value}'" + (_near(at.value.upper(), ["AS", "OF"]) if at.type == "NAME" else "") \
            if at else ""
        errors.append(MopError(f"DEFINE name [OF parameters] AS statement: expected the word AS here{got}",
                               _span(at, file) if at else _after(toks[-1], file), text=text))
        return None
    words.append(_synthetic("KEYWORD", toks[j].value, toks[j]))
    head = [_synthetic("NAME", name.value, name)]
    if params:
        head += [_synthetic("LPAR", "(", toks[2]), *params, _synthetic("RPAR", ")", toks[j])]
    head.append(_synthetic("COLON", ":", toks[j]))
    return head, j + 1, words


def _read_period(toks: list[Token], p: int, file: str, text: str, errors: list[MopError]):
    """`IN FRAMES s TO e` / `AT FRAME f`, then `WITH rate` or an adverb, at
    `toks[p:]`: the classic period's tokens and the rest, and the words;
    None when there is none in words; False after an error."""
    n = len(toks)
    if p + 2 >= n or toks[p].type != "NAME" or toks[p + 1].type != "NAME":
        return None
    first = toks[p].value.upper()
    if first not in ("IN", "AT") or not juxtaposed(toks[p + 1], toks[p + 2]):
        return None
    want = "FRAMES" if first == "IN" else "FRAME"
    second = toks[p + 1]
    if second.value.upper() != want:
        errors.append(MopError(f"a frame period in words is `IN FRAMES start TO end` or `AT FRAME n`: expected "
                               f"the word {want} here, not '{second.value}'"
                               + _near(second.value.upper(), ["FRAMES", "FRAME"]), _span(second, file),
                               text=text))
        return False
    words = [_synthetic("KEYWORD", toks[p].value, toks[p]), _synthetic("KEYWORD", second.value, second)]
    i = p + 2
    no_words = frozenset({"TO", "WITH", *ADVERBS})
    j = _expression_end(toks, i, no_words)
    if j == i:
        errors.append(MopError(f"{first} {want}: expected the first frame here", _span(toks[i], file), text=text))
        return False
    start = toks[i:j]
    if first == "IN":
        if j >= n or not _is(toks[j], "TO"):
            at = toks[j] if j < n else None
            errors.append(MopError("a frame period in words is `IN FRAMES start TO end`: expected the word TO "
                                   "here" + (f", not '{at.value}'" + (_near(at.value.upper(), ["TO"])
                                                                      if at.type == "NAME" else "") if at else ""),
                                   _span(at, file) if at else _after(toks[-1], file), text=text))
            return False
        to = toks[j]
        words.append(_synthetic("KEYWORD", to.value, to))
        i = j + 1
        j = _expression_end(toks, i, no_words)
        if j == i:
            where = _span(toks[i], file) if i < n else _after(to, file)
            errors.append(MopError("IN FRAMES start TO end: expected the last frame here", where, text=text))
            return False
        end = toks[i:j]
        period = [*start, _synthetic("COMMA", ",", to), *end]
    else:
        period = [*start, _synthetic("COMMA", ",", start[-1]), *start]
    i = j
    if i < n and _is(toks[i], "WITH"):
        words.append(_synthetic("KEYWORD", toks[i].value, toks[i]))
        if i + 1 >= n or toks[i + 1].type != "NAME":
            at = toks[i + 1] if i + 1 < n else None
            errors.append(MopError("WITH names the rate: a built-in rate or the label of a TABLE or RATE",
                                   _span(at, file) if at else _after(toks[i], file), text=text))
            return False
        period += [_synthetic("COMMA", ",", toks[i]), toks[i + 1]]
        i += 2
    elif i < n and toks[i].type == "NAME" and toks[i].value.upper() in ADVERBS:
        adverb = toks[i]
        period += [_synthetic("COMMA", ",", adverb), _synthetic("NAME", ADVERBS[adverb.value.upper()], adverb)]
        i += 1
    if i >= n:
        errors.append(MopError("a frame period must be followed by an instruction on the same line",
                               _after(toks[-1], file), text=text))
        return False
    return period + toks[i:], words


# ------------------------------------------------------------------ writing

def period_words(start: str, end: str, rate: str | None) -> str:
    """A frame period in words, its parts already written."""
    head = f"AT FRAME {start}" if start == end else f"IN FRAMES {start} TO {end}"
    if rate is None:
        return head
    return f"{head} {ADVERB_OF[rate]}" if rate in ADVERB_OF else f"{head} WITH {rate}"


def label_words(name: str, params: tuple[str, ...] | None) -> str:
    return f"DEFINE {name} OF {', '.join(params)} AS" if params else f"DEFINE {name} AS"


def operand_words(instruction: str, operands: list[str], is_name: list[bool]) -> tuple[str, str] | None:
    """An instruction and its operands (already written) in words: the verb
    and the rest; None when it has no form for that many operands (it is
    then written as it is classic). `is_name` says which operands are names
    (strings): a call writes its last after TO."""
    for form in FORMS_OF.get(instruction, ()):
        if len(operands) not in form.counts:
            continue
        # An axis is a number and a place a name: POSITION "C", "TABLE", 1 stops short, "C", 1, "OPEN" turns.
        kinds = [p[1] for p in _flat(form.parts) if p != "[" and p[0] == "value"]
        if instruction == "POSITION" and any((k == "axis" and named) or (k == "place" and not named)
                                             for k, named in zip(kinds, is_name)):
            continue
        return form.verb, _fill(form.parts, iter(operands), len(operands))
    return None


def call_words(operands: list[str], is_name: list[bool]) -> str:
    if len(operands) >= 1 and is_name[-1]:
        head = ", ".join(operands[:-1])
        return (head + " TO " if head else "TO ") + operands[-1]
    return ", ".join(operands)


def _fill(parts, operands, left: int) -> str:
    pieces: list[str] = []
    for part in parts:
        kind = part[0]
        if kind == "optional":
            if left > 0:
                pieces.append(_fill(part[1], operands, left))
        elif kind == "value":
            pieces.append(next(operands))
            left -= 1
        elif kind == "comma":
            pieces[-1] += ","
        else:
            pieces.append(part[1])
    return " ".join(pieces)
