"""What the report pages share: the page shell and CSS, data URIs, crops around the worst pixels, the flip.

Takes pixel arrays (uint8 (H, W[, C])) and a per-pixel score; hands on the spots worth a closer look
(greedy: the highest score, then the highest outside the windows already taken), nearest-neighbour
zooms of the window around each spot with the spot's pixel outlined, and HTML strings. The flip
(A <-> B) is a class on <body> toggled by a button, a click on a flip image or the F key, so every
flip element on a page shows the same side.
"""

from __future__ import annotations

import base64
import html

import numpy as np

esc = html.escape

CROP_SIZE = 24  # pixels of context around a spot: enough to see the edge a one-pixel line sits on
ZOOM = 8  # nearest-neighbour factor: one pixel becomes an 8x8 block, visible at any screen size
MAX_SPOTS = 4

CSS = """
body{font-family:system-ui,sans-serif;margin:1.2em 1.5em;color:#222;background:#fafafa}
h1{font-size:1.3em;margin:.2em 0 .4em} h2{font-size:1.1em;margin:1.2em 0 .4em}
.good{color:#176f2c} .bad{color:#b3141b}
.verdict{display:inline-block;padding:.1em .5em;border-radius:.2em;color:#fff}
.verdict.good{background:#176f2c} .verdict.bad{background:#b3141b}
.images{display:flex;flex-wrap:wrap;gap:1em;align-items:flex-start}
figure{margin:0;background:#fff;border:1px solid #ddd;padding:.5em}
figcaption{font-size:.85em;margin-bottom:.3em;word-break:break-all;max-width:24em}
img{image-rendering:pixelated;display:block}
.checker{background-color:#ccc;background-image:linear-gradient(45deg,#999 25%,transparent 25%),
linear-gradient(-45deg,#999 25%,transparent 25%),linear-gradient(45deg,transparent 75%,#999 75%),
linear-gradient(-45deg,transparent 75%,#999 75%);background-size:16px 16px;
background-position:0 0,0 8px,8px -8px,-8px 0}
table{border-collapse:collapse;background:#fff} td,th{border:1px solid #ddd;padding:.25em .6em;
vertical-align:top;text-align:left} th{background:#f0f0f0}
td.num{text-align:right;font-variant-numeric:tabular-nums}
.swatch{display:inline-block;width:1em;height:1em;vertical-align:middle;margin:0 .3em 0 0;border:1px solid #888}
.legend span.swatch{margin-left:1em}
.crops{display:flex;flex-wrap:wrap;gap:.6em}
.crop{display:flex;flex-wrap:wrap;gap:.4em;align-items:flex-start;background:#fff;border:1px solid #ddd;
padding:.4em;max-width:28em} .crop figure{border:0;padding:0} .crop .about{font-size:.85em;flex-basis:100%}
.flip .fb,body.show-b .flip .fa{display:none} body.show-b .flip .fb{display:block}
.flip{cursor:pointer} button{font:inherit;padding:.2em .8em}
.side-b{display:none} body.show-b .side-a{display:none} body.show-b .side-b{display:inline}
"""

FLIP_SCRIPT = """
function flipAB(){document.body.classList.toggle('show-b');}
document.addEventListener('keydown',function(e){
  if((e.key==='f'||e.key==='F')&&!e.ctrlKey&&!e.metaKey&&!e.altKey&&e.target.tagName!=='INPUT'){flipAB();}});
document.addEventListener('click',function(e){
  if(e.target.closest('.flip')||e.target.closest('.flip-button')){e.preventDefault();flipAB();}});
"""


def data_uri(png: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def shell(title: str, body: str, css: str = "", script: str = "") -> str:
    """A whole HTML document around `body`."""
    tail = f"<script>{script}</script>\n" if script else ""
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<meta name=\"viewport\" content=\"width=device-width\">"
            f"<title>{esc(title)}</title><style>{CSS}{css}</style></head><body>\n{body}\n{tail}</body></html>\n")


def swatch(rgb) -> str:
    return f'<span class="swatch" style="background:rgb{tuple(int(c) for c in rgb)}"></span>'


def table(header: list[str] | None, rows: list[list[str]], numeric: set[int] = frozenset()) -> str:
    """An HTML table of already-escaped cells; columns in `numeric` are right-aligned."""
    head = "<tr>" + "".join(f"<th>{h}</th>" for h in header) + "</tr>" if header else ""
    body = "".join("<tr>" + "".join(f'<td class="num">{c}</td>' if i in numeric else f"<td>{c}</td>"
                                    for i, c in enumerate(row)) + "</tr>" for row in rows)
    return f"<table>{head}{body}</table>"


def flip_button() -> str:
    return ('<button type="button" class="flip-button">flip A &#8644; B (F)</button> showing '
            '<b class="side-a">A</b><b class="side-b">B</b>')


# ---- crops ----------------------------------------------------------------


def crop_box(shape: tuple[int, int], x: int, y: int, size: int = CROP_SIZE) -> tuple[int, int, int, int]:
    """(x0, y0, x1, y1) of a size x size window containing (x, y), centered on it where the image allows."""
    h, w = shape
    sw, sh = min(size, w), min(size, h)
    x0 = min(max(x - sw // 2, 0), w - sw)
    y0 = min(max(y - sh // 2, 0), h - sh)
    return x0, y0, x0 + sw, y0 + sh


def worst_spots(score: np.ndarray, count: int = MAX_SPOTS, size: int = CROP_SIZE,
                taken: list[tuple[int, int, int, int]] = ()) -> list[tuple[int, int]]:
    """Up to `count` (x, y) of the highest positive scores, each outside the windows of those before it
    and outside the boxes already `taken`. NaN and +inf rank highest (a NaN/inf mismatch is the worst)."""
    s = np.array(score, dtype=np.float64)  # a copy: windows are zeroed in it below
    nonfinite = ~np.isfinite(s)
    if nonfinite.any():  # (np.nan_to_num is several times slower on a 4096x4096 map)
        s[nonfinite] = np.where(np.isneginf(s[nonfinite]), 0.0, np.finfo(np.float64).max)
    for x0, y0, x1, y1 in taken:
        s[y0:y1, x0:x1] = 0.0
    spots = []
    for _ in range(count):
        i = int(np.argmax(s))
        y, x = divmod(i, s.shape[1])
        if not s[y, x] > 0:
            break
        spots.append((x, y))
        x0, y0, x1, y1 = crop_box(s.shape, x, y, size)
        s[y0:y1, x0:x1] = 0.0
    return spots


def zoom(pixels: np.ndarray, box: tuple[int, int, int, int] | None, spot: tuple[int, int] | None = None,
         factor: int = ZOOM) -> np.ndarray:
    """The window `box` of a uint8 (H, W[, C]) array (None: `pixels` is the window) enlarged `factor` times,
    nearest neighbour.

    With `spot`, that pixel's block is outlined (black inside white) so it can be found in a crop
    whose other pixels look alike; the outline is drawn over the spot's own block only.
    """
    arr = np.asarray(pixels)
    x0, y0, x1, y1 = box if box is not None else (0, 0, arr.shape[1], arr.shape[0])
    crop = arr[y0:y1, x0:x1]
    if crop.ndim == 2:
        crop = crop[:, :, None]
    if crop.shape[2] in (1, 2):  # grey (+alpha) -> RGB(A), so the outline can be white and black
        grey = np.repeat(crop[:, :, :1], 3, axis=2)
        crop = np.concatenate([grey, crop[:, :, 1:]], axis=2)
    big = np.repeat(np.repeat(crop, factor, axis=0), factor, axis=1).copy()
    if spot is not None and factor >= 4:
        px, py = (spot[0] - x0) * factor, (spot[1] - y0) * factor
        opaque = (255,) * big.shape[2]
        white = (255, 255, 255) + opaque[3:]
        black = (0, 0, 0) + opaque[3:]
        for inset, colour in ((0, white), (1, black)):
            a, b = inset, factor - 1 - inset
            big[py + a, px + a:px + b + 1] = colour
            big[py + b, px + a:px + b + 1] = colour
            big[py + a:py + b + 1, px + a] = colour
            big[py + a:py + b + 1, px + b] = colour
    return big
