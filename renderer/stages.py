"""The pipeline's stages in the Vulkan spec's order: one vocabulary for both executors, compare and the docs.

Nothing runs here; the names are what reference/'s modules, `reference.Stages`, the Vulkan backend's
recording phases (renderer/vulkan/backend.py `Frame._record`) and `renderer compare` (equivalence.STAGE_OF)
call the stages; reference/ names its modules after them. Each entry: name, the spec's chapter, the
reference module (or, for the shader stages, the mesh.vert / mesh.frag twin in reference/shaders.py).
"""

from __future__ import annotations

PIPELINE = (
    ("vertex", "Shaders: vertex shader", "shaders.mesh_vert"),
    ("assembly", "Drawing: primitive topologies", "assembly"),
    ("clip", "Fixed-function vertex post-processing: primitive clipping", "clip"),
    ("viewport", "Fixed-function vertex post-processing: controlling the viewport", "viewport"),
    ("rasterize", "Rasterization (with basic polygon culling)", "rasterize"),
    ("interpolate", "Rasterization: barycentric interpolation", "interpolate"),
    ("fragment", "Shaders: fragment shader", "shaders.mesh_frag"),
    ("depth", "Fragment operations: the per-sample depth test and color write", "depth"),
    ("blend", "Fragment operations: blending, the per-sample color operation of transparent objects", "blend.blend"),
    ("resolve", "Render pass: multisample resolve", "resolve"),
    ("output", "The color attachment's format; the image read back", "output"),
)
STAGES = tuple(name for name, _, _ in PIPELINE)
