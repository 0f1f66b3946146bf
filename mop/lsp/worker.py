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
None for a job that was stopped or replaced by a newer text.

Python's cycle collector is held off while a job runs, and what the job
made is then frozen (`gc.freeze`): the analyses of a large program hold a
million objects, and each full collection walked them all — a pause of a
second, which fell on whatever came next (a keystroke's diagnostics, a
hover), and a fifth of the time of a large program's parse. The syntax
trees and tables hold no cycles, so what they leave is freed as usual when
the next analysis replaces them; the few cycles a job leaves are collected
once every `THAW_EVERY` jobs, when the frozen objects are given back to the
collector (docs/performance.md)."""

from __future__ import annotations

import asyncio
import ctypes
import gc
import sys
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..runtime.contacts import Stopped


# Jobs between two thaws of the frozen objects: the cycles that jobs leave are
# collected then (one pause of a full collection, a second on a large program).
THAW_EVERY = 200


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
    in_make: bool = False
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
        self._jobs_made = 0
        # The event loop and pygls's reader hand a message to each other several
        # times; each time, a busy worker keeps Python's lock up to the switch
        # interval (5 ms unless told), which made a hover wait 0.4 s. A shorter
        # one costs nothing while the other threads wait for nothing.
        sys.setswitchinterval(min(sys.getswitchinterval(), 0.0005))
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

    def stop(self, key: str) -> None:
        """Stop the analysis of document `key` being made, if one is."""
        job = self._current
        if job is not None and job.key == key:
            job.stopped.set()
            self._interrupt(job)

    def close(self) -> None:
        with self._lock:
            self._closed = True
            waiting = list(self._waiting.values())
            self._waiting.clear()
            self._wake.notify()
        if self._current is not None:
            self._current.stopped.set()
            self._interrupt(self._current)
        for job in waiting:
            if not job.future.done():
                job.future.set_result(None)

    def _interrupt(self, job: Job) -> None:
        """Raise `Interrupted` in the worker, once a job, while it is inside
        that job's `make`. Called on the event loop: the test and the raise
        run under Python's lock as one step (`pythonapi` keeps it), so the
        worker cannot leave `make` in between, and it takes no lock of its
        own where the exception could land (a lock taken there and never
        given back would stop the server)."""
        ident = self._thread.ident
        if job.in_make and not job.raised and ident is not None:
            job.raised = True
            _raise_in(ident, Interrupted)

    def _too_slow(self, job: Job) -> None:
        if job.in_make:
            job.too_slow = True
            job.stopped.set()
            self._interrupt(job)

    # -- in the worker's thread

    def _run(self) -> None:
        while True:
            job = self._next()
            if job is None:
                return
            collecting = gc.isenabled()
            gc.disable()
            try:
                outcome = self._make(job)
            except Interrupted:  # the job's one interruption, come late, in the handling of its end
                self._current = None
                outcome = ("stopped", None)
            finally:
                if collecting:
                    self._settle_memory()
                    gc.enable()
            try:
                self.loop.call_soon_threadsafe(self._deliver, job, *outcome)
            except RuntimeError:  # the event loop is closed: the server is going
                return

    def _settle_memory(self) -> None:
        """After a job: what it made is frozen, and now and then thawed."""
        self._jobs_made += 1
        if self._jobs_made % THAW_EVERY == 0:
            gc.unfreeze()
        else:
            gc.freeze()

    def _next(self) -> Job | None:
        with self._lock:
            while not self._waiting and not self._closed:
                self._wake.wait()
            if self._closed:
                return None
            job = self._waiting.pop(next(iter(self._waiting)))
            self._current = job
            return job

    def _make(self, job: Job) -> tuple[str, Any]:
        """What became of a job: ("done", result), ("stopped", None) or
        ("failed", error). No `Interrupted` can come after this returns."""
        self.loop.call_soon_threadsafe(self._arm, job)
        outcome: tuple[str, Any] = ("stopped", None)
        try:
            try:
                job.in_make = True  # from here on an interruption may come
                if not job.stop_asked():
                    outcome = ("done", job.make(job.stop_asked))
            finally:
                job.in_make = False  # and from here on no new one
        except (Interrupted, Stopped):
            outcome = ("stopped", None)
        except Exception as err:  # a bug, said by the server; never the end of the worker
            outcome = ("failed", err)
        self._settle(job)
        if outcome[0] == "stopped" and job.too_slow:
            try:
                outcome = ("done", job.fallback())
            except Exception as err:
                outcome = ("failed", err)
        return outcome

    def _settle(self, job: Job) -> None:
        """Take back an interruption raised for the job and not yet delivered;
        one delivered while this runs is the job's one: nothing can follow it."""
        self._current = None
        if job.raised:
            try:
                _raise_in(threading.get_ident(), None)
            except Interrupted:
                pass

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
