"""How fast the MOP language server answers on a large program.

A generated program of 2,000 lines (known statements with every kind of rate,
globals, routines of groups with declared parameters, calls, comments) on the
test body (tests/golden/_bodies/finger.body), and two figures, each the
median of repeated requests:

* diagnostics after an edit: one character of one statement changed, the
  line count kept (the common keystroke), and — separately — a line inserted
  near the top, which moves every statement below it;
* a hover on a statement's instruction (its frames and change).

Measured two ways: through `mop.lsp.analysis` in this process (`analysis`),
and through the real server over stdio (`server`: `python -m mop.lsp`, a
didChange answered by publishDiagnostics, a hover request answered), which
adds the protocol and the process boundary. The target is 100 ms for each.

    .venv/bin/python benchmarks/lsp_bench.py [--edits 30] [--hovers 200]

It exits 1 if a median over the server misses the target.

`--big` measures instead the documents of docs/limits.md, "The language
server", over the real server: a program of 20,000 lines (634 KB) and one
line of 43,000 statements (1,032 KB, within the 1 MiB that mopc reads). For
each: the open, until its first diagnostics (those of the lines read so far,
which a long parse publishes as it goes), a hover on a line near the top
asked at once after them, and the open until the diagnostics of the whole
text; a keystroke, until the diagnostics of the new text; a hover and a
completion on a line the keystroke left alone, asked at once after it; a
new line typed near the top (every statement below it moves), until its
diagnostics, and a hover below it asked at once after another; a burst of
keystrokes sent back to back, until the diagnostics of the last; the
semantic tokens and the formatting. Beside them, in the same run, the
baseline: the compiler's full analysis of the same text in this process
(what the server did at every keystroke before it bounded a document's
cost), and the ratio.

    .venv/bin/python benchmarks/lsp_bench.py --big
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import random
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

from lsprotocol import types
from pygls.lsp.client import LanguageClient
from pygls.uris import from_fs_path

from mop.lsp.analysis import analyse
from mop.lsp.incremental import Parser

ROOT = Path(__file__).resolve().parent.parent
BODY = ROOT / "tests" / "golden" / "_bodies" / "finger.body"
TARGET_MS = 100.0


def program(lines: int = 2000, seed: int = 1972) -> str:
    rng = random.Random(seed)
    out = ["# A generated program for the language server benchmark.", 'LOAD "finger.body"',
           "B: TABLE 0, .2, .6, 1, .6, .2, 0", "W: RATE SIN(PI * T)^2", "N = 10", "SPEED = 2 * N"]
    parts = [("PALM", 2), ("F1", 1), ("F2", 1), ("F3", 1)]
    k = 0
    while len(out) < lines:
        k += 1
        roll = rng.random()
        if roll < 0.08:
            out += [f"CURL{k}(A, C): BEGIN", '  ROTATE "F1", 1, A', '  FIRST, FIRST + 5 ROTATE "F2", 1, C', "END"]
            s = rng.randint(1, 1000)
            out.append(f"{s}, {s + rng.randint(5, 60)}, SINE CURL{k} {rng.randint(1, 40)}, {rng.randint(1, 40)}")
        elif roll < 0.13:
            out.append(f"G{k} = N + {rng.randint(1, 9)} * SPEED")
        elif roll < 0.18:
            out.append(f"# step {k}: what happens next")
        else:
            name, axes = rng.choice(parts)
            s = rng.randint(1, 1400)
            rate = rng.choice(["", ", B", ", W", ", SLOWIN", ", LINEAR", ", SINE"])
            out.append(f'{s}, {s + rng.randint(0, 80)}{rate} ROTATE "{name}", {rng.randint(1, axes)}, '
                       f"{rng.uniform(-30, 30):.2f}")
    return "\n".join(out[:lines]) + "\n"


def edits(text: str, count: int, seed: int = 7) -> list[tuple[str, tuple[int, int]]]:
    """`count` versions of the text, each with one digit of one ROTATE changed,
    and where a hover on that ROTATE goes."""
    rng = random.Random(seed)
    lines = text.split("\n")
    rotates = [i for i, line in enumerate(lines) if " ROTATE " in line and not line.startswith(" ")]
    out = []
    for _ in range(count):
        i = rng.choice(rotates)
        line = lines[i]
        digit = max(j for j, ch in enumerate(line) if ch.isdigit())
        lines[i] = line[:digit] + str((int(line[digit]) + 1) % 10) + line[digit + 1:]
        out.append(("\n".join(lines), (i + 1, line.index(" ROTATE ") + 2)))
    return out


def ms(values: list[float]) -> str:
    return f"{statistics.median(values) * 1000:7.1f} ms (min {min(values) * 1000:.1f}, max {max(values) * 1000:.1f})"


def bench_analysis(work: Path, text: str, n_edits: int, n_hovers: int) -> dict[str, list[float]]:
    parser = Parser()
    file = str(work / "big.mop")
    t = time.perf_counter()
    a = analyse(text, file, work, parser)
    first = time.perf_counter() - t
    assert not a.compiled.errors, a.compiled.errors[:3]
    results: dict[str, list[float]] = {"first open": [first], "diagnostics after an edit": [],
                                       "diagnostics after a new line": [], "hover after an edit": [], "hover": []}
    for new, (line, col) in edits(text, n_edits):
        t = time.perf_counter()
        a = analyse(new, file, work, parser)
        a.diagnostics()
        results["diagnostics after an edit"].append(time.perf_counter() - t)
        t = time.perf_counter()
        assert "frames" in a.hover(line, col)
        results["hover after an edit"].append(time.perf_counter() - t)
    lines = text.split("\n")
    for i in range(n_edits):
        lines.insert(5, f"X{i} = {i}")
        t = time.perf_counter()
        analyse("\n".join(lines), file, work, parser).diagnostics()
        results["diagnostics after a new line"].append(time.perf_counter() - t)
    spots = [pos for _, pos in edits(text, n_hovers, seed=3)]
    a = analyse(text, file, work, parser)
    for line, col in spots:
        t = time.perf_counter()
        a.hover(line, col)
        results["hover"].append(time.perf_counter() - t)
    return results


READING = "still being read in the editor"  # the diagnostic of a parse still under way (docs/limits.md)


class _Session:
    """A client of the real server over stdio (`python -m mop.lsp`), editing
    one document: the setup and the waiting that every measurement shares."""

    def __init__(self, client: LanguageClient, uri: str):
        self.client, self.uri = client, uri
        self.doc = types.TextDocumentIdentifier(uri=uri)
        self.published: dict[int, asyncio.Future] = {}  # version → its diagnostics of the whole text
        self.first: dict[int, asyncio.Future] = {}  # version → its first, maybe of the lines read so far

    def expect(self, version: int) -> asyncio.Future:
        """The diagnostics of `version`'s whole text, once the server publishes them
        (`first[version]`: the first it publishes, maybe of the lines read so far)."""
        loop = asyncio.get_running_loop()
        self.first[version] = loop.create_future()
        self.published[version] = loop.create_future()
        return self.published[version]

    def heard(self, params: types.PublishDiagnosticsParams) -> None:
        whole = not any(READING in d.message for d in params.diagnostics)
        for futures, ready in ((self.first, True), (self.published, whole)):
            future = futures.get(params.version)
            if ready and future is not None and not future.done():
                future.set_result(params)

    def open(self, text: str) -> None:
        self.client.text_document_did_open(types.DidOpenTextDocumentParams(text_document=types.TextDocumentItem(
            uri=self.uri, language_id="mop", version=1, text=text)))

    def change(self, version: int, new: str) -> None:
        self.client.text_document_did_change(types.DidChangeTextDocumentParams(
            text_document=types.VersionedTextDocumentIdentifier(uri=self.uri, version=version),
            content_changes=[types.TextDocumentContentChangeWholeDocument(text=new)]))

    async def until(self, version: int, send, timeout: float) -> tuple[float, types.PublishDiagnosticsParams]:
        """Seconds from `send()` to the diagnostics of `version`, and those."""
        future = self.expect(version)
        t = time.perf_counter()
        send()
        params = await asyncio.wait_for(future, timeout)
        return time.perf_counter() - t, params

    async def timed(self, request) -> float:
        """Seconds from sending a request (`request()` sends it) to its answer."""
        t = time.perf_counter()
        await request()
        return time.perf_counter() - t


@contextlib.asynccontextmanager
async def _session(work: Path, name: str):
    client = LanguageClient("lsp-bench", "1")
    session = _Session(client, from_fs_path(str(work / name)))

    @client.feature(types.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
    def on_diagnostics(params: types.PublishDiagnosticsParams):
        session.heard(params)

    @client.feature(types.WINDOW_SHOW_MESSAGE)
    def on_message(params: types.ShowMessageParams):
        pass

    await client.start_io(sys.executable, "-m", "mop.lsp")
    try:
        await client.initialize_async(types.InitializeParams(capabilities=types.ClientCapabilities(),
                                                             root_uri=from_fs_path(str(work))))
        client.initialized(types.InitializedParams())
        yield session
        await client.shutdown_async(None)
        client.exit(None)
    finally:
        await client.stop()


async def bench_server(work: Path, text: str, n_edits: int, n_hovers: int) -> dict[str, list[float]]:
    results: dict[str, list[float]] = {"first open": [], "diagnostics after an edit": [], "hover": []}
    async with _session(work, "big.mop") as s:
        async def until_clean(version: int, send) -> float:
            seconds, params = await s.until(version, send, 60)
            assert not params.diagnostics, params.diagnostics[:3]
            return seconds

        results["first open"].append(await until_clean(1, lambda: s.open(text)))
        for version, (new, _) in enumerate(edits(text, n_edits), start=2):
            results["diagnostics after an edit"].append(
                await until_clean(version, lambda new=new, v=version: s.change(v, new)))
        last = edits(text, n_edits)[-1][0]
        spots = [pos for _, pos in edits(last, n_hovers, seed=3)]
        for line, col in spots:
            hover = types.HoverParams(text_document=s.doc, position=types.Position(line=line - 1, character=col - 1))
            results["hover"].append(await s.timed(lambda hover=hover: s.client.text_document_hover_async(hover)))
    return results


def one_long_line(statements: int = 43_000) -> str:
    return 'LOAD "finger.body"\n' + "; ".join(['1, 2 ROTATE "F1", 1, 3'] * statements) + "\n"


def full_analysis(work: Path, text: str) -> float:
    """Seconds the compiler's full analysis of a text takes here, the size
    limits of the language server lifted: the baseline."""
    import mop.lsp.analysis as analysis
    import mop.lsp.incremental as incremental
    saved = analysis.FULL_ANALYSIS_CHARACTERS, incremental.STATEMENT_CHARACTERS
    analysis.FULL_ANALYSIS_CHARACTERS = incremental.STATEMENT_CHARACTERS = 1 << 30
    try:
        t = time.perf_counter()
        a = analyse(text, str(work / "base.mop"), work, Parser())
        a.diagnostics()
        return time.perf_counter() - t
    finally:
        analysis.FULL_ANALYSIS_CHARACTERS, incremental.STATEMENT_CHARACTERS = saved


async def bench_big_server(work: Path, name: str, text: str) -> dict[str, float]:
    """Seconds for each step of an editor's session on a big document."""
    out: dict[str, float] = {}
    async with _session(work, name) as s:
        lines = text.split("\n")
        hover_line = next(i for i, line in enumerate(lines) if " ROTATE " in line)
        character = lines[hover_line].index(" ROTATE ") + 2

        def hover(line: int):
            return lambda: s.client.text_document_hover_async(types.HoverParams(
                text_document=s.doc, position=types.Position(line=line, character=character)))

        whole = s.expect(1)
        t = time.perf_counter()
        s.open(text)
        await asyncio.wait_for(s.first[1], 600)
        out["open, first diagnostics (the lines read so far)"] = time.perf_counter() - t
        out["hover just after them, near the top"] = await s.timed(hover(hover_line))
        await asyncio.wait_for(whole, 600)
        out["open, until the diagnostics of the whole text"] = time.perf_counter() - t
        at = max(1, len(lines) // 2)
        keyed = "\n".join([*lines[:at], lines[at] + " ", *lines[at + 1:]])
        out["keystroke, until diagnostics"] = (await s.until(2, lambda: s.change(2, keyed), 600))[0]
        # a hover and a completion asked right after a keystroke, on a line it left alone
        place = types.Position(line=hover_line, character=character)
        third = s.expect(3)
        s.change(3, keyed.rstrip("\n") + " \n")
        out["hover just after a keystroke"] = await s.timed(hover(hover_line))
        out["completion just after a keystroke"] = await s.timed(lambda: s.client.text_document_completion_async(
            types.CompletionParams(text_document=s.doc, position=place)))
        await asyncio.wait_for(third, 600)
        # a new line typed near the top: every statement below it moves
        entered = "\n".join([*lines[:3], "", *lines[3:]])
        out["a new line near the top, until diagnostics"] = (await s.until(4, lambda: s.change(4, entered), 600))[0]
        fifth = s.expect(5)
        s.change(5, "\n".join([*lines[:3], "", "", *lines[3:]]))
        out["hover just after a new line, below it"] = await s.timed(hover(hover_line + 2))
        await asyncio.wait_for(fifth, 600)

        def burst() -> None:
            new = keyed
            for version in range(6, 26):
                new = new.rstrip("\n") + "\n# typed\n"
                s.change(version, new)

        out["20 keystrokes at once, until diagnostics"] = (await s.until(25, burst, 600))[0]
        out["semantic tokens"] = await s.timed(lambda: s.client.text_document_semantic_tokens_full_async(
            types.SemanticTokensParams(text_document=s.doc)))
        out["formatting"] = await s.timed(lambda: s.client.text_document_formatting_async(types.DocumentFormattingParams(
            text_document=s.doc, options=types.FormattingOptions(tab_size=2, insert_spaces=True))))
    return out


def main_big(work: Path) -> int:
    for name, text in (("big.mop", program(20_000)), ("line.mop", one_long_line())):
        print(f"\n{name}: {text.count(chr(10)):,} lines, {len(text):,} characters")
        base = full_analysis(work, text)
        print(f"  {'baseline: the full analysis in-process':50} {base * 1000:9.1f} ms")
        for step, seconds in asyncio.run(bench_big_server(work, name, text)).items():
            print(f"  {step:50} {seconds * 1000:9.1f} ms   {base / seconds:8.1f}x faster than the baseline")
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--edits", type=int, default=30)
    ap.add_argument("--hovers", type=int, default=200)
    ap.add_argument("--big", action="store_true", help="the big documents of docs/limits.md instead")
    args = ap.parse_args()
    if args.big:
        with tempfile.TemporaryDirectory() as tmp:
            shutil.copy(BODY, Path(tmp) / "finger.body")
            return main_big(Path(tmp))
    text = program()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        shutil.copy(BODY, work / "finger.body")
        (work / "big.mop").write_text(text, encoding="utf-8")
        print(f"program: {text.count(chr(10))} lines")
        missed = False
        for how, results in (("analysis", bench_analysis(work, text, args.edits, args.hovers)),
                             ("server", asyncio.run(bench_server(work, text, args.edits, args.hovers)))):
            print(f"\n{how}:")
            for name, values in results.items():
                print(f"  {name:30} {ms(values)}  [{len(values)}]")
                if how == "server" and name in ("diagnostics after an edit", "hover"):
                    missed |= statistics.median(values) * 1000 > TARGET_MS
    print(f"\ntarget: {TARGET_MS:.0f} ms each (server medians): " + ("MISSED" if missed else "met"))
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
