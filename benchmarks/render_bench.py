"""Frames per second of MOP's renderer against two others, in one run.

Renderers, on the same frames (640×480, smooth shaded, new vertex positions
every frame, the picture read back into a numpy array):

* MOP's Watkins scan-line renderer in C — the C scan-line pass alone (one
  `mop_render` call on posed points, through cffi, as the target names it),
  `Renderer.draw` (the same with the Python wrapper's checks and buffers, on the scene's prepared Mesh),
  and the full frame (pose, project, clip, render, through the wrapper);
* a straightforward z-buffer written in numpy (the baseline any Python
  programmer would write first);
* Mesa's llvmpipe through moderngl on a headless EGL context, with one thread
  and with its default threads, each in a subprocess of this run (llvmpipe
  reads LP_NUM_THREADS when it starts). It needs Debian's libegl1,
  libegl-mesa0 and libgl1-mesa-dri and `pip install 'mop-lang[bench]'`; if it
  cannot run, the script says so plainly and goes on.

Scenes, each posed anew every frame: the paper's hand (examples/hand.body,
274 points, 353 polygons, one closed surface), on which the hand targets are
judged; handlike.py's body of the same size, which is open where its fingers
meet the palm, so MOP's renderer can leave out the back faces of only a few of
its polygons (runtime/solids.py); and a 20,000-polygon torus. llvmpipe draws
every face, as the targets were set against; the same run also times it with
OpenGL's back-face culling on, which is what a GL program would switch on for
a closed body, and prints that ratio too.

    .venv/bin/python benchmarks/render_bench.py [--seconds 2]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
# The reference bodies and the numpy pose live with the tests, which check against them.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "reference"))
from handlike import handlike_body_text  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

from mop.runtime.camera import resolve_camera  # noqa: E402
from mop.runtime._raster import ffi, lib  # noqa: E402
from mop.runtime.raster import Renderer  # noqa: E402
from mop.runtime.scene import Scene  # noqa: E402
from mop.runtime.solids import closed_surfaces  # noqa: E402

WIDTH, HEIGHT = 640, 480
AMBIENT, INTENSITY = 0.2, 0.8
POSES = 48  # distinct poses cycled through, so every frame has new vertices


def torus_body_text(rings: int = 100, sides: int = 100) -> str:
    """One object, a torus of rings × sides × 2 triangles, turning about an axis."""
    lines = ["# a torus for the renderer benchmark", "NAME=TORUS", "COLOR=0.8 0.7 0.6", "POINTS"]
    n = 0
    for i in range(rings):
        u = 2 * np.pi * i / rings
        for j in range(sides):
            v = 2 * np.pi * j / sides
            r = 3 + np.cos(v)
            n += 1
            lines.append(f"{n} {r * np.cos(u):.6f} {r * np.sin(u):.6f} {np.sin(v):.6f}")
    lines += [f"{n + 1} 0 0 0", f"{n + 2} 1 0 0", f"{n + 3} 0 1 0", "POLYGONS"]
    for i in range(rings):
        for j in range(sides):
            a = i * sides + j + 1
            b = ((i + 1) % rings) * sides + j + 1
            c = ((i + 1) % rings) * sides + (j + 1) % sides + 1
            d = i * sides + (j + 1) % sides + 1
            lines += [f"{a} {b} {c}", f"{a} {c} {d}"]
    lines += [f"AXIS 1 {n + 2} {n + 1} {n + 3}", "END TORUS"]
    return "\n".join(lines) + "\n"


SCENES = ("hand", "handlike", "torus")


def make_scene(name: str) -> Scene:
    scene = Scene()
    if name == "hand":
        scene.load_body(EXAMPLES / "hand.body")
    else:
        scene.load_body(f"{name}.body", handlike_body_text() if name == "handlike" else torus_body_text())
    return scene


def poses_of(scene: Scene, count: int):
    """`count` poses, every axis at a new angle each time."""
    rng = np.random.default_rng(1972)
    out = []
    for _ in range(count):
        scene.axis_angles[:] = rng.uniform(0, 60, len(scene.axis_angles))
        out.append(scene.pose())
    return out


def camera_for(scene: Scene):
    lo, hi = scene.bounds()
    return resolve_camera(None, None, WIDTH, HEIGHT, lo, hi)


def colors_of(scene: Scene, pose) -> np.ndarray:
    return np.array([o.color for o in scene.objects])[pose.poly_object]


def timed(step, seconds: float, least: int = 3, windows: int = 5) -> float:
    """Frames a second of step(i): the best of `windows` runs that together
    last about `seconds`, after a warm-up as long as one."""
    return timed_together({"step": step}, seconds, least, windows)["step"]


def timed_together(steps: dict, seconds: float, least: int = 3, windows: int = 5, clock=time.perf_counter) -> dict:
    """Frames a second of each step(i), best of `windows` windows each, the
    steps taking turns window by window. This machine's speed swings by a
    quarter or more from one second to the next: taking turns lets a slow
    spell fall on every step alike, and the best window is the figure least
    disturbed by the rest of the machine. `clock`: wall time, or for instance
    time.thread_time, the CPU time of this thread, which other work on the
    machine disturbs less (benchmarks/render_ab.py)."""
    frames = dict.fromkeys(steps, 0)
    best = dict.fromkeys(steps, 0.0)
    for window in range(windows + 1):   # the first round warms up: pages, caches
        for name, step in steps.items():
            count, start = 0, clock()
            while count < least or clock() - start < seconds / windows:
                step(frames[name])
                frames[name] += 1
                count += 1
            if window:
                best[name] = max(best[name], count / (clock() - start))
    return best


# ------------------------------------------------------------------ MOP

def bare_c_call(scene: Scene, poses, colors, camera, ffi=ffi, lib=lib):
    """step(i) calling mop_render alone on pose i: the structs, the closed
    surfaces and the workspace made once, a new picture array each frame as
    Renderer.draw makes, and nothing checked in Python. `ffi` and `lib`
    may be another build of the module (benchmarks/render_ab.py); step(i)
    returns the picture."""
    first = poses[0]
    verts = np.ascontiguousarray(first.poly_vertices, dtype=np.int32)
    starts = np.ascontiguousarray(first.poly_start, dtype=np.int32)
    solid, n_solids = closed_surfaces(verts, starts, len(first.points))
    colors = np.ascontiguousarray(colors, dtype=np.float64)
    points = [ffi.from_buffer("double[]", np.ascontiguousarray(p.points)) for p in poses]
    normals = [ffi.from_buffer("double[]", np.ascontiguousarray(p.normals)) for p in poses]
    keep = [ffi.from_buffer("int32_t[]", verts), ffi.from_buffer("int32_t[]", starts),
            ffi.from_buffer("double[]", colors), ffi.from_buffer("int32_t[]", solid)]
    mesh = ffi.new("mop_mesh *")
    mesh.poly_vertices, mesh.poly_start, mesh.poly_colors, mesh.poly_solid = keep
    mesh.n_points, mesh.n_corners, mesh.n_polys, mesh.n_solids = len(first.points), len(verts), len(starts) - 1, n_solids
    # The table checked once, as a film's Mesh is (a build from before
    # prepared meshes checks it every frame).
    if hasattr(lib, "mop_prepare_mesh") and lib.mop_prepare_mesh(mesh) != lib.MOP_OK:
        raise RuntimeError("mop_prepare_mesh refused the benchmark's table")
    view = ffi.new("mop_view *")
    view.clip_from_world = list((camera.projection_matrix() @ camera.view_matrix()).ravel())
    view.eye = list(camera.eye)
    light = np.subtract(camera.eye, camera.center)
    view.light = list(light / np.linalg.norm(light))
    view.ambient, view.intensity, view.shading = AMBIENT, INTENSITY, lib.MOP_SMOOTH
    most = int(np.diff(starts).max())
    size = lib.mop_workspace_size(mesh.n_points, mesh.n_corners, mesh.n_polys, most, n_solids, WIDTH, HEIGHT)
    scratch = np.empty(size, dtype=np.uint8)
    ws = ffi.new("mop_workspace *")
    ws.base, ws.size = ffi.from_buffer(scratch, require_writable=True), size
    canvas = ffi.new("mop_canvas *")
    canvas.width, canvas.height, canvas.stride = WIDTH, HEIGHT, WIDTH
    canvas.rgb_size, canvas.ids, canvas.ids_size = WIDTH * HEIGHT * 3, ffi.NULL, 0

    def step(i):
        rgb = np.empty((HEIGHT, WIDTH, 3), dtype=np.uint8)
        canvas.rgb = ffi.from_buffer("uint8_t[]", rgb, require_writable=True)
        mesh.points, mesh.normals = points[i % len(points)], normals[i % len(normals)]
        if lib.mop_render(canvas[0], mesh, view, ws[0]) != lib.MOP_OK:
            raise RuntimeError("mop_render refused the benchmark frame")
        return rgb

    step.keep = (keep, scratch, points, normals)
    return step


def bench_mop(scene: Scene, poses, seconds: float) -> dict:
    renderer = Renderer()
    camera = camera_for(scene)
    colors = colors_of(scene, poses[0])
    c_alone = bare_c_call(scene, poses, colors, camera)
    mesh = scene.mesh()

    def c_pass(i):
        p = poses[i % len(poses)]
        renderer.draw(mesh, p.points, p.normals, colors, camera)

    rng = np.random.default_rng(7)
    angles = rng.uniform(0, 60, (POSES, len(scene.axis_angles)))

    def full(i):
        scene.axis_angles[:] = angles[i % POSES]
        p = scene.pose()
        renderer.draw(scene.mesh(), p.points, p.normals, colors, camera)

    return timed_together({"C scan-line pass": c_alone, "Renderer.draw": c_pass, "full frame": full}, seconds)


# ------------------------------------------------------------- numpy z-buffer

def zbuffer_frame(pose, colors, camera) -> np.ndarray:
    """The plain way: project, light, then for each triangle of a fan its
    bounding box of pixel centres, barycentric weights, a depth test."""
    m = camera.projection_matrix() @ camera.view_matrix()
    pts = np.c_[pose.points, np.ones(len(pose.points))] @ m.T
    ndc = pts[:, :3] / pts[:, 3:]
    sx = (ndc[:, 0] + 1) / 2 * WIDTH
    sy = (1 - ndc[:, 1]) / 2 * HEIGHT
    eye = np.asarray(camera.eye)
    light = eye - np.asarray(camera.center)
    light /= np.linalg.norm(light)
    n = pose.normals
    facing = np.where(((eye - pose.points) * n).sum(axis=1, keepdims=True) < 0, -n, n)
    shade = np.clip(AMBIENT + INTENSITY * np.maximum(0, facing @ light), 0, 1)
    depth = np.full((HEIGHT, WIDTH), np.inf)
    rgb = np.zeros((HEIGHT, WIDTH, 3))
    starts = pose.poly_start
    for p in range(len(starts) - 1):
        ring = pose.poly_vertices[starts[p]:starts[p + 1]]
        for k in range(1, len(ring) - 1):
            a, b, c = ring[0], ring[k], ring[k + 1]
            xs, ys = sx[[a, b, c]], sy[[a, b, c]]
            x0, x1 = max(int(np.floor(xs.min() - 0.5)), 0), min(int(np.ceil(xs.max() - 0.5)), WIDTH - 1)
            y0, y1 = max(int(np.floor(ys.min() - 0.5)), 0), min(int(np.ceil(ys.max() - 0.5)), HEIGHT - 1)
            if x0 > x1 or y0 > y1:
                continue
            area = (xs[1] - xs[0]) * (ys[2] - ys[0]) - (xs[2] - xs[0]) * (ys[1] - ys[0])
            if area == 0:
                continue
            px, py = np.meshgrid(np.arange(x0, x1 + 1) + 0.5, np.arange(y0, y1 + 1) + 0.5)
            w0 = ((xs[1] - px) * (ys[2] - py) - (xs[2] - px) * (ys[1] - py)) / area
            w1 = ((xs[2] - px) * (ys[0] - py) - (xs[0] - px) * (ys[2] - py)) / area
            w2 = 1 - w0 - w1
            inside = (w0 >= 0) & (w1 >= 0) & (w2 >= 0)
            z = w0 * ndc[a, 2] + w1 * ndc[b, 2] + w2 * ndc[c, 2]
            region = depth[y0:y1 + 1, x0:x1 + 1]
            win = inside & (z < region)
            region[win] = z[win]
            s = w0 * shade[a] + w1 * shade[b] + w2 * shade[c]
            rgb[y0:y1 + 1, x0:x1 + 1][win] = s[win, None] * colors[p]
    return (rgb * 255 + 0.5).astype(np.uint8)


def bench_zbuffer(scene: Scene, poses, seconds: float) -> dict:
    camera = camera_for(scene)
    colors = colors_of(scene, poses[0])
    return {"numpy z-buffer": timed(lambda i: zbuffer_frame(poses[i % len(poses)], colors, camera),
                                    seconds, least=2, windows=1)}


# ------------------------------------------------------------------ llvmpipe

VERTEX_SHADER = """
#version 330
uniform mat4 mvp; uniform vec3 eye; uniform vec3 light; uniform float ambient; uniform float intensity;
in vec3 position; in vec3 normal; in vec3 color;
out vec3 v_color;
void main() {
    vec3 n = normalize(normal);
    if (dot(n, eye - position) < 0.0) n = -n;
    v_color = clamp((ambient + intensity * max(0.0, dot(n, light))) * color, 0.0, 1.0);
    gl_Position = mvp * vec4(position, 1.0);
}
"""
FRAGMENT_SHADER = """
#version 330
in vec3 v_color; out vec4 f_color;
void main() { f_color = vec4(v_color, 1.0); }
"""


def signed_volume(pose) -> float:
    """Six times the volume the polygons enclose, > 0 when they are listed
    counter-clockwise seen from outside (what OpenGL calls front faces)."""
    total = 0.0
    for p in range(len(pose.poly_start) - 1):
        ring = pose.points[pose.poly_vertices[pose.poly_start[p]:pose.poly_start[p + 1]]]
        for k in range(1, len(ring) - 1):
            total += float(np.dot(ring[0], np.cross(ring[k], ring[k + 1])))
    return total


def llvmpipe_child(scene_name: str, seconds: float, cull: bool) -> dict:
    """Runs in a subprocess whose environment chose llvmpipe's threads."""
    import moderngl

    scene = make_scene(scene_name)
    poses = poses_of(scene, POSES)
    camera = camera_for(scene)
    ctx = moderngl.create_context(standalone=True, backend="egl")
    renderer_name = ctx.info["GL_RENDERER"]
    ctx.enable(moderngl.DEPTH_TEST)
    if cull:
        ctx.enable(moderngl.CULL_FACE)
        ctx.front_face = "ccw" if signed_volume(poses[0]) > 0 else "cw"
    fbo = ctx.simple_framebuffer((WIDTH, HEIGHT), components=3)
    fbo.use()
    prog = ctx.program(vertex_shader=VERTEX_SHADER, fragment_shader=FRAGMENT_SHADER)
    mvp = (camera.projection_matrix() @ camera.view_matrix()).astype("f4")
    prog["mvp"].write(mvp.T.tobytes())
    prog["eye"].value = tuple(camera.eye)
    light = np.subtract(camera.eye, camera.center)
    prog["light"].value = tuple(light / np.linalg.norm(light))
    prog["ambient"].value, prog["intensity"].value = AMBIENT, INTENSITY
    first = poses[0]
    tris = []
    for p in range(len(first.poly_start) - 1):
        ring = first.poly_vertices[first.poly_start[p]:first.poly_start[p + 1]]
        tris += [(ring[0], ring[k], ring[k + 1]) for k in range(1, len(ring) - 1)]
    index = ctx.buffer(np.array(tris, dtype="i4").tobytes())
    point_color = np.zeros((len(first.points), 3), dtype="f4")
    point_color[first.poly_vertices] = colors_of(scene, first)[np.repeat(np.arange(len(first.poly_start) - 1),
                                                                          np.diff(first.poly_start))]
    vbo = ctx.buffer(reserve=len(first.points) * 9 * 4, dynamic=True)
    vao = ctx.vertex_array(prog, [(vbo, "3f 3f 3f", "position", "normal", "color")], index_buffer=index)
    frames = [np.hstack([p.points, p.normals, point_color]).astype("f4").tobytes() for p in poses]

    def frame(i):
        vbo.write(frames[i % len(frames)])
        fbo.clear(0.0, 0.0, 0.0)
        vao.render(moderngl.TRIANGLES)
        np.frombuffer(fbo.read(components=3), dtype=np.uint8).reshape(HEIGHT, WIDTH, 3)[::-1].copy()

    return {"fps": timed(frame, seconds), "renderer": renderer_name}


def bench_llvmpipe(scene_name: str, seconds: float, threads: int | None, cull: bool = False) -> dict:
    env = dict(os.environ, EGL_PLATFORM="surfaceless")
    if threads is not None:
        env["LP_NUM_THREADS"] = str(threads)
    cmd = [sys.executable, __file__, "--llvmpipe-child", scene_name, "--seconds", str(seconds)]
    if cull:
        cmd.append("--cull")
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    if r.returncode != 0:
        last = (r.stderr.strip().splitlines() or ["no message"])[-1]
        return {"error": last}
    return json.loads(r.stdout.strip().splitlines()[-1])


def main() -> int:
    parser = argparse.ArgumentParser(description="render frames with MOP, a numpy z-buffer and llvmpipe")
    parser.add_argument("--seconds", type=float, default=2.0, help="how long each measurement runs")
    parser.add_argument("--scenes", nargs="+", choices=SCENES, default=list(SCENES), help="which scenes")
    parser.add_argument("--llvmpipe-child", metavar="SCENE", help=argparse.SUPPRESS)
    parser.add_argument("--cull", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.llvmpipe_child:
        print(json.dumps(llvmpipe_child(args.llvmpipe_child, args.seconds, args.cull)))
        return 0
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core for our own figures
    print(f"{WIDTH}x{HEIGHT}, smooth shaded, new vertex positions every frame, picture read back")
    verdicts = []
    for name in args.scenes:
        scene = make_scene(name)
        poses = poses_of(scene, POSES)
        pose = poses[0]
        print(f"\n{name}: {len(pose.points)} points, {len(pose.poly_start) - 1} polygons")
        results = bench_mop(scene, poses, args.seconds)
        results.update(bench_zbuffer(scene, poses, args.seconds if name != "torus" else 1.0))
        lp = {}
        for threads, cull, label in ((1, False, "llvmpipe, 1 thread"), (None, False, "llvmpipe, default threads"),
                                     (1, True, "llvmpipe, 1 thread, culling")):
            out = bench_llvmpipe(name, args.seconds, threads, cull)
            lp[label] = out
            if "fps" in out:
                results[label] = out["fps"]
        for label, fps in results.items():
            print(f"  {label:28s} {fps:10.1f} frames/s")
        for label, out in lp.items():
            if "error" in out:
                print(f"  {label:28s} could not run: {out['error']}")
        ours = results["C scan-line pass"]
        for other in ("numpy z-buffer", "llvmpipe, 1 thread", "llvmpipe, default threads",
                      "llvmpipe, 1 thread, culling"):
            if other in results:
                print(f"  C pass / {other}: {ours / results[other]:.1f}x;  "
                      f"full frame / {other}: {results['full frame'] / results[other]:.1f}x")
        lp1 = results.get("llvmpipe, 1 thread")
        if name == "hand":
            verdicts.append(("hand: C scan-line pass >= 5,000 frames/s", ours, ours >= 5000))
            verdicts.append(("hand: full frame >= 1,500 frames/s", results["full frame"],
                             results["full frame"] >= 1500))
            if lp1:
                ratio = results["full frame"] / lp1
                verdicts.append(("hand: full frame >= 3x llvmpipe, 1 thread", ratio, ratio >= 3))
        elif name == "torus" and lp1:
            ratio = results["full frame"] / lp1
            verdicts.append(("torus: full frame >= 2x llvmpipe, 1 thread", ratio, ratio >= 2))
    print("\ntargets:")
    for label, value, ok in verdicts:
        print(f"  {label:44s} {value:10.1f}  {'met' if ok else 'NOT met'}")
    met = all(ok for _, _, ok in verdicts)
    print("all targets:", "met" if met else "NOT met")
    return 0 if met else 1


if __name__ == "__main__":
    sys.exit(main())
