"""Uniform layouts: the numpy dtypes agree with the GLSL blocks the compiler actually lays out (tier: unit)."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from renderer import layouts
from renderer.scene import parse_scene

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

SHADERS = Path(__file__).resolve().parent.parent / "shaders"


@pytest.mark.parametrize("name", sorted(layouts.generated()))
def test_committed_glsl_is_the_generated_one(name):
    assert (SHADERS / name).read_text() == layouts.generated()[name], "run: python -m renderer.layouts"


def reflected(stage: str, defines: list[str], tmp_path) -> tuple[dict, dict]:
    proc = subprocess.run(["glslangValidator", "-V", "--target-env", "vulkan1.3", "-q", *defines,
                           "-o", str(tmp_path / f"{stage}.spv"), str(SHADERS / f"mesh.{stage}")],
                          capture_output=True, text=True, check=True)
    members = {m: int(o) for m, o in re.findall(r"^(\w+\.\w+): offset (\d+)", proc.stdout, re.M)}
    blocks = {b: int(s) for b, s in re.findall(r"^(\w+): offset -1, type ffffffff, size (\d+)", proc.stdout, re.M)}
    return members, blocks


@pytest.mark.parametrize("stage, defines", [("vert", ["-DSHADING_GOURAUD=1", "-DHAS_NORMALS=1"]),
                                            ("frag", ["-DSHADING_BLINN=1", "-DHAS_NORMALS=1"])])
def test_std140_offsets_match_glslang_reflection(stage, defines, tmp_path):
    members, blocks = reflected(stage, defines, tmp_path)
    assert members, "no reflection output"
    for block in layouts.BLOCKS:
        dtype = block.dtype()
        assert blocks[block.name] == dtype.itemsize
        for name, (_, offset) in dtype.fields.items():
            key = f"{block.name}.{name}"
            if key in members:  # reflection lists only the members a stage uses
                assert members[key] == offset, key
    assert sum(k.startswith("ObjectUniforms.") for k in members) >= 3


def test_pack_object_converts_float64_matrices_once_column_major():
    scene = parse_scene("""
[output]
width = 8
height = 8
[camera]
projection = "perspective"
eye = [0, 0, 3]
target = [0, 0, 0]
fov_y = 45
near = 0.1
far = 10
[[objects]]
mesh = "cube"
transform = [{scale = [1, 2, 4]}, {translate = [1, 2, 3]}]
""")
    obj = scene.objects[0]
    block = layouts.pack_object(scene, obj)
    clip = scene.clip_from_world() @ obj.world_from_object
    assert (layouts.matrix(block, "clip_from_object") == clip.astype(np.float32)).all()
    normal = layouts.matrix(block, "normal_from_object")[:3, :3]
    assert normal == pytest.approx(np.diag([1, 0.5, 0.25]))
    # Column-major in memory: the translation sits in the fourth column = elements 12..14.
    assert list(block["world_from_object"][0].ravel()[12:15]) == [1, 2, 3]
