"""renderer: offscreen Vulkan/GLSL rendering on lavapipe, with a numpy reference pipeline.

The Python API (renderer/api.py, documented in docs/api.md): `render(scene, **options) -> numpy array`,
`Session` for many frames, `compare(scene, **options) -> report dict`, `prepare(scene)` for a scene
prepared once, `batch(spec_or_jobs, **options) -> job records` on Dask, `SceneBuilder` for scenes built in
code, the errors `InputError` (with its Python kinds
`InputTypeError`, `InputValueError`) / `RenderError`, and `__version__`.
Each name is imported on first use, so `import renderer` (and the CLI's start) stays cheap.
"""

from __future__ import annotations

_EXPORTS = {
    "render": "renderer.api",
    "Session": "renderer.api",
    "compare": "renderer.api",
    "prepare": "renderer.api",
    "batch": "renderer.batching.python",
    "SceneBuilder": "renderer.scene.builder",
    "InputError": "renderer.errors",
    "RenderError": "renderer.errors",
}
_EXPORTS.update(InputTypeError="renderer.errors", InputValueError="renderer.errors")
__all__ = list(_EXPORTS)


def __getattr__(name: str):
    import importlib

    if name == "__version__":
        from importlib.metadata import PackageNotFoundError, version

        try:
            value = version("renderer")
        except PackageNotFoundError:  # a checkout run without installing it
            value = "0+unknown"
        globals()[name] = value
        return value
    if name not in _EXPORTS:
        raise AttributeError(f"module 'renderer' has no attribute '{name}'")
    value = getattr(importlib.import_module(_EXPORTS[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    # The API's names, before their first use has bound them, and the module's own; help() lists from here.
    return sorted({*globals(), *__all__, "__version__"} - {"annotations"})
