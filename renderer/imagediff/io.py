"""Reading and writing the images the differ compares.

Takes a PNG (1-16 bit, grey/grey+alpha/RGB/RGBA/palette) or a `.npy` array of
shape (H,W), (H,W,1..4) — float, uint8, uint16 or bool — or an in-memory numpy
array. Hands on an `Image`: the pixels as they were stored (uint8, uint16 or
float, shape (H,W,C)) with the scale to *levels* (1 level = 1/255 of full
scale; 8-bit 0..255 stay 0..255, 16-bit v becomes v/257, floats v become v*255,
unclipped), plus what the source was. The differ works on the stored integers
(a float64 copy of a 4096x4096 RGBA pair alone is 1 GB); `Image.levels` gives
the float64 view for code that wants it.

Every PNG is checked byte for byte before it is decoded: each chunk's CRC, an
IEND chunk at the end and nothing after it (decoders forgive all three, so a
damaged golden would otherwise compare equal). An animated PNG (acTL chunk)
hands on every frame as the decoder composes it (`Image.frames`). Pillow reads
16-bit RGB/RGBA PNGs as 8 bit (it drops the low byte), so every 16-bit PNG goes
through pypng instead; Pillow handles everything of 8 bits or fewer. Anything
unreadable raises InputError naming the file. PNGs are written
by the project's one encoder (renderer.output.encode_png), 8 and 16 bit alike.
"""

from __future__ import annotations

import io
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from renderer.errors import InputError

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
NPY_MAGIC = b"\x93NUMPY"

@dataclass
class Image:
    """An image: `data` (H,W,C), C in 1..4, as stored; `maxval` is full scale in data units.

    `depth` is "8", "16", "float" or "bool": the source's sample format, used
    to write artifacts back in the same format and to describe the input.
    Bool images are held as uint8 0/255. Channels: 1 grey, 2 grey+alpha,
    3 RGB, 4 RGBA.
    """

    data: np.ndarray
    depth: str
    source: str
    maxval: float = 255.0
    # The frames of an animated PNG after the first (which is `data`), each shaped like `data`.
    frames: tuple[np.ndarray, ...] = ()
    _levels: np.ndarray | None = field(default=None, repr=False, compare=False)
    _opaque: bool | None = field(default=None, repr=False, compare=False)  # cache of bands.opaque

    @property
    def levels(self) -> np.ndarray:
        """float64 (H,W,C) in levels, computed on first use (8 bytes per sample: avoid on big images)."""
        if self._levels is None:
            self._levels = self.data.astype(np.float64) * self.levels_per_unit
        return self._levels

    @property
    def levels_per_unit(self) -> float:
        return 255.0 / self.maxval

    @property
    def is_integer(self) -> bool:
        return self.data.dtype.kind == "u"

    @property
    def height(self) -> int:
        return int(self.data.shape[0])

    @property
    def width(self) -> int:
        return int(self.data.shape[1])

    @property
    def channels(self) -> int:
        return int(self.data.shape[2])

    @property
    def has_alpha(self) -> bool:
        return self.channels in (2, 4)

    @property
    def frame_count(self) -> int:
        return 1 + len(self.frames)

    def frame(self, index: int) -> Image:
        """Frame `index` (0 is this image) as an Image of its own."""
        if index == 0:
            return Image(data=self.data, depth=self.depth, source=self.source, maxval=self.maxval)
        return Image(data=self.frames[index - 1], depth=self.depth, source=f"{self.source} frame {index + 1}",
                     maxval=self.maxval)

    def describe(self) -> str:
        kinds = {1: "grey", 2: "grey+alpha", 3: "RGB", 4: "RGBA"}
        depth = {"8": "8-bit", "16": "16-bit", "float": "float", "bool": "bool"}[self.depth]
        frames = f", {self.frame_count} frames" if self.frames else ""
        return f"{self.width}x{self.height} {kinds[self.channels]} {depth}{frames}"


def image_from_array(array: np.ndarray, source: str = "<array>") -> Image:
    """Wrap a numpy image array as an Image; InputError if its shape or dtype won't do."""
    arr = np.asarray(array)
    if arr.ndim == 2:
        arr = arr[:, :, None]
    if arr.ndim != 3 or arr.shape[2] not in (1, 2, 3, 4):
        raise InputError(f"image array must have shape (H,W) or (H,W,1..4), not {arr.shape}", file=source)
    if arr.shape[0] == 0 or arr.shape[1] == 0:
        raise InputError(f"image array is empty (shape {arr.shape})", file=source)
    if arr.dtype == np.bool_:
        return Image(data=arr.astype(np.uint8) * np.uint8(255), depth="bool", source=source)
    if arr.dtype == np.uint8:
        return Image(data=arr, depth="8", source=source)
    if arr.dtype == np.uint16:
        return Image(data=arr, depth="16", source=source, maxval=65535.0)
    if np.issubdtype(arr.dtype, np.floating):
        # float16 is widened so sums and differences are not done at half precision.
        data = arr if arr.dtype in (np.float32, np.float64) else arr.astype(np.float32)
        return Image(data=data, depth="float", source=source, maxval=1.0)
    raise InputError(f"unsupported image dtype {arr.dtype} (use float, uint8, uint16 or bool)",
                     file=source)


def read_image(path: str | Path) -> Image:
    """Read a PNG or .npy file, deciding by content rather than by name."""
    path = Path(path)
    label = str(path)
    try:
        with open(path, "rb") as fh:
            head = fh.read(8)
    except IsADirectoryError:
        raise InputError("is a directory, not an image", file=label) from None
    except FileNotFoundError:
        raise InputError("no such file", file=label) from None
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror or exc}", file=label) from None
    if head.startswith(PNG_SIGNATURE):
        return _read_png(path, label)
    if head.startswith(NPY_MAGIC):
        return _read_npy(path, label)
    if not head:
        raise InputError("file is empty", file=label)
    raise InputError("not a PNG or .npy file (unsupported image format)", file=label)


def _read_npy(path: Path, label: str) -> Image:
    try:
        # allow_pickle=False: an image file must never be able to run code.
        arr = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise InputError(f"cannot read .npy: {exc}", file=label) from None
    return image_from_array(arr, source=label)


def _png_bit_depth(data: bytes, label: str) -> int:
    # IHDR must be the first chunk: length(4) type(4) width(4) height(4) depth(1).
    if len(data) < 33 or data[12:16] != b"IHDR":
        raise InputError("truncated or malformed PNG (no IHDR chunk)", file=label)
    return data[24]


def png_chunks(data: bytes, label: str) -> list[bytes]:
    """The chunk types of a PNG in order, after checking its structure: every chunk whole and its CRC
    right, IEND last and nothing after it. InputError naming the chunk and byte offset otherwise."""
    pos, kinds = len(PNG_SIGNATURE), []
    while True:
        if pos + 8 > len(data):
            raise InputError(f"truncated PNG: no IEND chunk (the file ends at byte {len(data)})", file=label)
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind = data[pos + 4:pos + 8]
        end = pos + 12 + length
        if end > len(data):
            name = kind.decode("latin-1")
            raise InputError(f"truncated PNG: chunk {name} at byte {pos} needs {length} bytes, "
                             f"the file ends at byte {len(data)}", file=label)
        (crc,) = struct.unpack(">I", data[end - 4:end])
        if zlib.crc32(data[pos + 4:end - 4]) != crc:
            name = kind.decode("latin-1")
            raise InputError(f"damaged PNG: CRC mismatch in chunk {name} at byte {pos}", file=label)
        kinds.append(kind)
        pos = end
        if kind == b"IEND":
            break
    if pos != len(data):
        raise InputError(f"damaged PNG: {len(data) - pos} bytes of trailing data after IEND (byte {pos})",
                         file=label)
    return kinds


def _read_png(path: Path, label: str) -> Image:
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror or exc}", file=label) from None
    depth = _png_bit_depth(data, label)
    animated = b"acTL" in png_chunks(data, label)
    if depth == 16:
        if animated:
            raise InputError("16-bit animated PNGs are not supported (no decoder keeps their precision)",
                             file=label)
        return _read_png16(data, label)
    return _read_png8(data, label, animated)


def _mode_array(im, label: str) -> np.ndarray:
    """The current frame of a Pillow image as uint8 (H,W,C), palettes and colour keys expanded."""
    mode = im.mode
    if mode == "P":
        im = im.convert("RGBA" if "transparency" in im.info else "RGB")
    elif mode == "PA":
        im = im.convert("RGBA")
    elif mode == "1":
        im = im.convert("L")
    elif mode in ("L", "RGB") and "transparency" in im.info:
        # A tRNS colour key: that colour is transparent, so by value the image has alpha.
        im = im.convert("LA" if mode == "L" else "RGBA")
    elif mode not in ("L", "LA", "RGB", "RGBA"):
        raise InputError(f"unsupported PNG pixel mode {mode}", file=label)
    arr = np.asarray(im, dtype=np.uint8)
    return arr[:, :, None] if arr.ndim == 2 else arr


def _read_png8(data: bytes, label: str, animated: bool = False) -> Image:
    from PIL import Image as PILImage

    try:
        with PILImage.open(io.BytesIO(data)) as im:
            first = None if animated else _decoded_into_array(im)
            if first is None:
                im.load()
                first = _mode_array(im, label)
            frames = []
            for index in range(1, getattr(im, "n_frames", 1) if animated else 1):
                im.seek(index)
                im.load()
                frame = _mode_array(im, label)
                if frame.shape != first.shape:
                    # Frames may switch layout (a later frame adds alpha): compare them all in the widest.
                    frame, first, frames = _widen(frame, first, frames)
                frames.append(frame)
    except InputError:
        raise
    except (OSError, ValueError, SyntaxError, EOFError, zlib.error) as exc:
        raise InputError(f"cannot decode PNG: {exc}", file=label) from None
    image = image_from_array(first, source=label)
    image.frames = tuple(frames)
    return image


def _decoded_into_array(im) -> np.ndarray | None:
    """An RGBA or grey PNG's pixels decoded straight into a numpy array (Pillow's image memory made the
    array's), where load() then np.asarray copies the decoded image once more, into a bytes object: on a
    big image that copy and its fresh memory cost about as much as decoding. None where Pillow stores the
    mode otherwise (RGB and grey+alpha take 4 bytes a pixel there), for a colour key, or when Pillow
    did not decode into the memory given (the caller then loads the usual way)."""
    from PIL import Image as PILImage

    channels = {"RGBA": 4, "L": 1}.get(im.mode)
    if channels is None or "transparency" in im.info:
        return None
    width, height = im.size
    array = np.empty((height, width, channels), np.uint8)
    try:
        memory = PILImage.frombuffer(im.mode, im.size, array, "raw", im.mode, 0, 1).im
        im.im = memory
        im.load()
        if im.im is not memory:
            return None
    except (AttributeError, TypeError):
        return None
    return array


def _widen(frame: np.ndarray, first: np.ndarray, frames: list[np.ndarray]):
    """Frame arrays brought to one channel count (grey -> RGB, no alpha -> opaque), by value."""
    def to(arr: np.ndarray, colour: int, alpha: bool) -> np.ndarray:
        col = arr[:, :, :3] if arr.shape[2] >= 3 else arr[:, :, :1]
        if colour == 3 and col.shape[2] == 1:
            col = np.repeat(col, 3, axis=2)
        if not alpha:
            return col
        a = arr[:, :, -1:] if arr.shape[2] in (2, 4) else np.full(arr.shape[:2] + (1,), 255, np.uint8)
        return np.concatenate([col, a], axis=2)

    every = [first, *frames, frame]
    colour = 3 if any(f.shape[2] >= 3 for f in every) else 1
    alpha = any(f.shape[2] in (2, 4) for f in every)
    return to(frame, colour, alpha), to(first, colour, alpha), [to(f, colour, alpha) for f in frames]


def _read_png16(data: bytes, label: str) -> Image:
    png = _import_pypng(label)
    try:
        reader = png.Reader(bytes=data)
        width, height, rows, info = reader.asDirect()
        arr = np.vstack([np.asarray(row, dtype=np.uint16) for row in rows])
    except (png.Error, ValueError, zlib.error, struct.error) as exc:
        raise InputError(f"cannot decode 16-bit PNG: {exc}", file=label) from None
    planes = int(info["planes"])
    arr = arr.reshape(height, width, planes)
    # asDirect rescales to the sBIT depth when one is given; normalise by what it reports.
    maxval = float(2 ** int(info["bitdepth"]) - 1)
    return Image(data=arr, depth="16", source=label, maxval=maxval)


def _import_pypng(label: str):
    try:
        import png
    except ImportError:
        raise InputError("reading 16-bit PNGs needs the pypng package (pip install pypng)",
                         file=label) from None
    return png


# ---- writing -------------------------------------------------------------


def to_uint8(image: Image) -> np.ndarray:
    """Display version of an image: uint8 (H,W,C), floats clipped to [0,255] levels, NaN shown as 0."""
    if image.depth in ("8", "bool"):
        return image.data
    # Casting NaN to uint8 is undefined (numpy warns); the heatmap marks those pixels, the image shows 0.
    return np.clip(np.rint(np.nan_to_num(image.levels, nan=0.0)), 0, 255).astype(np.uint8)


# Artifacts and goldens are kept and compared for long: Pillow's default zlib level, not the render default.
PNG_LEVEL = 6


def png_bytes(array: np.ndarray, significant_bits: int | None = None) -> bytes:
    """Encode a uint8 or uint16 (H,W[,C]) array as PNG bytes, through the project's one PNG writer
    (renderer.output.encode_png: 8 or 16 bits, grey, grey+alpha, RGB or RGBA; an sBIT chunk of
    `significant_bits` if given)."""
    from renderer.output import encode_png

    arr = np.asarray(array)
    if arr.ndim == 2:
        arr = arr[:, :, None]
    if arr.dtype not in (np.uint8, np.uint16):
        raise ValueError(f"png_bytes wants uint8 or uint16, not {arr.dtype}")
    return encode_png(arr, PNG_LEVEL, significant_bits)


def npy_bytes(array: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, np.asarray(array), allow_pickle=False)
    return buf.getvalue()
