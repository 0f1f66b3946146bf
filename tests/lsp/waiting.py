"""Waiting for a diagnostics notification without losing one.

pytest-lsp's `wait_for_notification` keeps one future a method, and the
first notification of that method takes it: a second one handled in the same
read of the pipe (the server often publishes twice in a row: a program and the
body it loads, one document's collision round and the next one's diagnostics)
finds no future, and a test waiting for it would wait for ever. So every
publication is read from the client's log of them (`published`), and the
future only says that the log has grown."""

from __future__ import annotations

from collections.abc import Callable

from lsprotocol import types
from pytest_lsp import LanguageClient


def published(client: LanguageClient) -> list[types.PublishDiagnosticsParams]:
    """Every publishDiagnostics the client has had since this was first
    asked. A waiter for a notification hears only the first of those that
    come in one read, and a long parse publishes several in a row."""
    log = getattr(client, "published_log", None)
    if log is None:
        log = client.published_log = []
        handle = client.protocol._handle_notification

        def recording(method, params):
            if method == types.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS:
                log.append(params)
            handle(method, params)

        client.protocol._handle_notification = recording
    return log


async def next_published(client: LanguageClient,
                         match: Callable[[types.PublishDiagnosticsParams], bool]) -> types.PublishDiagnosticsParams:
    """The first publication from now on that `match` accepts. Call it at once
    after sending the open or the change it waits on, before any await."""
    log = published(client)
    seen = len(log)
    while True:
        for params in log[seen:]:
            if match(params):
                return params
        seen = len(log)
        await client.wait_for_notification(types.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)


def of_whole_text(diagnostics) -> bool:
    """Whether diagnostics are those of the whole text, not of the lines a
    long parse has read so far: on a busy machine even a three-line program
    can take the quarter of a second after which the server publishes those."""
    return not any("still being read in the editor" in d.message for d in diagnostics)
