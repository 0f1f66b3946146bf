"""A movie's frames from a render worker to `mopc` through shared memory.

A movie's frame crosses from the worker that drew it to the parent's encoder
as yuv420p planes, 260 KB at 480×360 and 3 MB at 1920×1080. Pickled through
a pipe, the minute film's 1,440 frames cost the parent 1.2 CPU seconds and
the workers 1.0 between them (docs/performance.md, "Several cores and a
cluster") — and the parent, which also runs the program and the encoder, is
what a movie with workers waits for. So each worker of a forked render gets
a file in memory (memfd) of `SLOTS` slots, each the size of its first
frame: it converts a frame straight into a free slot and sends only the
slot's number; the parent hands the slot to the encoder (which copies it
into a frame of its own) and frees it when it takes that worker's next frame.

A counting semaphore keeps the slots: the worker takes one before it writes,
the parent gives it back after the encoder has copied it. The parent takes a
worker's frames in order, so slots come back in the order they were lent and
the next slot round is always the free one. Memory stays `SLOTS` frames a
worker, as the queue bounds it. Only forked workers share it: the memfd is
made before the fork and inherited. A frame larger than the slots (a movie
refuses it anyway, at that frame) goes through the pipe as before.
"""

from __future__ import annotations

import mmap
import os
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class InSlot:
    """What a worker sends in place of a frame's planes: where they are."""

    index: int
    shape: tuple[int, int]
    slot_bytes: int


def available() -> bool:
    """Whether this system has memory files (Linux)."""
    return hasattr(os, "memfd_create")


class SharedPlanes:
    """One worker's slots, made by the parent before it forks the worker."""

    def __init__(self, ctx, slots: int):
        self.slots = slots
        self.fd = os.memfd_create("mopc-planes")
        self.free = ctx.Semaphore(slots)
        self.slot_bytes = 0          # fixed by the worker's first frame
        self._map: mmap.mmap | None = None
        self._next = 0               # the worker's next slot
        self._lent = False           # the parent holds a slot the encoder has used

    # ---- in the worker

    def lend(self, shape: tuple[int, int], waiting: Callable[[], None]) -> tuple[InSlot, np.ndarray] | None:
        """A free slot for planes of `shape`, and the array to convert into,
        or None for a frame larger than the slots. `waiting` is called every
        second while none is free (it ends the worker if the parent is gone)."""
        nbytes = shape[0] * shape[1]
        if self._map is None:
            self.slot_bytes = nbytes
            os.ftruncate(self.fd, nbytes * self.slots)
            self._map = mmap.mmap(self.fd, nbytes * self.slots)
        if nbytes > self.slot_bytes:
            return None
        while not self.free.acquire(timeout=1.0):
            waiting()
        index, self._next = self._next, (self._next + 1) % self.slots
        return InSlot(index, shape, self.slot_bytes), self._view(index, shape)

    # ---- in the parent

    def take(self, where: InSlot) -> np.ndarray:
        """The planes a worker left in a slot, to be read before the next take."""
        self.give_back()
        if self._map is None:
            self.slot_bytes = where.slot_bytes
            self._map = mmap.mmap(self.fd, where.slot_bytes * self.slots)
        self._lent = True
        return self._view(where.index, where.shape)

    def give_back(self) -> None:
        """Free the slot last taken: the encoder has copied it."""
        if self._lent:
            self._lent = False
            self.free.release()

    def close(self) -> None:
        """The parent's file descriptor (the map keeps its own)."""
        os.close(self.fd)

    def _view(self, index: int, shape: tuple[int, int]) -> np.ndarray:
        assert self._map is not None, "a slot is viewed only once the memory is mapped"
        return np.frombuffer(self._map, np.uint8, shape[0] * shape[1], index * self.slot_bytes).reshape(shape)
