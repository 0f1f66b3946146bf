"""Pictures out of `mopc run -o` and `mopc contact`: the right files, sizes,
frame counts and pixels, written whole or not at all."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from PIL import Image

from .conftest import EXAMPLES, run_mopc

FLAPS = 'LOAD "flaps.body"\nRESOLUTION 64 48\nDISPLAY\nROTATE FLAP2 1 45\nDISPLAY\nROTATE FLAP2 1 45\nDISPLAY\n'


@pytest.fixture
def work(tmp_path):
    shutil.copy(EXAMPLES / "flaps.body", tmp_path / "flaps.body")
    (tmp_path / "flaps.motion").write_text(FLAPS)
    return tmp_path


def covered(rgb: np.ndarray) -> int:
    return int(np.any(rgb != 0, axis=2).sum())


def test_png_frames_in_a_folder(work):
    r = run_mopc("run", "flaps.motion", "-o", "out/", cwd=work)
    assert r.returncode == 0, r.stderr
    names = sorted(p.name for p in (work / "out").iterdir())
    assert names == [".mopc-frames", "frame_0001.png", "frame_0002.png", "frame_0003.png"]  # and mopc's mark
    assert r.stderr == "wrote out/ (3 frames)\n"
    first = np.asarray(Image.open(work / "out" / "frame_0001.png"))
    assert first.shape == (48, 64, 3)
    assert covered(first) > 100  # the flaps are in the picture
    third = np.asarray(Image.open(work / "out" / "frame_0003.png"))
    assert not np.array_equal(first, third)  # and they moved


def test_frames_and_size_select_what_is_drawn(work):
    r = run_mopc("run", "flaps.motion", "-o", "out/", "--frames", "2:3", "--size", "40x30", cwd=work)
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in (work / "out").glob("frame_*")) == ["frame_0002.png", "frame_0003.png"]
    assert Image.open(work / "out" / "frame_0002.png").size == (40, 30)


def test_shading_override_draws_edges_only(work):
    assert run_mopc("run", "flaps.motion", "-o", "wire/", "--shading", "wire", cwd=work).returncode == 0
    assert run_mopc("run", "flaps.motion", "-o", "smooth/", cwd=work).returncode == 0
    wire = np.asarray(Image.open(work / "wire" / "frame_0001.png"))
    smooth = np.asarray(Image.open(work / "smooth" / "frame_0001.png"))
    assert 0 < covered(wire) < covered(smooth) / 2


def test_gif_has_every_frame(work):
    r = run_mopc("run", "flaps.motion", "-o", "film.gif", "--fps", "10", cwd=work)
    assert r.returncode == 0, r.stderr
    gif = Image.open(work / "film.gif")
    assert gif.n_frames == 3 and gif.size == (64, 48)
    assert gif.info["duration"] == 100


def gif_length_ms(path) -> int:
    """The sum of a GIF's frame delays, as Pillow reads them back."""
    gif = Image.open(path)
    total = 0
    for k in range(gif.n_frames):
        gif.seek(k)
        total += gif.info["duration"]
    return total


@pytest.mark.parametrize("fps, length_ms", [(24, 2000), (30, 1600), (12, 4000), (25, 1920)])
def test_a_gif_plays_as_long_as_the_film(work, fps, length_ms):
    frames = "".join(f"ROTATE FLAP2 1 {3 + k % 5}\nDISPLAY\n" for k in range(48))
    (work / "long.motion").write_text('LOAD "flaps.body"\nRESOLUTION 32 24\n' + frames)
    r = run_mopc("run", "long.motion", "-o", "film.gif", "--fps", str(fps), cwd=work)
    assert r.returncode == 0, r.stderr
    assert gif_length_ms(work / "film.gif") == length_ms  # 48 frames at fps, to the hundredth
    if fps == 24:
        gif = Image.open(work / "film.gif")
        delays = []
        for k in range(6):
            gif.seek(k)
            delays.append(gif.info["duration"])
        assert delays == [40, 40, 50, 40, 40, 40]


def test_a_gif_faster_than_fifty_frames_a_second_is_refused(work):
    r = run_mopc("run", "flaps.motion", "-o", "film.gif", "--fps", "60", cwd=work)
    assert r.returncode == 1 and not (work / "film.gif").exists()
    assert r.stderr.startswith("error: a GIF plays at most 50 frames a second")


def test_mp4_is_h264_with_every_frame(work):
    import av

    r = run_mopc("run", "flaps.motion", "-o", "film.mp4", cwd=work)
    assert r.returncode == 0, r.stderr
    with av.open(str(work / "film.mp4")) as movie:
        stream = movie.streams.video[0]
        assert stream.codec_context.name == "h264"
        assert (stream.width, stream.height) == (64, 48)
        assert float(stream.average_rate) == pytest.approx(24.0)
        frames = [f.to_ndarray(format="rgb24") for f in movie.decode(stream)]
    assert len(frames) == 3
    png = run_mopc("run", "flaps.motion", "-o", "out/", cwd=work)
    assert png.returncode == 0
    reference = np.asarray(Image.open(work / "out" / "frame_0001.png")).astype(int)
    assert np.abs(frames[0].astype(int) - reference).mean() < 4  # lossy, but the same picture


def test_id_buffers(work):
    r = run_mopc("run", "flaps.motion", "--ids", "ids/", cwd=work)
    assert r.returncode == 0, r.stderr
    ids = np.load(work / "ids" / "frame_0001.npy")
    assert ids.dtype == np.int32 and ids.shape == (48, 64)
    assert set(np.unique(ids).tolist()) == {-1, 0, 1}  # background, FLAP1's and FLAP2's polygons


def test_a_still_as_one_png(work):
    r = run_mopc("run", "flaps.motion", "-o", "still.png", "--frames", "2:2", cwd=work)
    assert r.returncode == 0, r.stderr
    assert Image.open(work / "still.png").size == (64, 48)
    r = run_mopc("run", "flaps.motion", "-o", "many.png", cwd=work)
    assert r.returncode == 1 and "holds one picture, but 3 frames" in r.stderr
    assert not (work / "many.png").exists()


def test_a_failing_run_writes_no_movie(work):
    (work / "bad.motion").write_text(FLAPS + "ROTATE FLAP7 1 1\nDISPLAY\n")
    for target in ("film.mp4", "film.gif", "out/"):
        r = run_mopc("run", "bad.motion", "-o", target, cwd=work)
        assert r.returncode == 1 and "unknown object 'FLAP7'" in r.stderr
    assert sorted(p.name for p in work.iterdir()) == ["bad.motion", "flaps.body", "flaps.motion"]


def test_progress_bar_stays_off_a_pipe(work):
    r = run_mopc("run", "flaps.motion", "-o", "film.gif", cwd=work)
    assert r.returncode == 0 and r.stderr == "wrote film.gif (3 frames)\n"


def test_unknown_output_kind(work):
    r = run_mopc("run", "flaps.motion", "-o", "film.avi", cwd=work)
    assert r.returncode == 1 and "cannot tell what to write from 'film.avi'" in r.stderr


def test_contact_sheet_lays_out_evenly_spaced_frames(work):
    lines = ['LOAD "flaps.body"'] + ["ROTATE FLAP2 1 9\nDISPLAY"] * 10
    (work / "close.motion").write_text("\n".join(lines) + "\n")
    r = run_mopc("contact", "close.motion", "--frames", "4", "-o", "sheet.png", "--size", "80x60",
                 "--columns", "2", cwd=work)
    assert r.returncode == 0, r.stderr
    sheet = np.asarray(Image.open(work / "sheet.png").convert("RGB"))
    # Two columns and two rows of 80×60 panels, each with a label strip below.
    from mop.runtime.contact import GAP, LABEL_HEIGHT
    assert sheet.shape == (GAP + 2 * (60 + LABEL_HEIGHT + GAP), GAP + 2 * (80 + GAP), 3)
    panels = [sheet[GAP + r * (60 + LABEL_HEIGHT + GAP):][:60, GAP + c * (80 + GAP):][:, :80]
              for r in range(2) for c in range(2)]
    assert all(covered(p) > 50 for p in panels)
    assert len({p.tobytes() for p in panels}) == 4  # frames 1, 4, 7, 10: all different


def test_contact_sheet_frame_numbers():
    from mop.runtime.contact import spaced_frames

    assert spaced_frames(175, 11) == [1, 18, 36, 53, 71, 88, 105, 123, 140, 158, 175]
    assert spaced_frames(5, 1) == [1]


def test_contact_sheet_of_too_many_frames(work):
    r = run_mopc("contact", "flaps.motion", "--frames", "5", "-o", "sheet.png", cwd=work)
    assert r.returncode == 1 and "the film has 3 frames" in r.stderr


def test_timings_say_where_the_time_went(work):
    r = run_mopc("run", "flaps.motion", "-o", "out/", "--timings", cwd=work)
    assert r.returncode == 0, r.stderr
    wrote, *rows = r.stderr.splitlines()
    assert wrote == "wrote out/ (3 frames)"
    names = [line.rsplit(None, 2)[0] for line in rows]
    assert names == ["read", "posing", "rendering", "encoding", "the VM and the rest", "total"]
    total = float(r.stderr.splitlines()[-1].split()[-2])
    assert total >= 0
