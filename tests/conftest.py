"""Shared fixtures: one lavapipe renderer per test session, validation on, zero messages demanded.

RENDERER_VALIDATION=1 (set by scripts/test.sh) turns the validation layer on; every test
that renders through `vulkan` fails if the layer said anything during it.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
VALIDATION = os.environ.get("RENDERER_VALIDATION", "1") != "0"


@pytest.fixture(scope="session")
def _session_renderer():
    from renderer.vulkan import VulkanRenderer

    renderer = VulkanRenderer(validation=VALIDATION)
    yield renderer
    renderer.close()
    assert renderer.validation_messages == [], renderer.validation_messages


@pytest.fixture(scope="session", autouse=True)
def _reference_rules(_session_renderer):
    """Every reference render of the run (subprocesses too) follows the rules of the generation of the
    driver under test (reference/rules.py), as renderer compare does by itself."""
    from reference import rules

    os.environ["RENDERER_REFERENCE_RULES"] = rules.for_renderer(_session_renderer).name


@pytest.fixture
def vulkan(_session_renderer):
    """The session's VulkanRenderer; the test fails on any validation message it caused."""
    before = len(_session_renderer.validation_messages)
    yield _session_renderer
    new = _session_renderer.validation_messages[before:]
    assert new == [], f"validation messages: {new}"


@pytest.fixture
def render(vulkan):
    """render(toml_text or Scene) -> image, with the session renderer."""
    from renderer.scene import Scene, parse_scene

    def _render(scene, **kwargs):
        if not isinstance(scene, Scene):
            scene = parse_scene(scene, "<test>", base_dir=ROOT / "scenes")
        return vulkan.render(scene, **kwargs).image

    return _render
