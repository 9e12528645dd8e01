"""Scaling curves, ours beside moderngl: ms per frame against triangles, pixels, objects and lights.

Four ladders of Phong spheres (renderer/bench: the harness's per-frame measurement, each peer's image checked
against ours before it is timed, repetitions alternating the peers, every triangle drawn by both: cull =
"none"):
- triangles: one sphere at 1024², 960 to ~1M triangles (--max-triangles; 10M takes minutes per frame set here);
- pixels: the 100k sphere at 64² to 4096² (--max-size; 8192² is 256 MiB per RGBA8 image, beyond this machine's
  share);
- objects: 1 to 4,096 spheres on a grid at 1024², ~100k triangles in all at every step, the grid shrunk to the
  64-sphere grid's extent so that every sphere is in view (none is skipped);
- lights: the 100k sphere at 1024² with 0 to 16 point lights (moderngl's peer draws lit spheres with at
  least one light: at 0 only ours).
Prints each point (ours, moderngl, ours/moderngl) and the load average, writes the figures as JSON
(--json) and the plot (--plot, matplotlib from the bench extra).

Run: .venv/bin/python benchmarks/scaling.py --plot docs/scaling.png [--json scaling.json] [--reps 3] [--quick]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def ladders(max_triangles: int, max_size: int, quick: bool) -> dict:
    from renderer.bench.cases import Case, sphere_scene
    from renderer.bench.sequences import grid_scene

    def subdivisions(triangles):  # 4 s^2 - 4 s triangles
        return round((1 + (1 + triangles) ** 0.5) / 2)

    tris = [t for t in (1_000, 10_000, 100_000, 1_000_000, 10_000_000) if t <= max_triangles]
    sizes = [s for s in (64, 256, 1024, 2048, 4096, 8192) if s <= max_size]
    counts = (1, 16, 256, 4096) if quick else (1, 16, 64, 256, 1024, 4096)
    lights = (0, 1, 4, 16) if quick else (0, 1, 2, 4, 8, 16)
    out = {"triangles": [], "pixels": [], "objects": [], "lights": []}
    for t in tris:
        s = subdivisions(t)
        out["triangles"].append(Case(f"tris_{t}", f"sphere, {4 * s * s - 4 * s:,} triangles, 1024²",
                                     sphere_scene(subdivisions=s), "triangles", x=4 * s * s - 4 * s))
    for size in sizes:
        out["pixels"].append(Case(f"pixels_{size}", f"100k sphere at {size}²", sphere_scene(size=size), "pixels",
                                  x=size * size))
    for count in counts:
        per = max(3, subdivisions(100_000 / count))
        scene = grid_scene(count, per, fit=True)  # the small scene's settings: cull = "none"
        out["objects"].append(Case(f"objects_{count}", f"{count} spheres ({count * (4 * per * per - 4 * per):,} "
                                   "triangles), 1024²", scene, "objects", x=count))
    for n in lights:
        out["lights"].append(Case(f"lights_{n}", f"100k sphere, {n} lights, 1024²", sphere_scene(lights=n),
                                  "lights", x=n))
    return out


def plot(results: dict, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(20, 4.8))
    labels = {"triangles": "triangles (one sphere, 1024²)", "pixels": "pixels (100k triangles)",
              "objects": "objects (~100k triangles in all, 1024²)", "lights": "point lights (100k, 1024²)"}
    for ax, (group, label) in zip(axes, labels.items(), strict=True):
        points = results["ladders"].get(group, [])
        for name in ("ours", "moderngl"):
            pts = [(p["x"], p["peers"][name]["median_ms"]) for p in points
                   if p["peers"].get(name, {}).get("median_ms") is not None]
            if pts:
                ax.plot(*zip(*pts, strict=True), marker="o", label=name)
        if group != "lights":
            ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(label)
        ax.set_ylabel("ms per frame (incl. readback)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    m = results["machine"]
    fig.suptitle(f"benchmarks/scaling.py, {m['date']}, {m['cores']} cores, load average {m['load_start']} -> "
                 f"{m['load_end']} (a shared machine: the ratios hold better than the times)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=3)
    parser.add_argument("--max-triangles", type=int, default=1_000_000)
    parser.add_argument("--max-size", type=int, default=4096)
    parser.add_argument("--quick", action="store_true", help="fewer points on the objects and lights ladders")
    parser.add_argument("--json", metavar="OUT.json")
    parser.add_argument("--plot", metavar="OUT.png")
    args = parser.parse_args(argv)
    from renderer.bench.base import prepare_environment
    from renderer.bench.harness import machine_info, measure_case
    from renderer.bench.peers import open_peers

    prepare_environment()
    results = {"machine": dict(machine_info(), load_start=round(os.getloadavg()[0], 2)), "ladders": {}}
    t0 = time.perf_counter()
    peers, info = open_peers(["ours", "moderngl"])
    results["peers"] = info
    try:
        for group, cases in ladders(args.max_triangles, args.max_size, args.quick).items():
            results["ladders"][group] = []
            for case in cases:
                r = measure_case(case, peers, args.reps, 300.0, log=lambda *_: None)
                results["ladders"][group].append(r)
                ours = r["peers"]["ours"].get("median_ms")
                theirs = r["peers"].get("moderngl", {})
                ratio = r["ratios"].get("moderngl", {}).get("median")
                print(f"{case.title:<44} ours {ours:8.1f} ms  moderngl "
                      + (f"{theirs['median_ms']:8.1f} ms  ours/moderngl {ratio:.3f}" if ratio is not None
                         else theirs.get("status", "not run") + " " + theirs.get("detail", "")), flush=True)
    finally:
        for peer in peers.values():
            peer.close()
    results["machine"]["load_end"] = round(os.getloadavg()[0], 2)
    results["elapsed_s"] = round(time.perf_counter() - t0, 1)
    print(f"load average {results['machine']['load_start']} -> {results['machine']['load_end']}, "
          f"{results['elapsed_s']} s")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1, default=str))
    if args.plot:
        plot(results, args.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
