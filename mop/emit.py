"""Writing a schedule out as MOTION: the two emitters, side by side because
they must give the same bytes.

`stream` makes the program one `Instruction` at a time, in canonical
order — the set-up, then for each frame the changes of each object (its axes
in order, then its move), the frame's settings and camera moves, DISPLAY —
each naming the statements that made it when a source map is wanted, as the
VM takes them, so that a film runs without ever being held whole. It is
the reference: MOTION text, the disassembly and the source map come from it.

`columns` makes the bytecode's columns for the whole film at once, for a
`.mob` without a source map. A long film is millions of instructions, and
making an `Instruction` object for each costs more than compiling. Every
frame's changes are already in two dense arrays (`Schedule.rot`,
`Schedule.mov`), so the instruction stream is built with numpy: the entries
of all frames are found, put in canonical order by one sort, and their
operands scattered into the bytecode's columns. Only the few instructions that
are not per-frame changes (set-up, settings, camera moves) are made one by one.

`pack(*columns(s))` is byte for byte `encode(instructions(s))`; a test checks
that on every golden program (tests/test_compile.py)."""

from __future__ import annotations

import heapq
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from .runtime import opcodes as oc
from .runtime.opcodes import NAME_KINDS, STREAM_OF_KIND, Instruction, SourceLoc
from .schedule import Schedule, source_loc

_ROTATE, _MOVE, _DISPLAY = oc.ROTATE, oc.MOVE, oc.DISPLAY
# Entry kinds, in the order they stand within a frame's object.
_ROT, _MOV, _EVT, _DISP = 0, 1, 2, 3


# ---------------------------------------------------------------- one instruction at a time

# Frames whose changes are turned into Python values at a time: a long film
# is written out in blocks, so that what a stream holds besides the schedule
# does not grow with the film (docs/limits.md, Films).
_BLOCK = 1024


def instructions(schedule: Schedule, origins: bool = False) -> list[Instruction]:
    """The MOTION program: set-up, then for each frame its changes and DISPLAY;
    with `origins`, each instruction names the statements that made it."""
    return list(stream(schedule, origins))


def stream(schedule: Schedule, origins: bool = False) -> Iterator[Instruction]:
    """The instructions of `instructions`, one at a time, made as they are
    taken: running a film of a million frames never holds them all."""
    s = schedule
    where = _Origins(s) if origins else None
    yield from (s.setup if origins else _bare(s.setup))
    slot_obj = [s.object_names.index(n) for n, _ in s.slot_names]
    for lo in range(1, s.frames + 1, _BLOCK):
        hi = min(lo + _BLOCK, s.frames + 1)
        rot, mov = s.rot[:, lo:hi], s.mov[:, lo:hi]
        # The targets that change at all, found for the block's frames at once.
        rot_frames = [np.flatnonzero(rot[:, j]).tolist() for j in range(hi - lo)] if rot.size else None
        mov_any = np.any(mov != 0.0, axis=2) if mov.size else None
        rot_l = rot.T.tolist()  # read only for a slot, which is a row of rot
        mov_l = mov.tolist() if mov.size else None
        for j, f in enumerate(range(lo, hi)):
            if where is not None:
                where.advance(f)
            changed = set(slot_obj[k] for k in rot_frames[j]) if rot_frames else set()
            if mov_any is not None:
                changed.update(np.flatnonzero(mov_any[:, j]).tolist())
            for o in sorted(changed):
                for slot in s.object_slots[o]:
                    delta = rot_l[j][slot]
                    if delta != 0.0:
                        name, k = s.slot_names[slot]
                        yield Instruction(_ROTATE, (name, k, delta), where.of("R", slot) if where else ())
                if mov_l is not None:
                    d = mov_l[o][j]
                    if d[0] != 0.0 or d[1] != 0.0 or d[2] != 0.0:
                        yield Instruction(_MOVE, (s.object_names[o], *d), where.of("M", o) if where else ())
            ev = s.events.get(f, ())
            yield from (ev if origins else _bare(ev))
            yield Instruction(_DISPLAY, ())
    if s.frames == 0:
        yield Instruction(_DISPLAY, ())


def count(schedule: Schedule) -> tuple[int, int]:
    """How many instructions the program has, and how many DISPLAYs, without
    making them."""
    s = schedule
    changes = int(np.count_nonzero(s.rot[:, 1:])) if s.rot.size else 0
    if s.mov.size:
        changes += int(np.count_nonzero(np.any(s.mov[:, 1:, :] != 0.0, axis=2)))
    displays = max(s.frames, 1)
    return len(s.setup) + changes + sum(len(ev) for ev in s.events.values()) + displays, displays


class _Origins:
    """The statements whose instances change each target, frame by frame: a
    sweep along the frames over the instances' applied frames, which holds
    only the instances at work on the frame it has reached."""

    def __init__(self, s: Schedule):
        spans = []
        for inst in s.instances:
            total = inst.total
            applied = inst.applied  # None at set-up
            if applied is None or total is None or total.kind == "SETTING":
                continue  # settings carry their origin with them
            first, last = applied[0], min(applied[1], s.frames)
            if first <= last:
                key = ("R" if total.kind == "ROTATE" else "M", total.index)
                spans.append((first, last, key, source_loc(inst.statement)))
        spans.sort(key=lambda e: e[0])
        self._waiting = spans
        self._next = 0
        self._ending: list[tuple[int, int, tuple, SourceLoc]] = []  # a heap by last frame
        self._active: dict[tuple, Counter] = {}
        self._origin: dict[tuple, tuple[SourceLoc, ...]] = {}  # of each target now

    def advance(self, frame: int) -> None:
        """Move the sweep to `frame` (frames come in order)."""
        while self._ending and self._ending[0][0] < frame:
            _, _, key, loc = heapq.heappop(self._ending)
            active = self._active[key]
            active[loc] -= 1
            if not active[loc]:
                del active[loc]
            self._origin.pop(key, None)
        waiting = self._waiting
        while self._next < len(waiting) and waiting[self._next][0] <= frame:
            first, last, key, loc = waiting[self._next]
            heapq.heappush(self._ending, (last, self._next, key, loc))
            self._active.setdefault(key, Counter())[loc] += 1
            self._origin.pop(key, None)
            self._next += 1

    def of(self, kind: str, index: int) -> tuple[SourceLoc, ...]:
        """The statements at work on target (kind, index) on the frame reached."""
        key = (kind, index)
        origin = self._origin.get(key)
        if origin is None:
            origin = self._origin[key] = tuple(sorted(self._active.get(key, ()),
                                                      key=lambda l: (l.line, l.col, l.file)))
        return origin


def _bare(instructions) -> list[Instruction]:
    return [Instruction(i.op, i.args) for i in instructions]


# ---------------------------------------------------------------- the whole film at once

class _Columns:
    """Columns being filled, names kept as ids until the table is made canonical."""

    def __init__(self, object_names: list[str]):
        self.ids: dict[str, int] = {n: i for i, n in enumerate(object_names)}

    def name_id(self, name: str) -> int:
        i = self.ids.get(name)
        if i is None:
            i = self.ids[name] = len(self.ids)
        return i

    def operands(self, instructions: list[Instruction]):
        """The columns of a few instructions, made one by one."""
        ops, words, is_name, bytes_, numbers = [], [], [], [], []
        for ins in instructions:
            ops.append(ins.op.code)
            for kind, value in zip(ins.op.operands, ins.args):
                stream = STREAM_OF_KIND[kind]
                if stream == "numbers":
                    numbers.append(value)
                elif stream == "bytes":
                    bytes_.append(value)
                else:
                    words.append(self.name_id(value) if kind in NAME_KINDS else value)
                    is_name.append(kind in NAME_KINDS)
        return ops, words, is_name, bytes_, numbers


def columns(schedule: Schedule):
    """(opcodes, words, bytes, numbers, names) of the film, canonical: the
    name table in order of first use."""
    s = schedule
    col = _Columns(s.object_names)
    e = _entries(s)
    ev_cols = col.operands(e.events)
    takes, ev_takes = _takes(e)
    opcodes = _opcodes(e, np.array(ev_cols[0], dtype=np.uint8))
    words, word_is_name, bytes_, numbers = _scatter(s, e, takes, ev_takes, ev_cols)

    # Set-up first, then the frames; DISPLAY alone for a still.
    setup = list(s.setup) + ([Instruction(_DISPLAY, ())] if s.frames == 0 else [])
    su_ops, su_words, su_names, su_bytes, su_numbers = col.operands(setup)
    opcodes = np.concatenate([np.array(su_ops, dtype=np.uint8), opcodes])
    words = np.concatenate([np.array(su_words, dtype=np.int64), words])
    word_is_name = np.concatenate([np.array(su_names, dtype=bool), word_is_name])
    bytes_ = np.concatenate([np.array(su_bytes, dtype=np.uint8), bytes_])
    numbers = np.concatenate([np.array(su_numbers, dtype=np.float64), numbers])
    names = _first_use(col, words, word_is_name)
    return opcodes, words.astype(np.uint32), bytes_, numbers, names


@dataclass(frozen=True, slots=True)
class _Entries:
    """Every instruction of every frame (set-up aside), in canonical order:
    entry i is the `index[i]`-th of its kind (a nonzero of `rot`, of `mov`, an
    event, a DISPLAY)."""

    kind: np.ndarray  # _ROT, _MOV, _EVT or _DISP
    index: np.ndarray
    rs: np.ndarray  # the slot and frame (from 0) of each nonzero of rot
    rf: np.ndarray
    mo: np.ndarray  # the object and frame (from 0) of each nonzero move
    mf: np.ndarray
    slot_obj: np.ndarray  # slot → its object's index
    slot_axis: np.ndarray  # slot → its axis number
    events: list[Instruction]


def _entries(s: Schedule) -> _Entries:
    """Every entry of every frame: (frame, group, object, kind, sub) decide its place."""
    F = s.frames
    slot_obj = np.array([s.object_names.index(n) for n, _ in s.slot_names], dtype=np.int64)
    slot_axis = np.array([k for _, k in s.slot_names], dtype=np.int64)
    rs, rf = np.nonzero(s.rot[:, 1:]) if s.rot.size else (np.zeros(0, int), np.zeros(0, int))
    mov_any = np.any(s.mov[:, 1:, :] != 0.0, axis=2) if s.mov.size else np.zeros((0, F), bool)
    mo, mf = np.nonzero(mov_any)
    ev_on, ev_list = [], []
    for f in sorted(s.events):
        for ins in s.events[f]:
            ev_on.append(f - 1)
            ev_list.append(ins)
    ev_frames = np.array(ev_on, dtype=np.int64)
    n_r, n_m, n_e = len(rs), len(mo), len(ev_list)
    frame = np.concatenate([rf, mf, ev_frames, np.arange(F)])
    group = np.concatenate([np.zeros(n_r + n_m, int), np.ones(n_e, int), np.full(F, 2)])
    obj = np.concatenate([slot_obj[rs], mo, np.zeros(n_e + F, int)])
    kind = np.concatenate([np.full(n_r, _ROT), np.full(n_m, _MOV), np.full(n_e, _EVT), np.full(F, _DISP)])
    sub = np.concatenate([slot_axis[rs], np.zeros(n_m, int), np.arange(n_e), np.zeros(F, int)])
    order = np.lexsort((sub, kind, obj, group, frame))
    index = np.concatenate([np.arange(n_r), np.arange(n_m), np.arange(n_e), np.arange(F)])[order]
    return _Entries(kind[order], index, rs, rf, mo, mf, slot_obj, slot_axis, ev_list)


_STREAMS = ("words", "bytes", "numbers")


def _takes(e: _Entries) -> tuple[dict, dict | None]:
    """How many operands of each stream every entry takes, and every event."""
    takes = {st: np.zeros(len(e.kind), dtype=np.int64) for st in _STREAMS}
    per_kind = {_ROT: (1, 1, 1), _MOV: (1, 0, 3), _DISP: (0, 0, 0)}
    for k, (w, b, n) in per_kind.items():
        mask = e.kind == k
        takes["words"][mask], takes["bytes"][mask], takes["numbers"][mask] = w, b, n
    if not e.events:
        return takes, None
    ev_mask = e.kind == _EVT
    ev_takes = {st: np.array([sum(STREAM_OF_KIND[k] == st for k in ins.op.operands) for ins in e.events])
                for st in _STREAMS}
    for st in _STREAMS:
        takes[st][ev_mask] = ev_takes[st][e.index[ev_mask]]
    return takes, ev_takes


def _opcodes(e: _Entries, ev_ops: np.ndarray) -> np.ndarray:
    opcodes = np.empty(len(e.kind), dtype=np.uint8)
    opcodes[e.kind == _ROT] = _ROTATE.code
    opcodes[e.kind == _MOV] = _MOVE.code
    opcodes[e.kind == _DISP] = _DISPLAY.code
    ev_mask = e.kind == _EVT
    opcodes[ev_mask] = ev_ops[e.index[ev_mask]] if e.events else ev_ops
    return opcodes


def _scatter(s: Schedule, e: _Entries, takes: dict, ev_takes: dict | None, ev_cols) -> tuple:
    """The frames' operand columns: each entry's operands at its place."""
    starts = {st: np.cumsum(takes[st]) - takes[st] for st in takes}
    words = np.zeros(int(takes["words"].sum()), dtype=np.int64)
    word_is_name = np.zeros(len(words), dtype=bool)
    bytes_ = np.zeros(int(takes["bytes"].sum()), dtype=np.uint8)
    numbers = np.zeros(int(takes["numbers"].sum()), dtype=np.float64)

    r = e.kind == _ROT
    ri = e.index[r]
    words[starts["words"][r]] = e.slot_obj[e.rs[ri]]
    word_is_name[starts["words"][r]] = True
    bytes_[starts["bytes"][r]] = e.slot_axis[e.rs[ri]]
    numbers[starts["numbers"][r]] = s.rot[e.rs[ri], e.rf[ri] + 1]
    m = e.kind == _MOV
    mi = e.index[m]
    words[starts["words"][m]] = e.mo[mi]
    word_is_name[starts["words"][m]] = True
    for axis in range(3):
        numbers[starts["numbers"][m] + axis] = s.mov[e.mo[mi], e.mf[mi] + 1, axis]
    if ev_takes is not None:
        _scatter_events(e, starts, ev_takes, ev_cols, (words, word_is_name, bytes_, numbers))
    return words, word_is_name, bytes_, numbers


def _scatter_events(e: _Entries, starts: dict, ev_takes: dict, ev_cols, out: tuple) -> None:
    """Each event's operands (few) into its place."""
    words, word_is_name, bytes_, numbers = out
    _, ev_words, ev_names, ev_bytes, ev_numbers = ev_cols
    ev_w = np.cumsum(ev_takes["words"]) - ev_takes["words"]
    ev_b = np.cumsum(ev_takes["bytes"]) - ev_takes["bytes"]
    ev_n = np.cumsum(ev_takes["numbers"]) - ev_takes["numbers"]
    ev_mask = e.kind == _EVT
    for pos, i in zip(np.flatnonzero(ev_mask).tolist(), e.index[ev_mask].tolist()):
        for j in range(ev_takes["words"][i]):
            words[starts["words"][pos] + j] = ev_words[ev_w[i] + j]
            word_is_name[starts["words"][pos] + j] = ev_names[ev_w[i] + j]
        for j in range(ev_takes["bytes"][i]):
            bytes_[starts["bytes"][pos] + j] = ev_bytes[ev_b[i] + j]
        for j in range(ev_takes["numbers"][i]):
            numbers[starts["numbers"][pos] + j] = ev_numbers[ev_n[i] + j]


def _first_use(col: _Columns, words: np.ndarray, word_is_name: np.ndarray) -> list[str]:
    """The name table in order of first use; the name operands (in place) renumbered to it."""
    all_names = sorted(col.ids, key=col.ids.__getitem__)
    used = words[word_is_name]
    ids, first = np.unique(used, return_index=True)
    ranked = ids[np.argsort(first)]
    renumber = np.zeros(len(all_names), dtype=np.int64)
    renumber[ranked] = np.arange(len(ranked))
    words[word_is_name] = renumber[used]
    return [all_names[i] for i in ranked.tolist()]
