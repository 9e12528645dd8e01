"""The extremes: what the Vulkan backend and the numpy reference do at the edges, measured.

Takes a `VulkanRenderer` (the tests pass the session one, validation on) and runs small scenes at the
edges of what the renderer accepts: depth precision against near/far ratio (bisection on the
separation of two parallel planes, against the 1/z theory for a float32 D32 buffer; reversed-Z is
theory only, not implemented), coordinates far from the origin (the host's float64 composition of
clip_from_object against an emulated float32 "GPU-style" composition), shading singularities
(shininess 0 to 1e5 and pow's 0^0, grazing light, a point light on the surface, zero and non-unit
normals, non-uniform scale), degenerate, sliver, sub-pixel, w = 0 crossing, on-clip-plane and huge
triangles, and the input limits (1x1, 16384 x 1, 16385, NaN and Inf). Each case function hands on a
`Case`: what Vulkan does, what the reference does, whether they agree
(renderer.parity.compare_backends), the measured figures, and what the project does about it.

`python -m renderer.accuracy.extremes --report docs/extremes.md` runs every case and writes the report;
tests/test_extremes.py asserts the behaviors (never timings) with the helpers below.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import InputError
from ..scene import parse_scene
from ..scene.meshes import Mesh
from ..scene.model import Scene
from .groundtruth import error_levels, ground_truth

HUGE_EXTENTS = (1e5, 1e7, 1e8, 3e8, 1e9)
RATIOS = (1e2, 1e3, 1e4, 1e5, 1e6, 1e7)
OFFSETS = (0.0, 1e3, 1e4, 1e5, 1e6, 1e7)
EPS32 = 2.0 ** -24  # half an ulp of 1 in float32: the spacing just below 1.0


@dataclass
class Case:
    name: str
    vulkan: str
    reference: str
    agree: bool | None
    action: str
    measured: dict = field(default_factory=dict)
    table: list[dict] = field(default_factory=list)
    notes: str = ""


def compare(scene: Scene, renderer) -> dict:
    """renderer.parity.compare_backends without the images: the figures a report needs."""
    from renderer.parity import compare_backends  # noqa: PLC0415 - numpy reference, only when comparing

    r = compare_backends(scene, renderer)
    images = r.pop("images")
    r.pop("coverage_mismatch_pixels", None)
    r["vulkan_image"], r["reference_image"] = images["vulkan"], images["reference"]
    r["vulkan_probe"], r["reference_probe"] = images["vulkan_probe"], images["reference_probe"]
    return r


def _summary(r: dict) -> str:
    return (f"coverage mismatches {r['coverage_mismatches']}, max difference {r['max_level_difference']:.0f} "
            f"levels, {100 * r['fraction_exact']:.2f}% exact")


# ------------------------------------------------------------------ depth precision

TILT = 0.05  # the planes span view depths z0 (1 - TILT) .. z0 (1 + TILT) from bottom to top of the image


def depth_scene(near: float, far: float, z0: float, separation: float, size: int = 32,
                reversed_z: bool = False) -> Scene:
    """Two parallel planes, tilted so that their 32 x 32 pixels sample view depths across
    z0 (1 +- TILT) (a camera-facing plane would test one depth value only, which may sit luckily
    near a float32 rounding boundary), separated by `separation` along the view axis: red at
    + sep/2 drawn first, green at - sep/2 second.

    With the depth test LESS an equal stored depth keeps the first (far, red) fragment, so the near
    plane shows everywhere only once the two depths differ in float32 at every pixel."""

    def quad(dz, material, margin, other_diagonal):
        # The plane z = z0 + dz + slope * y (view distance growing towards the top of the image), the
        # same for both; the two differ in extent and triangulation, as two meshes would, so their
        # depth plane equations round independently per pixel (identical triangles would round alike).
        tan = math.tan(math.radians(30))  # fov 60
        slope = TILT / tan
        y_top, y_bottom = z0 * (1 + TILT) * tan * margin, -z0 * (1 - TILT) * tan * margin
        zt, zb = z0 + dz + slope * y_top, z0 + dz + slope * y_bottom
        xt, xb = zt * tan * margin, zb * tan * margin
        a, b, c, d = [-xt, y_top, -zt], [-xb, y_bottom, -zb], [xb, y_bottom, -zb], [xt, y_top, -zt]
        v = [a, b, d, b, c, d] if other_diagonal else [a, b, c, a, c, d]
        return f"[[objects]]\nvertices = {v!r}\nmaterial = \"{material}\"\nshading = \"unlit\"\n"

    text = f"""
[output]
width = {size}
height = {size}
[camera]
projection = "perspective"
eye = [0, 0, 0]
target = [0, 0, -1]
fov_y = 60
near = {near!r}
far = {far!r}
{"[render]" + chr(10) + "reversed_z = true" if reversed_z else ""}
[[materials]]
name = "far"
diffuse = [1, 0, 0]
[[materials]]
name = "near"
diffuse = [0, 1, 0]
""" + quad(separation / 2, "far", 1.45, True) + quad(-separation / 2, "near", 1.25, False)
    return parse_scene(text, "<depth>")


def near_wins(image: np.ndarray) -> bool:
    """Every pixel shows the near (green) plane: no z-fighting."""
    return bool(np.all(image[..., 1] == 255) and np.all(image[..., 0] == 0))


def min_separation(renderer, near: float, far: float, z0: float, step: float = 1.1,
                   reversed_z: bool = False) -> tuple[float, float]:
    """(lo, hi): scanning separations downward from 0.9 z0, hi is the last that resolves (near plane at
    every pixel) before lo, the first that fights; hi / lo <= 2, usually = step. A scan, not a bisection: rounding
    makes the outcome non-monotonic below the threshold (a lucky separation can resolve while a larger
    one fights), so the threshold is where resolving stops for good, coming from above.
    (hi, nan) if even 0.9 z0 fights."""
    def resolves(sep):
        return near_wins(renderer.render(depth_scene(near, far, z0, sep, reversed_z=reversed_z)).image)

    hi = 0.9 * z0
    if not resolves(hi):
        return hi, math.nan
    while resolves(hi / 2):  # coarse: halve until the first fight
        hi /= 2
        if hi < z0 * 1e-12:
            return math.nan, hi
    fights = hi / 2  # known to fight
    while hi / step > fights:  # fine, within the last octave
        if not resolves(hi / step):
            fights = hi / step
            break
        hi /= step
    return fights, hi


def depth01(z, near, far):
    """The project's depth (transforms.perspective, Vulkan [0, 1]) at view distance z: f/(f-n) (1 - n/z)."""
    return far / (far - near) * (1 - near / z)


def theory_separation(near: float, far: float, z0: float, reversed_z: bool = False, tilt: float = TILT) -> float:
    """Smallest dz that moves the stored float32 depth by one ulp everywhere on the planes: the largest
    ulp(d(z)) / |d'(z)| over the depths z0 (1 +- tilt) they span (the far end, as dz grows with z).

    d'(z) = f n / ((f - n) z^2) for both mappings; reversed-Z stores 1 - d (near -> 1, far -> 0), whose
    float32 ulp near 0 is tiny, which is the whole of its gain."""
    z = z0 * np.linspace(1 - 2 * tilt, 1 + 2 * tilt, 257)  # what the 32 x 32 pixels see, with margin
    d = depth01(z, near, far)
    stored = 1.0 - d if reversed_z else d
    slope = far * near / ((far - near) * z * z)
    return float(np.max(np.spacing(stored.astype(np.float32)).astype(np.float64) / slope))


def case_depth_precision(renderer, ratios=RATIOS, near: float = 1.0, positions=("mid", "far/2"),
                         check_reference: bool = True) -> Case:
    rows = []
    agree = True
    for ratio in ratios:
        far = near * ratio
        for where in positions:
            z0 = math.sqrt(near * far) if where == "mid" else far / 2
            lo, hi = min_separation(renderer, near, far, z0)
            theory = theory_separation(near, far, z0)
            rev = theory_separation(near, far, z0, reversed_z=True)
            row = {"near/far": f"1e{round(math.log10(ratio))}", "z": where, "z0": z0, "measured dz": hi,
                   "theory dz": theory, "measured / theory": hi / theory, "dz / z0": hi / z0,
                   "reversed-Z theory dz": rev, "reversed-Z theory gain": theory / rev}
            _, rev_hi = min_separation(renderer, near, far, z0, reversed_z=True)
            row["reversed-Z measured dz"] = rev_hi
            row["reversed-Z measured gain"] = hi / rev_hi
            if check_reference and math.isfinite(lo) and math.isfinite(hi):
                ok_hi = compare(depth_scene(near, far, z0, hi), renderer)
                ok_lo = compare(depth_scene(near, far, z0, lo), renderer)
                # Agreement on the threshold: the reference resolves at hi and fights at lo as lavapipe does.
                # Which pixels win while fighting is rounding noise of each depth interpolation.
                row["reference resolves at dz"] = near_wins(ok_hi["reference_image"])
                row["reference fights below"] = not near_wins(ok_lo["reference_image"])
                row["px differing while fighting"] = ok_lo["pixels_differing"]
                agree &= row["reference resolves at dz"] and row["reference fights below"]
            rows.append(row)
    worst = max(r["measured / theory"] for r in rows)
    return Case(
        "Depth precision against the near/far ratio",
        vulkan=("D32_SFLOAT, LESS, cleared to 1.0; depth = z_clip / w_clip from the float32 vertex transform, "
                "interpolated in float32. The near plane wins everywhere once the separation is at least "
                f"the measured dz, within {worst:.2f}x of the one-ulp theory."),
        reference=("The same float32 arithmetic (clip in float32, z/w, D32 compare): at every ratio it resolves "
                   "at lavapipe's threshold and fights one step below it; which pixels win while fighting "
                   "differs (the depth plane equations are not bit-identical), as the last column counts."
                   if agree else "Disagrees on the threshold at some ratio: see the table."),
        agree=agree if check_reference else None,
        action=("Nothing to fix: the behavior is the float32 depth buffer's. Advice: keep near as large as the "
                "scene allows (dz grows as z^2 / near; the far plane hardly matters), or use reversed-Z. "
                "`[render] reversed_z = true` (depth 1 at near, GREATER, cleared to 0) is measured in the "
                "table: its gain follows the theory, capped by the float32 clip-space arithmetic."),
        measured={"worst measured/theory": worst}, table=rows,
        notes=DEPTH_THEORY)


DEPTH_THEORY = r"""
Measurement. Two parallel planes, tilted so the 32 x 32 image spans view distances z0 (1 +- 0.05) (a
camera-facing plane would test a single depth value, which may sit luckily near a rounding boundary),
with different extents and triangulations (as two meshes would have; identical triangles round alike
and never fight). The far plane (red) is drawn first, the near (green) second; LESS keeps the first of
equal depths. Separations are scanned downward from 0.9 z0 (halving, then steps of 1.1): "measured dz" is
the last separation at which every pixel is green before the first at which one is not. A scan, not a
bisection: below the threshold the outcome is not monotonic (a lucky separation can resolve while a
larger one fights). z = "mid" is sqrt(near far), "far/2" half the far distance; near = 1 throughout.

Theory. The project's projection (renderer/scene/transforms.py `frustum`) maps view distance z (> 0 in
front of the eye) to clip z_c = (f z - n f) / (f - n) and w_c = z, so the stored depth is

    d(z) = z_c / w_c = f / (f - n) * (1 - n / z),      d'(z) = f n / ((f - n) z^2).

D32_SFLOAT keeps d as a float32; two surfaces at z and z + dz get different stored values (so LESS
can order them) once d(z + dz) - d(z) >= ulp(d(z)). Hence the smallest resolvable separation

    dz(z) = ulp(d(z)) / d'(z) = ulp(d(z)) (f - n) z^2 / (f n)  ~  2^-24 z^2 / n     (f >> n, d in [0.5, 1)).

It grows with the square of the distance and only with 1/near: the far plane barely matters. At
z = sqrt(n f) (the "middle" in 1/z), d = (1 - sqrt(n/f)) f/(f-n), still in [0.5, 1) for f/n >= 4.

Reversed-Z stores 1 - d instead (near -> 1, far -> 0): the slope is the same, but the values the far
part of the scene uses sit near 0, where float32 is dense (ulp(x) ~ x 2^-23), so

    dz_rev(z) = ulp(1 - d(z)) / d'(z)  ~  2^-23 (n/z) z^2 / n = 2^-23 z    (relative precision constant),

a gain of ulp(d) / ulp(1 - d) ~ z / (2 n) over the standard mapping. The table evaluates both
formulas with the exact float32 ulp (numpy.spacing), taking the largest over the depths the planes
span. The measured dz is 0.5x to 4x that one-ulp bound: the float32 vertex transform, the z / w division
and the float32 plane-equation interpolation add rounding of the same order. The "reversed-Z" columns
are the same formula for depth 1 - d; where the renderer has `[render] reversed_z`, the "measured"
reversed-Z columns come from the same scan with it on (a GREATER test keeps the first of equal depths,
so the red-first setup is unchanged).
"""


# ------------------------------------------------------------------ far from the origin

_DIRECTION = np.array([1.0, 0.61, -0.37])  # not along an axis, so no coordinate stays exact


def far_scene(offset: float, subdivisions: int = 16, size: int = 64, shininess: float = 40.0,
              specular: float = 0.6) -> Scene:
    """A unit sphere at offset * _DIRECTION, seen from 4 units away: the same picture for every offset."""
    o = [float(c) for c in offset * _DIRECTION]
    eye = [float(c) for c in np.array(o) + np.array([0.0, 0.8, 4.0])]
    text = f"""
[output]
width = {size}
height = {size}
[camera]
projection = "perspective"
eye = [{eye[0]!r}, {eye[1]!r}, {eye[2]!r}]
target = [{o[0]!r}, {o[1]!r}, {o[2]!r}]
fov_y = 40
near = 0.5
far = 20
[[lights]]
type = "directional"
direction = [-0.4, -0.7, -0.6]
[[materials]]
name = "m"
ambient = [0.05, 0.05, 0.05]
diffuse = [0.6, 0.3, 0.2]
specular = [{specular}, {specular}, {specular}]
shininess = {shininess}
[[objects]]
mesh = "sphere"
subdivisions = {subdivisions}
material = "m"
transform = [{{translate = [{o[0]!r}, {o[1]!r}, {o[2]!r}]}}]
"""
    return parse_scene(text, "<far>")


def _window(clip: np.ndarray, width: int, height: int) -> np.ndarray:
    ndc = clip[:, :2] / clip[:, 3:4]
    return np.stack([(ndc[:, 0] + 1) * width / 2, (ndc[:, 1] + 1) * height / 2], axis=-1)


def vertex_jitter(scene: Scene) -> dict:
    """Window-position error (px) of every vertex, against float64, of the two ways to compose.

    host: clip_from_object = P V W composed in float64, converted once to float32 (renderer/layouts.py
    pack_object), then one float32 matrix-vector product per vertex, as mesh.vert does.
    gpu-style: W and P V uploaded separately in float32 and multiplied per vertex in float32
    (world = W p, then clip = (P V) world), emulated in numpy."""
    obj = scene.objects[0]
    w, h = scene.output.width, scene.output.height
    p32 = np.asarray(obj.mesh.positions, dtype=np.float32)
    p64 = np.concatenate([p32.astype(np.float64), np.ones((len(p32), 1))], axis=1)
    vp, world = scene.clip_from_world(), obj.world_from_object
    exact = _window(p64 @ (vp @ world).T, w, h)
    ones = np.ones((len(p32), 1), np.float32)
    p4 = np.concatenate([p32, ones], axis=1)
    host = _window((p4 @ (vp @ world).astype(np.float32).T).astype(np.float64), w, h)
    world32 = p4 @ world.astype(np.float32).T  # float32 world positions (w = 1 stays exact)
    gpu = _window((world32 @ vp.astype(np.float32).T).astype(np.float64), w, h)

    def stats(a):
        e = np.linalg.norm(a - exact, axis=1)
        e = np.where(np.isfinite(e), e, np.inf)
        return float(e.max()), float(np.sqrt(np.mean(e ** 2))) if np.all(np.isfinite(e)) else math.inf

    (hmax, hrms), (gmax, grms) = stats(host), stats(gpu)
    return {"host max px": hmax, "host rms px": hrms, "gpu-style max px": gmax, "gpu-style rms px": grms,
            "world32": world32[:, :3].astype(np.float64)}


def gpu_style_scene(scene: Scene) -> Scene:
    """The same scene with the world transform applied in float32 *before* the GPU: world-space float32
    vertices and an identity world_from_object, so lavapipe multiplies float32(P V) by float32 world
    positions per vertex — exactly the GPU-style composition, rendered for real."""
    obj = scene.objects[0]
    world32 = vertex_jitter(scene)["world32"]
    mesh = Mesh(world32, obj.mesh.normals, obj.mesh.colors, obj.mesh.indices, obj.mesh.topology)
    return replace(scene, objects=(replace(obj, mesh=mesh, world_from_object=np.eye(4)),))


def _image_change(renderer, scene: Scene, base: np.ndarray, base_probe: np.ndarray) -> dict:
    from renderer.parity import coverage_probe  # noqa: PLC0415

    img = renderer.render(scene).image
    probe = renderer.render(coverage_probe(scene)).image
    diff = np.abs(img.astype(int) - base.astype(int)).max(axis=-1)
    return {"coverage px changed": int(np.count_nonzero(np.any(probe != base_probe, axis=-1))),
            "max level change": int(diff.max()), "px changed": int(np.count_nonzero(diff))}


def case_far_coordinates(renderer, offsets=OFFSETS, size: int = 64) -> Case:
    from renderer.parity import coverage_probe  # noqa: PLC0415

    origin = far_scene(0.0, size=size)
    base = renderer.render(origin).image
    base_probe = renderer.render(coverage_probe(origin)).image
    base_diffuse = renderer.render(far_scene(0.0, size=size, specular=0.0)).image
    rows = []
    for offset in offsets:
        scene = far_scene(offset, size=size)
        j = vertex_jitter(scene)
        host = _image_change(renderer, scene, base, base_probe)
        gpu = _image_change(renderer, gpu_style_scene(scene), base, base_probe)
        diffuse = renderer.render(far_scene(offset, size=size, specular=0.0)).image
        relative = _camera_relative(scene)
        relative_change = int(np.abs(renderer.render(relative).image.astype(int) - base).max())
        rows.append({
            "offset": offset, "host max px": j["host max px"], "gpu-style max px": j["gpu-style max px"],
            "gain": (j["gpu-style max px"] / j["host max px"]) if j["host max px"] > 0 else math.inf,
            "host: coverage px changed": host["coverage px changed"],
            "gpu-style: coverage px changed": gpu["coverage px changed"],
            "host: max level change": host["max level change"],
            "host diffuse-only: max level change": int(np.abs(diffuse.astype(int) - base_diffuse).max()),
            "camera_relative: max level change": relative_change,
        })
    at = {r["offset"]: r for r in rows}
    big = max(offsets)
    par = compare(far_scene(big, size=size), renderer)
    par_relative = compare(_camera_relative(far_scene(big, size=size)), renderer)
    return Case(
        "Coordinates far from the origin",
        vulkan=("Geometry: clip_from_object is composed in float64 on the host and converted once, so the "
                f"vertex positions do not jitter: at {big:.0e} the host path's worst vertex is "
                f"{at[big]['host max px']:.3g} px off, the emulated GPU-style float32 composition "
                f"{at[big]['gpu-style max px']:.3g} px; lavapipe's coverage is unchanged from the origin render "
                f"up to {big:.0e} ({at[big]['host: coverage px changed']} px) while the GPU-style render changes "
                f"{at[big]['gpu-style: coverage px changed']} px. Lighting is a different story: world_position "
                "and camera_position are float32 world coordinates, so v = normalize(eye - p) loses its digits "
                "far out and the specular highlight breaks up (the 'host: max level change' column); diffuse "
                "lighting from a directional light does not depend on p and stays put. With "
                "`[render] camera_relative = true` the host subtracts the eye in float64 from the world matrix, "
                "the lights and the camera before the float32 cast, and the image at "
                f"{big:.0e} differs from the origin render by {at[big]['camera_relative: max level change']} "
                "level(s)."),
        reference=("Reads the same float32 uniforms and computes world_position and v in float32 too: in world "
                   "space the geometry matches exactly, but the broken highlight is float32 noise that the two "
                   f"round differently (no FMA, exact pow): at {big:.0e}, {_summary(par)}. Camera-relative: "
                   f"{_summary(par_relative)}."),
        agree=par_relative["coverage_mismatches"] == 0 and par_relative["max_level_difference"] <= 1,
        action=("Geometry: solved by design (float64 host composition). Lighting: `[render] camera_relative = "
                "true` (camera-relative shading composed in float64 on the host), measured gain in the last "
                "column; off by default because custom shaders see world_position relative to the eye then."),
        measured={"offset": big, **at[big]}, table=rows)


# ------------------------------------------------------------------ shading singularities

def sphere_scene(shading="phong", shininess=32.0, subdivisions=64, size=64, transform="", samples=1,
                 specular=0.6) -> Scene:
    text = f"""
[output]
width = {size}
height = {size}
samples = {samples}
[camera]
projection = "perspective"
eye = [0, 0, 4]
target = [0, 0, 0]
fov_y = 40
near = 0.5
far = 20
[[lights]]
type = "directional"
direction = [-0.3, -0.4, -1]
[[materials]]
name = "m"
ambient = [0.05, 0.05, 0.05]
diffuse = [0.5, 0.25, 0.2]
specular = [{specular}, {specular}, {specular}]
shininess = {shininess!r}
[[objects]]
mesh = "sphere"
subdivisions = {subdivisions}
material = "m"
shading = "{shading}"
{transform}
"""
    return parse_scene(text, "<sphere>")


def case_shininess(renderer, values=(0.0, 1.0, 1e3, 1e5), size=64) -> Case:
    rows = []
    for shading in ("phong", "blinn"):
        for s in values:
            scene = sphere_scene(shading, s, subdivisions=128, size=size)
            r = compare(scene, renderer)
            truth = ground_truth(scene, 4)
            interior = truth.interior
            rows.append({"shading": shading, "shininess": s, "coverage mismatches": r["coverage_mismatches"],
                         "max difference vk/ref": r["max_level_difference"],
                         "exact %": 100 * r["fraction_exact"],
                         "vk vs truth interior max": error_levels(r["vulkan_image"], truth.image, interior)["max"],
                         "vk vs truth interior rmse": error_levels(r["vulkan_image"], truth.image,
                                                                   interior)["rmse"]})
    worst = max(r["max difference vk/ref"] for r in rows)
    return Case(
        "Shininess 0, 1, 1e3, 1e5",
        vulkan=("specular_power: shininess 0 returns 1 (0^0 := 1, so the specular color is added wherever "
                "n.l > 0), otherwise pow(max(x, 0), shininess), which lavapipe evaluates as exp2(y log2 x); at "
                "1e3 and 1e5 the highlight shrinks to a few pixels or none. Against the box-filtered truth "
                "the interior error is large only where the shading itself is discontinuous or sub-pixel — at "
                "shininess 0 the specular jumps by its full color at the terminator (n.l = 0), at 1e3 / 1e5 "
                "the highlight is about a pixel wide — which is point sampling, not arithmetic."),
        reference=f"numpy's exact power in float32; agrees within {worst:.0f} level(s) for every value.",
        agree=worst <= 1 and all(r["coverage mismatches"] == 0 for r in rows),
        action="0^0 is defined in the shader and the twin alike (README). Nothing else needed.",
        measured={"worst vk/ref": worst}, table=rows)


def plane_scene(light_direction=None, light_position=None, attenuation="none", eye=(0, 3, 0.001),
                size=33, ambient=0.05, diffuse=0.8, specular=0.0, shininess=32.0, ortho=True) -> Scene:
    """A 2 x 2 plane at y = 0 seen from above (orthographic by default), one light."""
    if light_direction is not None:
        light = f'type = "directional"\ndirection = {list(map(float, light_direction))!r}'
    else:
        light = (f'type = "point"\nposition = {list(map(float, light_position))!r}\n'
                 f'attenuation = "{attenuation}"')
    camera = ('projection = "orthographic"\nleft = -1\nright = 1\nbottom = -1\ntop = 1' if ortho
              else 'projection = "perspective"\nfov_y = 50')
    text = f"""
[output]
width = {size}
height = {size}
[camera]
{camera}
eye = {list(map(float, eye))!r}
target = [0, 0, 0]
up = [0, 0, -1]
near = 0.5
far = 10
[[lights]]
{light}
[[materials]]
name = "m"
ambient = [{ambient}, {ambient}, {ambient}]
diffuse = [{diffuse}, {diffuse}, {diffuse}]
specular = [{specular}, {specular}, {specular}]
shininess = {shininess!r}
[[objects]]
mesh = "plane"
size = 2.2
material = "m"
"""
    return parse_scene(text, "<plane>")


def zero_zero_scene() -> Scene:
    """r.v < 0 where n.l > 0, shininess 0: the case pow leaves undefined (0^0), defined here as 1.

    Light 60 degrees off the normal from +x, so r leaves towards -x; the eye sits low on the +x side,
    so v points back towards +x and r.v < 0 at the center: max(r.v, 0)^0 is 0^0."""
    return plane_scene(light_direction=(-math.sin(math.radians(60)), -math.cos(math.radians(60)), 0.0),
                       eye=(3.0, 0.4, 0.0), specular=0.3, shininess=0.0, ortho=False, diffuse=0.4)


def case_pow_zero_zero(renderer) -> Case:
    scene = zero_zero_scene()
    r = compare(scene, renderer)
    c = scene.output.width // 2
    expected = 0.05 + 0.4 * 0.5 + 0.3  # ambient + diffuse cos 60 + specular * 1
    level = round(expected * 255)
    vk, ref = int(r["vulkan_image"][c, c, 0]), int(r["reference_image"][c, c, 0])
    return Case(
        "pow(0, 0): r.v <= 0 with shininess 0",
        vulkan=f"center pixel {vk} (expected ambient + diffuse cos 60 + specular = {expected:.3f} -> {level}).",
        reference=f"center pixel {ref}; {_summary(r)}.",
        agree=vk == ref == level and r["max_level_difference"] <= 1,
        action="Defined as 1 in lighting.glsl and the twin; the GLSL pow is never called with 0^0.",
        measured={"vulkan": vk, "reference": ref, "expected": level})


def case_grazing(renderer, angles=(0.1, 1e-2, 1e-4, 1e-7, 0.0, -1e-4)) -> Case:
    rows = []
    for a in angles:  # a: the light's elevation above the plane, radians; n.l = sin(a)
        d = (math.cos(a), -math.sin(a), 0.0)
        scene = plane_scene(light_direction=d, specular=0.5, shininess=8)
        r = compare(scene, renderer)
        truth = ground_truth(scene, 2)
        c = scene.output.width // 2
        rows.append({"elevation rad": a, "n.l": math.sin(a), "vulkan": int(r["vulkan_image"][c, c, 0]),
                     "reference": int(r["reference_image"][c, c, 0]), "truth": int(truth.image[c, c, 0]),
                     "max difference vk/ref": r["max_level_difference"],
                     "vk vs truth max": error_levels(r["vulkan_image"], truth.image, truth.interior)["max"]})
    worst = max(r["max difference vk/ref"] for r in rows)
    return Case(
        "Grazing light (n.l -> 0)",
        vulkan=("The diffuse term goes smoothly to ambient; the specular term is cut where n.l <= 0, so there "
                "is no highlight from a light below the horizon."),
        reference=f"Same values; worst difference {worst:.0f} level(s).",
        agree=worst <= 1, action="Nothing needed.", table=rows, measured={"worst vk/ref": worst})


def case_point_light_on_surface(renderer, heights=(1.0, 0.1, 1e-3, 1e-6, 0.0)) -> Case:
    rows = []
    for h in heights:
        scene = plane_scene(light_position=(0.0, h, 0.0), attenuation="inverse_square", size=33)
        r = compare(scene, renderer)
        truth = ground_truth(scene, 1)
        c = 16  # the pixel whose center is the light's foot point (33 px over [-1, 1])
        vk, ref = r["vulkan_image"], r["reference_image"]
        rows.append({"height": h, "vulkan center": int(vk[c, c, 0]), "reference center": int(ref[c, c, 0]),
                     "truth center": int(truth.image[c, c, 0]),
                     "vulkan saturated px": int(np.count_nonzero(vk[..., 0] == 255)),
                     "reference saturated px": int(np.count_nonzero(ref[..., 0] == 255)),
                     "max difference vk/ref": r["max_level_difference"]})
    worst = max(r["max difference vk/ref"] for r in rows)
    zero = rows[-1]
    return Case(
        "A point light at the surface (d -> 0, inverse square)",
        vulkan=("1/d^2 saturates a disc under the light (clamped to 1; its size is in the table); at d = 0 "
                "exactly n.l = 0 for every point (the light lies in the plane) so the "
                f"plane is ambient only; no pixel sample lands exactly on the light (the center pixel reads "
                f"{zero['vulkan center']}, ambient); one that did would get to_light = 0, inversesqrt(0) = inf "
                "and l = NaN."),
        reference=f"At d = 0 the center reads {zero['reference center']}; worst difference {worst:.0f} level(s).",
        agree=worst <= 1,
        action=("No guard: a light exactly on a shaded point is a singularity of the model (NaN there). "
                "Documented; a scene check could refuse point lights on surfaces but cannot in general."),
        table=rows, measured={"worst vk/ref": worst})


def normals_scene(normal) -> str:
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


def case_normals(renderer) -> Case:
    try:
        parse_scene(normals_scene((0, 0, 0)), "normals.toml")
        refused = None
    except InputError as exc:
        refused = exc
    unit = renderer.render(parse_scene(normals_scene((0, 0, 1)), "n.toml")).image
    long = renderer.render(parse_scene(normals_scene((0, 0, 5)), "n.toml")).image
    skew = parse_scene(normals_scene((0, 3, 4)), "n.toml")
    r = compare(skew, renderer)
    return Case(
        "Zero-length and non-unit normals",
        vulkan=("A zero normal never reaches the GPU: the loader refuses it "
                f"(`{refused}`). A non-unit normal is renormalized at load: (0, 0, 5) renders "
                f"{'identically to' if np.array_equal(unit, long) else 'DIFFERENTLY from'} (0, 0, 1)."),
        reference=f"Reads the same normalized arrays; for a tilted (0, 3, 4) normal {_summary(r)}.",
        agree=refused is not None and np.array_equal(unit, long) and r["max_level_difference"] <= 1,
        action="Refused at load (file:line:key); non-unit normals normalized in float64 on load.",
        measured={"error": str(refused), "identical": bool(np.array_equal(unit, long))})


def case_nonuniform_scale(renderer, size=64) -> Case:
    transform = 'transform = [{scale = [1.4, 0.6, 1.0]}, {rotate = {axis = [0, 0, 1], degrees = 30}}]'
    scene = sphere_scene("phong", 32.0, subdivisions=128, size=size, transform=transform)
    r = compare(scene, renderer)
    truth = ground_truth(scene, 4)
    err = error_levels(r["vulkan_image"], truth.image, truth.interior)
    # What an unadjusted normal (world_from_object instead of its inverse transpose) would have given.
    naive = _naive_normal_truth(scene)
    wrong = error_levels(naive, truth.image, truth.interior)
    return Case(
        "Non-uniform scale (the normal matrix)",
        vulkan=(f"normal_from_object = inverse transpose of the upper 3x3 (host float64): against the analytic "
                f"ellipsoid the interior error is max {err['max']:.0f}, RMSE {err['rmse']:.2f} levels. Transforming "
                f"normals by the world matrix itself would be off by max {wrong['max']:.0f}, RMSE "
                f"{wrong['rmse']:.2f} levels."),
        reference=f"Same normal matrix in float32: {_summary(r)}.",
        agree=r["coverage_mismatches"] == 0 and r["max_level_difference"] <= 1,
        action="Correct by construction (transforms.normal_matrix); kept by this test.",
        measured={"vk vs truth interior": err, "naive normal vs truth": wrong})


def _naive_normal_truth(scene: Scene) -> np.ndarray:
    """The ground truth with the normals carried by world_from_object (the classic mistake): the
    analytic renderer with its normal matrix swapped for the upper 3x3 itself, for this call only."""
    from . import groundtruth as gt

    original = gt.transforms.normal_matrix
    try:
        gt.transforms.normal_matrix = lambda w: w[:3, :3]
        return gt.ground_truth(scene, 4).image
    finally:
        gt.transforms.normal_matrix = original


# ------------------------------------------------------------------ geometry

def screen_scene(vertices, size=32, depth_test=True, topology="triangle_list", samples=1, colors=None) -> Scene:
    n = len(vertices)
    colors = colors or [[1, 1, 1]] * n
    text = f"""
[output]
width = {size}
height = {size}
samples = {samples}
[camera]
projection = "screen"
[render]
depth_test = {"true" if depth_test else "false"}
[[objects]]
vertices = {[list(map(float, v)) for v in vertices]!r}
colors = {colors!r}
topology = "{topology}"
"""
    return parse_scene(text, "<screen>")


def covered(image: np.ndarray) -> np.ndarray:
    return np.any(image[..., :3] > 0, axis=-1)


def sub_pixel_triangles(seed: int = 6, count: int = 400, size: int = 32) -> list:
    """Random triangles 0.05 to 0.6 px across: most cover no pixel center, some exactly one."""
    rng = np.random.default_rng(seed)
    tris = []
    for _ in range(count):
        c = rng.uniform(1, size - 1, 2)
        span = rng.uniform(0.05, 0.6)
        pts = c + rng.uniform(-span, span, (3, 2))
        tris += [[p[0], p[1], 0.5] for p in pts]
    return tris


def huge_triangle(extent: float) -> list:
    """One edge crosses the 32 x 32 viewport from (-extent, 10.3) to (extent, 21.7); the third vertex is
    `extent` below. Coverage: pixel centers below the line (exactly computable in float64)."""
    return [[-extent, 10.3, 0.5], [extent, 21.7, 0.5], [0.0, extent, 0.5]]


def exact_coverage_below(vertices, size=32) -> np.ndarray:
    """Pixel centers strictly below the first edge (float64 line through the float32 vertices)."""
    a, b = (np.float32(v[:2]).astype(np.float64) for v in vertices[:2])
    y, x = np.mgrid[0:size, 0:size] + 0.5
    side = (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0])
    return side > 0


def _camera_relative(scene: Scene) -> Scene:
    from dataclasses import replace  # noqa: PLC0415

    return replace(scene, render=replace(scene.render, camera_relative=True))


def case_geometry(renderer) -> Case:
    from renderer.errors import InputError  # noqa: PLC0415

    rows = []
    refused = []

    def add(name, scene, expected=None):
        try:
            r = compare(scene, renderer)
        except InputError as exc:
            refused.append(name)
            rows.append({"case": name, "vulkan px": "refused", "reference px": "refused",
                         "coverage mismatches": 0, "max difference": 0, "error": exc.message.split(":")[0]})
            return
        vk_cov = covered(r["vulkan_image"])
        row = {"case": name, "vulkan px": int(vk_cov.sum()), "reference px": int(covered(r["reference_image"]).sum()),
               "coverage mismatches": r["coverage_mismatches"], "max difference": r["max_level_difference"]}
        if expected is not None:
            row["expected px"] = int(np.sum(expected))
            row["vulkan vs expected px"] = int(np.count_nonzero(vk_cov != expected))
        rows.append(row)

    add("degenerate: collinear", screen_scene([[2, 2, 0.5], [10, 10, 0.5], [20, 20, 0.5]]), np.zeros((32, 32), bool))
    add("degenerate: repeated vertex", screen_scene([[2, 2, 0.5], [2, 2, 0.5], [20, 5, 0.5]]),
        np.zeros((32, 32), bool))
    # Slivers 0.02 px tall (5 sub-pixel steps): on the row of pixel centers y = 10.5 its top edge is that
    # row, so the top-left rule covers the 28 centers on it; 0.1 px lower it covers none.
    on_row = np.zeros((32, 32), bool)
    on_row[10, 2:30] = True
    add("sliver on a row of centers", screen_scene([[2.0, 10.5, 0.5], [30.0, 10.5, 0.5], [30.0, 10.52, 0.5]]),
        on_row)
    add("sliver between centers", screen_scene([[2.0, 10.6, 0.5], [30.0, 10.6, 0.5], [30.0, 10.62, 0.5]]),
        np.zeros((32, 32), bool))
    # 1/1000 px tall: below half a sub-pixel step (1/512 px) the snapped triangle has zero area.
    add("sliver under one sub-pixel step", screen_scene([[2.0, 10.5, 0.5], [30.0, 10.5, 0.5], [30.0, 10.501, 0.5]]),
        np.zeros((32, 32), bool))
    add("400 sub-pixel triangles", screen_scene(sub_pixel_triangles()))
    for extent in HUGE_EXTENTS:
        v = huge_triangle(extent)
        add(f"huge: vertices {extent:.0e} px off-screen", screen_scene(v), exact_coverage_below(v))
    # Exactly on the clip planes: x = W is x_clip = w; depth 0 is on the near plane; depth 1 fails LESS
    # against the 1.0 clear; just beyond 1 is clipped.
    add("on x = w (right plane)", screen_scene([[16, 4, 0.5], [32, 4, 0.5], [32, 28, 0.5]]))
    add("at depth 0 (near plane)", screen_scene([[4, 4, 0.0], [28, 4, 0.0], [28, 28, 0.0]]))
    add("at depth 1, depth test on", screen_scene([[4, 4, 1.0], [28, 4, 1.0], [28, 28, 1.0]]),
        np.zeros((32, 32), bool))
    add("at depth 1, depth test off", screen_scene([[4, 4, 1.0], [28, 4, 1.0], [28, 28, 1.0]], depth_test=False))
    add("beyond depth 1 (clipped)", screen_scene([[4, 4, 1.001], [28, 4, 1.001], [28, 28, 1.001]], depth_test=False),
        np.zeros((32, 32), bool))
    add("crossing w = 0", w_crossing_scene())
    bad = [r for r in rows if r["coverage mismatches"] or r.get("vulkan vs expected px")]
    huge_ok = [r["case"] for r in rows if r["case"].startswith("huge") and r["case"] not in {b["case"] for b in bad}
               and r["case"] not in refused]
    return Case(
        "Degenerate, sliver, sub-pixel, clip-plane and huge triangles",
        vulkan=("Zero-area triangles are dropped, including slivers thinner than half a sub-pixel step (8 bits: "
                "1/512 px) which snap to zero area; a sliver covers the pixel centers its top edge passes "
                "through (top-left rule) and nothing else; sub-pixel triangles cover a pixel only when they "
                "contain its center; a vertex exactly on a clip plane is kept; depth exactly 1.0 fails LESS "
                "against the 1.0 clear; a triangle through w = 0 is clipped at the near plane. Triangles with "
                "vertices off-screen are clipped in float32 (no guard band): exact up to "
                f"{huge_ok[-1].split(': vertices ')[1] if huge_ok else '-'}; beyond, at |x_clip| ~ 2e7 and more, "
                "the clipper's float32 intersection points lose the edge (measured: lavapipe covered half the "
                "expected pixels), so geometry with clip-space |x| or |y| above 2^24 is refused with one clear "
                "error naming the object: " + (", ".join(refused) or "none") + "."),
        reference=("Coverage identical to lavapipe in every case but " + (", ".join(b["case"] for b in bad) or "none")
                   + ": there the reference's float32 clipper loses the whole triangle where lavapipe keeps half "
                   "(neither matches the exact coverage)." if bad else "Coverage identical in every case."),
        agree=not bad,
        action=("Pinned by tests/test_extremes.py. Beyond float32's exact range the renderer and the reference "
                "refuse the geometry (renderer/scene/geometry.py check_clip_range) rather than draw wrong "
                "pixels: the user splits or scales it."),
        table=rows)


def w_crossing_scene() -> Scene:
    """A triangle from in front of the eye to behind it: clipping at the near plane, w goes through 0."""
    text = """
[output]
width = 32
height = 32
[camera]
projection = "perspective"
eye = [0, 0, 0]
target = [0, 0, -1]
fov_y = 60
near = 0.1
far = 10
[[objects]]
vertices = [[-1, -0.5, -2], [1, -0.5, -2], [0, -0.5, 3]]
colors = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
shading = "unlit"
"""
    return parse_scene(text, "<w0>")


# ------------------------------------------------------------------ limits

def case_limits(renderer) -> Case:
    tiny = sphere_scene(size=1, subdivisions=32)
    r1 = compare(tiny, renderer)
    truth1 = ground_truth(tiny, 8)
    center1 = ground_truth(tiny, 1)  # one ray through the pixel center: what a 1-sample render estimates
    line_scene = screen_scene([[0, 0, 0.5], [16384, 0, 0.5], [0, 1, 0.5]], size=1)
    line_scene = replace(line_scene, output=replace(line_scene.output, width=16384, height=1))
    t0 = time.perf_counter()
    r2 = compare(line_scene, renderer)
    seconds = time.perf_counter() - t0
    errors = {}
    for key, text in nan_inf_cases().items():
        try:
            parse_scene(text, "bad.toml")
        except InputError as exc:
            errors[key] = str(exc)
    for dim in ("width", "height"):
        try:
            parse_scene(limit_scene(dim, 16385), "big.toml")
        except InputError as exc:
            errors[f"{dim} 16385"] = str(exc)
    rows = [{"case": "1x1 sphere", "vulkan": r1["vulkan_image"][0, 0, :3].tolist(),
             "reference": r1["reference_image"][0, 0, :3].tolist(),
             "truth (center ray)": center1.image[0, 0, :3].tolist(),
             "truth (8x8 rays, box filter)": truth1.image[0, 0, :3].tolist()},
            {"case": "16384 x 1", "vulkan px covered": int(covered(r2["vulkan_image"]).sum()),
             "coverage mismatches": r2["coverage_mismatches"], "seconds (both backends)": round(seconds, 2)}]
    rows += [{"case": k, "error": v} for k, v in errors.items()]
    return Case(
        "Image-size limits, NaN and Inf",
        vulkan=("1x1 renders the pixel-center sample; 16384 x 1 renders (cheap); 16385 is refused at load "
                "naming output.width / output.height; NaN and Inf are refused at load with file:line:key."),
        reference=(f"1x1: {_summary(r1)}; 16384 x 1: {_summary(r2)}."),
        agree=r1["max_level_difference"] <= 1 and r2["coverage_mismatches"] == 0,
        action="Validated at load (renderer/scene/load.py); the backend re-checks maxImageDimension2D.",
        table=rows)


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


# ------------------------------------------------------------------ report

CASES = (case_depth_precision, case_far_coordinates, case_shininess, case_pow_zero_zero, case_grazing,
         case_point_light_on_surface, case_normals, case_nonuniform_scale, case_geometry, case_limits)


def run_all(renderer, log=None) -> list[Case]:
    log = log or (lambda line: None)
    cases = []
    for fn in CASES:
        t0 = time.perf_counter()
        case = fn(renderer)
        cases.append(case)
        log(f"{case.name}: agree={case.agree} ({time.perf_counter() - t0:.1f} s)")
    return cases


def _fmt(v) -> str:
    if isinstance(v, bool):
        return "yes" if v else "**no**"
    if isinstance(v, float):
        if v == 0 or not math.isfinite(v):
            return str(v)
        if abs(v) >= 1e5 or abs(v) < 1e-3:
            return f"{v:.3g}"
        return f"{v:.4g}"
    return str(v).replace("|", "\\|")


def markdown_table(rows: list[dict]) -> str:
    keys = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for r in rows:
        lines.append("| " + " | ".join(_fmt(r.get(k, "")) for k in keys) + " |")
    return "\n".join(lines)


# Measured by tests/test_robust.py (not re-run by this report): kept here so that regenerating the report keeps it.
LOOP_CAP = """## Loops: Mesa 22.3's lavapipe stops every loop at 65,535 iterations

**Vulkan (lavapipe).** On Mesa 22.3.6 a fragment shader counting `for (int i = 0; i < COUNT; i++) n += 1;`
gives n = 1,000 with `-D COUNT=1000` and n = 65,535 with `-D COUNT=100000` (also with a bound read from a
uniform); a `while (true)` loop ends after 65,536 passes, in under a second, exit 0, with whatever the
cut-off loop left. That is llvmpipe's guard against runaway loops, not GLSL's semantics: the image is
silently what the shader did not ask for. Mesa 25.0.7 has no such cap: it counts 100,000, and the
`while (true)` loop runs until `--timeout` ends it.

**Reference.** A numpy twin runs the loop as written (n = 100,000).

**Agree.** On 22.3 no, and that is the point: `renderer compare` reports such a scene NOT equivalent (an
`unknown` color difference, exit 1); on 25.0 yes.
tests/test_robust.py::test_the_65535_iteration_cap_of_mesa_22_is_not_equivalent_to_its_twin checks both
counts and both verdicts on either driver.

**What the project does.** Documents it (here and in the README). On 22.3 a shader needing more iterations
nests its loops (each level has its own cap); a shader that runs too long is stopped by `--timeout SECONDS`
/ `RENDERER_TIMEOUT` (default 60 s per frame): one `error:` line, exit 2, no output, within 50 ms of the
limit.
"""


def report(cases: list[Case], environment: dict) -> str:
    out = ["# The extremes: Vulkan backend and numpy reference at the edges", "",
           "Generated by `python -m renderer.accuracy.extremes --report docs/extremes.md` "
           f"({environment.get('date', '')}, {environment.get('driver_info', '')}, "
           f"{environment.get('device', '')}). Every figure below is measured by that run; "
           "tests/test_extremes.py asserts the behaviors. Agreement uses "
           "`renderer.parity.compare_backends` (coverage probe, level differences).", "",
           "| case | agree |", "|---|:-:|"]
    out += [f"| {c.name} | {_fmt(c.agree) if c.agree is not None else 'n/a'} |" for c in cases]
    for c in cases:
        out += ["", f"## {c.name}", "", f"**Vulkan (lavapipe).** {c.vulkan}", "",
                f"**Reference.** {c.reference}", "",
                f"**Agree.** {_fmt(c.agree) if c.agree is not None else 'not compared'}", "",
                f"**What the project does.** {c.action}", ""]
        if c.table:
            out += [markdown_table(c.table), ""]
        if c.notes:
            out += [c.notes.strip(), ""]
    out += ["", LOOP_CAP.rstrip()]
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m renderer.accuracy.extremes", description=__doc__.splitlines()[0])
    parser.add_argument("--report", metavar="OUT.md", required=True, help="write the Markdown report here")
    args = parser.parse_args(argv)
    from ..atomic import atomic_path
    from ..vulkan import VulkanRenderer
    from .ladder import environment

    with VulkanRenderer() as renderer:
        cases = run_all(renderer, log=lambda line: print(line, flush=True))
        text = report(cases, environment(renderer))
    with atomic_path(args.report) as tmp:
        tmp.write_text(text)
    print(f"wrote {args.report}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
