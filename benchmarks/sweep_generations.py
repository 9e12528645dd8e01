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
    from renderer.calibration.search import sweep_cases, sweep_scene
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
    for case, kind, samples, depth, clipped in sweep_cases():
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
