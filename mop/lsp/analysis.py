"""What the language server knows about a document, computed from the
compiler's own parse, check and schedule — and testable without a client.

`analyse()` is `mop.compile.analyse` with the incremental front end of
`incremental.py`; the checker and the scheduler then run on the whole
program as usual, so every answer is the compiler's. The result is one
`Analysis` per text, which every request of that text reads. Its answers are
worked out by the modules named for them — `hover.py`, `completion.py`,
`navigation.py` (definitions, references, renames, links), `outline.py`
(symbols, folds), `tokens.py` (semantic tokens), `hints.py` (inlay hints) and
`fixes.py` (quick fixes) — over the facts of `document.py`.

The answers take and give places as the compiler does — 1-based lines and
columns counted in characters, ends exclusive (`Span`); `positions.Lines`
converts them to and from the protocol's positions. `server.py` only wraps
them in LSP types.

Conflicts (mop/conflicts.py) come in two rounds, so that an edit is answered
at once: the analysis has the axes out of their ranges (cheap: a sum per
axis), and the objects passing into each other come later, from
`contact_check`, which the server runs in a thread once the typing stops and
puts in `Analysis.contacts`. Each conflict is a diagnostic at every
statement it blames.

A document past the sizes of `sizes.py` gets less: its syntax only (the
checker and the scheduler are not run, `Analysis.partial` says why, and one
diagnostic tells the user), or nothing at all past what `mopc` reads.
`analyse` takes a `stop` to ask now and then whether the text has changed
meanwhile; when it says so, `mop.runtime.contacts.Stopped` is raised.

A parse that takes long (a large program opened) hands `progress` an
analysis of the lines parsed so far now and then: the syntax of those lines,
`Analysis.reading` saying how far it got, and one diagnostic saying that the
rest follows. The server publishes it and answers from it about those
lines."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from ..check import Definitions, check
from .. import ast
from ..compile import Compiled, each_once
from ..conflicts import ContactCheck, Policy, contact_check, find_conflicts
from ..format import format_program
from ..runtime.contacts import Stopped
from ..runtime.errors import MopError, MopErrors, Span, in_order
from ..schedule import schedule
from . import completion, fixes, hints, hover, navigation, outline, tokens
from .document import Document, Memos
from .incremental import Parser, Unit, assemble
from .sizes import FULL_ANALYSIS_CHARACTERS, MAX_PROGRAM_BYTES, not_read, reading, syntax_only, too_slow
from .symbols import Ref


def analyse(text: str, file: str, base: Path | None = None, parser: Parser | None = None,
            encoding: str = "utf-16", stop: Callable[[], bool] | None = None, full: bool = True,
            progress: Callable[[Analysis], None] | None = None, memos: Memos | None = None) -> Analysis:
    """Everything known of a program, as `mop.compile.analyse` makes it (with
    the incremental parse), or its syntax only when it is too large for more
    (or `full` is False). Never raises but `Stopped`: a failure inside the
    compiler becomes `Analysis.internal_error` and the parse still serves.
    `progress`, if given, is handed the analysis of the lines parsed so far
    when the parse takes long, from the thread that parses. `memos` are the
    document's, kept from its analysis before (`document.Memos`)."""
    base = base if base is not None else Path(file).parent
    parser = parser if parser is not None else Parser()
    size = len(text.encode("utf-8", "surrogatepass"))
    if size > MAX_PROGRAM_BYTES:
        return _syntax(text, file, base, ast.Program(file, (), text), [not_read(file, size)], [], encoding,
                       "the program is larger than MOP reads", memos)
    shown = None
    if progress is not None:
        def shown(units: list[Unit], lines: int) -> None:
            progress(_so_far(text, file, base, units, lines, encoding, full, memos))
    program, errors, units = parser.parse(text, file, stop, shown)
    if parser.skipped:
        return _syntax(text, file, base, program, errors, units, encoding,
                       "a statement of the program is too long to check in the editor", memos)
    if len(text) > FULL_ANALYSIS_CHARACTERS:
        return _syntax(text, file, base, program, [syntax_only(file, len(text)), *errors], units, encoding,
                       "the program is too large for full analysis in the editor", memos)
    if not full:
        return _syntax(text, file, base, program, [too_slow(file), *errors], units, encoding,
                       "the program's full analysis took too long", memos)
    internal = None
    definitions, result = None, None
    try:
        definitions, check_errors = check(program, base)
        errors.extend(check_errors)
        _asked(stop)
        result = schedule(definitions, errors, base) if definitions.bodies_ok else None
        _asked(stop)
        conflicts = find_conflicts(definitions, result, FIRST_ROUND, errors) if result is not None else []
    except Stopped:
        raise
    except Exception as err:  # a compiler bug: reported, never fatal to the editor
        internal = f"{type(err).__name__}: {err}"
        conflicts = []
        if definitions is None:
            definitions = Definitions(file, text)
    compiled = Compiled(definitions.program or program, definitions, result, each_once(errors), conflicts)
    return Analysis(text, file, base, compiled, units, internal, encoding, memos)


def _asked(stop: Callable[[], bool] | None) -> None:
    if stop is not None and stop():
        raise Stopped()


def _syntax(text: str, file: str, base: Path, program: ast.Program, errors: list[MopError], units: list,
            encoding: str, why: str, memos: Memos | None) -> Analysis:
    """The analysis of a program's syntax alone: no names, bodies or film."""
    compiled = Compiled(program, Definitions(file, text), None, in_order(errors), [])
    a = Analysis(text, file, base, compiled, units, None, encoding, memos)
    a.partial = why
    return a


def _so_far(text: str, file: str, base: Path, units: list[Unit], lines: int, encoding: str,
            full: bool, memos: Memos | None) -> Analysis:
    """The analysis of the first `lines` lines of a program still being
    parsed: their syntax, and a warning that the rest follows."""
    program, errors = assemble(units, file, text, nesting=False)
    total = text.count("\n") + 1
    notes = [reading(file, lines, total)]
    if len(text) > FULL_ANALYSIS_CHARACTERS:
        notes.append(syntax_only(file, len(text)))
        why = "the program is too large for full analysis in the editor"
    elif not full:
        notes.append(too_slow(file))
        why = "the program's full analysis took too long"
    else:
        why = f"the program is still being read in the editor (line {lines:,} of {total:,} so far)"
    a = _syntax(text, file, base, program, [*notes, *errors], units, encoding, why, memos)
    a.reading = lines
    return a


# The first round of diagnostics: everything but objects passing into each other.
FIRST_ROUND = Policy(contacts="off")


class Analysis(Document):
    """One program's analysis and every answer it gives."""

    def contact_check(self) -> ContactCheck | None:
        """The second round, ready to run in a thread; None when the film
        could not be scheduled."""
        if self.compiled.schedule is None or self.internal_error:
            return None
        return contact_check(self.definitions, self.compiled.schedule)

    def diagnostics(self) -> dict[str, list[MopError]]:
        """Every error and warning, by the file it points into: this
        program's own, and those of the bodies it loads. A conflict is shown
        at each statement it blames, not only at the one the command line
        names."""
        out: dict[str, list[MopError]] = {self.file: []}
        once = {(d.span, d.message) for c in self.compiled.conflicts for d in [c.diagnostic()]}
        found = [e for e in self.compiled.diagnostics if (e.span, e.message) not in once]
        found += [e for c in self.conflicts for e in c.diagnostics()]
        if self.contacts_skipped is not None:
            found.append(self.contacts_skipped)
        for e in in_order(found):
            out.setdefault(e.span.file if e.span else self.file, []).append(e)
        return out

    def quick_fixes(self, error: MopError) -> list[fixes.Fix]:
        return fixes.quick_fixes(self, error)

    def hover(self, line: int, col: int) -> str | None:
        return hover.hover(self, line, col)

    def completion(self, line: int, col: int) -> list[completion.Completion]:
        return completion.completion(self, line, col)

    def definition(self, line: int, col: int) -> list[navigation.Location]:
        return navigation.definition(self, line, col)

    def references(self, line: int, col: int, include_declaration: bool = True) -> list[navigation.Location]:
        return navigation.references(self, line, col, include_declaration)

    def prepare_rename(self, line: int, col: int) -> Ref | None:
        return navigation.prepare_rename(self, line, col)

    def rename(self, line: int, col: int, new_name: str) -> dict[str, list[tuple[Span, str]]]:
        return navigation.rename(self, line, col, new_name)

    def document_links(self) -> list[tuple[Span, str]]:
        return navigation.document_links(self)

    def symbols(self) -> list[outline.Symbol]:
        return outline.symbols(self)

    def folding_ranges(self) -> list[outline.Fold]:
        return outline.folding_ranges(self)

    def semantic_tokens(self) -> list[tokens.SemanticToken]:
        return tokens.semantic_tokens(self)

    def encoded_semantic_tokens(self) -> list[int]:
        if self._encoded is None:
            self._encoded = tokens.encoded(self)
        return self._encoded

    _encoded: list[int] | None = None

    def warm(self) -> Analysis:
        """Work out now what the answers read (the table of names, the
        instances by statement, the semantic tokens), so that the server's
        worker does it and not the event loop."""
        _ = self.table, self.instances
        self.encoded_semantic_tokens()
        return self

    def inlay_hints(self, first_line: int = 1, last_line: int | None = None) -> list[hints.Hint]:
        return hints.inlay_hints(self, first_line, last_line)

    def formatted(self) -> str | None:
        """The program in canonical layout; None when it has syntax errors."""
        try:
            return format_program(self.text, self.file)
        except MopErrors:
            return None
