"""Speed-related behavior that must hold, checked without timing anything (tier: unit).

Speed itself is shown by benchmarks (renderer bench, benchmarks/); these tests pin what the speed work
relies on: re-submitting a recorded frame costs no memory, sequences give the same images as single
renders, images handed back stay valid.
"""

from __future__ import annotations

import re

import numpy as np

from renderer.scene import parse_scene
from tests.conftest import ROOT

SPECULAR_SCENE = """
[output]
width = 64
height = 64
[camera]
projection = "perspective"
eye = [0, 0, 3]
target = [0, 0, 0]
fov_y = 45
near = 0.1
far = 10
[[lights]]
type = "point"
position = [2, 2, 3]
[[materials]]
name = "m"
diffuse = [0.8, 0.3, 0.2]
specular = [0.5, 0.5, 0.5]
[[objects]]
mesh = "sphere"
subdivisions = 8
material = "m"
shading = "{shading}"
"""


def _rss_kib() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 1024


def test_resubmitting_a_specular_frame_does_not_grow_memory(vulkan):
    """lavapipe 22.3 leaked ~0.5 MiB per re-submit when a fragment shader read a vector at byte 0 of the
    frame block (camera_position, for every specular term): 40 re-submits grew RSS by ~22 MiB."""
    for shading in ("phong", "blinn"):
        frame = vulkan.prepare(parse_scene(SPECULAR_SCENE.format(shading=shading), "<test>"))
        try:
            out = frame.submit().image
            for _ in range(10):
                frame.submit(out=out)
            before = _rss_kib()
            for _ in range(40):
                frame.submit(out=out)
            grown = _rss_kib() - before
        finally:
            frame.destroy()
        assert grown < 4096, f"{shading}: RSS grew {grown:.0f} KiB over 40 re-submits"


def test_no_shader_reads_the_guard_member():
    """Byte 0 of the frame block stays unread (see renderer/layouts.py); a shader reading it brings the leak back."""
    from renderer import layouts

    assert layouts.FRAME_BLOCK.members[0][0] == "lavapipe_guard"
    sources = [p for p in (ROOT / "shaders").glob("*.glsl") if p.name != "uniforms.glsl"]
    sources += list((ROOT / "shaders").glob("mesh.*")) + list((ROOT / "scenes" / "shaders").glob("*"))
    assert sources
    for path in sources:
        assert not re.search(r"\blavapipe_guard\b", path.read_text()), path
