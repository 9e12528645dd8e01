"""Soak: resident memory over 1,000 renders in one process, alternating scenes and variants. Prints figures.

Each phase runs in a fresh process (so the phases do not share memory) and alternates five small
scenes (a Phong and a Blinn sphere, Gouraud cubes with 1-3 lights: specialization-constant variants)
with a custom fragment shader whose `-D SHADE=value` takes one of V values (a SPIR-V module and a
pipeline per value). RSS is read from /proc/self/statm after a warm-up (every variant seen at least
once) and at the end; the goal is growth < 5 MB after warm-up. Phases:
- plain: no specular term, V = 40 (the working set fits the bounded pipeline cache);
- specular: the same with a specular term — Mesa 22.3's lavapipe leaked native memory on each submit
  of a pipeline with the specular term (issue #18; avoided by the speed work): this phase shows it;
- churn: no specular, V = 100, more than the cache's MAX_PIPELINES (64): pipelines are evicted and
  rebuilt all along, which shows what lavapipe itself keeps per pipeline rebuilt;
- unbounded (with --unbounded): churn with the bound lifted, i.e. what the cache held before.

Run: .venv/bin/python benchmarks/soak.py [--renders 1000] [--warmup 300] [--unbounded]
(another driver: VK_ICD_FILENAMES=.drivers/mesa-25.0/lvp_icd.json, or RENDERER_DRIVER)
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from renderer.scene.builder import SceneBuilder

PHASES = {"plain": (False, 40), "specular": (True, 40), "churn": (False, 100), "unbounded": (False, 100)}

def _sphere(folder: Path, s: float, shading: str):
    b = SceneBuilder(folder).output(width=64, height=64)
    b.camera(projection="perspective", eye=[0, 0, 4], target=[0, 0, 0], fov_y=40, near=0.5, far=10)
    b.light(type="point", position=[2, 3, 4])
    b.material(name="m", diffuse=[0.8, 0.3, 0.2], specular=[s, s, s], shininess=24)
    return b.object(mesh="sphere", subdivisions=12, material="m", shading=shading).build()


def _cube(folder: Path, s: float, lights: int):
    b = SceneBuilder(folder).output(width=64, height=48)
    b.camera(projection="perspective", eye=[3, 2, 4], target=[0, 0, 0], fov_y=45, near=0.5, far=20)
    for x in range(lights):
        b.light(type="point", position=[x, 3, 4])
    b.material(name="m", diffuse=[0.2, 0.6, 0.9], specular=[s, s, s])
    return b.object(mesh="cube", material="m", shading="gouraud").build()


def _custom(folder: Path, shade: str):
    b = SceneBuilder(folder).output(width=48, height=48)
    b.camera(projection="perspective", eye=[0, 0, 4], target=[0, 0, 0], fov_y=40, near=0.5, far=10)
    b.light(type="directional", direction=[-1, -1, -1])
    return b.object(mesh="torus", subdivisions=8, fragment="shade.frag").build(defines={"SHADE": shade})


FRAGMENT = """
#ifndef SHADE
#define SHADE 0.5
#endif
void main() {
    vec3 n = normalize(world_normal);
    out_color = vec4(vec3(SHADE) * max(dot(n, frame.light_vector[0].xyz), 0.0), 1.0);
}
"""


def rss_mib() -> float:
    with open("/proc/self/statm") as fh:
        pages = int(fh.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def phase(name: str, renders: int, warmup: int) -> dict:
    from renderer.api import Session
    from renderer.vulkan import pipelines

    specular, variants = PHASES[name]
    if name == "unbounded":
        pipelines.MAX_PIPELINES = pipelines.MAX_MODULES = 1 << 30
    s = 0.5 if specular else 0.0
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "shade.frag").write_text(FRAGMENT)
        fixed = [_sphere(folder, s, "phong"), _sphere(folder, s, "blinn")] + [_cube(folder, s, n) for n in (1, 2, 3)]
        custom = [_custom(folder, f"{v / variants:.3f}") for v in range(variants)]
        samples = []
        t0 = time.perf_counter()
        with Session("vulkan") as session:
            for i in range(renders):
                # Alternate: a fixed scene, then the next custom variant.
                scene = fixed[(i // 2) % len(fixed)] if i % 2 == 0 else custom[(i // 2) % variants]
                session.render(scene)
                if i + 1 == warmup or i + 1 == renders or (i + 1) % 100 == 0:
                    samples.append((i + 1, rss_mib()))
            cache = session._vulkan.pipelines
            pipelines, evicted, built = len(cache), cache.evicted, cache.built
        seconds = time.perf_counter() - t0
    at_warmup = next(r for n, r in samples if n == warmup)
    return {"phase": name, "variants": variants, "specular": specular, "renders": renders, "warmup": warmup,
            "rss_at_warmup_mib": at_warmup,
            "rss_end_mib": samples[-1][1], "growth_after_warmup_mib": samples[-1][1] - at_warmup,
            "samples": samples, "pipelines_held": pipelines, "pipelines_built": built,
            "pipelines_evicted": evicted, "seconds": seconds}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--renders", type=int, default=1000)
    parser.add_argument("--warmup", type=int, default=300, help="renders before the baseline RSS sample "
                        "(every variant seen once: 2 x 100 custom variants)")
    parser.add_argument("--phase", choices=tuple(PHASES), help="run one phase here (internal)")
    parser.add_argument("--unbounded", action="store_true", help="also run churn without the cache bound")
    args = parser.parse_args(argv)
    if args.phase:
        print(json.dumps(phase(args.phase, args.renders, args.warmup)))
        return 0
    from renderer.environment import environment

    env = environment()
    print(f"soak: {args.renders} renders per phase, warm-up {args.warmup}; {env['driver_info']}, "
          f"LP_NUM_THREADS={os.environ.get('LP_NUM_THREADS', env['lp_num_threads'])}")
    for name in ("plain", "specular", "churn") + (("unbounded",) if args.unbounded else ()):
        proc = subprocess.run([sys.executable, __file__, "--phase", name, "--renders", str(args.renders),
                               "--warmup", str(args.warmup)], capture_output=True, text=True)
        if proc.returncode != 0:
            print(f"{name}: failed\n{proc.stderr}")
            return 1
        r = json.loads(proc.stdout.strip().splitlines()[-1])
        label = {"plain": "no specular", "specular": "with specular", "churn": "churn",
                 "unbounded": "unbounded"}[name] + f", {r['variants']} -D"
        trace = ", ".join(f"{n}: {m:.1f}" for n, m in r["samples"])
        print(f"{label:22s} RSS {r['rss_at_warmup_mib']:.1f} MiB after warm-up -> {r['rss_end_mib']:.1f} MiB "
              f"after {r['renders']}: growth {r['growth_after_warmup_mib']:+.1f} MiB (goal < 5 MB); "
              f"pipelines built {r['pipelines_built']}, evicted {r['pipelines_evicted']}, held "
              f"{r['pipelines_held']}; {r['seconds']:.1f} s")
        print(f"{'':22s} RSS by render (MiB): {trace}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
