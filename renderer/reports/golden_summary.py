"""The golden-image summary page (RESULTS/index.html), written by the pytest plugin at the end of a run.

Takes the per-check records the plugin's workers wrote (`RESULTS/.run/*.json`: nodeid, name, status,
summary, golden, artifacts relative to RESULTS; any other field is optional), the results folder (to
read each failure's JSON figures) and the environment of this run. Hands on one HTML page: the
verdict and counts, a failed / passed / all filter, then one card per check —
failures first, each with expected / actual / heatmap thumbnails linking to the full-size files, the
figures and the reason, the driver beside the golden's, and the check's own diff page (crops, flip)
embedded; passed checks collapsed — the environment of the goldens and of this run side by side, and a
table of all checks.
Every link is relative and stays inside RESULTS, so the folder works when copied as a CI artifact.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path, PurePosixPath
from urllib.parse import quote

from renderer.atomic import write_text_atomic
from renderer.reports.page import esc, shell, table

BAD = ("failed", "missing")
OK = ("passed", "created", "updated", "hashed")
# What the environment table shows, in this order: (label, key in the flattened environment).
ENV_ROWS = (
    ("driver", "driver_info"), ("device", "device"), ("driver name", "driver_name"),
    ("Mesa", "mesa_version"), ("LLVM", "llvm_version"), ("Vulkan API", "api_version"),
    ("binding", "binding_version"), ("lavapipe threads", "lp_num_threads"), ("CPU", "cpu"),
    ("CPU flags", "cpu_flags"), ("python", "python"), ("numpy", "numpy"), ("platform", "platform"),
    ("environment error", "renderer_error"),
)

_CSS = """
.filter{margin:.6em 0} .filter label{margin-right:1em}
.check{background:#fff;border:1px solid #ddd;margin:.6em 0;padding:.5em .8em}
.check.failed,.check.missing{border-left:.35em solid #b3141b}
.check.passed,.check.created,.check.updated,.check.hashed{border-left:.35em solid #176f2c}
.check h3{font-size:1em;margin:.1em 0 .4em} .check h3 small{font-weight:normal;color:#555}
.status{text-transform:uppercase;font-size:.8em;font-weight:700;padding:.05em .4em;border-radius:.2em;color:#fff}
.status.failed,.status.missing{background:#b3141b}
.status.passed,.status.created,.status.updated,.status.hashed{background:#176f2c}
.thumbs{display:flex;flex-wrap:wrap;gap:.8em;align-items:flex-start;margin:.4em 0}
.thumbs img{max-width:13em;max-height:13em;min-width:4em}
.figures td{font-size:.85em} td.differs{background:#fff2cc}
iframe{width:100%;height:560px;border:1px solid #ccc;background:#fff}
details.check>summary{cursor:pointer}
body[data-filter=failed] .passed,body[data-filter=failed] .created,body[data-filter=failed] .updated,
body[data-filter=failed] .hashed,
body[data-filter=passed] .failed,body[data-filter=passed] .missing{display:none}
"""

_FILTER_SCRIPT = """
document.querySelectorAll('.filter input').forEach(function(r){
  r.addEventListener('change',function(){document.body.dataset.filter=r.value;});
  if(r.checked){document.body.dataset.filter=r.value;}});
"""


def _href(rel: str | None) -> str | None:
    """A relative URL for an artifact path, or None for anything that would leave the results folder."""
    if not rel:
        return None
    path = PurePosixPath(str(rel).replace("\\", "/"))
    if path.is_absolute() or ".." in path.parts or ":" in path.parts[0]:
        return None
    return quote(str(path))


def _flatten(env: dict | None) -> dict:
    """The plugin's environment ({python, numpy, ..., renderer: {device, driver_info, ...}}) as one level."""
    if not isinstance(env, dict):
        return {}
    flat = {k: v for k, v in env.items() if not isinstance(v, dict)}
    renderer = env.get("renderer")
    if isinstance(renderer, dict):
        flat.update(renderer)
    return flat


def _shown(value) -> str:
    if value is None:
        return "—"
    if isinstance(value, list):
        return " ".join(str(v) for v in value)
    return str(value)


def _driver(env: dict) -> str:
    if not env:
        return "not recorded"
    if "driver_info" in env or "device" in env:
        return f'{env.get("driver_info", "?")} on {env.get("device", "?")}'
    return env.get("renderer_error", "no Vulkan device recorded")


def golden_metadata(record: dict) -> dict:
    """What the golden's sidecar JSON says (recorded_at, environment, tolerance), or {} when unknown."""
    if isinstance(record.get("golden_environment"), dict):
        return {"environment": record["golden_environment"]}
    golden = record.get("golden")
    if not golden:
        return {}
    meta_file = Path(golden).with_suffix(".json")
    try:
        meta = json.loads(meta_file.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return meta if isinstance(meta, dict) else {}


def _figures(results: Path, record: dict) -> dict:
    rel = record.get("artifacts", {}).get("json")
    if not _href(rel):
        return {}
    try:
        data = json.loads((results / rel).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _fmt(value, unit: str = "") -> str:
    if value is None:
        return "—"
    if isinstance(value, float):
        return f"{value:.4g}{unit}"
    return f"{value}{unit}"


def _figure_rows(data: dict) -> list[list[str]]:
    if not data:
        return []
    if not data.get("comparable", True):
        return [["not comparable", esc(str(data.get("reason", "")))]]
    th = data.get("thresholds", {})
    bad = data.get("bad_pixels")
    rows = [["bad pixels", esc(f'{_fmt(bad)} of {_fmt(data.get("compared_pixels"))} '
                              f'(allowed {_fmt(th.get("allowed_bad"))}, max bad {th.get("max_bad", "—")})')],
            ["threshold", esc(f'{_fmt(th.get("threshold"))} levels ({data.get("metric", "abs")})')],
            ["max / mean difference", esc(f'{_fmt(data.get("max_abs"), " levels")} / '
                                         f'{_fmt(data.get("mean_abs"), " levels")}')],
            ["RMSE / PSNR", esc(f'{_fmt(data.get("rmse"), " levels")} / {_fmt(data.get("psnr"), " dB")}')]]
    if data.get("formats"):
        rows.append(["expected / actual", esc(f'{data["formats"].get("a")} / {data["formats"].get("b")}')])
    return rows


def _thumb(label: str, rel: str | None) -> str:
    href = _href(rel)
    if href is None:
        return ""
    if not rel.lower().endswith(".png"):  # a float .npy: no browser shows it, so offer the file
        return (f'<figure><figcaption>{esc(label)}</figcaption>'
                f'<a href="{esc(href)}">{esc(PurePosixPath(rel).name)}</a> (raw values)</figure>')
    return (f'<figure><figcaption>{esc(label)}</figcaption><a href="{esc(href)}" title="full size">'
            f'<img class="checker thumb" alt="{esc(label)}" src="{esc(href)}"></a></figure>')


def _driver_line(meta: dict, run_env: dict) -> str:
    golden_env = _flatten(meta.get("environment"))
    golden, run = _driver(golden_env), _driver(run_env)
    if not golden_env:
        return f"<p>driver: this run {esc(run)}; the golden's environment was not recorded</p>"
    same = golden == run
    note = "same" if same else '<b class="bad">differs</b>'
    when = f' (recorded {esc(str(meta["recorded_at"]))})' if meta.get("recorded_at") else ""
    return f"<p>driver: golden {esc(golden)}{when}; this run {esc(run)} — {note}</p>"


def _tolerance_line(record: dict) -> str:
    """The check's tolerance, when the record carries one (newer plugins do)."""
    tol = record.get("tolerance")
    if not isinstance(tol, dict):
        return ""
    parts = [f"{k.replace('_', ' ')} {_shown(v)}" for k, v in tol.items() if v not in (None, [], "")]
    return f"<p>tolerance: {esc(', '.join(parts))}</p>" if parts else ""


def _card(n: int, record: dict, results: Path, run_env: dict, meta: dict) -> str:
    status = str(record.get("status", "unknown"))
    arts = record.get("artifacts", {}) or {}
    head = (f'<span class="status {esc(status)}">{esc(status)}</span> {esc(str(record.get("name", "")))} '
            f'<small>{esc(str(record.get("nodeid", "")))}</small>')
    reason = f'<p class="reason">{esc(str(record.get("summary", "")))}</p>'
    if status in OK:
        return (f'<details class="check {esc(status)}" id="check-{n}"><summary>{head}</summary>'
                f"{reason}{_tolerance_line(record)}{_driver_line(meta, run_env)}</details>")
    thumbs = "".join(_thumb(label, arts.get(key)) for key, label in
                     (("expected", "expected (golden)"), ("actual", "actual (this run)"), ("heatmap", "heatmap")))
    figures = _figure_rows(_figures(results, record))
    fig_table = f'<div class="figures">{table(None, figures)}</div>' if figures else ""
    hint = ""
    if status == "missing":
        hint = "<p>No golden yet: run pytest with <code>--update-goldens</code> to create it from this result.</p>"
    page = _href(arts.get("html"))
    embedded = ""
    lazy = ' loading="lazy"' if n else ""  # the first failure's page at once, the others when scrolled to
    if page:
        embedded = (f'<details open><summary>diff page: crops of the largest differences, flip A &#8644; B '
                    f'(<a href="{esc(page)}">open alone</a>)</summary>'
                    f'<iframe src="{esc(page)}"{lazy} title="diff page of {esc(str(record.get("name", "")))}"></iframe>'
                    "</details>")
    return (f'<section class="check {esc(status)}" id="check-{n}"><h3>{head}</h3>{reason}{hint}'
            f'<div class="thumbs">{thumbs}{fig_table}</div>{_tolerance_line(record)}{_driver_line(meta, run_env)}'
            f"{embedded}</section>")


def _environment_table(run_env: dict, metas: list[dict]) -> str:
    """This run beside each distinct golden environment; rows where recorded values differ are highlighted."""
    distinct: list[tuple[dict, int]] = []
    for meta in metas:
        env = _flatten(meta.get("environment"))
        if not env:
            continue
        for i, (seen, count) in enumerate(distinct):
            if seen == env:
                distinct[i] = (seen, count + 1)
                break
        else:
            distinct.append((env, 1))
    columns = [("this run", run_env)] + [(f"goldens ({count})", env) for env, count in distinct[:4]]
    html_rows = []
    for label, key in ENV_ROWS:
        if all(env.get(key) is None for _, env in columns):
            continue
        values = [_shown(env.get(key)) for _, env in columns]
        # A value one side did not record (older goldens lack some keys) is unknown, not a difference.
        klass = ' class="differs"' if len({_shown(env[key]) for _, env in columns if key in env}) > 1 else ""
        html_rows.append(f"<tr><td{klass}>{esc(label)}</td>" + "".join(f"<td{klass}>{esc(v)}</td>" for v in values)
                         + "</tr>")
    head = "<tr><th></th>" + "".join(f"<th>{esc(name)}</th>" for name, _ in columns) + "</tr>"
    more = ""
    if len(distinct) > 4:
        more = f"<p>{len(distinct) - 4} more distinct golden environments not shown.</p>"
    if not distinct:
        more = "<p>No golden in this run recorded its environment.</p>"
    return f"<table>{head}{''.join(html_rows)}</table>{more}"


def summary_html(records: list[dict], results: Path, golden_dir: Path | None, run_environment: dict | None) -> str:
    """The page for `records` (in any order: failures are put first)."""
    records = sorted(records, key=lambda r: (r.get("status") not in BAD, r.get("nodeid", ""), r.get("name", "")))
    run_env = _flatten(run_environment)
    metas = [golden_metadata(r) for r in records]  # read twice (here and per card): a few small files
    counts: dict[str, int] = {}
    for r in records:
        counts[str(r.get("status"))] = counts.get(str(r.get("status")), 0) + 1
    n_bad = sum(counts.get(s, 0) for s in BAD)
    n_ok = len(records) - n_bad
    head = ", ".join(f"{n} {esc(s)}" for s, n in sorted(counts.items()))
    verdict = (f'<span class="verdict bad">FAILED</span> {n_bad} of {len(records)} golden images'
               if n_bad else f'<span class="verdict good">PASSED</span> all {len(records)} golden images')
    overview = []
    for n, r in enumerate(records):
        status = esc(str(r.get("status")))
        overview.append(f'<tr class="{status}"><td>{status}</td><td><a href="#check-{n}">'
                        f'{esc(str(r.get("name", "")))}</a></td><td>{esc(str(r.get("nodeid", "")))}</td>'
                        f'<td>{esc(str(r.get("summary", "")))}</td></tr>')
    filt = ('<form class="filter">show: '
            f'<label><input type="radio" name="show" value="failed"> failed ({n_bad})</label>'
            f'<label><input type="radio" name="show" value="passed"> passed ({n_ok})</label>'
            f'<label><input type="radio" name="show" value="all" checked> all ({len(records)})</label></form>')
    where = f"<p>goldens: {esc(str(golden_dir))}</p>" if golden_dir is not None else ""
    cards = "\n".join(_card(n, r, results, run_env, golden_metadata(r)) for n, r in enumerate(records))
    body = (f'<h1>{verdict} <small>({head})</small></h1>\n{filt}\n{cards}\n'
            f"<h2>Environment: this run and the goldens</h2>\n{where}{_environment_table(run_env, metas)}\n"
            "<h2>All checks</h2>\n<table><tr><th>status</th><th>name</th><th>test</th><th>summary</th></tr>\n"
            + "\n".join(overview) + "\n</table>")
    return shell(f"golden images: {'FAILED' if n_bad else 'passed'} ({head})", body, _CSS, _FILTER_SCRIPT)


_PROBED: dict = {}


def write_summary(path: Path, records: list[dict], golden_dir: Path | None,
                  run_environment: dict | Callable[[], dict] | None) -> None:
    """Write the page atomically. `run_environment` may be the function that probes it: it is then called
    once per process (opening a Vulkan device costs ~0.3 s, and pytester runs many sessions in one process)."""
    if callable(run_environment):
        if run_environment not in _PROBED:
            _PROBED[run_environment] = run_environment()
        run_environment = _PROBED[run_environment]
    write_text_atomic(path, summary_html(records, Path(path).parent, golden_dir, run_environment))
