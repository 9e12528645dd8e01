"""Peer figures where the time is the host's: many draws per frame, and many frames per process.

Two measurements beside renderer/bench/harness.py's per-frame cases, each checking images first:
- `measure_objects`: 64 small spheres (one draw each) against the same world-space triangles merged
  into one object, per peer, CPU time (all threads of this process: lavapipe's and llvmpipe's too)
  of a few frames, the two scenes alternating within each repetition; the figure is the per-peer
  ratio many/one, taken per repetition, median printed.
- `measure_turntable`: the 40-frame turntable of the bunny at 512x512 as whole processes writing a PNG
  per frame: `renderer render --frames 40 --orbit 360` against `benchmarks/peers/moderngl_turntable.py`,
  a plain moderngl loop (buffers made once, uniforms rewritten, draw, glReadPixels, PNG written, one frame
  after another), twice: as a user would write it ("moderngl": Pillow's `Image.save`, its default zlib
  level 6) and with this project's PNG writer at our default level ("moderngl_same_png"), which leaves
  only the rendering pipeline and the overlap to compare. CPU time of the child (getrusage, all its
  threads) and wall, alternating; every frame is compared with ours within the harness tolerance.
Hands JSON-ready dicts to run_benchmark (renderer/bench/harness.py); report.format_* print them.
"""

from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from .base import PEER_SCRIPTS, ROOT, TOLERANCE, Unsupported
from .checks import check_images, ratios, rotation

TURNTABLE_FRAMES = 40
TURNTABLE_SIZE = 512
# Over 40 views of the bunny, a handful of pixels where its surfaces overlap within depth precision differ:
# moderngl's depth buffer is 24-bit, ours 32-bit float. A frame agrees when at most this share of its pixels
# is beyond the tolerance (26 of 512x512); every frame's count and the worst difference are reported.
TURNTABLE_BAD_SHARE = 1e-4


def grid_scene(count: int = 64, subdivisions: int = 20, size: int = 1024, fit: bool = False):
    """`count` Phong spheres of 4 s^2 - 4 s triangles each on a square grid (64 x 1,520 = 97,280), under
    the small scene's camera, light and material; `fit`: spacing and radius scaled so that the grid keeps
    the 64-sphere grid's extent (every sphere in view whatever the count)."""
    from ..scene.builder import SceneBuilder
    from .cases import small_tables

    small = small_tables()
    b = (SceneBuilder().output(**{**small["output"], "width": size, "height": size}).camera(**small["camera"])
         .settings(**small["render"]))
    for light in small["lights"]:
        b.light(**light)
    for material in small["materials"]:
        b.material(**material)
    side = round(count ** 0.5)
    scale = 8 / side if fit else 1.0
    for i in range(count):
        x, y = (i % side - (side - 1) / 2) * 0.3 * scale, (i // side - (side - 1) / 2) * 0.3 * scale
        b.object(mesh="sphere", radius=0.13 * scale, subdivisions=subdivisions, material="m", shading="phong",
                 transform=[{"translate": [x, y, 0]}])
    return b.build()


def merged_scene(scene):
    """The same triangles as one object: every object's vertices taken to world space (float64), one mesh."""
    from ..scene import transforms
    from ..scene.geometry import prepare
    from ..scene.meshes import Mesh

    positions, normals, indices, base = [], [], [], 0
    for obj in scene.objects:
        g = prepare(obj)
        m = obj.world_from_object
        positions.append(transforms.transform_points(m, g.positions)[:, :3])
        normals.append(transforms.transform_directions(transforms.normal_matrix(m), g.normals))
        indices.append(g.indices.astype(np.int64) + base)
        base += len(g.positions)
    mesh = Mesh(np.concatenate(positions), np.concatenate(normals), None,
                np.concatenate(indices).astype(np.uint32))
    one = replace(scene.objects[0], mesh=mesh, world_from_object=np.eye(4))
    return replace(scene, objects=(one,))


def measure_objects(peers: dict, reps: int, frames: int = 4, log=print) -> dict:
    grid = grid_scene()
    scenes = {"many": grid, "one": merged_scene(grid)}
    out = {"objects": len(grid.objects), "triangles": int(sum(o.mesh.triangle_count for o in grid.objects)),
           "width": grid.output.width, "height": grid.output.height, "frames_per_rep": frames, "reps": reps,
           "peers": {}}
    prepared, ours_images = {}, {}
    try:
        for name, peer in peers.items():
            if name == "reference":
                continue
            try:
                prepared[name] = {k: peer.prepare(s) for k, s in scenes.items()}
                images = {k: np.array(f.render()) for k, f in prepared[name].items()}
            except Unsupported as exc:
                out["peers"][name] = {"status": "unsupported", "detail": str(exc)}
                continue
            except Exception as exc:
                if name == "ours":
                    raise
                out["peers"][name] = {"status": "error", "detail": f"{type(exc).__name__}: {exc}"}
                continue
            if name == "ours":
                ours_images = images
                continue
            for k in scenes:
                check = check_images(ours_images[k], images[k], TOLERANCE)
                if not check["agrees"]:
                    out["peers"][name] = {"status": "disagrees", "detail": f"{k}: {check['reason']}"}
                    break
        active = [n for n in prepared if n not in out["peers"]]
        cpu = {n: {"many": [], "one": []} for n in active}
        for rep in range(reps):
            for name in rotation(active, rep):
                for kind in ("many", "one") if rep % 2 == 0 else ("one", "many"):
                    frame = prepared[name][kind]
                    c0 = time.process_time()
                    for _ in range(frames):
                        frame.render()
                    cpu[name][kind].append((time.process_time() - c0) / frames * 1e3)
        for name in active:
            r = ratios(cpu[name]["many"], cpu[name]["one"])
            out["peers"][name] = {"status": "ok", "many_cpu_ms": statistics.median(cpu[name]["many"]),
                                  "one_cpu_ms": statistics.median(cpu[name]["one"]),
                                  "many_over_one": r["median"], "per_rep": r["per_rep"]}
    finally:
        for frames_of in prepared.values():
            for f in frames_of.values():
                f.close()
    return out


def turntable_commands(scene: Path, out_dir: Path, names, frames: int = TURNTABLE_FRAMES,
                       size: int = TURNTABLE_SIZE) -> dict:
    python = sys.executable
    console = Path(python).parent / "renderer"
    ours = [str(console)] if console.exists() else [python, "-m", "renderer"]
    common = [str(scene), "--width", str(size), "--height", str(size), "--frames", str(frames),
              "--orbit", "360"]
    commands = {"ours": ours + ["render", *common, "-o", str(out_dir / "ours" / "f_%04d.png")]}
    for name in names:
        script = PEER_SCRIPTS / f"{name}_turntable.py"
        if script.exists():
            commands[name] = [python, str(script), *common, "-o", str(out_dir / name / "f_%04d.png")]
            same = f"{name}_same_png"
            commands[same] = [python, str(script), *common, "--writer", "project", "-o",
                              str(out_dir / same / "f_%04d.png")]
    return commands


def _child_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def measure_turntable(names, reps: int, timeout: float = 300.0, log=print) -> dict:
    from PIL import Image

    from .base import prepare_environment

    prepare_environment()
    scene = ROOT / "scenes" / "bunny.toml"
    out = {"scene": f"bunny (69k triangles), {TURNTABLE_SIZE}x{TURNTABLE_SIZE}, {TURNTABLE_FRAMES} frames, "
                    "PNG per frame", "reps": reps, "peers": {}, "ratios": {}}
    with tempfile.TemporaryDirectory(prefix="renderer-bench-turntable-") as tmp:
        tmp = Path(tmp)
        commands = turntable_commands(scene, tmp, names)
        samples = {n: {"cpu_ms": [], "wall_ms": []} for n in commands}
        failed = {}
        for rep in range(reps + 1):  # run 0 primes every cache (SPIR-V, Mesa's) and gives the images
            for name in rotation([n for n in commands if n not in failed], rep):
                (tmp / name).mkdir(exist_ok=True)
                c0, t0 = _child_cpu_s(), time.perf_counter()
                proc = subprocess.run(commands[name], capture_output=True, text=True, timeout=timeout,
                                      env=dict(os.environ))
                wall, cpu = time.perf_counter() - t0, _child_cpu_s() - c0
                if proc.returncode != 0:
                    failed[name] = (proc.stderr.strip().splitlines() or [f"exit {proc.returncode}"])[-1]
                    continue
                if rep > 0:
                    samples[name]["cpu_ms"].append(cpu * 1e3)
                    samples[name]["wall_ms"].append(wall * 1e3)
        checks = {}
        for name in commands:
            if name == "ours" or name in failed or "ours" in failed:
                continue
            worst = {"agrees": True, "max_diff": 0, "bad_pixels": 0}
            for i in range(TURNTABLE_FRAMES):
                a = np.asarray(Image.open(tmp / "ours" / f"f_{i:04d}.png").convert("RGBA"))
                b = np.asarray(Image.open(tmp / name / f"f_{i:04d}.png").convert("RGBA"))
                check = check_images(a, b, TOLERANCE)
                check["agrees"] = check["bad_pixels"] is not None and check["bad_pixels"] <= (
                    TURNTABLE_BAD_SHARE * a.shape[0] * a.shape[1])
                worst["bad_pixels"] = max(worst["bad_pixels"], check["bad_pixels"] or 0)
                if not check["agrees"] or check["max_diff"] > worst["max_diff"]:
                    worst = dict(check, frame=i, bad_pixels=worst["bad_pixels"])
                if not check["agrees"]:
                    break
            checks[name] = worst
        for name in commands:
            if name in failed:
                out["peers"][name] = {"status": "error", "detail": failed[name]}
            elif name in checks and not checks[name]["agrees"]:
                out["peers"][name] = {"status": "disagrees", "detail": checks[name]["reason"],
                                      "frame": checks[name]["frame"]}
            else:
                s = samples[name]
                out["peers"][name] = {"status": "ok", "cpu_ms": statistics.median(s["cpu_ms"]),
                                      "wall_ms": statistics.median(s["wall_ms"]),
                                      "frames_per_s_wall": TURNTABLE_FRAMES / statistics.median(s["wall_ms"]) * 1e3,
                                      "cpu_samples_ms": [round(x) for x in s["cpu_ms"]],
                                      "max_diff": checks.get(name, {}).get("max_diff"),
                                      "most_bad_pixels": checks.get(name, {}).get("bad_pixels")}
        if out["peers"].get("ours", {}).get("status") == "ok":
            for name, row in out["peers"].items():
                if name != "ours" and row["status"] == "ok":
                    out["ratios"][name] = {
                        "cpu": ratios(samples["ours"]["cpu_ms"], samples[name]["cpu_ms"]),
                        "wall": ratios(samples["ours"]["wall_ms"], samples[name]["wall_ms"])}
        out["commands"] = {n: " ".join(Path(c).name if i == 0 else c for i, c in enumerate(cmd))
                           for n, cmd in commands.items()}
    return out


def turntable_loop(peer_name: str, argv=None) -> int:
    """A peer's plain turntable loop (benchmarks/peers/<peer>_turntable.py): the scene prepared once, then per
    frame the uniforms rewritten, one draw and readback, and the PNG written, one frame after another."""
    import argparse

    from ..output import DEFAULT_PNG_LEVEL, write_png
    from ..scene import load_scene
    from .peers import run_peer_script

    parser = argparse.ArgumentParser(description=f"{peer_name}'s turntable loop")
    parser.add_argument("scene")
    parser.add_argument("-o", "--output", required=True, help="a %%d pattern")
    parser.add_argument("--width", type=int)
    parser.add_argument("--height", type=int)
    parser.add_argument("--frames", type=int, default=TURNTABLE_FRAMES)
    parser.add_argument("--orbit", type=float, default=360.0)
    parser.add_argument("--writer", choices=("pillow", "project"), default="pillow",
                        help="pillow: Image.save with its defaults, as a plain loop would; project: ours")
    parser.add_argument("--png-level", type=int, default=DEFAULT_PNG_LEVEL, help="for --writer project")
    args = parser.parse_args(argv)

    def save(path, image):
        if args.writer == "project":
            write_png(path, image, args.png_level)
        else:
            from PIL import Image

            Image.fromarray(image).save(path)
    overrides = {f"output.{k}": getattr(args, k) for k in ("width", "height") if getattr(args, k) is not None}

    def loop(peer):
        scene = load_scene(args.scene, overrides)
        frame = peer.prepare(scene)
        for i in range(args.frames):
            frame.update(scene.at_frame(i, args.frames, args.orbit))
            save(args.output % i, frame.render())
        frame.close()

    return run_peer_script(peer_name, loop)


# The documented many-frame paths `measure_per_frame` times beside a plain moderngl loop; each a function
# (session, prepared, n) -> the last of the n images, drawn as a user of that path draws them: each image
# used and let go before the next (kept, every new 4 MB image costs its page faults, ours and moderngl's).
def _session_frames(session, prepared, n):
    last = None
    for image in session.frames(prepared, n):
        last = image
    return last


def _session_render(session, prepared, n):
    for _ in range(n):
        image = session.render(prepared)
    return image


def _session_updates(session, prepared, n):
    """A pose per frame (the first object turned a little each frame), through update() and render()."""
    from ..scene import transforms

    base = prepared.scene.objects[0].world_from_object
    for k in range(n):
        image = session.render(prepared.update(poses={0: transforms.rotate((0, 1, 0), k % 2) @ base}))
    return image


def _last(render, n):
    for _ in range(n):
        image = render()
    return image


PER_FRAME_PATHS = {"Session.frames": _session_frames, "Session.render again": _session_render,
                   "update + render": _session_updates}


def per_frame_scenes() -> dict:
    from .cases import small_scene, triangle_scene

    return {"one triangle, 1024x1024": triangle_scene(), "lit sphere (1,920 triangles), 128x128": small_scene()}


def measure_per_frame(peers: dict, chunks: int, chunk: int = 50, log=print) -> dict:
    """Per scene: ms per frame of the harness's own frame (one recorded frame resubmitted), of each documented
    many-frame path of the Python API (PER_FRAME_PATHS, one renderer.Session) and of the moderngl loop (draw +
    glReadPixels into numpy), in chunks of `chunk` frames, the paths alternating by chunk; the medians and the
    ratios to moderngl chunk by chunk. Every path's image is checked first: ours exactly, moderngl's within
    the tolerance."""
    from .. import api

    out = {"chunks": chunks, "chunk": chunk, "scenes": {}}
    with api.Session() as session:
        for title, scene in per_frame_scenes().items():
            row = out["scenes"][title] = _per_frame_scene(session, peers, title, scene, chunks, chunk)
            log(f"    {title}: " + ", ".join(f"{n} {r['median_ms']:.3f} ms" for n, r in row["paths"].items()
                                             if r["status"] == "ok"))
    return out


def _per_frame_scene(session, peers: dict, title: str, scene, chunks: int, chunk: int) -> dict:
    from .. import api

    frames, images, row = {}, {}, {"paths": {}, "ratios": {}}
    try:
        for name in ("ours", "moderngl"):
            if name in peers:
                try:
                    frames[name] = peers[name].prepare(scene)
                    images[name] = np.array(frames[name].render())
                except Exception as exc:
                    if name == "ours":
                        raise
                    row["paths"][name] = {"status": "error", "detail": f"{type(exc).__name__}: {exc}"}
                    frames.pop(name, None)
        prepared = api.prepare(scene)
        runs = {"harness frame": lambda n: _last(frames["ours"].render, n)}
        for path, run in PER_FRAME_PATHS.items():
            runs[path] = lambda n, run=run: run(session, prepared, n)
            last = run(session, prepared, 2)
            if path != "update + render" and not np.array_equal(last, images["ours"]):
                raise RuntimeError(f"{title}: {path} drew another image than the harness frame")
        if "moderngl" in frames:
            check = check_images(images["ours"], images["moderngl"], TOLERANCE)
            if check["agrees"]:
                runs["moderngl"] = lambda n: _last(frames["moderngl"].render, n)
            else:
                row["paths"]["moderngl"] = {"status": "disagrees", "detail": check["reason"]}
        times = {name: [] for name in runs}
        for c in range(chunks):
            for name in rotation(list(runs), c):
                t0 = time.perf_counter()
                runs[name](chunk)
                times[name].append((time.perf_counter() - t0) * 1e3 / chunk)
    finally:
        for f in frames.values():
            f.close()
    for name, t in times.items():
        row["paths"][name] = {"status": "ok", "median_ms": statistics.median(t), "per_chunk": [round(x, 4) for x in t]}
    if "moderngl" in times:
        for name in times:
            if name != "moderngl":
                row["ratios"][name] = ratios(times[name], times["moderngl"])
    return row


CLOSED_FRAMES = 20


def closed_scene(cull: str = "auto", size: int = 1024):
    """Closed meshes for cull = "auto": a sphere (224 subdivisions, 199,808 triangles) and a torus (128,
    65,536 triangles) side by side, Phong-lit, at size x size; `cull` as [render] cull."""
    from ..scene.builder import SceneBuilder

    b = (SceneBuilder().output(width=size, height=size)
         .camera(projection="perspective", eye=[0, 1.2, 4.5], target=[0, 0, 0], fov_y=45, near=0.1, far=20)
         .settings(cull=cull).light(type="point", position=[3, 4, 5])
         .material(name="m", diffuse=[0.8, 0.3, 0.2], specular=[0.5, 0.5, 0.5], shininess=32))
    b.object(mesh="sphere", subdivisions=224, material="m", shading="phong",
             transform=[{"translate": [-1.1, 0, 0]}])
    b.object(mesh="torus", major_radius=0.8, minor_radius=0.3, subdivisions=128, material="m", shading="phong",
             transform=[{"rotate": [[1, 0, 0], 60]}, {"translate": [1.1, 0, 0]}])
    return b.build()


def measure_closed(peers: dict, reps: int, frames: int = CLOSED_FRAMES, log=print) -> dict:
    """The closed-mesh turntable in this process: ours with cull = "auto", ours with "none", and each peer
    drawing every triangle (as a moderngl user writes it: no culling enabled). Per repetition and peer,
    `frames` views (the uniforms rewritten, one frame each, read back), CPU time (all threads) and wall;
    the first and last view of each peer are checked against ours within the harness tolerance."""
    auto, none = closed_scene("auto"), closed_scene("none")
    runs = {"ours": ("ours", auto), "ours_none": ("ours", none)}
    runs |= {name: (name, auto) for name in peers if name not in ("ours", "reference")}
    out = {"scene": f"sphere + torus ({sum(o.mesh.triangle_count for o in auto.objects):,} triangles), "
                    f"{auto.output.width}x{auto.output.height}, {frames}-frame turntable in one process",
           "frames": frames, "reps": reps, "peers": {}, "ratios": {}}
    # Each run's views of its own scene: a frame takes another view's uniforms only for the same meshes.
    views = {run: [scene.at_frame(i, frames, 360.0) for i in range(frames)] for run, (_, scene) in runs.items()}
    prepared, first = {}, {}
    try:
        for run, (name, scene) in runs.items():
            try:
                prepared[run] = peers[name].prepare(scene)
                images = []
                for view in (views[run][0], views[run][-1]):
                    prepared[run].update(view)
                    images.append(np.array(prepared[run].render()))
            except Unsupported as exc:
                out["peers"][run] = {"status": "unsupported", "detail": str(exc)}
                continue
            if run == "ours":
                first = images
                continue
            for image, ours_image in zip(images, first, strict=True):
                check = check_images(ours_image, image, TOLERANCE)
                if not check["agrees"]:
                    out["peers"][run] = {"status": "disagrees", "detail": check["reason"]}
                    break
        active = [n for n in prepared if n not in out["peers"]]
        cpu = {n: [] for n in active}
        wall = {n: [] for n in active}
        for rep in range(reps):
            for run in rotation(active, rep):
                frame = prepared[run]
                c0, t0 = time.process_time(), time.perf_counter()
                for view in views[run]:
                    frame.update(view)
                    frame.render()
                cpu[run].append((time.process_time() - c0) / frames * 1e3)
                wall[run].append((time.perf_counter() - t0) / frames * 1e3)
        for run in active:
            out["peers"][run] = {"status": "ok", "cpu_ms": statistics.median(cpu[run]),
                                 "wall_ms": statistics.median(wall[run])}
            if run != "ours" and "ours" in active:
                out["ratios"][run] = {"cpu": ratios(cpu["ours"], cpu[run]), "wall": ratios(wall["ours"], wall[run])}
    finally:
        for frame in prepared.values():
            frame.close()
    return out
