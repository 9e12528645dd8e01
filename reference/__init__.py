"""The numpy reference pipeline: the same stages as the Vulkan backend, as executable spec.

`render(scene)` returns the (H, W, 4) image the Vulkan backend would (uint8 for rgba8, float16 for
rgba16f, float32 for rgba32f); `render_stages(scene)` also returns the intermediates a stage-by-stage
comparison needs (`Stages`: vertex outputs and clipped window coordinates per object, coverage,
varyings, fragment color, depth, stored samples, image).

One module per stage of renderer/stages.py, in the spec's order: vertex and fragment are the shader
twins (shaders.py: mesh.vert, mesh.frag, lighting.glsl), assembly, clip, viewport, rasterize (with
culling), interpolate, depth (the per-sample operations), resolve, output (the attachment's
format); pipeline runs them in order. rules.py holds where lavapipe generations differ, gallivm.py
lavapipe's built-in functions. Only the Vulkan package imports the Vulkan binding; this package needs
numpy alone.
"""

from __future__ import annotations

import numpy as np

from renderer.scene.model import Scene
from renderer.scene.prepared import PreparedScene

from .pipeline import Stages, render_stages

__all__ = ["Stages", "render", "render_stages"]


def render(scene: Scene | PreparedScene, precision: str = "fp32") -> np.ndarray:
    """The final image of a scene or a prepared scene; the shader twins compute in float32 ("fp32") or
    float64 ("fp64")."""
    return render_stages(scene, precision, keep=False).image
