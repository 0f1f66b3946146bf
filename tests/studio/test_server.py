"""The studio's server as a client meets it over HTTP: it listens on
127.0.0.1, refuses other origins and other hosts, serves only the program's
folder and the bodies it loads, and writes nothing unless a drag asks."""

from __future__ import annotations

import http.client
import json
import struct
import subprocess
import sys

import numpy as np
import pytest

from mop import cli

from .conftest import Studio, hand_folder, mopc_still


def ask(s: Studio, method: str, path: str, body=None, **headers):
    conn = http.client.HTTPConnection("127.0.0.1", s.port, timeout=30)
    data = json.dumps(body).encode() if body is not None else None
    conn.request(method, path, body=data, headers=headers)
    r = conn.getresponse()
    out = r.status, r.read(), dict(r.getheaders())
    conn.close()
    return out


def test_it_listens_on_127_0_0_1_only(studio):
    out = subprocess.run(["ss", "-ltnH", f"sport = :{studio.port}"], capture_output=True, text=True)
    if out.returncode != 0:
        pytest.skip("no ss here")
    assert [line.split()[3] for line in out.stdout.splitlines()] == [f"127.0.0.1:{studio.port}"]


def test_a_frame_is_the_films_raw_pixels(studio, tmp_path):
    status, data, headers = ask(studio, "GET", "/api/frame?n=5")
    assert status == 200
    assert (headers["x-width"], headers["x-height"]) == ("160", "120")
    # The box of the picture that is not background, over the background's colour.
    left, top, w, h = map(int, headers["x-box"].split())
    assert 0 < w * h < 160 * 120 and len(data) == w * h * 3
    picture = np.empty((120, 160, 3), dtype=np.uint8)
    picture[:] = [int(v) for v in headers["x-fill"].split()]
    picture[top:top + h, left:left + w] = np.frombuffer(data, dtype=np.uint8).reshape(h, w, 3)
    assert np.array_equal(picture, mopc_still(studio.folder, studio.program.name, 5, tmp_path / "still.png"))
    assert ask(studio, "GET", "/api/frame?n=241")[0] == 404
    assert ask(studio, "GET", "/api/frame?n=1&shading=gouraud")[0] == 400


def test_other_origins_and_hosts_are_refused(studio, tmp_path):
    before = studio.program.read_bytes()
    status, body, _ = ask(studio, "GET", "/api/film", Origin="http://example.com")
    assert (status, body) == (403, b"requests from http://example.com are refused")
    status, body, _ = ask(studio, "GET", "/api/film", Host=f"rebound.example:{studio.port}")
    assert (status, body) == (403, b"this server answers only at its own address")
    state = json.loads(ask(studio, "GET", "/api/film")[1])
    row = next(r for r in state["rows"] if r["line"] == 4)
    retime = {"row": row["id"], "start": 1, "end": 2, "digest": state["digest"]}
    assert ask(studio, "POST", "/api/retime", retime, Origin="http://example.com")[0] == 403
    assert ask(studio, "POST", "/api/retime", retime)[0] == 403  # no Origin: not from the page
    assert studio.program.read_bytes() == before
    # From the page itself, it is done.
    status, body, _ = ask(studio, "POST", "/api/retime", retime, Origin=f"http://127.0.0.1:{studio.port}")
    assert status == 200, body
    assert studio.program.read_bytes() == before.replace(b"121, 200, SINE", b"1, 2, SINE")


def frames_socket(s: Studio, **headers):
    from websockets.sync.client import connect

    origin = headers.pop("origin", f"http://127.0.0.1:{s.port}")
    return connect(f"ws://127.0.0.1:{s.port}/api/frames", origin=origin, additional_headers=headers,
                   compression=None, max_size=None, open_timeout=30)


def from_socket(message: bytes) -> tuple[dict, bytes]:
    length = struct.unpack("<I", message[:4])[0]
    return json.loads(message[4:4 + length]), message[4 + length:]


def test_frames_over_the_socket_are_the_frames_of_the_http_route(studio):
    with frames_socket(studio) as ws:
        # Asked for together, the urgent one first of those not yet drawn:
        # the server may already be drawing the first it read.
        for i, n in enumerate([5, 6, 7]):
            ws.send(json.dumps({"id": i, "n": n, "urgent": False}))
        ws.send(json.dumps({"id": 9, "n": 100, "urgent": True}))
        got = {}
        for _ in range(4):
            header, rgb = from_socket(ws.recv(timeout=30))
            got[header["id"]] = header, rgb
        for i, n in [(0, 5), (1, 6), (2, 7), (9, 100)]:
            header, rgb = got[i]
            status, data, headers = ask(studio, "GET", f"/api/frame?n={n}")
            assert header["n"] == n and (header["width"], header["height"]) == (160, 120)
            assert " ".join(map(str, header["box"])) == headers["x-box"]
            assert " ".join(map(str, header["fill"])) == headers["x-fill"]
            assert rgb == data
        # A frame that is not in the film, and a shading that does not exist: why, as text.
        ws.send(json.dumps({"id": 10, "n": 241}))
        assert json.loads(ws.recv(timeout=30)) == {"id": 10, "status": 404,
                                                   "error": "frame 241 is not in the film (1 to 240)"}
        ws.send(json.dumps({"id": 11, "n": 1, "shading": "gouraud"}))
        answer = json.loads(ws.recv(timeout=30))
        assert (answer["id"], answer["status"]) == (11, 400) and answer["error"].startswith("shading is one of ")
        # A request cancelled before it is drawn is never answered.
        ws.send(json.dumps({"id": 12, "n": 1, "urgent": False}) + "x")  # not a message: ignored
        ws.send(b"\x00\x01")  # nor are bytes
        for i in range(100, 340):
            ws.send(json.dumps({"id": i, "n": i - 99, "urgent": False}))
        ws.send(json.dumps({"cancel": list(range(110, 340))}))
        ws.send(json.dumps({"id": 50, "n": 50, "urgent": False}))
        answered = []
        while 50 not in answered:
            answered.append(from_socket(ws.recv(timeout=30))[0]["id"])
        assert answered[-1] == 50 and answered[:-1] == sorted(answered[:-1])  # the frames ahead in order
        assert set(range(100, 110)) <= set(answered) and len(answered) < 241  # the cancelled not all drawn


def test_the_frames_socket_refuses_other_origins_and_hosts(studio):
    # The handshake as a browser sends it, but from another site, from no
    # page at all, or to a rebound name: refused before the socket opens.
    handshake = {"Upgrade": "websocket", "Connection": "Upgrade", "Sec-WebSocket-Version": "13",
                 "Sec-WebSocket-Key": "dGhlIHNhbXBsZSBub25jZQ=="}
    page = f"http://127.0.0.1:{studio.port}"
    assert ask(studio, "GET", "/api/frames", **handshake, Origin=page)[0] == 101
    assert ask(studio, "GET", "/api/frames", **handshake, Origin="http://example.com")[0] == 403
    assert ask(studio, "GET", "/api/frames", **handshake)[0] == 403
    assert ask(studio, "GET", "/api/frames", **handshake, Origin=page, Host=f"rebound.example:{studio.port}")[0] == 403


def test_only_the_programs_folder_and_its_bodies_are_served(studio, tmp_path):
    (tmp_path.parent / "secret.txt").write_text("not for the page")
    assert ask(studio, "GET", "/files/hand.body")[0] == 200
    assert ask(studio, "GET", "/files/prog.mop")[1] == studio.program.read_bytes()
    assert ask(studio, "GET", "/files/../secret.txt")[0] == 404
    assert ask(studio, "GET", "/files/%2e%2e/secret.txt")[0] == 404
    assert ask(studio, "GET", "/files//etc/passwd")[0] == 404


def test_a_retime_of_a_bar_that_cannot_be_dragged_says_why(tmp_path):
    s = Studio(tmp_path, hand_folder(tmp_path, text='LOAD "hand.body"\nN = 5\nN, N + 10 ROTATE "PALM", 1, 9\n'))
    try:
        state = json.loads(ask(s, "GET", "/api/film")[1])
        row = next(r for r in state["rows"] if r["line"] == 3)
        status, body, _ = ask(s, "POST", "/api/retime", {"row": row["id"], "start": 1, "end": 2,
                                                         "digest": state["digest"]},
                              Origin=f"http://127.0.0.1:{s.port}")
        assert status == 400
        assert json.loads(body)["error"] == ("this bar cannot be dragged: its period is an expression, "
                                             "not frame numbers: edit it in the program")
    finally:
        s.stop()


def test_without_the_studio_extra_it_says_what_to_install(monkeypatch, capsys, tmp_path):
    import mop.studio

    monkeypatch.setattr(mop.studio, "missing", lambda: ["starlette", "uvicorn"])
    assert cli.main(["studio", str(tmp_path / "p.mop"), "--no-browser"]) == 1
    assert capsys.readouterr().err == "mopc studio needs starlette, uvicorn: pip install 'mop-lang[studio]'\n"


def test_a_program_that_cannot_be_read_is_an_error_before_anything_listens(tmp_path):
    out = subprocess.run([sys.executable, "-m", "mop", "studio", "missing.mop", "--no-browser"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 1
    assert out.stderr == "error: cannot read program 'missing.mop': No such file or directory\n"
    assert out.stdout == ""


def test_a_port_in_use_is_an_error_that_says_so(studio):
    out = subprocess.run([sys.executable, "-m", "mop", "studio", "prog.mop", "--no-browser", "--port", str(studio.port)],
                         cwd=studio.folder, capture_output=True, text=True, timeout=120)
    assert out.returncode == 1
    assert out.stderr == f"error: cannot listen on 127.0.0.1:{studio.port}: Address already in use\n"
    assert out.stdout == ""


def test_a_drag_on_the_map_of_the_last_good_film_writes_nothing_while_the_program_has_errors(studio):
    # The map's places are those of the text it was made from; the file on
    # disk is another (broken) text, which a rewrite at those places would garble.
    import time

    state = json.loads(ask(studio, "GET", "/api/film")[1])
    row = next(r for r in state["rows"] if r["line"] == 4)
    broken = studio.program.read_text().replace('"PALM", 1, 90', '"PALMM", 1, 90').replace("\n", "\n\n", 1)
    studio.program.write_text(broken)
    deadline = time.monotonic() + 30
    while state["ok"] and time.monotonic() < deadline:
        time.sleep(0.05)
        state = json.loads(ask(studio, "GET", "/api/film")[1])
    assert not state["ok"] and [r["line"] for r in state["rows"]].count(4) == 1  # the last good film's map
    status, body, _ = ask(studio, "POST", "/api/retime", {"row": row["id"], "start": 1, "end": 2,
                                                         "digest": state["digest"]},
                          Origin=f"http://127.0.0.1:{studio.port}")
    assert (status, json.loads(body)) == (409, {"error": "'prog.mop' has changed since its map was made; "
                                                         "nothing was written", "changed": True})
    assert studio.program.read_text() == broken
