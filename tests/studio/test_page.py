"""The studio's page end to end, in Chromium: its pictures are `mopc run`'s
pixels, a save shows at once, a broken save keeps the last picture, a drag
rewrites exactly one period and undo puts the file back, play keeps the
film's rate, and a click on a bar goes to its first frame."""

from __future__ import annotations

import numpy as np

from .conftest import EXAMPLES, PROGRAM, Studio, canvas_pixels, go_to, hand_folder, mopc_still, open_settled, open_studio

# Generous, for a loaded machine: the 2 s from save to picture is
# measured by benchmarks/studio_bench.py, not here.
RELOAD_TIMEOUT_MS = 10_000


def test_frame_1_and_frame_700_are_the_pixels_mopc_run_draws(tmp_path, page):
    program = hand_folder(tmp_path, "hand-minute.mop", (EXAMPLES / "hand-minute.mop").read_text())
    s = Studio(tmp_path, program)
    try:
        open_studio(page, s)
        assert page.evaluate("[window.studio.film.frames, window.studio.film.width, window.studio.film.height]") \
            == [1440, 480, 360]
        first = canvas_pixels(page)
        assert np.array_equal(first, mopc_still(tmp_path, program.name, 1, tmp_path / "one.png"))
        go_to(page, 700)
        assert page.inner_text("#counter") == "frame 700 / 1440"
        at_700 = canvas_pixels(page)
        assert np.array_equal(at_700, mopc_still(tmp_path, program.name, 700, tmp_path / "seven.png"))
        assert not np.array_equal(first, at_700)
    finally:
        s.stop()


def test_flat_and_wire_are_the_pixels_of_mopc_run_shading(studio, page):
    open_studio(page, studio)
    go_to(page, 60)
    for look in ("flat", "wire"):
        page.select_option("#shading", look)
        page.wait_for_function("() => window.studio.shown === 60 && document.getElementById('shading').value !== ''")
        page.wait_for_timeout(300)  # the picture of the new look replaces the old one when it comes
        import subprocess
        import sys

        from PIL import Image

        out = studio.folder / f"{look}.png"
        done = subprocess.run([sys.executable, "-m", "mop", "run", "prog.mop", "--frames", "60:60", "--shading", look,
                               "-o", str(out)], cwd=studio.folder, capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stderr
        assert np.array_equal(canvas_pixels(page), np.asarray(Image.open(out).convert("RGB")))


def test_a_saved_edit_shows_the_new_film_and_keeps_the_playhead(studio, page):
    open_studio(page, studio)
    go_to(page, 90)
    before = page.evaluate("window.studio.film.film_version")
    studio.program.write_text(PROGRAM.replace('"PALM", 1, 90', '"PALM", 1, 30'))
    page.wait_for_function("(v) => window.studio.drawnVersion > v && window.studio.shown === 90", arg=before,
                           timeout=RELOAD_TIMEOUT_MS)
    assert page.inner_text("#counter") == "frame 90 / 240"
    assert np.array_equal(canvas_pixels(page), mopc_still(studio.folder, "prog.mop", 90, studio.folder / "new.png"))


def test_a_saved_body_shows_the_new_film(studio, page):
    open_studio(page, studio)
    go_to(page, 10)
    before = page.evaluate("window.studio.film.film_version")
    body = studio.folder / "hand.body"
    body.write_text(body.read_text().replace("COLOR=", "COLOR=0.2 0.9 0.2\n# was COLOR=", 1))
    page.wait_for_function("(v) => window.studio.drawnVersion > v", arg=before, timeout=RELOAD_TIMEOUT_MS)
    assert np.array_equal(canvas_pixels(page), mopc_still(studio.folder, "prog.mop", 10, studio.folder / "new.png"))


def test_a_broken_save_shows_the_error_with_its_line_and_keeps_the_last_picture(studio, page):
    open_studio(page, studio)
    go_to(page, 100)
    picture = canvas_pixels(page)
    broken = PROGRAM.replace('"PALM", 1, 90', '"PALMM", 1, 90')
    studio.program.write_text(broken)
    page.wait_for_selector("#errors:not([hidden])", timeout=RELOAD_TIMEOUT_MS)
    shown = page.inner_text("#errors")
    assert "prog.mop:3:15: error: unknown object 'PALMM'; did you mean 'PALM'?" in shown
    assert '1, 120 ROTATE "PALMM", 1, 90' in shown  # the line, and a caret under it
    assert "prog.mop: 1 error" in shown
    go_to(page, 100)
    assert np.array_equal(canvas_pixels(page), picture)
    studio.program.write_text(PROGRAM)  # fixed: the errors go
    page.wait_for_selector("#errors[hidden]", state="attached", timeout=RELOAD_TIMEOUT_MS)


CURLING = ('LOAD "hand.body"\nRESOLUTION 160, 120\nCURL(A): BEGIN\n  ROTATE "LITTLE1", 1, A\n'
           '  ROTATE "LITTLE2", 1, A\n  ROTATE "LITTLE3", 1, 0.8 * A\nEND\n1, 40 CURL 100\n41, 60 CURL -100\n')


def test_objects_passing_into_each_other_are_reported_after_the_picture_and_again_after_a_save(tmp_path, page):
    # The test runs in a process of its own after the first picture; a save
    # while it runs starts it again on the new film.
    s = Studio(tmp_path, hand_folder(tmp_path, text=CURLING))
    try:
        open_studio(page, s)
        page.wait_for_function("() => !window.studio.film.checking", timeout=60_000)
        shown = page.inner_text("#errors")
        # The frames are the contact check's business (tests/test_contacts.py); here, that it is reported.
        assert "prog.mop:8:1: warning: " in shown and "LITTLE3 passes into PALM" in shown
        assert "prog.mop: 1 warning" in shown
        assert page.locator("#map .conflict").count() == 1
        before = page.evaluate("window.studio.film.film_version")
        s.program.write_text(CURLING.replace("CURL 100", "CURL 99").replace("CURL -100", "CURL -99"))
        page.wait_for_function("(v) => window.studio.film.film_version > v", arg=before, timeout=RELOAD_TIMEOUT_MS)
        s.program.write_text(CURLING.replace("CURL 100", "CURL 50").replace("CURL -100", "CURL -50"))
        page.wait_for_function("() => window.studio.film.rows.some((r) => r.label === 'CURL 50') "
                               "&& !window.studio.film.checking", timeout=60_000)
        assert page.locator("#errors").is_hidden()
        assert page.locator("#map .conflict").count() == 0
    finally:
        s.stop()


def bar_of(page, line: int):
    """The bar of the top-level row at a line of the program, and its row."""
    row = page.evaluate("(line) => window.studio.film.rows.find((r) => r.line === line)", line)
    return page.locator(f'.bar[data-row="{row["id"]}"]'), row


def test_dragging_a_bars_right_end_rewrites_only_its_period_and_undo_restores_the_file(studio, page):
    open_settled(page, studio)
    original = studio.program.read_bytes()
    bar, row = bar_of(page, 4)
    assert (row["first"], row["last"], row["period"]) == (121, 200, [121, 200])
    px = page.evaluate("window.studio.pxPerFrame")
    box = bar.bounding_box()
    x, y = box["x"] + box["width"] - 1, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + 12 * px, y, steps=6)
    page.mouse.up()
    page.wait_for_function("() => { const r = window.studio.film.rows.find((r) => r.line === 4); "
                           "return r && r.last === 212; }", timeout=RELOAD_TIMEOUT_MS)
    assert studio.program.read_bytes() == original.replace(b"121, 200, SINE", b"121, 212, SINE")
    bar, _ = bar_of(page, 4)
    assert bar.get_attribute("data-last") == "212"

    page.click("#undo")
    page.wait_for_function("() => window.studio.film.rows.find((r) => r.line === 4).last === 200",
                           timeout=RELOAD_TIMEOUT_MS)
    assert studio.program.read_bytes() == original


def test_dragging_a_whole_bar_moves_both_ends(studio, page):
    open_settled(page, studio)
    original = studio.program.read_bytes()
    bar, row = bar_of(page, 3)
    px = page.evaluate("window.studio.pxPerFrame")
    box = bar.bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + 20 * px, y, steps=6)
    page.mouse.up()
    page.wait_for_function("() => window.studio.film.rows.find((r) => r.line === 3).first === 21",
                           timeout=RELOAD_TIMEOUT_MS)
    assert studio.program.read_bytes() == original.replace(b"1, 120 ROTATE", b"21, 140 ROTATE")


def test_a_drag_over_a_file_changed_since_the_page_read_it_writes_nothing(studio, page):
    open_settled(page, studio)
    # Another editor's save, which the page has not read yet.
    page.evaluate("() => { window.studio.film.digest = 'stale'; }")
    bar, row = bar_of(page, 4)
    px = page.evaluate("window.studio.pxPerFrame")
    box = bar.bounding_box()
    before = studio.program.read_bytes()
    x, y = box["x"] + box["width"] - 1, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + 12 * px, y, steps=4)
    page.mouse.up()
    page.wait_for_function("() => window.studio.message.includes('has changed since the page read it')",
                           timeout=RELOAD_TIMEOUT_MS)
    assert studio.program.read_bytes() == before
    page.wait_for_function("() => window.studio.film.digest !== 'stale'")  # read again


def test_play_runs_at_the_films_rate(studio, page):
    open_studio(page, studio)
    # The frame counter over five seconds of the page's own clock, read in an
    # animation frame: the counter moves only there, so a read between two
    # of them (late, when the machine is busy) would see the last one's frame.
    first, last, ms = page.evaluate("""() => new Promise((done) => {
        document.getElementById('play').click();
        const t0 = performance.now(), f0 = window.studio.frame;
        setTimeout(() => requestAnimationFrame((t) => done([f0, window.studio.frame, t - t0])), 5000);
    })""")
    advanced = last - first
    expected = 24 * ms / 1000
    assert abs(advanced - expected) <= 3, (advanced, expected)
    assert abs(advanced - 120) <= 3 + 24 * abs(ms - 5000) / 1000


def test_play_waits_for_the_next_frame_before_its_clock_starts(studio, page):
    # The frame after the playhead slow to come (its request held back 80 ms,
    # two frames' time at 24 a second): play does not skip it, its clock
    # starts when it is in hand.
    page.add_init_script("""(() => {
        const send = WebSocket.prototype.send;
        WebSocket.prototype.send = function (data) {
            const m = JSON.parse(data);
            if (m.n === 151) setTimeout(() => send.call(this, data), 80); else send.call(this, data);
        };
    })();""")
    open_studio(page, studio)
    dropped, shown = page.evaluate("""() => new Promise((done) => {
        const scrub = document.getElementById('scrub');
        scrub.value = '150';
        scrub.dispatchEvent(new Event('input', {bubbles: true}));
        document.getElementById('play').click();
        setTimeout(() => done([window.studio.dropped, window.studio.shown]), 1000);
    })""")
    assert dropped == 0
    assert 160 <= shown <= 175


def test_the_frame_scrubbed_to_is_asked_for_before_any_frame_ahead(studio, page):
    # What the page asks for, as it goes out: frames over the frames' socket
    # (or over HTTP before it opens), and the requests it cancels.
    page.add_init_script("""(() => {
        window.sent = [];
        const send = WebSocket.prototype.send;
        WebSocket.prototype.send = function (data) {
            const m = JSON.parse(data);
            window.sent.push(m.cancel ? {cancel: m.cancel} : {n: m.n, urgent: m.urgent, id: m.id});
            return send.call(this, data);
        };
    })();""")
    open_studio(page, studio)
    # The page fetches the frames ahead of the one it shows, over the socket;
    # a scrubber that moves on must not wait for them.
    page.wait_for_function("() => window.sent.some((m) => m.n === 2 && !m.urgent)", timeout=10_000)
    page.wait_for_function("() => window.studio.shown === window.studio.frame && "
                           "window.sent.some((m) => m.n === 49)", timeout=10_000)
    log = page.evaluate("""() => {
        window.sent.length = 0;
        const scrub = document.getElementById('scrub');
        const asked = [];
        for (const n of [120, 180, 230]) {
            asked.push(`to ${n}`);
            scrub.value = String(n);
            scrub.dispatchEvent(new Event('input', {bubbles: true}));
            asked.push(...window.sent.splice(0).filter((m) => m.n).map((m) => m.n));
        }
        return asked;
    }""")
    assert log == ["to 120", 120, "to 180", 180, "to 230", 230]
    page.wait_for_function("() => window.studio.shown === 230", timeout=10_000)
    # Once the playhead rests, the frames ahead of it are asked for, in order.
    page.wait_for_function("() => window.sent.some((m) => m.n === 240)", timeout=10_000)
    ahead = page.evaluate("window.sent.filter((m) => m.n && !m.urgent).map((m) => m.n)")
    assert ahead == list(range(231, 241))


def test_a_frame_given_up_is_cancelled_on_the_socket(studio, page):
    # Scrubbing on before a frame came: the page tells the server it no longer
    # wants it, and the frames the server has not drawn yet are never drawn.
    page.add_init_script("""(() => {
        window.sent = [];
        const send = WebSocket.prototype.send;
        WebSocket.prototype.send = function (data) { window.sent.push(JSON.parse(data)); return send.call(this, data); };
    })();""")
    open_studio(page, studio)
    page.wait_for_function("() => window.sent.some((m) => m.n === 49)", timeout=10_000)
    sent = page.evaluate("""() => {
        window.sent.length = 0;
        const scrub = document.getElementById('scrub');
        for (const n of [100, 101, 102]) {
            scrub.value = String(n);
            scrub.dispatchEvent(new Event('input', {bubbles: true}));
        }
        return window.sent;
    }""")
    asked = {m["n"]: m["id"] for m in sent if "n" in m}
    assert list(asked) == [100, 101, 102]
    cancelled = {i for m in sent if "cancel" in m for i in m["cancel"]}
    assert cancelled == {asked[100], asked[101]}
    page.wait_for_function("() => window.studio.shown === 102", timeout=10_000)


def test_keys_step_and_jump(studio, page):
    open_studio(page, studio)
    page.keyboard.press("End")
    page.wait_for_function("window.studio.shown === 240")
    page.keyboard.press("ArrowLeft")
    page.wait_for_function("window.studio.shown === 239")
    page.keyboard.press("Home")
    page.wait_for_function("window.studio.shown === 1")
    page.keyboard.press("ArrowRight")
    assert page.inner_text("#counter") == "frame 2 / 240"


def test_play_loops_over_a_marked_range(studio, page):
    open_studio(page, studio)
    go_to(page, 50)
    page.click("#mark-in")
    go_to(page, 60)
    page.click("#mark-out")
    page.check("#loop")
    page.keyboard.press("Home")
    seen = page.evaluate("""() => new Promise((done) => {
        document.getElementById('play').click();
        const frames = new Set();
        const t = setInterval(() => frames.add(window.studio.frame), 10);
        setTimeout(() => { clearInterval(t); done([...frames]); }, 1500);
    })""")
    assert min(seen) >= 50 and max(seen) <= 60 and len(seen) >= 8


def test_clicking_a_bar_goes_to_its_first_frame_and_shows_its_statement(studio, page):
    open_studio(page, studio)
    bar, row = bar_of(page, 4)
    bar.click()
    page.wait_for_function("window.studio.shown === 121")
    assert page.inner_text("#counter") == "frame 121 / 240"
    assert page.inner_text("#statement").startswith('prog.mop:4: 121, 200, SINE POSITION "INDEX1", 1, "CLOSED"')
    bar.hover()
    assert "frames 121–200 (80)" in page.inner_text("#tip")


def test_a_call_folds_open_to_its_parts_with_their_bound_values(tmp_path, page):
    program = hand_folder(tmp_path, "fold.mop", """\
LOAD "hand.body"
RESOLUTION 160, 120
BEND(P1, P2, A): BEGIN
  ROTATE P1, 1, A
  ROTATE P2, 1, 0 * A
END
10, 40 BEND "INDEX1", "INDEX2", 45
""")
    s = Studio(tmp_path, program)
    try:
        open_studio(page, s)
        bar, row = bar_of(page, 7)
        assert row["label"] == 'BEND "INDEX1", "INDEX2", 45'
        # The motion of zero keeps its row, without a bar.
        assert [(c["label"], c["first"]) for c in row["children"]] == [('ROTATE "INDEX1", 1, 45', 10),
                                                                        ('ROTATE "INDEX2", 1, 0', None)]
        page.click(f'.row[data-row="{row["id"]}"] .fold')
        part = page.locator(f'.bar[data-row="{row["children"][0]["id"]}"]')
        part.click()
        page.wait_for_function("window.studio.shown === 10")
        assert page.locator(f'.bar[data-row="{row["children"][1]["id"]}"]').count() == 0
        assert "a part of BEND" in row["children"][0]["fixed"]
    finally:
        s.stop()


def test_a_message_from_the_editor_moves_the_playhead_to_the_statement_at_the_cursor(studio, page):
    open_studio(page, studio)
    page.evaluate("window.postMessage({type: 'cursor', line: 4}, '*')")
    page.wait_for_function("window.studio.shown === 121")
    bar, row = bar_of(page, 4)
    assert "selected" in bar.get_attribute("class")


def drag(page, bar, where: str, frames: int) -> None:
    """Press on a bar's left end, right end or middle and move by `frames` frames' worth of pixels."""
    px = page.evaluate("window.studio.pxPerFrame")
    box = bar.bounding_box()
    x = {"left": box["x"] + 1, "right": box["x"] + box["width"] - 1, "middle": box["x"] + box["width"] / 2}[where]
    y = box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + frames * px, y, steps=6)
    page.mouse.up()


def test_undo_goes_back_a_drag_at_a_time_and_a_fixed_bar_says_why(tmp_path, page):
    program = hand_folder(tmp_path, text=PROGRAM + "N = 30\nN, N + 20 ROTATE \"PALM\", 2, 10\n")
    s = Studio(tmp_path, program)
    try:
        open_settled(page, s)
        original = program.read_bytes()
        bar, _ = bar_of(page, 4)
        drag(page, bar, "left", -21)
        page.wait_for_function("() => window.studio.film.rows.find((r) => r.line === 4).first === 100")
        once = program.read_bytes()
        assert once == original.replace(b"121, 200, SINE", b"100, 200, SINE")
        bar, _ = bar_of(page, 4)
        drag(page, bar, "right", 8)
        page.wait_for_function("() => window.studio.film.rows.find((r) => r.line === 4).last === 208")
        assert program.read_bytes() == original.replace(b"121, 200, SINE", b"100, 208, SINE")

        fixed, row = bar_of(page, 7)
        assert row["fixed"] == "its period is an expression, not frame numbers: edit it in the program"
        drag(page, fixed, "middle", 10)
        page.wait_for_function("() => window.studio.message.startsWith('cannot drag this bar: its period is an expression')")

        page.keyboard.press("Control+z")
        page.wait_for_function("() => window.studio.film.rows.find((r) => r.line === 4).last === 200")
        assert program.read_bytes() == once
        page.click("#undo")
        page.wait_for_function("() => window.studio.film.rows.find((r) => r.line === 4).first === 121")
        assert program.read_bytes() == original
        page.wait_for_function("() => document.getElementById('undo').disabled")
    finally:
        s.stop()
