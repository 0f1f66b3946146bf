"""Frame sinks: where the VM's DISPLAYs go — the state dump, pictures as PNG
frames, a GIF or an H.264 MP4, polygon-id buffers. Each sink takes frames one
at a time and, used as a context manager, writes its output whole when the run
completes, or nothing at all when it fails. A folder of frames is replaced
whole, so that it holds exactly the frames of the last run (runtime/atomic.py)."""

from __future__ import annotations

import json
import math
import os
from contextlib import AbstractContextManager, ExitStack
from fractions import Fraction
from pathlib import Path
from typing import IO, TYPE_CHECKING

import numpy as np

from .atomic import atomic_directory, atomic_output
from .errors import MopError
from .vm import Frame

if TYPE_CHECKING:  # imported when the first frame comes: a run without an MP4 never loads PyAV
    from av.container import OutputContainer
    from av.video.stream import VideoStream

    from .gif import GifStream


class FrameRange:
    """Passes on only the frames numbered first..last (inclusive; None = open),
    but for those in `skip` (the frames a resumed render has already)."""

    def __init__(self, sink, first: int | None = None, last: int | None = None, skip=frozenset()):
        self.sink, self.first, self.last, self.skip = sink, first, last, skip

    def frame(self, frame: Frame) -> None:
        if ((self.first is None or frame.number >= self.first) and (self.last is None or frame.number <= self.last)
                and frame.number not in self.skip):
            self.sink.frame(frame)


class Fanout:
    """Sends every frame to several sinks."""

    def __init__(self, *sinks):
        self.sinks = sinks

    def frame(self, frame: Frame) -> None:
        for sink in self.sinks:
            sink.frame(frame)


class StateDump:
    """`--dump-state FILE.jsonl`: one JSON object a line for every frame (docs/design.md, Outputs).
    Use as a context manager: the file appears only if the run completes."""

    def __init__(self, path: str | os.PathLike):
        self.path = path
        self.count = 0
        self._out: AbstractContextManager[IO] | None = None
        self._file: IO | None = None

    def __enter__(self) -> StateDump:
        self._out = atomic_output(self.path, "w")
        self._file = self._out.__enter__()
        return self

    def __exit__(self, *exc) -> bool:
        out, self._out, self._file = self._out, None, None
        assert out is not None, "left only after it was entered"
        return bool(out.__exit__(*exc))

    def frame(self, frame: Frame) -> None:
        self.add_line(json.dumps(frame.to_json(), separators=(",", ":")) + "\n")

    def add_line(self, line: str) -> None:
        """A frame's line, made by a render worker (runtime/parallel.py)."""
        assert self._file is not None, "lines come only inside the with block"
        self._file.write(line)
        self.count += 1


def frame_path(folder: Path, prefix: str, number: int, suffix: str) -> Path:
    """Frame `number`'s file in a folder of frames (`frame_0001.png`…), as
    mopc and its render workers name it."""
    return folder / f"{prefix}{number:04d}{suffix}"


class PngFrames:
    """`-o DIR/`: one PNG a frame, `frame_0001.png`…, named by frame number.
    The folder is replaced whole at the end; one that mopc did not make, and
    that is not empty, is refused on entry, before any frame is drawn."""

    def __init__(self, folder: str | os.PathLike, prefix: str = "frame_", suffix: str = ".png"):
        self.folder, self.prefix, self.suffix = Path(folder), prefix, suffix
        self._stack = ExitStack()
        self._tmp: Path | None = None

    def __enter__(self):
        self._tmp = self._stack.enter_context(atomic_directory(self.folder))
        return self

    def __exit__(self, *exc) -> bool:
        return bool(self._stack.__exit__(*exc))

    def add(self, number: int, rgb: np.ndarray) -> None:
        from PIL import Image

        Image.fromarray(rgb).save(self.path_of(number), compress_level=3)

    def written_by_workers(self) -> tuple[str, str, str]:
        """Where the render workers of this machine write their frames
        themselves (runtime/parallel.py): the staging folder, and the names'
        prefix and suffix. What the folder holds at the end is the same."""
        return str(self.staging), self.prefix, self.suffix

    def path_of(self, number: int) -> Path:
        return frame_path(self.staging, self.prefix, number, self.suffix)

    @property
    def staging(self) -> Path:
        """The folder being filled, which takes the place of `folder` at the end."""
        assert self._tmp is not None, "frames come only inside the with block"
        return self._tmp

    def add_encoded(self, number: int, data: bytes) -> None:
        """A frame already encoded, by a render worker (runtime/parallel.py)."""
        self.path_of(number).write_bytes(data)


class IdFrames(PngFrames):
    """`--ids DIR/`: each frame's polygon-id buffer as `frame_NNNN.npy` (int32)."""

    def __init__(self, folder: str | os.PathLike):
        super().__init__(folder, suffix=".npy")

    def add(self, number: int, ids: np.ndarray) -> None:
        np.save(self.path_of(number), ids.astype(np.int32, copy=False))


class SinglePng:
    """`-o still.png`: the one frame of a still. Its file is opened (under a
    temporary name) on entry, so an output that cannot be written is said
    before anything is drawn."""

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self._rgb: np.ndarray | None = None
        self._count = 0
        self._stack = ExitStack()

    def __enter__(self):
        self._file = self._stack.enter_context(atomic_output(self.path))
        return self

    def add(self, number: int, rgb: np.ndarray) -> None:
        self._count += 1
        if self._count > 1:
            raise MopError(f"'{self.path}' holds one picture, but the film has more than one frame: "
                           "write a folder (out/), a .gif or an .mp4, or pick a frame with --frames N:N")
        self._rgb = rgb

    def __exit__(self, exc_type, exc, tb) -> bool:
        return _finish(self._stack, exc_type, exc, tb, self._write)

    def _write(self) -> None:
        from PIL import Image

        if self._rgb is None:
            raise _Nothing()
        Image.fromarray(self._rgb).save(self._file, format="PNG")


class _Nothing(Exception):
    """No frame came: the temporary file goes, and no output is made."""


def _finish(stack: ExitStack, exc_type, exc, tb, write) -> bool:
    """Leave a writer's temporary file: on success `write` fills it and it
    takes its name; on failure (in the run, or in `write`) it is removed."""
    if exc_type is None:
        try:
            write()
        except _Nothing as nothing:
            return bool(stack.__exit__(_Nothing, nothing, None))
        except BaseException as failure:
            stack.__exit__(type(failure), failure, failure.__traceback__)
            raise
    return bool(stack.__exit__(exc_type, exc, tb))


# A GIF's delays are whole hundredths of a second, and players show a delay
# under 2 as 10: a GIF cannot play faster than this.
GIF_MOST_FPS = 50


def gif_delays(count: int, fps: float) -> list[int]:
    """Each frame's delay in hundredths of a second: frame k (from 0) is shown
    from round(100·k/fps) to round(100·(k+1)/fps), so the delays add up to
    the film's length (24 frames a second: 4, 4, 5, 4, 4, 4 — never drifting
    as 4 each, 4 % fast, would), halves rounded up, in exact arithmetic."""
    return [gif_delay(k, fps) for k in range(count)]


def gif_delay(k: int, fps: float) -> int:
    """The delay of frame k (from 0) of gif_delays, which depends on k alone."""
    rate = Fraction(fps).limit_denominator(1001)
    at = [math.floor(Fraction(100 * j) / rate + Fraction(1, 2)) for j in (k, k + 1)]
    return at[1] - at[0]


class Gif:
    """`-o film.gif`: an animated GIF that loops, each frame with its own
    palette, its delays adding up to the film's length (gif_delays). Its file
    is opened on entry, as a still's is, and each frame is written into it as
    it comes (runtime/gif.py), so the GIF of a long film is never held whole."""

    def __init__(self, path: str | os.PathLike, fps: float):
        if fps > GIF_MOST_FPS:
            raise MopError(f"a GIF plays at most {GIF_MOST_FPS} frames a second (its delays are whole hundredths "
                           f"of a second, and players slow those under 2), not {fps:g}: give --fps {GIF_MOST_FPS} "
                           "or less, or write an MP4")
        self.path, self.fps = Path(path), fps
        self._gif: GifStream | None = None
        self._count = 0
        self._stack = ExitStack()

    def __enter__(self):
        from .gif import GifStream

        self._file = self._stack.enter_context(atomic_output(self.path))
        self._gif = GifStream(self._file)
        return self

    def add(self, number: int, rgb: np.ndarray) -> None:
        from PIL import Image

        picture = Image.fromarray(rgb).quantize(colors=256, dither=Image.Dither.NONE)
        # Pillow takes milliseconds and writes them as hundredths; identical
        # frames it merges, adding their delays, so the length holds.
        assert self._gif is not None, "frames come only inside the with block"
        self._gif.add(picture, 10 * gif_delay(self._count, self.fps))
        self._count += 1

    def __exit__(self, exc_type, exc, tb) -> bool:
        try:
            return _finish(self._stack, exc_type, exc, tb, self._write)
        finally:
            self._gif = None

    def _write(self) -> None:
        assert self._gif is not None, "written on leaving the with block, before the stream is let go"
        if not self._gif.close():
            raise _Nothing()


def mp4_problem(width: int, height: int) -> str | None:
    """Why an MP4 cannot hold pictures of this size, or None. FFmpeg takes
    a picture only while 8·(w+128)·(h+128) < 2³¹ (its av_image_check_size):
    up to about 16,250×16,250, so not every RESOLUTION MOTION allows."""
    w, h = width + width % 2, height + height % 2  # padded to even sizes for yuv420p
    if 8 * (w + 128) * (h + 128) < 2**31 - 1:
        return None
    return (f"an MP4 cannot hold {width}×{height} pictures: FFmpeg's H.264 takes pictures up to about "
            "16,250×16,250 pixels (8·(w+128)·(h+128) < 2³¹); write PNG frames (out/) or a .gif, "
            "or give a smaller --size")


class Mp4:
    """`-o film.mp4`: H.264 in yuv420p, which every player plays. Odd picture
    sizes are padded by one pixel (yuv420p needs even ones)."""

    def __init__(self, path: str | os.PathLike, fps: float):
        self.path, self.fps = Path(path), fps
        self._stack = ExitStack()
        self._container: OutputContainer | None = None
        self._stream: VideoStream | None = None
        self._size: tuple[int, int] | None = None

    def check_size(self, number: int, width: int, height: int) -> None:
        """Before frame `number` is drawn: whether the movie can hold it."""
        problem = mp4_problem(width, height)
        if problem:
            raise MopError(problem)
        if self._size is None:
            self._size = (width, height)
        elif (width, height) != self._size:
            raise MopError(f"frame {number} is {width}x{height}, but the movie began at "
                           f"{self._size[0]}x{self._size[1]}: an MP4 keeps one size")

    def __enter__(self):
        self._file = self._stack.enter_context(atomic_output(self.path))
        return self

    def add(self, number: int, rgb: np.ndarray) -> None:
        from .raster import yuv420p  # our C module's conversion, as the render workers make it

        self.add_planes(number, yuv420p(rgb))

    def add_planes(self, number: int, planes: np.ndarray) -> None:
        """A frame already converted by `raster.yuv420p`, here or by a render worker
        (runtime/parallel.py): the encoder takes it as it is."""
        import av
        from fractions import Fraction

        h, w = planes.shape[0] * 2 // 3, planes.shape[1]
        if self._container is None or self._stream is None:
            self._container = container = av.open(self._file, mode="w", format="mp4")
            self._stream = stream = container.add_stream("libx264", rate=Fraction(self.fps).limit_denominator(1001))
            stream.width, stream.height = w, h
            stream.pix_fmt = "yuv420p"
            stream.options = {"crf": "18", "preset": "veryfast"}
            stream.thread_type = "AUTO"  # x264's frame threads: encoding is most of a film's time
        else:
            container, stream = self._container, self._stream
            if (w, h) != (stream.width, stream.height):
                raise MopError(f"frame {number} is {w}x{h}, but the movie began at "
                               f"{stream.width}x{stream.height}: an MP4 keeps one size")
        frame = av.VideoFrame.from_ndarray(planes, format="yuv420p")
        for packet in stream.encode(frame):
            container.mux(packet)

    def __exit__(self, exc_type, exc, tb) -> bool:
        try:
            if self._container is not None:
                if exc_type is None and self._stream is not None:
                    for packet in self._stream.encode():
                        self._container.mux(packet)
                self._container.close()
        except BaseException as failure:
            # The movie could not be finished: the half-written file goes too.
            self._stack.__exit__(type(failure), failure, failure.__traceback__)
            raise
        return bool(self._stack.__exit__(exc_type, exc, tb))


def names_a_folder(path: str | os.PathLike) -> bool:
    """Whether `-o` names a folder of frames: a trailing /, an existing
    folder, or a name without a suffix."""
    text = os.fspath(path)
    # os.path.isdir, which is False where Path.is_dir raises (a name too long to look up).
    return text.endswith(("/", os.sep)) or os.path.isdir(text) or Path(text).suffix == ""


def picture_writer(path: str | os.PathLike, fps: float):
    """The writer `-o` asks for: a folder for PNG frames (see names_a_folder),
    .png for a still, .gif or .mp4."""
    text = os.fspath(path)
    suffix = Path(text).suffix.lower()
    if names_a_folder(text):
        return PngFrames(text)
    if suffix == ".mp4":
        return Mp4(text, fps)
    if suffix == ".gif":
        return Gif(text, fps)
    if suffix == ".png":
        return SinglePng(text)
    raise MopError(f"cannot tell what to write from '{text}': use a folder (out/), .png, .gif or .mp4")


class Pictures:
    """Renders each frame and hands its picture to a writer (and its id buffer
    to another), advancing a progress bar. `seconds` adds up where the time
    went: posing, rendering, encoding (for `mopc run --timings`)."""

    def __init__(self, writer=None, ids=None, *, shading: str | None = None, progress=None):
        from .raster import Renderer

        self.writer, self.ids, self.shading, self.progress = writer, ids, shading, progress
        self.renderer = Renderer()
        self.count = 0  # frames drawn
        self.seconds = {"posing": 0.0, "rendering": 0.0, "encoding": 0.0}

    def frame(self, frame: Frame) -> None:
        from time import perf_counter

        from .picture import render

        # Before anything is drawn: a picture the output cannot hold is said now.
        check = getattr(self.writer, "check_size", None)
        if check is not None:
            check(frame.number, frame.settings.width, frame.settings.height)
        t0 = perf_counter()
        _ = frame.pose  # posed here, so that its time is told apart from rendering's
        t1 = perf_counter()
        rgb, ids = render(frame, self.renderer, shading=self.shading, ids=self.ids is not None)
        t2 = perf_counter()
        if self.writer is not None:
            self.writer.add(frame.number, rgb)
        if self.ids is not None:
            self.ids.add(frame.number, ids)
        t3 = perf_counter()
        s = self.seconds
        s["posing"] += t1 - t0
        s["rendering"] += t2 - t1
        s["encoding"] += t3 - t2
        self.count += 1
        if self.progress is not None:
            self.progress.update(1)
