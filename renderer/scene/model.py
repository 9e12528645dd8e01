"""The neutral scene model: what a scene file means, with no backend in it.

`renderer.scene.load` builds these frozen objects from a TOML file; the Vulkan
backend (`renderer.vulkan`) and the numpy reference (`reference`) both consume
them unchanged. Host math is float64; each backend converts once.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from . import transforms
from .meshes import Mesh
from .textures import mip_chain

SHADINGS = ("phong", "blinn", "gouraud", "flat", "unlit")
LIT_SHADINGS = ("phong", "blinn", "gouraud", "flat")
FORMATS = ("rgba8", "rgba16f", "rgba32f")
PRECISIONS = ("fp16", "fp32", "fp64")
IMPLEMENTED_PRECISIONS = ("fp16", "fp32", "fp64")
CULL_MODES = ("none", "back", "front", "auto")  # "auto": per object, renderer/scene/visibility.py
INTERPOLATIONS = ("centroid", "center")  # [render] interpolation: where a multisampled pixel reads its varyings
PROJECTIONS = ("perspective", "orthographic", "screen")
MAX_LIGHTS = 16
TEXTURE_FILTERS = ("nearest", "linear")
TEXTURE_WRAPS = ("repeat", "clamp", "mirror")
BLEND_MODES = ("alpha", "add")  # docs/transparency.md


@dataclass(frozen=True)
class Origin:
    """Where an entity was written: file and line, for error messages."""

    file: str
    line: int | None

    def __str__(self) -> str:
        return f"{self.file}:{self.line}" if self.line is not None else self.file


@dataclass(frozen=True)
class Output:
    """[output]: the image's size, background, samples per pixel and format."""

    width: int
    height: int
    background: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    samples: int = 1
    format: str = "rgba8"


@dataclass(frozen=True)
class Camera:
    """[camera]: the view (eye, target, up) and the projection with its parameters."""

    projection: str
    eye: tuple[float, float, float] = (0.0, 0.0, 0.0)
    target: tuple[float, float, float] = (0.0, 0.0, -1.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov_y: float = 45.0
    left: float = -1.0
    right: float = 1.0
    bottom: float = -1.0
    top: float = 1.0
    near: float = 0.1
    far: float = 100.0
    view: tuple[tuple[float, ...], ...] | None = None  # `view_from_world` given as a matrix, in place of
    # eye/target/up (4 rows; an affine map, last row 0 0 0 1)

    def view_from_world(self) -> np.ndarray:
        """Read-only: made once per Camera (every frame of a sequence that does not move it shares it)."""
        return self._view_from_world

    @cached_property
    def _view_from_world(self) -> np.ndarray:
        if self.projection == "screen":
            m = np.eye(4)
        elif self.view is not None:
            m = np.array(self.view, dtype=np.float64)
        else:
            m = transforms.look_at(self.eye, self.target, self.up)
        m.setflags(write=False)
        return m

    def clip_from_view(self, width: int, height: int) -> np.ndarray:
        if self.projection == "perspective":
            return transforms.perspective(self.fov_y, width / height, self.near, self.far)
        if self.projection == "orthographic":
            return transforms.orthographic(self.left, self.right, self.bottom, self.top, self.near, self.far)
        return transforms.clip_from_screen(width, height)

    def position(self) -> np.ndarray:
        """The eye in world space; for "screen" the viewer looks down +z from z = -inf (unused: unlit only)."""
        if self.view is not None and self.projection != "screen":
            return np.linalg.inv(np.array(self.view, dtype=np.float64))[:3, 3]
        return np.asarray(self.eye, dtype=np.float64)


@dataclass(frozen=True)
class Light:
    """One [[lights]] entry: a point or directional light."""

    type: str  # "point" | "directional"
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    direction: tuple[float, float, float] = (0.0, -1.0, 0.0)  # the way the light travels
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    attenuation: str = "none"  # "none" | "inverse_square"
    origin: Origin | None = field(default=None, compare=False)
    name: str = ""  # `name = "key"`, else "light0", "light1", ... by index: overrides and updates address it


@dataclass(frozen=True, eq=False)
class Texture:
    """One [[textures]] entry: RGBA8 texels (row 0 is v = 0), how they are filtered and wrapped, and whether
    they are sRGB-encoded. Sampled as docs/textures.md says; both executors read these very bytes."""

    name: str
    texels: np.ndarray  # (H, W, 4) uint8, read-only
    filter: str = "nearest"
    wrap: str = "repeat"
    srgb: bool = False
    origin: Origin | None = None
    source: Path | None = None  # the PNG it was read from, if any (renderer watch, batch shipping)
    mipmaps: bool = False  # a box-filtered chain down to 1x1 (textures.mip_chain), sampled with an implicit LOD

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in texels."""
        return int(self.texels.shape[1]), int(self.texels.shape[0])

    @cached_property
    def levels(self) -> tuple[np.ndarray, ...]:
        """The mip levels' (H, W, 4) uint8 texels, level 0 (`texels`) first: one level without mipmaps."""
        if not self.mipmaps:
            return (self.texels,)
        return mip_chain(self.texels, self.srgb)


@dataclass(frozen=True)
class Material:
    """One [[materials]] entry: the Phong/Blinn coefficients, referred to by name."""

    name: str
    ambient: tuple[float, float, float] = (0.0, 0.0, 0.0)
    diffuse: tuple[float, float, float] = (0.8, 0.8, 0.8)
    specular: tuple[float, float, float] = (0.0, 0.0, 0.0)
    shininess: float = 32.0
    origin: Origin | None = field(default=None, compare=False)
    diffuse_map: Texture | None = None  # multiplies the diffuse color (docs/textures.md)
    specular_map: Texture | None = None  # multiplies the specular color, per fragment (Phong and Blinn)
    opacity: float = 1.0  # the alpha the built-in models write when the material is transparent
    blend: str = "alpha"  # how a transparent material's color meets the image (docs/transparency.md)

    @property
    def has_specular(self) -> bool:
        return any(c != 0.0 for c in self.specular)

    @property
    def transparent(self) -> bool:
        """Blended into the image, drawn after the opaque objects back to front, without depth writes."""
        return self.opacity < 1.0 or self.blend == "add"


# Used by objects that name no material: a plain matte grey.
DEFAULT_MATERIAL = Material("default", ambient=(0.1, 0.1, 0.1), diffuse=(0.8, 0.8, 0.8),
                            specular=(0.0, 0.0, 0.0), shininess=1.0)


@dataclass(frozen=True)
class CustomShader:
    """The user's GLSL replacing mesh.vert and/or mesh.frag, and its optional numpy twin."""

    vertex: Path | None = None
    fragment: Path | None = None
    twin: Path | None = None  # a Python module with vertex() and/or fragment() over arrays
    textures: tuple[Texture, ...] = ()  # what the fragment shader's `uniform sampler2D NAME;` lines name,
    # in their order (renderer/scene/samplers.py): the k-th is bound at set 1, binding k


@dataclass(frozen=True, eq=False)
class SceneObject:
    """One [[objects]] entry: a mesh, its material, shading, placement and optional custom shader."""

    name: str
    mesh: Mesh
    material: Material
    shading: str
    world_from_object: np.ndarray  # (4, 4) float64
    origin: Origin
    shader: CustomShader | None = None

    @property
    def lit(self) -> bool:
        return self.shading in LIT_SHADINGS


@dataclass(frozen=True)
class RenderSettings:
    """[render]: arithmetic precision, culling, depth and interpolation options."""

    precision: str = "fp32"
    cull: str = "auto"  # back faces culled only where they can never show (renderer/scene/visibility.py)
    depth_test: bool = True
    reversed_z: bool = False  # near -> depth 1, far -> 0, test GREATER, clear 0: float32 spends its
    # exponent range where 1/z needs it (see docs/extremes.md for the measured gain)
    camera_relative: bool = False  # shade in world space translated to the eye (composed in float64 on
    # the host): far from the origin float32 world coordinates cannot hold eye - p
    interpolation: str = "centroid"  # where a multisampled pixel reads the smooth varyings: "centroid"
    # (a covered sample where the pixel is partly covered) or "center" (GLSL's default)


# z' = w - z: depth 1 - d for every point, so the near plane lands on 1 and the far plane on 0.
REVERSE_Z = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, -1.0, 1.0], [0, 0, 0, 1.0]])


@dataclass(frozen=True, eq=False)
class Scene:
    """A whole scene file, validated: what both executors render."""

    path: str
    output: Output
    camera: Camera
    lights: tuple[Light, ...]
    materials: tuple[Material, ...]
    objects: tuple[SceneObject, ...]
    render: RenderSettings
    defines: tuple[tuple[str, str], ...] = ()  # for custom shaders: [shaders] defines, then -D
    include_dirs: tuple[Path, ...] = ()  # for custom shaders: [shaders] include, then -I
    frame: int = 0  # of a sequence; shaders see it, and time = frame / fps, as frame_info
    time: float = 0.0

    def view_from_world(self) -> np.ndarray:
        return self.camera.view_from_world()

    def shading_origin(self) -> np.ndarray:
        """Where the shaders' "world" space has its origin: the eye with camera_relative, else (0, 0, 0)."""
        if self.render.camera_relative and self.camera.projection != "screen":
            return self.camera.position()
        return np.zeros(3)

    def clip_from_world(self) -> np.ndarray:
        """Read-only: made once per Scene (a frame's clip check and every object's block all need it)."""
        return self._clip_from_world

    @cached_property
    def _clip_from_world(self) -> np.ndarray:
        clip_from_view = self.camera.clip_from_view(self.output.width, self.output.height)
        if self.render.reversed_z:
            clip_from_view = REVERSE_Z @ clip_from_view
        m = clip_from_view @ self.view_from_world()
        m.setflags(write=False)
        return m

    def at_frame(self, frame: int, frames: int, orbit_degrees: float = 0.0, fps: float = 30.0) -> Scene:
        """Frame `frame` of a turntable: the eye turned about `up` through the target by
        orbit_degrees * frame / frames. Derived from the frame number alone, never the clock."""
        from dataclasses import replace

        from . import transforms

        camera = self.camera
        if orbit_degrees and camera.view is not None and camera.projection != "screen":
            from ..errors import InputError

            raise InputError("an orbit turns the eye about the target: a camera given as view_from_world has "
                             "neither (give eye, target and up to orbit)", file=self.path,
                             line=_written_line(self.path, ("camera", "view_from_world")),
                             key="camera.view_from_world")
        if orbit_degrees and camera.projection != "screen":
            turn = transforms.rotate(camera.up, orbit_degrees * frame / frames)
            target = np.asarray(camera.target, dtype=np.float64)
            offset = transforms.transform_directions(turn, [np.asarray(camera.eye) - target])[0]
            camera = replace(camera, eye=tuple(float(c) for c in target + offset))
        return replace(self, camera=camera, frame=frame, time=frame / fps)


def _written_line(path: str | None, key: tuple) -> int | None:
    """The line of `key` in the scene file at `path` when the file writes it (an error found after loading,
    where the scene no longer has its lines); None for a scene not read from a file, or whose key came from
    elsewhere (an override, a Python call)."""
    from .. import files
    from .locate import KeyLines

    try:
        return KeyLines(files.read_regular(Path(path), "scene").decode("utf-8")).written_at(key)
    except (OSError, UnicodeDecodeError, TypeError, ValueError):
        return None
