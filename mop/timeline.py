"""The action map (the paper's Figure 6) as a picture: a row for each
statement or call of the program, in its order, opened to a depth of calls
within calls, with bars along the frame axis where each changes something
and frame numbers along the top. What the rows are is mop/actionmap.py's;
this module only places and draws them.

The film's conflicts (mop/conflicts.py) are marked on it: a band of their
colour across the whole map over the frames of each, and a row for each at
the top that names it, so that the bars under a band are the statements
that were moving then.

The picture is laid out once, as rectangles, lines and text, then written as
SVG or drawn into a PNG, so both formats show the same map."""

from __future__ import annotations

import os
from dataclasses import dataclass
from html import escape
from pathlib import Path

from .actionmap import DEFAULT_DEPTH, ActionMap, Row, build
from .compile import Compiled
from .runtime.atomic import atomic_output
from .runtime.errors import MopError

ROW = 18
HEADER = 22
LABEL_WIDTH = 400
PLOT_WIDTH = 900
MARGIN = 12
AXIS_HEIGHT = 30
FONT_SIZE = 12
INDENT = 14  # each level of calls within calls moves the label this far in
# Wider than a digit or a letter of any sans-serif face at FONT_SIZE (DejaVu
# Sans, which the PNG uses, has 0.64 em digits): ticks spaced by it never meet.
CHAR_WIDTH = 0.7 * FONT_SIZE
TICK_GAP = 8  # pixels at least between two frame numbers
LABEL_CHAR = 0.6 * FONT_SIZE  # a letter of a label, on average: a label longer than its room is cut
# A PNG past this many pixels tall would take gigabytes to draw; the SVG has no such limit.
MAX_PNG_HEIGHT = 16_384
COLORS = ["#4e79a7", "#f28e2b", "#59a14f", "#e15759", "#76b7b2", "#edc948", "#b07aa1", "#ff9da7", "#9c755f"]
INK, GRID, SHEET, SETUP, MUTED = "#222222", "#dddddd", "#ffffff", "#888888", "#999999"
# Conflicts by severity: the row's bar, and the band across the map (drawn see-through).
CONFLICT = {"error": "#d62728", "warning": "#ff9f1c"}
BAND_OPACITY = 0.18


@dataclass
class Box:
    x: float
    y: float
    w: float
    h: float
    fill: str
    kind: str  # "bar", "setup", "band", "conflict" (a conflict's row), "conflict-frames" (its band)
    title: str = ""
    opacity: float = 1.0


@dataclass
class Text:
    x: float
    y: float
    text: str
    bold: bool = False
    anchor: str = "start"
    kind: str = ""  # "tick" for a frame number along the top
    color: str = INK


@dataclass
class Line:
    x1: float
    y1: float
    x2: float
    y2: float
    color: str


def _short(text: str, width: int) -> str:
    return text if len(text) <= width else text[:max(width - 1, 1)] + "…"


def text_width(text: str) -> float:
    """How wide a text may be drawn at FONT_SIZE, at most."""
    return len(text) * CHAR_WIDTH


def ticks(frames: int) -> list[int]:
    """The frames numbered along the top: 1, round numbers, and the last
    frame, spaced so that no two numbers meet however long the film."""
    scale = PLOT_WIDTH / frames  # pixels a frame
    room = text_width(str(frames)) + TICK_GAP
    step = next(m * 10 ** p for p in range(10) for m in (1, 2, 5) if m * 10 ** p * scale >= room)
    out = [1]
    for f in range(step, frames + 1, step):
        if not _meet(out[-1], f, scale):
            out.append(f)
    if out[-1] != frames:
        # The last frame is always numbered: the round numbers just before it give way.
        while len(out) > 1 and _meet(out[-1], frames, scale):
            out.pop()
        if not _meet(out[-1], frames, scale):
            out.append(frames)
    return out


def _meet(a: int, b: int, scale: float) -> bool:
    """Whether the numbers of frames a and b, centred on their frames, come closer than TICK_GAP."""
    return abs(b - a) * scale < (text_width(str(a)) + text_width(str(b))) / 2 + TICK_GAP


def layout(compiled: Compiled, depth: int = DEFAULT_DEPTH) -> tuple[int, int, list]:
    """The map's size and its shapes, its rows opened to `depth`."""
    amap = build(compiled)
    return layout_map(amap, depth)


def layout_map(amap: ActionMap, depth: int = DEFAULT_DEPTH) -> tuple[int, int, list]:
    frames = max(amap.frames, 1)

    def x_of(frame: float) -> float:
        return MARGIN + LABEL_WIDTH + (frame - 1) / frames * PLOT_WIDTH

    shapes: list = []
    y: float = MARGIN + AXIS_HEIGHT
    top = y
    y = _conflict_rows(amap, shapes, y, x_of, frames)
    color = COLORS[0]
    top_index = -1
    for row in amap.shown(depth):
        if row.depth == 1:
            top_index += 1
            color = COLORS[top_index % len(COLORS)]
        _row_shapes(row, shapes, y, x_of, frames, color, amap.file)
        y += ROW
    height = int(y + 4 + MARGIN)
    width = MARGIN * 2 + LABEL_WIDTH + PLOT_WIDTH
    bands = [Box(x_of(c.first), top, max(x_of(c.last + 1) - x_of(c.first), 1.5), y - top, CONFLICT[c.severity],
                 "conflict-frames", f"{c.first}–{c.last}: {c.summary}", BAND_OPACITY) for c in amap.conflicts]
    grid: list[Line | Text] = []
    for f in ticks(frames):
        x = x_of(f)
        grid.append(Line(x, MARGIN + AXIS_HEIGHT - 6, x, height - MARGIN, GRID))
        grid.append(Text(x, MARGIN + AXIS_HEIGHT - 10, str(f), anchor="middle", kind="tick"))
    conflicts = f", {len(amap.conflicts)} conflict{'s' if len(amap.conflicts) != 1 else ''}" \
        if amap.conflicts else ""
    grid.append(Text(MARGIN, MARGIN + 12, f"action map: {amap.frames} frames, "
                                          f"{amap.instances} instances{conflicts}", bold=True))
    return width, height, grid + bands + shapes


def _row_shapes(row: Row, shapes: list, y: float, x_of, frames: int, color: str, file: str) -> None:
    """A row: its label (indented by its depth), its frames, its bars."""
    indent = MARGIN + 4 + INDENT * (row.depth - 1)
    first_last = row.frames
    frames_text = f"{first_last[0]}-{first_last[1]}" if first_last else ("set-up" if row.setup else "no change")
    room = MARGIN + LABEL_WIDTH - 8 - text_width(frames_text) - 8 - indent
    label = _short(row.label, int(room // LABEL_CHAR))
    ink = INK if row.bars else MUTED
    shapes.append(Text(indent, y + ROW - 5, label, bold=row.depth == 1 and row.kind != "statement", color=ink))
    shapes.append(Text(MARGIN + LABEL_WIDTH - 8, y + ROW - 5, frames_text, anchor="end", color=ink))
    where = f"{file}:{row.line}"
    for bar in row.bars:
        if bar.first is None or bar.last is None:  # both None together: set-up
            shapes.append(Box(x_of(1) - 3, y + 4, 6, ROW - 8, SETUP, "setup", f"{bar.label}: set-up ({where})"))
            continue
        x0, x1 = x_of(bar.first), x_of(min(bar.last, frames) + 1)
        shapes.append(Box(x0, y + 3, max(x1 - x0, 1.5), ROW - 6, color, "bar",
                          f"{bar.label}: frames {bar.first}–{bar.last} ({file}:{bar.line})"))


def _conflict_rows(amap: ActionMap, shapes: list, y: float, x_of, frames: int) -> float:
    """A group at the top of the map, a row for each conflict: what it is,
    its frames, and a bar over them with the whole message as its title."""
    if not amap.conflicts:
        return y
    shapes.append(Box(MARGIN, y, LABEL_WIDTH + PLOT_WIDTH, HEADER, "#fbe9e7", "band"))
    shapes.append(Text(MARGIN + 4, y + HEADER - 6, "conflicts (mopc check lists them)", bold=True))
    y += HEADER
    for c in amap.conflicts:
        shapes.append(Text(MARGIN + 12, y + ROW - 5, _short(c.summary, 52)))
        shapes.append(Text(MARGIN + LABEL_WIDTH - 8, y + ROW - 5, f"{c.first}-{c.last}", anchor="end"))
        x0, x1 = x_of(c.first), x_of(min(c.last, frames) + 1)
        shapes.append(Box(x0, y + 3, max(x1 - x0, 1.5), ROW - 6, CONFLICT[c.severity], "conflict", c.message))
        y += ROW
    return y + 4


def to_svg(width: int, height: int, shapes: list) -> str:
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
           f'viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="{FONT_SIZE}">',
           f'<rect width="{width}" height="{height}" fill="{SHEET}"/>']
    for s in shapes:
        if isinstance(s, Box):
            title = f"<title>{escape(s.title)}</title>" if s.title else ""
            opacity = f' fill-opacity="{s.opacity:g}"' if s.opacity < 1 else ""
            out.append(f'<rect class="{s.kind}" x="{s.x:.1f}" y="{s.y:.1f}" width="{s.w:.1f}" '
                       f'height="{s.h:.1f}" fill="{s.fill}"{opacity}>{title}</rect>')
        elif isinstance(s, Line):
            out.append(f'<line x1="{s.x1:.1f}" y1="{s.y1:.1f}" x2="{s.x2:.1f}" y2="{s.y2:.1f}" stroke="{s.color}"/>')
        else:
            weight = ' font-weight="bold"' if s.bold else ""
            kind = f' class="{s.kind}"' if s.kind else ""
            out.append(f'<text{kind} x="{s.x:.1f}" y="{s.y:.1f}" text-anchor="{s.anchor}" fill="{s.color}"{weight}>'
                       f"{escape(s.text)}</text>")
    out.append("</svg>")
    return "\n".join(out) + "\n"


def to_png(width: int, height: int, shapes: list):
    from PIL import Image, ImageDraw, ImageFont

    image = Image.new("RGB", (width, height), SHEET)
    draw = ImageDraw.Draw(image)
    font = ImageFont.load_default(size=FONT_SIZE)
    bold = ImageFont.load_default(size=FONT_SIZE + 1)
    for s in shapes:
        if isinstance(s, Line):
            draw.line([(s.x1, s.y1), (s.x2, s.y2)], fill=s.color)
    for s in shapes:
        if isinstance(s, Box) and s.opacity < 1:
            image = _see_through(image, s)
            draw = ImageDraw.Draw(image)
        elif isinstance(s, Box):
            draw.rectangle([s.x, s.y, s.x + s.w - 1, s.y + s.h - 1], fill=s.fill)
        elif isinstance(s, Text):
            anchor = {"start": "ls", "middle": "ms", "end": "rs"}[s.anchor]
            draw.text((s.x, s.y), s.text, fill=s.color, font=bold if s.bold else font, anchor=anchor)
    return image


def _see_through(image, box: Box):
    """The picture with a box laid over it at the box's opacity."""
    from PIL import Image, ImageColor, ImageDraw

    layer = Image.new("RGBA", image.size, (0, 0, 0, 0))
    r, g, b = ImageColor.getrgb(box.fill)[:3]
    ImageDraw.Draw(layer).rectangle([box.x, box.y, box.x + box.w - 1, box.y + box.h - 1],
                                    fill=(r, g, b, round(255 * box.opacity)))
    return Image.alpha_composite(image.convert("RGBA"), layer).convert("RGB")


def write(compiled: Compiled, path: str | os.PathLike, depth: int = DEFAULT_DEPTH) -> None:
    suffix = Path(path).suffix.lower()
    if suffix not in (".svg", ".png"):
        raise MopError(f"an action map is an .svg or a .png, not '{path}'")
    width, height, shapes = layout(compiled, depth)
    if suffix == ".png" and height > MAX_PNG_HEIGHT:
        raise MopError(f"this action map would be {height:,} pixels tall, and a PNG of it at most "
                       f"{MAX_PNG_HEIGHT:,} (docs/limits.md): write it as .svg, or give a smaller --depth")
    if suffix == ".svg":
        with atomic_output(path, "w") as f:
            f.write(to_svg(width, height, shapes))
    else:
        image = to_png(width, height, shapes)
        with atomic_output(path) as f:
            image.save(f, format="PNG")
