"""The compare page (`renderer compare --html OUT.html`): verdict, stages, causes with their budgets, worst pixels.

Takes what a comparison hands on and nothing else: its `report()` dict, its `diff_image()` (the Vulkan
render dimmed, each differing pixel in its cause's color) and its `cause_map` ((H, W), index into
`renderer.equivalence.CAUSES` + 1, 0 where equal). The report may carry per stage and cause either a bare
count or `{"elements", "max_diff", "budget"}`, a `"legend"` {cause: [r, g, b]} and a `"worst"` list of
pixels; without them the legend comes from `CAUSE_COLORS` and the worst pixels from the cause map
(one spot per cause present, unknown first). Hands on one self-contained HTML page (images as data URIs).
"""

from __future__ import annotations

import numpy as np

from renderer.imagediff.io import png_bytes
from renderer.reports.page import ZOOM, crop_box, data_uri, esc, shell, swatch, table, worst_spots, zoom

MAX_CROPS = 6
_CSS = """
.diffimg{border:1px solid #ccc} figcaption{word-break:normal;max-width:none} .legend-table td{font-size:.9em}
.crop figure{border:0;padding:0} .crop img{width:192px} .crop{max-width:20em}
"""


def _legend(report: dict) -> dict:
    legend = report.get("legend")
    if isinstance(legend, dict) and legend:
        return {str(k): tuple(int(c) for c in v[:3]) for k, v in legend.items()}
    from renderer.equivalence import CAUSE_COLORS

    return dict(CAUSE_COLORS)


def _causes() -> tuple:
    from renderer.equivalence import CAUSES

    return CAUSES


def _cause_entry(value, stage: dict, cause: str) -> tuple:
    """(elements, largest difference, budget) of one cause in one stage, whichever form the report has."""
    if isinstance(value, dict):
        return value.get("elements"), value.get("max_diff"), value.get("budget")
    # A bare count: the largest difference is known only as ulps, and only for some causes.
    ulps = (stage.get("max_ulp_by_cause") or {}).get(cause)
    return value, (None if ulps is None else f"{ulps} ulp"), None


def _num(value) -> str:
    if value is None:
        return "—"
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, dict):
        return ", ".join(f"{esc(str(k))}: {_num(v)}" for k, v in value.items())
    if isinstance(value, list):
        return " ".join(_num(v) for v in value)
    return esc(str(value))


def _stage_table(stages: dict) -> str:
    rows = []
    for name, s in stages.items():
        causes = s.get("causes") or {}
        listed = ", ".join(f"{esc(c)}: {_num(_cause_entry(v, s, c)[0])}" for c, v in causes.items()) or "—"
        rows.append([esc(name), _num(s.get("elements")), _num(s.get("mismatches")), _num(s.get("max_abs")),
                     _num(s.get("max_ulp")), listed])
    return table(["stage", "elements", "mismatches", "max abs", "max ulp", "causes"], rows, numeric={1, 2, 3, 4})


def _cause_table(stages: dict, legend: dict) -> str:
    rows = []
    for name, s in stages.items():
        for cause, value in (s.get("causes") or {}).items():
            elements, max_diff, budget = _cause_entry(value, s, cause)
            mark = swatch(legend[cause]) if cause in legend else ""
            klass = ' class="bad"' if cause == "unknown" else ""
            rows.append([esc(name), f"{mark}<span{klass}>{esc(cause)}</span>", _num(elements), _num(max_diff),
                         _num(budget)])
    if not rows:
        return "<p>No differences in any stage.</p>"
    return table(["stage", "cause", "elements", "largest difference", "budget"], rows, numeric={2, 3, 4})


def _legend_table(cause_map: np.ndarray, legend: dict) -> str:
    import renderer.equivalence

    causes = _causes()
    meaning = getattr(renderer.equivalence, "CAUSE_MEANING", {})  # the causes' words, where compare has them
    counts = np.bincount(np.asarray(cause_map, dtype=np.int64).ravel(), minlength=len(causes) + 1)
    rows = []
    for cause, rgb in legend.items():
        idx = causes.index(cause) + 1 if cause in causes else None
        n = int(counts[idx]) if idx is not None and idx < counts.size else 0
        rows.append([f"{swatch(rgb)}{esc(cause)}", str(n)] + ([esc(meaning.get(cause, ""))] if meaning else []))
    header = ["color: cause", "pixels"] + (["meaning"] if meaning else [])
    return f'<div class="legend-table">{table(header, rows, numeric={1})}</div>'


def worst_pixels(report: dict, cause_map: np.ndarray) -> list[dict]:
    """Spots for the crops: the report's "worst" list when it has one, else one pixel per cause present."""
    h, w = cause_map.shape
    chosen: list[dict] = []

    def free(x: int, y: int) -> bool:
        return all(not (abs(x - c["x"]) < 12 and abs(y - c["y"]) < 12) for c in chosen)

    worst = report.get("worst")
    if isinstance(worst, list) and worst:
        for item in worst:
            try:
                x, y = int(item["x"]), int(item["y"])
            except (KeyError, TypeError, ValueError):
                continue
            if 0 <= x < w and 0 <= y < h and free(x, y):
                chosen.append(dict(item, x=x, y=y))
            if len(chosen) == MAX_CROPS:
                break
        return chosen
    causes = _causes()
    order = sorted(range(len(causes)), key=lambda i: causes[i] != "unknown")  # unknown first, then as listed
    # Round one: one spot per cause present; round two: more of the unknown ones, which fail the comparison.
    for i, wanted in [(i, 1) for i in order] + [(order[0], MAX_CROPS)]:
        taken = 0
        for x, y in worst_spots(cause_map == i + 1, count=MAX_CROPS * 4, size=8):
            if len(chosen) == MAX_CROPS or taken == wanted:
                break
            if free(x, y):
                chosen.append({"x": x, "y": y, "cause": causes[i]})
                taken += 1
    return chosen


def _crops(report: dict, diff_image: np.ndarray, cause_map: np.ndarray) -> str:
    spots = worst_pixels(report, cause_map)
    if not spots:
        return "<p>No crops: no pixel differs.</p>"
    causes = _causes()
    rgb = np.asarray(diff_image)[:, :, :3]
    cards = []
    for n, spot in enumerate(spots, start=1):
        x, y = spot["x"], spot["y"]
        box = crop_box(cause_map.shape, x, y)
        x0, y0, x1, y1 = box
        window = cause_map[y0:y1, x0:x1]
        here = ", ".join(f"{esc(causes[i - 1])}: {int((window == i).sum())}"
                         for i in np.unique(window) if 0 < i <= len(causes))
        facts = [f"<b>{n}. pixel ({x}, {y})</b>: {esc(str(spot.get('cause', '?')))}"]
        if "stage" in spot:
            facts.append(f"stage {esc(str(spot['stage']))}")
        if "diff" in spot:
            facts.append(f"difference {_num(spot['diff'])}, budget {_num(spot.get('budget'))}")
        facts.append(f"differing pixels in this window: {here or 'none'}")
        img = data_uri(png_bytes(zoom(rgb, box, (x, y))))
        cards.append(f'<div class="crop" data-x="{x}" data-y="{y}"><figure><img alt="crop {n} at ({x}, {y})" '
                     f'src="{img}"></figure><div class="about">{"<br>".join(facts)}</div></div>')
    return f'<div class="crops">{"".join(cards)}</div>'


def compare_html(report: dict, diff_image: np.ndarray, cause_map: np.ndarray) -> str:
    """The whole page for one comparison."""
    cause_map = np.asarray(cause_map)
    equivalent = bool(report.get("equivalent"))
    scene = str(report.get("scene", "scene"))
    title = f"compare: {scene}"
    legend = _legend(report)
    stages = report.get("stages") or {}
    h, w = cause_map.shape
    scale = max(1, min(4, 480 // max(w, 1)))  # small frames are shown enlarged, pixel for pixel
    verdict = ('<span class="verdict good">EQUIVALENT</span>' if equivalent else
               '<span class="verdict bad">NOT EQUIVALENT</span>')
    sentence = ("every difference is explained by a budget" if equivalent
                else "some differences have no known cause (unknown)")
    env = report.get("environment") or {}
    env_rows = [[esc(str(k)), esc(" ".join(map(str, v)) if isinstance(v, list) else str(v))] for k, v in env.items()]
    fig_rows = [[esc(str(k)), _num(v)] for k, v in (report.get("figures") or {}).items()]
    notes = "".join(f"<li>{esc(str(n))}</li>" for n in report.get("notes") or [])
    body = (f"<h1>{verdict} {esc(title)}</h1>\n<p>{esc(sentence)}; lavapipe against the numpy reference, "
            f"{w}x{h}.</p>\n"
            f'<div class="images"><figure><figcaption>differing pixels colored by cause (render dimmed)'
            f'</figcaption><img class="diffimg" alt="cause-colored difference image" style="width:{w * scale}px" '
            f'src="{data_uri(png_bytes(np.asarray(diff_image)))}"></figure>{_legend_table(cause_map, legend)}</div>\n'
            f"<h2>Stages</h2>\n{_stage_table(stages)}\n"
            f"<h2>Causes: elements, largest difference, budget</h2>\n{_cause_table(stages, legend)}\n"
            f"<h2>Worst pixels ({ZOOM}x)</h2>\n{_crops(report, diff_image, cause_map)}\n"
            + (f"<h2>Figures</h2>\n{table(None, fig_rows)}\n" if fig_rows else "")
            + (f"<h2>Notes</h2><ul>{notes}</ul>\n" if notes else "")
            + f"<h2>Environment</h2>\n{table(None, env_rows)}")
    return shell(title, body, _CSS)
