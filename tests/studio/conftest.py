"""The studio as its user meets it: `mopc studio PROG.mop --no-browser` started
as a process, its address read from what it prints, and Debian's Chromium
driven by Playwright against it (`make browser` installs the browser)."""

from __future__ import annotations

import base64
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
CHROMIUM = os.environ.get("MOP_CHROMIUM", "/usr/bin/chromium")

# A film of 240 frames (ten seconds at 24 a second), small enough to draw fast.
# Its fourth line is the bar the drag tests stretch.
PROGRAM = """\
LOAD "hand.body"
RESOLUTION 160, 120   # small, so that a frame is quick to move
1, 120 ROTATE "PALM", 1, 90
121, 200, SINE POSITION "INDEX1", 1, "CLOSED"
FRAMES 240
"""


class Studio:
    """A running `mopc studio`: its process, address and folder."""

    def __init__(self, folder: Path, program: Path, *extra: str):
        self.folder, self.program = folder, program
        self.process = subprocess.Popen([sys.executable, "-m", "mop", "studio", program.name, "--no-browser", *extra],
                                        cwd=folder, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = self.process.stdout.readline()
        found = re.match(r"studio: (http://127\.0\.0\.1:(\d+)/)", line)
        if not found:
            self.process.kill()
            raise AssertionError(f"mopc studio printed {line!r}; stderr: {self.process.stderr.read()}")
        self.url, self.port = found[1], int(found[2])

    def stop(self) -> None:
        self.process.send_signal(signal.SIGINT)
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()


def hand_folder(folder: Path, name: str = "prog.mop", text: str = PROGRAM) -> Path:
    (folder / "hand.body").write_bytes((EXAMPLES / "hand.body").read_bytes())
    path = folder / name
    path.write_text(text)
    return path


@pytest.fixture
def studio(tmp_path):
    """The studio of PROGRAM, in a folder of its own."""
    s = Studio(tmp_path, hand_folder(tmp_path))
    yield s
    s.stop()


@pytest.fixture(scope="module")
def browser():
    if not os.path.exists(CHROMIUM):
        pytest.skip(f"no browser at {CHROMIUM}: `make browser` installs Debian's Chromium")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield b
        b.close()


@pytest.fixture
def page(browser):
    context = browser.new_context(viewport={"width": 1400, "height": 1000})
    pg = context.new_page()
    yield pg
    context.close()


def open_studio(page, studio: Studio) -> None:
    page.goto(studio.url)
    page.wait_for_function("window.studio && window.studio.film && window.studio.shown === window.studio.frame",
                           timeout=30_000)


def open_settled(page, studio: Studio) -> None:
    """The studio opened, and its film's map placed and contact test done: each
    of those gives the film a new version, which the page reads again — its
    digest of the file too, so a test that sets the digest must come after."""
    open_studio(page, studio)
    page.wait_for_function("() => !window.studio.film.checking && window.studio.film.rows.length > 0",
                           timeout=60_000)


def canvas_pixels(page) -> np.ndarray:
    """The page's canvas as an (H, W, 3) array, read back from the page."""
    data = page.evaluate("""() => {
        const c = document.getElementById('picture');
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let s = '';
        for (let i = 0; i < d.length; i += 0x8000) s += String.fromCharCode.apply(null, d.subarray(i, i + 0x8000));
        return [c.width, c.height, btoa(s)];
    }""")
    w, h, b64 = data
    rgba = np.frombuffer(base64.b64decode(b64), dtype=np.uint8).reshape(h, w, 4)
    return rgba[:, :, :3]


def mopc_still(folder: Path, program: str, frame: int, out: Path) -> np.ndarray:
    """Frame `frame` as `mopc run --frames N:N` draws it."""
    from PIL import Image

    done = subprocess.run([sys.executable, "-m", "mop", "run", program, "--frames", f"{frame}:{frame}", "-o", str(out)],
                          cwd=folder, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return np.asarray(Image.open(out).convert("RGB"))


def go_to(page, frame: int) -> None:
    """Scrub to `frame` as a user does: the scrubber moved, its input event fired."""
    page.evaluate("""(n) => {
        const s = document.getElementById('scrub');
        s.value = String(n);
        s.dispatchEvent(new Event('input', {bubbles: true}));
    }""", frame)
    page.wait_for_function("(n) => window.studio.shown === n", arg=frame, timeout=10_000)
