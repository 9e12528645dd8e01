"""The README's contact sheet: every scene of scenes/ rendered as ./scripts/demo.sh renders it, each scaled
into one cell of a grid with its name beneath, written to docs/demo-scenes.png.

    .venv/bin/python scripts/contact_sheet.py [--columns 5] [-o docs/demo-scenes.png]
"""

from __future__ import annotations

import argparse
import io
import math
import sys
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

import renderer
from renderer.atomic import write_bytes_atomic

ROOT = Path(__file__).resolve().parent.parent
CELL, LABEL, BACKGROUND = (192, 160), 18, (24, 24, 28)


def sheet(paths: list[Path], columns: int) -> Image.Image:
    rows = math.ceil(len(paths) / columns)
    width, height = CELL[0], CELL[1] + LABEL
    out = Image.new("RGB", (columns * width, rows * height), BACKGROUND)
    draw = ImageDraw.Draw(out)
    for i, path in enumerate(paths):
        pixels = renderer.render(path)
        image = Image.fromarray(np.ascontiguousarray(pixels[..., :3]))
        image.thumbnail((CELL[0] - 8, CELL[1] - 8), Image.Resampling.LANCZOS)
        x, y = (i % columns) * width, (i // columns) * height
        out.paste(image, (x + (CELL[0] - image.width) // 2, y + (CELL[1] - image.height) // 2))
        draw.text((x + 6, y + CELL[1] + 2), path.stem, fill=(220, 220, 220))
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--columns", type=int, default=5)
    parser.add_argument("-o", "--output", type=Path, default=ROOT / "docs" / "demo-scenes.png")
    args = parser.parse_args(argv)
    paths = sorted((ROOT / "scenes").glob("*.toml"))
    image = sheet(paths, args.columns)
    buffer = io.BytesIO()
    image.save(buffer, format="PNG", optimize=True)
    write_bytes_atomic(args.output, buffer.getvalue())
    print(f"{args.output}: {len(paths)} scenes, {image.width}x{image.height}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
