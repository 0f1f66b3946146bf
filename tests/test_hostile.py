"""Hostile input, as a user or a fuzzer hands it to `mopc`: every case ends in
our own message at its place (`file:line:col: error: …`, or a byte offset for
bytecode) with exit status 1 — no traceback, no numpy warning, no hang, no
runaway memory, no half-written output. docs/limits.md lists the limits
these cases meet, each tested at the limit and one step past it.

The command line is run as the user runs it, in a process of its own. Its
timeout is a guard against a hang (a FIFO read without a writer used to
block forever), not a measure of speed."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from .conftest import EXAMPLES
from .lsp.waiting import next_published, of_whole_text

# Long enough for a slow shared machine; a hang is what it catches.
HANG_GUARD = 120


def mopc(*args, cwd: Path, stdin: str | None = None, timeout: float = HANG_GUARD) -> subprocess.CompletedProcess:
    """`mopc` in a process of its own; numpy's warnings are shown, never hidden."""
    env = {**os.environ, "PYTHONWARNINGS": "default"}
    return subprocess.run([sys.executable, "-m", "mop", *map(str, args)], cwd=cwd, input=stdin,
                          capture_output=True, text=True, timeout=timeout, env=env,
                          stdin=None if stdin is not None else subprocess.DEVNULL)


def clean(r: subprocess.CompletedProcess) -> None:
    """No traceback and no warning, whatever the exit status."""
    assert "Traceback" not in r.stderr, r.stderr
    assert "Warning" not in r.stderr, r.stderr


def refused(r: subprocess.CompletedProcess, where: str, says: str) -> str:
    """Exit 1, our message at `where` (a regex for `file:line:col`, or the
    start of a message without one) saying `says`; returns the stderr."""
    clean(r)
    assert r.returncode == 1, (r.returncode, r.stderr)
    first = r.stderr.splitlines()[0] if r.stderr else ""
    assert re.match(where, first), r.stderr
    assert says in r.stderr, r.stderr
    return r.stderr


@pytest.fixture
def work(tmp_path: Path) -> Path:
    for name in ("flaps.body", "flaps.motion", "hand.body", "figure2.mop"):
        shutil.copy(EXAMPLES / name, tmp_path / name)
    return tmp_path


# ---------------------------------------------------------------- special files

def _fifo(folder: Path, name: str) -> Path:
    path = folder / name
    os.mkfifo(path)
    return path


SPECIAL = {
    "/dev/zero": ("/dev/zero", "it is a character device; only regular files are read"),
    "a FIFO": ("fifo.body", "it is a FIFO (named pipe); only regular files are read"),
    "a folder": ("sub", "it is a folder; only regular files are read"),
}


@pytest.fixture
def specials(work: Path) -> Path:
    _fifo(work, "fifo.body")
    (work / "sub").mkdir()
    return work


@pytest.mark.parametrize("kind", SPECIAL)
def test_load_in_motion_of_a_special_file_is_refused_at_the_load(specials, kind):
    path, says = SPECIAL[kind]
    (specials / "p.motion").write_text(f'RESOLUTION 64 48\nLOAD "{path}"\nDISPLAY\n')
    refused(mopc("run", "p.motion", cwd=specials), r"p\.motion:2:1: error: cannot read body file", says)


@pytest.mark.parametrize("kind", SPECIAL)
def test_read_of_a_special_file_is_refused_at_the_read(specials, kind):
    path, says = SPECIAL[kind]
    (specials / "p.motion").write_text(f'READ "{path}"\n')
    refused(mopc("run", "p.motion", cwd=specials), r"p\.motion:1:1: error: cannot read MOTION file", says)


@pytest.mark.parametrize("kind", SPECIAL)
def test_load_in_mop_of_a_special_file_is_refused_at_the_path(specials, kind):
    path, says = SPECIAL[kind]
    (specials / "p.mop").write_text(f'LOAD "{path}"\n')
    refused(mopc("check", "p.mop", cwd=specials), r"p\.mop:1:6: error: cannot read body file", says)


@pytest.mark.parametrize("command", ["run", "dis", "check", "asm", "fmt", "compile", "timeline", "contact"])
@pytest.mark.parametrize("kind", SPECIAL)
def test_every_command_refuses_a_special_file_as_its_input(specials, command, kind):
    path, says = SPECIAL[kind]
    extra = {"timeline": ["-o", "map.svg"], "contact": ["--frames", "1", "-o", "s.png"]}.get(command, [])
    refused(mopc(command, path, *extra, cwd=specials), r"error: cannot read", says)


def test_a_nul_byte_in_a_load_path_is_an_error_at_the_path(work):
    (work / "p.mop").write_bytes(b'LOAD "flaps\x00.body"\n')
    refused(mopc("check", "p.mop", cwd=work), r"p\.mop:1:6: error: ", "a file name cannot hold a NUL byte")
    (work / "p.motion").write_bytes(b'LOAD "flaps\x00.body"\n')
    refused(mopc("run", "p.motion", cwd=work), r"p\.motion:1:6: error: ", "hold no quote, newline or NUL")


def test_the_teletype_refuses_special_files_and_goes_on(specials):
    r = mopc("repl", cwd=specials, stdin='LOAD "/dev/zero"\nREAD "fifo.body"\nLOAD "flaps.body"\nANGLE FLAP2 1\n')
    clean(r)
    assert r.returncode == 1  # a piped script with errors
    assert "<teletype>:1:1: error: cannot read body file '/dev/zero': it is a character device" in r.stderr
    assert "<teletype>:2:1: error: cannot read MOTION file 'fifo.body': it is a FIFO" in r.stderr
    assert r.stdout.splitlines() == ["ANGLE FLAP2 1 = 0"]


def test_a_journal_that_is_a_fifo_is_refused(specials):
    _fifo(specials, "log.motion")
    r = mopc("repl", "--log", "log.motion", cwd=specials, stdin="")
    refused(r, r"error: the log 'log\.motion' is not a regular file", "give --log a file to append to")


# ---------------------------------------------------------------- file size

def _comment_file(path: Path, size: int) -> None:
    """A MOTION file of exactly `size` bytes: one comment line."""
    path.write_bytes(b"#" + b"x" * (size - 2) + b"\n")


def test_a_text_file_at_the_size_limit_is_read_and_one_byte_more_is_refused(work):
    from mop.runtime.source import MAX_TEXT_BYTES

    _comment_file(work / "at.motion", MAX_TEXT_BYTES)
    r = mopc("run", "at.motion", cwd=work)
    clean(r)
    assert r.returncode == 0 and "0 frames, 0 instructions" in r.stderr, r.stderr
    _comment_file(work / "past.motion", MAX_TEXT_BYTES + 1)
    refused(mopc("run", "past.motion", cwd=work), r"error: cannot read MOTION file 'past\.motion'",
            "it is larger than 16 MiB, the most MOP reads of a MOTION file")
    (work / "p.mop").write_text('LOAD "big.body"\n')
    _comment_file(work / "big.body", MAX_TEXT_BYTES + 1)
    refused(mopc("check", "p.mop", cwd=work), r"p\.mop:1:6: error: cannot read body file 'big\.body'",
            "larger than 16 MiB")


def test_a_bytecode_file_past_the_size_limit_is_refused_before_it_is_read(work):
    from mop.runtime.source import MAX_BYTECODE_BYTES

    with open(work / "huge.mob", "wb") as f:  # sparse: no disk is used
        f.truncate(MAX_BYTECODE_BYTES + 1)
    refused(mopc("dis", "huge.mob", cwd=work), r"error: cannot read bytecode file 'huge\.mob'",
            "larger than 64 MiB, the most MOP reads of a bytecode file")
    with open(work / "at.mob", "wb") as f:  # at the limit it is read, and judged by its header
        f.truncate(MAX_BYTECODE_BYTES)
    refused(mopc("dis", "at.mob", cwd=work), r"at\.mob: error: at byte 0: not MOTION bytecode", "1b 4d 4f 42")


# ---------------------------------------------------------------- syntax errors, whatever the parser does

TYPO_BODY = "NAME=A\nPOINTS\n1 0 0 0\n2 1 0 0\n3 0 1 0\nAXIS 1 1 2 3F\nEND A\n"


@pytest.mark.parametrize("body, where", [(TYPO_BODY, "6:13"), ("AXIS 1 1F", "1:9")], ids=["in an object", "9 bytes"])
def test_a_typo_in_a_body_is_our_message_in_every_tool(work, body, where):
    """lark 1.3.1's match_examples raised TypeError on these (a debug message
    formatted with %d and a parser state)."""
    (work / "typo.body").write_text(body)
    (work / "p.mop").write_text('LOAD "typo.body"\n')
    (work / "p.motion").write_text('LOAD "typo.body"\n')
    said = rf"typo\.body:{where}: error: unexpected 'F'"
    refused(mopc("check", "p.mop", cwd=work), said, "^")
    refused(mopc("compile", "p.mop", cwd=work), said, "^")
    refused(mopc("run", "p.motion", cwd=work), said, "^")
    r = mopc("repl", "typo.body", cwd=work, stdin="")
    refused(r, said, "^")
    r = mopc("repl", cwd=work, stdin='LOAD "typo.body"\nLOAD "flaps.body"\nANGLE FLAP2 1\n')
    clean(r)
    assert re.search(said, r.stderr) and r.stdout.splitlines() == ["ANGLE FLAP2 1 = 0"]
    assert not (work / "p.mob").exists()


# ---------------------------------------------------------------- the language server

import pytest_lsp  # noqa: E402
from lsprotocol import types  # noqa: E402
from pygls.uris import from_fs_path  # noqa: E402
from pytest_lsp import ClientServerConfig, LanguageClient, client_capabilities  # noqa: E402


@pytest_lsp.fixture(scope="module", config=ClientServerConfig(server_command=[sys.executable, "-m", "mop", "lsp"]))
async def editor(lsp_client: LanguageClient, tmp_path_factory):
    root = tmp_path_factory.mktemp("editor").resolve()
    lsp_client.root = root
    await lsp_client.initialize_session(types.InitializeParams(
        capabilities=client_capabilities("visual-studio-code"), root_uri=from_fs_path(str(root))))
    yield
    await lsp_client.shutdown_session()


async def _diagnostics(client: LanguageClient, path: Path, text: str) -> list[types.Diagnostic]:
    uri = from_fs_path(str(path))
    client.text_document_did_open(types.DidOpenTextDocumentParams(
        text_document=types.TextDocumentItem(uri=uri, language_id="mop", version=1, text=text)))
    params = await next_published(client, lambda p: p.uri == uri and of_whole_text(p.diagnostics))
    return list(params.diagnostics)


@pytest.mark.asyncio(loop_scope="module")
async def test_the_language_server_reports_special_files_and_body_typos_at_the_load(editor):
    root = editor.root
    os.mkfifo(root / "fifo.body")
    (root / "typo.body").write_text(TYPO_BODY)
    text = 'LOAD "/dev/zero"\nLOAD "fifo.body"\nLOAD "typo.body"\n'
    found = await _diagnostics(editor, root / "p.mop", text)
    by_line = {d.range.start.line: d.message for d in found}
    assert "it is a character device" in by_line[0]
    assert "it is a FIFO (named pipe)" in by_line[1]
    # The body's own error is published for the body; the program is told too.
    body_uri = from_fs_path(str(root / "typo.body"))
    while not editor.diagnostics.get(body_uri):
        await editor.wait_for_notification(types.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
    assert "unexpected 'F'" in editor.diagnostics[body_uri][0].message
    # The server is still there and answers.
    assert await _diagnostics(editor, root / "q.mop", 'LOAD "typo2.body"\n')


# ---------------------------------------------------------------- many errors, long lines, long chains

def test_twenty_thousand_bad_motion_lines_are_all_found_and_fifty_are_shown(work):
    (work / "bad.motion").write_text("MOVE A 1 2 ,,\n" * 20_000)
    err = refused(mopc("run", "bad.motion", cwd=work), r"bad\.motion:1:13: error: ",
                  "error: 19,950 more errors not shown (20,000 in all)")
    assert err.count(": error: ") == 50 and len(err) < 10_000


@pytest.mark.parametrize("count, trailer", [(50, None), (51, "error: 1 more error not shown (51 in all)")],
                         ids=["at the limit", "one past"])
def test_a_report_shows_fifty_errors_and_counts_the_rest(work, count, trailer):
    (work / "bad.motion").write_text("ROTATE\n" * count)
    err = refused(mopc("asm", "bad.motion", cwd=work), r"bad\.motion:1:1: error: ROTATE expects", "")
    assert err.count("error: ROTATE expects") == 50
    assert (trailer in err) if trailer else ("not shown" not in err)
    assert not (work / "bad.mob").exists()


@pytest.mark.parametrize("suffix, command", [(".mop", "check"), (".motion", "run")])
def test_a_line_of_junk_gives_a_short_report(work, suffix, command):
    """10 KB of '@' once wrote 150 MB of diagnostics: an error a character,
    each quoting the whole line."""
    (work / f"junk{suffix}").write_text("@" * 10_000 + "\n" + "#" * 60_000 + "@\n")
    err = refused(mopc(command, f"junk{suffix}", cwd=work), rf"junk{re.escape(suffix)}:1:1: error: ", "")
    assert len(err) < 2_000, len(err)
    quoted = [line for line in err.splitlines() if line.startswith("    @")]
    assert quoted and all(len(line) <= 4 + 160 + 1 for line in quoted)
    assert quoted[0].endswith("…")


def _chain(n: int, cycle: bool) -> str:
    lines = []
    for i in range(n):
        lines += [f"NAME=O{i}", *([f"FATHER=O{(i - 1) % n}"] if i or cycle else []),
                  "POINTS", "1 0 0 0", "2 1 0 0", "3 0 1 0", "POLYGONS", "1 2 3", f"END O{i}"]
    return "\n".join(lines) + "\n"


def test_a_chain_of_five_thousand_objects_loads_and_a_cycle_of_them_is_one_error(work):
    """The father-cycle check was cubic in the length of the chain."""
    (work / "chain.body").write_text(_chain(5000, cycle=False))
    # Through MOTION: the objects of this chain all lie in one place, and a
    # MOP program's check would go on to report every pair of them touching.
    (work / "p.motion").write_text('LOAD "chain.body"\nMOVE O4999 1 0 0\nWHERE O4999\n')
    r = mopc("run", "p.motion", cwd=work)
    clean(r)
    assert r.returncode == 0 and r.stdout.startswith("WHERE O4999 = MOVE 1 0 0"), r.stderr
    (work / "cycle.body").write_text(_chain(5000, cycle=True))
    (work / "q.mop").write_text('LOAD "cycle.body"\n')
    err = refused(mopc("check", "q.mop", cwd=work), r"cycle\.body:2:8: error: father cycle: 'O0' → 'O4999' → 'O4998' → "
                  r"'O4997' → … \(4,993 more\) … → 'O3' → 'O2' → 'O1' → 'O0'$", "")
    assert err.count(": error: ") == 1


# ---------------------------------------------------------------- numbers stay finite

@pytest.mark.parametrize("expression, col, says", [
    ("SIN(1e308*10)", 29, "the result is too large: it overflows"),
    ("COS(1e308*10)", 29, "the result is too large: it overflows"),
    ("TAN(-1e308*10)", 29, "the result is too large: it overflows"),
    ('ANGLE("FLAP2", 1e308*10 - 1e308*10)', 40, "the result is too large: it overflows"),
    ("1e999", 25, "the number is too large"),
    ("1e300", 25, "numbers must be finite and at most 1e15 in size"),
])
def test_an_overflow_in_a_program_is_refused_where_it_happens(work, expression, col, says):
    (work / "p.mop").write_text(f'1, 2 ROTATE "FLAP2", 1, {expression}\nLOAD "flaps.body"\n')
    refused(mopc("compile", "p.mop", cwd=work), rf"p\.mop:1:{col}: error: {re.escape(says)}", says)
    assert not (work / "p.mob").exists()


def test_an_axis_number_too_large_is_refused_at_the_number(work):
    (work / "p.mop").write_text('LOAD "flaps.body"\n1, 2 ROTATE "FLAP2", 1e999, 30\n')
    refused(mopc("check", "p.mop", cwd=work), r"p\.mop:2:22: error: the number is too large", "1e999")


def test_concurrent_moves_past_the_limit_are_refused_at_the_statement(work):
    (work / "p.mop").write_text('LOAD "flaps.body"\n1, 10 MOVE "FLAP2", 1e15, 0, 0\n'
                                '5, 10 MOVE "FLAP2", 1e15, 0, 0\n')
    refused(mopc("compile", "p.mop", "--emit", "motion", cwd=work),
            r"p\.mop:3:1: error: this would move 'FLAP2' farther than 1e15 from where it starts",
            "(at frame 7; docs/limits.md)")
    assert not (work / "p.motion").exists()
    # At the limit the film is made, and reads back.
    (work / "q.mop").write_text('LOAD "flaps.body"\n1, 10 MOVE "FLAP2", 1e15, 0, 0\n'
                                '1, 10 ROTATE "FLAP2", 1, -1e15\n')
    r = mopc("compile", "q.mop", "--emit", "motion", cwd=work)
    clean(r)
    assert r.returncode == 0, r.stderr
    r = mopc("run", "q.motion", "--dump-state", "s.jsonl", cwd=work)
    clean(r)
    last = (work / "s.jsonl").read_text().splitlines()[-1]
    assert '"move":[1000000000000000.0,0.0,0.0]' in last and '"1":-1000000000000000.0' in last


def test_a_turn_past_the_limit_on_top_of_the_set_up_is_refused_at_the_timed_statement(work):
    # The set-up's turn of the axis is not running on the frame: the statement that is is blamed.
    (work / "p.mop").write_text('LOAD "flaps.body"\nROTATE "FLAP2", 1, 9e14\n1, 10 ROTATE "FLAP2", 1, 9e14\n')
    refused(mopc("compile", "p.mop", cwd=work),
            r"p\.mop:3:1: error: this would turn axis 1 of 'FLAP2' past 1e15 degrees, the most an angle may be",
            "(at frame 2; docs/limits.md)")
    assert not (work / "p.mob").exists()


def test_a_table_of_huge_values_is_the_same_rate_as_its_shape(work):
    for name, table in (("huge", "1e308, 1e308, 5e307"), ("small", "1, 1, 0.5")):
        (work / f"{name}.mop").write_text(f'LOAD "flaps.body"\nB: TABLE {table}\n1, 10, B ROTATE "FLAP2", 1, 30\n')
        r = mopc("compile", f"{name}.mop", cwd=work)
        clean(r)
        assert r.returncode == 0, r.stderr
    assert (work / "huge.mob").read_bytes() == (work / "small.mob").read_bytes()


@pytest.mark.parametrize("lines, where, says", [
    ("MOVE FLAP2 1e308 0 0\n", "2:12", "numbers must be finite and at most 1e15 in size"),
    ("MOVE FLAP2 1e15 0 0\nMOVE FLAP2 1e15 0 0\n", "3:1", "this would move 'FLAP2' farther than 1e15"),
    ("ROTATE FLAP2 1 -1e15\nROTATE FLAP2 1 -1\n", "3:1", "this would turn axis 1 of 'FLAP2' past 1e15 degrees"),
], ids=["an operand", "a translation", "an angle"])
def test_motion_that_would_leave_the_finite_numbers_is_refused_at_its_line(work, lines, where, says):
    (work / "p.motion").write_text('LOAD "flaps.body"\n' + lines + "DISPLAY\n")
    refused(mopc("run", "p.motion", "--dump-state", "s.jsonl", cwd=work), rf"p\.motion:{where}: error: ", says)
    assert not (work / "s.jsonl").exists()
    r = mopc("repl", cwd=work, stdin='LOAD "flaps.body"\n' + lines + "WHERE FLAP2\n")
    clean(r)
    assert f"<teletype>:{where}: error: " in r.stderr and says in r.stderr
    assert "inf" not in r.stdout and "nan" not in r.stdout


def test_bytecode_with_a_number_past_the_limit_is_refused_at_its_byte(work):
    import struct

    from mop.runtime.bytecode import encode
    from mop.runtime.motion import parse_motion

    data = encode(parse_motion('MOVE "A" 1 0 0\nDISPLAY\n', "p.motion"))
    at = data.index(struct.pack("<d", 1.0))
    (work / "p.mob").write_bytes(data[:at] + struct.pack("<d", 1e16) + data[at + 8:])
    refused(mopc("dis", "p.mob", cwd=work), rf"p\.mob: error: at byte {at}: instruction \d \(MOVE\): "
            "numbers must be finite and at most 1e15 in size", "")


@pytest.mark.parametrize("line, says", [
    ("1 1e999 0 0", "coordinates must be finite and at most 1e15 in size"),
    ("1 1e16 0 0", "coordinates must be finite and at most 1e15 in size"),
    ("9" * 5000 + " 0 0 0", "point numbers run from 1 to 999,999,999"),
], ids=["infinite", "too large", "5,000 digits"])
def test_a_body_point_out_of_range_is_refused_on_its_line(work, line, says):
    (work / "b.body").write_text(f"NAME=A\nPOINTS\n{line}\n2 1 0 0\n3 0 1 0\nEND A\n")
    (work / "p.motion").write_text('LOAD "b.body"\n')
    refused(mopc("run", "p.motion", cwd=work), r"b\.body:3:1: error: ", says)


def test_a_named_position_out_of_range_and_a_source_map_line_of_5000_digits(work):
    (work / "b.body").write_text("NAME=A\nPOINTS\n1 0 0 0\n2 1 0 0\n3 0 1 0\nAXIS 1 1 2 3\nX=1e999\nEND A\n")
    (work / "p.motion").write_text('LOAD "b.body"\n')
    refused(mopc("run", "p.motion", cwd=work), r"b\.body:7:1: error: a named position must be a finite number", "")
    (work / "q.motion").write_text(f"DISPLAY #@ f.mop:{'9' * 5000}:1\n")
    refused(mopc("asm", "q.motion", cwd=work), r"q\.motion:1:9: error: source-map lines and columns run from 1 to",
            "4294967295")


# ---------------------------------------------------------------- pictures, sheets and movies

def test_a_sheet_has_no_more_columns_than_frames(work):
    from PIL import Image

    from mop.runtime.contact import GAP

    r = mopc("contact", "figure2.mop", "--frames", "11", "--columns", "1000000", "-o", "sheet.png", cwd=work)
    clean(r)
    assert r.returncode == 0, r.stderr
    assert Image.open(work / "sheet.png").size[0] == GAP + 11 * (320 + GAP)


def test_a_sheet_past_the_pixel_limit_is_refused_before_a_frame_is_drawn(work):
    refused(mopc("contact", "figure2.mop", "--frames", "11", "--size", "16384x16384", "-o", "sheet.png", cwd=work,
                 timeout=60),
            r"error: a contact sheet of 11 frames of 16384×16384 in 4 columns would be 65,566×49,242 pixels",
            "more than the 268,435,456 (16384×16384) a sheet may have")
    (work / "big.mop").write_text('LOAD "flaps.body"\nRESOLUTION 16384, 16384\n1, 2 ROTATE "FLAP2", 1, 30\n')
    refused(mopc("contact", "big.mop", "--frames", "2", "-o", "sheet.png", cwd=work, timeout=60),
            r"big\.mop: instruction \d+ \(DISPLAY\): error: a contact sheet of 2 frames of 16384×16384", "")
    assert not list(work.glob("*.png")) and not list(work.glob(".*.part"))


@pytest.mark.parametrize("extra, fits", [(0, True), (1, False)], ids=["at the limit", "one past"])
def test_the_sheet_limit_is_its_pixel_count(extra, fits):
    from mop.runtime.contact import GAP, LABEL_HEIGHT, MAX_SHEET_PIXELS, ContactSheet
    from mop.runtime.errors import MopError

    sheet = ContactSheet("s.png", [1], columns=1)
    width = 1000
    height = MAX_SHEET_PIXELS // (GAP + width + GAP) - GAP - LABEL_HEIGHT - GAP
    sheet_w, sheet_h = sheet.size(width, height)
    assert sheet_w * sheet_h <= MAX_SHEET_PIXELS < sheet_w * (sheet_h + 1)
    if fits:
        sheet.check_size(width, height + extra)
    else:
        with pytest.raises(MopError, match="a contact sheet of 1 frames"):
            sheet.check_size(width, height + extra)


@pytest.mark.parametrize("size, fits", [((16240, 16240), True), ((16384, 16128), True),
                                        ((16256, 16256), False), ((16384, 16130), False)])
def test_what_an_mp4_holds(size, fits):
    from mop.runtime.sinks import mp4_problem

    assert (mp4_problem(*size) is None) == fits


def test_an_mp4_too_large_is_refused_before_rendering(work):
    refused(mopc("run", "flaps.motion", "--size", "16384x16384", "-o", "film.mp4", cwd=work, timeout=60),
            r"error: an MP4 cannot hold 16384×16384 pictures", "write PNG frames (out/) or a .gif")
    (work / "big.motion").write_text('LOAD "flaps.body"\nRESOLUTION 16384 16384\nDISPLAY\n')
    refused(mopc("run", "big.motion", "-o", "film.mp4", cwd=work, timeout=60),
            r"big\.motion:3:1: error: an MP4 cannot hold 16384×16384 pictures", "")
    assert not list(work.glob("*.mp4")) and not list(work.glob(".*.part"))


# ---------------------------------------------------------------- interrupted and unwritable outputs

def _parts(folder: Path) -> list[Path]:
    return [p for p in folder.iterdir() if p.name.startswith(".") and ".part" in p.name]


@pytest.mark.parametrize("signame", ["SIGTERM", "SIGHUP"])
@pytest.mark.parametrize("output", ["film.mp4", "film.gif", "frames/"])
def test_a_render_stopped_by_a_signal_leaves_nothing_behind(work, signame, output):
    import signal
    import time

    shutil.copy(EXAMPLES / "hand-minute.mop", work / "hand-minute.mop")
    env = {**os.environ, "PYTHONWARNINGS": "default"}

    def default_disposition():
        # A suite started under nohup hands its children SIGHUP ignored, and
        # mopc rightly keeps a signal it finds ignored so: give the render the
        # default, as a terminal would.
        signal.signal(getattr(signal, signame), signal.SIG_DFL)

    process = subprocess.Popen([sys.executable, "-m", "mop", "run", "hand-minute.mop", "-o", output], cwd=work,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                               preexec_fn=default_disposition)
    deadline = time.monotonic() + HANG_GUARD
    while not _parts(work) and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)  # until the render has begun writing
    assert _parts(work), "the render never began"
    process.send_signal(getattr(signal, signame))
    _, err = process.communicate(timeout=HANG_GUARD)
    assert process.returncode == 128 + getattr(signal, signame), err
    assert "Traceback" not in err and f"mopc: stopped by {signame}; no output was left half-written" in err
    assert _parts(work) == [] and not (work / output).exists()


@pytest.mark.parametrize("option", [["-o", "nowhere/film.gif"], ["-o", "nowhere/still.png", "--frames", "1:1"],
                                    ["-o", "nowhere/film.mp4"], ["-o", "nowhere/frames/"],
                                    ["--dump-state", "nowhere/s.jsonl"], ["--dump-state", "sub"]])
def test_an_output_that_cannot_be_written_is_said_before_the_run(work, option):
    (work / "sub").mkdir()
    r = mopc("run", "flaps.motion", *option, cwd=work)
    refused(r, r"error: cannot write '(nowhere/|sub)", "")
    assert r.stdout == ""  # flaps.motion answers queries as it runs: it never ran


def test_a_sheet_that_cannot_be_written_is_said_before_a_frame_is_drawn(work):
    refused(mopc("contact", "figure2.mop", "--frames", "11", "-o", "nowhere/sheet.png", cwd=work),
            r"error: cannot write 'nowhere/sheet\.png': No such file or directory", "")


# ---------------------------------------------------------------- fmt -i edits the file, or refuses

UNFORMATTED = 'LOAD "flaps.body"\n1,2   ROTATE "FLAP2",1,30\n'
FORMATTED = 'LOAD "flaps.body"\n1, 2 ROTATE "FLAP2", 1, 30\n'


def test_fmt_in_place_through_a_link_rewrites_the_file_it_names_and_keeps_its_mode(work):
    (work / "real.mop").write_text(UNFORMATTED)
    (work / "real.mop").chmod(0o640)
    (work / "link.mop").symlink_to("real.mop")
    r = mopc("fmt", "-i", "link.mop", cwd=work)
    clean(r)
    assert r.returncode == 0 and "wrote link.mop (formatted)" in r.stderr
    assert (work / "link.mop").is_symlink() and os.readlink(work / "link.mop") == "real.mop"
    assert (work / "real.mop").read_text() == FORMATTED
    assert (work / "real.mop").stat().st_mode & 0o777 == 0o640


def test_fmt_in_place_refuses_a_hard_linked_file(work):
    (work / "a.mop").write_text(UNFORMATTED)
    os.link(work / "a.mop", work / "b.mop")
    refused(mopc("fmt", "-i", "a.mop", cwd=work), r"error: 'a\.mop' has 2 names \(hard links\)", "mopc fmt a.mop >")
    assert (work / "a.mop").read_text() == UNFORMATTED and (work / "a.mop").stat().st_nlink == 2


def test_fmt_in_place_refuses_a_read_only_file(work):
    (work / "a.mop").write_text(UNFORMATTED)
    (work / "a.mop").chmod(0o444)
    refused(mopc("fmt", "-i", "a.mop", cwd=work), r"error: 'a\.mop' is read-only", "make it writable first")
    assert (work / "a.mop").read_text() == UNFORMATTED and (work / "a.mop").stat().st_mode & 0o777 == 0o444


# ---------------------------------------------------------------- the teletype's journal replays its session

def _frames_of(r: subprocess.CompletedProcess) -> list[str]:
    return re.findall(r"^frame \d+: \S+", r.stdout, re.M)


def test_a_read_that_fails_halfway_is_journalled_as_what_it_did(work):
    (work / "half.motion").write_text("ROTATE FLAP2 1 7\nDISPLAY\nROTATE FLAP9 1 3\n")
    r = mopc("repl", "flaps.body", "--log", "j.motion", cwd=work,
             stdin='READ "half.motion"\nANGLE FLAP2 1\nDISPLAY\n')
    clean(r)
    assert "half.motion:3:1: error: unknown object 'FLAP9'" in r.stderr
    assert "the 2 instructions before the error stay done and are journalled" in r.stderr
    assert _frames_of(r) == ["frame 1: display_0001.png", "frame 2: display_0002.png"]
    session = [line for line in r.stdout.splitlines() if not line.startswith("frame ")]
    replay = mopc("run", "j.motion", cwd=work)
    clean(replay)
    assert replay.stdout.splitlines() == session == ["ANGLE FLAP2 1 = 7"]
    assert "j.motion: 2 frames" in replay.stderr
    # A second session goes on from exactly there.
    again = mopc("repl", "--log", "j.motion", cwd=work, stdin="ANGLE FLAP2 1\n")
    assert "going on from 1 earlier session (2 frames)" in again.stderr
    assert again.stdout.splitlines() == ["ANGLE FLAP2 1 = 7"]


def test_a_read_in_a_subfolder_that_fails_halfway_journals_its_paths_from_the_log(work):
    (work / "sub").mkdir()
    shutil.copy(work / "flaps.body", work / "sub" / "flaps.body")
    (work / "sub" / "half.motion").write_text('LOAD "flaps.body"\nROTATE FLAP2 1 5\nREAD "nothing.motion"\n')
    (work / "logs").mkdir()
    r = mopc("repl", "--log", "logs/j.motion", cwd=work, stdin='READ "sub/half.motion"\nANGLE FLAP2 1\n')
    clean(r)
    assert "cannot read MOTION file 'sub/nothing.motion'" in r.stderr
    assert 'LOAD "../sub/flaps.body"' in (work / "logs" / "j.motion").read_text()
    replay = mopc("run", "logs/j.motion", cwd=work)
    clean(replay)
    assert replay.returncode == 0 and replay.stdout.splitlines() == ["ANGLE FLAP2 1 = 5"]


def test_a_display_that_fails_uses_up_no_frame_number(work, monkeypatch):
    import io

    from mop import repl
    from mop.runtime.errors import MopError

    real, failures = repl.Display.frame, iter([True])

    def frame(self, frame):
        if next(failures, False):
            raise MopError("the picture cannot be saved")
        real(self, frame)

    monkeypatch.setattr(repl.Display, "frame", frame)
    monkeypatch.chdir(work)
    out, err = io.StringIO(), io.StringIO()
    repl.run([work / "flaps.body"], work / "j.motion", ["DISPLAY", "ROTATE FLAP2 1 30", "DISPLAY"], out=out, err=err,
             folder=work)
    assert "the picture cannot be saved" in err.getvalue()
    assert out.getvalue().splitlines() == ["frame 1: display_0001.png"]
    replay = mopc("run", "j.motion", cwd=work)
    assert "j.motion: 1 frame," in replay.stderr, replay.stderr


# ---------------------------------------------------------------- exit status

@pytest.mark.parametrize("args, says", [
    (["run", "flaps.motion", "--size", "100000x100000"], "argument --size: expected WxH, each from 1 to 16384"),
    (["run", "flaps.motion", "--frames", "5:3"], "argument --frames: expected A:B with 1 <= A <= B"),
    (["run", "flaps.motion", "--no-such-option"], "unrecognized arguments: --no-such-option"),
])
def test_a_usage_error_exits_2_with_the_usage_as_docs_cli_md_says(work, args, says):
    r = mopc(*args, cwd=work)
    clean(r)
    assert r.returncode == 2 and r.stderr.startswith("usage: mopc") and says in r.stderr, r.stderr
    assert "| 2 | a usage error" in (Path(__file__).resolve().parent.parent / "docs" / "cli.md").read_text()


def test_instructions_are_counted_from_1_by_the_loader_and_at_run_time_alike(work):
    """Instruction n is line n of `mopc dis`: the loader once counted from 0."""
    from mop.runtime.bytecode import HEADER_SIZE, encode
    from mop.runtime.motion import parse_motion

    program = parse_motion('LOAD "flaps.body"\nDISPLAY\nROTATE FLAP9 1 30\n', "p.motion")
    data = encode(program)
    (work / "run.mob").write_bytes(data)
    at_run = refused(mopc("run", "run.mob", cwd=work), r"run\.mob: instruction 3 \(ROTATE\): error: unknown object", "")
    assert mopc("dis", "run.mob", cwd=work).stdout.splitlines()[2].startswith("ROTATE FLAP9")
    bad = bytearray(data)
    bad[HEADER_SIZE + 8 * 1 + 4 * 2] = 0  # after 1 number and 2 words: the one byte operand, ROTATE's axis
    (work / "load.mob").write_bytes(bytes(bad))
    at_load = refused(mopc("dis", "load.mob", cwd=work), r"load\.mob: error: at byte \d+: instruction 3 \(ROTATE\): "
                      "axis numbers run from 1 to 255", "")
    assert "instruction 3" in at_run and "instruction 3" in at_load


def test_objects_far_apart_are_framed_without_a_word_about_the_far_plane(work):
    """An object moved to infinity was reported as "far plane must be finite, not nan"."""
    (work / "far.motion").write_text('LOAD "flaps.body"\nMOVE FLAP2 1e15 1e15 1e15\nMOVE FLAP1 -1e15 -1e15 -1e15\n'
                                     "DISPLAY\nROTATE FLAP2 1 1e15\nDISPLAY\n")
    r = mopc("run", "far.motion", "-o", "frames/", "--dump-state", "s.jsonl", cwd=work)
    clean(r)
    assert r.returncode == 0, r.stderr
    assert "nan" not in (work / "s.jsonl").read_text() and "Infinity" not in (work / "s.jsonl").read_text()


def test_a_linked_program_takes_its_paths_from_the_file_it_points_to(work):
    (work / "real").mkdir()
    (work / "links").mkdir()
    shutil.move(work / "flaps.motion", work / "real" / "flaps.motion")
    shutil.move(work / "flaps.body", work / "real" / "flaps.body")
    (work / "real" / "p.mop").write_text('LOAD "flaps.body"\n1, 2 ROTATE "FLAP2", 1, 30\n')
    (work / "links" / "flaps.motion").symlink_to("../real/flaps.motion")
    (work / "links" / "p.mop").symlink_to("../real/p.mop")
    r = mopc("run", "links/flaps.motion", cwd=work)
    clean(r)
    assert r.returncode == 0 and r.stdout.startswith("ANGLE FLAP2 1 = 0"), r.stderr
    r = mopc("compile", "links/p.mop", "-o", "p.mob", cwd=work)
    clean(r)
    assert r.returncode == 0, r.stderr
    assert mopc("dis", "p.mob", cwd=work).stdout.startswith('LOAD "real/flaps.body"')


# ---------------------------------------------------------------- nesting, at the limit and past it

def _expression(kind: str, n: int) -> str:
    """An expression nested n deep."""
    return {"sum": lambda: "+".join(["1"] * (n + 1)), "sin": lambda: "SIN(" * n + "1" + ")" * n,
            "neg": lambda: "-" * n + "1", "pow": lambda: "^".join(["1"] * (n + 1))}[kind]()


def _groups(n: int) -> str:
    return "G: BEGIN\n" + "BEGIN\n" * (n - 1) + 'ROTATE "FLAP2", 1, 1\n' + "END\n" * n


@pytest.mark.parametrize("kind", ["sum", "sin", "neg", "pow"])
def test_an_expression_nested_to_the_limit_works_in_every_tool(work, kind):
    from mop.parse import MAX_NESTING

    (work / "p.mop").write_text(f'LOAD "flaps.body"\n1, 2 ROTATE "FLAP2", 1, {_expression(kind, MAX_NESTING)}\n')
    for args in (["check", "p.mop"], ["compile", "p.mop"], ["fmt", "p.mop"], ["timeline", "p.mop", "-o", "m.svg"]):
        r = mopc(*args, cwd=work)
        clean(r)
        assert r.returncode == 0, (args, r.stderr)


@pytest.mark.parametrize("kind", ["sum", "sin", "neg", "pow"])
@pytest.mark.parametrize("depth", [101, 2000], ids=["one past", "far past"])
def test_an_expression_nested_past_the_limit_is_one_error_at_its_line(work, kind, depth):
    (work / "p.mop").write_text(f'LOAD "flaps.body"\n1, 2 ROTATE "FLAP2", 1, {_expression(kind, depth)}\n'
                                '1, 2 ROTATE "FLAP2", 1, 1\n')
    for command in ("check", "compile", "fmt"):
        err = refused(mopc(command, "p.mop", cwd=work), r"p\.mop:2:\d+: error: an expression may hold at most 100 "
                      "operations and functions one inside another", "docs/limits.md")
        assert err.count(": error: ") == 1


def test_groups_nest_to_the_limit_and_one_deeper_is_an_error_at_that_begin(work):
    (work / "ok.mop").write_text('LOAD "flaps.body"\n' + _groups(100) + "1, 2 G\n")
    for args in (["compile", "ok.mop"], ["fmt", "ok.mop"], ["timeline", "ok.mop", "-o", "m.svg"]):
        r = mopc(*args, cwd=work)
        clean(r)
        assert r.returncode == 0, (args, r.stderr)
    for n in (101, 1000):
        (work / "deep.mop").write_text('LOAD "flaps.body"\n' + _groups(n) + "1, 2 G\n")
        err = refused(mopc("check", "deep.mop", cwd=work), r"deep\.mop:102:1: error: groups may nest at most 100 deep",
                      "this BEGIN goes deeper")
        assert err.count(": error: ") == 1


def test_a_chain_of_five_thousand_globals_is_evaluated(work):
    text = "A0 = 1\n" + "".join(f"A{i} = A{i - 1} + 1\n" for i in range(1, 5000))
    (work / "p.mop").write_text('LOAD "flaps.body"\n' + text + '1, 2 ROTATE "FLAP2", 1, A4999 / 1000\n')
    r = mopc("compile", "p.mop", "--emit", "motion", "-o", "-", cwd=work)
    clean(r)
    assert r.returncode == 0 and "ROTATE FLAP2 1 2.5\n" in r.stdout, r.stderr
    (work / "q.mop").write_text(text.replace("A0 = 1", "A0 = A4999") + '1, 2 ROTATE "FLAP2", 1, A7\nLOAD "flaps.body"\n')
    refused(mopc("check", "q.mop", cwd=work), r"q\.mop:1:1: error: the globals depend on each other in a cycle: "
            r"A0 → A4999 → A4998", "A1 → A0")


def _read_chain(folder: Path, nested: int) -> None:
    for i in range(nested + 1):
        head = 'LOAD "flaps.body"\n' if i == 0 else ""
        (folder / f"r{i}.motion").write_text(head + (f'READ "r{i + 1}.motion"\n' if i < nested else "ANGLE FLAP2 1\n"))


def test_read_nests_to_the_limit_and_one_deeper_is_an_error_at_that_read(work):
    from mop.runtime.vm import MAX_READ_DEPTH

    _read_chain(work, MAX_READ_DEPTH)
    r = mopc("run", "r0.motion", cwd=work)
    clean(r)
    assert r.returncode == 0 and r.stdout == "ANGLE FLAP2 1 = 0\n", r.stderr
    for nested in (MAX_READ_DEPTH + 1, 2000):
        for p in work.glob("r*.motion"):
            p.unlink()
        _read_chain(work, nested)
        refused(mopc("run", "r0.motion", cwd=work), rf"r{MAX_READ_DEPTH}\.motion:1:1: error: READ may nest files at "
                f"most {MAX_READ_DEPTH} deep", "this READ goes deeper")


@pytest.mark.asyncio(loop_scope="module")
async def test_the_language_server_reports_deep_nesting_and_goes_on(editor):
    root = editor.root
    shutil.copy(EXAMPLES / "flaps.body", root / "flaps.body")
    text = ('LOAD "flaps.body"\n1, 2 ROTATE "FLAP2", 1, ' + _expression("sin", 2000) + "\n" + _groups(1000)
            + "1, 2 G\n")
    found = await _diagnostics(editor, root / "deep.mop", text)
    messages = sorted(d.message for d in found)
    assert len(messages) == 2, messages
    assert messages[0].startswith("an expression may hold at most 100 operations")
    assert messages[1].startswith("groups may nest at most 100 deep")
    assert await _diagnostics(editor, root / "next.mop", 'LOAD "nothing.body"\n')


# ---------------------------------------------------------------- calls within calls: the expansion's steps

def _doubling_groups(levels: int, leaf: str) -> str:
    """`levels` labelled groups, each calling the next twice over its own
    frames: 2^levels leaves, each `leaf` (a member of the last group)."""
    lines = ['LOAD "flaps.body"']
    for i in range(levels):
        lines += [f"G{i}: BEGIN", f"  FIRST, LAST G{i + 1}", f"  FIRST, LAST G{i + 1}", "END"]
    lines += [f"G{levels}: BEGIN", *([f"  {leaf}"] if leaf else []), "END", "1, 100 G0"]
    return "\n".join(lines) + "\n"


# Found by fuzzing: each hung check, compile, run and the language server, or
# made a million instances in a minute and a gigabyte before a traceback.
RUNAWAY = {
    "a routine calling itself twice": ('LOAD "flaps.body"\nW: BEGIN\n  FIRST, LAST ROTATE "FLAP2", 1, 1\n'
                                       "  FIRST+1, LAST W\n  FIRST+2, LAST W\nEND\n1, 100 W\n", 7, "W ×"),
    "twenty groups calling the next twice": (_doubling_groups(20, 'FIRST, LAST ROTATE "FLAP2", 1, 1'), 85,
                                             "G0 calls G1 calls G2 calls G3 calls … calls G"),
    "the leaf an empty group": (_doubling_groups(20, ""), 84, "G0 calls G1 calls G2 calls G3 calls … calls G"),
    "the leaf outside its call's frames": (_doubling_groups(20, 'FIRST+200, LAST+200 ROTATE "FLAP2", 1, 1'), 85,
                                           "G0 calls G1 calls G2 calls G3 calls … calls G"),
}


@pytest.mark.parametrize("case", RUNAWAY)
def test_a_program_that_expands_without_end_is_one_error_naming_its_calls(work, case):
    text, line, chain = RUNAWAY[case]
    (work / "p.mop").write_text(text)
    err = refused(mopc("check", "p.mop", cwd=work), rf"p\.mop:{line}:1: error: the program expands past 500,000 "
                  r"steps \(docs/limits\.md\) in the calls ", chain)
    assert err.count(": error: ") == 1
    assert "a routine that calls routines twice or more doubles the work at each level" in err


def test_compile_and_run_of_a_runaway_program_say_so_and_write_nothing(work):
    text, line, _ = RUNAWAY["a routine calling itself twice"]
    (work / "p.mop").write_text(text)
    for args in (["compile", "p.mop", "-o", "p.mob"], ["run", "p.mop", "-o", "film.gif"],
                 ["timeline", "p.mop", "-o", "map.svg"]):
        err = refused(mopc(*args, cwd=work), rf"p\.mop:{line}:1: error: the program expands past 500,000 steps",
                      "in the calls W ×")
        assert err.count(": error: ") == 1, args
    assert sorted(p.name for p in work.iterdir() if p.suffix in (".mob", ".gif", ".svg")) == []


def _program_of_steps(steps: int, levels: int = 18) -> str:
    """A program that expands in exactly `steps` steps: calls into a tree of
    groups, each calling the next twice, down to an empty one. A call of the
    group k levels above the bottom takes 2^(k+2) - 2 steps (itself, its
    group, and the calls and groups below); plain statements make up the rest."""
    lines = ['LOAD "flaps.body"']
    for i in range(levels):
        lines += [f"G{i}: BEGIN", f"  FIRST, LAST G{i + 1}", f"  FIRST, LAST G{i + 1}", "END"]
    lines += [f"G{levels}: BEGIN", "END"]
    left = steps
    for i in range(levels + 1):
        cost = 2 ** (levels - i + 2) - 2
        while left >= cost:
            lines.append(f"1, 2 G{i}")
            left -= cost
    lines += ['1, 2 ROTATE "FLAP2", 1, 1'] * left
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("extra, fits", [(0, True), (1, False)], ids=["at the limit", "one past"])
def test_the_expansion_limit_is_its_count_of_steps(work, extra, fits):
    from mop.expand import MAX_STEPS

    # One step more: one more statement of the known list, the calls as they were.
    (work / "p.mop").write_text(_program_of_steps(MAX_STEPS) + '1, 2 ROTATE "FLAP2", 1, 1\n' * extra)
    r = mopc("check", "p.mop", cwd=work)
    if fits:
        clean(r)
        assert r.returncode == 0, r.stderr
    else:
        clean(r)  # the levels of the tree it does not call are warnings; the error is among them
        assert r.returncode == 1 and re.search(r"^p\.mop:\d+:1: error: the program expands past 500,000 steps",
                                               r.stderr, re.M), r.stderr


@pytest.mark.parametrize("calls, fits", [(100_000, True), (100_001, False)], ids=["at the limit", "one past"])
def test_calls_nest_to_the_limit_and_one_deeper_is_an_error_at_the_call(work, calls, fits):
    from mop.expand import MAX_DEPTH

    assert MAX_DEPTH == 100_000
    # Each call of W calls W again a frame later, until its period is empty: `calls` deep.
    (work / "p.mop").write_text(f'LOAD "flaps.body"\nW: FIRST+1, LAST W\n1, {calls} W\n1, 2 ROTATE "FLAP2", 1, 1\n')
    r = mopc("check", "p.mop", cwd=work)
    if fits:
        clean(r)
        assert r.returncode == 0, r.stderr
    else:
        refused(r, r"p\.mop:2:1: error: runaway recursion: calls of W nest more than 100000 deep", "")


def test_a_few_kilobytes_of_long_periods_check_in_bounded_memory(work):
    """Each length of period once kept its rate's fractions for good: 300
    statements over a million frames, each starting a frame later (12 KB),
    held 2.4 GB of them."""
    (work / "p.mop").write_text('LOAD "flaps.body"\n' + "".join(f'{i}, 1000000, SINE ROTATE "FLAP2", 1, 1\n'
                                                                 for i in range(1, 301)))
    peak = subprocess.run(
        [sys.executable, "-c", "import resource, subprocess, sys; r = subprocess.run(sys.argv[1:], capture_output=True);"
         "print(r.returncode, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)",
         sys.executable, "-m", "mop", "check", "p.mop"], cwd=work, capture_output=True, text=True, timeout=HANG_GUARD)
    status, kilobytes = map(int, peak.stdout.split())
    assert status == 0, peak.stderr
    assert kilobytes < 1024 * 1024, f"{kilobytes / 1024:.0f} MB"


def test_a_tree_of_calls_over_a_million_frames_is_one_error_at_once(work):
    """Within the steps, 2^17 leaves of a million frames each: an hour of the sweep."""
    text = _doubling_groups(17, 'FIRST, LAST ROTATE "FLAP2", 1, 1').replace("1, 100 G0", "1, 1000000 G0")
    (work / "p.mop").write_text(text)
    err = refused(mopc("check", "p.mop", cwd=work), r"p\.mop:73:1: error: the program's statement instances move "
                  r"on more than 500,000,000 frames in all \(docs/limits\.md\) in the calls G0 calls G1 calls G2 ",
                  "calls within calls multiply them")
    assert err.count(": error: ") == 1


@pytest.mark.parametrize("extra, fits", [(0, True), (1, False)], ids=["at the limit", "one past"])
def test_the_frames_of_all_instances_are_bounded(work, extra, fits):
    from mop.expand import MAX_INSTANCE_FRAMES

    whole = MAX_INSTANCE_FRAMES // 1_000_000
    (work / "p.mop").write_text('LOAD "flaps.body"\n' + '1, 1000000 ROTATE "FLAP2", 1, 0.5\n' * whole
                                + '1, 1 ROTATE "FLAP2", 1, 1\n' * extra)
    r = mopc("check", "p.mop", cwd=work)
    if fits:
        clean(r)
        assert r.returncode == 0, r.stderr
    else:
        refused(r, r"p\.mop:\d+:1: error: the program's statement instances move on more than 500,000,000 frames", "")


@pytest.mark.parametrize("rows, fits", [(907, True), (908, False)], ids=["at the limit", "one past"])
def test_an_action_map_as_png_is_at_most_16384_pixels_tall(work, rows, fits):
    from PIL import Image

    (work / "p.mop").write_text('LOAD "flaps.body"\n' + "".join(f'{i}, {i + 1} ROTATE "FLAP2", 1, 1\n'
                                                                 for i in range(1, rows + 1)))
    r = mopc("timeline", "p.mop", "-o", "map.png", cwd=work)
    if fits:
        clean(r)
        assert r.returncode == 0, r.stderr
        assert Image.open(work / "map.png").size[1] == 16_384
    else:
        refused(r, r"error: this action map would be 16,402 pixels tall, and a PNG of it at most 16,384",
                "write it as .svg, or give a smaller --depth")
        assert not (work / "map.png").exists()


def test_a_chain_of_calls_is_written_short():
    from mop.expand import fold_chain

    assert fold_chain(["W"] * 93) == "W ×93"
    assert fold_chain(["MAIN", *["A", "B"] * 40, "C"]) == "MAIN calls (A calls B) ×40 calls C"
    assert fold_chain(["A", "B", "C"]) == "A calls B calls C"
    assert fold_chain([f"G{i}" for i in range(20)]) == \
        "G0 calls G1 calls G2 calls G3 calls … calls G16 calls G17 calls G18 calls G19 (20 calls deep)"


@pytest.mark.asyncio(loop_scope="module")
async def test_the_language_server_reports_a_runaway_program_and_goes_on(editor):
    root = editor.root
    shutil.copy(EXAMPLES / "flaps.body", root / "flaps.body")
    text, line, _ = RUNAWAY["a routine calling itself twice"]
    found = await _diagnostics(editor, root / "runaway.mop", text)
    assert [(d.range.start.line + 1, d.message.split(" in the calls ")[0]) for d in found] == [
        (line, "the program expands past 500,000 steps (docs/limits.md)")]
    assert "W ×" in found[0].message
    assert await _diagnostics(editor, root / "after.mop", 'LOAD "nothing.body"\n')


# ---------------------------------------------------------------- a program's size, a film's length

def test_a_program_at_its_size_limit_is_read_and_one_byte_more_is_refused(work):
    from mop.compile import MAX_PROGRAM_BYTES

    head = b'LOAD "flaps.body"\n1, 2 ROTATE "FLAP2", 1, 30\n'
    (work / "at.mop").write_bytes(head + b"#" + b"x" * (MAX_PROGRAM_BYTES - len(head) - 2) + b"\n")
    assert (work / "at.mop").stat().st_size == MAX_PROGRAM_BYTES
    r = mopc("check", "at.mop", cwd=work)
    clean(r)
    assert r.returncode == 0, r.stderr
    (work / "past.mop").write_bytes((work / "at.mop").read_bytes() + b"\n")
    refused(mopc("check", "past.mop", cwd=work), r"error: cannot read program 'past\.mop': it is larger than 1 MiB",
            "the most MOP reads of a program (docs/limits.md)")


@pytest.mark.parametrize("frames, ok", [(1_000_000, True), (1_000_001, False)], ids=["at the limit", "one past"])
def test_a_film_of_a_million_frames_and_one_more(work, frames, ok):
    (work / "p.mop").write_text(f'LOAD "flaps.body"\nFRAMES {frames}\n1, 10 ROTATE "FLAP2", 1, 30\n')
    (work / "q.mop").write_text(f'LOAD "flaps.body"\n1, {frames} ROTATE "FLAP2", 1, 30\n')
    if ok:
        for name in ("p.mop", "q.mop"):
            r = mopc("check", name, cwd=work)
            clean(r)
            assert r.returncode == 0, r.stderr
    else:
        refused(mopc("check", "p.mop", cwd=work), r"p\.mop:2:8: error: FRAMES is a whole number of frames, "
                "from 1 to 1000000", "")
        refused(mopc("check", "q.mop", cwd=work), r"q\.mop:2:4: error: a film has at most 1000000 frames", "")


# ---------------------------------------------------------------- outputs that are devices or FIFOs

def test_an_output_to_a_device_is_written_through_and_the_device_stays(work):
    """Renaming a temporary file over /dev/stdout would replace the link
    itself (as root, in /dev); devices and FIFOs are written straight into."""
    r = mopc("run", "flaps.motion", "--dump-state", "/dev/stdout", cwd=work)
    clean(r)
    assert r.returncode == 0 and r.stdout.count('{"frame":') == 5, r.stderr
    assert os.path.islink("/dev/stdout") and not list(Path("/dev").glob(".stdout.*"))
    r = mopc("run", "flaps.motion", "--dump-state", "/dev/null", cwd=work)
    clean(r)
    assert r.returncode == 0 and "wrote /dev/null (5 frames)" in r.stderr
    assert Path("/dev/null").is_char_device()


def test_an_output_fifo_is_written_to_its_reader_and_one_without_a_reader_is_refused(work):
    fifo = _fifo(work, "dump.fifo")
    refused(mopc("run", "flaps.motion", "--dump-state", "dump.fifo", cwd=work, timeout=60),
            r"error: cannot write 'dump\.fifo': no program is reading it", "")
    reader = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)  # a reader there before mopc opens it
    try:
        r = mopc("run", "flaps.motion", "--dump-state", "dump.fifo", cwd=work)
        got = os.read(reader, 1 << 20).decode()  # the pipe holds the whole dump (a few KB)
    finally:
        os.close(reader)
    clean(r)
    assert r.returncode == 0 and got.count('{"frame":') == 5, r.stderr


# ---------------------------------------------------------------- names too long to look up

LONG = "x" * 300  # past NAME_MAX (255): the system refuses even to look it up


@pytest.mark.parametrize("args", [
    ["run", "flaps.motion", "-o", LONG + ".gif"],
    ["run", "flaps.motion", "-o", LONG],
    ["run", "flaps.motion", "--dump-state", LONG + ".jsonl"],
    ["asm", "flaps.motion", "-o", LONG + ".mob"],
], ids=["gif", "folder", "dump", "asm"])
def test_an_output_name_too_long_is_refused_before_the_work(work, args):
    """Found by the fuzzing: Path.is_dir raises for such a name, which was a traceback."""
    refused(mopc(*args, cwd=work), r"error: cannot write '" + LONG, "File name too long")
    assert sorted(p.name for p in work.iterdir()) == ["figure2.mop", "flaps.body", "flaps.motion", "hand.body"]


def test_frames_in_a_group_that_cuts_a_motion_is_one_error_at_the_frames(work):
    """Found by the fuzzing: the warning that FRAMES cuts a motion short
    looked for the FRAMES at the top level, and there was none (StopIteration)."""
    (work / "g.mop").write_text('LOAD "flaps.body"\nG: BEGIN\n  FRAMES 8\nEND\n1, 20 ROTATE "FLAP2", 1, 30\n')
    refused(mopc("check", "g.mop", cwd=work), r"g\.mop:3:3: error: FRAMES belongs at the top level of the program",
            "not in a group")


def test_a_field_of_view_too_narrow_to_project_is_an_error_at_its_camera(work):
    """Found by the fuzzing of the renderer: 5e-324 degrees is 0 radians, and
    the projection divided by its tangent (ZeroDivisionError)."""
    (work / "fov.motion").write_text('LOAD "flaps.body"\nCAMERA 0 -10 0 0 0 0 5e-324\nDISPLAY\n')
    refused(mopc("run", "fov.motion", "-o", "fov.png", cwd=work), r"fov\.motion:2:1: error: at frame 1: ",
            "the field of view 5e-324 is too narrow to project")
    assert not (work / "fov.png").exists()
