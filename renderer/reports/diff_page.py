"""The diff page (`renderer diff --html`, and each golden failure's page): A, B, heatmap, crops, flip.

Takes the two compared `Image`s, the report dict of `imagediff.report.result_dict`, the heatmap, the
`DiffResult` (its per-pixel difference, bad, ignored maps choose the crops), the statistics rows and
the heatmap legend that imagediff/report.py formats. Hands on one self-contained HTML page (images as
data URIs): the verdict and summary first, A, B and the heatmap side by side, then the spots: every
tile of the image with bad pixels (imagediff.spots.find_spots), the worst first, the first CROPS_SHOWN
as nearest-neighbour crops (8x) of the tile, each with an A/B flip, the heatmap crop with the worst
pixel outlined and its count of bad pixels, and after them "and N more spots" with the list of every
spot; with no bad pixel, crops around the largest differences within tolerance. Then the whole image
as a flip, then the statistics.
"""

from __future__ import annotations

import numpy as np

from renderer.imagediff.io import Image, png_bytes, to_uint8
from renderer.reports.page import (
    CROP_SIZE,
    FLIP_SCRIPT,
    MAX_SPOTS,
    ZOOM,
    crop_box,
    data_uri,
    esc,
    flip_button,
    shell,
    worst_spots,
    zoom,
)

CROPS_SHOWN = 24  # crops drawn on the page; every further spot is listed (each crop costs ~2 PNG encodes)

_CSS = """
.spots{max-height:30em;overflow:auto;display:inline-block} .spots td{padding:.1em .5em}
.images img{max-width:22em;min-width:8em} .flipwhole{display:inline-block} .flipwhole img{max-width:100%;min-width:24em}
"""
# Embedded in the golden summary (which shows A, B and the heatmap already), the page opens at the crops:
# scrolling the frame's own document, unlike a #fragment, leaves the summary page where it is.
# The whole-image flip shows the images of the top row again: its <img>s take their data URIs from those
# rather than holding a second copy (a 4096x4096 page would otherwise carry A and B twice).
_SCRIPT = """
document.querySelectorAll('img[data-src-of]').forEach(function(i){
  i.src=document.getElementById(i.dataset.srcOf).src;});
if(window.top!==window.self){var c=document.getElementById('crops');
  if(c){document.scrollingElement.scrollTop=c.offsetTop;}}
"""


def _window8(image: Image, box: tuple[int, int, int, int]) -> np.ndarray:
    """The uint8 display pixels of one window only: converting a whole 4096x4096 image for a 24x24 crop
    would cost seconds. (Images that hold their stored samples as `data` are sliced before scaling.)"""
    x0, y0, x1, y1 = box
    data = getattr(image, "data", None)
    if isinstance(data, np.ndarray):
        window = data[y0:y1, x0:x1].astype(np.float64) * image.levels_per_unit
    else:
        window = image.levels[y0:y1, x0:x1]
    return np.clip(np.rint(np.nan_to_num(window, nan=0.0)), 0, 255).astype(np.uint8)


def crop_spots(result) -> list[tuple[int, int, bool]]:
    """(x, y, bad) of up to MAX_SPOTS pixels to crop: the largest bad differences, then (if room is left) the
    largest within tolerance; ignored pixels never. Works on the result's (H, W) maps alone."""
    diff, bad, ignored = result.diff, result.bad, result.ignored
    spots = [(x, y, True) for x, y in worst_spots(np.where(bad, diff, 0.0))]
    if len(spots) < MAX_SPOTS:
        taken = [crop_box(diff.shape, x, y) for x, y, _ in spots]
        rest = worst_spots(np.where(bad | ignored, 0.0, diff), MAX_SPOTS - len(spots), taken=taken)
        spots += [(x, y, False) for x, y in rest]
    return spots


def _img(png: bytes, alt: str, cls: str = "", ident: str = "") -> str:
    klass = f' class="{cls}"' if cls else ""
    if ident:
        klass += f' id="{ident}"'
    return f'<img{klass} alt="{esc(alt)}" src="{data_uri(png)}">'


def _flip(a_png: bytes, b_png: bytes, what: str) -> str:
    return (f'<span class="flip checker" title="click or press F to flip">{_img(a_png, f"A {what}", "fa")}'
            f'{_img(b_png, f"B {what}", "fb")}</span>')


def _crop_row(a: Image, b: Image, heat: np.ndarray | None, result, n: int, box, spot: tuple[int, int],
              kind: str, bad_here: int) -> str:
    x0, y0, x1, y1 = box
    x, y = spot
    value = float(result.diff[y, x])
    shown = f"{value:.4g} levels" if np.isfinite(value) else "NaN/inf mismatch"
    what = f"crop {n} at ({x}, {y})"
    a_crop, b_crop = (png_bytes(zoom(_window8(img, box), None)) for img in (a, b))
    figs = [f"<figure><figcaption>A &#8644; B (<span class=\"side-a\">A</span>"
            f"<span class=\"side-b\">B</span>)</figcaption>{_flip(a_crop, b_crop, what)}</figure>"]
    if heat is not None:
        figs.append(f"<figure><figcaption>heatmap</figcaption>"
                    f"{_img(png_bytes(zoom(heat, box, (x, y))), f'heatmap {what}', 'crop-heat')}</figure>")
    about = (f'<div class="about"><b>{n}. pixel ({x}, {y})</b>: {esc(shown)} ({kind})'
             f"<br>window x {x0}..{x1 - 1}, y {y0}..{y1 - 1}<br>{bad_here:,} bad pixel(s) in this window</div>")
    return (f'<div class="crop" id="spot-{n}" data-x="{x}" data-y="{y}" data-bad="{bad_here}">'
            f'{"".join(figs)}{about}</div>')


def crops_html(a: Image, b: Image, heat: np.ndarray | None, result=None) -> str:
    """The spots section: crops of the worst spots, then every other spot listed; or why there is none."""
    from renderer.imagediff.spots import find_spots

    if result is None or not result.comparable or result.diff is None:
        reason = result.reason if result is not None else "the comparison result was not handed to the page"
        return f"<p>No crops: {esc(reason)}.</p>"
    spots = find_spots(result)
    shape = (a.height, a.width)
    rows = []
    for n, spot in enumerate(spots[:CROPS_SHOWN], start=1):
        box = (spot["x"], spot["y"], spot["x"] + spot["w"], spot["y"] + spot["h"])
        rows.append(_crop_row(a, b, heat, result, n, box, tuple(spot["worst"]), "bad", spot["bad_pixels"]))
    if not spots:
        # Nothing is bad: show where the largest differences within tolerance are.
        for n, (x, y, _bad) in enumerate(crop_spots(result), start=1):
            rows.append(_crop_row(a, b, heat, result, n, crop_box(shape, x, y), (x, y), "within tolerance", 0))
    if not rows:
        return "<p>No crops: no pixel differs.</p>"
    intro = (f"<p>{flip_button()} &middot; each crop is a {CROP_SIZE}x{CROP_SIZE}-pixel tile at {ZOOM}x, nearest "
             "neighbour; its worst pixel is outlined in the heatmap. "
             + (f"{len(spots):,} spot(s): tiles holding bad pixels, {result.bad_pixels:,} bad pixels in all."
                if spots else "No pixel is bad; the largest differences within tolerance:") + "</p>")
    rest = ""
    if len(spots) > CROPS_SHOWN:
        listed = "".join(
            f'<tr><td class="num">{n}</td><td>x {s["x"]}..{s["x"] + s["w"] - 1}, y {s["y"]}..{s["y"] + s["h"] - 1}</td>'
            f'<td class="num">{s["bad_pixels"]:,}</td><td>({s["worst"][0]}, {s["worst"][1]})</td>'
            f'<td class="num">{s["max_abs"]:.4g}</td></tr>'
            for n, s in enumerate(spots[CROPS_SHOWN:], start=CROPS_SHOWN + 1))
        rest = (f'<h3 id="more-spots">and {len(spots) - CROPS_SHOWN:,} more spots</h3>'
                '<div class="spots"><table><tr><th>#</th><th>tile</th><th>bad pixels</th><th>worst pixel</th>'
                f'<th>levels</th></tr>{listed}</table></div>')
    return f'{intro}<div class="crops">{"".join(rows)}</div>{rest}'


def page(data: dict, a: Image, b: Image, heat: np.ndarray | None, result=None, *,
         rows: list[tuple[str, str]], legend: str, title: str | None = None) -> str:
    """The whole diff page; `rows` are (name, value) statistics, `legend` ready HTML for the heatmap."""
    equal = bool(data["equal"])
    title = title or f'diff: {data["files"]["a"]} vs {data["files"]["b"]}'
    a_png, b_png = png_bytes(to_uint8(a)), png_bytes(to_uint8(b))
    figures = [("A (reference): " + a.source, a_png), ("B: " + b.source, b_png)]
    if heat is not None:
        figures.append(("heatmap (over A)", png_bytes(heat)))
    ids = ("image-a", "image-b", "image-heat")
    figs = "\n".join(f'<figure><figcaption>{esc(cap)}</figcaption>{_img(png, cap, "checker", ident)}</figure>'
                     for (cap, png), ident in zip(figures, ids, strict=False))
    stats = "\n".join(f"<tr><td>{esc(k)}</td><td>{esc(str(v))}</td></tr>" for k, v in rows)
    crops = crops_html(a, b, heat, result)
    whole = ""
    if (a.height, a.width, a.channels) == (b.height, b.width, b.channels):
        whole = (f'<h2>Flip A &#8644; B</h2><p>{flip_button()}</p>'
                 '<figure class="flipwhole"><span class="flip checker" title="click or press F to flip">'
                 '<img class="fa" alt="A whole image" data-src-of="image-a">'
                 '<img class="fb" alt="B whole image" data-src-of="image-b"></span></figure>')
    verdict = "good" if equal else "bad"
    body = (f'<h1><span class="verdict {verdict}">{"EQUAL" if equal else "DIFFERENT"}</span> {esc(title)}</h1>\n'
            f'<p class="summary">{esc(data.get("summary", ""))}</p>\n'
            f'<div class="images">{figs}</div>\n{legend}\n'
            f'<h2 id="crops">Spots</h2>\n{crops}\n{whole}\n'
            f"<h2>Figures</h2><table>{stats}</table>\n"
            f'<p><small>Differences in {esc(data.get("units", "8-bit levels"))}.</small></p>')
    return shell(title, body, _CSS, FLIP_SCRIPT + _SCRIPT)
