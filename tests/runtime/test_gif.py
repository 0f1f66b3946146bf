"""The GIF written a frame at a time (runtime/gif.py) is, byte for byte, the
GIF Pillow's save_all writes from all the frames at once: the same pixels,
palettes and delays, the same merging of equal frames. A Pillow whose GIF
plugin changed fails here first."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from mop.runtime.gif import GifStream
from mop.runtime.sinks import gif_delay, gif_delays


def _pictures(kind: str, n: int) -> list[np.ndarray]:
    rng = np.random.default_rng(7)
    h, w = 12, 10
    base = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
    if kind == "256 colours":  # no free palette index for transparency
        h, w = 16, 16
        rows, cols = np.meshgrid(np.arange(16) * 16, np.arange(16) * 16, indexing="ij")
        base = np.stack([rows, cols, np.full((16, 16), 99)], axis=2).astype(np.uint8)
    out = []
    for k in range(n):
        if kind == "still":
            out.append(base)
        elif kind == "noise":
            out.append(rng.integers(0, 256, (h, w, 3), dtype=np.uint8))
        else:  # a box that changes on two frames of three, as a moving object does
            picture = base.copy()
            if k % 3:
                picture[k % h, : w // 2] = (k * 37 % 256, 9, 200)
            out.append(picture)
    return out


def _quantized(pictures):
    return [Image.fromarray(p).quantize(colors=256, dither=Image.Dither.NONE) for p in pictures]


@pytest.mark.parametrize("kind", ["still", "noise", "some change", "256 colours"])
@pytest.mark.parametrize("n", [1, 2, 9])
def test_streamed_gif_is_pillows_save_all_byte_for_byte(kind, n):
    frames = _quantized(_pictures(kind, n))
    delays = [10 * d for d in gif_delays(n, 24)]
    whole = io.BytesIO()
    frames[0].save(whole, format="GIF", save_all=True, append_images=frames[1:], loop=0,
                   duration=delays if n > 1 else delays[0], disposal=1)
    streamed = io.BytesIO()
    gif = GifStream(streamed)
    for frame, delay in zip(frames, delays):
        gif.add(frame, delay)
    assert gif.close()
    assert streamed.getvalue() == whole.getvalue()


def test_equal_frames_are_one_frame_shown_for_their_delays_added():
    pictures = _pictures("noise", 2)
    sequence = [pictures[0]] * 3 + [pictures[1]] * 2  # 5 frames, 2 pictures
    out = io.BytesIO()
    gif = GifStream(out)
    for frame, k in zip(_quantized(sequence), range(5)):
        gif.add(frame, 10 * gif_delay(k, 24))
    gif.close()
    read = Image.open(io.BytesIO(out.getvalue()))
    assert read.n_frames == 2
    durations = []
    for k in range(2):
        read.seek(k)
        durations.append(read.info["duration"])
        assert np.array_equal(np.asarray(read.convert("RGB")), pictures[min(k, 1)])
    assert durations == [130, 80]  # 4+4+5 and 4+4 hundredths at 24 frames a second


def test_nothing_is_written_without_a_frame():
    out = io.BytesIO()
    assert not GifStream(out).close()
    assert out.getvalue() == b""


def test_a_frames_delay_depends_on_its_number_alone():
    assert [gif_delay(k, 24) for k in range(48)] == gif_delays(48, 24)
    assert sum(gif_delays(2400, 24)) == 10_000  # a hundred seconds, to the hundredth
