"""Texture images of the scene model: a PNG file or a built-in procedural pattern -> RGBA8 texels.

Takes the values of a [[textures]] entry; hands on the (H, W, 4) uint8 array a `Texture` holds, row 0
first (the row texture coordinate v = 0 reaches). Both executors sample these very bytes: the Vulkan
side uploads them, the reference (reference/sample.py) indexes them. Grey and grey-alpha PNGs widen
to RGBA as (g, g, g, a); palette PNGs are expanded; a missing alpha is 255.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import files

PROCEDURALS = ("checker",)
MAX_TEXTURE_SIZE = 8192  # per side: lavapipe's maxImageDimension2D is 16384, but 8192^2 RGBA8 is 256 MiB already


class TextureFileError(Exception):
    """A texture file could not be read; the loader adds the scene's file, line and key."""


def unorm8(color) -> np.ndarray:
    """A 0-1 color (3 or 4 numbers) as RGBA8: round(c * 255) (alpha 255 when omitted)."""
    c = np.clip(np.asarray(color, dtype=np.float64), 0.0, 1.0)
    if len(c) == 3:
        c = np.append(c, 1.0)
    return np.rint(c * 255.0).astype(np.uint8)


def checker(width: int, height: int, squares: int, color_a, color_b) -> np.ndarray:
    """`squares` x `squares` cells over width x height texels; color_a at the first (top-left) cell. A cell
    edge falls between texels at round(k * size / squares), so cells differ by at most one texel."""
    xs = (np.arange(width) * squares) // width
    ys = (np.arange(height) * squares) // height
    odd = (ys[:, None] + xs[None, :]) % 2 == 1
    return np.where(odd[..., None], unorm8(color_b), unorm8(color_a)).astype(np.uint8)


def read_png(path: Path) -> np.ndarray:
    """An 8-bit PNG (grey, grey + alpha, RGB, RGBA or palette) as (H, W, 4) uint8."""
    reason = files.problem(path, "texture")
    if reason is not None:
        raise TextureFileError(f"texture file not found: {path}" if reason == "file not found" else
                               f"texture {path}: {reason}")
    from PIL import Image  # noqa: PLC0415 - only scenes with texture files need it

    try:
        with Image.open(path) as image:
            if image.format != "PNG":
                raise TextureFileError(f"texture {path} is {image.format or 'not an image'}, not a PNG")
            if image.mode not in ("L", "LA", "RGB", "RGBA", "P", "PA", "1"):
                raise TextureFileError(f"texture {path} has {image.mode} pixels; textures take 8-bit PNGs "
                                       "(grey, grey + alpha, RGB, RGBA or palette)")
            width, height = image.size
            if max(width, height) > MAX_TEXTURE_SIZE:
                raise TextureFileError(f"texture {path} is {width}x{height}, over {MAX_TEXTURE_SIZE} texels a side")
            texels = np.asarray(image.convert("RGBA"), dtype=np.uint8)
    except TextureFileError:
        raise
    except Exception as exc:  # Pillow raises many kinds; each means "unreadable"
        raise TextureFileError(f"cannot read texture {path}: {exc}") from None
    return np.ascontiguousarray(texels)
