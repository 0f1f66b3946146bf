"""The studio's speed as its user feels it, on the minute film, in Debian's
Chromium driven by Playwright against the real `mopc studio`:

* save to picture: from writing an edit of the program to the page showing
  the new film's frame (the median of several saves), beside the compile
  alone (the film made in memory, in this process, its parse cached from
  the edit before as the studio's is) as the baseline;
* scrubbing: each frame the page asks for while scrubbing at 640×480, from
  the request to the picture in the page (once the studio has settled, and
  apart from that the first 50 as the page opens), beside drawing the frame
  in this process and fetching it over HTTP from the same page; and, as a
  hand scrubs, from moving the scrubber to the frame painted;
* playback: frames skipped in ten seconds of play at 24 frames a second.

The page is driven through benchmarks/cdp_page.py, which asks Chromium for
nothing while the page works (`--driver playwright` drives it as the tests
do: Playwright has Chromium copy every message of the frames' socket into
an event for it, which slows what is measured).

The machines are shared and their speed swings, so the baselines run side
by side with what they are compared to; docs/performance.md records results.
`--baseline REV` measures the studio of another commit too, each measure
run for it and for this tree in turn, `--rounds` times: this tree with the
studio's files (STUDIO_PATHS) as they were at REV, so that the rest of the
tree, the renderer's C modules above all, is the same on both sides.

    .venv/bin/python benchmarks/studio_bench.py [--saves 9] [--play 10] [--only save,scrub,play]
                                                [--baseline REV [--rounds 2]] [--driver cdp|playwright]
"""

from __future__ import annotations

import argparse
import os
import random
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))
import cdp_page  # noqa: E402
EXAMPLES = ROOT / "examples"
CHROMIUM = "/usr/bin/chromium"
EDITED = "169, 312, B ROTATE \"PALM\", 1, 180"


# What --baseline takes from the other commit: the studio and the compiler's
# parts it leans on; the rest of the tree (and its C modules) is this one's,
# so that only the studio's work is compared.
STUDIO_PATHS = ["mop/studio", "mop/schedule.py", "mop/expand.py", "mop/parse.py", "mop/actionmap.py",
                "runtime/solids.py"]


def exported(rev: str, into: Path) -> Path:
    """The package `mop` laid out as installed (its runtime/ and grammar/
    inside it), as this tree's HEAD has it but for STUDIO_PATHS, which are
    commit `rev`'s, with this tree's built C modules."""
    tree = into / "tree"
    tree.mkdir()

    def extract(commit: str, paths: list[str]) -> None:
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", commit, *paths],
                                 check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(tree)], input=archive, check=True)

    extract("HEAD", ["mop", "runtime", "grammar"])
    for path in STUDIO_PATHS:
        target = tree / path
        shutil.rmtree(target) if target.is_dir() else target.unlink(missing_ok=True)
    extract(rev, STUDIO_PATHS)
    for sub in ("runtime", "grammar"):
        shutil.move(str(tree / sub), str(tree / "mop" / sub))
    for built in (ROOT / "runtime").glob("*.so"):
        shutil.copy(built, tree / "mop" / "runtime" / built.name)
    return tree


TREE: Path | None = None  # the tree whose studio is measured: None, this one


def start(folder: Path, program: str) -> tuple[subprocess.Popen, str]:
    env = dict(os.environ)
    if TREE is not None:
        env["PYTHONPATH"] = str(TREE)  # ahead of this tree's editable install
    p = subprocess.Popen([sys.executable, "-m", "mop", "studio", program, "--no-browser"], cwd=folder, env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    url = re.match(r"studio: (\S+)", p.stdout.readline())[1]
    return p, url


def stop(p: subprocess.Popen) -> None:
    # The measure's page goes first: a page left open, playing or asking for
    # frames of a studio that has stopped, kept Chromium's network process
    # busy with refused connections and slowed every measure after it.
    for page in PAGES:
        page.close()
    PAGES.clear()
    p.send_signal(signal.SIGINT)
    p.wait(timeout=20)


PAGES: list = []  # the pages of the studio being measured


def opened(browser, url: str):
    page = browser.new_page(1400, 1000) if isinstance(browser, cdp_page.Browser) else \
        browser.new_page(viewport={"width": 1400, "height": 1000})
    PAGES.append(page)
    page.goto(url)
    page.wait_for_function("window.studio && window.studio.film && window.studio.shown === window.studio.frame",
                           timeout=60_000)
    return page


def ms(values: list[float]) -> str:
    values = sorted(values)
    p95 = values[min(len(values) - 1, int(0.95 * len(values)))]
    return f"median {statistics.median(values):6.1f} ms, p95 {p95:6.1f} ms, max {values[-1]:6.1f} ms"


def save_to_picture(browser, folder: Path, saves: int) -> None:
    from mop.parse import StatementCache
    from mop.studio.film import compile_film

    program = folder / "hand-minute.mop"
    text = program.read_text()
    assert EDITED in text
    p, url = start(folder, program.name)
    try:
        page = opened(browser, url)
        page.evaluate("""() => { const s = document.getElementById('scrub'); s.value = '240';
                                 s.dispatchEvent(new Event('input', {bubbles: true})); }""")
        page.wait_for_function("window.studio.shown === 240")
        shown, compiles = [], []
        cache = StatementCache()  # as the studio keeps one: a save parses the statements it changed
        compile_film(program, None, cache)
        for i in range(saves):
            before = page.evaluate("window.studio.film.film_version")
            # Within the palm's RANGE (a turn past it is an error, and no new film).
            edited = text.replace(EDITED, EDITED.replace("180", str(179 - i)))
            t0 = time.perf_counter()
            program.write_text(edited)
            page.wait_for_function("(v) => window.studio.drawnVersion > v && window.studio.shown === 240",
                                   arg=before, timeout=30_000, polling=5)
            shown.append((time.perf_counter() - t0) * 1000)
            # The test of objects passing into each other follows each save on
            # another thread; the next save waits for it (a save during it is
            # slower: both want the interpreter).
            page.wait_for_function("() => !window.studio.film.checking", timeout=60_000)
            t0 = time.perf_counter()
            compile_film(program, None, cache)
            compiles.append((time.perf_counter() - t0) * 1000)
        print(f"save to picture   {ms(shown)}   (target: under 150 ms)")
        print(f"  compile alone   {ms(compiles)}   ratio {statistics.median(shown) / statistics.median(compiles):.2f}")
    finally:
        stop(p)
        program.write_text(text)  # as it was, for the next measure


def scrubbing(browser, folder: Path) -> None:
    from mop.studio.film import compile_film

    program = folder / "hand-640.mop"
    program.write_text((folder / "hand-minute.mop").read_text().replace("RESOLUTION 480, 360", "RESOLUTION 640, 480"))
    p, url = start(folder, program.name)
    try:
        page = opened(browser, url)
        # Frames the page has not fetched ahead of frame 1, each asked for as
        # the page asks for a frame to show, from the request to its picture:
        # first as the page opens (the server still makes the map and tests
        # the film's contacts, the page draws the map), then once it is settled.
        ask = """async (frames) => {
            // A studio of before the frames' socket (--baseline) fetched each frame.
            const ask = window.studio.ask || (async (n) => {
                const r = await fetch(`/api/frame?n=${n}`);
                await r.arrayBuffer();
                return r.ok;
            });
            const out = [];
            for (const n of frames) {
                const t0 = performance.now();
                if (!await ask(n)) throw new Error(`no frame ${n}`);
                out.push(performance.now() - t0);
            }
            return out;
        }"""
        at_open = page.evaluate(ask, random.Random(1973).sample(range(60, 1441), 50))
        page.wait_for_function("() => !window.studio.film.checking && window.studio.film.rows.length > 0",
                               timeout=60_000)
        frames = random.Random(1972).sample(range(60, 1441), 200)
        served = page.evaluate(ask, frames)
        # The same frames over HTTP, in the same page, just after: the route
        # that other clients use, and the page's way before the socket.
        over_http = page.evaluate("""async (frames) => {
            const out = [];
            for (const n of frames) {
                const t0 = performance.now();
                const r = await fetch(`/api/frame?n=${n}`);
                await r.arrayBuffer();
                out.push(performance.now() - t0);
            }
            return out;
        }""", frames)
        # As a hand scrubs: the scrubber moved every 30 ms to a frame far
        # from the last, from the input event to the frame painted on the
        # page, while the page fetches frames ahead of each one it shows.
        felt = page.evaluate("""async (frames) => {
            const canvas = document.getElementById('picture'), scrub = document.getElementById('scrub');
            const out = [];
            for (const n of frames) {
                const painted = new Promise((done) => {
                    const seen = new MutationObserver(() => {
                        if (canvas.dataset.frame === String(n)) { seen.disconnect(); done(); }
                    });
                    seen.observe(canvas, {attributes: true, attributeFilter: ['data-frame', 'data-version']});
                });
                const t0 = performance.now();
                scrub.value = String(n);
                scrub.dispatchEvent(new Event('input', {bubbles: true}));
                await painted;
                out.push(performance.now() - t0);
                await new Promise((r) => setTimeout(r, 30));
            }
            return out;
        }""", random.Random(1440).sample(range(1, 1441), 100))
        film, _, _ = compile_film(program)
        drawn = []
        for n in frames:
            t0 = time.perf_counter()
            film.picture(n)
            drawn.append((time.perf_counter() - t0) * 1000)
        print(f"scrub 640x480     {ms(served)}   (target: every one under 20 ms; "
              f"{sum(1 for s in served if s >= 20)} of {len(served)} were not)")
        print(f"  as it opens     {ms(at_open)}   (the first 50 asked for; "
              f"{sum(1 for s in at_open if s >= 20)} of {len(at_open)} at 20 ms or more)")
        print(f"  drawing alone   {ms(drawn)}   ratio {statistics.median(served) / statistics.median(drawn):.2f}")
        print(f"  over HTTP       {ms(over_http)}   (the same frames fetched, to their bytes; "
              f"{sum(1 for s in over_http if s >= 20)} of {len(over_http)} at 20 ms or more)")
        print(f"  in the page     {ms(felt)}   (the scrubber moved, to the frame painted; "
              f"{sum(1 for s in felt if s >= 20)} of {len(felt)} took 20 ms or more)")
    finally:
        stop(p)


def playback(browser, folder: Path, seconds: float) -> None:
    p, url = start(folder, "hand-minute.mop")
    try:
        page = opened(browser, url)
        advanced, dropped, elapsed = page.evaluate("""(ms) => new Promise((done) => {
            document.getElementById('play').click();
            const t0 = performance.now(), f0 = window.studio.frame;
            setTimeout(() => done([window.studio.frame - f0, window.studio.dropped, performance.now() - t0]), ms);
        })""", seconds * 1000)
        print(f"playback 24 fps   {advanced} frames in {elapsed / 1000:.2f} s "
              f"({advanced / elapsed * 1000:.1f} fps), {dropped} skipped   (target: at most 1 in 10 s)")
    finally:
        stop(p)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--saves", type=int, default=9)
    ap.add_argument("--play", type=float, default=10.0)
    ap.add_argument("--only", default="save,scrub,play", help="which to measure, of save, scrub and play")
    ap.add_argument("--baseline", metavar="REV", help="also measure the studio of this commit, in turn with this tree's")
    ap.add_argument("--rounds", type=int, default=2, help="with --baseline: how many times each is measured")
    ap.add_argument("--driver", choices=("cdp", "playwright"), default="cdp",
                    help="how the page is driven: cdp asks the browser for nothing meanwhile (benchmarks/cdp_page.py)")
    args = ap.parse_args()
    only = set(args.only.split(","))
    from playwright.sync_api import sync_playwright

    global TREE
    folder = Path(tempfile.mkdtemp(prefix="studio-bench-"))
    try:
        trees: list[tuple[str, Path | None]] = [("this tree", None)]
        if args.baseline:
            base = folder / "baseline"
            base.mkdir()
            trees = [(f"baseline {args.baseline}", exported(args.baseline, base)), *trees] * args.rounds
        for name in ("hand.body", "hand-minute.mop"):
            shutil.copy(EXAMPLES / name, folder / name)
        with sync_playwright() as pw:
            browser = cdp_page.Browser(CHROMIUM) if args.driver == "cdp" else \
                pw.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
            for measure in ("save", "scrub", "play"):
                if measure not in only:
                    continue
                for name, tree in trees:
                    TREE = tree  # the studio that start() runs
                    print(f"[{name}, load {os.getloadavg()[0]:.1f}]")
                    if measure == "save":
                        save_to_picture(browser, folder, args.saves)
                    elif measure == "scrub":
                        scrubbing(browser, folder)
                    else:
                        playback(browser, folder, args.play)
            browser.close()
    finally:
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
