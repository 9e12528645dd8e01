"""Benchmark of `renderer batch`: prints figures, asserts nothing.

48 small jobs (four demo scenes at 128x96, each swept over 12 shininess values) rendered
two ways, side by side in one run, both with the SPIR-V cache warm:
  a. 48 `renderer render SCENE --set K=V ...` invocations, one after the other;
  b. one `renderer batch SPEC -o OUTDIR` (a LocalCluster, --workers as given, default the cores),
     its cluster start-up included.
Every batch PNG is checked pixel for pixel against its `renderer render` twin before the
times are believed. Goal: b / a <= 0.35.

Run: .venv/bin/python benchmarks/bench_batch.py [--workers N]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parent.parent
RENDERER = str(ROOT / ".venv" / "bin" / "renderer")
SCENES = ["teapot.toml", "shading_models.toml", "point_lights.toml", "cubes_perspective.toml"]
SHININESS = [2.0 * (i + 1) for i in range(12)]


def spec_text() -> str:
    jobs = []
    for scene in SCENES:
        jobs.append(f'[[jobs]]\nscene = "{ROOT / "scenes" / scene}"\n'
                    f'set = {{ "output.width" = 128, "output.height" = 96 }}\n'
                    f'sweep = {{ "materials.0.shininess" = {SHININESS} }}\n')
    return "\n".join(jobs)


def render_args(record: dict, png: Path) -> list[str]:
    args = [RENDERER, "render", record["scene"], "-o", str(png)]
    for key, value in record["set"].items():
        args += ["--set", f"{key}={json.dumps(value)}"]
    return args


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=None, help="local cluster size (default: the cores)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        spec = tmp / "spec.toml"
        spec.write_text(spec_text())
        batch_cmd = [RENDERER, "batch", str(spec), "-o", str(tmp / "out")]
        if args.workers:
            batch_cmd += ["--workers", str(args.workers)]
        subprocess.run(batch_cmd, check=True, capture_output=True)  # warms the SPIR-V cache for both
        records = json.loads((tmp / "out" / "batch.json").read_text())["jobs"]
        assert len(records) == 48 and all(r["status"] == "ok" for r in records)

        t0 = time.perf_counter()
        for record in records:
            subprocess.run(render_args(record, tmp / f"single_{record['id']}.png"), check=True)
        sequential = time.perf_counter() - t0

        t0 = time.perf_counter()
        subprocess.run(batch_cmd, check=True, capture_output=True)
        batched = time.perf_counter() - t0
        summary = json.loads((tmp / "out" / "batch.json").read_text())["summary"]

        for record in records:
            a = np.asarray(Image.open(tmp / f"single_{record['id']}.png"))
            b = np.asarray(Image.open(tmp / "out" / record["output"]))
            if not np.array_equal(a, b):
                raise SystemExit(f"{record['id']}: the batch image differs from renderer render's; no timing")
    workers = args.workers or os.cpu_count()
    print(f"48 jobs (4 scenes x 12 shininess, 128x96), {os.cpu_count()} cores, local cluster of {workers} workers, "
          f"LP_NUM_THREADS={os.environ.get('LP_NUM_THREADS', 'auto')}; images identical")
    print(f"  48 x renderer render : {sequential:6.2f} s  ({sequential / 48 * 1e3:.0f} ms per job)")
    print(f"  renderer batch       : {batched:6.2f} s  (batch.json: {summary['seconds']:.2f} s, "
          f"{summary.get('jobs_per_second', 0):.1f} jobs/s)")
    print(f"  ratio batch / renders: {batched / sequential:.3f}x  (goal <= 0.35x)")


if __name__ == "__main__":
    main()
