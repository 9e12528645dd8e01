"""The Python API (docs/api.md): `render`, `Session`, `compare`, `prepare`; `renderer` re-exports them.

Takes a scene as a path to a TOML file, a `SceneBuilder` (a scene built in code), a built `Scene` or a
`PreparedScene` (`prepare`: its geometry, keys and uniform blocks made once, for many renders), plus the
command line's options as keyword arguments; hands back numpy arrays (H, W, 4: uint8 for rgba8,
float16 / float32 for the float formats) or, for `compare`, the comparison's JSON report as a dict. Errors
are the CLI's: `InputError` (bad input, with file, line and key) and `RenderError`.

`Session` is the one renderer kept open across renders, for users and for the project's own callers (the
CLI's render and watch, sequences, the pytest plugin, batch workers), which take `render_details` (the
image and what the render reported) and `render_sequence`. The Vulkan package is imported on the first
Vulkan render only, the reference on the first reference render only.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Iterable, Iterator

import numpy as np

from .errors import InputError, RenderError, input_error, python_caller, refuse_unexpected_keywords

BACKENDS = ("vulkan", "reference")
# A Session keeps its last frames for the next render only up to this size of color targets: a frame that
# large takes long enough to render that rebuilding it costs little, and an idle session should not hold
# a gigabyte (8192x8192 rgba32f).
KEEP_FRAME_BYTES = 64 << 20
OPTIONS = ("overrides", "defines", "include_dirs", "width", "height", "samples", "precision")


def _check_options(function: str, options: dict, allowed=OPTIONS):
    refuse_unexpected_keywords(function, options, allowed)


def _resolve_scene(scene, overrides: dict | None = None, defines: dict | None = None,
                   include_dirs: list | None = None, width: int | None = None, height: int | None = None,
                   samples: int | None = None, precision: str | None = None):
    """A path, a SceneBuilder or a Scene -> a validated Scene, with the options applied as the CLI applies
    them (--set, -D, -I, --width, --height, --samples, --precision); a PreparedScene is taken as it is.
    Errors in the options name the user's call (file and line), not the command line."""
    from .scene import Scene, load_scene
    from .scene.builder import SceneBuilder, options
    from .scene.prepared import PreparedScene

    origin = python_caller()
    overrides, defines, include_dirs = options(overrides, defines, include_dirs, origin)
    for name, value in (("output.width", width), ("output.height", height), ("output.samples", samples),
                        ("render.precision", precision)):
        if value is not None:
            overrides[name] = options({name: value}, None, None, origin)[0][name]
    if isinstance(scene, str | os.PathLike):
        return load_scene(scene, overrides, defines, include_dirs, options_origin=origin)
    if isinstance(scene, SceneBuilder):
        return scene.build(overrides, defines, include_dirs, _origin=origin)
    if isinstance(scene, Scene | PreparedScene):
        if overrides or defines or include_dirs:
            raise input_error("a built Scene is already validated: pass the path or the SceneBuilder to change "
                              "it with overrides, defines, include_dirs, width, height, samples or precision",
                              *origin)
        return scene
    raise input_error(f"a scene is a path, a SceneBuilder, a Scene or a PreparedScene, not "
                      f"{type(scene).__name__}", *origin, key="scene", python=TypeError)


_driver_opened: list = []  # the ICD json this process's first Vulkan instance read: one driver per process


def _select_driver(driver: str | None):
    """`driver=` ("system", a project driver's name, an ICD json): chosen before the process's first Vulkan
    instance; another one later is refused (two lavapipes cannot share a process)."""
    from . import drivers

    if driver is None:
        return
    if not isinstance(driver, str | os.PathLike):
        raise input_error(f"must be a driver name or an ICD json path, not {type(driver).__name__}",
                          *python_caller(), key="driver", python=TypeError)
    try:
        wanted = drivers.resolve(os.fspath(driver), "driver")
    except InputError as exc:
        raise input_error(exc.message.removeprefix("driver: "), *python_caller(), key="driver") from None
    if _driver_opened and os.path.realpath(_driver_opened[0]) != os.path.realpath(wanted):
        raise input_error(f"this process already renders with {_driver_opened[0]}; one driver per process "
                          "(start another process for another driver)", *python_caller(), key="driver")
    drivers.select(os.fspath(driver), "driver")


def _raise_on_validation_messages(messages: list):
    if messages:
        raise RenderError(f"{len(messages)} validation message(s); first: {messages[0]}")


def prepare(scene, **options):
    """The scene (as `render` takes it) prepared once: per object its geometry, pipeline key and packed
    uniform block, and the frame's key and block (renderer/scene/prepared.py). `render`, `Session.render`
    and `compare` take it and do not prepare the geometry again."""
    from .scene.prepared import as_prepared

    _check_options("prepare", options)
    return as_prepared(_resolve_scene(scene, **options))


class Session:
    """One renderer kept open for many frames (a device, compiled pipelines, caches).

        with renderer.Session() as session:
            for image in session.frames("scenes/wobble.toml", 24, orbit=90):
                ...

    `details` holds what the last render reported: the variant `key`, `stats` (pipelines built, SPIR-V
    compiled), `ms`, `validation_messages`, `shader_files` and the `prepared` scene. The session keeps its
    last recorded frames (two: a sequence's in flight) and reuses them, rewriting only uniforms, for the
    next render of the same geometry and variant: the same prepared scene again, `prepared.update(...)`,
    `scene.at_frame(...)`. `keep_frame`: also for a scene loaded again from its files (meshes compared by
    content, shaders looked up again: renderer watch)."""

    def __init__(self, backend: str = "vulkan", validation: bool = False, keep_frame: bool = False,
                 driver: str | None = None):
        if backend not in BACKENDS:
            raise input_error(f"unknown backend {backend!r} (backends: {', '.join(BACKENDS)})", *python_caller(),
                              key="backend")
        _select_driver(driver)
        self.backend = backend
        self.validation = validation
        self.keep_frame = keep_frame
        self.details: dict = {}
        self._frames: list = []  # recorded frames kept for the next render (at most two: a sequence's in flight)
        self._vulkan = None

    def render(self, scene, outputs=None, **options) -> np.ndarray | dict:
        """The image of `scene` (a path, a SceneBuilder, a Scene or a PreparedScene), or with `outputs` the
        dict of those outputs; options as `renderer.render`'s. Any validation message raises RenderError."""
        _check_options("render", options)
        from .scene import Scene
        from .scene.prepared import PreparedScene

        origin = None
        if outputs is not None:  # the caller's line is looked up only for what may refuse (~50 us a frame)
            from .outputs import check_outputs, check_scene

            origin = python_caller()
            outputs = check_outputs(outputs, origin)
        if options or not isinstance(scene, Scene | PreparedScene):  # a built scene is taken as it is
            scene = _resolve_scene(scene, **options)
        if outputs is not None:
            check_scene(getattr(scene, "scene", scene), outputs, origin)
        image, details = self.render_details(scene, outputs)
        _raise_on_validation_messages(details["validation_messages"])
        self.details = details
        return image

    def frames(self, scene, frames, orbit: float = 0.0, fps: float = 30.0, outputs=None,
               **options) -> Iterator:
        """The images of a sequence, prepared once, only the uniforms rewritten, two frames in flight.

        `frames` an integer N: the turntable `renderer render --frames N --orbit DEGREES --fps F` renders
        (the camera turns by orbit * frame / frames about its up axis). `frames` an iterable of per-frame
        updates, each a dict of `PreparedScene.update`'s keywords ({"poses": {"ball": matrix}, "camera":
        {...}}): frame i is the scene after updates 0 to i (what an update does not name stays as the
        last one left it; `scene`, if prepared, is not changed). The iterable is read one frame ahead of
        the images handed out. Each image is a new array the caller may keep. With `outputs`, each frame's
        dict of outputs (renderer.render's), rendered one frame at a time."""
        _check_options("frames", options)
        if outputs is not None:
            from .outputs import check_outputs

            outputs = check_outputs(outputs, python_caller())
        kind_ok = isinstance(frames, int | Iterable) and not isinstance(frames, bool | str | dict)
        if not kind_ok or (isinstance(frames, int) and frames < 1):
            raise input_error(f"frames must be a positive integer or an iterable of per-frame updates (dicts), "
                              f"got {frames!r}", *python_caller(), key="frames",
                              python=ValueError if kind_ok else TypeError)
        for name, value, low in (("orbit", orbit, None), ("fps", fps, 0.0)):
            number = not isinstance(value, bool) and isinstance(value, int | float)
            if not number or not math.isfinite(value) or (low is not None and not value > low):
                raise input_error(f"{name} must be a finite number{'' if low is None else ' > 0'}, got {value!r}",
                                  *python_caller(), key=name, python=ValueError if number else TypeError)
        from .scene.prepared import as_prepared

        base = as_prepared(_resolve_scene(scene, **options))
        if isinstance(frames, int):
            scenes = (base.with_scene(base.scene.at_frame(i, frames, orbit, fps)) for i in range(frames))
        else:
            if orbit:
                raise input_error("orbit turns a turntable of N frames: give frames as an integer, or the camera "
                                  "in each update", *python_caller(), key="orbit")
            scenes = _updated_frames(base, frames)
        if outputs is not None:  # the outputs' frames are not kept between frames: one render each
            for prepared in scenes:
                yield self.render(prepared, outputs)
            return
        for image, details in self.render_sequence(scenes):
            _raise_on_validation_messages(details["validation_messages"])
            self.details = details
            yield image

    def render_details(self, scene, outputs: tuple[str, ...] | None = None) -> tuple[np.ndarray | dict, dict]:
        """(image, details) of a validated `Scene` or `PreparedScene`, validation messages reported in
        `details` and not raised (the CLI, the pytest plugin and batch workers word them themselves).
        `outputs` (checked names, renderer/outputs.py): (the dict of those outputs, details)."""
        from .scene.prepared import PreparedScene

        t0 = time.perf_counter()
        prepared = scene if isinstance(scene, PreparedScene) else None  # its geometry is not prepared again
        scene = prepared.scene if prepared is not None else scene
        if outputs is not None:
            image, details = self._render_outputs(prepared or scene, scene, outputs)
        elif self.backend == "vulkan":
            vulkan = self._open_vulkan()
            before = len(vulkan.validation_messages)
            # The last frame is kept: rendering the same scene again, another frame of it (at_frame, a
            # PreparedScene.update) or, with keep_frame, the scene loaded again rewrites only its uniforms.
            frame = self._frames.pop() if self._frames else None
            try:
                reused = frame is not None and frame.update(prepared or scene, reloaded=self.keep_frame)
            except BaseException:  # the scene refused (geometry out of range): the frame is freed, not lost
                frame.destroy()
                raise
            if frame is not None and not reused:
                frame.destroy()
                frame = None
            if frame is None:
                frame = vulkan.prepare(prepared or scene)
            try:
                result = frame.submit()
            except BaseException:
                frame.destroy()
                raise
            self._frames.append(frame)
            self._trim_frames()
            details = {"key": result.key, "stats": result.stats,
                       "validation_messages": vulkan.validation_messages[before:],
                       "shader_files": frame.shader_dependencies, "prepared": frame.prepared}
            image = result.image
        else:
            try:
                import reference
            except ImportError as exc:
                raise InputError(f"the reference backend is not available: {exc}") from None
            from .scene.prepared import prepare_scene

            prepared = (prepared or prepare_scene(scene)).with_capture(False)
            image = reference.render(prepared, scene.render.precision)
            details = {"key": prepared.key, "stats": {}, "validation_messages": [],
                       "shader_files": set(), "prepared": prepared}
        details["ms"] = (time.perf_counter() - t0) * 1e3
        return image, details

    def _render_outputs(self, prepared, scene, outputs: tuple[str, ...]) -> tuple[dict, dict]:
        """The outputs' dict: a frame that keeps only what they need (the depth attachment; an attachment
        each for ids and normals), made for this render and freed after it."""
        from . import outputs as outputs_module

        keep_depth, attachments = outputs_module.needs(outputs)
        depth = object_index = normal = None
        if self.backend == "vulkan":
            vulkan = self._open_vulkan()
            before = len(vulkan.validation_messages)
            frame = vulkan.prepare(prepared, keep_depth=keep_depth, outputs=attachments)
            try:
                result = frame.submit()
                written = frame.read_attachments()
                if "object_id" in written:
                    object_index = written["object_id"][..., 0].astype(np.int64) - 1
                normal = written.get("world_normal")
                if keep_depth:
                    depth = frame.read_depth()
            finally:
                frame.destroy()
            image, key, stats = result.image, result.key, result.stats
            messages, shader_files = vulkan.validation_messages[before:], frame.shader_dependencies
        else:
            import reference

            from .scene.prepared import as_prepared

            prepared = as_prepared(prepared).with_capture(False)
            stages = reference.render_stages(prepared, scene.render.precision, keep=keep_depth or bool(attachments))
            image, key, stats, messages, shader_files = stages.image, prepared.key, {}, [], set()
            if stages.depth is not None and scene.render.depth_test:
                depth = stages.depth[..., 0]
            if attachments:
                object_index = stages.object[..., 0].astype(np.int64)
                h, w = image.shape[:2]
                normal = stages.varyings.get("world_normal", np.zeros((h, w, 1, 3), np.float32))[..., 0, :]
        details = {"key": key, "stats": stats, "validation_messages": messages, "shader_files": shader_files,
                   "prepared": prepared if self.backend != "vulkan" else frame.prepared}
        return outputs_module.assemble(scene, outputs, image, depth, object_index, normal), details

    def render_sequence(self, scenes):
        """(image, details) for each scene of the iterable `scenes`, in order. On Vulkan, frames of one
        scene (a turntable: `scene.at_frame(i, ...)`) are prepared once and rewrite only their uniforms,
        two in flight; each image is a new array the caller may keep."""
        if self.backend != "vulkan":
            for scene in scenes:
                yield self.render_details(scene)
            return
        messages = self._open_vulkan().validation_messages
        t0 = time.perf_counter()
        seen = len(messages)
        for result in self._vulkan.sequence(scenes, pool=self._frames):
            details = {"key": result.key, "stats": result.stats, "validation_messages": messages[seen:],
                       "shader_files": set(), "ms": (time.perf_counter() - t0) * 1e3}
            seen = len(messages)
            t0 = time.perf_counter()
            yield result.image, details
        self._trim_frames()

    def _open_vulkan(self):
        if self._vulkan is None:
            from . import drivers
            from .vulkan import VulkanRenderer

            if not _driver_opened:
                _driver_opened.append(str(drivers.in_use() or "the loader's default driver"))
            self._vulkan = VulkanRenderer(validation=self.validation)
        return self._vulkan

    def _trim_frames(self):
        """Keep frames within KEEP_FRAME_BYTES."""
        for frame in [f for f in self._frames if f.target_bytes > KEEP_FRAME_BYTES]:
            self._frames.remove(frame)
            frame.destroy()

    def _drop_frame(self):
        while self._frames:
            self._frames.pop().destroy()

    def close(self):
        self._drop_frame()
        if self._vulkan is not None:
            self._vulkan.close()
            self._vulkan = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _updated_frames(base, updates) -> Iterator:
    """The prepared scene of each frame of `updates`, a private copy of `base` updated frame by frame."""
    import copy

    from .scene.updates import ARGUMENTS  # update()'s keywords, from the one place that names them

    current = copy.copy(base)
    for i, update in enumerate(updates):
        if not isinstance(update, dict):
            raise input_error(f"frame {i}: an update is a dict of update()'s keywords (camera, poses, frame, "
                              f"time), not {type(update).__name__}", *python_caller(), key="frames", python=TypeError)
        _check_options("update", update, ARGUMENTS)
        current.update(**update)
        yield copy.copy(current)


def render(scene, *, backend: str = "vulkan", validation: bool = False, driver: str | None = None,
           outputs=None, **options) -> np.ndarray | dict:
    """Render once: the (H, W, 4) numpy image of `scene` (a path, a SceneBuilder, a Scene or a PreparedScene);
    with `outputs` (names from "color", "depth", "normal", "object_id"), a dict of those arrays and the
    camera's matrices (docs/api.md).

    Options: overrides ({"materials.0.shininess": 64}, as --set), defines ({"BANDS": 4}, as -D),
    include_dirs (as -I), width, height, samples, precision; backend "vulkan" or "reference";
    validation (the Vulkan validation layer; any message raises RenderError); driver (as --driver)."""
    _check_options("render", options)
    with Session(backend, validation, driver=driver) as session:
        return session.render(scene, outputs, **options)


def compare(scene, *, validation: bool = False, driver: str | None = None, **options) -> dict:
    """`renderer compare` as a function: lavapipe against the numpy reference, stage by stage. Returns the
    report the CLI writes with --report (`equivalent`, `stages`, `environment`, `figures`, `scene`).
    The comparison itself, with its parts (`compare_scene`, `CAUSES`, ...), is renderer/equivalence.py."""
    _check_options("compare", options)
    _select_driver(driver)
    from .equivalence import check_comparable, compare_scene
    from .vulkan import VulkanRenderer

    resolved = _resolve_scene(scene, **options)
    check_comparable(getattr(resolved, "scene", resolved))  # a PreparedScene holds its Scene
    with VulkanRenderer(validation=validation) as vulkan:
        result = compare_scene(resolved, vulkan)
        messages = list(vulkan.validation_messages)
    _raise_on_validation_messages(messages)
    report = result.report()
    report["equivalent"] = result.equivalent
    report["scene"] = getattr(resolved, "scene", resolved).path
    return report
