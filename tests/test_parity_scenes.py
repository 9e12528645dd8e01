"""Parity: the numpy reference against lavapipe on every demo scene (tier: parity).

Coverage (which object wins each sample, via an unlit probe render) must be identical, and so must every
pixel's color: the README's claim (the reference follows lavapipe's float32 order, pow, inversesqrt and
UNORM conversion, on both Mesa generations).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from renderer.errors import InputError
from renderer.parity import compare_backends
from renderer.scene import load_scene, parse_scene

pytestmark = pytest.mark.parity  # the test tier (tests/conftest.py: every test has one)

SCENES = sorted((Path(__file__).resolve().parent.parent / "scenes").glob("*.toml"))


@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_reference_matches_lavapipe_on_every_scene(vulkan, path):
    result = compare_backends(load_scene(path), vulkan)
    assert result["coverage_mismatches"] == 0, result["coverage_mismatch_pixels"][:10]
    assert result["max_level_difference"] == 0 and result["pixels_differing"] == 0
    assert result["fraction_exact"] == 1.0


def test_custom_shader_without_a_twin_is_a_clear_error(tmp_path):
    import reference

    (tmp_path / "c.frag").write_text("void main() { out_color = vec4(1.0); }\n")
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
fragment = "c.frag"
""", "s.toml", base_dir=tmp_path)
    with pytest.raises(InputError) as info:
        reference.render(scene)
    assert info.value.key == "objects[0].twin" and "no numpy twin" in info.value.message
