"""How fast the compiler finds a film's conflicts: axes outside their ranges
and objects passing into each other (mop/conflicts.py, runtime/contacts.py).

Every time is the CPU time of this one thread (`time.thread_time`), the best
of several runs: the machines are shared, and wall-clock time swings with
whatever else runs. Interpreter start-up and compiling are left out; the
check starts from the compiled film.

1. The minute film (examples/hand-minute.mop: 1,440 frames, 16 objects): the
   whole conflict check, side by side with a plain one that tests, on every
   frame, every pair of objects that may meet, every triangle of one against
   every triangle of the other (numpy, each edge of one against each
   triangle of the other, Möller and Trumbore). The plain check is timed on
   every 24th frame and scaled to the film. So that the two are also seen to
   agree on something, the same is done for the film with the fist's thumb
   swung in instead of out, which passes into the fingers: on the frames the
   plain check sees, both must find the same pairs.
2. A program of 100 objects over 10,000 frames: six hands (their objects
   renamed H1_PALM, H1_INDEX1, …) making fists, fans and waves in routines
   that call themselves, and four boxes that fly through them now and then.
3. The broad phase: 1,000 and 5,000 unit cubes on a grid over 10 frames,
   every tenth moved into its neighbour. The check with its sweep and prune,
   side by side with the same check given FCL's dynamic AABB tree
   (DynamicAABBTreeCollisionManager) and given a plain all-pairs comparison
   of the boxes, as the check made before it had a broad phase: the whole
   check's time and its broad phase's alone, and the three must find the
   same conflicts.
4. The language server's second round on the 2,000-line program of
   benchmarks/lsp_bench.py: the first round of an edit without the check
   for objects passing into each other, and the second round alone (what
   the server runs in a thread once the typing stops).

    .venv/bin/python benchmarks/conflicts_bench.py [--runs 3] [--boxes 1000 5000] [--only-boxes]
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from mop.compile import analyse  # noqa: E402
from mop.conflicts import Policy, film_angles, film_moves, find_conflicts  # noqa: E402
from mop.runtime.contacts import (BLOCK_ELEMENTS, Check, Tree, rest_points, surfaces,  # noqa: E402
                                  sweep_and_prune, world_transforms)

EXAMPLES = ROOT / "examples"


def best(runs: int, work) -> tuple[float, object]:
    times, result = [], None
    for _ in range(runs):
        start = time.thread_time()
        result = work()
        times.append(time.thread_time() - start)
    return min(times), result


# ---------------------------------------------------------------- the plain check

def _segments_cross(p0: np.ndarray, p1: np.ndarray, tris: np.ndarray) -> bool:
    """Whether any segment p0→p1 crosses any triangle (Möller–Trumbore)."""
    d = p1 - p0
    e1, e2 = tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    h = np.cross(d[:, None, :], e2[None, :, :])
    a = np.einsum("tk,mtk->mt", e1, h)
    ok = np.abs(a) > 1e-12
    f = np.where(ok, 1.0 / np.where(ok, a, 1.0), 0.0)
    s = p0[:, None, :] - tris[None, :, 0]
    u = f * np.einsum("mtk,mtk->mt", s, h)
    q = np.cross(s, e1[None, :, :])
    v = f * np.einsum("mk,mtk->mt", d, q)
    t = f * np.einsum("tk,mtk->mt", e2, q)
    return bool(np.any(ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= 1)))


def _edges(tris: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return tris.reshape(-1, 3), np.roll(tris, -1, axis=1).reshape(-1, 3)


def plain_check(scene, moves: np.ndarray, angles: np.ndarray, frames: np.ndarray) -> set[tuple[int, str, str]]:
    """(frame, object, object) for each pair whose triangles cross, testing
    every pair on every given frame, all triangles against all."""
    check = Check(scene)
    parts = {s.index: s for s in surfaces(scene)}
    rest = rest_points(scene)
    world = world_transforms(Tree.of(scene), moves[frames], angles[frames])
    owner = np.repeat(np.arange(len(scene.objects)), [o.count for o in scene.objects])
    names = {o.index: o.name for o in scene.objects}
    found = set()
    for i, f in enumerate(frames.tolist()):
        w = world[i][owner]
        points = np.einsum("pij,pj->pi", w[:, :3, :3], rest) + w[:, :3, 3]
        for a, b in check.all_pairs():
            ta, tb = points[parts[a].tris], points[parts[b].tris]
            if _segments_cross(*_edges(ta), tb) or _segments_cross(*_edges(tb), ta):
                found.add((f + 1, *sorted((names[a], names[b]))))
    return found


# ---------------------------------------------------------------- the minute film

def minute(runs: int, text: str, label: str, folder: Path) -> None:
    (folder / "hand.body").write_text((EXAMPLES / "hand.body").read_text(encoding="utf-8"), encoding="utf-8")
    compiled = analyse(text, str(folder / "film.mop"), policy=Policy(limits="off", contacts="off"))
    sched, scene = compiled.schedule, compiled.definitions.scene
    seconds, conflicts = best(runs, lambda: find_conflicts(compiled.definitions, sched, Policy(), []))
    moves, angles = film_moves(sched), film_angles(sched)
    check = Check(scene)
    check.run(moves, angles)
    sample = np.arange(0, sched.frames, 24)
    plain_seconds, plain = best(1, lambda: plain_check(scene, moves, angles, sample))
    plain_film = plain_seconds * sched.frames / len(sample)
    ours = {(f, *sorted(c.objects)) for c in conflicts if c.kind == "contact"
            for f in range(c.first, c.last + 1) if (f - 1) % 24 == 0}
    agree = "agree" if ours == plain else f"DISAGREE: only ours {sorted(ours - plain)}, only plain {sorted(plain - ours)}"
    print(f"{label}: {sched.frames} frames, {len(scene.objects)} objects, {check.pair_count} pairs that may meet")
    print(f"  the conflict check:  {seconds:7.3f} s   ({len(conflicts)} conflicts; {check.tests} FCL tests, "
          f"{check.trees_made} soft trees)")
    print(f"  the plain check:     {plain_film:7.1f} s   (measured on {len(sample)} frames: {plain_seconds:.1f} s); "
          f"{plain_film / seconds:,.0f} times as long")
    print(f"  on the {len(sample)} frames both look at, they {agree} ({len(plain)} pairs and frames in conflict)")


# ---------------------------------------------------------------- 100 objects, 10,000 frames

def renamed_hand(prefix: str) -> str:
    text = (EXAMPLES / "hand.body").read_text(encoding="utf-8")
    return re.sub(r"^(NAME=|FATHER=|END )(\w+)$", lambda m: f"{m[1]}{prefix}{m[2]}", text, flags=re.M)


def box_body(name: str, size: float) -> str:
    s = size / 2
    corners = [(x, y, z) for z in (-s, s) for y in (-s, s) for x in (-s, s)]
    points = "\n".join(f"{i} {x:g} {y:g} {z:g}" for i, (x, y, z) in enumerate(corners, start=1))
    return (f"NAME={name}\nPOINTS\n{points}\nPOLYGONS\n1 3 4 2\n5 6 8 7\n1 2 6 5\n3 7 8 4\n1 5 7 3\n2 4 8 6\n"
            f"END {name}\n")


def crowd_program(hands: int = 6, boxes: int = 4, frames: int = 10_000) -> str:
    fingers = ("INDEX", "MIDDLE", "RING", "LITTLE")
    lines = [f'LOAD "h{k}.body"' for k in range(1, hands + 1)] + ['LOAD "boxes.body"', f"FRAMES {frames}"]
    for k in range(1, hands + 1):
        h = f"H{k}_"
        lines.append(f"FIST{k}: BEGIN")
        lines += [f'  POSITION "{h}{f}{j}", 1, "CLOSED"' for f in fingers for j in (1, 2, 3)]
        lines += [f'  FIRST, FIRST + 20 POSITION "{h}THUMB1", 2, "SPREAD"']
        lines += [f'  LAST - 30, LAST POSITION "{h}THUMB{j}", 1, "CLOSED"' for j in (1, 2, 3)]
        lines.append("END")
        lines.append(f"OPEN{k}: BEGIN")
        lines += [f'  POSITION "{h}{f}{j}", 1, "OPEN"' for f in (*fingers, "THUMB") for j in (1, 2, 3)]
        lines += [f'  POSITION "{h}THUMB1", 2, "TOGETHER"']
        lines.append("END")
        lines.append(f"CYCLE{k}: BEGIN")
        lines += [f"  FIRST, FIRST + 59, SINE FIST{k}", f"  FIRST + 60, FIRST + 119, SINE OPEN{k}",
                  f'  FIRST + 120, FIRST + 179, SINE ROTATE "{h}PALM", 3, 15',
                  f'  FIRST + 180, FIRST + 239, SINE ROTATE "{h}PALM", 3, -15',
                  f"  FIRST + 240, LAST CYCLE{k}", "END"]
        lines += [f'MOVE "{h}PALM", {30 * (k - 1)}, 0, 0', f"{1 + 17 * k}, {frames} CYCLE{k}"]
    for j in range(1, boxes + 1):
        # Across the row of hands and back, at the height of the fingers, every 2,500 frames.
        lines += [f'MOVE "BOX{j}", -20, {4 + 3 * j}, {2 * j - 5}']
        for lap in range(0, frames, 2500):
            a = lap + 1 + 300 * j
            lines += [f'{a}, {a + 999}, SINE MOVE "BOX{j}", {30 * hands + 20}, 0, 0',
                      f'{a + 1000}, {a + 1999}, SINE MOVE "BOX{j}", {-(30 * hands + 20)}, 0, 0']
    return "\n".join(lines) + "\n"


def crowd(runs: int, folder: Path) -> None:
    for k in range(1, 7):
        (folder / f"h{k}.body").write_text(renamed_hand(f"H{k}_"), encoding="utf-8")
    (folder / "boxes.body").write_text("".join(box_body(f"BOX{j}", 2.0) for j in range(1, 5)), encoding="utf-8")
    text = crowd_program()
    start = time.thread_time()
    compiled = analyse(text, str(folder / "crowd.mop"), policy=Policy(limits="off", contacts="off"))
    compile_seconds = time.thread_time() - start
    assert not compiled.errors, [e.format() for e in compiled.errors[:3]]
    sched, scene = compiled.schedule, compiled.definitions.scene
    seconds, conflicts = best(runs, lambda: find_conflicts(compiled.definitions, sched, Policy(), []))
    check = Check(scene)
    check.run(film_moves(sched), film_angles(sched))
    print(f"crowd: {sched.frames:,} frames, {len(scene.objects)} objects, {check.pair_count:,} pairs that may meet "
          f"({len(text.splitlines())} lines of MOP, compiled in {compile_seconds:.1f} s)")
    print(f"  the conflict check:  {seconds:7.2f} s   ({len(conflicts)} conflicts; {check.tests:,} FCL tests, "
          f"{check.trees_made:,} soft trees)")


# ---------------------------------------------------------------- many small boxes: the broad phase

def all_pairs(lo: np.ndarray, hi: np.ndarray, limit: int):
    """The broad phase as it was: every pair of boxes compared (in numpy, in
    batches of BLOCK_ELEMENTS pairs so that memory stays bounded)."""
    n = len(lo)
    a_all, b_all = np.triu_indices(n, 1)
    out_a, out_b, found = [], [], 0
    for at in range(0, len(a_all), BLOCK_ELEMENTS):
        a, b = a_all[at:at + BLOCK_ELEMENTS], b_all[at:at + BLOCK_ELEMENTS]
        ok = np.all(lo[a] <= hi[b], axis=1) & np.all(lo[b] <= hi[a], axis=1)
        found += int(ok.sum())
        if found > limit:
            return None, None
        out_a.append(a[ok])
        out_b.append(b[ok])
    return np.concatenate(out_a), np.concatenate(out_b)


def fcl_tree(lo: np.ndarray, hi: np.ndarray, limit: int):
    """The broad phase by FCL's dynamic AABB tree
    (DynamicAABBTreeCollisionManager): a box object for each box, the pairs
    whose boxes meet handed to a Python callback one by one (for boxes with
    distinct centres, as the benchmark's are)."""
    import fcl

    centres = (lo + hi) / 2
    objects = [fcl.CollisionObject(fcl.Box(*np.maximum(h - l, 1e-12)), fcl.Transform(c))
               for l, h, c in zip(lo, hi, centres)]
    # The callback is handed new wrappers of the objects, not these: each box is known by its centre.
    row = {tuple(c): i for i, c in enumerate(centres.tolist())}
    assert len(row) == len(objects), "fcl_tree needs boxes with distinct centres"
    manager = fcl.DynamicAABBTreeCollisionManager()
    manager.registerObjects(objects)
    manager.setup()
    found = []

    def met(o1, o2, _data) -> bool:
        found.append((row[tuple(o1.getTranslation())], row[tuple(o2.getTranslation())]))
        return len(found) > limit

    manager.collide(None, met)
    if len(found) > limit:
        return None, None
    pairs = np.array(sorted((min(p), max(p)) for p in found), dtype=np.intp).reshape(-1, 2)
    return pairs[:, 0], pairs[:, 1]


def boxes_program(count: int, frames: int = 10) -> tuple[str, str]:
    """`count` unit cubes 3 apart on a square grid (a body file), and a
    program in which every tenth one moves 2.5 along the row over `frames`
    frames, into the next one from frame 0.8 · frames on."""
    side = int(np.ceil(np.sqrt(count)))
    names = [f"B{i}" for i in range(count)]
    body = "".join(box_body(name, 1.0) for name in names)  # each at the origin, moved to its place at set-up
    lines = ['LOAD "many.body"']
    for i, name in enumerate(names):
        lines.append(f'MOVE "{name}", {3 * (i % side)}, {3 * (i // side)}, 0')
    for i in range(0, count, 10):
        lines.append(f'1, {frames} MOVE "{names[i]}", 2.5, 0, 0')
    return body, "\n".join(lines) + "\n"


def many_boxes(runs: int, count: int, folder: Path) -> None:
    body, text = boxes_program(count)
    (folder / "many.body").write_text(body, encoding="utf-8")
    compiled = analyse(text, str(folder / "many.mop"), policy=Policy(limits="off", contacts="off"))
    assert not compiled.errors, [e.format() for e in compiled.errors[:3]]
    sched, scene = compiled.schedule, compiled.definitions.scene
    moves, angles = film_moves(sched), film_angles(sched)
    found, seconds, broad = {}, {}, {}
    for name, meeting in (("sweep and prune", sweep_and_prune), ("FCL's AABB tree", fcl_tree),
                          ("all pairs", all_pairs)):
        spent = [0.0]

        def timed(lo, hi, limit, meeting=meeting, spent=spent):
            start = time.thread_time()
            try:
                return meeting(lo, hi, limit)
            finally:
                spent[0] += time.thread_time() - start

        check = Check(scene, meeting=timed)
        n = runs if name != "all pairs" else 1
        seconds[name], result = best(n, lambda check=check: check.run(moves, angles))
        broad[name] = spent[0] / n
        found[name] = [(p.subject, p.into, p.first, p.last, p.worst) for p in result]
    same = "the same conflicts" if len({tuple(v) for v in found.values()}) == 1 else "DIFFERENT conflicts"
    print(f"{count:,} boxes: {sched.frames} frames, {check.pair_count:,} pairs that may meet, "
          f"{check.pair_frames:,} pair-frames whose boxes meet, {len(found['all pairs'])} conflicts ({same})")
    for name in seconds:
        print(f"  {name:16} the check {seconds[name]:7.2f} s ({seconds['all pairs'] / seconds[name]:5.1f}×), "
              f"its broad phase {broad[name]:7.3f} s ({broad['all pairs'] / broad[name]:6.1f}×)")


def second_round(runs: int, folder: Path) -> None:
    import shutil

    sys.path.insert(0, str(ROOT / "benchmarks"))
    import lsp_bench

    from mop.lsp.analysis import analyse as analyse_in_editor
    from mop.lsp.incremental import Parser

    shutil.copy(lsp_bench.BODY, folder / "finger.body")
    text, file, parser = lsp_bench.program(), str(folder / "big.mop"), Parser()
    analyse_in_editor(text, file, folder, parser)
    edited = lsp_bench.edits(text, 1)[0][0]
    first, a = best(runs, lambda: analyse_in_editor(edited, file, folder, parser))
    seconds, found = best(runs, lambda: a.contact_check().run())
    print(f"the language server, {text.count(chr(10))} lines: first round {first * 1000:.0f} ms, "
          f"second round {seconds * 1000:.0f} ms ({len(found)} conflicts)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--boxes", type=int, nargs="*", default=[1000, 5000],
                        help="the scenes of many boxes to run (default: 1000 5000)")
    parser.add_argument("--only-boxes", action="store_true", help="run only the scenes of many boxes")
    args = parser.parse_args()
    film = (EXAMPLES / "hand-minute.mop").read_text(encoding="utf-8")
    swung_in = film.replace('  LAST - 35, LAST - 18, SINE POSITION "THUMB1", 2, "SPREAD"\n', "")
    assert swung_in != film
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        if not args.only_boxes:
            minute(args.runs, film, "the minute film", folder)
            minute(args.runs, swung_in, "the minute film, the fist's thumb swung in", folder)
            crowd(args.runs, folder)
        for count in args.boxes:
            many_boxes(args.runs, count, folder)
        if not args.only_boxes:
            second_round(args.runs, folder)


if __name__ == "__main__":
    main()
