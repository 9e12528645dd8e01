"""`renderer diff --shift 1` over random smooth scenes: how often a sub-pixel camera move passes, and a
small material change fails.

Takes a time budget (seconds) and draws fresh seeds until it is spent (one at least); each seed gives
two scenes of tests/test_imagediff_motion.py's generator (one to three smooth-shaded spheres, one directional light,
160x120, 1 or 4 samples), each rendered on lavapipe at its camera and at the camera moved by 0.15 to 0.45
px in a random direction, and its first sphere's diffuse made 4% darker, in the scene and with the sphere
alone in view. Hands on (prints, as JSON) per sample count: the moves judged and passed, the pixels left
bad on silhouettes (a background pixel within one of them in either image), on the image's border and
inside, the moves the net-change test flags; and the material change judged and passed, crowded and
alone, clear of the border and cut by it (within 2 px of it). Asserts nothing; its figures take minutes
(CI runs it on one seed only, to check its counts).

Run: .venv/bin/python benchmarks/diff_motion.py [SECONDS]
"""

from __future__ import annotations

import collections
import json
import math
import random
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from test_imagediff_motion import cut_by_border, moved_camera, smooth_scene  # noqa: E402

from renderer.imagediff import bands, netchange, shift  # noqa: E402
from renderer.imagediff.compare import DiffOptions, compare  # noqa: E402
from renderer.imagediff.io import image_from_array  # noqa: E402
from renderer.scene import load_scene  # noqa: E402
from renderer.vulkan import VulkanRenderer  # noqa: E402

BACKGROUND = np.array([13, 13, 20])  # the generator's background, 8-bit


def _near_background(*images: np.ndarray) -> np.ndarray:
    """Pixels with a background pixel within one of them (the range test's 3x3 window), in any of the images."""
    background = [np.abs(im[..., :3].astype(int) - BACKGROUND).max(axis=2) <= 3 for im in images]
    return np.logical_or.reduce([shift._window(bg, 1, np.maximum) for bg in background])


def main() -> int:
    budget = float(sys.argv[1]) if len(sys.argv) > 1 else 300.0
    vk = VulkanRenderer()
    counts = collections.Counter()
    start = time.monotonic()
    try:
        with tempfile.TemporaryDirectory() as folder:
            while True:  # one seed at least, then seeds until the budget is spent
                rng = random.Random(random.SystemRandom().randrange(2**32))
                for _ in range(2):  # two scenes per seed, as the test draws them
                    text, camera = smooth_scene(rng)
                    path, alone = Path(folder) / "scene.toml", Path(folder) / "alone.toml"
                    path.write_text(text)
                    alone.write_text("[[materials]]".join(text.split("[[materials]]")[:2]))

                    def render(overrides, p=path):
                        return image_from_array(np.asarray(vk.render(load_scene(p, overrides)).image))

                    samples = f"{4 if 'samples = 4' in text else 1}x"
                    base = render({})
                    moved = render(moved_camera(camera, rng.uniform(0.15, 0.45), rng.uniform(0, 2 * math.pi), 120))
                    c = bands.common(base, moved)
                    counts[f"{samples} moves"] += 1
                    counts[f"{samples} moves flagged by the net change"] += bool(
                        netchange.unexplained(base, moved, c, 1, 2.0).any())
                    if compare(base, moved, DiffOptions(threshold=2, shift=1)).equal:
                        counts[f"{samples} moves passed"] += 1
                    else:
                        bad = shift.shifted_map(base, moved, c, 1) > 2
                        edge = np.zeros_like(bad)
                        edge[[0, -1]] = edge[:, [0, -1]] = True
                        silhouette = _near_background(base.data, moved.data) & ~edge
                        counts[f"{samples} bad pixels on the border"] += int((bad & edge).sum())
                        counts[f"{samples} bad pixels on silhouettes"] += int((bad & silhouette).sum())
                        counts[f"{samples} bad pixels inside"] += int((bad & ~edge & ~silhouette).sum())
                    diffuse = [float(v) for v in text.split("diffuse = [", 1)[1].split("]", 1)[0].split(",")]
                    darker = {"materials.0.diffuse": [round(v * 0.96, 4) for v in diffuse]}
                    for kind, p in (("crowded", path), ("alone", alone)):
                        x, y = render({}, p), render(darker, p)
                        where = "cut by the border" if cut_by_border(x, y) else "clear of the border"
                        counts[f"material change, {kind}, {where}"] += 1
                        counts[f"material change, {kind}, {where}, passed"] += compare(
                            x, y, DiffOptions(threshold=2, shift=1)).equal
                if time.monotonic() - start >= budget:
                    break
    finally:
        vk.close()
    print(json.dumps(dict(sorted(counts.items())), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
