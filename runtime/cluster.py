"""Rendering a film on a Dask cluster: `mopc run --scheduler tcp://HOST:PORT`.

Dask's distributed scheduler hands out the work, and takes it again from a
worker that is lost: we give it tasks and never schedule anything ourselves.
A task is a run of frames, first..last. Its worker runs the program from the
start (a MOTION program runs in a small fraction of the time its frames take
to draw) and draws the frames of its run; the program goes to the workers as
bytecode, with the bytes of every file it reads (bodies, READ files), laid out
again under a folder of the worker's own, so that no worker needs our files.

A task's result is its frames, as `runtime/parallel.py` makes them, and a
task has no effect but its result (or, with a shared folder, files it writes
under temporary names and renames into place): when a worker dies, the
scheduler runs its tasks again elsewhere, and the film is still whole and the
same. `mopc` keeps a few tasks a worker in flight and takes their results in
order, so memory stays bounded; with `shared=True` the workers write the
frames of `-o DIR/` themselves, into the folder being filled, which every
worker must see at the same path (docs/cluster.md).
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import uuid
from collections import deque
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Literal

from .errors import MopError
from .parallel import RUN, Drawn, Job, draw

INSTALL = "pip install 'mop-lang[cluster]'"
ENVIRONMENT = "MOPC_SCHEDULER"  # the scheduler's address, when --scheduler is not given
IN_FLIGHT = 3  # tasks a worker: enough that none waits for the next while mopc takes a result


def client_for(address: str):
    """A Dask client of the scheduler at `address`, or why there is none."""
    try:
        from distributed import Client
    except ImportError:
        raise MopError(f"--scheduler renders on a Dask cluster, and Dask is not installed: {INSTALL}") from None
    try:
        return Client(address, timeout="10s", set_as_default=False)
    except (OSError, TimeoutError) as err:
        raise MopError(f"cannot reach the Dask scheduler at {address}: {err}") from None


@dataclass(frozen=True)
class Shipped:
    """The program and the files it reads, for a worker with none of ours."""

    job: Job
    files: dict  # the absolute path of each file the program reads → its bytes
    folder: str | None = None  # with a shared folder: where the workers write the frames

    @property
    def key(self) -> str:
        assert self.job.bytecode is not None, "a shipped job is sendable (ship)"
        return hashlib.sha256(self.job.bytecode + repr(sorted(self.files)).encode()).hexdigest()[:16]


_laid_out: dict[str, str] = {}  # in a worker: the folder each program's files are laid out in


def _lay_out(shipped: Shipped) -> str:
    """The program's path in a folder of this worker's that holds its files
    where they were (every absolute path under the folder), so that the
    program's relative LOADs and READs find them."""
    root = _laid_out.get(shipped.key)
    if root is None or not os.path.isdir(root):
        root = tempfile.mkdtemp(prefix="mopc-program-")
        for path, data in shipped.files.items():
            target = Path(root + os.path.abspath(path))
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)
        _laid_out[shipped.key] = root
    return root + os.path.abspath(shipped.job.path)


class _Enough(Exception):
    """The run's last frame is drawn: the rest of the program is not needed."""


def render_run(shipped: Shipped, first: int, last: int) -> list[Drawn]:
    """A task: frames first..last of the film (fewer at its end)."""
    from .bytecode import decode
    from .raster import Renderer
    from .vm import VM

    job, renderer, drawn = shipped.job, Renderer(), []
    path = _lay_out(shipped)

    class Run:
        def frame(self, frame) -> None:
            if frame.number > last:
                raise _Enough()
            if frame.number >= first and job.wanted(frame.number):
                one = draw(frame, renderer, job)
                if shipped.folder is not None and isinstance(one.picture, bytes):
                    _write_whole(Path(shipped.folder) / f"frame_{frame.number:04d}.png", one.picture)
                    one.picture = None
                drawn.append(one)

    vm = VM(sink=Run(), teletype=lambda line: None, overrides=job.overrides, limits=job.limits)
    try:
        assert job.bytecode is not None, "a shipped job is sendable (ship)"
        vm.run_program(decode(job.bytecode, path), path)
    except _Enough:
        pass
    return drawn


def _write_whole(target: Path, data: bytes) -> None:
    """A frame under a name no other attempt at the task uses, then renamed:
    a worker lost while writing leaves no part of a frame under its name."""
    tmp = target.with_name(f".{target.name}.{uuid.uuid4().hex}.part")
    tmp.write_bytes(data)
    os.replace(tmp, target)


def drop_partial(folder: Path) -> None:
    """What lost workers were writing when they went."""
    for p in folder.glob(".frame_*.part"):
        p.unlink(missing_ok=True)


class ClusterFrames:
    """Frames from the cluster, in order: `take(number)` as `Workers.take`.
    Use as a context manager; leaving it cancels what is still running."""

    def __init__(self, client, shipped: Shipped, frames: int):
        self.client, self.frames = client, frames
        workers = max(1, len(client.scheduler_info().get("workers", {})))
        self.size = max(RUN, min(256, -(-frames // (4 * workers)) if frames else RUN))
        self.window = IN_FLIGHT * workers
        self.shipped = client.scatter(shipped, broadcast=True)
        self.pending: deque = deque()  # (first, future), in order
        self.next_first = 1
        self.ready: dict[int, Drawn] = {}

    def __enter__(self) -> ClusterFrames:
        self._fill()
        return self

    def __exit__(self, *exc) -> Literal[False]:
        self.client.cancel([f for _, f in self.pending], force=True)
        self.pending.clear()
        return False

    def _fill(self, needed: int = 0) -> None:
        while len(self.pending) < self.window and (self.next_first <= max(self.frames, needed)):
            first, last = self.next_first, self.next_first + self.size - 1
            future = self.client.submit(render_run, self.shipped, first, last, pure=False,
                                        key=f"mopc-frames-{first}-{last}-{uuid.uuid4().hex[:8]}")
            self.pending.append((first, future))
            self.next_first = last + 1

    def take(self, number: int) -> Drawn:
        while number not in self.ready:
            self._fill(number)
            if not self.pending:
                raise MopError(f"the cluster drew no frame {number}")
            first, future = self.pending.popleft()
            try:
                for one in future.result():
                    self.ready[one.number] = one
            except MopError:
                raise
            except Exception as err:  # the scheduler gave up on the task (workers lost again and again)
                raise MopError(f"the cluster could not draw frames {first} to {first + self.size - 1}: "
                               f"{type(err).__name__}: {err}") from None
            self._fill(number)
        return self.ready.pop(number)


def ship(job: Job, inputs, folder: str | None = None) -> Shipped:
    """The job with the bytes of every file it reads."""
    files = {}
    for _, path in inputs:
        try:
            files[os.path.abspath(path)] = Path(path).read_bytes()
        except OSError:
            pass  # the run says why, at the LOAD or READ that names it
    # Absolute, so that the worker lays the program out where mopc sees it, whatever its own folder.
    return Shipped(replace(job.sendable(), workers=1, path=os.path.abspath(job.path)), files, folder)
