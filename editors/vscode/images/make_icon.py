"""Draws icon.png, the extension's icon (the marketplace wants a 128×128 PNG,
and vsce refuses SVG): a frame of film whose picture is a hand of flat-shaded
polygons, like the first frames of the 1972 film. Run it from anywhere with
Pillow installed; it rewrites icon.png beside itself."""

from __future__ import annotations

import math
from pathlib import Path

from PIL import Image, ImageDraw

SIZE = 128
SCALE = 4  # drawn large, then reduced, for smooth edges
FILM = (28, 31, 43)
HOLE = (214, 206, 186)
SKY = (48, 68, 104)
SKIN = (232, 190, 150)


def shade(colour: tuple[int, int, int], light: float) -> tuple[int, int, int]:
    return tuple(max(0, min(255, round(c * light))) for c in colour)


def finger(cx: float, base: float, length: float, width: float, tilt: float,
           bend: float = 0.0) -> list[list[tuple[float, float]]]:
    """Three joints of a finger, as quadrilaterals from the palm outwards;
    each joint turns `bend` degrees further than the one before."""
    parts, x, y = [], cx, base
    for k in range(3):
        step = length * (0.4, 0.33, 0.27)[k]
        angle = math.radians(tilt + bend * k)
        dx, dy = math.sin(angle) * step, -math.cos(angle) * step
        w0, w1 = width * (1 - 0.08 * k), width * (1 - 0.08 * (k + 1))
        nx, ny = math.cos(angle), math.sin(angle)
        parts.append([(x - nx * w0 / 2, y - ny * w0 / 2), (x + nx * w0 / 2, y + ny * w0 / 2),
                      (x + dx + nx * w1 / 2, y + dy + ny * w1 / 2), (x + dx - nx * w1 / 2, y + dy - ny * w1 / 2)])
        x, y = x + dx, y + dy
    return parts


def draw() -> Image.Image:
    s = SIZE * SCALE
    img = Image.new("RGBA", (s, s), (0, 0, 0, 0))
    d = ImageDraw.Draw(img)
    u = s / 128  # drawing units: the icon's pixels
    d.rounded_rectangle([2 * u, 2 * u, 126 * u, 126 * u], radius=18 * u, fill=FILM)
    for row in (9 * u, 113 * u):
        for i in range(6):
            x = (15 + i * 18) * u
            d.rounded_rectangle([x, row, x + 9 * u, row + 7 * u], radius=2 * u, fill=HOLE)
    d.rectangle([12 * u, 22 * u, 116 * u, 106 * u], fill=SKY)
    palm = [(40 * u, 100 * u), (84 * u, 100 * u), (88 * u, 66 * u), (38 * u, 66 * u)]
    d.polygon(palm, fill=shade(SKIN, 0.92))
    d.polygon([(38 * u, 66 * u), (63 * u, 66 * u), (62 * u, 100 * u), (40 * u, 100 * u)], fill=shade(SKIN, 1.0))
    fingers = [(44, 32, 11, -8), (56, 38, 11.5, -3), (68, 36, 11.5, 2), (80, 29, 10, 8)]
    for n, (cx, length, width, tilt) in enumerate(fingers):
        for k, quad in enumerate(finger(cx * u, 68 * u, length * u, width * u, tilt, tilt / 3)):
            d.polygon(quad, fill=shade(SKIN, 1.02 - 0.07 * k - 0.03 * n))
    for k, quad in enumerate(finger(42 * u, 92 * u, 34 * u, 12 * u, -58, 14)):
        d.polygon(quad, fill=shade(SKIN, 0.88 - 0.05 * k))
    return img.resize((SIZE, SIZE), Image.LANCZOS)


if __name__ == "__main__":
    draw().save(Path(__file__).with_name("icon.png"), optimize=True)
