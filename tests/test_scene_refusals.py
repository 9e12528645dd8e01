"""Every refusal a one-key edit of a scene can meet, word for word (tier: unit).

For each key of docs/scene-format.md's table (read by test_scene_contract), a fixed set of values of every
kind TOML has (a string, a boolean, numbers in and out of every usual range, NaN and infinity, short and
long arrays, a table) is written into a valid scene, and the loader's answer (accepted, or its one error
line) is compared with `tests/data/scene_refusals.json`; a few structural edits (a shading model the mesh
cannot take, a transparent material on a float format, rows of the wrong length) are added to the same
record. The record is the wording users read: a change to it is made on purpose, by running this file
(`python tests/test_scene_refusals.py`), and reviewed in its diff. Every refusal must also name the file,
the line and the key.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import pytest
from test_scene_contract import ROWS, scene_data, scene_text

from renderer.errors import InputError
from renderer.scene import parse_scene
from renderer.scene.prepared import prepare_scene

pytestmark = pytest.mark.unit

ROOT = Path(__file__).resolve().parent.parent
RECORD = ROOT / "tests" / "data" / "scene_refusals.json"
VALUES = ['"text"', "true", "0", "-1", "1", "2.5", "1e300", "-1e-9", "nan", "inf", "[]", "[1, 2]", "[0, 0, 0]",
          "[1, 1, 1, 1]", '["a", 1, 2]', "[0.5, nan, 1]", "{a = 1}", "100000"]
STRUCTURAL = {
    "flat shading of lines": [("objects", "mesh", None), ("objects", "vertices", "[[0, 0, 0], [1, 0, 0]]"),
                              ("objects", "topology", '"line_list"'), ("objects", "shading", '"flat"')],
    "lit lines without normals": [("objects", "mesh", None), ("objects", "vertices", "[[0, 0, 0], [1, 0, 0]]"),
                                  ("objects", "topology", '"line_list"'), ("objects", "shading", '"phong"')],
    "a color row of two numbers": [("objects", "mesh", None),
                                   ("objects", "vertices", "[[0, 0, 0], [1, 0, 0], [0, 1, 0]]"),
                                   ("objects", "colors", "[[1, 0, 0], [0, 1], [0, 0, 1]]")],
    "a color above 1 on rgba8": [("objects", "mesh", None),
                                 ("objects", "vertices", "[[0, 0, 0], [1, 0, 0], [0, 1, 0]]"),
                                 ("objects", "colors", "[[1, 0, 0], [0, 2, 0], [0, 0, 1]]")],
    "a transparent material on rgba32f": [("output", "format", '"rgba32f"'), ("materials", "opacity", "0.5")],
    "an added material on rgba16f": [("output", "format", '"rgba16f"'), ("materials", "blend", '"add"')],
    "a vertex beyond float32": [("objects", "mesh", None),
                                ("objects", "vertices", "[[0, 0, 0], [1e39, 0, 0], [0, 1, 0]]")],
    "a checker color of two numbers": [("textures", "colors", "[[1, 0, 0], [0, 1]]")],
    "a checker of one color": [("textures", "colors", "[[1, 0, 0]]")],
    "a checker color above 1": [("textures", "colors", "[[1, 0, 0], [0, 1.5, 0]]")],
    "a vertex shader not there": [("objects", "vertex", '"missing.vert"')],
    "a fragment shader that is a folder": [("objects", "fragment", '"shaders"')],
    "a twin not there": [("objects", "vertex", '"shaders/wobble.vert"'), ("objects", "twin", '"missing.py"')],
    "reversed_z without the depth test": [("render", "reversed_z", "true"), ("render", "depth_test", "false")],
    "a screen camera lighting": [("camera", "projection", '"screen"'), *[("camera", key, None) for key in (
        "eye", "target", "fov_y", "near", "far")], ("objects", "shading", '"phong"')],
}


class _Raw(str):
    """A value written into the TOML as it is (test_scene_contract's toml_value quotes a str)."""


def _text(changes: list) -> str:
    data = scene_data({(section, key): (None if value is None else _Raw(value)) for section, key, value in changes})
    text = scene_text(data)
    for _, key, value in changes:  # the raw values: written back as TOML source
        if value is not None:
            text = text.replace(f'{key} = "{value}"', f"{key} = {value}", 1)
    return text


def _answer(changes: list) -> str:
    """The loader's answer, and preparation's (the float32 range, the clip range are checked there)."""
    try:
        prepare_scene(parse_scene(_text(changes), "scene.toml", base_dir=ROOT / "scenes"))
    except InputError as exc:
        message = str(exc).replace(str(ROOT), "<root>")
        assert re.match(r"scene\.toml:\d+: \S", message), message  # the file, the line, the key
        return message
    return "accepted"


def cases() -> dict[str, list]:
    out = {}
    for row in ROWS:
        if row.section == "shaders":  # paths and defines: their files are tested where they are read
            continue
        for value in VALUES:
            out[f"{row.section}.{row.key} = {value}"] = [(row.section, row.key, value)]
    for name, changes in STRUCTURAL.items():
        out[name] = changes
    return out


def answers() -> dict[str, str]:
    return {name: _answer(changes) for name, changes in cases().items()}


def test_every_answer_is_the_recorded_one():
    recorded = json.loads(RECORD.read_text())
    now = answers()
    changed = {k: {"recorded": recorded.get(k), "now": v} for k, v in now.items() if recorded.get(k) != v}
    gone = sorted(set(recorded) - set(now))
    assert not changed and not gone, (f"{len(changed)} answer(s) changed, {len(gone)} case(s) gone (if on purpose: "
                                      f"python tests/test_scene_refusals.py): "
                                      f"{json.dumps(dict(list(changed.items())[:8]), indent=1)} {gone[:8]}")


def test_the_record_refuses_most_of_what_it_tries():
    """The record is not a list of "accepted": the values are chosen to be wrong for nearly every key."""
    recorded = json.loads(RECORD.read_text())
    refused = sum(v != "accepted" for v in recorded.values())
    assert refused >= 0.75 * len(recorded), (refused, len(recorded))


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT / "tests"))
    RECORD.write_text(json.dumps(answers(), indent=1, sort_keys=True) + "\n")
    print(f"wrote {RECORD}")
