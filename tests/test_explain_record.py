"""What the variant key decides for generated scenes, line for line (tier: unit): `--explain`'s lines (the
frame, each pipeline, each object's cull mode or why it is not drawn, the draw order, what was left out, the
welding of mesh files) for scenes of tests/scenegen.py — plain ones and transparent ones at fixed seeds —
compared with `tests/data/explain_record.json`. A change to what is compiled, culled, skipped or sorted shows
here; one made on purpose is recorded by running this file (`python tests/test_explain_record.py`) and
reviewed in its diff."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from scenegen import generate, generate_transparent

from renderer.errors import InputError
from renderer.scene import parse_scene
from renderer.scene.prepared import prepare_scene
from renderer.scene.variant import explain, explain_meshes

pytestmark = pytest.mark.unit

ROOT = Path(__file__).resolve().parent.parent
RECORD = ROOT / "tests" / "data" / "explain_record.json"
SEEDS = range(40)


def _lines(text: str) -> list[str]:
    try:
        scene = parse_scene(text, str(ROOT / "tests" / "seed.toml"), base_dir=ROOT / "tests")
        lines = explain(prepare_scene(scene).key) + explain_meshes(scene)
    except InputError as exc:  # a generated scene too large or otherwise refused: its refusal is recorded
        lines = [f"refused: {exc}"]
    return [line.replace(str(ROOT), "<root>") for line in lines]


def explanations() -> dict[str, list[str]]:
    out = {}
    for seed in SEEDS:
        out[f"plain {seed}"] = _lines(generate(seed, ROOT / "tests"))
        out[f"transparent {seed}"] = _lines(generate_transparent(seed, ROOT / "tests"))
    return out


def test_the_explanations_are_the_recorded_ones():
    recorded = json.loads(RECORD.read_text())
    now = explanations()
    changed = [name for name in now if recorded.get(name) != now[name]]
    detail = "".join(f"\n{name}:\n  recorded {recorded.get(name)}\n  now      {now[name]}" for name in changed[:3])
    assert not changed, (f"{len(changed)} scene(s) explained otherwise (if on purpose: python "
                         f"tests/test_explain_record.py): {changed[:10]}{detail}")
    assert set(recorded) == set(now)


def test_the_record_covers_what_explain_can_say():
    """The seeds reach every kind of line: culled and not, skipped objects, a draw order, left-out items."""
    lines = [line for lines in json.loads(RECORD.read_text()).values() for line in lines]
    for start in ("frame:", "pipeline:", "left out:", "draw order:"):
        assert any(line.startswith(start) for line in lines), start
    assert any("cull=back" in line for line in lines) and any("cull=none" in line for line in lines)
    assert any("not drawn" in line for line in lines)


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT / "tests"))
    RECORD.write_text(json.dumps(explanations(), indent=1, sort_keys=True) + "\n")
    print(f"wrote {RECORD}")
