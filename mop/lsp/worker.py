"""The language server's analyses, made off its event loop: one thread does
them, one at a time, for the newest text of each document only.

An analysis of a large program takes the compiler seconds, and an editor
sends a change at every keystroke. Made on the event loop, each change would
hold up every answer, and a burst of keystrokes would queue a burst of
analyses of texts nobody looks at any more. So a change only hands its text
to the worker; the event loop goes on reading messages and answering those
it can; and the worker analyses the newest text it was given:

* a text handed in while an older one of the same document waits replaces
  it, so a burst of keystrokes costs one analysis;
* an analysis whose text has changed meanwhile is stopped — between the
  parse's units and between the compiler's stages (`stop`), and, for a stage
  that does not ask, by an exception raised in the worker's thread
  (`Interrupted`);
* an analysis that runs longer than its time limit is stopped the same way,
  and its document gets what `fallback` makes instead (its syntax alone), so
  that no program can keep the server busy without end.

Each job's result comes back on the event loop, as the result of its future:
None for a job that was stopped or replaced by a newer text."""

from __future__ import annotations

import asyncio
import ctypes
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..runtime.contacts import Stopped


class Interrupted(BaseException):
    """Raised inside the worker's thread to stop an analysis that does not
    ask `stop` (a BaseException, so that no `except Exception` in the
    compiler swallows it)."""


@dataclass(eq=False)
class Job:
    """One analysis to make: `make(stop)` gives the result; `fallback()` what
    to give instead if it runs past the time limit."""

    key: str
    text: str
    make: Callable[[Callable[[], bool]], Any]
    fallback: Callable[[], Any]
    future: asyncio.Future
    stopped: threading.Event = field(default_factory=threading.Event)
    too_slow: bool = False
    raised: bool = False
    timer: asyncio.TimerHandle | None = None

    def stop_asked(self) -> bool:
        return self.stopped.is_set()


def _raise_in(thread_id: int, exc: type[BaseException] | None) -> None:
    """Raise `exc` in another thread at its next Python instruction (None:
    take back one raised there and not yet delivered)."""
    ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(thread_id),
                                               ctypes.py_object(exc) if exc is not None else None)


class Worker:
    """The thread that makes the analyses, and the queue of what it is to make."""

    def __init__(self, loop: asyncio.AbstractEventLoop, time_limit: float):
        self.loop = loop
        self.time_limit = time_limit
        self._lock = threading.Lock()
        self._wake = threading.Condition(self._lock)
        self._waiting: dict[str, Job] = {}  # by key: at most one a document, the newest
        self._current: Job | None = None
        self._closed = False
        self._thread = threading.Thread(target=self._run, name="mop-analysis", daemon=True)
        self._thread.start()

    def submit(self, key: str, text: str, make, fallback) -> asyncio.Future:
        """Analyse `text` of document `key`, instead of any older text of it."""
        job = Job(key, text, make, fallback, self.loop.create_future())
        with self._lock:
            older = self._waiting.pop(key, None)
            if older is not None:
                older.future.set_result(None)
            self._waiting[key] = job
            self._wake.notify()
        self.stop(key)  # the one being made, if it is of this document
        return job.future

    def stop(self, key: str, keep: Job | None = None) -> None:
        """Stop the analysis of document `key` being made, unless it is `keep`."""
        with self._lock:
            job = self._current
            if job is not None and job.key == key and job is not keep:
                job.stopped.set()
                self._interrupt(job)

    def close(self) -> None:
        with self._lock:
            self._closed = True
            waiting = list(self._waiting.values())
            self._waiting.clear()
            if self._current is not None:
                self._current.stopped.set()
                self._interrupt(self._current)
            self._wake.notify()
        for job in waiting:
            if not job.future.done():
                job.future.set_result(None)

    def _interrupt(self, job: Job) -> None:
        """Raise `Interrupted` in the worker, once a job, while it makes that
        job (the caller holds the lock)."""
        ident = self._thread.ident
        if self._current is job and not job.raised and ident is not None:
            job.raised = True
            _raise_in(ident, Interrupted)

    def _too_slow(self, job: Job) -> None:
        with self._lock:
            if self._current is job:
                job.too_slow = True
                job.stopped.set()
                self._interrupt(job)

    # -- in the worker's thread

    def _run(self) -> None:
        while True:
            try:
                job = self._next()
                if job is None:
                    return
                self.loop.call_soon_threadsafe(self._deliver, job, *self._make(job))
            except Interrupted:  # cannot happen between jobs; said here so that it can never end the thread
                continue
            except RuntimeError:  # the event loop is closed: the server is going
                return

    def _next(self) -> Job | None:
        with self._lock:
            while not self._waiting and not self._closed:
                self._wake.wait()
            if self._closed:
                return None
            return self._waiting.pop(next(iter(self._waiting)))

    def _make(self, job: Job) -> tuple[str, Any]:
        """What became of a job: ("done", result), ("stopped", None) or ("failed", error).
        No `Interrupted` raised for the job can come after this returns."""
        self.loop.call_soon_threadsafe(self._arm, job)
        outcome: tuple[str, Any] = ("stopped", None)
        try:
            try:
                with self._lock:  # from here on (and not before) an interruption may come
                    self._current = job
                if job.stop_asked():
                    raise Stopped()
                outcome = ("done", job.make(job.stop_asked))
            finally:
                self._finish(job)
        except (Interrupted, Stopped):
            self._finish(job)
        except Exception as err:  # a bug, said by the server; never the end of the worker
            outcome = ("failed", err)
        if outcome[0] == "stopped" and job.too_slow:
            try:
                outcome = ("done", job.fallback())
            except Exception as err:
                outcome = ("failed", err)
        return outcome

    def _finish(self, job: Job) -> None:
        with self._lock:
            if self._current is job:
                self._current = None
                if job.raised:  # raised, maybe not yet delivered: taken back, so that it cannot hit the next job
                    _raise_in(threading.get_ident(), None)

    # -- on the event loop

    def _arm(self, job: Job) -> None:
        if job.future.done():
            return
        job.timer = self.loop.call_later(self.time_limit, self._too_slow, job)

    def _deliver(self, job: Job, status: str, value: Any) -> None:
        if job.timer is not None:
            job.timer.cancel()
        if job.future.done():
            return
        if status == "failed":
            job.future.set_exception(value)
        else:
            job.future.set_result(value)
