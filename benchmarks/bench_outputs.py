"""Benchmark of the render outputs (renderer/outputs.py): what each costs a render; prints figures, asserts nothing.

For the 100k-triangle Phong sphere at 1024x1024, through one warm `Session` and a prepared scene (no loading,
no geometry preparation in the loop), the median wall time of `render` with: color only; outputs "depth";
"object_id"; "normal"; all four; and, for scale, the capture frame `renderer compare` renders (which would
give the same values with every stage's attachments and the vertex records).

Run: .venv/bin/python benchmarks/bench_outputs.py [--repeat N] [--size PIXELS]
"""

from __future__ import annotations

import argparse
import statistics
import time

import renderer
from renderer.bench.cases import sphere_scene

CASES = (("color only", None), ("depth", ("color", "depth")), ("object_id", ("color", "object_id")),
         ("normal", ("color", "normal")), ("all four", ("color", "depth", "normal", "object_id")))


def median_ms(run, repeat: int) -> float:
    run()  # pipelines built, caches warm
    samples = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        run()
        samples.append(time.perf_counter() - t0)
    return statistics.median(samples) * 1e3


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=9)
    parser.add_argument("--size", type=int, default=1024)
    args = parser.parse_args()
    prepared = renderer.prepare(sphere_scene(size=args.size))
    print(f"sphere, {sum(o.source.mesh.triangle_count for o in prepared.objects):,} triangles, "
          f"{args.size}x{args.size}, median of {args.repeat}")
    with renderer.Session() as session:
        base = None
        for label, outputs in CASES:
            ms = median_ms(lambda outputs=outputs: session.render(prepared, outputs=outputs), args.repeat)
            base = base or ms
            print(f"  {label:<12} {ms:8.1f} ms  {ms / base:5.2f}x")
        vulkan = session._open_vulkan()

        def capture():
            frame = vulkan.prepare(prepared, capture=True)
            try:
                frame.submit()
                frame.read_captures()
            finally:
                frame.destroy()

        ms = median_ms(capture, args.repeat)
        print(f"  {'capture':<12} {ms:8.1f} ms  {ms / base:5.2f}x  (renderer compare's frame)")


if __name__ == "__main__":
    main()
