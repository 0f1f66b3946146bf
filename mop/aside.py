"""The contact check of `mopc run`, in a process of its own while the film is drawn.

Looking for objects that pass into each other is most of a compile's time
(docs/performance.md), and what it finds are warnings: they change nothing
that is drawn. So when `run` has workers to draw its frames, the program is
compiled without it, the rendering starts at once, and the check runs beside
it in a forked process that has the compiled film in memory; `run` says its
warnings at the end, among the compile's others, the same lines in the same
order as a run in one process prints them first.

Only a check whose findings are warnings goes aside: under `--contacts
error` or `--werror` a finding stops the program before anything is drawn,
as before. Where processes cannot be forked (runtime/parallel.py) the check
runs here, before the film, as it always did.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any, Literal

from .runtime.errors import MopError

if TYPE_CHECKING:
    from .compile import Compiled


def _check(compiled: Compiled) -> list[MopError]:
    """What the contact check finds in a film compiled without it: each
    conflict's diagnostic, and the warning that it stopped at its limit."""
    from .conflicts import contact_check

    assert compiled.schedule is not None  # a film that compiled has its schedule
    check = contact_check(compiled.definitions, compiled.schedule)
    found = [c.diagnostic() for c in check.run()]
    # As analyse orders them: the limit's warning, then the conflicts.
    return ([check.skipped] if check.skipped is not None else []) + found


# How far below the workers and the encoder the check runs: it has until the
# film ends. Behind a movie's encoder, which the film waits for, it takes what
# they leave of the cores (nice 10). A folder's workers leave nothing: there,
# at 10, the minute film waited 0.19–0.38 s for the check after its last
# frame (load 3), at 4 not at all (it takes its 0.8 CPU seconds out of the
# workers' early on instead, the same CPU as at the end, but not alone).
BEHIND_ENCODER, BESIDE_WORKERS = 10, 4


def _look(compiled, answer, nice: int) -> None:
    """The process aside: the check, its findings sent back."""
    from .runtime.parallel import helper_signals

    helper_signals()
    os.nice(nice)
    try:
        result: object = _check(compiled)
    except BaseException as err:  # said by the parent, as an error of the run
        result = MopError(f"the contact check failed: {type(err).__name__}: {err}")
    try:
        answer.send(result)
    except (BrokenPipeError, OSError):  # the parent has gone
        pass
    answer.close()


class ContactsAside:
    """The contact check of a compiled film, running aside as a context
    manager: `found()` waits for its diagnostics; leaving stops it, done or not."""

    def __init__(self, compiled: Compiled, nice: int = BEHIND_ENCODER) -> None:
        self.compiled, self.nice = compiled, nice
        self._proc: Any = None
        self._answer: Any = None
        self._found: list[MopError] | None = None

    def __enter__(self) -> ContactsAside:
        from .runtime.parallel import start_method

        if self.compiled.schedule is None:
            self._found = []
        elif start_method() != "fork":  # a spawned process would compile it all again
            self._found = _check(self.compiled)
        else:
            import multiprocessing
            import signal

            from .runtime.parallel import HELD

            ctx = multiprocessing.get_context("fork")
            self._answer, theirs = ctx.Pipe(duplex=False)
            # Held while it forks, as for the workers: a signal then reaches
            # the parent alone, which stops the check on its way out.
            before = signal.pthread_sigmask(signal.SIG_BLOCK, HELD) if HELD else None
            try:
                self._proc = ctx.Process(target=_look, args=(self.compiled, theirs, self.nice), daemon=True,
                                         name="mopc-contacts")
                self._proc.start()
            finally:
                theirs.close()
                if before is not None:
                    signal.pthread_sigmask(signal.SIG_SETMASK, before)
        return self

    def found(self) -> list[MopError]:
        """The check's diagnostics, once it has finished."""
        if self._found is None:
            try:
                result = self._answer.recv()
            except EOFError:
                raise MopError(f"the contact check stopped (exit status {self._proc.exitcode}) "
                               "before it had finished") from None
            if isinstance(result, MopError):
                raise result
            self._found = result
        return self._found

    def __exit__(self, *exc) -> Literal[False]:
        if self._proc is not None:
            if self._proc.is_alive():
                self._proc.terminate()
            self._proc.join(timeout=5)
            if self._proc.is_alive():
                self._proc.kill()
                self._proc.join()
            self._answer.close()
        return False


def goes_aside(args, jobs_wanted: bool) -> bool:
    """Whether `run` checks for contacts aside: a .mop program drawn by
    workers, whose contacts are only warnings."""
    return jobs_wanted and args.input.suffix == ".mop" and args.contacts == "warning" and not args.werror
