"""Frame sinks: where the VM's DISPLAYs go. Each sink takes frames one at a time
and writes its output whole when closed, or nothing when aborted."""

from __future__ import annotations

import json
import os
from typing import IO

from .atomic import atomic_output
from .vm import Frame


class FrameRange:
    """Passes on only the frames numbered first..last (inclusive; None = open)."""

    def __init__(self, sink, first: int | None = None, last: int | None = None):
        self.sink, self.first, self.last = sink, first, last

    def frame(self, frame: Frame) -> None:
        if (self.first is None or frame.number >= self.first) and (self.last is None or frame.number <= self.last):
            self.sink.frame(frame)


class Fanout:
    """Sends every frame to several sinks."""

    def __init__(self, *sinks):
        self.sinks = sinks

    def frame(self, frame: Frame) -> None:
        for sink in self.sinks:
            sink.frame(frame)


class StateDump:
    """`--dump-state FILE.jsonl`: one JSON object a line for every frame (DESIGN §8).
    Use as a context manager: the file appears only if the run completes."""

    def __init__(self, path: str | os.PathLike):
        self.path = path
        self._out = None
        self._file: IO | None = None

    def __enter__(self) -> "StateDump":
        self._out = atomic_output(self.path, "w")
        self._file = self._out.__enter__()
        return self

    def __exit__(self, *exc) -> bool:
        out, self._out, self._file = self._out, None, None
        return bool(out.__exit__(*exc))

    def frame(self, frame: Frame) -> None:
        self._file.write(json.dumps(frame.to_json(), separators=(",", ":")) + "\n")
