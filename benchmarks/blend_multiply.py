"""The blend multiply probe: lavapipe's 8-bit blend measured over every (value, alpha) pair. Prints figures,
asserts nothing.

Renders tests/blendsweep.py's 256 x 256 sweep (red = column, alpha = row, as UNORM8) on the driver, over
several backgrounds, in both blend modes, and prints for each how many stored channels differ from the
reference's blend (reference/blend.py) with each of the two multiply roundings: (t + (t >> 8) + 128) >> 8
("mesa-22.3 rounding") and round(t / 255) ("exact"); then, over black, the (value, alpha) pairs where the
measured product M(value, alpha) is not round(value * alpha / 255). docs/transparency.md quotes the result.

Run: .venv/bin/python benchmarks/blend_multiply.py [--driver mesa-25.0]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

BACKGROUNDS = ((0, 0, 0, 1), (128 / 255, 64 / 255, 1, 1), (1, 1, 1, 1), (0.2, 0.9, 0.5, 0.3))


def main(argv=None) -> int:
    import blendsweep

    from renderer import api

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--driver", default=None, help="a lavapipe name (renderer info lists them)")
    args = parser.parse_args(argv)
    with api.Session(driver=args.driver) as session:
        first = True
        for background in BACKGROUNDS:
            for mode in ("alpha", "add"):
                image = session.render(blendsweep.scene(background, mode))
                if first:
                    info = session._vulkan.ctx.device_info()
                    print(f"driver: {info.get('driver_name')} {info.get('driver_info')}")
                    first = False
                stored = blendsweep.levels(background)
                off = {exact: int((image != blendsweep.expected(stored, mode, exact)).sum()) for exact in (False, True)}
                print(f"background {stored.tolist()} {mode:5}: channels differing from the reference with "
                      f"mesa-22.3 rounding {off[False]:6}, with exact rounding {off[True]:6} "
                      f"(of {image.size})")
        image = session.render(blendsweep.scene((0, 0, 0, 1), "alpha"))
    product = image[..., 0].astype(np.int64).T  # [value, alpha]: red over black is M(value, alpha)
    t = np.arange(256)[:, None] * np.arange(256)[None, :]
    pairs = np.argwhere(product != (2 * t + 255) // 510)  # round(t / 255): t / 255 is never a half
    below = int((product < (2 * t + 255) // 510).sum())
    print(f"M(value, alpha) != round(value * alpha / 255) for {len(pairs)} of 65536 pairs ({below} one below): "
          + ", ".join(f"({a}, {b})" for a, b in pairs.tolist()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
