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
from ..errors import InputError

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
    edge falls before texel ceil(k * size / squares) (texel x is in cell floor(x * squares / size)), so cells differ
    by at most one texel."""
    xs = (np.arange(width) * squares) // width
    ys = (np.arange(height) * squares) // height
    odd = (ys[:, None] + xs[None, :]) % 2 == 1
    return np.where(odd[..., None], unorm8(color_b), unorm8(color_a)).astype(np.uint8)


def read_png(path: Path) -> np.ndarray:
    """A PNG (grey, grey + alpha, RGB, RGBA or palette; 1-16 bits) as (H, W, 4) uint8. A 16-bit channel v
    becomes round(v * 255 / 65535), half up (the texture images are RGBA8)."""
    reason = files.problem(path, "texture")
    if reason is not None:
        raise TextureFileError(f"texture file not found: {path}" if reason == "file not found" else
                               f"texture {path}: {reason}")
    with open(path, "rb") as f:
        head = f.read(33)
    if head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR" and head[24] == 16:
        return _read_png16(path)  # Pillow reads 16-bit RGB(A) as 8 bits by dropping the low byte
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


def _read_png16(path: Path) -> np.ndarray:
    """A 16-bit PNG through the differ's reader (pypng, every chunk's CRC checked), at 8 bits by its display
    rounding (to_uint8: rint(v * 255 / 65535), which never meets a half)."""
    from ..imagediff import io as image_io  # noqa: PLC0415 - only 16-bit texture files need it

    try:
        image = image_io.read_image(path)
    except InputError as exc:
        raise TextureFileError(f"cannot read texture {path}: {exc.message}") from None
    if max(image.width, image.height) > MAX_TEXTURE_SIZE:
        raise TextureFileError(f"texture {path} is {image.width}x{image.height}, over {MAX_TEXTURE_SIZE} texels a side")
    bytes8 = image_io.to_uint8(image)
    grey, alpha = bytes8[..., :1], np.full((image.height, image.width, 1), 255, np.uint8)
    rgba = {1: lambda: np.concatenate([grey, grey, grey, alpha], axis=2),
            2: lambda: np.concatenate([grey, grey, grey, bytes8[..., 1:2]], axis=2),
            3: lambda: np.concatenate([bytes8, alpha], axis=2), 4: lambda: bytes8}[image.channels]()
    return np.ascontiguousarray(rgba)


def _srgb_decoded() -> np.ndarray:
    """The exact sRGB curve (IEC 61966-2-1) for every byte, float64: the box filter averages light."""
    c = np.arange(256) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _srgb_encoded(linear: np.ndarray) -> np.ndarray:
    """Linear 0-1 (float64) -> sRGB bytes: the exact curve, then round half up of v * 255."""
    v = np.where(linear <= 0.0031308, linear * 12.92, 1.055 * np.maximum(linear, 0.0) ** (1 / 2.4) - 0.055)
    return np.floor(np.clip(v, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


_ROWS_PER_BLOCK = 256


def _box_ranges(size: int) -> tuple[np.ndarray, np.ndarray]:
    """(first, count) of the texels of a side of `size` that each texel of the next level's side averages:
    texel i takes 2i and 2i + 1; after an odd side the last takes three (2i, 2i + 1, 2i + 2); a side of 1
    stays 1."""
    half = max(1, size // 2)
    first = np.arange(half) * 2
    count = np.full(half, min(2, size))
    count[-1] = size - first[-1]
    return first, count


def _box_sums(values: np.ndarray, xs: np.ndarray, ys: np.ndarray, dtype) -> np.ndarray:
    """Each box's sum, columns from each xs to the next (or the end), rows likewise: reduceat's runs."""
    return np.add.reduceat(np.add.reduceat(values, xs, axis=1, dtype=dtype), ys, axis=0, dtype=dtype)


def mip_level(texels: np.ndarray, srgb: bool) -> np.ndarray:
    """The next mip level of (H, W, 4) uint8 texels: each side halved (floor, at least 1), each texel the mean
    of its box (2 x 2; 3 wide or high at the end of an odd side; 1 along a side of 1). UNORM channels and
    every alpha: round half up of the integer mean. sRGB color channels are decoded by the exact curve,
    averaged and encoded again (the mean of the light, not of the encoded bytes)."""
    height, width = texels.shape[:2]
    xs, nx = _box_ranges(width)
    ys, ny = _box_ranges(height)
    out = np.empty((len(ys), len(xs), 4), np.uint8)
    # A block of output rows at a time: an 8192^2 texture's decoded light is 1.6 GB at once, 50 MB a block.
    for r0 in range(0, len(ys), _ROWS_PER_BLOCK):
        r1 = min(r0 + _ROWS_PER_BLOCK, len(ys))
        rows = texels[ys[r0]:ys[r1 - 1] + ny[r1 - 1]]
        starts = ys[r0:r1] - ys[r0]
        count = (ny[r0:r1, None] * nx[None, :])[..., None].astype(np.uint32)
        sums = _box_sums(rows, xs, starts, np.uint32)
        out[r0:r1] = (sums + count // 2) // count  # round half up: (sum + floor(n / 2)) // n
        if srgb:
            light = _box_sums(_srgb_decoded()[rows[..., :3]], xs, starts, np.float64)
            out[r0:r1, :, :3] = _srgb_encoded(light / count)
    return out


def mip_chain(texels: np.ndarray, srgb: bool) -> tuple[np.ndarray, ...]:
    """Level 0 (these texels) and every level mip_level makes from the one before, down to 1 x 1: floor(log2(
    max(W, H))) + 1 levels, as Vulkan's full chain has. Each level is read-only."""
    levels = [texels]
    while max(levels[-1].shape[:2]) > 1:
        level = mip_level(levels[-1], srgb)
        level.setflags(write=False)
        levels.append(level)
    return tuple(levels)
