"""Frames to the page over one WebSocket: the page asks for frames by number,
the server answers each with the frame's box of raw RGB, the frame the page
wants now before the frames it fetches ahead.

Why a socket and not a request a frame: in Chromium a `fetch` of a frame
cost 5–9 ms before its first byte on this machine, whatever its size, while
a message each way on an open WebSocket took about half a millisecond, and a
frame of 200 KB 1.1 ms (docs/performance.md, the studio). The HTTP route
`/api/frame` stays for other clients, and for a page whose socket will not
open.

The protocol, one page to one socket:

    page → server, text:   {"id": 7, "n": 240, "shading": "WIRE", "urgent": true}
                           {"cancel": [7, 8]}     (the page no longer wants them)
    server → page, binary: a 4-byte little-endian length, that many bytes of a
                           JSON header {"id", "n", "width", "height", "box", "fill"},
                           then the box's rows of RGB (as `/api/frame` sends them)
    server → page, text:   {"id": 7, "status": 404, "error": "…"}  (no picture)

The server draws one frame at a time for a page, choosing the newest of the
urgent requests first (the frame the scrubber is on), then the oldest of the
others (the nearest frame ahead of the playhead)."""

from __future__ import annotations

import json
import struct
from collections import deque
from collections.abc import Awaitable, Callable
from dataclasses import dataclass

import anyio
from starlette.websockets import WebSocket, WebSocketDisconnect


@dataclass(frozen=True)
class Asked:
    id: int
    n: int
    shading: str | None
    urgent: bool


class Refused(Exception):
    """A frame that has no picture: its status (as `/api/frame` would answer)
    and why."""

    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status, self.message = status, message


class Requests:
    """What a page has asked for and not been sent: the urgent requests taken
    newest first, the others oldest first."""

    def __init__(self) -> None:
        self.urgent: list[Asked] = []
        self.ahead: deque[Asked] = deque()
        self._arrived = anyio.Event()

    def add(self, asked: Asked) -> None:
        (self.urgent.append if asked.urgent else self.ahead.append)(asked)
        self._arrived.set()

    def cancel(self, ids: set[int]) -> None:
        self.urgent = [a for a in self.urgent if a.id not in ids]
        self.ahead = deque(a for a in self.ahead if a.id not in ids)

    async def next(self) -> Asked:
        while not (self.urgent or self.ahead):
            self._arrived = anyio.Event()
            await self._arrived.wait()
        return self.urgent.pop() if self.urgent else self.ahead.popleft()


def parsed(text: str) -> Asked | set[int] | None:
    """A message of the page: a request, the ids it cancels, or None if it is
    neither (ignored: a page of another version of the studio)."""
    try:
        m = json.loads(text)
        if "cancel" in m:
            return {int(i) for i in m["cancel"]}
        shading = m.get("shading") or None
        return Asked(int(m["id"]), int(m["n"]), str(shading).upper() if shading else None, bool(m.get("urgent")))
    except (ValueError, TypeError, KeyError, AttributeError):
        return None


def message(asked: Asked, header: dict, rgb: bytes) -> bytes:
    """A frame as the page receives it: the header's length, the header, the pixels."""
    head = json.dumps({"id": asked.id, "n": asked.n, **header}, separators=(",", ":")).encode()
    return struct.pack("<I", len(head)) + head + rgb


async def serve(websocket: WebSocket, draw: Callable[[int, str | None], tuple[dict, bytes]]) -> None:
    """Answer one page's requests until it goes. `draw(n, shading)` gives a
    frame's header and pixels, or raises `Refused`."""
    await websocket.accept()
    requests = Requests()

    async def receive() -> None:
        while True:
            message = await websocket.receive()
            if message["type"] == "websocket.disconnect":
                return
            got = parsed(message.get("text") or "")  # bytes from the page mean nothing
            if isinstance(got, Asked):
                requests.add(got)
            elif got is not None:
                requests.cancel(got)

    async def answer() -> None:
        while True:
            asked = await requests.next()
            try:
                header, rgb = draw(asked.n, asked.shading)
            except Refused as refused:
                await websocket.send_text(json.dumps({"id": asked.id, "status": refused.status,
                                                      "error": refused.message}))
                continue
            await websocket.send_bytes(message(asked, header, rgb))

    async with anyio.create_task_group() as tg:
        async def until_gone(part: Callable[[], Awaitable[None]]) -> None:
            # The page going (or the server stopping) ends both halves.
            try:
                await part()
            except (WebSocketDisconnect, OSError):
                pass
            tg.cancel_scope.cancel()

        tg.start_soon(until_gone, answer)
        tg.start_soon(until_gone, receive)
