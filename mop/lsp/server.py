"""The MOP language server (pygls): protocol glue only. Every answer comes
from `analysis.py` (and the modules it names); this module turns protocol
positions into the compiler's places and the answers into LSP types, keeps
one analysis per open document, and publishes diagnostics — a program's own,
and those of the bodies it loads under the body file's URI.

It speaks on standard input and output, or over a connection it makes to
an editor that listens (`mopc lsp --socket=PORT`, `--pipe=NAME`).

Each handler stands alone: an exception in one is logged to the client
(window/logMessage) and becomes the error answer of that request, and the
server goes on answering the next.

Analyses are made off the event loop (`worker.py`), for the newest text of
each document only: a change hands its text to the worker and returns, so
the server goes on reading messages while a large program is analysed, and
a burst of keystrokes costs one analysis. The diagnostics are published
when the analysis of the current text is ready. A request waits for that
analysis, except a hover or a completion on a line that the edits left as
it was: these are answered at once from the analysis before (`ready_for`),
the line found where the edits moved it. A document past the sizes of
`sizes.py` is analysed for its syntax alone, and the user is told so once,
in a message.

A program's diagnostics come in two rounds. The first answers the edit; the
second adds the objects that pass into each other
(`Analysis.contact_check`), which takes longer: it starts in a thread when
the typing has stopped for `SECOND_ROUND_AFTER` seconds, is stopped if the
text changes meanwhile, and publishes the program's diagnostics again."""

from __future__ import annotations

import asyncio
import functools
import socket
import traceback
from collections.abc import Sequence
from pathlib import Path

from lsprotocol import types
from pygls.exceptions import JsonRpcException, JsonRpcInternalError
from pygls.lsp.server import LanguageServer
from pygls.uris import from_fs_path, to_fs_path

from .. import __version__
from ..runtime.contacts import Stopped
from ..runtime.errors import MopError, Span
from ..runtime.source import read_bytes
from .analysis import Analysis, analyse
from .bodies import BodyAnalysis, analyse_body
from .document import Memos
from .fixes import Fix, direct_fix
from .incremental import Parser
from .navigation import RenameError
from .outline import Symbol
from .positions import Lines, moved_line
from .sizes import ANALYSIS_SECONDS, too_slow
from .tokens import TOKEN_MODIFIERS, TOKEN_TYPES
from .worker import Worker

_REQUEST_FAILED = -32803  # LSP's RequestFailed

_COMPLETION_KIND = {
    "keyword": types.CompletionItemKind.Keyword, "routine": types.CompletionItemKind.Function,
    "rate": types.CompletionItemKind.EnumMember, "global": types.CompletionItemKind.Variable,
    "param": types.CompletionItemKind.Variable, "constant": types.CompletionItemKind.Constant,
    "function": types.CompletionItemKind.Function, "object": types.CompletionItemKind.Class,
    "position": types.CompletionItemKind.EnumMember, "shape": types.CompletionItemKind.EnumMember,
    "axis": types.CompletionItemKind.Value,
    "file": types.CompletionItemKind.File, "mode": types.CompletionItemKind.EnumMember,
}
_SYMBOL_KIND = {
    "routine": types.SymbolKind.Function, "statement": types.SymbolKind.Event,
    "group": types.SymbolKind.Namespace, "rate": types.SymbolKind.EnumMember,
    "global": types.SymbolKind.Variable, "object": types.SymbolKind.Class, "axis": types.SymbolKind.Property,
    "shape": types.SymbolKind.Property,
}


# Seconds without an edit before the second round of diagnostics starts.
SECOND_ROUND_AFTER = 0.3


class MopLanguageServer(LanguageServer):
    def __init__(self) -> None:
        super().__init__("mop-lsp", __version__, text_document_sync_kind=types.TextDocumentSyncKind.Full)
        self.parsers: dict[str, Parser] = {}
        self.memos: dict[str, Memos] = {}  # like the parsers: one a document, for its worker's analyses
        self.analyses: dict[str, tuple[str, Analysis | BodyAnalysis]] = {}
        # body URI → program URI → the diagnostics that program's LOAD found in it
        self.body_reports: dict[str, dict[str, list[types.Diagnostic]]] = {}
        # URI → (range, message) of a published diagnostic → its quick fixes, for
        # a client that does not send a diagnostic's data back with codeAction
        self.fixes: dict[str, dict[tuple, list[dict]]] = {}
        self.second_rounds: dict[str, asyncio.Task] = {}  # URI → its second round, waiting or running
        self.worker: Worker | None = None  # made with the event loop, at the first document
        self.pending: dict[str, tuple[str, asyncio.Future]] = {}  # URI → the text being analysed, its future
        self.told: set[str] = set()  # documents the user was told are only partly analysed
        self.early: dict[str, Analysis] = {}  # URI → the analysis whose diagnostics went out before it was done
        self.tabled: dict[str, asyncio.Event] = {}  # URI → set when an analysis of it has its table of names

    # -- documents

    def log(self, message: str, kind: types.MessageType = types.MessageType.Error) -> None:
        self.window_log_message(types.LogMessageParams(type=kind, message=message))

    def cached(self, uri: str) -> Analysis | BodyAnalysis | None:
        """The analysis of the document's current text, if it is ready."""
        cached = self.analyses.get(uri)
        doc = self.workspace.text_documents.get(uri)
        if cached is not None and doc is not None and cached[0] == doc.source:
            return cached[1]
        return None

    def analyse_later(self, uri: str) -> asyncio.Future | None:
        """Hand the document's current text to the worker, unless it is
        analysed or being analysed already; when its analysis is ready, it
        is published. The future of that analysis (None: it is ready)."""
        doc = self.workspace.text_documents.get(uri)
        if doc is None or self.cached(uri) is not None:
            return None
        text = doc.source
        pending = self.pending.get(uri)
        if pending is not None and pending[0] == text:
            return pending[1]
        if self.worker is None:
            self.worker = Worker(asyncio.get_running_loop(), ANALYSIS_SECONDS)
        make, fallback = self._jobs(uri, text, doc.language_id)
        future = self.worker.submit(uri, text, make, fallback)
        self.pending[uri] = (text, future)
        future.add_done_callback(lambda f: self._analysed(uri, text, f))
        return future

    def _jobs(self, uri: str, text: str, language_id: str | None):
        """What the worker runs for a text: the analysis, and what stands
        for it when it takes too long."""
        path = to_fs_path(uri) or uri
        encoding = self.encoding
        if is_body(uri, language_id):
            return (lambda stop: analyse_body(text, path, encoding),
                    lambda: BodyAnalysis(text, path, [too_slow(path, body=True)], [], encoding))
        base = Path(path).parent if to_fs_path(uri) else Path.cwd()
        parser = self.parsers.setdefault(uri, Parser())  # used by the worker's thread alone
        memos = self.memos.setdefault(uri, Memos())
        loop = asyncio.get_running_loop()

        def so_far(a: Analysis) -> None:
            # Of the lines parsed so far: published, and with its table of names made, answering about them.
            _ = a.table
            loop.call_soon_threadsafe(self._diagnosed, uri, text, a)
            loop.call_soon_threadsafe(self._tabled, uri)

        def make(stop) -> Analysis:
            a = analyse(text, path, base, parser, encoding, stop, progress=so_far, memos=memos)
            # The diagnostics need nothing more: published now, before the rest is worked out.
            loop.call_soon_threadsafe(self._diagnosed, uri, text, a)
            _ = a.table
            loop.call_soon_threadsafe(self._tabled, uri)  # it answers hovers and completions from now on
            return a.warm()

        return make, lambda: analyse(text, path, base, parser, encoding, full=False, progress=so_far,
                                     memos=memos).warm()

    def _diagnosed(self, uri: str, text: str, a: Analysis) -> None:
        """An analysis whose diagnostics are ready, the rest of it not yet."""
        pending = self.pending.get(uri)
        doc = self.workspace.text_documents.get(uri)
        if pending is None or pending[0] != text or doc is None or doc.source != text:
            return
        self.early[uri] = a
        if a.reading is None:  # of the whole text: what it leaves out is known
            self.tell_partial(uri, a)
        self.publish(uri, second_round=True, a=a)

    def _tabled(self, uri: str) -> None:
        """An analysis of the document has its table of names: the requests
        waiting for one that can answer about their line look again."""
        event = self.tabled.pop(uri, None)
        if event is not None:
            event.set()

    def _analysed(self, uri: str, text: str, future: asyncio.Future) -> None:
        if self.pending.get(uri, (None, None))[1] is not future:
            return  # replaced by a newer text, or forgotten (closed, or its bodies saved since)
        self.pending.pop(uri, None)
        if future.cancelled() or uri not in self.workspace.text_documents:
            return
        err = future.exception()
        if err is not None:
            self.log(f"the analysis of {uri} failed: {err!r}")
            return
        result = future.result()
        if result is None:  # stopped: a newer text is on its way
            return
        if isinstance(result, Analysis) and result.internal_error:
            self.log(f"the compiler failed on {uri}: {result.internal_error}")
        self.analyses[uri] = (text, result)
        self.tell_partial(uri, result)
        if self.cached(uri) is result:
            early = self.early.pop(uri, None)
            if early is not None and early is result:  # its diagnostics are out: the second round follows
                self.start_second_round(uri, early)
            else:
                self.publish(uri)

    async def current(self, uri: str) -> Analysis | BodyAnalysis | None:
        """The analysis of the document's current text, once it is ready
        (None if the document is closed meanwhile). Only an open document
        is analysed: the server knows no other's text."""
        if uri not in self.workspace.text_documents:
            raise LookupError(f"{uri} is not open")
        while uri in self.workspace.text_documents:
            found = self.cached(uri)
            if found is not None:
                return found
            future = self.analyse_later(uri)
            if future is not None:
                await asyncio.shield(future)
            # Awaiting a future that is already done does not yield: give the
            # loop a turn, so that its done-callback (which stores the
            # analysis) runs before the next look; without it this loop spins
            # for ever holding the event loop.
            await asyncio.sleep(0)
        return None

    async def ready_for(self, uri: str, line0: int) -> tuple[Analysis | BodyAnalysis | None, int]:
        """An analysis that can answer about a line now, and how many lines
        the edits since it moved that line down: the current one (0), or —
        while it is being made — the one before, if the edits since left
        this line as it was (`positions.moved_line`)."""
        while True:
            found = self.cached(uri)
            doc = self.workspace.text_documents.get(uri)
            if found is not None or doc is None:
                return (found if found is not None else await self.current(uri)), 0
            new = doc.source.split("\n")
            # The newest first: one whose diagnostics are out (once its table of names is made; while the
            # program is still parsed, about the lines it has), then the last whole one.
            for before in (self.early.get(uri), self.analyses.get(uri, (None, None))[1]):
                if before is None:
                    continue
                moved = moved_line(before.lines.lines, new, line0)
                if moved is None or isinstance(before, Analysis) and not (
                        before.has_table and before.knows(line0 - moved + 1)):
                    continue
                return before, moved
            # None can answer yet: wait for the analysis of this text, or for one to get its table of names.
            future = self.analyse_later(uri)
            if future is not None:
                tabled = asyncio.ensure_future(self.tabled.setdefault(uri, asyncio.Event()).wait())
                try:
                    await asyncio.wait([asyncio.shield(future), tabled], return_when=asyncio.FIRST_COMPLETED)
                finally:
                    tabled.cancel()
            await asyncio.sleep(0)  # the done-callbacks run before the next look (see `current`)

    def tell_partial(self, uri: str, a: Analysis | BodyAnalysis) -> None:
        """Say once, in a message, that a document is only partly analysed."""
        partial = getattr(a, "partial", None)
        if partial is None:
            self.told.discard(uri)
        elif uri not in self.told:
            self.told.add(uri)
            name = Path(to_fs_path(uri) or uri).name
            self.window_show_message(types.ShowMessageParams(
                type=types.MessageType.Warning,
                message=f"MOP: {name} is only checked for syntax in the editor: {partial} "
                        f"(docs/limits.md); `mopc check {name}` checks it all."))

    @property
    def encoding(self) -> str:
        """The position encoding agreed with the client."""
        encoding = self.workspace.position_encoding
        return str(getattr(encoding, "value", encoding) or "utf-16")

    def lines_of(self, file: str, a: Analysis | BodyAnalysis) -> Lines:
        if file == a.file:
            return a.lines
        uri = uri_of(file)
        doc = self.workspace.text_documents.get(uri)
        if doc is not None:
            return Lines(doc.source, self.encoding)
        try:  # the checked opener: a FIFO or a device named by a diagnostic must not hang the server
            return Lines(read_bytes(file, "file").decode("utf-8", errors="replace"), self.encoding)
        except MopError:
            return Lines("", self.encoding)

    def publish(self, uri: str, second_round: bool = False, a: Analysis | BodyAnalysis | None = None) -> None:
        """The diagnostics of a document whose analysis is ready (when it is
        not, they are published as soon as it is), or of analysis `a`."""
        doc = self.workspace.get_text_document(uri)
        a = a or self.cached(uri)
        if a is None:
            self.analyse_later(uri)
            return
        if isinstance(a, BodyAnalysis):
            self.publish_body(uri)
            return
        if not second_round:
            self.start_second_round(uri, a)
        found = a.diagnostics()
        own = [diagnostic(e, a.lines, a.quick_fixes(e)) for e in found.pop(a.file, [])]
        self.send_diagnostics(uri, doc.version, own)
        if a.reading is not None:
            return  # the LOADs may be in the lines still to read: what the bodies have stays until they are
        bodies = {}
        for f, errs in found.items():
            lines = self.lines_of(f, a)
            bodies[uri_of(f)] = [diagnostic(e, lines, [x for x in (direct_fix(e, lines),) if x]) for e in errs]
        for body_uri in set(bodies) | {b for b, by in self.body_reports.items() if uri in by}:
            reports = self.body_reports.setdefault(body_uri, {})
            if body_uri in bodies:
                reports[uri] = bodies[body_uri]
            else:
                reports.pop(uri, None)
            self.publish_body(body_uri)

    def start_second_round(self, uri: str, a: Analysis) -> None:
        """After the first round: the second, once the typing stops."""
        waiting = self.second_rounds.pop(uri, None)
        if waiting is not None:
            waiting.cancel()
        try:
            loop = asyncio.get_running_loop()
        except RuntimeError:  # not serving (a test that calls the server's methods)
            return
        self.second_rounds[uri] = loop.create_task(self._second_round(uri, a))

    async def _second_round(self, uri: str, a: Analysis) -> None:
        await asyncio.sleep(SECOND_ROUND_AFTER)
        current = lambda: self.analyses.get(uri, (None, None))[1] is a
        try:
            check = a.contact_check()  # here, where the scene lives; the thread only reads what it made
            if check is None or not current():
                return
            found = await asyncio.get_running_loop().run_in_executor(None, check.run, lambda: not current())
        except Stopped:
            return
        except Exception as err:  # a bug in the check: said, never fatal to the editor
            self.log(f"the conflict check failed on {uri}: {err!r}\n{traceback.format_exc()}")
            return
        if (found or check.skipped) and current() and uri in self.workspace.text_documents:
            a.contacts, a.contacts_skipped = found, check.skipped
            self.publish(uri, second_round=True)

    def publish_body(self, uri: str) -> None:
        """A body's diagnostics: its own when it is open (its text may be
        newer than the disk's), else what the programs that load it found."""
        if uri in self.workspace.text_documents and is_body(uri, self.workspace.get_text_document(uri).language_id):
            doc = self.workspace.get_text_document(uri)
            a = self.cached(uri)
            if a is None:
                self.analyse_later(uri)
                return
            assert isinstance(a, BodyAnalysis), "an open body's text is analysed as a body"
            diagnostics = [diagnostic(e, a.lines, [x for x in (direct_fix(e, a.lines),) if x]) for e in a.errors]
            version = doc.version
        else:
            seen, diagnostics = set(), []
            for found in self.body_reports.get(uri, {}).values():
                for d in found:
                    key = (d.range.start.line, d.range.start.character, d.message)
                    if key not in seen:
                        seen.add(key)
                        diagnostics.append(d)
            version = None
        self.send_diagnostics(uri, version, diagnostics)

    def send_diagnostics(self, uri: str, version: int | None, diagnostics: list[types.Diagnostic]) -> None:
        self.fixes[uri] = {_key(d): d.data["fixes"] for d in diagnostics if d.data}
        self.text_document_publish_diagnostics(
            types.PublishDiagnosticsParams(uri=uri, version=version, diagnostics=diagnostics))

    def forget(self, uri: str) -> None:
        waiting = self.second_rounds.pop(uri, None)
        if waiting is not None:
            waiting.cancel()
        self.pending.pop(uri, None)
        self.early.pop(uri, None)
        self._tabled(uri)
        self.told.discard(uri)
        if self.worker is not None:
            self.worker.stop(uri)
        self.analyses.pop(uri, None)
        self.parsers.pop(uri, None)
        self.memos.pop(uri, None)
        self.fixes.pop(uri, None)
        for body_uri, by in list(self.body_reports.items()):
            if by.pop(uri, None) is not None:
                self.publish_body(body_uri)
        self.text_document_publish_diagnostics(types.PublishDiagnosticsParams(uri=uri, diagnostics=[]))


def is_body(uri: str, language_id: str | None = None) -> bool:
    return language_id == "mop-body" or uri.endswith(".body")


def uri_of(file: str) -> str:
    try:
        return from_fs_path(str(Path(file).resolve())) or file
    except (OSError, ValueError):
        return file


_SEVERITY = {"error": types.DiagnosticSeverity.Error, "warning": types.DiagnosticSeverity.Warning}


def diagnostic(e: MopError, lines: Lines, fixes: Sequence[Fix] = ()) -> types.Diagnostic:
    """An error as the protocol has it; the edits of its quick fixes, if it
    has any, ride in its data, which the client sends back with codeAction."""
    data = {"fixes": [{"title": f.title, "range": _range_json(lsp_range(f.span, lines)), "newText": f.new_text}
                      for f in fixes]} if fixes else None
    return types.Diagnostic(range=lsp_range(e.span, lines), message=e.message,
                            severity=_SEVERITY[e.severity], source="mop", data=data)


def _range_json(r: types.Range) -> dict:
    return {"start": {"line": r.start.line, "character": r.start.character},
            "end": {"line": r.end.line, "character": r.end.character}}


def _range_of(j: dict) -> types.Range:
    return types.Range(start=types.Position(line=j["start"]["line"], character=j["start"]["character"]),
                       end=types.Position(line=j["end"]["line"], character=j["end"]["character"]))


def _key(d: types.Diagnostic) -> tuple:
    r = d.range
    return (r.start.line, r.start.character, r.end.line, r.end.character, d.message)


def lsp_range(span: Span | None, lines: Lines) -> types.Range:
    (l0, c0), (l1, c1) = lines.range(span)
    return types.Range(start=types.Position(line=l0, character=c0), end=types.Position(line=l1, character=c1))


server = MopLanguageServer()


def guarded(request: bool = True):
    """Keep a handler's failure to itself: logged, and for a request the
    error answer of that request only."""
    def wrap(fn):
        def failed(ls: MopLanguageServer, err: Exception):
            ls.log(f"{fn.__name__} failed: {err!r}\n{traceback.format_exc()}")
            if request:
                raise JsonRpcInternalError(message=f"{fn.__name__} failed: {err}") from None

        if asyncio.iscoroutinefunction(fn):
            @functools.wraps(fn)
            async def waiting_handler(ls: MopLanguageServer, params):
                try:
                    return await fn(ls, params)
                except JsonRpcException:
                    raise
                except Exception as err:
                    failed(ls, err)
                    return None
            return waiting_handler

        @functools.wraps(fn)
        def handler(ls: MopLanguageServer, params):
            try:
                return fn(ls, params)
            except JsonRpcException:
                raise
            except Exception as err:
                failed(ls, err)
                return None
        return handler
    return wrap


def _place(a: Analysis | BodyAnalysis, position: types.Position) -> tuple[int, int]:
    return a.lines.from_lsp(position.line, position.character)


async def _program(ls: MopLanguageServer, uri: str) -> Analysis | None:
    """The program's analysis of its current text, to answer from."""
    a = await ls.current(uri)
    return a if isinstance(a, Analysis) else None


async def _program_at(ls: MopLanguageServer, uri: str, position: types.Position
                      ) -> tuple[Analysis | None, int, int, int]:
    """For a question about one place: an analysis that can answer about it
    now, the place in that analysis's text (line, column), and how many lines
    the edits since moved it down (the answer's places move back by as many)."""
    a, moved = await ls.ready_for(uri, position.line)
    if not isinstance(a, Analysis):
        return None, 0, 0, 0
    line, col = a.lines.from_lsp(position.line - moved, position.character)
    return a, line, col, moved


# ---------------------------------------------------------------- documents

@server.feature(types.TEXT_DOCUMENT_DID_OPEN)
@guarded(request=False)
def did_open(ls: MopLanguageServer, params: types.DidOpenTextDocumentParams):
    ls.publish(params.text_document.uri)


@server.feature(types.TEXT_DOCUMENT_DID_CHANGE)
@guarded(request=False)
def did_change(ls: MopLanguageServer, params: types.DidChangeTextDocumentParams):
    ls.publish(params.text_document.uri)


@server.feature(types.TEXT_DOCUMENT_DID_SAVE)
@guarded(request=False)
def did_save(ls: MopLanguageServer, params: types.DidSaveTextDocumentParams):
    uri = params.text_document.uri
    if is_body(uri):
        # The programs read their bodies from disk: what changed there changes them.
        for other, (_, a) in list(ls.analyses.items()):
            if isinstance(a, Analysis) and other in ls.workspace.text_documents:
                ls.analyses.pop(other, None)
                ls.pending.pop(other, None)
                ls.publish(other)


@server.feature(types.TEXT_DOCUMENT_DID_CLOSE)
@guarded(request=False)
def did_close(ls: MopLanguageServer, params: types.DidCloseTextDocumentParams):
    ls.forget(params.text_document.uri)


# ---------------------------------------------------------------- requests

@server.feature(types.TEXT_DOCUMENT_HOVER)
@guarded()
async def hover(ls: MopLanguageServer, params: types.HoverParams):
    a, line, col, moved = await _program_at(ls, params.text_document.uri, params.position)
    if a is None:
        return None
    text = a.hover(line, col)
    if text is None:
        return None
    r = a.ref_at(line, col)
    if r is None:
        return types.Hover(contents=types.MarkupContent(kind=types.MarkupKind.Markdown, value=text))
    at = lsp_range(r.span, a.lines)
    return types.Hover(contents=types.MarkupContent(kind=types.MarkupKind.Markdown, value=text),
                       range=types.Range(start=types.Position(line=at.start.line + moved, character=at.start.character),
                                         end=types.Position(line=at.end.line + moved, character=at.end.character)))


@server.feature(types.TEXT_DOCUMENT_COMPLETION, types.CompletionOptions(trigger_characters=['"', ","]))
@guarded()
async def completion(ls: MopLanguageServer, params: types.CompletionParams):
    a, line, col, _ = await _program_at(ls, params.text_document.uri, params.position)
    if a is None:
        return None
    items = [types.CompletionItem(label=c.label, kind=_COMPLETION_KIND.get(c.kind), detail=c.detail or None,
                                  documentation=c.documentation or None, sort_text=f"{c.sort}{c.label}")
             for c in a.completion(line, col)]
    return types.CompletionList(is_incomplete=False, items=items)


def _locations(ls: MopLanguageServer, a: Analysis, found) -> list[types.Location]:
    return [types.Location(uri=uri_of(loc.file), range=lsp_range(loc.span, ls.lines_of(loc.file, a)))
            for loc in found]


@server.feature(types.TEXT_DOCUMENT_DEFINITION)
@guarded()
async def definition(ls: MopLanguageServer, params: types.DefinitionParams):
    a = await _program(ls, params.text_document.uri)
    if a is None:
        return None
    return _locations(ls, a, a.definition(*_place(a, params.position))) or None


@server.feature(types.TEXT_DOCUMENT_REFERENCES)
@guarded()
async def references(ls: MopLanguageServer, params: types.ReferenceParams):
    a = await _program(ls, params.text_document.uri)
    if a is None:
        return None
    found = a.references(*_place(a, params.position), include_declaration=params.context.include_declaration)
    return _locations(ls, a, found) or None


@server.feature(types.TEXT_DOCUMENT_PREPARE_RENAME)
@guarded()
async def prepare_rename(ls: MopLanguageServer, params: types.PrepareRenameParams):
    a = await _program(ls, params.text_document.uri)
    if a is None:
        return None
    r = a.prepare_rename(*_place(a, params.position))
    return lsp_range(r.span, a.lines) if r is not None else None


@server.feature(types.TEXT_DOCUMENT_RENAME)
@guarded()
async def rename(ls: MopLanguageServer, params: types.RenameParams):
    a = await _program(ls, params.text_document.uri)
    if a is None:
        return None
    try:
        edits = a.rename(*_place(a, params.position), params.new_name)
    except RenameError as err:
        raise JsonRpcException(message=str(err), code=_REQUEST_FAILED) from None
    changes = {}
    for file, found in edits.items():
        uri = params.text_document.uri if file == a.file else uri_of(file)
        lines = ls.lines_of(file, a)
        changes[uri] = [types.TextEdit(range=lsp_range(span, lines), new_text=text) for span, text in found]
    return types.WorkspaceEdit(changes=changes)


def _document_symbol(s: Symbol, lines: Lines) -> types.DocumentSymbol:
    return types.DocumentSymbol(name=s.name, kind=_SYMBOL_KIND[s.kind], range=lsp_range(s.span, lines),
                                selection_range=lsp_range(s.selection, lines), detail=s.detail or None,
                                children=[_document_symbol(c, lines) for c in s.children])


@server.feature(types.TEXT_DOCUMENT_DOCUMENT_SYMBOL)
@guarded()
async def document_symbol(ls: MopLanguageServer, params: types.DocumentSymbolParams):
    a = await ls.current(params.text_document.uri)
    if a is None:
        return None
    return [_document_symbol(s, a.lines) for s in a.symbols()]


@server.feature(types.TEXT_DOCUMENT_SEMANTIC_TOKENS_FULL,
                types.SemanticTokensLegend(token_types=list(TOKEN_TYPES), token_modifiers=list(TOKEN_MODIFIERS)))
@guarded()
async def semantic_tokens(ls: MopLanguageServer, params: types.SemanticTokensParams):
    a = await _program(ls, params.text_document.uri)
    return types.SemanticTokens(data=a.encoded_semantic_tokens() if a is not None else [])


@server.feature(types.TEXT_DOCUMENT_INLAY_HINT)
@guarded()
async def inlay_hint(ls: MopLanguageServer, params: types.InlayHintParams):
    a = await _program(ls, params.text_document.uri)
    if a is None:
        return None
    first = params.range.start.line + 1
    last = params.range.end.line + 1
    out = []
    for h in a.inlay_hints(first, last):
        l0, c0 = a.lines.to_lsp(h.line, h.col)
        parameter = h.kind == "parameter"
        out.append(types.InlayHint(position=types.Position(line=l0, character=c0), label=h.label,
                                   kind=types.InlayHintKind.Parameter if parameter else None,
                                   padding_right=parameter, padding_left=not parameter))
    return out


@server.feature(types.TEXT_DOCUMENT_CODE_ACTION,
                types.CodeActionOptions(code_action_kinds=[types.CodeActionKind.QuickFix]))
@guarded()
def code_action(ls: MopLanguageServer, params: types.CodeActionParams):
    """A quick fix for each "did you mean" diagnostic in the range."""
    quick = types.CodeActionKind.QuickFix.value
    only = [str(getattr(k, "value", k)) for k in params.context.only or ()]
    if only and not any(quick == k or quick.startswith(k + ".") for k in only):
        return []
    uri = params.text_document.uri
    actions = []
    for d in params.context.diagnostics:
        data = d.data if isinstance(d.data, dict) else {}
        fixes = data.get("fixes") or ls.fixes.get(uri, {}).get(_key(d), [])
        for fix in fixes:
            actions.append(types.CodeAction(
                title=fix["title"], kind=types.CodeActionKind.QuickFix, diagnostics=[d], is_preferred=len(fixes) == 1,
                edit=types.WorkspaceEdit(changes={uri: [types.TextEdit(range=_range_of(fix["range"]),
                                                                       new_text=fix["newText"])]})))
    return actions


@server.feature(types.TEXT_DOCUMENT_FOLDING_RANGE)
@guarded()
async def folding_range(ls: MopLanguageServer, params: types.FoldingRangeParams):
    """BEGIN … END groups and runs of comments; a body's objects and their
    POINTS and POLYGONS."""
    a = await ls.current(params.text_document.uri)
    if a is None:
        return None
    return [types.FoldingRange(start_line=f.first - 1, end_line=f.last - 1,
                               kind=types.FoldingRangeKind.Comment if f.kind == "comment" else None)
            for f in a.folding_ranges()]


@server.feature(types.TEXT_DOCUMENT_DOCUMENT_LINK)
@guarded()
async def document_link(ls: MopLanguageServer, params: types.DocumentLinkParams):
    """The path of each LOAD, a link to the body file."""
    a = await _program(ls, params.text_document.uri)
    if a is None:
        return None
    return [types.DocumentLink(range=lsp_range(span, a.lines), target=uri_of(path), tooltip="the body file")
            for span, path in a.document_links()]


@server.feature(types.TEXT_DOCUMENT_FORMATTING)
@guarded()
async def formatting(ls: MopLanguageServer, params: types.DocumentFormattingParams):
    a = await _program(ls, params.text_document.uri)
    if a is None:
        return None
    if a.partial:
        ls.window_show_message(types.ShowMessageParams(
            type=types.MessageType.Warning,
            message=f"MOP: not formatted in the editor: {a.partial}; `mopc fmt -i` formats it."))
        return []
    new = await asyncio.to_thread(a.formatted)  # seconds on a large program: not on the event loop
    if new is None:
        ls.log("not formatted: the program has syntax errors", types.MessageType.Warning)
        return []
    if new == a.text:
        return []
    end_line = len(a.lines.lines) - 1
    end = a.lines.to_lsp(end_line + 1, len(a.lines.lines[-1]) + 1)
    return [types.TextEdit(range=types.Range(start=types.Position(line=0, character=0),
                                             end=types.Position(line=end[0], character=end[1])),
                           new_text=new)]


def main() -> None:
    """LSP on standard input and output (`mopc lsp`, `mopc lsp --stdio`)."""
    server.start_io()


def connect_socket(port: int) -> socket.socket:
    """The connection to an editor listening on 127.0.0.1:PORT
    (`--socket=PORT`): with that transport the client listens and the server
    connects, so the port is the editor's, not ours. Raises OSError."""
    return socket.create_connection(("127.0.0.1", port))


def connect_pipe(name: str) -> socket.socket:
    """The connection to an editor listening on a named pipe (`--pipe=NAME`),
    which outside Windows is a Unix socket at the path NAME. Raises OSError."""
    if not hasattr(socket, "AF_UNIX"):
        raise OSError("named pipes are Unix sockets here, and this system has none")
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        sock.connect(name)
    except OSError:
        sock.close()
        raise
    return sock


def serve_connection(sock: socket.socket) -> None:
    """LSP over a connection made by `connect_socket` or `connect_pipe`,
    until the client sends exit or closes it."""
    with sock, sock.makefile("rb") as reader, sock.makefile("wb") as writer:
        server.start_io(reader, writer)
