"""Contact sheets: N frames of a film, evenly spaced, in a labelled grid — the
paper's Figure 2, eleven frames of the hand closing and opening."""

from __future__ import annotations

import math
import os
from contextlib import ExitStack
from typing import IO

import numpy as np

from .atomic import atomic_output
from .errors import MopError
from .opcodes import MAX_PIXELS
from .vm import Frame

LABEL_HEIGHT = 22
GAP = 6
# A sheet has at most as many pixels as the largest picture RESOLUTION allows
# (805 MB as RGB, and the frames it is made of as much again): checked before
# a frame is drawn for it (docs/limits.md).
MAX_SHEET_PIXELS = MAX_PIXELS * MAX_PIXELS
SHEET = (24, 24, 24)
INK = (230, 230, 230)


def spaced_frames(total: int, count: int) -> list[int]:
    """`count` frame numbers from 1 to `total`, evenly spaced, first and last included."""
    if total < 1:
        raise MopError("the film has no frames (no DISPLAY)")
    if count < 1:
        raise MopError("a contact sheet needs at least one frame")
    if count > total:
        raise MopError(f"the film has {total} frame{'s' if total != 1 else ''}; "
                       f"a sheet of {count} would repeat frames")
    if count == 1:
        return [1]
    return [1 + round(k * (total - 1) / (count - 1)) for k in range(count)]


class ContactSheet:
    """A sink that keeps the pictures of the chosen frames and lays them out."""

    def __init__(self, path: str | os.PathLike, numbers: list[int], *, columns: int | None = None,
                 shading: str | None = None):
        from .raster import Renderer

        self.path = path
        self.wanted = set(numbers)
        self.numbers = numbers
        # More columns than frames would only widen the sheet with nothing.
        self.columns = min(columns or 4, len(numbers))
        self.shading = shading
        self.renderer = Renderer()
        self.pictures: dict[int, np.ndarray] = {}

    def size(self, width: int, height: int) -> tuple[int, int]:
        """The sheet's width and height for frames of at most width×height."""
        rows = math.ceil(len(self.numbers) / self.columns)
        return GAP + self.columns * (width + GAP), GAP + rows * (height + LABEL_HEIGHT + GAP)

    def check_size(self, width: int, height: int) -> None:
        """Refuse, before anything is drawn, a sheet larger than MAX_SHEET_PIXELS."""
        w, h = self.size(width, height)
        if w * h > MAX_SHEET_PIXELS:
            raise MopError(f"a contact sheet of {len(self.numbers)} frames of {width}×{height} in "
                           f"{self.columns} column{'s' if self.columns != 1 else ''} would be {w:,}×{h:,} "
                           f"pixels, more than the {MAX_SHEET_PIXELS:,} ({MAX_PIXELS}×{MAX_PIXELS}) a sheet "
                           "may have (docs/limits.md): give a smaller --size, or fewer --frames")

    def frame(self, frame: Frame) -> None:
        from .picture import render

        if frame.number in self.wanted:
            seen = list(self.pictures.values())
            self.check_size(max([frame.settings.width, *(p.shape[1] for p in seen)]),
                            max([frame.settings.height, *(p.shape[0] for p in seen)]))
            self.pictures[frame.number], _ = render(frame, self.renderer, shading=self.shading)

    def sheet(self):
        from PIL import Image, ImageDraw, ImageFont

        missing = [n for n in self.numbers if n not in self.pictures]
        if missing:
            raise MopError(f"the film ended before frame {missing[0]}")
        h = max(p.shape[0] for p in self.pictures.values())
        w = max(p.shape[1] for p in self.pictures.values())
        cols = self.columns
        sheet = Image.new("RGB", self.size(w, h), SHEET)
        draw = ImageDraw.Draw(sheet)
        font = ImageFont.load_default(size=14)
        for k, number in enumerate(self.numbers):
            x = GAP + (k % cols) * (w + GAP)
            y = GAP + (k // cols) * (h + LABEL_HEIGHT + GAP)
            sheet.paste(Image.fromarray(self.pictures[number]), (x, y))
            draw.text((x + w / 2, y + h + LABEL_HEIGHT / 2), f"frame {number}", fill=INK, font=font, anchor="mm")
        return sheet

    def __enter__(self) -> ContactSheet:
        """Open the sheet's file (under a temporary name) before any frame is
        drawn, so that an output that cannot be written is said at once."""
        self._stack = ExitStack()
        self._file: IO | None = self._stack.enter_context(atomic_output(self.path))
        return self

    def __exit__(self, *exc) -> bool:
        stack, self._file = self._stack, None
        return bool(stack.__exit__(*exc))

    def save(self) -> None:
        image = self.sheet()
        if getattr(self, "_file", None) is not None:
            image.save(self._file, format="PNG")
            return
        with atomic_output(self.path) as f:
            image.save(f, format="PNG")
