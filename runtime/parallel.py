"""Rendering a film on every core: `mopc run --jobs N`.

Every frame of a film is known before any is drawn, so the frames can be drawn
in any order, by anyone. Each worker process is given the program once, as
bytecode, runs the whole of it in its own VM (a MOTION program runs in a small
fraction of the time its frames take to draw) and draws only its share: runs
of `RUN` frames dealt out in turn, so that worker k draws runs k, k+N, k+2N….

The parent runs the program too, without drawing: its VM says what the
program says on the teletype and raises its errors exactly where one process
would. At each DISPLAY the parent takes that frame from the queue of the
worker that drew it and hands it to the writers, so frames reach the encoder
in order while the workers draw ahead. Each queue holds at most `Job.queue`
frames (`queued`): a worker that is that far ahead waits, and memory stays
bounded whatever the length of the film.

What a worker sends is what the writers write: a PNG folder's frames are
encoded by the workers (the same bytes the parent would make), a movie's come
converted to the encoder's yuv420p planes (the same conversion the parent
would make), in memory shared with the parent where the workers are forked
(runtime/handover.py) and else through the pipe, the state dump as its JSON
lines. So the parent does what only it can: run the program once and
feed the writers and the encoder in order.
"""

from __future__ import annotations

import io
import json
import os
import queue
import signal
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np

from . import handover
from .errors import MopError

if TYPE_CHECKING:
    from collections.abc import Iterable

    from .opcodes import Instruction

RUN = 8  # frames a worker draws in a row: long enough to amortise a queue's hand-overs

# A PNG folder's frames are small (35 KB for the hand at 480×360), so a worker
# may queue more of them than a run: with one run, a worker a run ahead of the
# writer waited for it, and a worker kept off its core for longer than a run's
# work (60 ms) stopped the other (docs/performance.md). At most PNG_AHEAD
# frames a worker, and no more than PNG_AHEAD_BYTES of their pixels, which a
# PNG of them does not exceed by more than its few bytes a row.
PNG_AHEAD = 8 * RUN
PNG_AHEAD_BYTES = 32 << 20

# `--jobs auto` (the default) draws a film in `mopc` itself below this many
# pixels drawn (frames × pixels a frame): about 100 frames at 480×360, 8 at
# 1920×1080. Below it, starting workers costs about what they save
# (docs/performance.md, "Several cores and a cluster"), and the many short
# runs of a test suite or a quick look start no process.
AUTO_WORK = 1 << 24


def queued(picture: str | None, pixels: int, ids: bool = False, written: bool = False) -> int:
    """How many frames of `pixels` a worker may have drawn that the parent
    has not taken yet: a run, or for a PNG folder up to PNG_AHEAD frames
    whose pixels (unless the workers write them, `Job.written`) and id
    buffers (4 bytes a pixel) fit in PNG_AHEAD_BYTES. A movie's planes come
    through slots of shared memory, one for each frame the queue holds
    (runtime/handover.py): those stay at a run."""
    if picture != "png" or pixels <= 0:
        return RUN
    held = (0 if written else 3) + (4 if ids else 0)  # bytes a pixel, at most, in the queue
    return PNG_AHEAD if not held else max(RUN, min(PNG_AHEAD, PNG_AHEAD_BYTES // (held * pixels)))


def cores() -> int:
    """The cores this process may run on (`--jobs auto`)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


@dataclass(frozen=True)
class Job:
    """What every worker is given once: the program and what to make of each
    frame. A forked worker inherits the compiled `program` itself; encoding
    it as bytecode first was 0.08–0.15 s of the minute film, before any
    worker could start. A spawned worker, or a cluster's, is sent `bytecode`."""

    bytecode: bytes | None
    path: str  # the program's path: LOAD and READ names are relative to its folder
    overrides: dict
    shading: str | None
    first: int | None
    last: int | None
    picture: str | None  # "png": encoded PNG bytes; "yuv": a movie's planes; "rgb": pixels; None: no picture
    ids: bool
    dump: bool
    workers: int = 1
    run: int = RUN
    skip: frozenset = frozenset()  # frames a resumed render has already (runtime/resume.py)
    limits: str = "error"  # what the VM does at an axis's range (runtime/limits.py), as in mopc
    queue: int = RUN  # frames a worker may have drawn that the parent has not taken (`queued`)
    # A PNG folder's frames, written by the workers themselves into its
    # staging folder (folder, prefix, suffix): mopc then neither takes their
    # bytes through a pipe nor writes them, 0.4 of its 1.05 CPU seconds
    # while the minute film was drawn. None: the frames are sent to mopc.
    written: tuple[str, str, str] | None = None
    program: Iterable[Instruction] | None = field(default=None, compare=False, repr=False)  # inherited instructions

    def instructions(self):
        """The program to run: the one inherited, else the bytecode's."""
        from .bytecode import decode

        if self.program is not None:
            return self.program
        assert self.bytecode is not None, "a job has its program or its bytecode"
        return decode(self.bytecode, self.path)

    def sendable(self) -> Job:
        """The job as it is sent to a process that does not inherit it: with
        bytecode, without the program object."""
        if self.bytecode is not None:
            return replace(self, program=None)
        from .bytecode import encode

        assert self.program is not None, "a job has its program or its bytecode"
        return replace(self, bytecode=encode(self.program), program=None)

    def wanted(self, number: int) -> bool:
        return ((self.first is None or number >= self.first) and (self.last is None or number <= self.last)
                and number not in self.skip)

    def owner(self, number: int) -> int:
        """The worker that draws frame `number`."""
        return ((number - 1) // self.run) % self.workers


@dataclass
class Drawn:
    """One frame as a worker hands it over."""

    number: int
    width: int
    height: int
    picture: bytes | np.ndarray | None = None
    ids: bytes | None = None
    state: str | None = None  # the state dump's line
    seconds: dict = field(default_factory=dict)


def draw(frame, renderer, job: Job, slot=None) -> Drawn:
    """Everything `job` wants of one frame. `slot(shape)` lends the shared
    memory to convert a movie's frame into (runtime/handover.py), or None."""
    from time import perf_counter

    from .picture import render

    s = frame.settings
    drawn = Drawn(frame.number, s.width, s.height)
    t0 = perf_counter()
    if job.dump:
        drawn.state = json.dumps(frame.to_json(), separators=(",", ":")) + "\n"
    _ = frame.pose
    t1 = perf_counter()
    if job.picture is not None or job.ids:
        rgb, ids = render(frame, renderer, shading=job.shading, ids=job.ids)
        t2 = perf_counter()
        if job.picture == "png":
            drawn.picture = png_bytes(rgb)
        elif job.picture == "yuv":
            from .raster import yuv420p, yuv420p_shape

            lent = slot(yuv420p_shape(s.height, s.width)) if slot is not None else None
            if lent is None:
                drawn.picture = yuv420p(rgb)
            else:
                drawn.picture, planes = lent
                yuv420p(rgb, out=planes)
        elif job.picture == "rgb":
            drawn.picture = rgb
        if job.ids:
            assert ids is not None, "render gives the id buffer it was asked for"
            drawn.ids = npy_bytes(ids)
    else:
        t2 = perf_counter()
    t3 = perf_counter()
    drawn.seconds = {"posing": t1 - t0, "rendering": t2 - t1, "encoding": t3 - t2}
    return drawn


def png_bytes(rgb: np.ndarray) -> bytes:
    """A frame as the PNG folder writes it (runtime/sinks.py PngFrames)."""
    from PIL import Image

    out = io.BytesIO()
    Image.fromarray(rgb).save(out, format="PNG", compress_level=3)
    return out.getvalue()


def npy_bytes(ids: np.ndarray) -> bytes:
    """An id buffer as `--ids` writes it (runtime/sinks.py IdFrames)."""
    out = io.BytesIO()
    np.save(out, ids.astype(np.int32, copy=False))
    return out.getvalue()


class _Share:
    """A worker's sink: draws the frames it owns and passes them on."""

    def __init__(self, job: Job, index: int, put, slot=None):
        from .raster import Renderer

        self.job, self.index, self.put, self.slot = job, index, put, slot
        self.renderer = Renderer()

    def frame(self, frame) -> None:
        if self.job.wanted(frame.number) and self.job.owner(frame.number) == self.index:
            drawn = draw(frame, self.renderer, self.job, self.slot)
            if self.job.written is not None and isinstance(drawn.picture, bytes):
                from time import perf_counter

                from .sinks import frame_path

                t0 = perf_counter()
                folder, prefix, suffix = self.job.written
                # Not atomic: a run that fails or is stopped drops the whole staging folder.
                frame_path(Path(folder), prefix, drawn.number, suffix).write_bytes(drawn.picture)
                drawn.picture = None
                drawn.seconds["encoding"] += perf_counter() - t0
            self.put(("frame", drawn))


def run_share(job: Job, index: int, put, slot=None) -> None:
    """Run the program in a VM of this process, drawing worker `index`'s share."""
    from .vm import VM

    vm = VM(sink=_Share(job, index, put, slot), teletype=lambda line: None, overrides=job.overrides,
            limits=job.limits)
    vm.run_program(job.instructions(), job.path)


def helper_signals() -> None:
    """Signals in a process that `mopc` started to help it. Ctrl-C reaches
    every process of the terminal: the parent alone decides what it means
    (it stops its helpers). The other stopping signals end a helper at once:
    it has nothing of its own to clean up, and a forked one would otherwise
    have mopc's handlers, which raise where the parent's outputs are."""
    from .atomic import STOP_SIGNALS

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for name in STOP_SIGNALS:
        sig = getattr(signal, name, None)
        if sig is not None and callable(signal.getsignal(sig)):
            signal.signal(sig, signal.SIG_DFL)
    if hasattr(signal, "pthread_sigmask"):  # held by the parent while it started its helpers
        signal.pthread_sigmask(signal.SIG_UNBLOCK, HELD)


def _work(job: Job, index: int, frames, shared=None) -> None:
    """A worker process."""
    helper_signals()
    parent = os.getppid()

    def waiting() -> None:
        if os.getppid() != parent:  # the parent is gone: nobody will take it
            os._exit(1)

    def put(item) -> None:
        while True:
            try:
                frames.put(item, timeout=1.0)
                return
            except queue.Full:
                waiting()

    slot = None if shared is None else (lambda shape: shared.lend(shape, waiting))
    try:
        run_share(job, index, put, slot)
        put(("done", None))
    except BaseException as err:  # the parent raises it, when (and if) it reaches the frame
        put(("error", _portable(err)))


def _portable(err: BaseException) -> BaseException:
    import pickle

    try:
        pickle.loads(pickle.dumps(err))
        return err
    except Exception:
        return MopError(f"a render worker failed: {type(err).__name__}: {err}")


# The stopping signals the parent holds while it starts the workers.
HELD = ({signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGQUIT}
         if hasattr(signal, "SIGHUP") else set())


def start_method() -> str:
    """How worker processes are made. Forked, on Linux, while the parent has
    no thread but its own: a forked worker has the parent's imports, and the
    bodies it parsed, so it starts in milliseconds where a spawned one
    imports everything again and parses every body anew (about a second for
    the hand, much more for large bodies; docs/performance.md). `mopc run`
    starts its workers before any thread of its own (the progress bar's, the
    encoder's); with one already running, a fork could copy a lock that
    thread holds, so then, and on other systems, workers are spawned."""
    import multiprocessing
    import sys
    import threading

    if (sys.platform.startswith("linux") and threading.active_count() == 1
            and "fork" in multiprocessing.get_all_start_methods()):
        return "fork"
    return "spawn"


class Workers:
    """N worker processes and their queues, as a context manager: leaving it,
    however, stops every worker."""

    def __init__(self, job: Job):
        self.job = job
        self.queues: list = []
        self.procs: list = []
        self.shared: list = []  # each forked worker's SharedPlanes, for a movie

    def __enter__(self) -> Workers:
        # The stopping signals wait while the workers start, so that none is
        # raised inside the imports and start-up of multiprocessing, code not
        # written to be interrupted. They are taken as soon as all have
        # started, and leaving (see __exit__) stops every worker started by then.
        held = HELD
        before = signal.pthread_sigmask(signal.SIG_BLOCK, held) if held and hasattr(signal, "pthread_sigmask") else None
        try:
            import multiprocessing

            fork = start_method() == "fork"
            ctx = multiprocessing.get_context("fork") if fork else multiprocessing.get_context("spawn")
            self.queues = [ctx.Queue(maxsize=self.job.queue) for _ in range(self.job.workers)]
            if fork and self.job.picture == "yuv" and handover.available():
                # A slot more than the queue holds: the one the encoder is reading.
                self.shared = [handover.SharedPlanes(ctx, self.job.queue + 1) for _ in self.queues]
            given = self.job if fork else self.job.sendable()
            for k, q in enumerate(self.queues):
                p = ctx.Process(target=_work, args=(given, k, q, self.shared[k] if self.shared else None),
                                daemon=True, name=f"mopc-worker-{k}")
                p.start()
                self.procs.append(p)
        except BaseException:
            self.__exit__(None, None, None)
            raise
        finally:
            if before is not None:
                signal.pthread_sigmask(signal.SIG_SETMASK, before)
        return self

    def __exit__(self, *exc) -> Literal[False]:
        for p in self.procs:
            if p.is_alive():
                p.terminate()
        for p in self.procs:
            p.join(timeout=5)
            if p.is_alive():
                p.kill()
                p.join()
        for q in self.queues:
            q.cancel_join_thread()
            q.close()
        for shared in self.shared:
            shared.close()
        return False

    def take(self, number: int) -> Drawn:
        """Frame `number`, from the worker that draws it (waiting for it)."""
        k = self.job.owner(number)
        while True:
            try:
                kind, item = self.queues[k].get(timeout=0.5)
                break
            except queue.Empty:
                if not self.procs[k].is_alive():
                    raise MopError(f"render worker {k + 1} stopped (exit status {self.procs[k].exitcode}) "
                                   f"before drawing frame {number}") from None
        if kind == "error":
            raise item
        if kind != "frame" or item.number != number:
            raise MopError(f"render worker {k + 1} sent frame "
                           f"{getattr(item, 'number', None)} where frame {number} was due")
        if isinstance(item.picture, handover.InSlot):
            item.picture = self.shared[k].take(item.picture)
        return item


class Gather:
    """The parent's sink under `--jobs`: each frame its VM displays is taken,
    drawn, from a worker (`take`) and handed to the writers in order. It
    counts and times as `Pictures` does, the workers' seconds added up."""

    def __init__(self, take, writer=None, ids=None, dump=None, progress=None):
        self.take, self.writer, self.ids, self.dump, self.progress = take, writer, ids, dump, progress
        self.count = 0  # frames drawn
        self.seconds = {"posing": 0.0, "rendering": 0.0, "encoding": 0.0}

    def frame(self, frame) -> None:
        from time import perf_counter

        drawn = self.take(frame.number)
        check = getattr(self.writer, "check_size", None)
        if check is not None:
            check(drawn.number, drawn.width, drawn.height)
        t0 = perf_counter()
        if self.dump is not None:
            self.dump.add_line(drawn.state)
        if self.writer is not None:
            if isinstance(drawn.picture, bytes):
                self.writer.add_encoded(drawn.number, drawn.picture)
            elif drawn.picture is not None and hasattr(self.writer, "add_planes"):
                self.writer.add_planes(drawn.number, drawn.picture)
            elif drawn.picture is not None:
                self.writer.add(drawn.number, drawn.picture)
        if self.ids is not None:
            self.ids.add_encoded(drawn.number, drawn.ids)
        for what, seconds in drawn.seconds.items():
            self.seconds[what] += seconds
        self.seconds["encoding"] += perf_counter() - t0
        if self.writer is not None or self.ids is not None:
            self.count += 1
            if self.progress is not None:
                self.progress.update(1)


def picture_kind(writer) -> str | None:
    """How workers hand over pictures for this writer: encoded where the
    writer only stores them (`add_encoded`), converted for a movie's encoder
    (`add_planes`), else as pixels."""
    if writer is None:
        return None
    if hasattr(writer, "add_encoded"):
        return "png"
    return "yuv" if hasattr(writer, "add_planes") else "rgb"


def job_for(instructions, path: str | os.PathLike, inherit: bool = False, **options) -> Job:
    """The job of a film. With `inherit`, its workers are to be started by
    this process (`Workers`), which encodes the program only for workers it
    cannot fork; else it is encoded now, to be sent (a cluster)."""
    from .bytecode import encode

    if inherit:
        return Job(None, os.fspath(Path(path)), program=instructions, **options)
    return Job(encode(instructions), os.fspath(Path(path)), **options)
