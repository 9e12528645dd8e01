"""Sweep: where do lavapipe generations differ, and does each reference rule set reproduce its own?

Renders random screen-space scenes on the driver this process selects (VK_ICD_FILENAMES, RENDERER_DRIVER
or --driver NAME|PATH) and compares each with the numpy reference under EVERY known rule set
(reference/rules.py), through renderer.parity.compare_backends (a normal render plus a coverage probe,
so linear-mode effects of plain rgba8 renders are included). Cases: triangle lists, strips and fans,
axis-aligned quads (llvmpipe's rectangle path), line lists and strips, points; 1x and 4x; depth test on
and off; vertices up to 4 px outside the frame (clipped) or inside it (unclipped); half of them on pixel
centers/edges and some a 1/256 step off (ties). Prints, per case and rule set, the coverage mismatches
(probe pixels) and the largest color difference in 8-bit levels; the rule set of the device should show
0 mismatches everywhere, any other rule set shows which of its rules the device does not follow.

    python benchmarks/sweep_generations.py [--driver mesa-25.0] [--seeds 12] [--json OUT.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

KINDS = {"triangle_list": 3, "triangle_strip": 5, "triangle_fan": 5, "quad": 6, "line_list": 2, "line_strip": 4,
         "point_list": 1}


def sweep_scene(kind: str, samples: int, depth: bool, clipped: bool, seed: int, n: int = 20, size: int = 32):
    """`n` random primitives of `kind` in screen space, on and off pixel centers and sub-pixel ties."""
    from renderer.scene.builder import SceneBuilder

    rng = np.random.default_rng(seed)
    b = SceneBuilder().output(width=size, height=size, samples=samples).camera(projection="screen")
    b.settings(depth_test=depth)
    k = KINDS[kind]
    margin = 4.0 if clipped else -0.5
    for _ in range(n):
        if kind == "quad":  # two triangles of an axis-aligned rectangle, as a list
            x0, x1 = np.sort(rng.uniform(-margin, size + margin, 2))
            y0, y1 = np.sort(rng.uniform(-margin, size + margin, 2))
            xy = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y0], [x1, y1], [x0, y1]])
        else:
            xy = rng.uniform(-margin, size + margin, (k, 2))
        if rng.random() < 0.5:
            xy = np.round(xy * 2) / 2  # on pixel centers and pixel edges
        if rng.random() < 0.3:
            xy = xy + rng.choice([-1, 1]) / 256
        if rng.random() < 0.3:  # half a sub-pixel step: a rounding tie for the snap
            xy = np.round(xy * 256) / 256 + rng.choice([-1, 1]) / 512
        v = np.concatenate([xy, rng.uniform(0, 1, (k, 1))], axis=1)
        topology = "triangle_list" if kind == "quad" else kind
        b.object(topology=topology, vertices=v.tolist(), colors=rng.uniform(0, 1, (k, 4)).tolist())
    return b.build()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--driver", metavar="NAME|PATH", help="lavapipe to sweep (default: as selected)")
    parser.add_argument("--seeds", type=int, default=12, help="scenes per case (20 primitives each)")
    parser.add_argument("--json", metavar="OUT.json")
    parser.add_argument("--ablate", action="store_true",
                        help="also the device's rule set with each switch flipped alone: what each rule explains")
    args = parser.parse_args(argv)

    from renderer.drivers import select

    select(args.driver)
    from reference import rules
    from renderer.environment import environment
    from renderer.parity import compare_backends
    from renderer.vulkan import VulkanRenderer

    renderer = VulkanRenderer()
    env = environment(renderer.ctx.device_info())
    own = rules.for_device(env)
    print(f"driver {env['driver']}: {env['driver_info']}; the device's rule set: {own.name}")
    candidates = list(rules.RULE_SETS)
    if args.ablate:
        from dataclasses import fields, replace

        for f in fields(own):
            if isinstance(getattr(own, f.name), bool):
                candidates.append(replace(own, name=f"{own.name} !{f.name}", **{f.name: not getattr(own, f.name)}))
    names = [r.name for r in candidates]
    print(f"{'case':<34}" + "".join(f"{n + ' cov':>{max(16, len(n) + 6)}}{'levels':>8}" for n in names))
    rows, t0 = [], time.perf_counter()
    totals = {n: 0 for n in names}
    for kind in KINDS:
        for samples in (1, 4):
            for depth in (False, True):
                for clipped in (True, False):
                    case = f"{kind} {samples}x {'depth' if depth else 'no-depth'} {'clip' if clipped else 'in'}"
                    result = {"case": case, "kind": kind, "samples": samples, "depth": depth, "clipped": clipped}
                    line = f"{case:<34}"
                    for generation in candidates:
                        mismatches, levels = 0, 0.0
                        for seed in range(args.seeds):
                            scene = sweep_scene(kind, samples, depth, clipped, seed)
                            r = compare_backends(scene, renderer, generation=generation)
                            mismatches += r["coverage_mismatches"]
                            levels = max(levels, r["max_level_difference"])
                        result[generation.name] = {"coverage_mismatches": mismatches, "max_levels": levels}
                        totals[generation.name] += mismatches
                        line += f"{mismatches:>{max(16, len(generation.name) + 6)}}{levels:>8.0f}"
                    rows.append(result)
                    print(line, flush=True)
    renderer.close()
    print("total coverage mismatches: " + ", ".join(f"{n} {totals[n]}" for n in names)
          + f"  ({len(rows) * args.seeds} scenes per rule set, {time.perf_counter() - t0:.0f} s)")
    if args.json:
        from renderer.atomic import write_text_atomic

        write_text_atomic(args.json, json.dumps({"environment": env, "rules": own.name, "cases": rows,
                                                 "totals": totals}, indent=1, default=str) + "\n")
    return 0 if totals[own.name] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
