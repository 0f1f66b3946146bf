"""MOTION bytecode (`*.mob`): the instruction set as a compact, versioned file.

A compiled movie is long (the paper's minute of film is about 13,000
instructions; a feature is millions) and is loaded whole before it runs, so the
format is columnar: each kind of operand lives in its own stream of fixed-size
values, and a loader decodes and validates a program with a handful of numpy
operations instead of a Python loop per instruction. docs/bytecode.md draws the
header and the encoding; in short:

    header (40 bytes) · numbers f64 · source map (4 × u32 each) · words u32 ·
    bytes u8 · opcodes u8 · name table (u16 length + UTF-8, each)

Sections are ordered by alignment, largest first, so each starts aligned to its
own size with no padding. Everything is little-endian.

Like Lua's `lundump.c`, the loader trusts nothing: it checks the signature, the
version and that the file is exactly as long as the header's counts say before
it looks at anything else, then validates every operand (the opcode table's
rules and checks) and the name table. A file that passes is the one and only
encoding of its program: `encode(decode(b)) == b`.
"""

from __future__ import annotations

import struct
import sys
from array import array
from collections.abc import Iterable, Iterator

import numpy as np

from .errors import BytecodeError, Span
from .opcodes import (BY_CODE, BY_MNEMONIC, MAX_LEVELS, MAX_MAGNITUDE, MAX_PIXELS, NAME_FORBIDDEN, NAME_KINDS, OPCODES,
                      OPERAND_RULES, SHADING_MODES, STREAM_OF_KIND, SWITCHES, Instruction, OpInfo, SourceLoc,
                      check_operand)
from .source import MAX_BYTECODE_BYTES, read_bytes

MAGIC = b"\x1bMOB"
VERSION = 1

# A name is stored as a u16 byte length and its UTF-8 bytes.
MAX_NAME_BYTES = 0xFFFF
MAX_LOCATION = 0xFFFF_FFFF  # source-map lines and columns are u32

#        magic version flags names name-bytes instructions words bytes numbers source-map reserved
_HEADER = struct.Struct("<4s HH IIIIIII I")
HEADER_SIZE = _HEADER.size
_COUNT_FIELDS = ("names", "name_bytes", "instructions", "words", "bytes", "numbers", "source_map")
_FIELD_OFFSET = {"magic": 0, "version": 4, "flags": 6,
                 **{name: 8 + 4 * i for i, name in enumerate(_COUNT_FIELDS)}, "reserved": 36}
assert HEADER_SIZE == 40 and HEADER_SIZE % 8 == 0

# Instructions made Python objects at a time when a program is run: a block
# is a few hundred kilobytes of values, whatever the length of the film.
_BLOCK = 4096

_SOURCE_ENTRY = 16  # u32 instruction index, u32 file name index, u32 line, u32 col

# Per-opcode tables, indexed by the opcode byte, derived from the opcode table:
# how many operands each opcode takes from each stream, and of which kind.
_STREAMS = ("words", "bytes", "numbers")
_DEFINED = np.zeros(256, dtype=bool)
_CHECKED = np.zeros(256, dtype=bool)
_TAKES = {stream: np.zeros(256, dtype=np.int64) for stream in _STREAMS}
_NAME, _PIXELS, _AXIS, _MODE, _SWITCH, _LEVELS = 1, 2, 1, 2, 3, 4  # word kinds, then byte kinds
_KIND_CODE = {"O": _NAME, "S": _NAME, "H": _NAME, "P": _NAME, "I": _PIXELS, "A": _AXIS, "M": _MODE, "B": _SWITCH,
              "L": _LEVELS}
_WIDEST = {s: max(sum(STREAM_OF_KIND[k] == s for k in op.operands) for op in OPCODES) for s in _STREAMS}
_WORD_KIND = np.zeros((256, max(_WIDEST["words"], 1)), dtype=np.uint8)
_BYTE_KIND = np.zeros((256, max(_WIDEST["bytes"], 1)), dtype=np.uint8)
for _op in OPCODES:
    _DEFINED[_op.code] = True
    _CHECKED[_op.code] = _op.check is not None
    for _kind in _op.operands:
        _stream = STREAM_OF_KIND[_kind]
        _table = {"words": _WORD_KIND, "bytes": _BYTE_KIND}.get(_stream)
        if _table is not None:
            _table[_op.code, _TAKES[_stream][_op.code]] = _KIND_CODE[_kind]
        _TAKES[_stream][_op.code] += 1
assert set(STREAM_OF_KIND.values()) == set(_STREAMS)


class Program:
    """A decoded, validated MOTION program, kept in columns as the file holds it.

    `opcodes`, `words`, `bytes` and `numbers` are read-only numpy arrays (the
    operand streams, in instruction order); `names` the name table; `source_map`
    an (n, 4) array of (instruction, file name index, line, col). Iterating or
    indexing yields `Instruction`s, with their origin from the source map.

    A program read from MOTION text is kept in the same columns (`Builder`),
    with `spans`, an (n, 4) array of where each instruction stands in `file`
    (line, col, end line, end col): a long film is a few dozen bytes an
    instruction, where an `Instruction` object each would be a kilobyte."""

    __slots__ = ("opcodes", "words", "bytes", "numbers", "names", "source_map", "file", "spans", "_starts")

    def __init__(self, opcodes: np.ndarray, words: np.ndarray, bytes_: np.ndarray,
                 numbers: np.ndarray, names: list[str], source_map: np.ndarray, file: str,
                 spans: np.ndarray | None = None):
        self.opcodes, self.words, self.bytes, self.numbers = opcodes, words, bytes_, numbers
        self.names, self.source_map, self.file, self.spans = names, source_map, file, spans
        self._starts: tuple[np.ndarray, ...] | None = None

    def __len__(self) -> int:
        return len(self.opcodes)

    def __repr__(self) -> str:
        return f"<Program {self.file}: {len(self)} instructions, {len(self.names)} names>"

    def __iter__(self) -> Iterator[Instruction]:
        # A block of instructions at a time is made Python values, so that
        # running a long film holds its columns and one block, never an
        # object for every operand. Within a block each stream is consumed in
        # order: an instruction's operands are the next values of the streams
        # its kinds name (tuple(map(next, ...))), the names looked up for the
        # block at once.
        shared: dict[tuple, tuple[SourceLoc, ...]] = {}
        at = dict.fromkeys(_STREAMS, 0)
        for lo in range(0, len(self), _BLOCK):
            opcodes = self.opcodes[lo:lo + _BLOCK]
            takes = {s: int(_TAKES[s][opcodes].sum()) for s in _STREAMS}
            words = self.words[at["words"]:at["words"] + takes["words"]].tolist()
            kinds = _operand_kinds(opcodes, _TAKES["words"][opcodes], _WORD_KIND, len(words))
            for j in np.flatnonzero(kinds == _NAME).tolist():
                words[j] = self.names[words[j]]
            streams = {"words": iter(words),
                       "bytes": iter(self.bytes[at["bytes"]:at["bytes"] + takes["bytes"]].tolist()),
                       "numbers": iter(self.numbers[at["numbers"]:at["numbers"] + takes["numbers"]].tolist())}
            for st in _STREAMS:
                at[st] += takes[st]
            plans = {op.code: (op, tuple(streams[STREAM_OF_KIND[k]] for k in op.operands)) for op in OPCODES}
            origins = self._origins(lo, lo + len(opcodes), shared)
            spans = self._spans(lo, lo + len(opcodes))
            for i, code in enumerate(opcodes.tolist()):
                op, plan = plans[code]
                yield Instruction(op, tuple(map(next, plan)), origins[i], spans[i])

    def instructions(self) -> list[Instruction]:
        return list(self)

    def count(self, mnemonic: str) -> int:
        """How many instructions of this kind the program has."""
        return int(np.isin(self.opcodes, [op.code for op in BY_MNEMONIC[mnemonic]]).sum())

    def where(self, *mnemonics: str) -> list[Instruction]:
        """The instructions of these kinds (few, such as LOAD and READ), in order."""
        codes = [op.code for m in mnemonics for op in BY_MNEMONIC[m]]
        return [self[i] for i in np.flatnonzero(np.isin(self.opcodes, codes)).tolist()]

    def __getitem__(self, index: int) -> Instruction:
        count = len(self)
        if not -count <= index < count:
            raise IndexError("instruction index out of range")
        index %= count
        if self._starts is None:
            self._starts = tuple(np.cumsum(_TAKES[s][self.opcodes]) - _TAKES[s][self.opcodes]
                                 for s in _STREAMS)
        op = BY_CODE[int(self.opcodes[index])]
        args = _read_args(op, self, *(int(start[index]) for start in self._starts))
        first, last = np.searchsorted(self.source_map[:, 0], [index, index + 1])
        origin = tuple(SourceLoc(self.names[f], line, col)
                       for _, f, line, col in self.source_map[first:last].tolist())
        return Instruction(op, args, origin, self._spans(index, index + 1)[0])

    def _spans(self, lo: int, hi: int) -> list[Span | None]:
        if self.spans is None:
            return [None] * (hi - lo)
        return [Span(self.file, *where) for where in self.spans[lo:hi].tolist()]

    def _origins(self, lo: int, hi: int, shared: dict) -> list[tuple[SourceLoc, ...]]:
        """The origin of every instruction from lo to hi. A film repeats the
        same few statements on every frame, so equal origins are one shared
        tuple, found by the entries' integers (cheap to hash) rather than by
        SourceLocs."""
        origins: list[tuple[SourceLoc, ...]] = [()] * (hi - lo)
        if not len(self.source_map):
            return origins
        first, last = np.searchsorted(self.source_map[:, 0], [lo, hi]).tolist()
        entries = self.source_map[first:last]
        if not len(entries):
            return origins
        instruction = entries[:, 0]
        starts = np.flatnonzero(np.concatenate(([True], instruction[1:] != instruction[:-1])))
        bounds = starts.tolist() + [len(instruction)]
        rows = [tuple(entry) for entry in entries[:, 1:].tolist()]
        for g, i in enumerate(instruction[starts].tolist()):
            key = tuple(rows[bounds[g]:bounds[g + 1]])
            origin = shared.get(key)
            if origin is None:
                origin = shared[key] = tuple(SourceLoc(self.names[f], line, col) for f, line, col in key)
            origins[i - lo] = origin
        return origins


def _read_args(op: OpInfo, program: Program, w: int, b: int, n: int) -> tuple:
    """The operands of one instruction whose streams start at w, b and n. A name
    index outside the table (only in a file being rejected) reads as ""."""
    args: list[float | str] = []
    names = program.names
    for kind in op.operands:
        stream = STREAM_OF_KIND[kind]
        if stream == "numbers":
            args.append(float(program.numbers[n]))
            n += 1
        elif stream == "bytes":
            args.append(int(program.bytes[b]))
            b += 1
        else:
            value = int(program.words[w])
            w += 1
            if kind in NAME_KINDS:
                args.append(names[value] if value < len(names) else "")
            else:
                args.append(value)
    return tuple(args)


# ------------------------------------------------------------------ writing


def name_problem(name) -> str | None:
    """Why a value cannot be a name (of an object, a position, a file), or None:
    the opcode table's name rule, and what the name table can store."""
    if not isinstance(name, str):
        return f"names are text, not {type(name).__name__}"
    message = check_operand("O", name)
    if message:
        return message
    try:
        size = len(name.encode("utf-8"))
    except UnicodeEncodeError:
        return "names must be valid Unicode text (no lone surrogates)"
    if size > MAX_NAME_BYTES:
        return f"names must be at most {MAX_NAME_BYTES} bytes long in UTF-8"
    return None


class _BadOrigin(ValueError):
    """An origin the source map cannot hold."""


class Builder:
    """A program's columns, filled one instruction at a time: what `encode`
    writes, and how a MOTION text is kept to be run (with `spans`). The name
    table is canonical: operand names in order of first use, then the files
    of the source map."""

    def __init__(self, spans: bool = False):
        self.opcodes = bytearray()
        self.words = array("I")  # names as their index in the name table, and pixels
        self.bytes = bytearray()
        self.numbers = array("d")
        self.names: dict[str, int] = {}
        self.files: dict[str, int] = {}  # source-map files, numbered apart until the table is made
        self.source_map = array("I")  # (instruction, file, line, col), the file by its number in `files`
        self.spans = array("I") if spans else None

    def __len__(self) -> int:
        return len(self.opcodes)

    def add(self, instruction: Instruction) -> None:
        """Raises ValueError or TypeError for an instruction that breaks the
        opcode table's rules (and leaves the columns as they were)."""
        op, args = instruction.op, instruction.args
        if BY_CODE.get(op.code) is not op:
            raise ValueError("its opcode is not one of the MOTION opcode table")
        if len(args) != len(op.operands):
            raise ValueError(f"it has {len(args)} operands, not {len(op.operands)}")
        marks = len(self.words), len(self.bytes), len(self.numbers), len(self.source_map)
        try:
            for kind, value in zip(op.operands, args):
                stream = STREAM_OF_KIND[kind]
                if stream == "numbers":
                    self.numbers.append(value)
                elif stream == "bytes":
                    self.bytes.append(value)
                elif kind in NAME_KINDS:
                    index = self.names.get(value)
                    if index is None:
                        index = self.names[value] = len(self.names)
                    self.words.append(index)
                else:
                    self.words.append(value)
            for loc in instruction.origin:
                index = self.files.get(loc.file)
                if index is None:
                    index = self.files[loc.file] = len(self.files)
                try:
                    self.source_map.extend((len(self.opcodes), index, loc.line, loc.col))
                except (TypeError, OverflowError, AttributeError) as e:
                    raise _BadOrigin(f"the origin {loc!r} of instruction {len(self.opcodes) + 1}: {e}") from None
            if self.spans is not None:
                span = instruction.span
                # A MOTION text's instructions each span their line's words.
                assert span is not None and span.end_line is not None and span.end_col is not None
                self.spans.extend((span.line, span.col, span.end_line, span.end_col))
        except BaseException:
            del self.words[marks[0]:], self.bytes[marks[1]:], self.numbers[marks[2]:], self.source_map[marks[3]:]
            raise
        self.opcodes.append(op.code)

    def _table(self) -> tuple[list[str], np.ndarray]:
        """The name table, and the source map with its files numbered in it."""
        names = dict(self.names)
        renumber = np.zeros(len(self.files), dtype=np.uint32)
        for file, k in self.files.items():
            index = names.get(file)
            if index is None:
                index = names[file] = len(names)
            renumber[k] = index
        source_map = np.frombuffer(self.source_map, dtype=np.uint32).reshape(-1, 4).copy()
        source_map[:, 1] = renumber[source_map[:, 1]] if len(source_map) else source_map[:, 1]
        return list(names), source_map

    def program(self, file: str) -> Program:
        """The program, as `decode` would give it, for instructions already
        checked as they were made (a MOTION text's, by its assembler)."""
        names, source_map = self._table()
        spans = np.frombuffer(self.spans, dtype=np.uint32).reshape(-1, 4) if self.spans is not None else None
        return Program(np.frombuffer(bytes(self.opcodes), dtype=np.uint8),
                       np.frombuffer(self.words, dtype=np.uint32), np.frombuffer(bytes(self.bytes), dtype=np.uint8),
                       np.frombuffer(self.numbers, dtype=np.float64), names, source_map, file, spans)

    def bytecode(self) -> bytes:
        names, entries = self._table()
        words, numbers = array("I", self.words), array("d", self.numbers)
        source_map = array("I", entries.tobytes())
        if sys.byteorder == "big":
            for column in (words, numbers, source_map):
                column.byteswap()
        return _pack(bytes(self.opcodes), words.tobytes(), bytes(self.bytes), numbers.tobytes(), names,
                     source_map.tobytes(), len(source_map) // 4)


def encode(instructions: Iterable[Instruction]) -> bytes:
    """The bytecode of a program. Each instruction's origin becomes its entries in
    the source map (none at all when no instruction has an origin). Raises
    ValueError for an instruction that breaks the opcode table's rules; what
    encode returns always decodes. The instructions may be a stream: only
    their columns are held."""
    builder = Builder()
    op = None
    try:
        for instruction in instructions:
            op = instruction.op
            builder.add(instruction)
    except _BadOrigin as e:
        raise ValueError(f"cannot encode {e}") from None
    except (ValueError, TypeError, OverflowError) as e:
        # Counted from 1 in messages, as the VM counts them: instruction n is line n of `mopc dis`.
        i = len(builder)  # the one that failed, which the builder left out
        where = f"instruction {i + 1} ({op.mnemonic})" if op is not None else f"instruction {i + 1}"
        raise ValueError(f"cannot encode {where}: {e}") from None
    return builder.bytecode()


def pack(opcodes: np.ndarray, words: np.ndarray, bytes_: np.ndarray, numbers: np.ndarray,
         names: list[str]) -> bytes:
    """The bytecode of a program given as its columns (no source map), for a
    writer that builds them with numpy (the compiler's emitter). Validated
    like `encode`'s output: the result always decodes."""
    return _pack(np.ascontiguousarray(opcodes, dtype=np.uint8).tobytes(),
                 np.ascontiguousarray(words, dtype="<u4").tobytes(),
                 np.ascontiguousarray(bytes_, dtype=np.uint8).tobytes(),
                 np.ascontiguousarray(numbers, dtype="<f8").tobytes(), names, b"", 0)


def _pack(opcodes: bytes, words: bytes, bytes_: bytes, numbers: bytes, names: list[str],
          source_map: bytes, n_map: int) -> bytes:
    """Header, sections and name table; then the loader's verdict on it."""
    table = bytearray()
    for name in names:
        message = name_problem(name)
        if message:
            raise ValueError(f"cannot encode the name {name!r}: {message}")
        raw = name.encode("utf-8")
        table += len(raw).to_bytes(2, "little") + raw
    header = _HEADER.pack(MAGIC, VERSION, 0, len(names), len(table), len(opcodes), len(words) // 4,
                          len(bytes_), len(numbers) // 8, n_map, 0)
    data = b"".join((header, numbers, source_map, words, bytes_, opcodes, bytes(table)))
    # The loader is the one definition of a valid program; running it here means
    # nothing can write a file that would not load.
    try:
        decode(data)
    except BytecodeError as e:
        raise ValueError(f"cannot encode: {e.message}") from None
    return data


# ------------------------------------------------------------------ reading


def read_mob_file(path) -> Program:
    """Read and decode a bytecode file; every failure is a MopError."""
    return decode(read_bytes(path, "bytecode file", MAX_BYTECODE_BYTES), str(path))


def decode(data: bytes, file: str = "<bytecode>") -> Program:
    """The validated program in a bytecode file's bytes; raises BytecodeError,
    naming the byte offset of the first bad byte, for anything that is not the
    exact encoding of a valid program."""
    if not isinstance(data, bytes):
        data = bytes(data)

    def fail(message: str, offset: int) -> BytecodeError:
        return BytecodeError(message, offset, file)

    size = len(data)
    for offset, (got, want) in enumerate(zip(data[:len(MAGIC)], MAGIC)):
        if got != want:
            raise fail("not MOTION bytecode: a .mob file starts with the bytes 1b 4d 4f 42 (ESC 'MOB')",
                       offset)
    if size < HEADER_SIZE:
        raise fail(f"the file ends inside the {HEADER_SIZE}-byte header", size)
    _, version, flags, *counts, reserved = _HEADER.unpack_from(data)
    if version != VERSION:
        raise fail(f"bytecode version {version} is not supported (this reader takes version {VERSION})",
                   _FIELD_OFFSET["version"])
    if flags:
        raise fail(f"the header flags are reserved and must be 0 (got 0x{flags:04x})", _FIELD_OFFSET["flags"])
    if reserved:
        raise fail("the reserved header word must be 0", _FIELD_OFFSET["reserved"])
    count = dict(zip(_COUNT_FIELDS, counts))
    at = _layout(count)
    # Before anything is read or allocated: huge counts in a small file stop here.
    if size < at["end"]:
        raise fail(f"the file ends at byte {size}, but its header describes {at['end']} bytes", size)
    if size > at["end"]:
        raise fail(f"{size - at['end']} bytes follow the end of the program that the header describes",
                   at["end"])

    opcodes = np.frombuffer(data, np.uint8, count["instructions"], at["opcodes"])
    words = np.frombuffer(data, "<u4", count["words"], at["words"])
    bytes_ = np.frombuffer(data, np.uint8, count["bytes"], at["bytes"])
    numbers = np.frombuffer(data, "<f8", count["numbers"], at["numbers"])
    source_map = np.frombuffer(data, "<u4", 4 * count["source_map"], at["source_map"]).reshape(-1, 4)

    undefined = ~_DEFINED[opcodes]
    if undefined.any():
        i = int(undefined.argmax())
        raise fail(f"instruction {i + 1} has the undefined opcode 0x{opcodes[i]:02x}", at["opcodes"] + i)
    takes = {stream: _TAKES[stream][opcodes] for stream in _STREAMS}
    for stream in _STREAMS:
        total = int(takes[stream].sum())
        if total != count[stream]:
            raise fail(f"the opcodes take {total} {stream} operands, but the header counts {count[stream]}",
                       _FIELD_OFFSET[stream])

    # Every remaining check looks at its own bytes; all run, and the problem
    # found at the lowest offset is the one reported.
    problems: list[tuple[int, str]] = []
    names, name_offsets = _read_names(data, at["names"], at["end"], count["names"], problems)
    n_names = count["names"]

    bad = ~(np.abs(numbers) <= MAX_MAGNITUDE)  # NaN too
    if bad.any():
        j = int(bad.argmax())
        problems.append((at["numbers"] + 8 * j, _operand_of(opcodes, takes["numbers"], j) + OPERAND_RULES["F"]))

    word_kind = _operand_kinds(opcodes, takes["words"], _WORD_KIND, count["words"])
    is_name = word_kind == _NAME
    for message, bad in (
            (f"the name index is outside the name table ({n_names} names)", is_name & (words >= n_names)),
            (OPERAND_RULES["I"], (word_kind == _PIXELS) & ((words == 0) | (words > MAX_PIXELS)))):
        if bad.any():
            j = int(bad.argmax())
            problems.append((at["words"] + 4 * j, _operand_of(opcodes, takes["words"], j) + message))
    byte_kind = _operand_kinds(opcodes, takes["bytes"], _BYTE_KIND, count["bytes"])
    for message, bad in ((OPERAND_RULES["A"], (byte_kind == _AXIS) & (bytes_ == 0)),
                         (OPERAND_RULES["M"], (byte_kind == _MODE) & (bytes_ >= len(SHADING_MODES))),
                         (OPERAND_RULES["B"], (byte_kind == _SWITCH) & (bytes_ >= len(SWITCHES))),
                         (OPERAND_RULES["L"], (byte_kind == _LEVELS) & (bytes_ > MAX_LEVELS))):
        if bad.any():
            j = int(bad.argmax())
            problems.append((at["bytes"] + j, _operand_of(opcodes, takes["bytes"], j) + message))

    _check_source_map(source_map, count["instructions"], n_names, at["source_map"], problems)
    _check_name_order(words, is_name, source_map, names, name_offsets, at, problems)
    program = Program(opcodes, words, bytes_, numbers, names, source_map, file)
    _check_values(program, takes, at, problems)
    if problems:
        offset, message = min(problems, key=lambda p: p[0])
        raise fail(message, offset)
    return program


def _layout(count: dict[str, int]) -> dict[str, int]:
    """The offset of each section, and of the end, for the header's counts."""
    at = {"numbers": HEADER_SIZE}
    at["source_map"] = at["numbers"] + 8 * count["numbers"]
    at["words"] = at["source_map"] + _SOURCE_ENTRY * count["source_map"]
    at["bytes"] = at["words"] + 4 * count["words"]
    at["opcodes"] = at["bytes"] + count["bytes"]
    at["names"] = at["opcodes"] + count["instructions"]
    at["end"] = at["names"] + count["name_bytes"]
    return at


def _operand_kinds(opcodes: np.ndarray, takes: np.ndarray, kinds: np.ndarray, total: int) -> np.ndarray:
    """The kind of every operand of one stream: each instruction contributes the
    kinds of its opcode's operands from that stream, in order."""
    if total == 0:
        return np.zeros(0, dtype=np.uint8)
    owner = np.repeat(np.arange(len(opcodes)), takes)
    first = np.cumsum(takes) - takes
    return kinds[opcodes[owner], np.arange(total) - first[owner]]


def _operand_of(opcodes: np.ndarray, takes: np.ndarray, j: int) -> str:
    """"instruction i (MNEMONIC): ", for the instruction whose operand j of a
    stream is; only on the way to an error, so it may take its time."""
    i = int(np.searchsorted(np.cumsum(takes), j, side="right"))
    return f"instruction {i + 1} ({BY_CODE[int(opcodes[i])].mnemonic}): "


def _read_names(data: bytes, start: int, end: int, count: int,
                problems: list[tuple[int, str]]) -> tuple[list[str], list[int]]:
    """The name table: `count` entries of a u16 length and UTF-8 bytes, filling
    exactly start..end. Names are few (each is used), so a loop is fine; it stops
    at the first bad entry, which bounds it by the table's size however large
    `count` claims to be."""
    names: list[str] = []
    offsets: list[int] = []
    seen: dict[str, int] = {}
    pos = start
    for i in range(count):
        if pos + 2 > end:
            problems.append((pos, f"the name table ends before name {i} of {count}"))
            return names, offsets
        length = data[pos] | data[pos + 1] << 8
        if pos + 2 + length > end:
            problems.append((pos, f"name {i} is {length} bytes long, but the name table ends "
                                  f"{end - pos - 2} bytes later"))
            return names, offsets
        try:
            name = data[pos + 2:pos + 2 + length].decode("utf-8")
        except UnicodeDecodeError as e:
            problems.append((pos + 2 + e.start, f"name {i} is not valid UTF-8"))
            return names, offsets
        if not name:
            problems.append((pos, f"name {i} is empty; {OPERAND_RULES['O']}"))
            return names, offsets
        forbidden = [k for k in map(name.find, NAME_FORBIDDEN) if k >= 0]
        if forbidden:
            problems.append((pos + 2 + len(name[:min(forbidden)].encode("utf-8")),
                             f"name {i}: {OPERAND_RULES['O']}"))
            return names, offsets
        if name in seen:
            problems.append((pos, f"name {i} repeats name {seen[name]} ({name!r})"))
            return names, offsets
        seen[name] = i
        names.append(name)
        offsets.append(pos)
        pos += 2 + length
    if pos != end:
        problems.append((pos, f"{end - pos} bytes follow the last name of the name table"))
    return names, offsets


def _check_source_map(source_map: np.ndarray, n_instructions: int, n_names: int, start: int,
                      problems: list[tuple[int, str]]) -> None:
    if not len(source_map):
        return
    instruction = source_map[:, 0].astype(np.int64)
    checks = (
        (0, instruction >= n_instructions,
         f"the source map names an instruction beyond the last ({n_instructions} instructions)"),
        (0, np.concatenate(([False], np.diff(instruction) < 0)),
         "source-map entries must be in order of instruction"),
        (4, source_map[:, 1] >= n_names, f"the source map names a file outside the name table ({n_names} names)"),
        (8, source_map[:, 2] == 0, "source-map lines start at 1"),
        (12, source_map[:, 3] == 0, "source-map columns start at 1"),
    )
    for field, bad, message in checks:
        if bad.any():
            problems.append((start + _SOURCE_ENTRY * int(bad.argmax()) + field, message))


def _check_name_order(words: np.ndarray, is_name: np.ndarray, source_map: np.ndarray,
                      names: list[str], name_offsets: list[int], at: dict[str, int],
                      problems: list[tuple[int, str]]) -> None:
    """The name table is canonical: every name is used, and names are listed in
    order of first use (operands in instruction order, then source-map files).
    So each use refers to a name already seen or to the next new one: an index
    at most one more than the largest before it."""
    name_words = np.flatnonzero(is_name)
    uses = np.concatenate((words[name_words], source_map[:, 1])).astype(np.int64)
    used = 0
    if len(uses):
        highest = np.maximum.accumulate(uses)
        before = np.concatenate(([-1], highest[:-1]))
        bad = uses > before + 1
        if bad.any():
            k = int(bad.argmax())
            offset = at["words"] + 4 * int(name_words[k]) if k < len(name_words) else \
                at["source_map"] + _SOURCE_ENTRY * (k - len(name_words)) + 4
            problems.append((offset, f"name {uses[k]} is used before name {before[k] + 1}: the name "
                                     f"table must list names in order of first use"))
            return
        used = int(highest[-1]) + 1
    # (A table that did not read whole is reported by _read_names already.)
    if used < len(name_offsets):
        problems.append((name_offsets[used], f"name {used} ({names[used]!r}) is never used"))


def _check_values(program: Program, takes: dict[str, np.ndarray], at: dict[str, int],
                  problems: list[tuple[int, str]]) -> None:
    """The opcode table's own checks (colours in 0..1, a camera that can see…):
    Python functions, run only on the few instructions whose opcode has one."""
    opcodes = program.opcodes
    checked = np.flatnonzero(_CHECKED[opcodes])
    if not len(checked):
        return
    starts = [(np.cumsum(takes[s]) - takes[s])[checked].tolist() for s in _STREAMS]
    for i, w, b, n in zip(checked.tolist(), *starts):
        op = BY_CODE[int(opcodes[i])]
        assert op.check is not None  # _CHECKED marks only the opcodes that have one
        message = op.check(_read_args(op, program, w, b, n))
        if message:
            offset = at["numbers"] + 8 * n if "F" in op.operands else at["opcodes"] + i
            problems.append((offset, f"instruction {i + 1} ({op.mnemonic}): {message}"))
            return
