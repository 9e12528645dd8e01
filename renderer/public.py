"""The documented Python API: `renderer.render`, `renderer.Session`, `renderer.compare`, `renderer.SceneBuilder`,
`renderer.prepare`.

Takes a scene as a path to a TOML file, a `SceneBuilder` (a scene built in code), a built `Scene` or a
`PreparedScene` (`renderer.prepare`: its geometry, keys and uniform blocks made once, for many renders),
plus the command line's options as keyword arguments; hands back numpy arrays (H, W, 4: uint8 for
rgba8, float16 / float32 for the float formats) or, for `compare`, the comparison's JSON report as a
dict. Errors are the CLI's: `InputError` (bad input, with file, line and key) and `RenderError`.
Built on `renderer.api.RenderSession`; the Vulkan package is imported on the first render only.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator

from .errors import InputError, RenderError


def resolve_scene(scene, overrides: dict | None = None, defines: dict | None = None,
                  include_dirs: list | None = None, width: int | None = None, height: int | None = None,
                  samples: int | None = None, precision: str | None = None):
    """A path, a SceneBuilder or a Scene -> a validated Scene, with the options applied as the CLI applies
    them (--set, -D, -I, --width, --height, --samples, --precision); a PreparedScene is taken as it is."""
    from .scene import Scene, load_scene
    from .scene.builder import SceneBuilder
    from .scene.prepared import PreparedScene

    overrides = dict(overrides or {})
    for name, value in (("output.width", width), ("output.height", height), ("output.samples", samples),
                        ("render.precision", precision)):
        if value is not None:
            overrides[name] = value
    if isinstance(scene, str | os.PathLike):
        return load_scene(scene, overrides, dict(defines or {}), list(include_dirs or []))
    if isinstance(scene, SceneBuilder):
        return scene.build(overrides, defines, include_dirs)
    if isinstance(scene, Scene | PreparedScene):
        if overrides or defines or include_dirs:
            raise InputError("a built Scene is already validated: pass the path or the SceneBuilder to change it "
                             "with overrides, defines, include_dirs, width, height, samples or precision")
        return scene
    raise InputError(f"a scene is a path, a SceneBuilder, a Scene or a PreparedScene, not {type(scene).__name__}")


def prepare(scene, **options):
    """The scene (as `render` takes it) prepared once: per object its geometry, pipeline key and packed
    uniform block, and the frame's key and block (renderer/scene/prepared.py). `render`, `Session.render`
    and `compare` take it and do not prepare the geometry again."""
    from .scene.prepared import as_prepared

    return as_prepared(resolve_scene(scene, **options))


class Session:
    """One renderer kept open for many frames (a device, compiled pipelines, caches).

        with renderer.Session() as session:
            for image in session.frames("scenes/wobble.toml", 24, orbit=90):
                ...

    `details` holds what the last render reported: the variant `key`, `stats` (pipelines built, SPIR-V
    compiled) and `ms`."""

    def __init__(self, backend: str = "vulkan", validation: bool = False):
        from .api import RenderSession

        self._session = RenderSession(backend, validation)
        self.details: dict = {}

    def render(self, scene, **options):
        """The image of `scene` (a path, a SceneBuilder, a Scene or a PreparedScene); options as
        `renderer.render`'s."""
        return self._render(resolve_scene(scene, **options))

    def frames(self, scene, frames: int, orbit: float = 0.0, fps: float = 30.0, **options) -> Iterator:
        """The images of a turntable sequence, frame 0 to frames - 1, as `renderer render --frames N --orbit
        DEGREES --fps F` renders them (the camera turns by orbit * frame / frames about its up axis)."""
        if isinstance(frames, bool) or not isinstance(frames, int) or frames < 1:
            raise InputError(f"frames must be a positive integer, got {frames!r}")
        for name, value, low in (("orbit", orbit, None), ("fps", fps, 0.0)):
            if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value) or (
                    low is not None and not value > low):
                raise InputError(f"{name} must be a finite number{'' if low is None else ' > 0'}, got {value!r}")
        base = resolve_scene(scene, **options)
        base = getattr(base, "scene", base)  # a PreparedScene: each frame is another scene (other uniforms)
        for frame in range(frames):
            yield self._render(base.at_frame(frame, frames, orbit, fps))

    def _render(self, scene):
        image, details = self._session.render(scene)
        if details["validation_messages"]:
            messages = details["validation_messages"]
            raise RenderError(f"{len(messages)} validation message(s); first: {messages[0]}")
        self.details = details
        return image

    def close(self):
        self._session.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def render(scene, *, backend: str = "vulkan", validation: bool = False, **options):
    """Render once: the (H, W, 4) numpy image of `scene` (a path, a SceneBuilder or a Scene).

    Options: overrides ({"materials.0.shininess": 64}, as --set), defines ({"BANDS": 4}, as -D),
    include_dirs (as -I), width, height, samples, precision; backend "vulkan" or "reference";
    validation (the Vulkan validation layer; any message raises RenderError)."""
    with Session(backend, validation) as session:
        return session.render(scene, **options)


def compare(scene, *, validation: bool = False, **options) -> dict:
    """`renderer compare` as a function: lavapipe against the numpy reference, stage by stage. Returns the
    report the CLI writes with --report (`equivalent`, `stages`, `environment`, `figures`, `scene`)."""
    from .equivalence import check_comparable, compare_scene
    from .vulkan import VulkanRenderer

    resolved = resolve_scene(scene, **options)
    check_comparable(getattr(resolved, "scene", resolved))  # a PreparedScene holds its Scene
    with VulkanRenderer(validation=validation) as vulkan:
        result = compare_scene(resolved, vulkan)
        messages = list(vulkan.validation_messages)
    if messages:
        raise RenderError(f"{len(messages)} validation message(s); first: {messages[0]}")
    report = result.report()
    report["equivalent"] = result.equivalent
    report["scene"] = getattr(resolved, "scene", resolved).path
    return report
