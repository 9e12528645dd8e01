"""What every peer of the bench shares: the two refusals, the process set-up, and the scene as peers upload it.

Takes a parsed `Scene`; `peer_objects` checks that the peers' shaders (renderer/bench/shaders/) can draw it
and hands on, per object, the scene's exact float32 geometry (renderer.scene.geometry.prepare) and the exact
uniform bytes (renderer.layouts.pack_frame / pack_object) with the shader's constants, which every peer
module (peer_ours, peer_moderngl, peer_wgpu, peer_reference) turns into its own buffers and draws.
A peer is an object with open() -> info dict, prepare(scene) -> frame, close(); a frame has render() ->
RGBA8 array (top row first), close(), and, if the peer measures its device time, device_time() -> the ms
of one more frame, which the harness calls outside the timed frames.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import layouts
from ..scene.geometry import prepare

ROOT = Path(__file__).resolve().parent.parent.parent
PEER_SCRIPTS = ROOT / "benchmarks" / "peers"
SHADERS = Path(__file__).resolve().parent / "shaders"
TOLERANCE = 2  # 8-bit levels: "within a level or two"


class Unsupported(Exception):
    """The peer cannot draw this scene (a feature the peer shaders here do not implement)."""


class Unavailable(Exception):
    """The peer's package or driver is missing on this machine."""


def import_peer(module: str, hint: str):
    """The peer's package, or Unavailable naming what to install (`hint`)."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise Unavailable(f"{hint} ({exc})") from None


def prepare_environment() -> None:
    """Point every Vulkan user of this process at lavapipe and give llvmpipe and lavapipe the same threads.

    Set before any driver loads: our Vulkan side, wgpu's Vulkan backend and moderngl's llvmpipe all
    read these at device creation, so all peers run on the same CPU rasterizer with the same threads.
    """
    from ..drivers import select

    select(None)  # RENDERER_DRIVER / --driver, else the loader's variables, else the system's lavapipe
    os.environ.setdefault("LP_NUM_THREADS", str(os.cpu_count() or 1))
    # wgpu enables the Wayland surface extension, whose loader complains on stderr without this
    # directory; an empty private one silences it (no compositor is ever contacted).
    if "XDG_RUNTIME_DIR" not in os.environ:
        os.environ["XDG_RUNTIME_DIR"] = tempfile.mkdtemp(prefix="renderer-bench-xdg-")


def shader_text(name: str) -> str:
    """One of the peers' shader files (renderer/bench/shaders/, package data)."""
    return (SHADERS / name).read_text()


def _check_supported(scene) -> None:
    out = scene.output
    if out.format != "rgba8" or out.samples != 1:
        raise Unsupported("peers draw rgba8 at 1 sample only")
    if scene.render.cull not in ("none", "auto"):  # "auto" culls only faces that never show: peers draw all
        raise Unsupported("peers draw with cull = none (or auto) only")
    if scene.camera.projection == "screen":
        raise Unsupported("peers draw perspective and orthographic cameras only")
    for obj in scene.objects:
        if getattr(obj, "shader", None) is not None:
            raise Unsupported("peers draw the built-in programs only, not custom shaders")
        if obj.shading not in ("phong", "blinn"):
            raise Unsupported(f"peers implement phong and blinn only, not {obj.shading}")
        if obj.mesh.topology != "triangle_list":
            raise Unsupported(f"peers draw triangle lists only, not {obj.mesh.topology}")


@dataclass
class PeerObject:
    """One object as every peer uploads it: geometry, uniform bytes and the shader's constants."""
    positions: np.ndarray
    normals: np.ndarray
    indices: np.ndarray | None
    block: bytes
    light_count: int
    specular: bool
    blinn: bool

    @property
    def vertex_count(self) -> int:
        return len(self.indices) if self.indices is not None else len(self.positions)


def peer_objects(scene) -> tuple[bytes, list[PeerObject]]:
    """The frame's uniform bytes and every object's upload; Unsupported when the peer shaders cannot draw it."""
    _check_supported(scene)
    frame_block = layouts.pack_frame(scene).tobytes()
    objects = []
    for obj in scene.objects:
        g = prepare(obj)
        objects.append(PeerObject(g.positions, g.normals, g.indices, layouts.pack_object(scene, obj).tobytes(),
                                  len(scene.lights), obj.material.has_specular and bool(scene.lights),
                                  obj.shading == "blinn"))
    return frame_block, objects
