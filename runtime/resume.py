"""Renders that resume: `mopc run … -o DIR/ --resume`.

A folder of frames is usually filled beside its place and swapped in whole at
the end (runtime/atomic.py), so an interrupted render leaves nothing, and a
long one starts again from its first frame. With `--resume` the frames are
written into the folder itself instead, each under a temporary name and then
renamed, so that the folder only ever holds whole frames, and a manifest
beside them (`.mopc-resume`) says what made them: a digest of the program's
instructions, of every file it reads (bodies, READ files), of the options that
change a picture (--size, --shading, --subdivide, --aa, --frames) and of mopc's version, then one
line a frame with the digest of its file. A later `--resume` of the same
render draws only the frames that are missing, or whose file no longer has
its digest; one of a changed program, body or option is refused, since its
frames could not be told from the old ones without drawing them all.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Literal

from .atomic import MARKER, MARKER_HEADER, check_replaceable
from .errors import MopError

MANIFEST = ".mopc-resume"


def identity(bytecode: bytes, inputs: list[tuple[str, Path]], options: dict, version: str) -> dict:
    """What the frames of a render depend on, as digests by name."""
    found = {"mopc": version, "options": json.dumps(options, sort_keys=True),
             "instructions": hashlib.sha256(bytecode).hexdigest()}
    for what, path in inputs:
        try:
            digest = hashlib.sha256(Path(path).read_bytes()).hexdigest()
        except OSError:
            digest = "unreadable"  # the run itself says why
        found[f"{what} '{os.fspath(path)}'"] = digest
    return found


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


class ResumableFrames:
    """`-o DIR/ --resume`: PNG frames written into DIR as they are drawn,
    with the manifest that lets a later run draw only what is missing.
    Like PngFrames it takes `add` (pixels) and `add_encoded` (PNG bytes)."""

    def __init__(self, folder: str | os.PathLike, ident: dict, prefix: str = "frame_", suffix: str = ".png"):
        self.shown = os.fspath(folder)
        self.folder = Path(os.path.realpath(folder))
        self.ident, self.prefix, self.suffix = ident, prefix, suffix
        self.done: set[int] = set()  # frames already there, whole, from an earlier run
        self.drawn = 0  # frames drawn by this run

    def name(self, number: int) -> str:
        return f"{self.prefix}{number:04d}{self.suffix}"

    def __enter__(self) -> ResumableFrames:
        self._drop_partial()
        check_replaceable(self.shown)
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise MopError(f"cannot write frames into '{self._slash()}': {err.strerror or err}") from None
        earlier = self._read_manifest()
        if earlier is not None:
            changed = [key for key in {**earlier[0], **self.ident} if earlier[0].get(key) != self.ident.get(key)]
            if changed:
                raise MopError(f"cannot resume '{self._slash()}': its frames were drawn by another render "
                               f"({self._what_changed(changed[0])} is not the same); render it again without "
                               "--resume, or into another folder")
            self.done = {n for n, digest in earlier[1].items() if self._whole(n, digest)}
        self._write_marker_and_manifest()
        return self

    def __exit__(self, *exc) -> Literal[False]:
        self._drop_partial()
        return False  # whatever happened, the whole frames stay: a later --resume goes on from them

    def add(self, number: int, rgb) -> None:
        from .parallel import png_bytes

        self.add_encoded(number, png_bytes(rgb))

    def add_encoded(self, number: int, data: bytes) -> None:
        name = self.name(number)
        # Listed in the marker before it exists, so a run killed at any moment
        # leaves a folder the next run takes as mopc's own.
        with open(self.folder / MARKER, "a", encoding="utf-8") as marker:
            marker.write(f"{name}\n")
        tmp = self.folder / f".{name}.part"
        tmp.write_bytes(data)
        os.replace(tmp, self.folder / name)
        with open(self.folder / MANIFEST, "a", encoding="utf-8") as manifest:
            manifest.write(f"{name} {_digest(data)}\n")
        self.drawn += 1

    # -- the folder -------------------------------------------------------

    def _slash(self) -> str:
        return self.shown if self.shown.endswith(("/", os.sep)) else self.shown + "/"

    def _drop_partial(self) -> None:
        """A frame being written when the run stopped: never a whole one."""
        if self.folder.is_dir():
            for p in self.folder.glob(f".{self.prefix}*{self.suffix}.part"):
                p.unlink(missing_ok=True)

    def _read_manifest(self) -> tuple[dict, dict[int, str]] | None:
        """(identity, {frame: digest}) of an earlier --resume; None without one."""
        from .source import read_source

        if not (self.folder / MANIFEST).exists():
            return None
        text = read_source(self.folder / MANIFEST, "resume manifest")
        lines = text.splitlines()
        try:
            ident = json.loads(lines[0])
        except (IndexError, ValueError):
            return None  # damaged: nothing in the folder can be trusted, so every frame is drawn
        frames = {}
        for line in lines[1:]:
            name, _, digest = line.partition(" ")
            number = name[len(self.prefix):-len(self.suffix)] if name.endswith(self.suffix) else ""
            if name.startswith(self.prefix) and number.isdigit():
                frames[int(number)] = digest
        return ident, frames

    def _whole(self, number: int, digest: str) -> bool:
        try:
            return _digest((self.folder / self.name(number)).read_bytes()) == digest
        except OSError:
            return False

    def _write_marker_and_manifest(self) -> None:
        kept = sorted(self.name(n) for n in self.done)
        manifest = json.dumps(self.ident, sort_keys=True) + "\n" + "".join(
            f"{name} {_digest((self.folder / name).read_bytes())}\n" for name in kept)
        (self.folder / MANIFEST).write_text(manifest, encoding="utf-8")
        present = sorted(p.name for p in self.folder.iterdir() if p.name not in (MARKER, MANIFEST))
        (self.folder / MARKER).write_text(MARKER_HEADER + "".join(f"{n}\n" for n in [MANIFEST, *present]),
                                          encoding="utf-8")

    def _what_changed(self, key: str) -> str:
        if key == "options":
            return "--size, --shading, --subdivide, --aa or --frames"
        if key == "mopc":
            return f"mopc's version ({self.ident.get(key)})"
        if key == "instructions":
            return "the program's instructions"
        return key
