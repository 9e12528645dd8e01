"""renderer: offscreen Vulkan/GLSL rendering on lavapipe, with a numpy reference pipeline.

The Python API (documented in docs/api.md): `render(scene, **options) -> numpy array`, `Session` for
many frames, `compare(scene, **options) -> report dict`, `SceneBuilder` for scenes built in code,
and the errors `InputError` / `RenderError`. Everything is imported on first use, so `import renderer`
(and the CLI's start) stays cheap.
"""

from __future__ import annotations

_EXPORTS = {
    "render": ("renderer.public", "render"),
    "Session": ("renderer.public", "Session"),
    "SceneBuilder": ("renderer.scene.builder", "SceneBuilder"),
    "prepare": ("renderer.public", "prepare"),
    "InputError": ("renderer.errors", "InputError"),
    "RenderError": ("renderer.errors", "RenderError"),
}
__all__ = [*_EXPORTS, "compare"]


def __getattr__(name: str):
    import importlib

    if name == "compare":
        # The module renderer.compare, which is callable: renderer.compare(scene, **options) is the API's
        # compare (renderer/compare.py makes its module object callable), renderer.compare.compare_scene the
        # stage-by-stage comparison. Importing it also binds the package attribute, so this runs once.
        return importlib.import_module("renderer.equivalence")
    if name not in _EXPORTS:
        raise AttributeError(f"module 'renderer' has no attribute '{name}'")
    module, attribute = _EXPORTS[name]
    value = getattr(importlib.import_module(module), attribute)
    globals()[name] = value
    return value
