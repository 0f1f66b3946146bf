"""A frame as the page receives it: the box of its pixels that are not the
background, and the background's colour, instead of the whole picture.

Moving a frame's bytes from the server into the page, not drawing it, is
most of the time of a frame asked for while scrubbing or after a save: a
640×480 picture is 0.9 MB of RGB, and the hand covers a fifth of it or less
(docs/performance.md, the studio). Nothing is lost: every pixel outside the
box is the fill colour, so the page fills the canvas with it and puts the
box's pixels over it, and has the renderer's picture exactly. An image codec
would cost more on one side or the other than the bytes it saves, as zlib
did."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Cropped:
    """A picture as its box (left, top, width, height) of pixels, in rows of
    RGB, over a fill colour that every pixel outside the box has."""

    left: int
    top: int
    width: int
    height: int
    fill: tuple[int, int, int]
    rgb: bytes


def cropped(picture: np.ndarray) -> Cropped:
    """The smallest box of an (H, W, 3) uint8 picture outside which every
    pixel is the colour of its top-left pixel (an empty box if all are)."""
    h, w = picture.shape[:2]
    fill = picture[0, 0].copy()
    # Each row compared whole, as bytes, with a row of the fill (a comparison
    # broadcast over the colours took ten times as long); then the columns,
    # only within the rows that differ.
    line = np.tile(fill, w)
    differs = picture.reshape(h, w * 3) != line
    rows = np.flatnonzero(differs.any(axis=1))
    colour = (int(fill[0]), int(fill[1]), int(fill[2]))
    if not rows.size:
        return Cropped(0, 0, 0, 0, colour, b"")
    top, bottom = int(rows[0]), int(rows[-1]) + 1
    band = picture[top:bottom]
    cols = np.flatnonzero(differs[top:bottom].any(axis=0).reshape(w, 3).any(axis=1))
    left, right = int(cols[0]), int(cols[-1]) + 1
    return Cropped(left, top, right - left, bottom - top, colour, band[:, left:right].tobytes())
