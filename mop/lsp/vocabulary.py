"""The words of MOP as an editor shows them: an instruction's signature and
what it does, a built-in rate's formula, a rate's curve as a sparkline, a
value as a hover writes it.

Nothing here is decided anew: the signatures come from the checker's table
(`mop.check.INSTRUCTIONS`, itself derived from the opcode table), the rates'
words from `mop.rates`, the functions' from `mop.expr.FUNCTIONS`. Only BEGIN
and END, which are the parser's and no instruction's, are described here."""

from __future__ import annotations

from .. import natural
from ..check import INSTRUCTIONS, NOT_IN_MOP, RESERVED
from ..rates import BUILTIN, LINEAR, Rate

SPARK = "▁▂▃▄▅▆▇█"
# Instructions a MOP statement may name, derived from the checker's tables.
STATEMENT_WORDS = tuple(sorted(RESERVED - frozenset(NOT_IN_MOP)))
# word → (signature, what it does)
GROUP_WORDS = {"BEGIN": ("[label:] [period] BEGIN … END",
                         "groups statements under one label; each member keeps its own period, a member "
                         "without one takes the group's"),
               "END": ("END", "closes the group its BEGIN opened")}


def number_text(v) -> str:
    """A value as a hover shows it: a number to six digits, a string quoted."""
    return f"{v:.6g}" if isinstance(v, (int, float)) else f'"{v}"'


def signature(word: str) -> str:
    """`ROTATE object, axis, degrees`, from the checker's table; optional
    operands (CAMERA's) in brackets."""
    word = word.upper()
    if word in GROUP_WORDS:
        return GROUP_WORDS[word][0]
    sig = INSTRUCTIONS.get(word)
    if sig is None:
        return word
    if word == "TABLE":
        return "label: TABLE v1, v2, …"
    if word == "RATE":
        return "label: RATE formula in T"
    names = sig.names
    counts = sorted(len(s) for s in sig.shapes)
    if not counts or not names:
        return word
    out = ", ".join(names[:counts[0]])
    closing = ""
    for before, now in zip(counts, counts[1:]):
        out += " [, " + ", ".join(names[before:now])
        closing += "]"
    return f"{word} {out}{closing}"


def in_words(word: str) -> str | None:
    """How an instruction is written in words (mop/natural.py), or None
    when it is written as it is classic."""
    forms = natural.FORMS_OF.get(word.upper())
    return " or ".join(f"`{f}`" for f in forms) if forms else None


# What each word of the forms in words does, for the hovers and completions.
WORD_DOCS = {
    "IN": "`IN FRAMES start TO end`: the frame period, first and last frame",
    "FRAMES": "`IN FRAMES start TO end`: the frame period, first and last frame",
    "AT": "`AT FRAME n`: a period of one frame (in CAMERA and ORBIT, `AT` gives the eye)",
    "FRAME": "`AT FRAME n`: a period of one frame",
    "WITH": "`WITH rate`: the rate of the period — a built-in rate or the label of a TABLE or RATE",
    "DEFINE": "`DEFINE name [OF parameters] AS statement`: the label, which calls name",
    "OF": "`DEFINE name OF p1, p2 AS …`: the routine's declared parameters",
    "AS": "`DEFINE name … AS statement`: what the label names",
    "TO": "before a goal (`MOVE obj TO position`), the last frame of a period, the far clipping plane, "
          "or the last argument of a call",
    **{adverb: f"at the built-in rate {rate}: {BUILTIN[rate].feel}" for adverb, rate in natural.ADVERBS.items()},
}
for _form in natural.FORMS:
    for _w in _form.words:
        WORD_DOCS.setdefault(_w, f"a word of `{_form}`")


def instruction_doc(word: str) -> str:
    """What a statement of this word does, in a sentence (the hovers' and the completions')."""
    word = word.upper()
    if word in GROUP_WORDS:
        return GROUP_WORDS[word][1]
    if word in NOT_IN_MOP:
        return f"not a MOP statement: {NOT_IN_MOP[word]}"
    sig = INSTRUCTIONS.get(word)
    if sig is None:
        return ""
    return sig.doc + (" (set-up only: no frame period, at the top level)" if sig.setup_only else "")


def rate_doc(name: str) -> str | None:
    """What a built-in rate is: its r(T) and how a change at that rate looks."""
    rate = BUILTIN.get(name)
    if rate is None:
        return None
    return f"r(T) = {rate.formula}: {rate.feel}" + (" (the default)" if rate is LINEAR else "")


def sparkline(rate: Rate, samples: int = 24) -> str:
    """The rate's curve in block characters, from T = 0 to 1."""
    curve = rate.curve(samples)
    return "".join(SPARK[min(len(SPARK) - 1, max(0, int(round(float(v) * (len(SPARK) - 1)))))] for v in curve)
