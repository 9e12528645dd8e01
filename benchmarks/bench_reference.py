"""Benchmark: the numpy reference against lavapipe on the same scenes, in one run (figures, not a test).

    PYTHONPATH=. .venv/bin/python benchmarks/bench_reference.py [--quick]

Both sides render the same PreparedScene (the scene model's geometry is made once, as a sequence or
`renderer.prepare` does), so each time is that executor's whole per-render work: Vulkan prepares and
records a frame, submits it and reads the image back (pipelines warmed first); the reference runs every
stage. Prints the load average before and after, each backend's wall time (Vulkan: the fastest of 3
renders; the reference: the fastest of 2 after a first, cold one, printed too), their ratio, and the
reference's peak Python heap and process max RSS. The peak heap comes from a separate, traced render:
tracemalloc charges every allocation (numpy's included) a traceback, which slowed the timed render by up
to ~2x on many-tile scenes and is no cost of the reference's own. The reference's threads:
RENDERER_REFERENCE_THREADS (default: the CPUs, at most 8).
"""

from __future__ import annotations

import os
import resource
import sys
import time
import tracemalloc

import reference
from reference.pipeline import threads
from renderer.scene.builder import SceneBuilder
from renderer.scene.prepared import as_prepared
from renderer.vulkan import VulkanRenderer


def sphere(w: int, sub: int):
    """A Phong sphere of 4 sub^2 - 4 sub triangles at w x w."""
    b = SceneBuilder().output(width=w, height=w)
    b.camera(projection="perspective", eye=[0.0, 0.0, 3.0], target=[0.0, 0.0, 0.0], fov_y=45.0, near=0.1, far=10.0)
    b.light(type="point", position=[2.0, 2.0, 3.0])
    b.material(name="m", ambient=[0.05, 0.05, 0.05], diffuse=[0.7, 0.4, 0.3], specular=[0.5, 0.5, 0.5],
               shininess=32.0)
    return b.object(mesh="sphere", subdivisions=sub, shading="phong", material="m").build()


def big(w: int):
    """Three large screen-space triangles covering the w x w image, overlapping in depth."""
    b = SceneBuilder().output(width=w, height=w).camera(projection="screen")
    w = float(w)
    b.object(vertices=[[0.0, 0.0, 0.5], [w, 0.0, 0.5], [0.0, w, 0.5],
                       [w, w, 0.4], [w, 0.0, 0.4], [0.0, w, 0.4],
                       [10.0, 10.0, 0.3], [w, 100.0, 0.3], [100.0, w, 0.3]],
             colors=[[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [0, 1, 1], [1, 0, 1], [1, 1, 1], [0, 0, 0],
                     [0.5, 0.5, 0.5]])
    return b.build()


def _time_ref(scene):
    """(cold, warm, peak heap): the first render, then the faster of two more (as the Vulkan side is timed
    warm), and a separate traced render for the heap."""
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        reference.render(scene)
        times.append(time.perf_counter() - t0)
    tracemalloc.start()  # a separate render: tracing must not slow the timed ones
    reference.render(scene)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return times[0], sorted(times[1:])[0], peak


def _time_vk(r, scene):
    r.render(scene)  # warm: pipelines and SPIR-V cached
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        r.render(scene)
        times.append(time.perf_counter() - t0)
    return min(times)


def row(r, name, scene, triangles):
    scene = as_prepared(scene)
    vk = _time_vk(r, scene)
    cold, ref, peak = _time_ref(scene)
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"{name:34s} tris={triangles:7d} ref={ref:8.3f}s (cold {cold:.3f}s) vk={vk:7.3f}s "
          f"ratio={ref / vk:6.1f}x "
          f"ref_peak_heap={peak / 2**20:7.1f}MiB max_rss={rss:7.0f}MiB", flush=True)


def main():
    quick = "--quick" in sys.argv
    with VulkanRenderer() as r:
        print(f"device: {r.ctx.properties.deviceName}; reference threads: {threads()}; "
              f"load average {os.getloadavg()[0]:.2f}")
        sub = 40 if quick else 158
        s = sphere(256 if quick else 1024, sub)
        row(r, f"phong sphere sub={sub}", s, s.objects[0].mesh.triangle_count)
        w = 1024 if quick else 4096
        row(r, f"3 large triangles {w}x{w}", big(w), 3)
        print("-- growth with triangle count (phong sphere, 512x512)")
        for sub in (20, 40, 80, 158):
            s = sphere(512, sub)
            row(r, f"  sub={sub}", s, s.objects[0].mesh.triangle_count)
        print("-- growth with pixel count (phong sphere sub=40)")
        for w in (256, 512, 1024, 2048):
            s = sphere(w, 40)
            row(r, f"  {w}x{w}", s, s.objects[0].mesh.triangle_count)
        print(f"load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
