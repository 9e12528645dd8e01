"""The speed-accuracy ladder, and what each feature costs.

Takes a configuration (`FULL` or `QUICK`, or your own `LadderConfig`) and a `VulkanRenderer` (made here
if not given). Renders one fixed analytic scene — a specular sphere over a matte floor, two directional
lights — at every point of shading (gouraud, phong, blinn) x precision (read at run time from
`renderer.scene.model.IMPLEMENTED_PRECISIONS`, so fp16 / fp64 join the ladder when the shaders gain
them) x sphere subdivisions x MSAA samples, and scores each image against `groundtruth` in 8-bit
levels. Hands on a JSON-ready dict:

    {"ladder": [{"shading", "precision", "subdivisions", "samples", "frame_ms", "setup_ms",
                 "error": {"max", "rmse", "p99"}, "error_interior": {...}, "error_point_interior": {...},
                 ...}, ...],
     "pareto": [indices into ladder], "features": [...], "environment": {...}, "config": {...}}

frame_ms is the median of lavapipe's own timestamps (stats["device_ms"]) over resubmits of a recorded
Frame, after a discarded first submit (the first draw pays LLVM's shader compile), pooled over
`rounds` sweeps of the whole ladder; setup_ms (median over the rounds) is the Frame's preparation
(pipelines from the renderer's cache, buffers, targets, recording). The floor is matte and the lights
directional so Gouraud is exact on it: the errors measure the sphere. "error" is against the
box-filtered truth over the whole image (silhouettes included), "error_interior" the same on pixels
fully covered by one object, "error_point_interior" against the center-ray truth there (tessellation
and arithmetic without sampling: where precision shows).

`features` times the same scene with one feature switched at a time (depth buffer, 1/4/16 lights,
specular, MSAA 1/4; all prepared first, then submitted round-robin so machine load hits all alike)
and checks from the Frame and its variant key that a scene not using a feature
does not build it: no depth image without the depth test, no resolve at 1 sample, no specular code
when the specular color is zero, the light count as a specialization constant.
`plot()` draws frame_ms against RMSE with the Pareto front (matplotlib, optional).
"""

from __future__ import annotations

import statistics
import time
from dataclasses import asdict, dataclass

import numpy as np

from ..scene.builder import SceneBuilder
from ..scene.model import IMPLEMENTED_PRECISIONS, Scene
from .groundtruth import error_levels, ground_truth

SHADINGS = ("gouraud", "phong", "blinn")

# The ladder's two lights; extra lights for the feature costs are dim and spread around.
_LIGHTS = [((-0.5, -0.8, -0.6), 1.0), ((0.7, -0.3, -0.4), 0.3)]


@dataclass(frozen=True)
class LadderConfig:
    shadings: tuple[str, ...] = SHADINGS
    subdivisions: tuple[int, ...] = (8, 16, 32, 64, 128)
    samples: tuple[int, ...] = (1, 4)
    width: int = 512
    height: int = 512
    repeats: int = 24  # resubmits per point over all rounds; the median is reported
    rounds: int = 3  # sweeps over the whole ladder (see run_ladder)
    supersample: int = 4  # ground-truth rays per pixel: supersample^2
    feature_subdivisions: int = 64
    light_counts: tuple[int, ...] = (1, 4, 16)
    precisions: tuple[str, ...] | None = None  # None: IMPLEMENTED_PRECISIONS at run time


FULL = LadderConfig()
QUICK = LadderConfig(subdivisions=(8, 32, 128), width=160, height=160, repeats=5, rounds=1, feature_subdivisions=32)


def make_scene(shading: str = "phong", precision: str = "fp32", subdivisions: int = 32, samples: int = 1,
               width: int = 256, height: int = 256, lights: int | None = None, specular: float = 0.6,
               depth_test: bool = True, reversed_z: bool = False) -> Scene:
    """The ladder scene: a sphere over a floor; `lights` = None gives its two lights, n gives n lights."""
    if lights is None:
        chosen = _LIGHTS
    else:
        chosen = list(_LIGHTS[:lights])
        for i in range(len(chosen), lights):  # dim extra lights, evenly around the sphere
            a = 2 * np.pi * i / lights
            chosen.append(((round(float(np.cos(a)), 6), -0.5, round(float(np.sin(a)), 6)), 0.05))
    b = SceneBuilder()
    b.output(width=width, height=height, background=[0.1, 0.1, 0.12, 1], samples=samples)
    b.camera(projection="perspective", eye=[0, 1.2, 4], target=[0, 0.15, 0], fov_y=40, near=0.5, far=20)
    b.settings(precision=precision, depth_test=depth_test, reversed_z=reversed_z)
    for direction, intensity in chosen:
        b.light(type="directional", direction=direction, intensity=intensity)
    b.material(name="plastic", ambient=[0.05, 0.04, 0.04], diffuse=[0.65, 0.2, 0.18], specular=[specular] * 3,
               shininess=40)
    b.material(name="floor", ambient=[0.05, 0.05, 0.05], diffuse=[0.45, 0.45, 0.42])
    b.object(name="sphere", mesh="sphere", subdivisions=subdivisions, material="plastic", shading=shading)
    b.object(name="floor", mesh="plane", size=6, material="floor", shading="phong",
             transform=[{"translate": [0, -1, 0]}])
    return b.build()


def time_frame(renderer, scene: Scene, repeats: int) -> dict:
    """Prepare once, submit 1 + repeats times; medians of the resubmits, and the last image."""
    t0 = time.perf_counter()
    frame = renderer.prepare(scene, timestamps=True)
    try:
        setup_ms = (time.perf_counter() - t0) * 1e3
        first = frame.submit()  # pays the first draw's shader JIT; not a steady frame
        device, wall = [], []
        result = first
        for _ in range(max(1, repeats)):
            result = frame.submit()
            device.append(result.stats["device_ms"])
            wall.append(result.stats["submit_ms"])
        facts = {"depth_buffer": _tested_depth(frame), "resolve": frame.resolve is not None, "key": frame.key}
    finally:
        frame.destroy()
    return {"frame_ms": statistics.median(device), "wall_ms": statistics.median(wall), "setup_ms": setup_ms,
            "device_samples": device,
            "pipeline_ms": frame.pipeline_ms, "first_frame_ms": first.stats["device_ms"],
            "image": result.image, **facts}


def pareto_front(points) -> list[int]:
    """Indices of the points (cost, error) that no other point beats on both (minimizing both).

    A point is dominated when another is no worse on both and strictly better on one; ties on both
    keep every copy. Returned sorted by cost."""
    pts = [(float(c), float(e)) for c, e in points]
    front = []
    for i, (ci, ei) in enumerate(pts):
        dominated = any(cj <= ci and ej <= ei and (cj < ci or ej < ei) for j, (cj, ej) in enumerate(pts) if j != i)
        if not dominated:
            front.append(i)
    return sorted(front, key=lambda i: (pts[i][0], pts[i][1]))


def run_ladder(config: LadderConfig = FULL, renderer=None, log=None, features: bool = True) -> dict:
    """Every ladder point, the Pareto front, the feature costs, and the environment."""
    log = log or (lambda line: None)
    own = renderer is None
    if own:
        from ..vulkan import VulkanRenderer  # noqa: PLC0415 - the GPU side only when measuring

        renderer = VulkanRenderer()
    precisions = tuple(config.precisions or IMPLEMENTED_PRECISIONS)
    try:
        started = time.perf_counter()
        truths = {}
        for model in sorted({"blinn" if sh == "blinn" else "phong" for sh in config.shadings}):
            # Gouraud's truth is per-pixel Phong (what it approximates); Blinn's is Blinn. The box-filtered
            # truth scores the image; the center-ray one (what a 1-sample render estimates) isolates
            # tessellation and arithmetic from sampling on the fully covered pixels.
            t0 = time.perf_counter()
            scene = make_scene(shading=model, subdivisions=8, width=config.width, height=config.height)
            truths[model] = (ground_truth(scene, config.supersample), ground_truth(scene, 1))
            log(f"ground truth ({model}, {config.supersample}x{config.supersample} rays per pixel): "
                f"{time.perf_counter() - t0:.1f} s")
        points = [(sh, p, sub, n) for sh in config.shadings for p in precisions for sub in config.subdivisions
                  for n in config.samples]
        # Rounds over the whole ladder, each point prepared afresh: load from other processes on this
        # shared machine then spreads over every point instead of biasing the ones measured during it.
        per_round = max(1, config.repeats // config.rounds)
        samples_ms: dict = {pt: [] for pt in points}
        setup_ms: dict = {pt: [] for pt in points}
        rows = {}
        for round_index in range(config.rounds):
            for pt in points:
                shading, precision, subdivisions, samples = pt
                scene = make_scene(shading=shading, precision=precision, subdivisions=subdivisions,
                                   samples=samples, width=config.width, height=config.height)
                t = time_frame(renderer, scene, per_round)
                samples_ms[pt] += t["device_samples"]
                setup_ms[pt].append(t["setup_ms"])
                if round_index == 0:  # the image is deterministic: score it once
                    box, point = truths["blinn" if shading == "blinn" else "phong"]
                    rows[pt] = {
                        "shading": shading, "precision": precision, "subdivisions": subdivisions,
                        "samples": samples,
                        "error": _rounded(error_levels(t["image"], box.image)),
                        "error_interior": _rounded(error_levels(t["image"], box.image, box.interior)),
                        # The box truth's mask: one center ray alone cannot tell a silhouette pixel.
                        "error_point_interior": _rounded(error_levels(t["image"], point.image, box.interior)),
                        "pipeline_ms": round(t["pipeline_ms"], 3),
                        "triangles": sum(o.mesh.triangle_count for o in scene.objects),
                    }
            log(f"round {round_index + 1}/{config.rounds} done ({time.perf_counter() - started:.0f} s)")
        for pt in points:
            rows[pt]["frame_ms"] = round(statistics.median(samples_ms[pt]), 4)
            rows[pt]["setup_ms"] = round(statistics.median(setup_ms[pt]), 3)
            r = rows[pt]
            log(f"{r['shading']:8s} {r['precision']} sub={r['subdivisions']:4d} samples={r['samples']}: "
                f"{r['frame_ms']:8.3f} ms  rmse {r['error']['rmse']:6.3f}  max {r['error']['max']:5.0f}  "
                f"p99 {r['error']['p99']:5.1f}")
        rows = [rows[pt] for pt in points]
        front = pareto_front([(r["frame_ms"], r["error"]["rmse"]) for r in rows])
        for i, r in enumerate(rows):
            r["pareto"] = i in front
        result = {"ladder": rows, "pareto": front,
                  "features": feature_costs(renderer, config, log) if features else [],
                  "environment": environment(renderer),
                  "config": {**asdict(config), "precisions": list(precisions),
                             "seconds": round(time.perf_counter() - started, 1)}}
        return result
    finally:
        if own:
            renderer.close()


def _rounded(err: dict) -> dict:
    return {k: round(v, 4) for k, v in err.items()}


def _tested_depth(frame) -> bool:
    """A depth buffer the frame clears and tests against; not the guard of a frame without depth test
    (FrameKey.guard_depth: never cleared, read nor written)."""
    return frame.depth is not None and not frame.key.guard_depth


def feature_costs(renderer, config: LadderConfig = FULL, log=None) -> list[dict]:
    """Frame time with one feature switched at a time, and the checks that an unused feature is not built."""
    log = log or (lambda line: None)
    base = {"shading": "phong", "subdivisions": config.feature_subdivisions, "width": config.width,
            "height": config.height, "lights": 1}
    variants = [("depth buffer", "on", {}), ("depth buffer", "off", {"depth_test": False})]
    variants += [("lights", str(n), {"lights": n}) for n in config.light_counts]
    variants += [("specular", "on", {}), ("specular", "off", {"specular": 0.0})]
    variants += [("MSAA", "1", {}), ("MSAA", "4", {"samples": 4})]
    variants += [("reversed-Z", "off", {}), ("reversed-Z", "on", {"reversed_z": True})]
    # All variants are prepared first and submitted round-robin, so load from other processes on this
    # shared machine drifts over all of them alike instead of biasing whichever ran during it.
    frames = []
    try:
        for _, _, change in variants:
            t0 = time.perf_counter()
            frame = renderer.prepare(make_scene(**{**base, **change}), timestamps=True)
            frames.append((frame, (time.perf_counter() - t0) * 1e3, [frame.submit()]))  # first draw: JIT
        for _ in range(max(1, config.repeats)):
            for frame, _, results in frames:
                results.append(frame.submit())
        timings = [{"frame_ms": statistics.median(r.stats["device_ms"] for r in results[1:]), "setup_ms": setup,
                    "depth_buffer": _tested_depth(frame), "resolve": frame.resolve is not None, "key": frame.key}
                   for frame, setup, results in frames]
    finally:
        for frame, _, _ in frames:
            frame.destroy()
    rows = []
    for (feature, setting, _), t in zip(variants, timings, strict=True):
        pipelines = t["key"].pipelines
        if feature == "depth buffer":
            checks = {"no depth buffer tested": not t["depth_buffer"], "key.depth_test": t["key"].depth_test}
            ok = t["depth_buffer"] == (setting == "on") == t["key"].depth_test
        elif feature == "lights":
            counts = sorted({p.light_count for p in pipelines})
            checks = {"light_count (specialization constant)": counts}
            ok = counts == [int(setting)]
        elif feature == "specular":
            # The floor never has specular; the sphere's pipeline has it only when its color is non-zero.
            specular = any(p.has_specular for p in pipelines)
            checks = {"specular (specialization constant)": specular}
            ok = specular == (setting == "on")
        elif feature == "reversed-Z":
            checks = {"key.reversed_z": t["key"].reversed_z}
            ok = t["key"].reversed_z == (setting == "on")
        else:
            checks = {"frame.resolve is None": not t["resolve"], "key.samples": t["key"].samples}
            ok = t["resolve"] == (setting == "4") and t["key"].samples == int(setting)
        rows.append({"feature": feature, "setting": setting, "frame_ms": round(t["frame_ms"], 4),
                     "setup_ms": round(t["setup_ms"], 3), "checks": checks, "ok": bool(ok)})
        log(f"feature {feature:12s} {setting:3s}: {t['frame_ms']:8.3f} ms  "
            f"{'ok' if ok else 'FAILED'} {checks}")
    return rows


def environment(renderer) -> dict:
    """The run's host (Python, platform, numpy, date) and the project's device record
    (renderer.environment.environment: device, driver, Mesa and LLVM versions) of the renderer's context."""
    from ..environment import environment as device_environment
    from ..environment import host_environment

    env = {**host_environment(), "date": time.strftime("%Y-%m-%d")}
    try:
        env.update(device_environment(renderer.ctx.device_info()))
    except Exception as exc:  # an optional diagnostic never fails the run
        env["device_info_error"] = f"{type(exc).__name__}: {exc}"
    return env


def format_table(result: dict) -> str:
    """The ladder and the feature costs as Markdown tables (Pareto points marked *)."""
    lines = ["| shading | precision | subdivisions | samples | triangles | frame ms | setup ms | rmse | p99 | max "
             "| interior rmse | interior max | Pareto |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|:-:|"]
    for r in result["ladder"]:
        e, ei = r["error"], r.get("error_interior", {})
        lines.append(f"| {r['shading']} | {r['precision']} | {r['subdivisions']} | {r['samples']} | "
                     f"{r.get('triangles', '')} | {r['frame_ms']:.2f} | {r['setup_ms']:.1f} | {e['rmse']:.2f} | "
                     f"{e['p99']:.0f} | {e['max']:.0f} | {ei.get('rmse', float('nan')):.2f} | "
                     f"{ei.get('max', float('nan')):.0f} | {'*' if r.get('pareto') else ''} |")
    if result.get("features"):
        lines += ["", "| feature | setting | frame ms | checked | ok |", "|---|---|---:|---|:-:|"]
        for f in result["features"]:
            checks = ", ".join(f"{k} = {v}" for k, v in f["checks"].items())
            lines.append(f"| {f['feature']} | {f['setting']} | {f['frame_ms']:.2f} | {checks} | "
                         f"{'yes' if f['ok'] else 'NO'} |")
    return "\n".join(lines)


def plot(result: dict, path: str) -> None:
    """frame_ms against RMSE for every ladder point, Pareto front drawn; feature costs beside it."""
    try:
        import matplotlib
    except ImportError:
        raise ImportError("--plot needs matplotlib: pip install matplotlib (or .[bench])") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = result["ladder"]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 5.2), gridspec_kw={"width_ratios": [3, 2]})
    colors = {"gouraud": "tab:orange", "phong": "tab:blue", "blinn": "tab:green"}
    # Shape: precision (whatever IMPLEMENTED_PRECISIONS held for the run); filled: 1 sample, hollow: 4.
    shapes = dict(zip(sorted({r["precision"] for r in rows}, key=lambda p: (p != "fp32", p)), "ovDs^<>", strict=False))
    for r in rows:
        c = colors.get(r["shading"], "grey")
        filled = r["samples"] == 1
        ax.scatter(r["frame_ms"], r["error"]["rmse"], marker=shapes[r["precision"]], s=38, alpha=0.85, zorder=3,
                   facecolors=c if filled else "none", edgecolors=c, linewidths=1.3)
        ax.annotate(str(r["subdivisions"]), (r["frame_ms"], r["error"]["rmse"]), fontsize=6,
                    xytext=(3, 3), textcoords="offset points")
    front = [rows[i] for i in result["pareto"]]
    ax.step([r["frame_ms"] for r in front], [r["error"]["rmse"] for r in front], where="post",
            color="black", lw=1.2, zorder=2, label="Pareto front")
    ax.scatter([r["frame_ms"] for r in front], [r["error"]["rmse"] for r in front], s=120,
               facecolors="none", edgecolors="black", zorder=4)
    for name, c in colors.items():
        ax.scatter([], [], color=c, label=name)
    for precision, m in shapes.items():
        ax.scatter([], [], color="grey", marker=m, label=precision)
    ax.scatter([], [], facecolors="grey", edgecolors="grey", label="filled: 1 sample")
    ax.scatter([], [], facecolors="none", edgecolors="grey", label="hollow: 4 samples")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("frame time, ms (lavapipe timestamps, median)")
    ax.set_ylabel("RMSE against analytic ground truth, 8-bit levels")
    ax.set_title("speed against accuracy (labels: sphere subdivisions)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    feats = result.get("features") or []
    if feats:
        labels = [f"{f['feature']}: {f['setting']}" for f in feats]
        bx.barh(range(len(feats)), [f["frame_ms"] for f in feats], color="tab:purple")
        bx.set_yticks(range(len(feats)), labels, fontsize=8)
        bx.invert_yaxis()
        bx.set_xlabel("frame time, ms")
        bx.set_title("what each feature costs")
        bx.grid(True, axis="x", alpha=0.3)
    else:
        bx.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
