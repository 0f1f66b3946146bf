"""The test of a film's objects passing into each other, in a process of its
own, so that it never holds up the studio's server.

The test takes seconds on the minute film. Run on a thread of the server it
shared the interpreter with everything the server does meanwhile: the next
save compiled at half speed and a frame asked for while scrubbing waited
for it (docs/performance.md, the studio). So one warm process (started with
the studio, its modules and the bodies it read kept between films) compiles
the text the server compiled and runs the test; when a newer film comes
before the answer, the process is ended and a fresh one takes the new film,
since the older answer would be thrown away.

The process reads `(file, text)` and answers `(conflicts, diagnostics)`,
each a pickle, over its standard input and output; it stops at the end of
its input, which is also when the studio goes."""

from __future__ import annotations

import os
import pickle
import signal
import subprocess
import sys
import threading
from pathlib import Path

from ..parse import StatementCache
from ..runtime.errors import MopError, MopErrors

Answer = tuple[list, list[MopError]]  # the contacts found (mop.conflicts.Conflict), and their diagnostics


class ContactWorker:
    """The process that tests films, one at a time, the newest first."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._busy = False
        self._process: subprocess.Popen | None = self._start()

    @staticmethod
    def _start() -> subprocess.Popen:
        return subprocess.Popen([sys.executable, "-m", "mop.studio.contacts"], stdin=subprocess.PIPE,
                                stdout=subprocess.PIPE)

    def find(self, file: Path, text: str) -> Answer | None:
        """The contacts of the program `text` (named `file`); None if a newer
        film took the process first, or the process went. Blocks, but not
        the interpreter: it waits on the pipe."""
        with self._lock:
            if self._process is None:
                return None  # closed: the studio is stopping
            # A busy process tests an older film, whose answer is not wanted;
            # one that has gone cannot answer.
            if self._busy or self._process.poll() is not None:
                self._end(self._process)
                self._process = self._start()
            process = self._process
            self._busy = True
        try:
            assert process.stdin is not None and process.stdout is not None
            pickle.dump((os.fspath(file), text), process.stdin)
            process.stdin.flush()
            return pickle.load(process.stdout)
        except (EOFError, OSError, pickle.UnpicklingError):
            return None
        finally:
            with self._lock:
                if self._process is process:
                    self._busy = False

    def close(self) -> None:
        with self._lock:
            if self._process is not None:
                self._end(self._process)
            self._process = None

    @staticmethod
    def _end(process: subprocess.Popen) -> None:
        process.kill()
        process.wait()
        for pipe in (process.stdin, process.stdout):
            if pipe is not None:
                pipe.close()


def contacts_of(file: str, text: str, cache: StatementCache | None = None) -> Answer:
    """What the studio's thread once found: the film compiled as its first
    picture was (mop/studio/film.py), then its objects tested. A `cache`
    keeps the statements parsed from one film to the next."""
    from ..compile import analyse
    from ..conflicts import Policy, find_conflicts

    compiled = analyse(text, file, policy=Policy(limits="off", contacts="off"), cache=cache)
    if compiled.errors or compiled.schedule is None or compiled.definitions is None:
        return [], []  # the server has the errors already, from its own compile
    errors: list[MopError] = []
    try:
        found = find_conflicts(compiled.definitions, compiled.schedule, Policy(limits="off"), errors)
    except MopError as err:
        found, errors = [], list(err.errors) if isinstance(err, MopErrors) else [err]
    return found, errors


def main() -> None:
    # Ctrl-C in the terminal reaches the whole group: the studio ends this
    # process itself, and a second report of the interrupt would only be noise.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # Below the server and the browser: on a busy machine the picture of a
    # save comes first, the test of its objects after.
    os.nice(10)
    requests, answers = sys.stdin.buffer, sys.stdout.buffer
    sys.stdout = sys.stderr  # nothing printed may land among the answers
    cache = StatementCache()
    while True:
        try:
            file, text = pickle.load(requests)
        except EOFError:
            return
        try:
            pickle.dump(contacts_of(file, text, cache), answers)
            answers.flush()
        except BrokenPipeError:
            return  # the studio went


if __name__ == "__main__":
    main()
