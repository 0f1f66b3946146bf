"""The studio's web server: the page, the frames, the action map, hot reload
and retiming, for one program, on 127.0.0.1 only.

Everything the page shows comes from a few routes:

    GET  /                the page (mop/studio/static/)
    GET  /api/film        the film: frames, size, rate, the action map's rows, the diagnostics
    GET  /api/frame?n=N   frame N as raw RGB bytes (exact pixels: no image codec in between), of the box
                          that is not background (X-Box: left top width height; X-Fill: its colour)
    WS   /api/frames      the same frames over one socket, the page's own way (mop/studio/framesocket.py)
    GET  /api/events      server-sent events: "VERSION FILM": a new version of the state, and of the last
                          good film, whose picture the page asks for before it reads the rest
    POST /api/retime      a dragged bar: {row, start, end, digest} → the period rewritten
    POST /api/undo        the last retime undone, byte for byte
    GET  /files/NAME      a file of the program's folder, or a body it loads

Safety: a request or a socket whose Host is not this server's own address,
or whose Origin is another site's, is refused (a page elsewhere cannot drive the
studio, nor reach it through a rebound DNS name). Only the program's folder
and the bodies it loads are served, and the only file ever written is the
program, when a bar is dragged (mop/studio/retime.py)."""

from __future__ import annotations

import gc
import json
import os
from contextlib import asynccontextmanager, contextmanager
from dataclasses import dataclass, field
import socket
import sys
import threading
import webbrowser
from importlib.resources import files
from pathlib import Path
from typing import Any
from collections.abc import Callable

import anyio
from anyio.streams.memory import MemoryObjectSendStream
from starlette.applications import Starlette
from starlette.middleware import Middleware
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse, PlainTextResponse, Response, StreamingResponse
from starlette.routing import Mount, Route, WebSocketRoute
from starlette.staticfiles import StaticFiles
from starlette.websockets import WebSocket, WebSocketClose

from ..compile import each_once
from ..parse import StatementCache
from ..runtime.errors import MopError, MopErrors, tally
from .actionmap import Placed, placed
from .contacts import ContactWorker
from .crop import cropped
from .film import SHADINGS, Film, compile_film
from .framesocket import Refused, serve as serve_frames
from .retime import Changed, Retimer, digest
from .watch import watch


@dataclass
class Served:
    """The newest film that a page has been served a frame of, and the event
    that the next such film sets."""

    film: int = 0
    event: anyio.Event = field(default_factory=anyio.Event)


STATIC = Path(str(files("mop.studio").joinpath("static")))  # installed as files, never zipped
# How long the map and the contact test of a new film wait for a page to ask
# for its first picture (seconds): enough for a page that is open.
FIRST_PICTURE_WAIT = 0.25
# Every so many compiles, what they froze is given back to the cycle
# collector, once the new film's picture and map are out (see `_uncollected`).
THAW_EVERY = 20


class Studio:
    """One program's film, kept up to date with its files."""

    def __init__(self, path: Path, fps: float = 24.0):
        self.path = path
        self.fps = fps
        self.retimer = Retimer(path)
        self.version = 0  # grows with every new film or new diagnostics
        self.film: Film | None = None  # the last good film
        self.rows: list[dict] = []  # the action map's rows, as the page reads them
        self.every: dict[int, Placed] = {}
        self.diagnostics: list[MopError] = []
        self.digest = ""  # of the program's bytes the last compile read
        self.inputs: list[Path] = [path]
        self.checking = False  # whether the film's objects are being tested against each other
        self.film_version = 0  # the version of the last good film: frames drawn before it are stale
        self.placed_digest = ""  # of the program's bytes the map's rows were made from: what a drag rewrites
        self.compiles = 0  # the compiles so far: a contact test's answer is for the newest only
        self._unplaced: tuple[Film, str] | None = None  # a new film whose map is not made yet, and its digest
        self._untested: tuple | None = None  # a new film whose contacts are not being looked for yet
        self._before: Film | None = None  # the last good film before the newest, until the newest has all its looks
        self._compile_lock = threading.Lock()
        self._parsed = StatementCache()  # used under the compile's lock only
        self.contacts = ContactWorker()
        self.reload()
        self.place()
        self.test_contacts()

    def close(self) -> None:
        """End the contact worker's process."""
        self.contacts.close()

    # -- compiling

    def reload(self) -> bool:
        """Compile the program as it is on disk now; False if nothing changed.
        A program with errors keeps the last good film and shows its errors.
        A new film is shown before its map is made (`place`) and before its
        objects are tested against each other (in the contact worker)."""
        with self._compile_lock:
            try:
                data = self.retimer.read()
            except MopError as err:
                self.diagnostics = [err]
                self.compiles += 1
                self.version += 1
                return True
            bodies = [(p, _stamp(p)) for p in self.inputs[1:]]
            key = digest(data) + repr(bodies)
            if key == getattr(self, "_key", None):
                return False
            self._key = key
            try:
                text = data.decode("utf-8").removeprefix("\ufeff")
            except UnicodeDecodeError:
                text = None  # compile_film reports it at its line and column
            with _uncollected():
                film, compiled, diagnostics = compile_film(self.path, text, self._parsed)
            self.digest = digest(data)
            self.diagnostics = diagnostics
            if compiled is not None and compiled.definitions is not None:
                self.inputs = [self.path, *dict.fromkeys(Path(p) for p, _ in compiled.definitions.loads)]
            self.compiles += 1
            self.version += 1
            if film is not None:
                self._before, self.film = self.film, film
                self.film_version = self.version
                self._unplaced = (film, self.digest)
                self.checking = True
                self._untested = (self.compiles, compiled, film.text)
            return True

    def test_contacts(self) -> None:
        """Start the test of the newest film's objects against each other,
        if it has not been started: after its first picture is served (the
        test's process would take a core from the page and the server)."""
        with self._compile_lock:
            untested, self._untested = self._untested, None
        if untested is not None:
            threading.Thread(target=self._find_contacts, args=untested, daemon=True).start()

    def place(self) -> bool:
        """Make the action map of the newest film, if it has none yet; False
        if there was nothing to make. Outside the compile's lock: a save
        meanwhile makes a newer film, and then this map is not kept."""
        with self._compile_lock:
            unplaced, self._unplaced = self._unplaced, None
        if unplaced is None:
            return False
        film, made_from = unplaced
        try:
            film.take_looks()  # those after its first picture's frame
        except MopError as err:
            return self._unshown(film, err)
        with _uncollected():
            _, rows, every = placed(film.compiled)
        with self._compile_lock:
            if film is not self.film:
                return False
            self._before = None
            self.rows, self.every, self.placed_digest = rows, every, made_from
            self.version += 1
            return True

    def _unshown(self, film: Film, err: MopError) -> bool:
        """A new film with a frame that cannot be taken (found after its first
        picture was shown): its error joins the diagnostics, and the film
        before it is the last good film again, as if this one had not compiled."""
        with self._compile_lock:
            if film is not self.film:
                return False
            self.diagnostics = each_once([*self.diagnostics, err])
            self.film, self._before = self._before, None
            self.compiles += 1  # its contact test, if it has begun, is not wanted
            self.checking = False
            self._untested = None
            self.version += 1
            self.film_version = self.version
            return True

    def settle(self) -> None:
        """Now and then, between saves, the cycles that the frozen films made
        are collected: one full collection, while nothing waits for it."""
        if self.compiles % THAW_EVERY == 0:
            gc.unfreeze()
            gc.collect()

    def _find_contacts(self, compiles: int, compiled, text: str) -> None:
        """The film's objects tested against each other, after its first
        picture is shown, in the contact worker's process; what is found
        joins the diagnostics of the compile that made the film."""
        # No answer: a newer film's test took the worker (and the count of
        # compiles below tells), or the worker went, and this test ends empty.
        found, errors = self.contacts.find(self.path, text) or ([], [])
        with self._compile_lock:
            if compiles != self.compiles:
                return
            self.checking = False
            self.version += 1  # the page learns that the check is done, with or without findings
            if errors:
                self.diagnostics = each_once([*self.diagnostics, *errors])
                compiled.conflicts.extend(found)
        if self.notify is not None:
            self.notify()

    notify: Callable[[], None] | None = None  # set by the app: wakes the event streams from any thread

    # -- what the page reads

    def report(self) -> str:
        """The diagnostics as `mopc check` prints them, with its count."""
        lines = [MopErrors(self.diagnostics).format()] if self.diagnostics else []
        lines.append(f"{self.path}: {tally(self.diagnostics)}")
        return "\n".join(lines)

    def state(self) -> dict:
        film = self.film
        errors = [e for e in self.diagnostics if e.severity == "error"]
        return {
            "version": self.version,
            "film_version": self.film_version,
            "file": os.fspath(self.path),
            "name": self.path.name,
            "digest": self.digest,
            "ok": not errors,
            "report": self.report(),
            "diagnostics": [{"severity": e.severity, "message": e.message, "file": e.span.file if e.span else None,
                             "line": e.span.line if e.span else None, "col": e.span.col if e.span else None}
                            for e in self.diagnostics],
            "fps": self.fps,
            "frames": film.frames if film else 0,
            "width": film.width if film else 0,
            "height": film.height if film else 0,
            "conflicts": [{"first": c.first, "last": c.last, "severity": c.severity, "summary": c.summary}
                          for c in (film.compiled.conflicts if film else [])],
            "rows": self.rows,
            "can_undo": bool(self.retimer.undo),
            "checking": self.checking,
        }


@contextmanager
def _uncollected():
    """The cycle collector held off while a film or its map is made, and what
    was made frozen after (`gc.freeze`): full collections during a save
    walked every object of the film before, 30–90 ms, and fell on the
    compile or on the next frame asked for. A film's trees and tables leave
    few cycles; the rest is freed as usual when a newer film replaces it."""
    with _holding:
        if _held[0] == 0:
            _held.append(gc.isenabled())
            gc.disable()
        _held[0] += 1
    try:
        yield
    finally:
        with _holding:
            _held[0] -= 1
            if _held[0] == 0 and _held.pop():  # the last of a compile and a map made at once
                gc.freeze()
                gc.enable()


_holding = threading.Lock()
_held: list = [0]  # how many hold the collector off, then whether it was on before the first


def _stamp(path: Path):
    try:
        st = os.stat(path)
        return st.st_mtime_ns, st.st_size, st.st_ino
    except OSError:
        return None


# ---------------------------------------------------------------- the app


def _allowed_hosts(port: int) -> set[str]:
    return {f"127.0.0.1:{port}", f"localhost:{port}"}


class SameOrigin:
    """Refuses a request that another site could have made: a Host that is
    not this server's (DNS rebinding), or an Origin that is not this page's.
    A request that changes something must say its Origin."""

    def __init__(self, app, port: int):
        self.app, self.port = app, port

    async def __call__(self, scope, receive, send):
        if scope["type"] in ("http", "websocket"):
            headers = {k.decode("latin-1"): v.decode("latin-1") for k, v in scope["headers"]}
            hosts = _allowed_hosts(self.port)
            origin = headers.get("origin")
            refused = None
            if headers.get("host") not in hosts:
                refused = "this server answers only at its own address"
            elif origin is not None and origin.removeprefix("http://") not in hosts:
                refused = f"requests from {origin} are refused"
            elif scope["type"] == "websocket" and origin is None:
                refused = "the frames' socket is the studio page's"  # every browser says a socket's Origin
            elif scope["type"] == "http" and scope["method"] not in ("GET", "HEAD") and origin is None:
                refused = "a change must come from the studio's page"
            if refused and scope["type"] == "websocket":
                await WebSocketClose(code=1008, reason=refused)(scope, receive, send)  # a 403 to the handshake
                return
            if refused:
                await PlainTextResponse(refused, status_code=403)(scope, receive, send)
                return
        await self.app(scope, receive, send)


def make_app(studio: Studio, port: int) -> Starlette:
    listeners: set[MemoryObjectSendStream[str]] = set()
    stop = anyio.Event()
    loop_token: dict[str, Any] = {}

    def announce() -> str:
        """What an event says: the version, and the version of the last good
        film, whose picture the page asks for before it reads the rest."""
        return f"{studio.version} {studio.film_version}"

    def notify() -> None:
        """Wake every event stream; callable from any thread."""
        def wake():
            for s in list(listeners):
                try:
                    s.send_nowait(announce())
                except (anyio.WouldBlock, anyio.BrokenResourceError, anyio.ClosedResourceError):
                    pass
        token = loop_token.get("token")
        if token is None:
            return
        if threading.get_ident() == loop_token["thread"]:
            wake()
        else:
            anyio.from_thread.run_sync(wake, token=token)

    studio.notify = notify

    served = Served()

    async def first_picture(film_version: int) -> None:
        """Until a page has been served a frame of this film, or a moment has
        passed (no page asks): the map and the contact test wait for it, since
        on a thread beside the frame's request they held it up 5–15 ms."""
        if listeners and served.film < film_version:
            with anyio.move_on_after(FIRST_PICTURE_WAIT):
                while served.film < film_version:
                    await served.event.wait()

    async def reload_now() -> None:
        if await anyio.to_thread.run_sync(studio.reload):
            notify()  # the new picture first, alone; then its map and its contact test
            await first_picture(studio.film_version)
            studio.test_contacts()
            if await anyio.to_thread.run_sync(studio.place):
                notify()
            await anyio.to_thread.run_sync(studio.settle)

    async def changed(paths: set[str]) -> None:
        await reload_now()

    @asynccontextmanager
    async def lifespan(app):
        loop_token["token"] = anyio.lowlevel.current_token()
        loop_token["thread"] = threading.get_ident()
        async with anyio.create_task_group() as tg:
            tg.start_soon(watch, lambda: list(studio.inputs), changed, stop)
            yield
            stop.set()
            for s in list(listeners):  # the event streams end, or the shutdown would wait for the pages to go
                s.close()
            tg.cancel_scope.cancel()

    async def page(request: Request):
        return Response(STATIC.joinpath("index.html").read_bytes(), media_type="text/html",
                        headers={"Cache-Control": "no-store"})

    async def film(request: Request):
        return JSONResponse(studio.state(), headers={"Cache-Control": "no-store"})

    def drawn(n: int, shading: str | None) -> tuple[dict, bytes]:
        """Frame n of the last good film: what the page is told of it, and the
        box of its pixels that is not background (mop/studio/crop.py)."""
        current = studio.film
        if shading is not None and shading not in SHADINGS:
            raise Refused(400, f"shading is one of {', '.join(SHADINGS)}")
        if current is None:
            raise Refused(404, "the program has no film yet: see its errors")
        if not 1 <= n <= current.frames:
            raise Refused(404, f"frame {n} is not in the film (1 to {current.frames})")
        try:
            rgb = current.picture(n, shading)
        except MopError as err:
            raise Refused(422, err.format()) from None
        h, w = rgb.shape[:2]
        box = cropped(rgb)
        if studio.film is current and served.film < studio.film_version:
            served.film = studio.film_version
            served.event.set()
            served.event = anyio.Event()
        return {"width": w, "height": h, "box": [box.left, box.top, box.width, box.height],
                "fill": list(box.fill)}, box.rgb

    async def frame(request: Request):
        try:
            n = int(request.query_params.get("n", "1"))
        except ValueError:
            return PlainTextResponse("n is a frame number", status_code=400)
        try:
            header, rgb = drawn(n, request.query_params.get("shading", "").upper() or None)
        except Refused as refused:
            return PlainTextResponse(refused.message, status_code=refused.status)
        headers = {"X-Width": str(header["width"]), "X-Height": str(header["height"]), "X-Frame": str(n),
                   "Cache-Control": "no-store", "X-Box": " ".join(map(str, header["box"])),
                   "X-Fill": " ".join(map(str, header["fill"]))}
        return Response(rgb, media_type="application/octet-stream", headers=headers)

    async def frames(websocket: WebSocket):
        await serve_frames(websocket, drawn)

    async def events(request: Request):
        send, receive = anyio.create_memory_object_stream[str](16)
        listeners.add(send)

        async def stream():
            try:
                yield f"event: film\ndata: {announce()}\n\n"
                while True:
                    with anyio.move_on_after(15) as waited:
                        try:
                            version = await receive.receive()
                        except anyio.EndOfStream:
                            return  # the server is stopping
                        yield f"event: film\ndata: {version}\n\n"
                    if waited.cancelled_caught:
                        yield ": still here\n\n"  # keeps the connection open through idle proxies
            finally:
                listeners.discard(send)

        return StreamingResponse(stream(), media_type="text/event-stream", headers={"Cache-Control": "no-store"})

    async def retime(request: Request):
        try:
            body = await request.json()
            row = studio.every[int(body["row"])]
            start, end, seen = int(body["start"]), int(body["end"]), str(body["digest"])
        except (ValueError, KeyError, TypeError, json.JSONDecodeError):
            return JSONResponse({"error": "a retime names a row, its new start and end, and the file's digest"},
                                status_code=400)
        period = row.item.period
        if row.fixed is not None or period is None:
            return JSONResponse({"error": f"this bar cannot be dragged: {row.fixed}"}, status_code=400)
        if seen != studio.placed_digest:
            # The map is of another version of the file (the last good one,
            # or one whose map is being made): its places are not this text's.
            try:
                on_disk = digest(await anyio.to_thread.run_sync(studio.retimer.read))
            except MopError as err:
                return JSONResponse({"error": err.message}, status_code=400)
            since = "the page read it" if on_disk != seen else "its map was made"
            await reload_now()
            return JSONResponse({"error": f"'{os.fspath(studio.path)}' has changed since {since}; nothing was written",
                                 "changed": True}, status_code=409)
        return await _write(lambda: studio.retimer.retime(seen, period, start, end))

    async def undo(request: Request):
        try:
            seen = str((await request.json())["digest"])
        except (ValueError, KeyError, TypeError, json.JSONDecodeError):
            return JSONResponse({"error": "an undo names the file's digest"}, status_code=400)
        return await _write(lambda: studio.retimer.undo_last(seen))

    async def _write(change):
        try:
            data = await anyio.to_thread.run_sync(change)
        except Changed as err:
            await reload_now()
            return JSONResponse({"error": err.message, "changed": True}, status_code=409)
        except MopError as err:
            return JSONResponse({"error": err.message}, status_code=400)
        await reload_now()  # at once, not when the watcher sees the write
        return JSONResponse({"digest": digest(data), "version": studio.version})

    async def source_file(request: Request):
        name = request.path_params["name"]
        target = os.path.realpath(studio.path.parent / name)
        folder = os.path.realpath(studio.path.parent)
        loaded = {os.path.realpath(p) for p in studio.inputs}
        if not (target in loaded or os.path.dirname(target) == folder) or not os.path.isfile(target):
            return PlainTextResponse("only the program's folder and the bodies it loads are served", status_code=404)
        return FileResponse(target, media_type="text/plain; charset=utf-8", headers={"Cache-Control": "no-store"})

    routes = [
        Route("/", page),
        Route("/api/film", film),
        Route("/api/frame", frame),
        Route("/api/events", events),
        WebSocketRoute("/api/frames", frames),
        Route("/api/retime", retime, methods=["POST"]),
        Route("/api/undo", undo, methods=["POST"]),
        Route("/files/{name:path}", source_file),
        Mount("/static", app=StaticFiles(directory=STATIC)),
    ]
    return Starlette(routes=routes, lifespan=lifespan, middleware=[Middleware(SameOrigin, port=port)])


def listen(port: int) -> socket.socket:
    """A socket on 127.0.0.1 (never another interface); port 0: a free one."""
    # Named as TCP, so that asyncio sets TCP_NODELAY on every connection it
    # accepts (it checks the protocol number, which is 0 unless given): with
    # Nagle's algorithm on, the last small piece of a response waited for the
    # browser's delayed acknowledgement, 40 ms (docs/performance.md, the studio).
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM, socket.IPPROTO_TCP)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    try:
        sock.bind(("127.0.0.1", port))
    except OSError as err:
        sock.close()
        raise MopError(f"cannot listen on 127.0.0.1:{port}: {err.strerror or err}") from None
    sock.listen(64)
    return sock


def serve(path: Path, port: int = 0, fps: float = 24.0, browser: bool = True) -> int:
    import uvicorn

    studio = Studio(path, fps)
    # The compile runs on a thread beside the event loop: a shorter switch
    # between threads keeps a frame asked for meanwhile from waiting 5 ms
    # for each turn at the interpreter.
    sys.setswitchinterval(min(sys.getswitchinterval(), 0.0005))
    try:
        sock = listen(port)
        port = sock.getsockname()[1]
        address = f"http://127.0.0.1:{port}/"
        print(f"studio: {address}  ({path}; Ctrl-C stops it)", flush=True)
        if studio.film is None:
            print(studio.report(), file=sys.stderr, flush=True)
        if browser:
            threading.Thread(target=webbrowser.open, args=(address,), daemon=True).start()
        # Frames are raw pixels: compressing each message (permessage-deflate,
        # zlib's default level) would cost more than sending it.
        config = uvicorn.Config(make_app(studio, port), log_level="warning", lifespan="on",
                                timeout_graceful_shutdown=3, ws_per_message_deflate=False)
        uvicorn.Server(config).run(sockets=[sock])
    finally:
        studio.close()
    return 0
