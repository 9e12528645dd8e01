"""Every demo scene in scenes/: renders with zero validation messages, and matches its golden (within one
level; on another lavapipe generation than the golden's, also within the difference the reference computes
between the two generations' rules, pixel by pixel).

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
GOLDENS = Path(__file__).resolve().parent / "goldens" / "scenes"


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


def _rule_change(vulkan, scene, stem: str, image: np.ndarray):
    """Where this driver's image may differ from a golden recorded on another lavapipe generation, and by how
    much: the reference rendered under the golden's rule set and under this driver's (reference/rules.py), per
    pixel and channel |one - other| + 1. None when the image is within the one level anyway, or the two
    generations follow the same rules."""
    import json

    from PIL import Image

    import reference
    from reference import rules

    golden = GOLDENS / f"{stem}.png"
    if not golden.exists():
        return None
    expected = np.asarray(Image.open(golden).convert("RGBA"), dtype=np.int16)
    if expected.shape != image.shape or np.abs(expected - image).max() <= 1:
        return None
    environment = json.loads((GOLDENS / f"{stem}.json").read_text())["environment"]["renderer"]
    recorded = environment.get("mesa_version") or environment["driver_info"]  # records before mesa_version
    theirs, ours = rules.for_version(recorded), rules.for_renderer(vulkan)
    if theirs == ours:
        return None
    renders = []
    for generation in (theirs, ours):
        with rules.using(generation):
            renders.append(reference.render(scene, scene.render.precision).astype(np.int16))
    return np.abs(renders[0] - renders[1]) + 1, expected


def test_scene_matches_its_golden(vulkan, scene, golden_image):
    """One level of slack for a different CPU under the same Mesa; no pixel may exceed it. On another
    lavapipe generation a pixel may also differ by what the reference computes for that generation's rules
    against the golden's: that bound, worked out per pixel, is checked here and those pixels masked there."""
    stem = scene.path.rsplit("/", 1)[-1][:-5]
    image = vulkan.render(scene).image
    change = _rule_change(vulkan, scene, stem, image)
    mask = None
    if change is not None:
        bound, expected = change
        moved = (bound > 1).any(axis=-1)
        beyond = np.abs(expected - image) > bound
        assert not beyond.any(), (f"{stem}: {int(beyond.any(axis=-1).sum())} pixel(s) differ from the golden by more "
                                  "than the rule change between the two lavapipe generations explains")
        mask = moved.astype(np.uint8) * 255
    golden_image.check(image, name=f"scenes/{stem}", threshold=1, max_bad=0, mask=mask)
