"""An animated GIF written a frame at a time, as the film is drawn.

Pillow writes an animated GIF only from all of its frames at once: `save_all`
keeps every frame (and its difference from the one before) until the end, so
a film of a million frames would be held whole. `GifStream` does what
`save_all` does, frame by frame, with the stages of Pillow's own GIF plugin:
each frame's palette made optimal, the box that changed since the frame
before, the pixels that did not change made transparent, and a frame equal
to the one before merged into it, its delay added. A frame is written as soon
as the next one shows that it is not merged into it, so the writer holds two
frames whatever the length of the film.

The bytes are those `save_all` writes; tests/runtime/test_gif.py compares
them, which also tells at once of a Pillow whose plugin has changed."""

from __future__ import annotations

from typing import IO, NamedTuple

from PIL import GifImagePlugin as plugin
from PIL import Image, ImageChops

# The stages of the plugin this writer is made of: a Pillow without one of
# them fails here, at import, rather than writing a broken film.
_STAGES = ("_normalize_mode", "_normalize_palette", "_getbbox", "_get_global_header", "_write_frame_data")
_missing = [name for name in _STAGES if not hasattr(plugin, name)]
if _missing:
    raise ImportError(f"this Pillow's GIF plugin lacks {', '.join(_missing)}: MOP cannot write GIFs with it")


class _Frame(NamedTuple):
    im: Image.Image
    bbox: tuple[int, int, int, int] | None  # None: the first frame, written whole
    encoderinfo: dict


class GifStream:
    """Writes frames to `fp` as `Image.save(fp, "GIF", save_all=True,
    append_images=…, loop=loop, duration=[…], disposal=disposal)` would write
    them all; `close` ends the file."""

    def __init__(self, fp: IO[bytes], loop: int = 0, disposal: int = 1):
        self.fp = fp
        # What save() gives every frame; optimize is the plugin's own default.
        self._info = {"loop": loop, "disposal": disposal, "optimize": True}
        self._first: Image.Image | None = None  # as given: written alone if no other frame differs
        self._previous: Image.Image | None = None  # the last frame not merged, as frames are compared
        self._pending: _Frame | None = None  # waits until its delay is known
        self._written = 0

    def add(self, im: Image.Image, duration_ms: int) -> None:
        frame = plugin._normalize_mode(im.copy())
        if self._first is None:
            self._first = im
            for k, v in frame.info.items():
                if k != "transparency" and isinstance(k, str):
                    self._info.setdefault(k, v)
        info = dict(self._info)
        if "transparency" in frame.info:
            info.setdefault("transparency", frame.info["transparency"])
        frame = plugin._normalize_palette(frame, None, info)
        info["duration"] = duration_ms
        diff = None
        bbox = None
        if self._pending is not None:
            assert self._previous is not None  # set with the first pending frame
            delta, bbox = plugin._getbbox(self._previous, frame)
            if not bbox:  # the same picture: the frame before is shown longer
                if info.get("duration"):
                    pending = self._pending.encoderinfo
                    pending["duration"] = pending.get("duration", 0) + info["duration"]
                return
            diff = self._unchanged_transparent(frame, delta, info)
        self._write_pending()
        self._previous = frame
        self._pending = _Frame(diff or frame, bbox, info)

    def _unchanged_transparent(self, frame: Image.Image, delta: Image.Image, info: dict) -> Image.Image | None:
        """The frame with the pixels the frame before already shows made
        transparent (they compress to almost nothing), when its palette has
        room for a transparent colour."""
        if not info.get("optimize") or frame.mode == "1":
            return None
        if "transparency" not in info:
            assert frame.palette is not None  # a P image, as _normalize_palette made it
            try:
                info["transparency"] = frame.palette._new_color_index(frame)
            except ValueError:
                return None
        if delta.mode == "RGBA":  # a pixel is unchanged only if all four bands are
            r, g, b, a = delta.split()
            delta = ImageChops.lighter(ImageChops.lighter(r, g), ImageChops.lighter(b, a))
        unchanged = delta.point([255, *(0,) * 255], "1")
        diff = frame.copy()
        diff.paste(info["transparency"], mask=unchanged)
        return diff

    def _write_pending(self) -> None:
        pending, self._pending = self._pending, None
        if pending is None:
            return
        im = pending.im
        if not pending.bbox:
            for part in plugin._get_global_header(im, pending.encoderinfo):
                self.fp.write(part)
            offset = (0, 0)
        else:
            pending.encoderinfo["include_color_table"] = True
            if pending.bbox != (0, 0, *im.size):
                im = im.crop(pending.bbox)
            offset = pending.bbox[:2]
        plugin._write_frame_data(self.fp, im, offset, pending.encoderinfo)
        self._written += 1

    def close(self) -> bool:
        """Ends the file; False if no frame came (nothing is written then)."""
        if self._pending is None:
            return False
        if self._written == 0:
            assert self._first is not None
            # Every frame was the first picture: save_all writes a still, shown
            # for the film's whole length.
            self._first.save(self.fp, format="GIF", loop=self._info["loop"], disposal=self._info["disposal"],
                             duration=self._pending.encoderinfo["duration"])
            self._pending = None
            return True
        self._write_pending()
        self.fp.write(b";")
        self.fp.flush()
        return True
