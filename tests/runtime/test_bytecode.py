"""MOTION bytecode: the exact bytes of a tiny program, every check of the loader
with the offset it names, truncated and corrupted files, and the round trips
between instructions, bytecode and canonical text, on random programs drawn
from the opcode table."""

from __future__ import annotations

import math
import re
import struct
import tracemalloc
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mop.runtime.bytecode import HEADER_SIZE, MAGIC, VERSION, Program, decode, encode, read_mob_file
from mop.runtime.dis import canonical, disassemble, format_location
from mop.runtime.errors import BytecodeError, MopError
from mop.runtime.motion import parse_motion
from mop.runtime.opcodes import (BY_CODE, BY_MNEMONIC, DISPLAY, MAX_LEVELS, MAX_PIXELS, OPCODES, ROTATE,
                                 SHADING_MODES, SWITCHES, Instruction, OpInfo, SourceLoc, check_operands)

CODE = {op.mnemonic: op.code for op in OPCODES if len(BY_MNEMONIC[op.mnemonic]) == 1}


def raw(opcodes=(), words=(), bytes_=(), numbers=(), source_map=(), table=(), header=None) -> bytes:
    """A bytecode file put together by hand, so that it can be wrong in any way:
    the sections from their values (names as str or raw bytes), then the header
    from their sizes unless `header` says otherwise."""
    encoded = b"".join(len(n).to_bytes(2, "little") + n
                       for n in (name.encode() if isinstance(name, str) else name for name in table))
    fields = dict(magic=MAGIC, version=VERSION, flags=0, names=len(table), name_bytes=len(encoded),
                  instructions=len(opcodes), words=len(words), bytes=len(bytes_), numbers=len(numbers),
                  source_map=len(source_map), reserved=0)
    fields.update(header or {})
    head = struct.pack("<4sHHIIIIIIII", *fields.values())
    return b"".join([head, struct.pack(f"<{len(numbers)}d", *numbers),
                     b"".join(struct.pack("<4I", *entry) for entry in source_map),
                     struct.pack(f"<{len(words)}I", *words), bytes(bytes_), bytes(opcodes), encoded])


def rotate(name="PALM", axis=1, degrees=30.0, *origin) -> Instruction:
    return Instruction(ROTATE, (name, axis, degrees), tuple(origin))


def bytecode_error(data: bytes) -> BytecodeError:
    with pytest.raises(BytecodeError) as info:
        decode(data, "t.mob")
    return info.value


# ------------------------------------------------------------------ exact bytes


def test_the_bytes_of_one_rotate():
    data = encode([rotate()])
    assert data == bytes.fromhex(
        "1b4d4f42" "0100" "0000"                 # magic, version 1, flags
        "01000000" "06000000"                    # 1 name, 6 name-table bytes
        "01000000" "01000000" "01000000" "01000000" "00000000"  # instr, words, bytes, numbers, map
        "00000000"                               # reserved
        "0000000000003e40"                       # numbers: 30.0
        "00000000"                               # words: name 0
        "01"                                     # bytes: axis 1
        "10"                                     # opcodes: ROTATE
        "0400" "50414c4d")                       # names: "PALM"
    assert len(data) == HEADER_SIZE + 8 + 4 + 1 + 1 + 6 == 60
    assert data[:4] == MAGIC == b"\x1bMOB" and VERSION == 1


def test_the_bytes_of_a_source_map():
    data = encode([rotate("PALM", 1, 30.0, SourceLoc("hand.mop", 12, 5)), Instruction(DISPLAY, ())])
    header = struct.unpack_from("<4sHHIIIIIIII", data)
    assert header == (MAGIC, 1, 0, 2, 16, 2, 1, 1, 1, 1, 0)
    assert data[40:48] == struct.pack("<d", 30.0)
    assert data[48:64] == struct.pack("<4I", 0, 1, 12, 5)   # instruction 0, "hand.mop", 12:5
    assert data[64:68] == bytes(4) and data[68] == 1         # word: name 0; byte: axis 1
    assert data[69:71] == bytes([ROTATE.code, DISPLAY.code])
    assert data[71:] == b"\x04\x00PALM\x08\x00hand.mop"
    assert len(data) == 87


def test_the_example_in_the_documentation():
    text = (Path(__file__).resolve().parents[2] / "docs" / "bytecode.md").read_text(encoding="utf-8")
    dump = [re.match(r" ([0-9a-f]{4})  ((?:[0-9a-f]{2}[ |]?)+)", line) for line in text.splitlines()]
    shown = b"".join(bytes.fromhex(m.group(2).replace("|", " ")) for m in dump if m)
    assert shown == encode([rotate("PALM", 1, 30.0, SourceLoc("hand.mop", 12, 5)), Instruction(DISPLAY, ())])


def test_no_source_map_without_origins():
    assert struct.unpack_from("<I", encode([rotate(), Instruction(DISPLAY, ())]), 32) == (0,)


def test_decode_takes_any_bytes_like_object():
    data = encode([rotate()])
    assert decode(bytearray(data)).instructions() == decode(memoryview(data)).instructions() == [rotate()]


def test_an_empty_program():
    data = encode([])
    assert data == raw() and len(data) == HEADER_SIZE
    assert len(decode(data)) == 0 and list(decode(data)) == []


def test_names_are_listed_in_order_of_first_use_then_files():
    program = decode(encode([rotate("B", 1, 1.0, SourceLoc("z.mop", 1, 1)), rotate("A"), rotate("B"),
                             Instruction(BY_MNEMONIC["POSITION"][0], ("A", 1, "OPEN"),
                                         (SourceLoc("A", 2, 2),))]))
    assert program.names == ["B", "A", "OPEN", "z.mop"]


# ------------------------------------------------------------------ the Program


def test_program_is_columnar_and_yields_instructions():
    instructions = [rotate("A", 2, -0.5, SourceLoc("f.mop", 3, 4), SourceLoc("g.mop", 5, 6)),
                    Instruction(DISPLAY, ()),
                    Instruction(BY_MNEMONIC["RESOLUTION"][0], (640, 480)),
                    Instruction(BY_MNEMONIC["SHADING"][0], (1,), (SourceLoc("f.mop", 9, 1),))]
    program = decode(encode(instructions), "film.mob")
    assert isinstance(program, Program) and len(program) == 4 and program.file == "film.mob"
    assert program.opcodes.tolist() == [0x10, 0x20, 0x40, 0x54]
    assert program.words.tolist() == [0, 640, 480] and program.bytes.tolist() == [2, 1]
    assert program.numbers.tolist() == [-0.5] and program.names == ["A", "f.mop", "g.mop"]
    assert program.source_map.tolist() == [[0, 1, 3, 4], [0, 2, 5, 6], [3, 1, 9, 1]]
    assert program.instructions() == instructions == list(program)
    assert [i.origin for i in program] == [i.origin for i in instructions]
    assert [program[i] for i in range(4)] == instructions
    assert program[0].origin == instructions[0].origin and program[-1].origin == instructions[3].origin
    assert program[1].origin == ()
    assert isinstance(program[2].args[0], int) and isinstance(program[0].args[2], float)
    with pytest.raises(IndexError):
        program[4]
    assert "4 instructions" in repr(program)


def test_read_mob_file(tmp_path):
    path = tmp_path / "film.mob"
    path.write_bytes(encode([rotate()]))
    assert read_mob_file(path).instructions() == [rotate()]
    path.write_bytes(encode([rotate()])[:-1])
    with pytest.raises(BytecodeError) as info:
        read_mob_file(path)
    assert str(info.value).startswith(f"{path}: error: at byte 59: ")
    with pytest.raises(MopError) as missing:
        read_mob_file(tmp_path / "nowhere.mob")
    assert "cannot read" in missing.value.message


# ------------------------------------------------------------------ what encode refuses


@pytest.mark.parametrize("instruction, message", [
    (rotate(axis=0), "axis numbers run from 1 to 255"),
    (rotate(axis=256), "cannot encode instruction 1 (ROTATE)"),
    (rotate(degrees=math.nan), "numbers must be finite"),
    (rotate(name=""), "names must be non-empty"),
    (rotate(name='a"b'), "names must be non-empty"),
    (rotate(name="\ud800"), "lone surrogates"),
    (rotate(name="x" * 65536), "at most 65535 bytes"),
    (rotate(name=3), "names are text, not int"),
    (rotate(degrees="30"), "cannot encode instruction 1 (ROTATE)"),
    (Instruction(ROTATE, ("A", 1)), "it has 2 operands, not 3"),
    (Instruction(OpInfo(0x10, "ROTATE", "OAF", ("object", "axis", "degrees"), "a copy"), ("A", 1, 1.0)),
     "not one of the MOTION opcode table"),
    (Instruction(BY_MNEMONIC["RESOLUTION"][0], (0, 10)), "a picture is from 1 to 16384"),
    (Instruction(BY_MNEMONIC["SHADING"][0], (3,)), "the shading mode must be"),
    (Instruction(BY_MNEMONIC["CLIP"][0], (2.0, 1.0)), "CLIP needs 0 < near < far"),
    (rotate("A", 1, 1.0, SourceLoc("f", 0, 1)), "source-map lines start at 1"),
    (rotate("A", 1, 1.0, SourceLoc("f", 1, 2**32)), "cannot encode the origin"),
    (rotate("A", 1, 1.0, SourceLoc("", 1, 1)), "names must be non-empty"),
])
def test_encode_refuses_what_would_not_load(instruction, message):
    with pytest.raises(ValueError) as info:
        encode([Instruction(DISPLAY, ()), instruction] if "instruction 1" not in message else [instruction])
    assert message in str(info.value)


# ------------------------------------------------------------------ every check of the loader

ROT = CODE["ROTATE"]
HEADER_FIELD = {"version": 4, "flags": 6, "names": 8, "name_bytes": 12, "instructions": 16,
                "words": 20, "bytes": 24, "numbers": 28, "source_map": 32, "reserved": 36}
NUMBERS_AT = HEADER_SIZE


def rotates(*names, axis=1, n=None, source_map=(), table=None):
    """`ROTATE name axis 1.0` for each name index; the name table defaults to A, B, …"""
    count = max(names, default=-1) + 1 if n is None else n
    return raw(opcodes=[ROT] * len(names), words=list(names), bytes_=[axis] * len(names),
               numbers=[1.0] * len(names), source_map=source_map,
               table=table if table is not None else [chr(65 + i) for i in range(count)])


def test_every_loader_check_names_its_offset():
    # Offsets: numbers at 40, then the source map, words, bytes, opcodes, names.
    one = rotates(0)                                       # 40 f64 | 48 word | 52 byte | 53 op | 54 names
    cases = [
        (b"\x1bMOX" + one[4:], 3, "not MOTION bytecode"),
        (b"MOB", 0, "not MOTION bytecode"),
        (b"\x1bMO", 3, "the file ends inside the 40-byte header"),
        (one[:39], 39, "the file ends inside the 40-byte header"),
        (rotates(0)[:4] + b"\x02" + one[5:], 4, "bytecode version 2 is not supported"),
        (raw(header={"flags": 1}), 6, "the header flags are reserved and must be 0 (got 0x0001)"),
        (raw(header={"reserved": 7}), 36, "the reserved header word must be 0"),
        (one + b"\0", len(one), "1 bytes follow the end of the program"),
        (one[:-1], len(one) - 1, f"the file ends at byte {len(one) - 1}, but its header describes"),
        (raw(opcodes=[0x00]), 40, "instruction 1 has the undefined opcode 0x00"),
        (raw(opcodes=[0x20, 0xff]), 41, "instruction 2 has the undefined opcode 0xff"),
        (raw(opcodes=[ROT], bytes_=[1], numbers=[1.0], table=["A"]), 20,
         "the opcodes take 1 words operands, but the header counts 0"),
        (raw(opcodes=[ROT], words=[0], numbers=[1.0], table=["A"]), 24,
         "the opcodes take 1 bytes operands, but the header counts 0"),
        (raw(opcodes=[ROT], words=[0], bytes_=[1], numbers=[1.0, 2.0], table=["A"]), 28,
         "the opcodes take 1 numbers operands, but the header counts 2"),
        (rotates(0, 1, n=1), 60, "instruction 2 (ROTATE): the name index is outside the name table (1 names)"),
        (rotates(0, axis=0), 52, "instruction 1 (ROTATE): axis numbers run from 1 to 255"),
        (raw(opcodes=[CODE["SHADING"]], bytes_=[3]), 40,
         "instruction 1 (SHADING): the shading mode must be SMOOTH, FLAT or WIRE"),
        (raw(opcodes=[CODE["RESOLUTION"]], words=[640, 0]), 44,
         "instruction 1 (RESOLUTION): a picture is from 1 to 16384 pixels wide and tall"),
        (raw(opcodes=[CODE["RESOLUTION"]], words=[MAX_PIXELS + 1, 5]), 40, "instruction 1 (RESOLUTION): a picture"),
        (raw(opcodes=[CODE["INTENSITY"]] * 2, numbers=[1.0, math.inf]), 48,
         "instruction 2 (INTENSITY): numbers must be finite"),
        (raw(opcodes=[CODE["INTENSITY"]], numbers=[math.nan]), 40, "instruction 1 (INTENSITY): numbers must be"),
        (raw(opcodes=[CODE["INTENSITY"], CODE["CLIP"]], numbers=[1.0, 2.0, 1.0]), 48,
         "instruction 2 (CLIP): CLIP needs 0 < near < far"),
        (raw(opcodes=[0x50], numbers=[1.0, 2.0, 3.0] * 2), 40,
         "instruction 1 (CAMERA): the eye and the centre of interest must differ"),
        (rotates(0, table=[b"\xff"]), 56, "name 0 is not valid UTF-8"),
        (rotates(0, table=[b"a\xed\xa0\x80"]), 57, "name 0 is not valid UTF-8"),   # an encoded surrogate
        (rotates(0, table=[b"\xc0\x80"]), 56, "name 0 is not valid UTF-8"),        # an overlong NUL
        (rotates(0, table=[""]), 54, "name 0 is empty"),
        (rotates(0, table=['ab"c']), 58, 'name 0: names must be non-empty and hold no quote'),
        (rotates(0, table=["é\n"]), 58, "name 0: names must be non-empty and hold no quote"),
        (rotates(0, table=["a\r"]), 57, "name 0: names must be non-empty"),
        (rotates(0, table=["\0"]), 56, "name 0: names must be non-empty"),
        (rotates(0, 1, table=["A", "A"]), 71, "name 1 repeats name 0 ('A')"),
        (rotates(0, n=2), 57, "name 1 ('B') is never used"),
        (rotates(1, 0), 56, "name 1 is used before name 0"),
        (rotates(0, 2, 1), 68, "name 2 is used before name 1"),
        (rotates(0, source_map=[(0, 2, 1, 1)], n=3), 52, "name 2 is used before name 1"),
        (rotates(0)[:12] + struct.pack("<I", 5) + rotates(0)[16:] + b"\0\0", 57,
         "2 bytes follow the last name of the name table"),
        (rotates(0)[:8] + struct.pack("<I", 2) + rotates(0)[12:], 57, "the name table ends before name 1 of 2"),
        (rotates(0, table=["PALM"])[:-6] + b"\x05\x00PALM", 54, "name 0 is 5 bytes long, but the name table ends 4 bytes later"),
        (rotates(0, source_map=[(1, 1, 1, 1)], n=2), 48, "the source map names an instruction beyond the last"),
        (rotates(0, 0, source_map=[(1, 1, 1, 1), (0, 1, 1, 1)], n=2), 72,
         "source-map entries must be in order of instruction"),
        (rotates(0, source_map=[(0, 2, 1, 1)], n=2), 52, "the source map names a file outside the name table"),
        (rotates(0, source_map=[(0, 1, 0, 1)], n=2), 56, "source-map lines start at 1"),
        (rotates(0, source_map=[(0, 1, 1, 0)], n=2), 60, "source-map columns start at 1"),
    ]
    for data, offset, message in cases:
        error = bytecode_error(data)
        assert (error.offset, error.message[:len(message)]) == (offset, message), (data, error)
        assert str(error) == f"t.mob: error: at byte {offset}: {error.message}"
        assert error.format() == str(error)


def test_the_problem_at_the_lowest_offset_is_reported():
    # A bad number (offset 40) comes before a bad axis (52) and an unused name.
    data = raw(opcodes=[ROT], words=[0], bytes_=[0], numbers=[math.inf], table=["A", "B"])
    assert bytecode_error(data).offset == 40
    data = raw(opcodes=[ROT], words=[0], bytes_=[0], numbers=[1.0], table=["A", "B"])
    assert bytecode_error(data).offset == 52


def test_huge_counts_are_refused_before_any_allocation():
    for field in ("instructions", "words", "bytes", "numbers", "source_map", "names", "name_bytes"):
        data = raw(header={field: 0xFFFF_FFFF})
        tracemalloc.start()
        try:
            error = bytecode_error(data)
            _, peak = tracemalloc.get_traced_memory()
        finally:
            tracemalloc.stop()
        # The name count alone does not change the size: the table is read and
        # found to end before its first name.
        expected = "the name table ends before name 0" if field == "names" else "header describes"
        assert error.offset == HEADER_SIZE and expected in error.message
        assert peak < 100_000


def test_a_name_count_far_beyond_the_table_stops_at_its_end():
    data = rotates(0)[:8] + struct.pack("<I", 0xFFFF_FFFF) + rotates(0)[12:]
    assert bytecode_error(data).message == f"the name table ends before name 1 of {0xFFFF_FFFF}"


# ------------------------------------------------------------------ random programs

NAME_CHARS = st.characters(exclude_categories=("Cs",), exclude_characters='"\n\r\0')
NAMES = st.one_of(st.sampled_from(["PALM", "FLAP2", "指", "LEFT ARM", "display", "Flat", "a:b", "x y:z"]),
                  st.text(NAME_CHARS, min_size=1, max_size=8))
NUMBERS = st.one_of(st.floats(allow_nan=False, allow_infinity=False),
                    st.sampled_from([0.0, -0.0, 1.0, 0.1, 1e308, -1e308, 5e-324, -5e-324, 1e16, 30.0]))
UNIT = st.one_of(st.floats(0.0, 1.0), st.sampled_from([0.0, -0.0, 1.0, 5e-324]))
NON_NEGATIVE = st.floats(min_value=0.0, allow_infinity=False)
POSITIVE = st.floats(min_value=5e-324, allow_infinity=False)
FIELD_OF_VIEW = st.floats(0.0, 180.0, exclude_min=True, exclude_max=True)
KIND = {"O": NAMES, "S": NAMES, "H": NAMES, "P": NAMES, "I": st.integers(1, MAX_PIXELS), "A": st.integers(1, 255),
        "M": st.integers(0, 2), "B": st.integers(0, 1), "L": st.integers(0, MAX_LEVELS), "F": NUMBERS}
# Value ranges for the opcodes with checks, so that few drawn operands are thrown away.
NUMBER_OF = {"BACKGROUND": UNIT, "COLOR": UNIT, "INTENSITY": NON_NEGATIVE, "AMBIENT": NON_NEGATIVE,
             "CLIP": POSITIVE, "SHAPE": UNIT}


def operands(op: OpInfo):
    parts = [FIELD_OF_VIEW if (op.mnemonic, i) == ("CAMERA", 6) else
             NUMBER_OF.get(op.mnemonic, NUMBERS) if kind == "F" else KIND[kind]
             for i, kind in enumerate(op.operands)]
    return st.tuples(*parts).filter(lambda args: check_operands(op, args) is None)


ORIGINS = st.lists(st.builds(SourceLoc, NAMES, st.integers(1, 2**32 - 1), st.integers(1, 2**32 - 1)),
                   max_size=3).map(tuple)
INSTRUCTIONS = st.sampled_from(OPCODES).flatmap(
    lambda op: st.builds(Instruction, st.just(op), operands(op), ORIGINS))
PROGRAMS = st.lists(INSTRUCTIONS, max_size=12)
PROPERTY = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def same(a: list[Instruction], b: list[Instruction]) -> bool:
    """Equal, origins included, and -0.0 told from 0.0."""
    def key(i):
        return (i.op.code, tuple(struct.pack("<d", v) if isinstance(v, float) else v for v in i.args), i.origin)
    return [key(i) for i in a] == [key(i) for i in b]


@PROPERTY
@given(PROGRAMS)
def test_decode_inverts_encode(program):
    data = encode(program)
    assert same(decode(data).instructions(), program)
    assert encode(decode(data)) == data


@PROPERTY
@given(PROGRAMS)
def test_text_round_trip_through_bytecode(program):
    # disassemble(decode(encode(parse_motion(t)))) == canonical(t), for a text t
    # that spells each instruction loosely: lower case, commas, quoted names, comments.
    text = "\n".join(loosely(i, n) for n, i in enumerate(program)) + "\n# the end"
    assert disassemble(decode(encode(parse_motion(text, "t.motion")))) == canonical(text, "t.motion")
    assert same(parse_motion(text, "t.motion"), program)


@PROPERTY
@given(PROGRAMS)
def test_bytes_round_trip_through_text(program):
    # encode(parse_motion(disassemble(decode(b)))) == b, for valid program bytes b.
    data = encode(program)
    assert encode(parse_motion(disassemble(decode(data)), "t.motion")) == data


def loosely(instruction: Instruction, n: int) -> str:
    """A valid but not canonical spelling of an instruction, varied with n: the
    word in another case, commas, quotes around bare names, other spellings of
    numbers, comments, tabs."""
    op = instruction.op
    words = [op.mnemonic.lower() if n % 2 else op.mnemonic.capitalize()]
    for k, (kind, value) in enumerate(zip(op.operands, instruction.args)):
        if kind in "OSHP":
            words.append(f'"{value}"')
        elif kind == "F":
            spelled = repr(value)  # 30.0, -0.0, 1e+308: never the canonical spelling of a whole number
            words.append("+" + spelled if (n + k) % 3 == 0 and not spelled.startswith("-") else spelled)
        elif kind == "M":
            words.append(SHADING_MODES[value].lower())
        elif kind == "B":
            words.append(SWITCHES[value].lower())
        else:
            words.append(f"{value}.0" if n % 3 else str(value))
    separator = (" ", ", ", ",", "\t ")[n % 4]
    line = words[0] + (" " + separator.join(words[1:]) if len(words) > 1 else "")
    line += "".join(f" #@ {format_location(loc)}" for loc in instruction.origin)
    return f"  {line}   # note {n}" if n % 5 == 0 else line


# ------------------------------------------------------------------ broken files


def sample_file() -> bytes:
    """A program with every opcode, names, origins: something to break."""
    program = []
    for op in OPCODES:
        args = {"O": "PALM", "S": "CLOSED", "H": "CUPPED", "P": "hand.body", "I": 64, "A": 2, "M": 1, "B": 1, "L": 2, "F": 0.5}
        values = tuple(args[k] for k in op.operands)
        if op.mnemonic == "CAMERA":
            values = (4.0, -6.0, 3.0, 1.0, 0.0, 1.0, 40.0, 0.0, 0.0, 1.0)[:len(op.operands)]
        if op.mnemonic == "CLIP":
            values = (0.5, 100.0)
        program.append(Instruction(op, values, (SourceLoc("hand.mop", op.code, 1),) if op.code % 2 else ()))
    return encode(program)


def test_a_file_truncated_at_every_offset_names_an_offset():
    data = sample_file()
    for cut in range(len(data)):
        error = bytecode_error(data[:cut])
        assert 0 <= error.offset <= cut


@settings(max_examples=2000, deadline=None)
@given(st.data())
def test_corrupted_bytes_are_an_error_or_a_program_that_re_encodes_the_same(data):
    original = sample_file()
    corrupted = bytearray(original)
    for _ in range(data.draw(st.integers(1, 4))):
        at = data.draw(st.integers(0, len(original) - 1))
        corrupted[at] = data.draw(st.integers(0, 255))
    corrupted = bytes(corrupted)
    try:
        program = decode(corrupted)
    except BytecodeError as error:
        assert 0 <= error.offset <= len(corrupted)
    else:
        assert encode(program) == corrupted
        assert encode(parse_motion(disassemble(program), "t.motion")) == corrupted


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(PROGRAMS, st.data())
def test_corrupted_random_programs(program, data):
    original = encode(program)
    corrupted = bytearray(original)
    at = data.draw(st.integers(0, len(original) - 1))
    corrupted[at] ^= 1 << data.draw(st.integers(0, 7))
    try:
        decoded = decode(bytes(corrupted))
    except BytecodeError as error:
        assert 0 <= error.offset <= len(corrupted)
    else:
        assert encode(decoded) == bytes(corrupted)
        assert encode(parse_motion(disassemble(decoded), "t.motion")) == bytes(corrupted)


def test_a_valid_file_is_the_only_encoding_of_its_program():
    data = sample_file()
    program = decode(data)
    assert encode(program) == data
    assert all(BY_CODE[op.code] is op for op in (i.op for i in program))
