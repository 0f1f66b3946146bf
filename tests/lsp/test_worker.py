"""The language server's worker (mop/lsp/worker.py): an analysis that never
ends gives way to its fallback at the time limit, and one whose document
changed is stopped for the newer text, even when it never asks whether to
stop (the interruption raised in its thread). Nothing is timed: each test
waits for the futures the server waits for."""

from __future__ import annotations

import asyncio

import pytest

from mop.lsp.worker import Worker

pytestmark = pytest.mark.asyncio


def spin(stop):
    """A job that never asks `stop` and never ends by itself."""
    n = 0
    while True:
        n += 1


async def test_an_endless_analysis_gives_way_to_its_fallback_at_the_time_limit():
    worker = Worker(asyncio.get_running_loop(), time_limit=0.2)
    try:
        assert await asyncio.wait_for(worker.submit("a.mop", "x", spin, lambda: "syntax only"), 120) == "syntax only"
        # and the worker goes on with the next
        assert await asyncio.wait_for(worker.submit("a.mop", "y", lambda stop: "full", lambda: None), 120) == "full"
    finally:
        worker.close()


async def test_an_analysis_of_an_older_text_is_stopped_for_the_newer():
    worker = Worker(asyncio.get_running_loop(), time_limit=3600)
    try:
        started = asyncio.Event()
        loop = asyncio.get_running_loop()

        def endless(stop):
            loop.call_soon_threadsafe(started.set)
            spin(stop)

        old = worker.submit("b.mop", "old", endless, lambda: "fallback")
        await asyncio.wait_for(started.wait(), 120)
        new = worker.submit("b.mop", "new", lambda stop: "new", lambda: None)
        assert await asyncio.wait_for(old, 120) is None  # stopped: no result, no fallback
        assert await asyncio.wait_for(new, 120) == "new"
    finally:
        worker.close()


async def test_a_text_replaced_while_it_waits_is_never_analysed():
    worker = Worker(asyncio.get_running_loop(), time_limit=3600)
    made = []
    try:
        gate = asyncio.Event()
        loop = asyncio.get_running_loop()

        def first(stop):  # holds the worker until the other texts are in
            while not gate.is_set() and not stop():
                pass
            made.append("first")
            return "first"

        a = worker.submit("c.mop", "1", first, lambda: None)
        waiting = [worker.submit("d.mop", str(i), lambda stop, i=i: made.append(i) or i, lambda: None)
                   for i in range(5)]
        loop.call_soon(gate.set)
        assert await asyncio.wait_for(a, 120) == "first"
        results = [await asyncio.wait_for(f, 120) for f in waiting]
        assert results == [None, None, None, None, 4] and made == ["first", 4]
    finally:
        worker.close()
