"""How many pixels cull = "auto" changes against "none", and why: prints figures, asserts nothing.

On the shipped scenes (scenes/*.toml) and on generated ones (tests/scenegen.py seeds S .. S+N-1, and the
closed-mesh scenes of tests/test_visibility.py), each rendered on lavapipe with [render] cull set to "auto"
and to "none": per scene the objects "auto" culls, the objects skipped as outside the view volume, the
pixels that differ, and how many of those are explained - with "none", one of the pixel's samples was won
by a triangle that "auto" culls (a back face that won by a depth rounding; tests/test_visibility.py's
check, per pixel from the reference's coverage stage).

Run: .venv/bin/python benchmarks/cull_auto.py [--count 300] [--seed 0] [--driver mesa-25.0]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import random
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))


def _variants(scene):
    render = scene.render
    return (dataclasses.replace(scene, render=dataclasses.replace(render, cull="auto")),
            dataclasses.replace(scene, render=dataclasses.replace(render, cull="none")))


def measure(renderer, scene) -> dict:
    from test_visibility import unexplained

    from renderer.scene.prepared import prepare_scene

    auto, none = (prepare_scene(s) for s in _variants(scene))
    a, n = renderer.render(auto).image, renderer.render(none).image
    count, left = unexplained(auto, none, a, n)
    return {"culled": sum(o.key.cull != "none" for o in auto.objects), "objects": len(auto.objects),
            "skipped": sum(o.skipped is not None for o in auto.objects), "differ": count, "unexplained": len(left),
            "pixels": a.shape[0] * a.shape[1]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=300, help="generated scenes of each generator")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--driver", default="system")
    args = parser.parse_args(argv)
    from renderer import drivers

    drivers.select(args.driver)
    from scenegen import generate
    from test_visibility import _scene

    from renderer.scene import load_scene, parse_scene
    from renderer.vulkan import VulkanRenderer

    totals: dict = {}

    def add(group, row):
        t = totals.setdefault(group, {"scenes": 0, "with_culling": 0, "differ_scenes": 0})
        t["scenes"] += 1
        t["with_culling"] += row["culled"] > 0
        t["differ_scenes"] += row["differ"] > 0
        for k in ("culled", "objects", "skipped", "differ", "unexplained", "pixels"):
            t[k] = t.get(k, 0) + row[k]

    with VulkanRenderer() as renderer:
        print(f"driver: {renderer.ctx.device_info()['driver_info']}, load average {os.getloadavg()[0]:.1f}")
        for path in sorted((ROOT / "scenes").glob("*.toml")):
            row = measure(renderer, load_scene(path))
            add("shipped", row)
            print(f"  {path.name:<26} auto culls {row['culled']} of {row['objects']} objects; "
                  f"{row['differ']} of {row['pixels']:,} pixels differ ({row['unexplained']} unexplained)")
        with tempfile.TemporaryDirectory() as tmp:
            for seed in range(args.seed, args.seed + args.count):
                scene = parse_scene(generate(seed, Path(tmp)), "<gen>", base_dir=Path(tmp))
                add("scenegen", measure(renderer, scene))
        rng = random.Random(args.seed)
        for _ in range(args.count):
            add("closed meshes", measure(renderer, parse_scene(_scene(rng), "<visibility>")))
    for group, t in totals.items():
        print(f"{group}: {t['scenes']} scenes, {t['with_culling']} with an object auto culls ({t['culled']} of "
              f"{t['objects']} objects; {t['skipped']} skipped off-screen); {t['differ']} of {t['pixels']:,} "
              f"pixels differ, in {t['differ_scenes']} scenes; unexplained {t['unexplained']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
