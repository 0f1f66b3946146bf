"""MOTION text (`*.motion`): the instruction set as a person writes it.

This is the assembler's front half. `grammar/motion.lark` only says what a line
looks like (a word, its arguments, source-map annotations); everything about
meaning — which words are instructions, how many operands of which kinds they
take, the value rules — comes from the opcode table in `opcodes.py`, so the text
form, the bytecode and the disassembler cannot disagree about the instruction
set. Every problem in a file is reported at once, each on its offending token,
so an editor or `mopc asm` shows them all in one go.

The REPL (the paper's teletype) reads one line at a time with
`parse_motion_line`; files go through `parse_motion` or `read_motion_file`.
"""

from __future__ import annotations

import functools
import re

from lark import Lark, Token, Transformer
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

# A name the bytecode could not store is refused here, where it can be pointed at.
from .bytecode import MAX_LOCATION, MAX_NAME_BYTES, Builder, Program, name_problem
from .errors import MopError, MopErrors, Span, did_you_mean, in_order
from .source import read_source
from .syntax import Examples
from .opcodes import (BY_MNEMONIC, KEYWORDS, KIND_NAMES, KIND_WORDS, MAX_LEVELS, MAX_PIXELS, MNEMONICS,
                      OPERAND_RULES, SHADING_MODES, SWITCHES, Instruction, OpInfo, SourceLoc, check_operand)


class _Lines(Transformer):
    """Builds the syntax tree of a MOTION file: a list of lines, each the list of
    its tokens (word, arguments, annotations). Tokens carry their own positions,
    so no meta is needed; meaning is given later by `_Assembler`."""

    def line(self, tokens: list[Token]) -> list[Token]:
        return tokens

    def start(self, lines: list[list[Token]]) -> list[list[Token]]:
        return lines


@functools.cache
def _parser() -> Lark:
    # The transformer runs inside the LALR parser, so no tree is ever built.
    # propagate_positions is off on purpose: with an embedded transformer it only
    # adds work (about 60% of the parse time), as every token has its position.
    return Lark.open_from_package("mop.grammar", "motion.lark", parser="lalr",
                                  lexer="contextual", transformer=_Lines())


@functools.cache
def _terminal_regex(name: str) -> re.Pattern:
    return re.compile(_parser().get_terminal(name).pattern.to_regexp())


def is_bare_name(name: str) -> bool:
    """Whether a name can be written without quotes: it reads back as a WORD of
    the grammar and is not a keyword (a keyword as a name would confuse a reader)."""
    return _terminal_regex("WORD").fullmatch(name) is not None and keyword(name) not in KEYWORDS


def is_bare_file(file: str) -> bool:
    """Whether a source-map file name can stand unquoted in `#@ file:line:col`."""
    return _BARE_FILE.fullmatch(file) is not None


def keyword(word: str) -> str | None:
    """The keyword spelled by a word in any case, if it could be one. Only ASCII
    folds: `ﬂat`.upper() is 'FLAT', and no one means that."""
    return word.upper() if word.isascii() else None


_BARE_FILE = re.compile(r'[^\s":]+')  # the unquoted file of the ANNOTATION terminal
_CHUNK = re.compile(r'[^\s,"#]+')

# What a syntax error means, told by the parser state it happens in
# (lark's match_examples): a few malformed lines for each message.
_SYNTAX_EXAMPLES = {
    "start": ["30", '"PALM"', ",", "30 ROTATE", '"PALM" 1'],
    "annotation first": ["#@ f:1:1", "#@ f:1:1 ROTATE"],
    "comma": ["ROTATE ,", "ROTATE ,A", "ROTATE A,,", "ROTATE A,", "ROTATE A,\n", "ROTATE A 1,,",
              "ROTATE A 1,", "ROTATE A 1,\n", "ROTATE A, #@ f:1:1", "ROTATE A 1, #@ f:1:1",
              "ROTATE A B C,,", "ROTATE A B C,"],
    "after annotation": ["ROTATE #@ f:1:1 A", "ROTATE #@ f:1:1 ,", "ROTATE A #@ f:1:1 A",
                         "ROTATE A #@ f:1:1 ,", "ROTATE A #@ f:1:1 1", 'ROTATE A #@ f:1:1 "A"',
                         "ROTATE #@ f:1:1 1", 'ROTATE #@ f:1:1 "A"',
                         # after a second annotation the parser is in another state
                         "ROTATE #@ f:1:1 #@ f:1:1 A", "ROTATE #@ f:1:1 #@ f:1:1 ,",
                         "ROTATE #@ f:1:1 #@ f:1:1 1", 'ROTATE #@ f:1:1 #@ f:1:1 "A"',
                         "ROTATE A #@ f:1:1 #@ f:1:1 A", "ROTATE A #@ f:1:1 #@ f:1:1 ,",
                         "ROTATE A #@ f:1:1 #@ f:1:1 1", 'ROTATE A #@ f:1:1 #@ f:1:1 "A"'],
}


@functools.cache
def _examples() -> Examples[str]:
    return Examples(_parser().parse, _SYNTAX_EXAMPLES, token_type_match_fallback=True)


def parse_motion(text: str, file: str) -> list[Instruction]:
    """The instructions of a MOTION text. Raises MopErrors holding every problem
    (each a MopError on its offending token); each instruction's span covers it
    from its word to its last argument."""
    return _assemble(text, file)


def parse_motion_line(line: str, file: str = "<teletype>", lineno: int = 1) -> Instruction | None:
    """One line typed at the teletype: its instruction, or None for a blank or
    comment line. Errors (MopErrors) point at `file:lineno`."""
    line = line.rstrip("\r\n")
    # Errors format by picking line `lineno` out of their text, so their text is
    # padded to put the typed line there; only the line itself is parsed.
    source = "\n" * (lineno - 1) + line
    if "\n" in line:
        raise MopError("the teletype takes one instruction a line", Span(file, lineno, 1), text=source)
    instructions = _assemble(line, file, lineno - 1, source)
    return instructions[0] if instructions else None


def load_motion(text: str, file: str) -> Program:
    """The program of a MOTION text, to be run: checked as `parse_motion`
    checks it, and kept in columns as bytecode is (runtime/bytecode.py), each
    instruction with its span. A film of a million frames is then tens of
    megabytes, not gigabytes of `Instruction` objects."""
    builder = Builder(spans=True)
    _assemble(text, file, into=builder.add)
    return builder.program(file)


def read_motion_file(path) -> list[Instruction]:
    """Read, decode (UTF-8) and parse a MOTION file; every failure is a MopError."""
    return parse_motion(read_source(path, "MOTION file"), str(path))


# ------------------------------------------------------------------ syntax


def _assemble(text: str, file: str, offset: int = 0, source: str | None = None,
              into=None) -> list[Instruction]:
    """The instructions of `text`, whose first line is line offset+1 of `source`
    (the text the errors quote; `text` itself by default); given to `into`
    as they are made, when it is given."""
    source = text if source is None else source
    assembler = _Assembler(file, source, into)
    for line_offset, lines in _parse_chunks(text, file, assembler.errors, offset, source):
        assembler.add(lines, line_offset)
    if assembler.errors:
        raise MopErrors(in_order(assembler.errors))
    return assembler.instructions


# Lines parsed at a time. Every instruction is one line, so any line ends a
# block; after an error the rest of its block is parsed again, and a block
# keeps that cost bounded however many bad lines a file has.
_BLOCK_LINES = 512


def _parse_chunks(text: str, file: str, errors: list[MopError], offset: int, source: str):
    """Yield (line offset, lines) for the text, in order, a block of lines at
    a time. A block is parsed whole while it can be; after a syntax error on
    its line n the parser resumes at line n+1, so a block with k errors costs
    k+1 parses, not one per line."""
    lines = text.split("\n")
    for start in range(0, len(lines), _BLOCK_LINES):
        yield from _parse_block(lines[start:start + _BLOCK_LINES], file, errors, offset + start, source)


def _parse_block(lines: list[str], file: str, errors: list[MopError], offset: int, source: str):
    parser = _parser()
    while True:
        try:
            yield offset, parser.parse("\n".join(lines))
            return
        except UnexpectedInput as e:
            bad = e.line  # the line of the offending token or character, 1-based
        if bad > 1:
            yield offset, parser.parse("\n".join(lines[:bad - 1]))
        errors.append(_syntax_error(lines[bad - 1], file, offset + bad, source))
        offset += bad
        lines = lines[bad:]


def _syntax_error(line: str, file: str, lineno: int, text: str) -> MopError:
    """The friendly error for one line that does not parse; `text` is the whole
    source, for the error's report."""
    def span(col: int, end_col: int) -> Span:
        return Span(file, lineno, col, lineno, end_col)

    try:
        _parser().parse(line)
    except UnexpectedCharacters as e:
        at = e.column - 1
        rest = line[at:]
        if rest.startswith('"'):
            return MopError("unterminated quoted name: the closing quote is missing",
                            span(at + 1, len(line.rstrip()) + 1), text=text)
        if rest.startswith("#@"):
            return MopError("malformed source-map annotation: expected #@ file:line:col",
                            span(at + 1, len(line.rstrip()) + 1), text=text)
        # The whole chunk (between spaces or commas) around the bad character:
        # `LEFT-ARM` fails at the dash, but the user wrote the chunk as one name.
        chunk_end = _CHUNK.match(line, at)
        if chunk_end is None:  # a space that MOTION does not know (NBSP…)
            return MopError(f"unexpected character {line[at]!r} (U+{ord(line[at]):04X})",
                            span(at + 1, at + 2), text=text)
        start, end = at, chunk_end.end()
        while start > 0 and _CHUNK.match(line[start - 1]):
            start -= 1
        chunk = line[start:end]
        if chunk[0].isdigit() or chunk[0] in "+-.":
            message = f"malformed number '{chunk}'"
        elif _terminal_regex("WORD").match(chunk):
            message = f"'{chunk}' is not a bare name; write it quoted: \"{chunk}\""
        else:
            message = f"unexpected character {line[at]!r}"
        return MopError(message, span(start + 1, end + 1), text=text)
    except (UnexpectedToken, UnexpectedEOF) as e:  # the rest of lark's UnexpectedInput
        token = e.token
        label = _examples().match(e)
        where = span(token.column, token.end_column) if token.type != "$END" else \
            span(token.end_column, token.end_column + 1)
        if label == "start":
            message = f"a line starts with an instruction, not {_shown(token)}"
        elif label == "annotation first":
            message = "a source-map annotation must follow an instruction on its line"
        elif label == "comma":
            message = "a comma must stand between two arguments"
            if token.type == "$END":
                where = span(token.column, token.end_column)
        elif label == "after annotation":
            message = "only source-map annotations and a comment may follow a source-map annotation"
        else:
            message = f"unexpected {_shown(token)}"
        return MopError(message, where, text=text)
    raise AssertionError("a line that failed to parse in its file parsed alone")


def _shown(token: Token) -> str:
    if token.type == "STRING":
        return str(token)
    if token.type == "ANNOTATION":
        return "a source-map annotation"
    if token.type in ("$END", "_NL"):
        return "the end of the line"
    return f"'{token}'"


# ------------------------------------------------------------------ meaning


class _Bad(Exception):
    def __init__(self, message: str, first: Token, last: Token | None = None):
        self.message, self.first, self.last = message, first, last or first


def _name(kind: str, token: Token) -> str:
    if token.type == "WORD":
        if len(token.value) <= MAX_NAME_BYTES // 4:
            return token.value  # a WORD obeys the name rule, and this one fits in UTF-8
        name = token.value
    elif token.type == "STRING":
        name = token.value[1:-1]
    else:
        raise _Bad(f"expected {KIND_NAMES[kind]}, got {_shown(token)}", token)
    message = name_problem(name)
    if message:
        raise _Bad(message, token)
    return name


def _whole(kind: str, token: Token, low: int, high: int, message: str) -> int:
    if token.type != "NUMBER":
        raise _Bad(f"expected {KIND_NAMES[kind]}, got {_shown(token)}", token)
    value = float(token.value)
    if not (value.is_integer() and low <= value <= high):
        raise _Bad(message, token)
    return int(value)


def _axis(kind: str, token: Token) -> int:
    return _whole(kind, token, 1, 255, "axis must be a whole number from 1 to 255")


def _pixels(kind: str, token: Token) -> int:
    return _whole(kind, token, 1, MAX_PIXELS, f"pixels must be a whole number from 1 to {MAX_PIXELS}")


def _levels(kind: str, token: Token) -> int:
    return _whole(kind, token, 0, MAX_LEVELS, OPERAND_RULES["L"])


def _mode(kind: str, token: Token) -> int:
    if token.type == "WORD" and keyword(token.value) in SHADING_MODES:
        return SHADING_MODES.index(keyword(token.value))
    raise _Bad(f"expected {KIND_NAMES[kind]}, got {_shown(token)}", token)


def _switch(kind: str, token: Token) -> int:
    if token.type == "WORD" and keyword(token.value) in SWITCHES:
        return SWITCHES.index(keyword(token.value))
    raise _Bad(f"expected {KIND_NAMES[kind]}, got {_shown(token)}", token)


def _number(kind: str, token: Token) -> float:
    if token.type != "NUMBER":
        raise _Bad(f"expected {KIND_NAMES[kind]}, got {_shown(token)}", token)
    value = float(token.value)
    message = check_operand("F", value)
    if message:
        raise _Bad(message, token)
    return value


_CONVERT = {"O": _name, "S": _name, "H": _name, "P": _name, "A": _axis, "I": _pixels, "M": _mode, "B": _switch, "L": _levels,
            "F": _number}

# (mnemonic, argument count) -> opcode: same-mnemonic opcodes differ by count.
_BY_ARITY = {(op.mnemonic, len(op.operands)): op for ops in BY_MNEMONIC.values() for op in ops}
assert set(_CONVERT) == set(KIND_WORDS), "every operand kind needs a reader"


def _expects(mnemonic: str) -> str:
    """What an instruction takes, worded for an arity error."""
    variants = BY_MNEMONIC[mnemonic]
    if len(variants) == 1:
        return " ".join(KIND_WORDS[k] for k in variants[0].operands) or "no arguments"
    if all(set(op.operands) == {"F"} for op in variants):
        counts = [str(len(op.operands)) for op in variants]
        return f"{', '.join(counts[:-1])} or {counts[-1]} numbers"
    return " or ".join(" ".join(KIND_WORDS[k] for k in op.operands) for op in variants)


class _Assembler:
    """Gives the parsed lines their meaning against the opcode table, collecting
    instructions and every error."""

    def __init__(self, file: str, text: str, into=None):
        self.file, self.text = file, text
        self.instructions: list[Instruction] = []
        self._made = into if into is not None else self.instructions.append
        self.errors: list[MopError] = []
        # A compiled film repeats each statement's annotation on every frame.
        self._origins: dict[str, SourceLoc] = {}

    def _span(self, first: Token, last: Token, offset: int) -> Span:
        # The lexer places every token it makes.
        assert first.line is not None and first.column is not None and last.end_line is not None
        return Span(self.file, first.line + offset, first.column, last.end_line + offset, last.end_column)

    def _error(self, message: str, first: Token, last: Token, offset: int) -> None:
        self.errors.append(MopError(message, self._span(first, last, offset), text=self.text))

    def add(self, lines: list[list[Token]], offset: int) -> None:
        for tokens in lines:
            end = len(tokens)
            while tokens[end - 1].type == "ANNOTATION":
                end -= 1
            made = self._instruction(tokens[0], tokens[1:end], offset)
            found = [self._origin(t, offset) for t in tokens[end:]]
            origin = tuple(o for o in found if o is not None)
            if made is not None and len(origin) == len(found):
                op, args, span = made
                self._made(Instruction(op, args, origin, span))

    def _instruction(self, word: Token, arguments: list[Token],
                     offset: int) -> tuple[OpInfo, tuple, Span] | None:
        mnemonic = keyword(word.value)
        if mnemonic not in BY_MNEMONIC:
            self._error(f"unknown instruction '{word}'{did_you_mean(word.value.upper(), MNEMONICS)}",
                        word, word, offset)
            return None
        last = arguments[-1] if arguments else word
        op: OpInfo | None = _BY_ARITY.get((mnemonic, len(arguments)))
        if op is None:
            n = len(arguments)
            most = max(len(v.operands) for v in BY_MNEMONIC[mnemonic])
            first = arguments[most] if n > most else word
            self._error(f"{mnemonic} expects {_expects(mnemonic)} "
                        f"(got {n} argument{'' if n == 1 else 's'})", first, last, offset)
            return None
        values = []
        ok = True
        for kind, token in zip(op.operands, arguments):
            try:
                values.append(_CONVERT[kind](kind, token))
            except _Bad as bad:
                self._error(bad.message, bad.first, bad.last, offset)
                ok = False
        if not ok:
            return None
        args = tuple(values)
        if op.check:
            message = op.check(args)
            if message:
                self._error(message, arguments[0], last, offset)
                return None
        return op, args, self._span(word, last, offset)

    def _origin(self, token: Token, offset: int) -> SourceLoc | None:
        known = self._origins.get(token.value)
        if known is not None:
            return known
        # The token matched the ANNOTATION terminal, so the last two colons end
        # the file (a quoted file may hold colons of its own).
        file, line, col = token.value[2:].lstrip(" \t").rsplit(":", 2)
        if file.startswith('"'):
            file = file[1:-1]
        message = name_problem(file)
        # Python refuses to read an integer of more than 4,300 digits: count them first.
        fits = all(len(n.lstrip("0")) <= len(str(MAX_LOCATION)) for n in (line, col))
        if message is None and not (fits and 1 <= int(line) <= MAX_LOCATION and 1 <= int(col) <= MAX_LOCATION):
            message = f"source-map lines and columns run from 1 to {MAX_LOCATION}"
        if message:
            self._error(message, token, token, offset)
            return None
        loc = self._origins[token.value] = SourceLoc(file, int(line), int(col))
        return loc
