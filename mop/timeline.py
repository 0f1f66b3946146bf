"""The action map (the paper's Figure 6): one bar per statement instance along
the frame axis, grouped under the routine call or group of the known list that
made it, each labelled, with frame numbers along the top.

The film's conflicts (mop/conflicts.py) are marked on it: a band of their
colour across the whole map over the frames of each, and a row for each at
the top that names it, so that the bars under a band are the statements
that were moving then.

The picture is laid out once, as rectangles, lines and text, then written as
SVG or drawn into a PNG, so both formats show the same map."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from html import escape
from pathlib import Path

from . import ast
from .compile import Compiled
from .runtime.atomic import atomic_output
from .runtime.errors import MopError
from .expand import Instance

ROW = 18
HEADER = 22
LABEL_WIDTH = 300
PLOT_WIDTH = 900
MARGIN = 12
AXIS_HEIGHT = 30
FONT_SIZE = 12
COLORS = ["#4e79a7", "#f28e2b", "#59a14f", "#e15759", "#76b7b2", "#edc948", "#b07aa1", "#ff9da7", "#9c755f"]
INK, GRID, SHEET, SETUP = "#222222", "#dddddd", "#ffffff", "#888888"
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


@dataclass
class Line:
    x1: float
    y1: float
    x2: float
    y2: float
    color: str


def _source(lines: list[str], node) -> str:
    """What the program says at a node's span (one line of it)."""
    s = node.span
    if not 1 <= s.line <= len(lines):
        return ""
    line = lines[s.line - 1]
    end = s.end_col if s.end_line == s.line and s.end_col else len(line) + 1
    return " ".join(line[s.col - 1:end - 1].split())


def _short(text: str, width: int = 38) -> str:
    return text if len(text) <= width else text[:width - 1] + "…"


def _group_title(text: list[str], root) -> str:
    if isinstance(root, ast.Group):
        name = f"{root.label.name.text}: " if root.label else ""
        period = f"{_source(text, root.period)} " if root.period else ""
        return f"{name}{period}BEGIN … END  (line {root.span.line})"
    return f"{_source(text, root)}  (line {root.span.line})"


def _nice_step(frames: int, target_ticks: int = 10) -> int:
    raw = max(frames / target_ticks, 1)
    power = 10 ** math.floor(math.log10(raw))
    for m in (1, 2, 5, 10):
        if m * power >= raw:
            return int(m * power)
    return int(10 * power)


def layout(compiled: Compiled) -> tuple[int, int, list]:
    """The map's size and its shapes."""
    if compiled.errors:
        raise MopError("the program has errors; `mopc check` lists them")
    text = compiled.program.text.split("\n")  # split once: a label is a line of it
    sched = compiled.schedule
    frames = max(sched.frames, 1)
    groups: dict[int, list[Instance]] = {}
    roots: dict[int, object] = {}
    plain: list[Instance] = []
    for inst in sched.instances:
        root = inst.root
        if isinstance(root, ast.Statement) and root is inst.statement:
            plain.append(inst)
        else:
            groups.setdefault(id(root), []).append(inst)
            roots[id(root)] = root
    ordered = sorted(groups.values(), key=lambda g: (min(i.start or 0 for i in g), g[0].root.span.line))
    if plain:
        ordered.insert(0, plain)

    def x_of(frame: float) -> float:
        return MARGIN + LABEL_WIDTH + (frame - 1) / frames * PLOT_WIDTH

    shapes: list = []
    y = MARGIN + AXIS_HEIGHT
    top = y
    y = _conflict_rows(compiled, shapes, y, x_of, frames)
    for gi, group in enumerate(ordered):
        title = "statements of the known list" if group is plain else _group_title(text, group[0].root)
        shapes.append(Box(MARGIN, y, LABEL_WIDTH + PLOT_WIDTH, HEADER, "#f0f0f0", "band"))
        shapes.append(Text(MARGIN + 4, y + HEADER - 6, _short(title, 110), bold=True))
        y += HEADER
        color = COLORS[gi % len(COLORS)]
        for inst in sorted(group, key=lambda i: (i.start or 0, i.statement.span.line, i.end or 0)):
            calls = inst.calls
            via = f"{calls[-1].instruction.text} › " if calls else ""
            label = _short(via + _source(text, inst.statement))
            # The frames it moves on: its period, cut to its calls' frames.
            first, last = inst.applied or (None, None)
            frames_text = "set-up" if inst.start is None else f"{first}-{last}"
            shapes.append(Text(MARGIN + 12, y + ROW - 5, label))
            shapes.append(Text(MARGIN + LABEL_WIDTH - 8, y + ROW - 5, frames_text, anchor="end"))
            if inst.start is None:
                shapes.append(Box(x_of(1) - 3, y + 4, 6, ROW - 8, SETUP, "setup", f"{label}: set-up"))
            else:
                x0, x1 = x_of(first), x_of(min(last, frames) + 1)
                cut = "" if (first, last) == (inst.start, inst.end) else f" (of {inst.start}–{inst.end}, cut by its call)"
                shapes.append(Box(x0, y + 3, max(x1 - x0, 1.5), ROW - 6, color, "bar",
                                  f"{label}: frames {first}–{last}{cut}"))
            y += ROW
        y += 4
    height = int(y + MARGIN)
    width = MARGIN * 2 + LABEL_WIDTH + PLOT_WIDTH
    bands = [Box(x_of(c.first), top, max(x_of(c.last + 1) - x_of(c.first), 1.5), y - top, CONFLICT[c.severity],
                 "conflict-frames", f"{c.frames}: {c.summary}", BAND_OPACITY) for c in compiled.conflicts]
    step = _nice_step(frames)
    ticks = [1] + list(range(step, frames + 1, step))
    if ticks[-1] != frames:
        ticks.append(frames)
    grid = []
    for f in ticks:
        x = x_of(f)
        grid.append(Line(x, MARGIN + AXIS_HEIGHT - 6, x, height - MARGIN, GRID))
        grid.append(Text(x, MARGIN + AXIS_HEIGHT - 10, str(f), anchor="middle"))
    conflicts = f", {len(compiled.conflicts)} conflict{'s' if len(compiled.conflicts) != 1 else ''}" \
        if compiled.conflicts else ""
    grid.append(Text(MARGIN, MARGIN + 12, f"action map: {sched.frames} frames, "
                                          f"{len(sched.instances)} instances{conflicts}", bold=True))
    return width, height, grid + bands + shapes


def _conflict_rows(compiled: Compiled, shapes: list, y: float, x_of, frames: int) -> float:
    """A group at the top of the map, a row for each conflict: what it is,
    its frames, and a bar over them with the whole message as its title."""
    found = sorted(compiled.conflicts, key=lambda c: (c.first, c.last, c.summary))
    if not found:
        return y
    shapes.append(Box(MARGIN, y, LABEL_WIDTH + PLOT_WIDTH, HEADER, "#fbe9e7", "band"))
    shapes.append(Text(MARGIN + 4, y + HEADER - 6, "conflicts (mopc check lists them)", bold=True))
    y += HEADER
    for c in found:
        shapes.append(Text(MARGIN + 12, y + ROW - 5, _short(c.summary)))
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
            out.append(f'<text x="{s.x:.1f}" y="{s.y:.1f}" text-anchor="{s.anchor}" fill="{INK}"{weight}>'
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
            draw.text((s.x, s.y), s.text, fill=INK, font=bold if s.bold else font, anchor=anchor)
    return image


def _see_through(image, box: Box):
    """The picture with a box laid over it at the box's opacity."""
    from PIL import Image, ImageColor, ImageDraw

    layer = Image.new("RGBA", image.size, (0, 0, 0, 0))
    r, g, b = ImageColor.getrgb(box.fill)
    ImageDraw.Draw(layer).rectangle([box.x, box.y, box.x + box.w - 1, box.y + box.h - 1],
                                    fill=(r, g, b, round(255 * box.opacity)))
    return Image.alpha_composite(image.convert("RGBA"), layer).convert("RGB")


def write(compiled: Compiled, path: str | os.PathLike) -> None:
    suffix = Path(path).suffix.lower()
    if suffix not in (".svg", ".png"):
        raise MopError(f"an action map is an .svg or a .png, not '{path}'")
    width, height, shapes = layout(compiled)
    if suffix == ".svg":
        with atomic_output(path, "w") as f:
            f.write(to_svg(width, height, shapes))
    else:
        image = to_png(width, height, shapes)
        with atomic_output(path) as f:
            image.save(f, format="PNG")
