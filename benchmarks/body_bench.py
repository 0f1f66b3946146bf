"""Loading a large body: render_bench.py's torus (one object, 10,003 points,
20,000 triangles), as `mopc run` loads it (`Scene.load_body`), in two parts:

* the parse: the text into statements (`parse_body`, its cache emptied first);
  `mopc` does it once, and forked workers inherit it;
* the rest: the statements checked (`check_body`) and committed to a scene
  (`Scene._add`); every worker does it again.

Each part is timed against a baseline in the same process, round by round in
turn: by default the code of another commit (`--baseline main`), its runtime/
taken out of git into a temporary folder and imported beside this one; and,
in this code, the whole text through lark (`parse_body_whole`, what a body
that is not plainly valid still takes). Times are CPU seconds of this process
(the machine is shared), best and median of the rounds; the statements, the
scene's points and polygons and the posed points are checked to be the same.
A torus with one bad line at its end times the way to a syntax error, and
the paper's hand (examples/hand.body), the parse alone.

    .venv/bin/python benchmarks/body_bench.py [--rounds 5] [--baseline main] [--rings 100 --sides 100]
"""

from __future__ import annotations

import argparse
import importlib
import os
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from io import BytesIO
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from render_bench import torus_body_text  # noqa: E402

import mop.runtime  # noqa: E402
from mop.runtime import body, scene  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def baseline_runtime(ref: str, folder: Path):
    """runtime/ of commit `ref` as the package `baseline_runtime`, with this
    build's C modules (their sources are the same or the ABI check refuses them)."""
    archive = subprocess.run(["git", "archive", ref, "runtime"], cwd=ROOT, check=True, capture_output=True).stdout
    with tarfile.open(fileobj=BytesIO(archive)) as tar:
        tar.extractall(folder, filter="data")
    package = folder / "baseline_runtime"
    (folder / "runtime").rename(package)
    for so in Path(mop.runtime.__file__).parent.glob("_*.so"):
        shutil.copy(so, package / so.name)
    sys.path.insert(0, str(folder))
    return importlib.import_module("baseline_runtime.body"), importlib.import_module("baseline_runtime.scene")


def uncached(module):
    """The parse of `module`, its cache of recent texts emptied each time."""
    def parse(text: str, file: str):
        module._parsed_body.cache_clear()
        return module.parse_body(text, file)
    return parse


def load_in_parts(parse, check_body, scene_class, text: str) -> tuple[float, float, object, list]:
    t0 = time.process_time()
    statements = parse(text, "torus.body")
    t1 = time.process_time()
    s = scene_class()
    s._add(check_body(statements, "torus.body", text, s), "torus.body")
    t2 = time.process_time()
    return t1 - t0, t2 - t1, s, statements


def error_time(parse, text: str) -> tuple[float, list[str]]:
    t0 = time.process_time()
    try:
        parse(text, "torus.body")
    except Exception as e:  # MopErrors, of this code or of the baseline's
        if type(e).__name__ != "MopErrors":
            raise
        said = [f"{x.span}: {x.message}" for x in e.errors]
    else:
        raise SystemExit("the bad torus loaded")
    return time.process_time() - t0, said


def same_scene(a, b) -> bool:
    a.axis_angles[:] = b.axis_angles[:] = 30.0
    return (np.array_equal(a._rest, b._rest) and np.array_equal(a._poly_vertices, b._poly_vertices)
            and np.array_equal(a._poly_start, b._poly_start) and np.array_equal(a.pose().points, b.pose().points))


def summary(times: list[float]) -> str:
    return f"{min(times):.3f} s (median {statistics.median(times):.3f})"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--baseline", default="main", help="the commit to compare with ('' for none)")
    p.add_argument("--rings", type=int, default=100)
    p.add_argument("--sides", type=int, default=100)
    args = p.parse_args()
    text = torus_body_text(args.rings, args.sides)
    bad = text + "POINTS 1\n"  # one bad line, the last
    body._parser()  # the grammar built once, outside the times
    ways = {"this code": (uncached(body), body.check_body, scene.Scene),
            "this code, the whole text by lark": (body.parse_body_whole, body.check_body, scene.Scene)}
    with tempfile.TemporaryDirectory() as tmp:
        if args.baseline:
            base_body, base_scene = baseline_runtime(args.baseline, Path(tmp))
            base_body._parser()
            ways[f"baseline ({args.baseline})"] = (uncached(base_body), base_body.check_body, base_scene.Scene)
        parses: dict[str, list[float]] = {k: [] for k in ways}
        rests: dict[str, list[float]] = {k: [] for k in ways}
        errors: dict[str, list[float]] = {k: [] for k in ways}
        said: dict[str, list[str]] = {}
        loads = [f"{os.getloadavg()[0]:.1f}"]
        for _ in range(args.rounds):
            scenes, statements = {}, {}
            for name, (parse, check, scene_class) in ways.items():
                t_parse, t_rest, scenes[name], statements[name] = load_in_parts(parse, check, scene_class, text)
                parses[name].append(t_parse)
                rests[name].append(t_rest)
                t_error, said[name] = error_time(parse, bad)
                errors[name].append(t_error)
            first = next(iter(ways))
            for name in ways:
                if not same_scene(scenes[first], scenes[name]):
                    raise SystemExit(f"{name}: another scene than {first}'s")
                if name.startswith("this") and statements[name] != statements[first]:
                    raise SystemExit(f"{name}: other statements than {first}'s")
                if said[name] != said[first]:
                    raise SystemExit(f"{name}: other errors than {first}'s: {said[name]} / {said[first]}")
            loads.append(f"{os.getloadavg()[0]:.1f}")
    n_points, n_polygons = len(scenes[first]._rest), len(scenes[first]._poly_start) - 1
    print(f"torus: {n_points:,} points, {n_polygons:,} polygons, {len(text) / 1e6:.2f} MB; CPU seconds, best of "
          f"{args.rounds} rounds; load average {' → '.join(loads)}")
    against = f"baseline ({args.baseline})" if args.baseline else "this code, the whole text by lark"
    for name in ways:
        total = [a + b for a, b in zip(parses[name], rests[name])]
        ratio = min(parses[against]) + min(rests[against])
        print(f"  {name}: parse {summary(parses[name])}, the rest {summary(rests[name])}, both "
              f"{summary(total)} — {ratio / (min(parses[name]) + min(rests[name])):.1f}× faster than {against}; "
              f"the rest alone {min(rests[against]) / min(rests[name]):.1f}×; to a syntax error "
              f"{summary(errors[name])}")
    print(f"  the same statements, scene, posed points and errors ({said[first][0]})")
    hand = (ROOT / "examples" / "hand.body").read_text(encoding="utf-8")
    for name, (parse, _, _) in ways.items():
        times = []
        for _ in range(args.rounds * 10):
            t = time.process_time()
            parse(hand, "hand.body")
            times.append(time.process_time() - t)
        print(f"  the paper's hand (examples/hand.body), parsed by {name}: {min(times) * 1e3:.1f} ms "
              f"(median {statistics.median(times) * 1e3:.1f})")


if __name__ == "__main__":
    main()
