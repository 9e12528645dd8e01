"""Image output: a rendered (H, W, 4) array -> PNG or .npy on disk, written atomically.

rgba8 images become 8-bit RGBA PNGs (Pillow). Float images (rgba16f, rgba32f)
become 16-bit RGBA PNGs of clamp(x, 0, 1) * 65535, rounded to nearest even —
Pillow cannot write 16-bit RGBA, so that encoder is written out here (PNG is
zlib-compressed scanlines with a filter byte each). `.npy` keeps the exact values.
A failed write leaves no file behind. zlib level `DEFAULT_PNG_LEVEL` unless told
(`--png-level`): measured on a 512x512 bunny frame, level 1 takes 9.6 ms of CPU for 140 KiB,
Pillow's usual 6 takes 30 ms for 117 KiB, 9 takes 136 ms for 114 KiB; the pixels are the same.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np

from .atomic import atomic_path
from .errors import InputError

DEFAULT_PNG_LEVEL = 1  # 3.1x less encoding CPU than level 6 for ~1.2x the bytes (see above)


def check_output_path(path: str | Path, option: str) -> Path:
    """Refuse an output path we could not write, before any rendering starts."""
    path = Path(path)
    if path.suffix.lower() not in (".png",) and option in ("-o", "--edges"):
        raise InputError(f"{option} {path}: only .png output is supported (use --npy for raw values)")
    if option == "--npy" and path.suffix.lower() != ".npy":
        raise InputError(f"{option} {path}: the file name must end in .npy")
    if option == "--report" and path.suffix.lower() != ".json":
        raise InputError(f"{option} {path}: the file name must end in .json")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"{option} {path}: directory {parent} does not exist")
    return path


def write_png(path: str | Path, image: np.ndarray, level: int = DEFAULT_PNG_LEVEL) -> None:
    """`level`: zlib compression 0 (none, fastest) to 9 (smallest, slowest); the pixels do not depend on it."""
    image = np.asarray(image)
    with atomic_path(path) as tmp:
        if image.dtype == np.uint8:
            from PIL import Image

            Image.fromarray(image, mode="RGBA" if image.shape[2] == 4 else "RGB").save(
                tmp, format="PNG", compress_level=level)
        else:
            levels = np.rint(np.clip(image.astype(np.float32), 0.0, 1.0) * np.float32(65535.0)).astype(">u2")
            Path(tmp).write_bytes(encode_png16(levels, level))


def write_npy(path: str | Path, image: np.ndarray) -> None:
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.save(f, image)


def encode_png16(levels: np.ndarray, level: int = DEFAULT_PNG_LEVEL) -> bytes:
    """A 16-bit-per-channel RGBA PNG from a big-endian (H, W, 4) uint16 array."""
    h, w, c = levels.shape
    color_type = {1: 0, 3: 2, 4: 6}[c]
    rows = levels.astype(">u2").reshape(h, w * c).view(np.uint8)
    raw = np.concatenate([np.zeros((h, 1), np.uint8), rows], axis=1)  # filter type 0 per row

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", w, h, 16, color_type, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header)
            + chunk(b"IDAT", zlib.compress(raw.tobytes(), level)) + chunk(b"IEND", b""))
