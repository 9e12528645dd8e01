"""The scenes of the extremes (renderer/accuracy/extremes.py), built in code through SceneBuilder.

Takes each case's parameters (near/far, offsets, shininess, light placement, screen-space vertices, a
textured floor's elevation, UV scale and texture);
hands on validated `Scene`s. Three are TOML text on purpose, because what they measure is the scene
file's own error reporting (`file:line: key: message`): `normals_scene` (a zero normal is refused at
load), `limit_scene` (16385 pixels) and `nan_inf_cases` (NaN and Inf in one value each).
"""

from __future__ import annotations

import math

import numpy as np

from ..scene.builder import SceneBuilder
from ..scene.model import Scene

TILT = 0.05  # the planes span view depths z0 (1 - TILT) .. z0 (1 + TILT) from bottom to top of the image
DIRECTION = np.array([1.0, 0.61, -0.37])  # far from the origin, not along an axis: no coordinate stays exact


def depth_scene(near: float, far: float, z0: float, separation: float, size: int = 32,
                reversed_z: bool = False) -> Scene:
    """Two parallel planes, tilted so that their 32 x 32 pixels sample view depths across
    z0 (1 +- TILT) (a camera-facing plane would test one depth value only, which may sit luckily
    near a float32 rounding boundary), separated by `separation` along the view axis: red at
    + sep/2 drawn first, green at - sep/2 second.

    With the depth test LESS an equal stored depth keeps the first (far, red) fragment, so the near
    plane shows everywhere only once the two depths differ in float32 at every pixel."""

    def quad(dz, margin, other_diagonal):
        # The plane z = z0 + dz + slope * y (view distance growing towards the top of the image), the
        # same for both; the two differ in extent and triangulation, as two meshes would, so their
        # depth plane equations round independently per pixel (identical triangles would round alike).
        tan = math.tan(math.radians(30))  # fov 60
        slope = TILT / tan
        y_top, y_bottom = z0 * (1 + TILT) * tan * margin, -z0 * (1 - TILT) * tan * margin
        zt, zb = z0 + dz + slope * y_top, z0 + dz + slope * y_bottom
        xt, xb = zt * tan * margin, zb * tan * margin
        a, b, c, d = [-xt, y_top, -zt], [-xb, y_bottom, -zb], [xb, y_bottom, -zb], [xt, y_top, -zt]
        return [a, b, d, b, c, d] if other_diagonal else [a, b, c, a, c, d]

    b = SceneBuilder().output(width=size, height=size)
    b.camera(projection="perspective", eye=[0, 0, 0], target=[0, 0, -1], fov_y=60, near=near, far=far)
    if reversed_z:
        b.settings(reversed_z=True)
    b.material(name="far", diffuse=[1, 0, 0]).material(name="near", diffuse=[0, 1, 0])
    b.object(vertices=quad(separation / 2, 1.45, True), material="far", shading="unlit")
    b.object(vertices=quad(-separation / 2, 1.25, False), material="near", shading="unlit")
    return b.build()


def far_scene(offset: float, subdivisions: int = 16, size: int = 64, shininess: float = 40.0,
              specular: float = 0.6) -> Scene:
    """A unit sphere at offset * DIRECTION, seen from 4 units away: the same picture for every offset."""
    o = [float(c) for c in offset * DIRECTION]
    eye = [float(c) for c in np.array(o) + np.array([0.0, 0.8, 4.0])]
    b = SceneBuilder().output(width=size, height=size)
    b.camera(projection="perspective", eye=eye, target=o, fov_y=40, near=0.5, far=20)
    b.light(type="directional", direction=[-0.4, -0.7, -0.6])
    b.material(name="m", ambient=[0.05, 0.05, 0.05], diffuse=[0.6, 0.3, 0.2], specular=[specular] * 3,
               shininess=shininess)
    b.object(mesh="sphere", subdivisions=subdivisions, material="m", transform=[{"translate": o}])
    return b.build()


def sphere_scene(shading="phong", shininess=32.0, subdivisions=64, size=64, transform=(), samples=1,
                 specular=0.6) -> Scene:
    """A lit sphere; `transform` is a list of steps as the scene format's (e.g. [{"scale": [1.4, 0.6, 1]}])."""
    b = SceneBuilder().output(width=size, height=size, samples=samples)
    b.camera(projection="perspective", eye=[0, 0, 4], target=[0, 0, 0], fov_y=40, near=0.5, far=20)
    b.light(type="directional", direction=[-0.3, -0.4, -1])
    b.material(name="m", ambient=[0.05, 0.05, 0.05], diffuse=[0.5, 0.25, 0.2], specular=[specular] * 3,
               shininess=shininess)
    obj = {"transform": list(transform)} if transform else {}
    b.object(mesh="sphere", subdivisions=subdivisions, material="m", shading=shading, **obj)
    return b.build()


def plane_scene(light_direction=None, light_position=None, attenuation="none", eye=(0, 3, 0.001),
                size=33, ambient=0.05, diffuse=0.8, specular=0.0, shininess=32.0, ortho=True) -> Scene:
    """A 2 x 2 plane at y = 0 seen from above (orthographic by default), one light."""
    b = SceneBuilder().output(width=size, height=size)
    camera = (dict(projection="orthographic", left=-1, right=1, bottom=-1, top=1) if ortho
              else dict(projection="perspective", fov_y=50))
    b.camera(**camera, eye=[float(c) for c in eye], target=[0, 0, 0], up=[0, 0, -1], near=0.5, far=10)
    if light_direction is not None:
        b.light(type="directional", direction=[float(c) for c in light_direction])
    else:
        b.light(type="point", position=[float(c) for c in light_position], attenuation=attenuation)
    b.material(name="m", ambient=[ambient] * 3, diffuse=[diffuse] * 3, specular=[specular] * 3, shininess=shininess)
    b.object(mesh="plane", size=2.2, material="m")
    return b.build()


def zero_zero_scene() -> Scene:
    """r.v < 0 where n.l > 0, shininess 0: the case pow leaves undefined (0^0), defined here as 1.

    Light 60 degrees off the normal from +x, so r leaves towards -x; the eye sits low on the +x side,
    so v points back towards +x and r.v < 0 at the center: max(r.v, 0)^0 is 0^0."""
    return plane_scene(light_direction=(-math.sin(math.radians(60)), -math.cos(math.radians(60)), 0.0),
                       eye=(3.0, 0.4, 0.0), specular=0.3, shininess=0.0, ortho=False, diffuse=0.4)


def screen_scene(vertices, size=32, depth_test=True, topology="triangle_list", samples=1, colors=None) -> Scene:
    """Vertices in window coordinates (x, y in pixels, z the depth) under the "screen" camera."""
    n = len(vertices)
    colors = colors or [[1, 1, 1]] * n
    b = SceneBuilder().output(width=size, height=size, samples=samples).camera(projection="screen")
    b.settings(depth_test=depth_test)
    b.object(vertices=[[float(c) for c in v] for v in vertices], colors=colors, topology=topology)
    return b.build()


def w_crossing_scene() -> Scene:
    """A triangle from in front of the eye to behind it: clipping at the near plane, w goes through 0."""
    b = SceneBuilder().output(width=32, height=32)
    b.camera(projection="perspective", eye=[0, 0, 0], target=[0, 0, -1], fov_y=60, near=0.1, far=10)
    b.object(vertices=[[-1, -0.5, -2], [1, -0.5, -2], [0, -0.5, 3]], colors=[[1, 0, 0], [0, 1, 0], [0, 0, 1]],
             shading="unlit")
    return b.build()


def normals_scene(normal) -> str:
    """TOML text: one gouraud triangle whose first normal is `normal` (the loader refuses a zero one)."""
    return f"""
[output]
width = 16
height = 16
[camera]
projection = "orthographic"
eye = [0, 0, 2]
target = [0, 0, 0]
left = -1
right = 1
bottom = -1
top = 1
near = 0.1
far = 5
[[lights]]
type = "directional"
direction = [0, -0.6, -0.8]
[[objects]]
vertices = [[-1, -1, 0], [1, -1, 0], [1, 1, 0]]
normals = [{list(normal)!r}, [0, 0, 1], [0, 0, 1]]
shading = "gouraud"
"""


def limit_scene(dimension: str, value: int) -> str:
    w, h = (value, 1) if dimension == "width" else (1, value)
    return f"[output]\nwidth = {w}\nheight = {h}\n[camera]\nprojection = \"screen\"\n"


def nan_inf_cases() -> dict[str, str]:
    """Scenes with a NaN or Inf in one value, by the key the error must name."""
    base = ("[output]\nwidth = 8\nheight = 8\n[camera]\nprojection = \"perspective\"\neye = {eye}\n"
            "target = [0, 0, 0]\nfov_y = 40\nnear = 0.1\nfar = 10\n")
    return {
        "camera.eye[1]": base.format(eye="[0, nan, 5]"),
        "materials[0].shininess": base.format(eye="[0, 0, 5]") + "[[materials]]\nname = \"m\"\nshininess = inf\n",
        "objects[0].vertices[1][2]": base.format(eye="[0, 0, 5]")
        + "[[objects]]\nvertices = [[0, 0, 0], [1, 0, -inf], [0, 1, 0]]\n",
        "lights[0].intensity": base.format(eye="[0, 0, 5]")
        + "[[lights]]\ntype = \"point\"\nposition = [1, 1, 1]\nintensity = nan\n",
    }


def floor_corners(half: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """The (x, z) corners of texture_floor_scene's floor, as filtering.ground_truth takes them."""
    return (-half, half), (half, -half)


def texture_floor_scene(elevation_deg: float, repeats: float, texture_size=(64, 64), squares: int = 2,
                        filt: str = "linear", mipmaps: bool = True, size: int = 48, distance: float = 3.0,
                        half: float = 1.0, wrap: str = "repeat", srgb: bool = False) -> Scene:
    """A checker floor, unlit (the image is the filtered texture): y = 0 over x, z in [-half, half], u from 0
    to `repeats` along x and v along z (`wrap`), seen from `distance` away at `elevation_deg` above it,
    looking at its center. filtering.ground_truth(scene, n, floor_corners(half), repeats) is its truth
    (for wrap repeat, UNORM texels)."""
    from .filtering import BACKGROUND, COLORS  # noqa: PLC0415 - the filtering floor's colors, one definition

    a = math.radians(elevation_deg)
    height = distance * math.sin(a)
    (x0, z0), (x1, z1) = floor_corners(half)
    b = SceneBuilder().output(width=size, height=size, background=list(BACKGROUND))
    b.camera(projection="perspective", eye=[0.0, height, distance * math.cos(a)], target=[0.0, 0.0, 0.0],
             fov_y=40, near=min(0.1, height / 4), far=4 * half + 2 * distance)
    b.texture(name="checker", procedural="checker", size=list(texture_size), squares=squares,
              colors=[list(c) for c in COLORS], filter=filt, mipmaps=mipmaps, wrap=wrap, srgb=srgb)
    b.material(name="floor", diffuse=[1, 1, 1], diffuse_map="checker")
    r = float(repeats)
    b.object(vertices=[[x0, 0, z0], [x1, 0, z0], [x1, 0, z1], [x0, 0, z1]],
             texcoords=[[0, 0], [r, 0], [r, r], [0, r]], indices=[[0, 1, 2], [0, 2, 3]], material="floor",
             shading="unlit")
    return b.build()
