"""Image output: a rendered (H, W, 4) array -> PNG or .npy on disk, written atomically.

rgba8 images become 8-bit RGBA PNGs. Float images (rgba16f, rgba32f) become 16-bit
RGBA PNGs of clamp(x, 0, 1) * 65535, rounded to nearest even. Both go through the
encoder here (PNG is zlib-compressed scanlines, each with a filter byte; every row
uses the "Up" filter, one numpy subtraction): Pillow cannot write 16-bit RGBA, and
for 8-bit, measured on a 512x512 bunny frame at zlib level 1, Pillow took 10.0 ms of
CPU for 140 KiB, this encoder 6.5 ms for 137 KiB, and importing Pillow with its
plugins costs every process ~28 ms more. `.npy` keeps the exact values. A failed
write leaves no file behind; an output's folder is checked writable (and not full)
before rendering, and a full disk while writing is reported as such. zlib level
`DEFAULT_PNG_LEVEL` unless told (`--png-level`): on that frame, level 1 takes 3.1x
less encoding CPU than level 6 for 1.2x the bytes (Pillow: 9.6 ms / 140 KiB against
30 ms / 117 KiB; 9: 136 ms / 114 KiB); the pixels do not depend on it.
"""

from __future__ import annotations

import contextlib
import struct
import zlib
from pathlib import Path

import numpy as np

from .atomic import atomic_path
from .errors import InputError
from .files import check_writable, os_reason, write_failure

DEFAULT_PNG_LEVEL = 1  # 3.1x less encoding CPU than level 6 for ~1.2x the bytes (see above)


def check_output_path(path: str | Path, option: str) -> Path:
    """Refuse an output path we could not write, before any rendering starts."""
    path = Path(path)
    if path.suffix.lower() not in (".png",) and option in ("-o", "--edges", "--diff"):
        raise InputError(f"{option} {path}: only .png output is supported (use --npy for raw values)")
    if option in ("--npy", "--depth", "--linear-depth", "--normals") and path.suffix.lower() != ".npy":
        raise InputError(f"{option} {path}: the file name must end in .npy")
    if option == "--ids" and path.suffix.lower() not in (".png", ".npy"):
        raise InputError(f"{option} {path}: the file name must end in .png (16-bit grey) or .npy")
    if option == "--report" and path.suffix.lower() != ".json":
        raise InputError(f"{option} {path}: the file name must end in .json")
    parent = path.parent if str(path.parent) else Path(".")
    try:
        exists = parent.is_dir()
    except OSError as exc:
        raise InputError(f"{option} {path}: {os_reason(exc)}") from None
    if not exists:
        raise InputError(f"{option} {path}: directory {parent} does not exist")
    check_writable(path, option)
    return path


@contextlib.contextmanager
def _reported(path):
    # A full disk or a folder gone read-only since the check: one line, and atomic_path removed the temp file.
    try:
        yield
    except OSError as exc:
        raise write_failure(path, exc) from None


def write_png(path: str | Path, image: np.ndarray, level: int = DEFAULT_PNG_LEVEL) -> None:
    """`level`: zlib compression 0 (none, fastest) to 9 (smallest, slowest); the pixels do not depend on it."""
    image = np.asarray(image)
    if image.ndim == 2:
        image = image[..., None]
    if image.dtype in (np.uint8, np.uint16):  # the levels as they are (object ids: 16-bit grey)
        data = encode_png(image, level)
    else:
        data = encode_png(np.rint(np.clip(image.astype(np.float32), 0.0, 1.0) * np.float32(65535.0)).astype(">u2"),
                          level)
    with _reported(path), atomic_path(path) as tmp:
        Path(tmp).write_bytes(data)


def check_finite(image: np.ndarray, strict: bool = False, frame: int | None = None) -> int:
    """Count the pixels with a NaN or Inf channel (a float format keeps what the shader wrote; the PNG writes
    them as 0): one `warning:` line, or with `strict` a RenderError (exit 1) before this frame is written.
    An rgba8 target cannot hold them (the device stores 0), so there is nothing to count there."""
    import sys

    from .errors import RenderError

    image = np.asarray(image)
    if image.dtype.kind != "f":
        return 0
    count = int(np.count_nonzero(~np.isfinite(image).all(axis=-1)))
    if count:
        where = "" if frame is None else f"frame {frame}: "
        message = f"{where}{count:,} pixel{'s are' if count != 1 else ' is'} NaN or Inf"
        if strict:  # a sequence has written the frames before this one (renderer/sequence.py), none after
            written = ("nothing was written" if not frame else "frame 0 was written, none after it" if frame == 1
                       else f"frames 0-{frame - 1} were written, none after them")
            raise RenderError(f"{message} (--strict); {written}")
        print(f"warning: {message} (the PNG writes them as 0)", file=sys.stderr, flush=True)
    return count


def write_npy(path: str | Path, image: np.ndarray) -> None:
    with _reported(path), atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.save(f, image)


def write_bench_outputs(data, json_path: str | None, plot_path: str | None, plot, json_default=str) -> None:
    """A benchmark's --json and --plot files, each written atomically, each announced on stdout."""
    if json_path:
        import json

        from .atomic import write_text_atomic

        write_text_atomic(json_path, json.dumps(data, indent=1, default=json_default))
        print(f"wrote {json_path}")
    if plot_path:
        with atomic_path(plot_path) as tmp:
            plot(data, str(tmp))
        print(f"wrote {plot_path}")


def encode_png(levels: np.ndarray, level: int = DEFAULT_PNG_LEVEL, significant_bits: int | None = None) -> bytes:
    """A PNG from an (H, W, C) array, C = 1 (grey), 2 (grey, alpha), 3 (RGB) or 4 (RGBA): uint8 gives 8 bits,
    (big-endian) uint16 16 bits. `significant_bits`: an sBIT chunk saying each channel holds that many (the
    values scaled to the full depth, as the PNG specification has them), so a reader gets the source back."""
    h, w, c = levels.shape
    color_type = {1: 0, 2: 4, 3: 2, 4: 6}[c]  # grey, grey + alpha, RGB, RGBA
    depth = 8 if levels.dtype == np.uint8 else 16
    rows = (levels if depth == 8 else levels.astype(">u2")).reshape(h, w * c).view(np.uint8)
    raw = np.empty((h, 1 + rows.shape[1]), np.uint8)
    raw[:, 0] = 2  # filter "Up": each byte minus the byte above it, modulo 256 (the first row: minus 0)
    raw[0, 1:] = rows[0]
    np.subtract(rows[1:], rows[:-1], out=raw[1:, 1:])

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", w, h, depth, color_type, 0, 0, 0)
    sbit = b"" if significant_bits is None else chunk(b"sBIT", bytes([significant_bits]) * c)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + sbit
            + chunk(b"IDAT", zlib.compress(raw.tobytes(), level)) + chunk(b"IEND", b""))
