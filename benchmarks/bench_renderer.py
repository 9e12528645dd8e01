"""Benchmark of the Vulkan renderer: prints figures, asserts nothing.

1. Whole-process `renderer render` of a small scene, shader cache warm (goal: < 0.5 s).
2. The 100k-triangle Phong sphere at 1024x1024: per-frame wall time of a recorded, resubmitted
   frame against lavapipe's own device timestamps, side by side in one run (goal: wall <= 1.1x device).
3. Set-up cost split: import, instance, device, pipeline (SPIR-V warm and cold), first draw.

Run: .venv/bin/python benchmarks/bench_renderer.py [--repeat N]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from renderer.bench.cases import SMALL_SCENE_FILE, sphere_scene

ROOT = Path(__file__).resolve().parent.parent

# The same scenes as the peer harness: its small start-up scene (a file) and the 100k-triangle Phong sphere.
SMALL = SMALL_SCENE_FILE


def median_ms(samples):
    return statistics.median(samples) * 1e3


def whole_process(repeat: int) -> list[float]:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "small.png"
        cmd = [str(ROOT / ".venv" / "bin" / "renderer"), "render", str(SMALL), "-o", str(out)]
        subprocess.run(cmd, check=True)  # warms the SPIR-V cache
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True)
            times.append(time.perf_counter() - t0)
        return times


def import_cost(repeat: int) -> tuple[float, float]:
    code = "import time; t=time.perf_counter(); import {m}; print(time.perf_counter()-t)"
    out = {}
    for module in ("numpy", "renderer.vulkan"):
        samples = [float(subprocess.run([sys.executable, "-c", code.format(m=module)], capture_output=True,
                                        text=True, check=True).stdout) for _ in range(repeat)]
        out[module] = statistics.median(samples) * 1e3
    return out["numpy"], out["renderer.vulkan"]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--frames", type=int, default=15)
    args = parser.parse_args()
    from renderer.vulkan import VulkanRenderer

    print(f"# renderer benchmark, {time.strftime('%Y-%m-%d')}, {os.cpu_count()} cores, "
          f"LP_NUM_THREADS={os.environ.get('LP_NUM_THREADS', 'auto')}")
    times = whole_process(args.repeat)
    print(f"whole-process render, small scene, warm cache: median {median_ms(times):.0f} ms "
          f"(min {min(times) * 1e3:.0f}, max {max(times) * 1e3:.0f}; goal < 500 ms)")

    numpy_ms, vulkan_ms = import_cost(args.repeat)
    with tempfile.TemporaryDirectory() as cold_cache:
        os.environ["RENDERER_CACHE_DIR"] = cold_cache
        renderer = VulkanRenderer()
        scene = sphere_scene(subdivisions=158, size=1024, lights=1)
        frame = renderer.prepare(scene, timestamps=True)
        cold_pipeline_ms = frame.pipeline_ms
        first = frame.submit()
        walls, devices = [], []
        for _ in range(args.frames):
            t0 = time.perf_counter()
            result = frame.submit()
            walls.append(time.perf_counter() - t0)
            devices.append(result.stats["device_ms"] / 1e3)
        frame.destroy()
        renderer.close()
        # Warm cache: a new renderer, same SPIR-V on disk.
        renderer = VulkanRenderer()
        warm = renderer.prepare(scene)
        warm_pipeline_ms = warm.pipeline_ms
        warm.destroy()
        timings = renderer.ctx.timings
        renderer.close()
        del os.environ["RENDERER_CACHE_DIR"]

    print(f"100k-triangle Phong sphere ({first.stats['triangles']} triangles) at 1024x1024, "
          f"{args.frames} resubmitted frames:")
    wall, device = median_ms(walls), median_ms(devices)
    print(f"  wall per frame (submit + wait + readback) median {wall:.1f} ms; device timestamps median "
          f"{device:.1f} ms; ratio wall/device {wall / device:.3f} (goal <= 1.10)")
    print("set-up cost split:")
    print(f"  import numpy {numpy_ms:.0f} ms; import renderer.vulkan (numpy + binding + scene model) "
          f"{vulkan_ms:.0f} ms")
    print(f"  instance {timings['instance_ms']:.1f} ms; device + command pool {timings['device_ms']:.1f} ms")
    print(f"  pipeline: cold SPIR-V cache {cold_pipeline_ms:.0f} ms (two glslangValidator runs), "
          f"warm {warm_pipeline_ms:.1f} ms")
    print(f"  frame preparation (buffers, targets, recording) {first.stats['prepare_ms'] - cold_pipeline_ms:.1f}"
          f" ms; first draw {first.stats['submit_ms']:.1f} ms (LLVM compiles shaders at first draw) "
          f"vs {wall:.1f} ms steady")


if __name__ == "__main__":
    main()
