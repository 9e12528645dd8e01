"""The blend multiply sweep (docs/transparency.md, "Measured"): every (value, alpha) pair of UNORM8 blended
by lavapipe over a known background, for tests/test_blend.py and benchmarks/blend_multiply.py.

A 256 x 256 screen quad whose fragment shader (tests/shaders/blend_sweep.frag) writes red = column / 255,
green = (255 - column) / 255 and alpha = row / 255, which the UNORM8 conversion turns into exactly the
column, 255 - column and the row; the material's opacity makes it transparent (the custom shader writes
its own alpha). `expected` is what reference/blend.py computes for the same pixels.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from renderer.scene.builder import SceneBuilder

SHADER = Path(__file__).parent / "shaders" / "blend_sweep.frag"
SIZE = 256


def scene(background: tuple[float, float, float, float], blend: str = "alpha"):
    """The sweep over `background` (levels 0-255 / 255), blended as `blend`."""
    quad = [[0, 0, 0.5], [SIZE, 0, 0.5], [SIZE, SIZE, 0.5], [0, 0, 0.5], [SIZE, SIZE, 0.5], [0, SIZE, 0.5]]
    return (SceneBuilder().output(width=SIZE, height=SIZE, background=list(background))
            .camera(projection="screen")
            .material(name="sweep", opacity=0.5, blend=blend)
            .object(vertices=quad, material="sweep", fragment=str(SHADER)).build())


def source() -> np.ndarray:
    """(256, 256, 4) the UNORM8 color the shader writes at each pixel (row = alpha, column = value)."""
    column = np.broadcast_to(np.arange(SIZE, dtype=np.uint8)[None, :], (SIZE, SIZE))
    row = np.broadcast_to(np.arange(SIZE, dtype=np.uint8)[:, None], (SIZE, SIZE))
    return np.stack([column, 255 - column, np.zeros_like(column), row], axis=-1)


def expected(background_levels, blend: str, exact: bool) -> np.ndarray:
    """(256, 256, 4) what reference/blend.py gives for the sweep over a background of these levels."""
    from reference import blend as blending

    src = source().reshape(-1, 4)
    stored = np.broadcast_to(np.asarray(background_levels, np.uint8), src.shape)
    return blending.blend(src, np.ascontiguousarray(stored), blend, exact).reshape(SIZE, SIZE, 4)


def levels(background) -> np.ndarray:
    """The background's stored UNORM8 levels (the clear value's conversion, as the reference encodes it)."""
    from reference import output

    return output.encode(np.asarray([background], np.float32), "rgba8")[0]


def render(background, blend: str = "alpha", driver: str | None = None) -> np.ndarray:
    from renderer import api

    return api.render(scene(background, blend), driver=driver)
