"""The director's studio (`mopc studio PROG.mop`): the film beside its
program, in a browser. A local server compiles the program, draws any frame
on demand with the scan-line renderer, serves the action map as data, and
recompiles when the program or a body it loads is saved; dragging a bar of
the map rewrites that statement's frame period in the source (docs/studio.md).

The server's libraries are an extra (`pip install 'mop-lang[studio]'`), so
that a render farm or a language server does not need them; `missing()` says
which are absent."""

from __future__ import annotations

from importlib.util import find_spec

# The import names of the extra's libraries, and the distributions that hold them.
NEEDS = {"starlette": "starlette", "uvicorn": "uvicorn", "websockets": "websockets", "watchfiles": "watchfiles"}


def missing() -> list[str]:
    """The distributions of the studio extra that are not installed."""
    return [dist for module, dist in NEEDS.items() if find_spec(module) is None]
