"""The filtering trade: a checker floor to the horizon at nearest / linear / mipmapped / mipmapped + 4x.

Takes a `FilteringConfig` and a `VulkanRenderer` (made here if not given). Renders the floor of
scenes/checker_floor.toml (unlit, so the image is the texture itself) with each filtering choice, times it
as the ladder times its points (`ladder.time_frame`: lavapipe's timestamps, median over resubmits) and
scores it in 8-bit levels against a supersampled ground truth: supersample^2 rays per pixel, each hitting
the plane y = 0 analytically and reading the checker's level-0 texel there (the texture as it is, without
any filter), averaged per pixel and converted like UNORM8. Hands on a JSON-ready dict:

    {"points": [{"name", "filter", "mipmaps", "samples", "frame_ms", "setup_ms",
                 "error": {"max", "rmse", "p99"}, "error_far": {...}, "error_near": {...}}, ...],
     "environment": {...}, "config": {...}}

"far" is the floor beyond `far_from`, where a pixel spans more than one checker square (the part mipmaps
are for); "near" the floor before `near_until`, where a square spans many pixels (magnified: level 0).
`plot()` draws frame time against RMSE (matplotlib, optional).
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np

from ..scene.builder import SceneBuilder
from ..scene.model import Scene
from .groundtruth import _unproject, error_levels, to_unorm8
from .ladder import environment, time_frame


@dataclass(frozen=True)
class FilteringConfig:
    width: int = 400
    height: int = 240
    repeats: int = 24  # resubmits per point; the median is reported
    supersample: int = 16  # ground-truth rays per pixel: supersample^2 (32: far RMSE 2 levels lower)
    near_until: float = 3.0  # distance along -z from the eye: nearer, a square is 13+ pixels tall (240 rows)
    far_from: float = 12.0  # farther, a pixel is taller than a square (240 rows)


FULL = FilteringConfig()
QUICK = FilteringConfig(width=200, height=120, repeats=5, supersample=4)

POINTS = (("nearest", "nearest", False, 1), ("linear", "linear", False, 1),
          ("mipmapped", "linear", True, 1), ("mipmapped + 4x", "linear", True, 4))

EYE = (0.0, 0.6, 4.0)
REPEATS = 100  # the checker's repeats across the floor, each way
FLOOR = ((-100.0, 4.0), (100.0, -196.0))  # (x, z) corners: x from -100 to 100, z from 4 to -196
COLORS = ((0.92, 0.92, 0.88), (0.12, 0.14, 0.2))
BACKGROUND = (0.55, 0.7, 0.9, 1.0)


def make_scene(filt: str = "linear", mipmaps: bool = True, samples: int = 1, width: int = 400,
               height: int = 240) -> Scene:
    """scenes/checker_floor.toml's floor and camera, unlit."""
    (x0, z0), (x1, z1) = FLOOR
    return (SceneBuilder()
            .output(width=width, height=height, samples=samples, background=list(BACKGROUND))
            .camera(projection="perspective", eye=list(EYE), target=[0.0, 0.35, -10.0], fov_y=50, near=0.1,
                    far=200)
            .texture(name="checker", procedural="checker", size=[64, 64], squares=2,
                     colors=[list(c) for c in COLORS], filter=filt, mipmaps=mipmaps)
            .material(name="floor", diffuse=[1, 1, 1], diffuse_map="checker")
            .object(vertices=[[x0, 0, z0], [x1, 0, z0], [x1, 0, z1], [x0, 0, z1]],
                    texcoords=[[0, 0], [REPEATS, 0], [REPEATS, REPEATS], [0, REPEATS]],
                    indices=[[0, 1, 2], [0, 2, 3]], material="floor", shading="unlit")
            .build())


def ground_truth(scene: Scene, supersample: int, floor=FLOOR, repeats: float = REPEATS,
                 background=BACKGROUND) -> tuple[np.ndarray, np.ndarray]:
    """(UNORM8 image, distance along -z from the eye per pixel center, inf off the floor): supersample^2 rays
    per pixel at (x + (i + 0.5)/n, y + (j + 0.5)/n), each the level-0 texel where it meets the floor.

    The floor is make_scene's unless given: y = 0 between the (x, z) corners `floor`, u running 0 to
    `repeats` along x and v along z (wrap repeat), unlit, over `background`."""
    out = scene.output
    w, h, n = out.width, out.height, supersample
    texels = scene.materials[0].diffuse_map.texels[..., :3]  # converted per ray: 8192^2 float64 is 1.6 GB
    texels_high, texels_wide = texels.shape[:2]
    world_from_clip = np.linalg.inv(scene.clip_from_world())
    (x0, z0), (x1, z1) = floor
    offsets = (np.arange(n) + 0.5) / n
    color = np.zeros((h, w, 3))
    for row in range(h):  # a row of pixels at a time bounds the memory
        px = (np.arange(w)[:, None] + offsets[None, :]).reshape(-1)
        px = np.repeat(px[None, :], n, axis=0).reshape(-1)
        py = np.repeat(row + offsets, w * n)
        ndc = np.stack([2 * px / w - 1, 2 * py / h - 1], axis=-1)
        p0 = _unproject(world_from_clip, ndc, 0.0)
        d = _unproject(world_from_clip, ndc, 1.0) - p0
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -p0[:, 1] / d[:, 1]
        hit = p0 + t[:, None] * d
        on = (t > 0) & (t <= 1) & (hit[:, 0] >= x0) & (hit[:, 0] <= x1) & (hit[:, 2] <= z0) & (hit[:, 2] >= z1)
        u = (hit[:, 0] - x0) / (x1 - x0) * repeats
        v = (hit[:, 2] - z0) / (z1 - z0) * repeats
        tx = np.floor(np.mod(np.where(on, u, 0), 1.0) * texels_wide).astype(int) % texels_wide
        ty = np.floor(np.mod(np.where(on, v, 0), 1.0) * texels_high).astype(int) % texels_high
        sample = np.where(on[:, None], texels[ty, tx] / 255.0, np.asarray(background[:3]))
        # rays ordered (sub-row j, pixel x, sub-column i): mean over j and i
        color[row] = sample.reshape(n, w, n, 3).mean(axis=(0, 2))
    image = to_unorm8(np.concatenate([color, np.ones((h, w, 1))], axis=-1))
    distance = _center_distance(scene)
    return image, distance


def _center_distance(scene: Scene) -> np.ndarray:
    """Distance along -z from the eye to where each pixel center's ray meets the floor (inf if it does not)."""
    out = scene.output
    w, h = out.width, out.height
    world_from_clip = np.linalg.inv(scene.clip_from_world())
    ys, xs = np.mgrid[0:h, 0:w] + 0.5
    ndc = np.stack([2 * xs.ravel() / w - 1, 2 * ys.ravel() / h - 1], axis=-1)
    p0 = _unproject(world_from_clip, ndc, 0.0)
    d = _unproject(world_from_clip, ndc, 1.0) - p0
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -p0[:, 1] / d[:, 1]
    z = (p0 + t[:, None] * d)[:, 2]
    distance = np.where((t > 0) & (t <= 1), EYE[2] - z, np.inf)
    return distance.reshape(h, w)


def run(config: FilteringConfig = FULL, renderer=None, log=None) -> dict:
    """Every point of POINTS, timed and scored (see the module docstring)."""
    from ..vulkan import VulkanRenderer

    own = renderer is None
    renderer = renderer or VulkanRenderer()
    try:
        t0 = time.perf_counter()
        truth, distance = ground_truth(make_scene(width=config.width, height=config.height), config.supersample)
        truth_s = time.perf_counter() - t0
        floor = np.isfinite(distance)
        far = floor & (distance >= config.far_from)
        near = floor & (distance < config.near_until)
        points = []
        for name, filt, mipmaps, samples in POINTS:
            scene = make_scene(filt, mipmaps, samples, config.width, config.height)
            timing = time_frame(renderer, scene, config.repeats)
            image = timing.pop("image")
            point = {"name": name, "filter": filt, "mipmaps": mipmaps, "samples": samples,
                     "frame_ms": timing["frame_ms"], "setup_ms": timing["setup_ms"],
                     "error": error_levels(image, truth), "error_far": error_levels(image, truth, far),
                     "error_near": error_levels(image, truth, near)}
            points.append(point)
            if log:
                log(f"{name:<16} {point['frame_ms']:7.2f} ms  RMSE {point['error']['rmse']:.2f} "
                    f"(far {point['error_far']['rmse']:.2f}, near {point['error_near']['rmse']:.2f})")
        return {"points": points, "environment": environment(renderer),
                "config": {**asdict(config), "truth_s": round(truth_s, 1), "far_pixels": int(far.sum()),
                           "near_pixels": int(near.sum())}}
    finally:
        if own:
            renderer.close()


def format_table(result: dict) -> str:
    lines = ["| filtering | frame ms | RMSE | max | RMSE far | p99 far | RMSE near |", "|---|---|---|---|---|---|---|"]
    for p in result["points"]:
        e, f, n = p["error"], p["error_far"], p["error_near"]
        lines.append(f"| {p['name']} | {p['frame_ms']:.2f} | {e['rmse']:.2f} | {e['max']:.0f} | {f['rmse']:.2f} | "
                     f"{f['p99']:.0f} | {n['rmse']:.2f} |")
    return "\n".join(lines)


def plot(result: dict, path: str) -> None:
    import matplotlib  # noqa: PLC0415 - optional, only for --plot

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=100)
    for key, marker, label in (("error", "o", "whole image"), ("error_far", "s", "far floor")):
        xs = [p["frame_ms"] for p in result["points"]]
        ys = [p[key]["rmse"] for p in result["points"]]
        ax.plot(xs, ys, marker=marker, linestyle="none", label=label)
        if key == "error_far":
            for p, x, y in zip(result["points"], xs, ys, strict=True):
                ax.annotate(p["name"], (x, y), textcoords="offset points", xytext=(6, 4), fontsize=8)
    ax.set_xlabel("frame time on lavapipe (ms, median)")
    ax.set_ylabel("RMSE against a supersampled truth (8-bit levels)")
    ax.set_title("Checker floor to the horizon: filtering against time")
    ax.set_ylim(bottom=0)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
