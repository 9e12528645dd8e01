"""Python entry points: render a scene file to an array, and describe the rendering environment.

`render_file` is what the CLI, the pytest plugin and the benchmarks call. The
backend is chosen by name; the Vulkan package is imported only when used, and the
reference only when asked for.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import InputError
from .scene import Scene, load_scene

BACKENDS = ("vulkan", "reference")


def render_scene(scene: Scene, backend: str = "vulkan", validation: bool = False):
    """Render `scene`; returns (image, details) where details has the variant key and stats."""
    if backend == "vulkan":
        from .vulkan import VulkanRenderer

        with VulkanRenderer(validation=validation) as renderer:
            result = renderer.render(scene)
            details = {"key": result.key, "stats": result.stats,
                       "validation_messages": list(renderer.validation_messages)}
        return result.image, details
    if backend == "reference":
        try:
            import reference
        except ImportError as exc:
            raise InputError(f"the reference backend is not available: {exc}") from None
        from .scene.geometry import prepare
        from .scene.variant import frame_key, pipeline_key

        keys = [pipeline_key(scene, obj, prepare(obj)) for obj in scene.objects]
        return reference.render(scene), {"key": frame_key(scene, keys), "stats": {}, "validation_messages": []}
    raise InputError(f"unknown backend '{backend}' (backends: {', '.join(BACKENDS)})")


def render_file(path: str | Path, backend: str = "vulkan", overrides: dict | None = None) -> np.ndarray:
    """The image of the scene file at `path`: (H, W, 4) uint8 for rgba8, float16/float32 otherwise."""
    image, _ = render_scene(load_scene(path, overrides), backend)
    return image


def environment() -> dict:
    """Where images come from: device, driver (Mesa, LLVM), binding, CPU. Recorded beside goldens."""
    from .vulkan.context import VulkanContext

    with VulkanContext() as ctx:
        return ctx.device_info()
