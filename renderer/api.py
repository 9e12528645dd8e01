"""Python entry points: render scenes to arrays, and describe the rendering environment.

`RenderSession` keeps one backend open across renders (sequences, `renderer watch`,
the pytest plugin); `render_scene` and `render_file` are the one-shot forms. The
Vulkan package is imported only when used, and the reference only when asked for.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from .errors import InputError
from .scene import Scene, load_scene
from .scene.prepared import PreparedScene

BACKENDS = ("vulkan", "reference")


class RenderSession:
    def __init__(self, backend: str = "vulkan", validation: bool = False, keep_frame: bool = False):
        """`keep_frame`: keep the last prepared frame, and reuse it (rewriting only uniforms) when the next
        scene, even one loaded again from its files, has the same geometry and variant (renderer watch)."""
        if backend not in BACKENDS:
            raise InputError(f"unknown backend '{backend}' (backends: {', '.join(BACKENDS)})")
        self.backend = backend
        self.validation = validation
        self.keep_frame = keep_frame
        self._frame = None
        self._vulkan = None

    def render(self, scene: Scene | PreparedScene) -> tuple[np.ndarray, dict]:
        """(image, details): details holds the variant key, stats, validation messages, shader files, and
        the `prepared` scene (renderer/scene/prepared.py) for more work on the same geometry (edge masks)."""
        t0 = time.perf_counter()
        prepared = scene if isinstance(scene, PreparedScene) else None  # its geometry is not prepared again
        scene = prepared.scene if prepared is not None else scene
        if self.backend == "vulkan":
            if self._vulkan is None:
                from .vulkan import VulkanRenderer

                self._vulkan = VulkanRenderer(validation=self.validation)
            before = len(self._vulkan.validation_messages)
            frame = self._frame
            if frame is not None and not frame.update(scene, reloaded=True):
                self._drop_frame()
                frame = None
            if frame is None:
                frame = self._vulkan.prepare(prepared or scene)
            try:
                result = frame.submit()
            finally:
                if self.keep_frame:
                    self._frame = frame
                else:
                    frame.destroy()
            details = {"key": result.key, "stats": result.stats,
                       "validation_messages": self._vulkan.validation_messages[before:],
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

    def render_sequence(self, scenes):
        """(image, details) for each scene of the iterable `scenes`, in order. On Vulkan, frames of one
        scene (a turntable: `scene.at_frame(i, ...)`) are prepared once and rewrite only their uniforms,
        two in flight; each image is a new array the caller may keep."""
        if self.backend != "vulkan":
            for scene in scenes:
                yield self.render(scene)
            return
        if self._vulkan is None:
            from .vulkan import VulkanRenderer

            self._vulkan = VulkanRenderer(validation=self.validation)
        messages = self._vulkan.validation_messages
        t0 = time.perf_counter()
        seen = len(messages)
        for result in self._vulkan.sequence(scenes):
            details = {"key": result.key, "stats": result.stats, "validation_messages": messages[seen:],
                       "shader_files": set(), "ms": (time.perf_counter() - t0) * 1e3}
            seen = len(messages)
            t0 = time.perf_counter()
            yield result.image, details

    def _drop_frame(self):
        frame, self._frame = self._frame, None
        if frame is not None:
            frame.destroy()

    def close(self):
        self._drop_frame()
        if self._vulkan is not None:
            self._vulkan.close()
            self._vulkan = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def render_scene(scene: Scene, backend: str = "vulkan", validation: bool = False):
    """Render `scene` once; returns (image, details)."""
    with RenderSession(backend, validation) as session:
        return session.render(scene)


def render_file(path: str | Path, backend: str = "vulkan", overrides: dict | None = None) -> np.ndarray:
    """The image of the scene file at `path`: (H, W, 4) uint8 for rgba8, float16/float32 otherwise."""
    image, _ = render_scene(load_scene(path, overrides), backend)
    return image


def scene_files(scene: Scene) -> set[Path]:
    """Every file a scene reads besides shader includes: the scene, its meshes, custom shaders, twins."""
    files = {Path(scene.path).resolve()}
    for obj in scene.objects:
        if obj.mesh.source is not None:
            files.add(obj.mesh.source)
        if obj.shader is not None:
            files |= {p for p in (obj.shader.vertex, obj.shader.fragment, obj.shader.twin) if p is not None}
    return files


def host_environment() -> dict:
    """The Python side of where images come from: interpreter, platform, numpy. Recorded beside goldens
    (with environment() under "renderer") and in benchmark and accuracy reports."""
    import platform
    import sys

    return {"python": sys.version.split()[0], "implementation": platform.python_implementation(),
            "platform": platform.platform(), "machine": platform.machine(), "numpy": np.__version__}


def environment(device_info: dict | None = None, *, host: bool = False) -> dict:
    """Where images come from: device, driver (Mesa and LLVM versions), binding, CPU. Recorded beside
    goldens and in comparison reports. Pass a context's device_info() to avoid opening another device;
    `host` adds host_environment()'s keys in front. The project's one environment collector."""
    import re

    if device_info is None:
        from .vulkan.context import VulkanContext

        with VulkanContext() as ctx:
            device_info = ctx.device_info()
    env = dict(device_info)
    # "Mesa 25.0.7-2~bpo12+1 (LLVM 15.0.6)": the upstream version, without the Debian revision.
    mesa = re.search(r"Mesa (\d+(?:\.\d+)*(?:-devel|-rc\d+)?)", env["driver_info"])
    llvm = re.search(r"LLVM ([\w.\-]+)", env["driver_info"] + " " + env["device"])
    env["mesa_version"] = mesa.group(1) if mesa else "unknown"
    env["llvm_version"] = llvm.group(1) if llvm else "unknown"
    return {**host_environment(), **env} if host else env
