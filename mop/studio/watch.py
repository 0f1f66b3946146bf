"""Watching the program and the bodies it loads, so that a save shows at once.

Editors save in different ways — writing in place, or writing a new file and
renaming it over the old one — and a watch on the file itself loses the file
at the first rename. So the folders that hold the inputs are watched, and a
change counts when it names one of the inputs. The inputs change as the
program does (a new LOAD), and then so do the folders watched."""

from __future__ import annotations

import os
from pathlib import Path
from collections.abc import Awaitable, Callable

import anyio
from watchfiles import Change, awatch


def _real(path) -> str:
    return os.path.realpath(path)


def _among(files: set[str]) -> Callable[[Change, str], bool]:
    return lambda change, path: _real(path) in files


async def watch(inputs: Callable[[], list[Path]], changed: Callable[[set[str]], Awaitable[None]],
                stop: anyio.Event) -> None:
    """Call `changed` with the inputs that changed, each time some did, until
    `stop` is set; `inputs` says which files to watch, and is asked again
    after every change."""
    while not stop.is_set():
        files = {_real(p) for p in inputs()}
        folders = sorted({os.path.dirname(f) for f in files if os.path.isdir(os.path.dirname(f))})
        if not folders:
            await anyio.sleep(0.2)
            continue
        async for changes in awatch(*folders, recursive=False, step=5, debounce=400, stop_event=stop,
                                    watch_filter=_among(files)):
            await changed({_real(p) for _, p in changes})
            if {_real(p) for p in inputs()} != files:
                break  # the program loads other bodies now: watch their folders
