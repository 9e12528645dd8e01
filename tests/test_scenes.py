"""Every demo scene in scenes/: renders with zero validation messages, and matches its golden.

Goldens (tier: goldens) are lavapipe images in tests/goldens/, written only on purpose with
`scripts/test.sh --update-goldens`; the rendering environment is recorded beside each one and a
failing comparison leaves actual, expected and heatmap images in tests/results/.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from renderer.scene import load_scene

pytestmark = pytest.mark.goldens  # the test tier (tests/conftest.py: every test has one)

SCENES = sorted((Path(__file__).resolve().parent.parent / "scenes").glob("*.toml"))


@pytest.fixture(params=SCENES, ids=[p.stem for p in SCENES])
def scene(request):
    return load_scene(request.param)


def test_there_are_enough_demo_scenes():
    assert len(SCENES) >= 8


def test_scene_renders_something_with_zero_validation_messages(vulkan, scene):
    result = vulkan.render(scene)
    image = result.image
    assert image.shape == (scene.output.height, scene.output.width, 4)
    background = np.asarray(scene.output.background) * 255
    drawn = np.abs(image[..., :3].astype(float) - background[:3]).max(axis=-1) > 2
    assert drawn.mean() > 0.005, "nothing visible was drawn"
    assert result.stats["triangles"] > 0 or any(not o.mesh.topology.startswith("triangle") for o in scene.objects)


def test_scene_matches_its_golden(vulkan, scene, golden_image):
    # One level of slack for a different CPU under the same Mesa; no pixel may exceed it.
    golden_image.check(vulkan.render(scene).image, name=f"scenes/{scene.path.rsplit('/', 1)[-1][:-5]}",
                       threshold=1, max_bad=0)
