"""renderer: offscreen Vulkan/GLSL rendering on lavapipe, with a numpy reference pipeline.

The Python API (documented in docs/api.md): `render(scene, **options) -> numpy array`, `Session` for
many frames, `compare(scene, **options) -> report dict`, `SceneBuilder` for scenes built in code,
and the errors `InputError` / `RenderError`. Everything is imported on first use, so `import renderer`
(and the CLI's start) stays cheap.
"""

from __future__ import annotations

import sys
import types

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
    if name not in _EXPORTS:
        raise AttributeError(f"module 'renderer' has no attribute '{name}'")
    import importlib

    module, attribute = _EXPORTS[name]
    value = getattr(importlib.import_module(module), attribute)
    globals()[name] = value
    return value


class _CompareEntry:
    """`renderer.compare` is both the function of the API and the package's compare module: calling it runs
    `renderer.public.compare`; any attribute is the module's (`renderer.compare.compare_scene`)."""

    def __call__(self, scene, **options) -> dict:
        from .public import compare

        return compare(scene, **options)

    def _module(self):
        import importlib

        return importlib.import_module("renderer.compare")

    def __getattr__(self, name):
        return getattr(self._module(), name)

    def __setattr__(self, name, value):
        setattr(self._module(), name, value)

    def __delattr__(self, name):
        delattr(self._module(), name)

    def __dir__(self):
        return dir(self._module())

    def __repr__(self) -> str:
        return "<function renderer.compare (and the module renderer.compare)>"


class _Package(types.ModuleType):
    # Importing the submodule renderer.compare sets the package attribute `compare` to the module; this
    # property keeps the callable entry there instead (the module stays in sys.modules and behind it).
    @property
    def compare(self):
        return _COMPARE

    @compare.setter
    def compare(self, module):
        pass


_COMPARE = _CompareEntry()
sys.modules[__name__].__class__ = _Package
