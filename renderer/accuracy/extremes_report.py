"""The report of the extremes: docs/extremes.md from the cases' data and a Jinja2 template for the prose.

Takes the `Case`s of renderer/accuracy/extremes.py (each a name, an agreement, measured figures and a
table: data only) and the environment they ran in; renders extremes.md.j2 (beside this module, package
data), which holds every sentence of the report and places the figures in it, and hands on the Markdown.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

TEMPLATE = "extremes.md.j2"


def fmt(v) -> str:
    """One table cell (or agreement): yes / **no**, numbers to 4 significant digits, pipes escaped."""
    if isinstance(v, bool):
        return "yes" if v else "**no**"
    if isinstance(v, float):
        if v == 0 or not math.isfinite(v):
            return str(v)
        if abs(v) >= 1e5 or abs(v) < 1e-3:
            return f"{v:.3g}"
        return f"{v:.4g}"
    return str(v).replace("|", "\\|")


def markdown_table(rows: list[dict]) -> str:
    keys = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for r in rows:
        lines.append("| " + " | ".join(fmt(r.get(k, "")) for k in keys) + " |")
    return "\n".join(lines)


def report(cases: list, environment: dict) -> str:
    """The Markdown of docs/extremes.md: `cases` in the order run, keyed in the template by Case.key."""
    import jinja2

    env = jinja2.Environment(loader=jinja2.FileSystemLoader(Path(__file__).resolve().parent),
                             undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True,
                             keep_trailing_newline=True, autoescape=False)
    env.filters.update(fmt=fmt, table=markdown_table, f=lambda value, spec: format(value, spec))
    text = env.get_template(TEMPLATE).render(cases={c.key: c for c in cases}, environment=environment)
    # The template spaces its blocks for reading; the report keeps one blank line between them.
    return re.sub(r"\n{3,}", "\n\n", text).strip() + "\n"
