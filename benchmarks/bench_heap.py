"""Benchmark of the heap policy (renderer/vulkan/heap.py): prints figures, asserts nothing.

The 100k-triangle Phong sphere at 1024x1024, one recorded frame resubmitted, in fresh processes that
alternate RENDERER_MALLOPT=0 (glibc's defaults) and 1 (freed memory kept mapped, the default), drawn whole
(as a custom shader's draw is: backend.FLUSH_PRIMITIVES = 0) and in pieces (the built-in shaders' default).
Each process prints its median wall time per frame, CPU time per frame (all threads) and minor page faults
per frame; the summary gives the medians per policy and the ratios kept/default. Fresh processes, because
glibc's sliding mmap threshold makes the default's cost depend on what the process did before.

Run: .venv/bin/python benchmarks/bench_heap.py [--rounds N] [--frames K]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

CHILD = """
import json, resource, statistics, sys, time
from renderer.bench.cases import sphere_scene
from renderer.vulkan import VulkanRenderer, backend
frames = int(sys.argv[1])
if sys.argv[2] == "whole":
    backend.FLUSH_PRIMITIVES = 0
with VulkanRenderer() as r:
    frame = r.prepare(sphere_scene())
    image = None
    for _ in range(3):
        image = frame.submit(out=image).image
    walls, cpus = [], []
    faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(frames):
        w, c = time.perf_counter(), time.process_time()
        image = frame.submit(out=image).image
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    faults = (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - faults) / frames
    frame.destroy()
    print(json.dumps({"policy": r.ctx.heap["policy"], "wall_ms": statistics.median(walls) * 1e3,
                      "cpu_ms": statistics.median(cpus) * 1e3, "faults": faults}))
"""


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=6)
    parser.add_argument("--frames", type=int, default=15)
    args = parser.parse_args()
    env = dict(os.environ)
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    results = {(draw, policy): [] for draw in ("whole", "pieces") for policy in ("0", "1")}
    print(f"load average at start {os.getloadavg()[0]:.2f}")
    for rnd in range(args.rounds):
        order = list(results) if rnd % 2 == 0 else list(reversed(results))
        for draw, policy in order:
            out = subprocess.run([sys.executable, "-c", CHILD, str(args.frames), draw],
                                 env=dict(env, RENDERER_MALLOPT=policy), capture_output=True, text=True,
                                 check=True).stdout
            row = json.loads(out.strip().splitlines()[-1])
            results[draw, policy].append(row)
            print(f"round {rnd} {draw:6s} RENDERER_MALLOPT={policy} ({row['policy']}): wall {row['wall_ms']:.1f} "
                  f"ms, CPU {row['cpu_ms']:.1f} ms, page faults {row['faults']:.0f} per frame")
    print(f"load average at end {os.getloadavg()[0]:.2f}")
    summary = {}
    for (draw, policy), rows in results.items():
        s = summary[draw, policy] = {k: statistics.median(r[k] for r in rows) for k in ("wall_ms", "cpu_ms", "faults")}
        print(f"{draw:6s} RENDERER_MALLOPT={policy}: median wall {s['wall_ms']:.1f} ms, CPU {s['cpu_ms']:.1f} ms, "
              f"page faults {s['faults']:.0f} per frame")
    for draw in ("whole", "pieces"):
        kept, default = summary[draw, "1"], summary[draw, "0"]
        print(f"{draw:6s} kept/default: wall {kept['wall_ms'] / default['wall_ms']:.3f}, "
              f"CPU {kept['cpu_ms'] / default['cpu_ms']:.3f}")
    whole, pieces = summary["whole", "1"], summary["pieces", "1"]
    print(f"pieces/whole (kept): wall {pieces['wall_ms'] / whole['wall_ms']:.3f}, "
          f"CPU {pieces['cpu_ms'] / whole['cpu_ms']:.3f}")


if __name__ == "__main__":
    main()
