"""The peer harness: the same scenes rendered by this project, by moderngl and by wgpu-py, timed in one run.

Takes `Case`s (renderer/bench/cases.py) and open peers (renderer/bench/peers.py); every peer draws the
scene's exact float32 geometry with the exact uniform bytes through an equivalent shader (base.peer_objects,
renderer/bench/shaders/). Before any timing is believed, each peer's image is compared with ours by the
project's image comparison (renderer.imagediff) and must agree within `tolerance` 8-bit levels; a peer
that disagrees is reported without a timing. Then repetitions alternate the peers (the order rotates
every repetition), each repetition times a few frames per peer, and the per-repetition medians are paired:
ours/theirs per repetition, whose median is the figure printed, because ratios taken seconds apart hold
on a noisy shared machine where absolute times drift. Every peer's frame includes its readback into a
numpy array, as ours (Frame.submit: submit, wait, copy to a host buffer, numpy copy) does.

Hands on a JSON-ready dict (`run_benchmark`) that cli.py prints (renderer/bench/report.py), saves and plots.
"""

from __future__ import annotations

import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .base import PEER_SCRIPTS, TOLERANCE, Unsupported, prepare_environment
from .cases import SMALL_SCENE_FILE, Case, build_cases, small_scene
from .checks import check_images, frames_for, ratios, rotation
from .peers import PEER_NAMES, open_peers


@dataclass
class _Entry:
    peer: object
    frame: object = None
    status: str = "ok"
    detail: str = ""
    first_ms: float | None = None
    check: dict = field(default_factory=dict)
    reps: list = field(default_factory=list)  # per repetition: list of frame times (ms)
    device: list = field(default_factory=list)  # ours only: device ms per frame
    faults: list = field(default_factory=list)  # per repetition: the process's minor page faults per timed frame


def measure_case(case: Case, peers: dict, reps: int, budget_ms: float, tolerance: int = TOLERANCE,
                 log=print) -> dict:
    """One case: prepare every peer, check images against ours, then alternate timed repetitions."""
    entries = {name: _Entry(peer) for name, peer in peers.items()}
    if "ours" not in entries:
        raise ValueError("the harness needs 'ours' to compare with")
    try:
        for name, e in entries.items():
            if name == "reference" and not case.reference:
                e.status, e.detail = "skipped", "the reference runs on the main cases only"
                continue
            try:
                e.frame = e.peer.prepare(case.scene)
                t0 = time.perf_counter()
                e.image = np.array(e.frame.render())  # first draw: LLVM compiles the shaders here, for every peer
                e.first_ms = (time.perf_counter() - t0) * 1e3
            except Unsupported as exc:
                e.status, e.detail = "unsupported", str(exc)
            except Exception as exc:
                if name == "ours":
                    raise
                e.status, e.detail = "error", f"{type(exc).__name__}: {exc}"
            if e.status != "ok" and e.frame is not None:
                e.frame.close()
                e.frame = None
        ours_image = entries["ours"].image
        for name, e in entries.items():
            if name != "ours" and e.status == "ok":
                e.check = check_images(ours_image, e.image, tolerance)
                if not e.check["agrees"]:
                    # No timing for a peer that drew something else: it would compare different work.
                    e.status, e.detail = "disagrees", e.check["reason"]
            e.image = None
        active = [n for n, e in entries.items() if e.status == "ok"]
        # A second, untimed frame estimates steady cost, to size the repetitions.
        estimate = {}
        for name in (n for n in active if n != "reference"):
            t0 = time.perf_counter()
            entries[name].frame.render()
            estimate[name] = (time.perf_counter() - t0) * 1e3
        timed = [n for n in active if n != "reference"]
        frames = frames_for(max((estimate[n] for n in timed), default=0.0), budget_ms)
        for rep in range(reps):
            for name in rotation(active, rep):
                e = entries[name]
                if name == "reference" and rep >= min(reps, 5):
                    # A quarter second per frame: five single frames, each beside that repetition's own
                    # frames, for a 5x question (three swung 3.8-5.9x in one run).
                    continue
                count = 1 if name == "reference" else frames
                times = []
                faults0 = _minor_faults()
                for _ in range(count):
                    t0 = time.perf_counter()
                    e.frame.render()
                    times.append((time.perf_counter() - t0) * 1e3)
                e.faults.append((_minor_faults() - faults0) / count)
                e.reps.append(times)
                # Device time from a separate, untimed frame: the queries would slow the timed ones.
                device_time = getattr(e.frame, "device_time", None)
                if device_time is not None:
                    e.device.append(device_time())
        # The last frame of each peer is checked again: a timing of frames that went wrong is no timing.
        ours_last = np.array(entries["ours"].frame.render())
        for name in active:
            if name == "ours":
                continue
            e = entries[name]
            check = check_images(ours_last, e.frame.render(), tolerance)
            if not check["agrees"]:
                e.status, e.detail = "disagrees", "after timing: " + check["reason"]
                e.check = check
    finally:
        for e in entries.values():
            if e.frame is not None:
                e.frame.close()
                e.frame = None
    return _case_result(case, entries, frames if "frames" in locals() else 0)


def _minor_faults() -> int:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt


def _case_result(case: Case, entries: dict, frames: int) -> dict:
    scene = case.scene
    result = {"name": case.name, "title": case.title, "group": case.group, "x": case.x,
              "width": scene.output.width, "height": scene.output.height,
              "triangles": int(sum(o.mesh.triangle_count for o in scene.objects)),
              "frames_per_rep": frames, "peers": {}, "ratios": {}}
    rep_medians = {}
    for name, e in entries.items():
        row = {"status": e.status}
        if e.detail:
            row["detail"] = e.detail
        if e.check:
            row["max_diff"] = e.check.get("max_diff")
            row["bad_pixels"] = e.check.get("bad_pixels")
        if e.first_ms is not None:
            row["first_ms"] = round(e.first_ms, 3)
        if e.status == "ok" and e.reps:
            medians = [statistics.median(t) for t in e.reps]
            rep_medians[name] = medians
            row["median_ms"] = statistics.median([x for t in e.reps for x in t])
            row["rep_medians_ms"] = [round(m, 3) for m in medians]
            # Memory the frame maps afresh (freed and faulted in again): ~1 us of kernel time per fault.
            row["faults_per_frame"] = statistics.median(e.faults) if e.faults else None
            if e.device:
                row["device_ms"] = statistics.median(e.device)
                row["wall_over_device"] = row["median_ms"] / row["device_ms"]
        result["peers"][name] = row
    if "ours" in rep_medians:
        for name, medians in rep_medians.items():
            if name != "ours":
                result["ratios"][name] = ratios(rep_medians["ours"], medians)
    return result


# ------------------------------------------------------------------ steady state


def measure_steady(scene, peers: dict, total_frames: int, chunk: int = 100, log=print) -> dict:
    """`total_frames` frames per peer in a loop, in chunks of `chunk`, the peers alternating by chunk."""
    frames = {}
    times = {name: [] for name in peers}
    statuses = {}
    try:
        for name, peer in peers.items():
            if name == "reference":
                continue
            try:
                frames[name] = peer.prepare(scene)
                frames[name].render()
            except Exception as exc:
                if name == "ours":
                    raise
                statuses[name] = f"error: {type(exc).__name__}: {exc}"
                frames.pop(name, None)
        names = list(frames)
        chunks = -(-total_frames // chunk)
        for c in range(chunks):
            for name in rotation(names, c):
                f = frames[name]
                for _ in range(min(chunk, total_frames - c * chunk)):
                    t0 = time.perf_counter()
                    f.render()
                    times[name].append((time.perf_counter() - t0) * 1e3)
    finally:
        for f in frames.values():
            f.close()
    out = {"frames": total_frames, "chunk": chunk, "peers": {}, "ratios": {}}
    for name in names:
        t = np.asarray(times[name])
        out["peers"][name] = {"status": "ok", "median_ms": float(np.median(t)), "mean_ms": float(t.mean()),
                              "p99_ms": float(np.percentile(t, 99)), "max_ms": float(t.max()),
                              "total_s": float(t.sum() / 1e3),
                              "first_chunk_median_ms": float(np.median(t[:chunk])),
                              "last_chunk_median_ms": float(np.median(t[-chunk:]))}
    for name, status in statuses.items():
        out["peers"][name] = {"status": "error", "detail": status}
    if "ours" in times and times["ours"]:
        ours_chunks = [statistics.median(times["ours"][i:i + chunk]) for i in range(0, total_frames, chunk)]
        for name in names:
            if name != "ours":
                theirs = [statistics.median(times[name][i:i + chunk]) for i in range(0, total_frames, chunk)]
                out["ratios"][name] = ratios(ours_chunks, theirs)
    return out



# ------------------------------------------------------------------ whole-process starts


def start_commands(scene_path: Path, out_dir: Path, names) -> dict:
    """The command lines a user would run: `renderer render`, and the peers' equivalent scripts."""
    python = sys.executable
    console = Path(python).parent / "renderer"
    ours = [str(console)] if console.exists() else [python, "-m", "renderer"]
    commands = {"ours": ours + ["render", str(scene_path), "-o", str(out_dir / "ours.png")]}
    for name in names:
        script = PEER_SCRIPTS / f"{name}_render.py"
        if script.exists():
            commands[name] = [python, str(script), str(scene_path), "-o", str(out_dir / f"{name}.png")]
    return commands


def _cache_env(cache_dir: Path) -> dict:
    """Every shader cache of every peer in `cache_dir`: ours (SPIR-V) and Mesa's (GL and Vulkan). Python's
    bytecode is cached as an installation caches it: a PYTHONDONTWRITEBYTECODE in the benchmark's own
    environment would make every start recompile the project's ~30 modules (~40-50 ms, measured), which no
    installed copy does."""
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    env["RENDERER_CACHE_DIR"] = str(cache_dir / "renderer")
    env["MESA_SHADER_CACHE_DIR"] = str(cache_dir / "mesa")
    env["XDG_CACHE_HOME"] = str(cache_dir / "xdg")
    return env


def measure_starts(names, reps: int, timeout: float = 120.0, log=print) -> dict:
    """Whole-process render of the small scene, cold (every shader cache empty) and warm (caches primed).

    "Cold" does not drop the OS page cache (that would disturb the machine's other users), so it is
    cold for the compilers, warm for the files. Images of each peer are compared with ours too.
    """
    from PIL import Image

    out = {"scene": "small (128x128 sphere, 16 subdivisions)", "reps": reps, "cold": {}, "warm": {}, "ratios": {},
           "checks": {}}
    with tempfile.TemporaryDirectory(prefix="renderer-bench-") as tmp:
        tmp = Path(tmp)
        scene_path = tmp / "small.toml"
        shutil.copyfile(SMALL_SCENE_FILE, scene_path)
        commands = start_commands(scene_path, tmp, names)
        failed = {}

        cpu = {n: [] for n in commands}  # CPU ms of the child, all its threads (getrusage), per warm run

        def run(name, env):
            import resource

            c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            proc = subprocess.run(commands[name], env=env, capture_output=True, text=True, timeout=timeout)
            elapsed = (time.perf_counter() - t0) * 1e3
            c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            if env is warm_env:
                cpu[name].append((c1.ru_utime + c1.ru_stime - c0.ru_utime - c0.ru_stime) * 1e3)
            if proc.returncode != 0:
                failed[name] = (proc.stderr.strip().splitlines() or [f"exit {proc.returncode}"])[-1]
                return None
            return elapsed

        warm_dir = tmp / "warm"
        warm_env = _cache_env(warm_dir)
        for name in commands:
            run(name, warm_env)  # primes the warm caches (and checks the command works)
        live = [n for n in commands if n not in failed]
        for mode in ("cold", "warm"):
            samples = {n: [] for n in live}
            for rep in range(reps):
                for name in rotation(live, rep):
                    if mode == "cold":
                        cold_dir = tmp / f"cold-{rep}-{name}"
                        elapsed = run(name, _cache_env(cold_dir))
                        shutil.rmtree(cold_dir, ignore_errors=True)
                    else:
                        elapsed = run(name, warm_env)
                    if elapsed is not None:
                        samples[name].append(elapsed)
            for name in live:
                s = samples[name]
                out[mode][name] = {"median_ms": statistics.median(s) if s else None, "samples_ms": s}
                if mode == "warm" and len(cpu[name]) > 1:
                    out[mode][name]["cpu_ms"] = statistics.median(cpu[name][1:])  # [0]: the priming run
            if samples.get("ours"):
                for name in live:
                    if name != "ours" and samples[name]:
                        out["ratios"].setdefault(name, {})[mode] = ratios(samples["ours"], samples[name])
        for name, why in failed.items():
            out["cold"].setdefault(name, {})["error"] = why
        ours_png = tmp / "ours.png"
        if ours_png.exists():
            ours = np.asarray(Image.open(ours_png).convert("RGBA"))
            for name in live:
                if name != "ours" and (tmp / f"{name}.png").exists():
                    out["checks"][name] = check_images(ours, np.asarray(Image.open(tmp / f"{name}.png")
                                                                          .convert("RGBA")))
        out["commands"] = {n: " ".join(Path(c).name if i == 0 else c for i, c in enumerate(cmd))
                           for n, cmd in commands.items()}
    return out




# ------------------------------------------------------------------ the run


def machine_info() -> dict:
    import re

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    from ..environment import host_environment

    host = host_environment()
    return {"date": time.strftime("%Y-%m-%d %H:%M"), "cpu": cpu, "cores": os.cpu_count(),
            "python": host["python"], "numpy": host["numpy"],
            "lp_num_threads": os.environ.get("LP_NUM_THREADS"), "os": host["platform"],
            "kernel": re.sub(r"\s+", " ", platform.release())}


def evaluate_targets(results: dict) -> list[dict]:
    """The issue's targets, each as a ratio measured in this run: met, not met, or not measured."""
    cases = {c["name"]: c for c in results["cases"]}
    main = cases.get("phong100k", {})
    targets = []

    def target(name, goal, measured, met, note=""):
        targets.append({"target": name, "goal": goal, "measured": measured, "met": met, "note": note})

    for peer, limit in (("moderngl", 0.9), ("wgpu", 0.7)):
        r = main.get("ratios", {}).get(peer, {}).get("median")
        status = main.get("peers", {}).get(peer, {}).get("status", "not run")
        target(f"100k Phong frame, ours/{peer}", f"<= {limit}", r, None if r is None else r <= limit,
               "" if r is not None else f"{peer}: {status}")
    # Issue 14: the single draw no slower than moderngl's within noise: the median at most 1, or 1 inside
    # the interquartile range of the per-repetition ratios (the difference smaller than their spread).
    single = main.get("ratios", {}).get("moderngl", {})
    r, per_rep = single.get("median"), sorted(single.get("per_rep") or [])
    q1 = q3 = None
    if len(per_rep) >= 4:
        q1, _, q3 = statistics.quantiles(per_rep, n=4)
    within = None if r is None else (r <= 1.0 or (q1 is not None and q1 <= 1.0 <= q3))
    target("100k Phong frame, ours/moderngl, within noise (issue 14)", "<= 1.0", r, within,
           "" if q1 is None else f"per-repetition quartiles {q1:.3f}-{q3:.3f}")
    wd = main.get("peers", {}).get("ours", {}).get("wall_over_device")
    target("100k Phong frame, ours wall/device", "<= 1.05", wd, None if wd is None else wd <= 1.05)
    warm = results.get("starts", {}).get("warm", {}).get("ours", {}).get("cpu_ms")
    target("warm whole-process render, small scene (CPU ms)", "< 250", warm, None if warm is None else warm < 250)
    many = results.get("objects", {}).get("peers", {}).get("ours", {}).get("many_over_one")
    target("64 objects / the same triangles as one object, ours (CPU)", "<= 1.15", many,
           None if many is None else many <= 1.15)
    # The turntable figure is frames per second (wall): overlap shortens the wall, not the CPU.
    spin_ratios = results.get("turntable", {}).get("ratios", {}).get("moderngl", {})
    spin, spin_cpu = (spin_ratios.get(k, {}).get("median") for k in ("wall", "cpu"))
    spin_status = results.get("turntable", {}).get("peers", {}).get("moderngl", {})
    target("40-frame turntable, whole process, ours/moderngl (wall)", "<= 0.75", spin,
           None if spin is None else spin <= 0.75,
           f"CPU ratio {spin_cpu:.3f}" + _same_png_note(results) if spin_cpu is not None
           else f"moderngl: {spin_status.get('detail', spin_status.get('status', 'not run'))}")
    for title, row in results.get("per_frame", {}).get("scenes", {}).items():
        for path in ("harness frame", "Session.frames"):
            r = row["ratios"].get(path, {}).get("median")
            status = row["paths"].get("moderngl", {})
            target(f"{title}, {path}, ours/moderngl loop", "<= 0.95", r, None if r is None else r <= 0.95,
                   "" if r is not None else f"moderngl: {status.get('detail', status.get('status', 'not run'))}")
    closed = results.get("closed", {}).get("ratios", {}).get("moderngl", {})
    closed_wall, closed_cpu = (closed.get(k, {}).get("median") for k in ("wall", "cpu"))
    closed_status = results.get("closed", {}).get("peers", {}).get("moderngl", {})
    target("closed meshes, cull = auto, ours/moderngl drawing every triangle (CPU)", "<= 0.7", closed_cpu,
           None if closed_cpu is None else closed_cpu <= 0.7,
           f"wall {closed_wall:.3f}" if closed_wall is not None
           else f"moderngl: {closed_status.get('detail', closed_status.get('status', 'not run'))}")
    ref = main.get("ratios", {}).get("reference", {}).get("median")
    ref_status = main.get("peers", {}).get("reference", {})
    target("100k Phong frame, reference/ours", "<= 5", None if ref is None else 1 / ref,
           None if ref is None else 1 / ref <= 5,
           "" if ref is not None else f"reference: {ref_status.get('detail', ref_status.get('status', 'not run'))}")
    return targets


def _same_png_note(results: dict) -> str:
    same = results.get("turntable", {}).get("ratios", {}).get("moderngl_same_png", {})
    wall, cpu = (same.get(k, {}).get("median") for k in ("wall", "cpu"))
    if wall is None:
        return ""
    return f"; against moderngl with our PNG writer: wall {wall:.3f}, CPU {cpu:.3f}"


def run_benchmark(names=("ours", *PEER_NAMES, "reference"), quick: bool = False, log=print) -> dict:
    prepare_environment()
    reps = 3 if quick else 7
    budget_ms = 150.0 if quick else 400.0
    results = {"machine": dict(machine_info(), load_start=round(os.getloadavg()[0], 2)),
               "mode": "quick" if quick else "full", "reps": reps,
               "tolerance_levels": TOLERANCE, "cases": []}
    t_start = time.perf_counter()
    peers, info = open_peers(names, log)
    results["peers"] = info
    if "ours" not in peers:
        raise RuntimeError("our own renderer could not open")
    from . import report

    try:
        for case in build_cases(quick):
            ladder_reps = reps if case.group == "main" else max(3, reps - 2)
            log(f"... {case.title}")
            result = measure_case(case, peers, ladder_reps, budget_ms, log=log)
            results["cases"].append(result)
            log(report.format_case(result))
        from .sequences import measure_objects, measure_per_frame

        log("... the fixed cost of a frame: the harness frame, the Python API's many-frame paths, moderngl")
        results["per_frame"] = measure_per_frame(peers, 5 if quick else 15, log=log)

        log("... 64 objects against the same triangles as one object")
        results["objects"] = measure_objects(peers, reps, log=log)
        from .sequences import measure_closed

        log("... closed meshes, cull = auto, against every triangle drawn")
        results["closed"] = measure_closed(peers, 3 if quick else 5, log=log)
        log("\n".join(report.format_closed(results["closed"])))
        steady_frames = 200 if quick else 1000
        log(f"... steady state: {steady_frames} frames of the small scene")
        results["steady"] = measure_steady(small_scene(), peers, steady_frames)
        results["steady"]["scene"] = "small (128x128 sphere, 1,920 triangles)"
    finally:
        for peer in peers.values():
            peer.close()
    log("... whole-process starts")
    results["starts"] = measure_starts([n for n in peers if n in PEER_NAMES], 2 if quick else 5, log=log)
    from .sequences import measure_turntable

    log("... turntable, whole process")
    results["turntable"] = measure_turntable([n for n in peers if n in PEER_NAMES], 2 if quick else 4, log=log)
    results["targets"] = evaluate_targets(results)
    results["elapsed_s"] = time.perf_counter() - t_start
    # The machine is shared: the 1-minute load average at the start and at the end says how much.
    results["machine"]["load_end"] = round(os.getloadavg()[0], 2)
    return results

