"""Draw the pictures of the hand that the documentation shows.

    python docs/images/make_images.py

The hand is generated (examples/make_hand.py), so its pictures go stale when
the generator changes; this script draws them again from the films, with the
same `mopc contact` a reader can run:

* figure2.png (README.md): the paper's Figure 2, eleven frames of
  examples/figure2.mop, subdivided twice and anti-aliased, as `make demo`
  draws it;
* figure2-subdivided.png (docs/renderer.md): four of those frames as the
  body file's polygons, above, and subdivided twice, below: the paper's
  distorted joints against smooth ones.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

from PIL import Image

HERE = Path(__file__).resolve().parent
FIGURE2 = HERE.parent.parent / "examples" / "figure2.mop"


def contact(out: Path, *options: str) -> Image.Image:
    subprocess.run([sys.executable, "-m", "mop", "contact", str(FIGURE2), "-o", str(out), *options],
                   check=True, stderr=subprocess.DEVNULL)
    return Image.open(out).convert("RGB")


def one_above_the_other(top: Image.Image, bottom: Image.Image) -> Image.Image:
    sheet = Image.new("RGB", (max(top.width, bottom.width), top.height + bottom.height), top.getpixel((0, 0)))
    sheet.paste(top, (0, 0))
    sheet.paste(bottom, (0, top.height))
    return sheet


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        contact(work / "figure2.png", "--frames", "11", "--subdivide", "2", "--aa").save(HERE / "figure2.png")
        four = ("--frames", "4", "--columns", "4", "--size", "200x150")
        polygons = contact(work / "polygons.png", *four)
        smooth = contact(work / "smooth.png", *four, "--subdivide", "2")
        one_above_the_other(polygons, smooth).save(HERE / "figure2-subdivided.png")
    print(f"wrote {HERE / 'figure2.png'} and {HERE / 'figure2-subdivided.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
