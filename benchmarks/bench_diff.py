"""Benchmark: `renderer diff` against ImageMagick's `compare -metric AE` on 4096x4096 RGBA8 pairs (figures only).

    PYTHONPATH=. .venv/bin/python benchmarks/bench_diff.py [--size N] [--repeat R] [--keep DIR]

Needs ImageMagick (`apt-get install imagemagick`). Three pairs, written as PNG first: the teapot scene
rendered by lavapipe at N x N and again with the field of view nudged by 0.1 degree (a real golden and a
real regression: flat background, shaded surfaces, moved silhouettes), the same over a transparent
background (`alpha`: translucent edges, compared premultiplied; ImageMagick's counts are not comparable
there), and a synthetic pair of gradients and sine waves with 20,000 scattered changed pixels (much
harder to decode). Each tool runs as its own
process, R times alternating with the other; the best wall time and the peak resident memory (the
child's ru_maxrss, from wait4; the pairs are made in another process so that this one is small when it
forks: a child's ru_maxrss starts from its parent's resident size) are printed side by side, with the
ratio against ImageMagick and the goals (<= 1.5x its time, <= 1 GB), for `renderer diff` as it is and with
`--shift 1` (the window range test, which reads every pixel's 3x3 neighbourhood in both images, and the
net-change test, which sums tiles of every size and, where a tile's sum is beyond what a move carries,
works out the step allowance where the images differ and the aliasing allowance over the tiles the steps
do not cover). The
counts are checked too: renderer's bad pixels at threshold 0 must equal ImageMagick's AE, and its RMSE
(over RGB, both images being opaque) ImageMagick's RMSE.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
GOAL_RATIO = 1.5
GOAL_MB = 1024


def run(cmd: list[str]) -> tuple[float, float, int, str]:
    """(wall seconds, peak RSS MB, exit code, stdout+stderr) of one child process."""
    with tempfile.TemporaryFile() as out:
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT)
        # wait4 rather than Popen.wait: it hands back this child's own rusage.
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        text = out.read().decode("utf-8", "replace")
    return wall, usage.ru_maxrss / 1024.0, proc.returncode, text


def rendered_pair(size: int, folder: Path) -> tuple[Path, Path]:
    from renderer.api import render
    from renderer.output import write_png

    scene = ROOT / "scenes" / "teapot.toml"
    over = {"output.width": size, "output.height": size}
    a, b = folder / "teapot_a.png", folder / "teapot_b.png"
    write_png(a, render(scene, overrides=over))
    write_png(b, render(scene, overrides=over | {"camera.fov_y": 35.1}))
    # The same over a transparent background: translucent edges, so colour is compared premultiplied.
    clear = over | {"output.background": [0.12, 0.12, 0.14, 0.0]}
    write_png(folder / "alpha_a.png", render(scene, overrides=clear))
    write_png(folder / "alpha_b.png", render(scene, overrides=clear | {"camera.fov_y": 35.1}))
    return a, b


def synthetic_pair(size: int, folder: Path) -> tuple[Path, Path]:
    import numpy as np
    from PIL import Image

    y, x = np.mgrid[0:size, 0:size].astype(np.float32) / size
    a = np.empty((size, size, 4), np.uint8)
    a[..., 0] = x * 255
    a[..., 1] = y * 255
    a[..., 2] = (np.sin(x * 40) * np.cos(y * 30) * 0.5 + 0.5) * 255
    a[..., 3] = 255
    b = a.copy()
    rng = np.random.default_rng(1)
    ys, xs = rng.integers(0, size, 20000), rng.integers(0, size, 20000)
    b[ys, xs, 1] = (b[ys, xs, 1].astype(int) + rng.integers(1, 40, 20000)) % 256
    pa, pb = folder / "synthetic_a.png", folder / "synthetic_b.png"
    Image.fromarray(a).save(pa)
    Image.fromarray(b).save(pb)
    return pa, pb


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=4096)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--keep", metavar="DIR", help="keep the PNG pairs in DIR")
    ap.add_argument("--make", metavar="DIR", help=argparse.SUPPRESS)  # internal: write the pairs into DIR
    args = ap.parse_args()
    if args.make:
        rendered_pair(args.size, Path(args.make))
        synthetic_pair(args.size, Path(args.make))
        return 0
    magick = shutil.which("compare")
    if magick is None:
        print("ImageMagick's compare is not installed (apt-get install imagemagick)", file=sys.stderr)
        return 2
    version = subprocess.run([magick, "-version"], capture_output=True, text=True).stdout.splitlines()[0]
    folder = Path(args.keep or tempfile.mkdtemp(prefix="bench_diff_"))
    folder.mkdir(parents=True, exist_ok=True)
    env_python = [sys.executable, "-m", "renderer", "diff"]
    print(f"{args.size}x{args.size} RGBA8 pairs; {version}; best of {args.repeat}, peak RSS per process")
    print(f"{'pair':<10} {'tool':<12} {'time s':>7} {'peak MB':>8} {'time/IM':>8}  counts")
    failed = False
    try:
        subprocess.run([sys.executable, __file__, "--make", str(folder), "--size", str(args.size)], check=True)
        for label in ("teapot", "alpha", "synthetic"):
            a, b = folder / f"{label}_a.png", folder / f"{label}_b.png"
            report = folder / f"{label}.json"
            ours, shifted, theirs = [], [], []
            for _ in range(args.repeat):
                ours.append(run([*env_python, str(a), str(b), "-q", "--json", str(report)]))
                shifted.append(run([*env_python, str(a), str(b), "-q", "--shift", "1"]))
                theirs.append(run([magick, "-precision", "12", "-metric", "AE", str(a), str(b), "null:"]))
            data = json.loads(report.read_text())
            rmse_out = run([magick, "-precision", "12", "-metric", "RMSE", str(a), str(b), "null:"])[3]
            im_rmse = float(rmse_out.split("(")[1].split(")")[0]) * 255
            im_ae = int(float(theirs[0][3].split()[0]))
            t_ours, t_im = min(r[0] for r in ours), min(r[0] for r in theirs)
            m_ours, m_im = max(r[1] for r in ours), max(r[1] for r in theirs)
            same = data["bad_pixels"] == im_ae and abs(data["rmse"] - im_rmse) <= 1e-4 * max(im_rmse, 1)
            if label == "alpha":  # premultiplied against ImageMagick's own alpha handling: times only
                same = True
            print(f"{label:<10} {'renderer':<12} {t_ours:7.2f} {m_ours:8.0f} {t_ours / t_im:7.2f}x  "
                  f"bad {data['bad_pixels']}, rmse {data['rmse']:.4f} ({data['compared_channels']})")
            print(f"{'':<10} {'ImageMagick':<12} {t_im:7.2f} {m_im:8.0f} {1:7.2f}x  "
                  f"AE {im_ae}, rmse {im_rmse:.4f}  "
                  f"{'(not compared)' if label == 'alpha' else '(agree)' if same else '(DISAGREE)'}")
            t_shift, m_shift = min(r[0] for r in shifted), max(r[1] for r in shifted)
            print(f"{'':<10} {'--shift 1':<12} {t_shift:7.2f} {m_shift:8.0f} {t_shift / t_im:7.2f}x")
            ok = max(t_ours, t_shift) <= GOAL_RATIO * t_im and max(m_ours, m_shift) <= GOAL_MB
            failed |= not (ok and same)
            print(f"{'':<10} goal <= {GOAL_RATIO}x and <= {GOAL_MB} MB: {'met' if ok else 'NOT met'}")
    finally:
        if not args.keep:
            shutil.rmtree(folder, ignore_errors=True)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
