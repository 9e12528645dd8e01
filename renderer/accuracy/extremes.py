"""The extremes: what the Vulkan backend and the numpy reference do at the edges, measured.

Takes a `VulkanRenderer` (the tests pass the session one, validation on) and runs small scenes
(renderer/accuracy/extremes_scenes.py) at the edges of what the renderer accepts: depth precision against
the near/far ratio (a scan of the separation of two parallel planes, against the 1/z theory for a float32
D32 buffer, with and without `[render] reversed_z`), coordinates far from the origin (the host's float64
composition of clip_from_object against an emulated float32 "GPU-style" composition, and
`camera_relative`), shading singularities (shininess 0 to 1e5 and pow's 0^0, grazing light, a point light
on the surface, zero and non-unit normals, non-uniform scale), degenerate, sliver, sub-pixel, w = 0
crossing, on-clip-plane and huge triangles, the input limits (1x1, 16384 x 1, 16385, NaN and Inf), and
textures (a checker floor at grazing elevations, 1e-6 to 1e7 repeats, 1x1 to 8192 x 8192 texels, every
filter and wrap, against filtering.py's ray-cast truth).
Each case function hands on a `Case` of data only: its key and title, whether Vulkan and the reference
agree (renderer.parity.compare_backends), the measured figures and a table of rows. The prose is the
report template's (extremes.md.j2, rendered by extremes_report.py).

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
from .extremes_scenes import (
    TILT,
    depth_scene,
    far_scene,
    floor_corners,
    limit_scene,
    nan_inf_cases,
    normals_scene,
    plane_scene,
    screen_scene,
    sphere_scene,
    texture_floor_scene,
    w_crossing_scene,
    zero_zero_scene,
)
from .groundtruth import error_levels, ground_truth

HUGE_EXTENTS = (1e5, 1e7, 1e8, 3e8, 1e9)
RATIOS = (1e2, 1e3, 1e4, 1e5, 1e6, 1e7)
OFFSETS = (0.0, 1e3, 1e4, 1e5, 1e6, 1e7)
EPS32 = 2.0 ** -24  # half an ulp of 1 in float32: the spacing just below 1.0


@dataclass
class Case:
    """What one case measured: the template (extremes.md.j2) finds it by `key` and writes the prose."""
    key: str
    name: str
    agree: bool | None  # None: not compared
    measured: dict = field(default_factory=dict)
    table: list[dict] = field(default_factory=list)


def compare(scene: Scene, renderer) -> dict:
    """renderer.parity.compare_backends without the images: the figures a report needs."""
    from renderer.parity import compare_backends  # noqa: PLC0415 - numpy reference, only when comparing

    r = compare_backends(scene, renderer)
    images = r.pop("images")
    r.pop("coverage_mismatch_pixels", None)
    r["vulkan_image"], r["reference_image"] = images["vulkan"], images["reference"]
    r["vulkan_probe"], r["reference_probe"] = images["vulkan_probe"], images["reference_probe"]
    return r


def _figures(r: dict) -> dict:
    """What the report says of one comparison: coverage mismatches, max level difference, share exact."""
    return {k: r[k] for k in ("coverage_mismatches", "max_level_difference", "fraction_exact")}


# ------------------------------------------------------------------ depth precision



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
    return Case("depth_precision", "Depth precision against the near/far ratio",
                agree=agree if check_reference else None,
                measured={"worst measured/theory": worst, "reference agrees": agree}, table=rows)



# ------------------------------------------------------------------ far from the origin



def _window(clip: np.ndarray, width: int, height: int) -> np.ndarray:
    from reference.viewport import to_window  # noqa: PLC0415 - the one window transform, exact in float64

    return to_window(clip, width, height, dtype=np.float64)[:, :2]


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


def _difference(image: np.ndarray, base: np.ndarray):
    """renderer.imagediff of two renders, nothing tolerated: max_abs is the largest level change over every
    channel, bad_pixels the pixels that changed at all."""
    from ..imagediff import DiffOptions, compare_images, image_from_array

    # Every stored sample counts (alpha "straight"): a change under alpha 0 is a change of the render.
    return compare_images(image_from_array(base), image_from_array(image), DiffOptions(alpha="straight"))


def _image_change(renderer, scene: Scene, base: np.ndarray, base_probe: np.ndarray) -> dict:
    from renderer.parity import coverage_probe  # noqa: PLC0415

    diff = _difference(renderer.render(scene).image, base)
    probe = renderer.render(coverage_probe(scene)).image
    return {"coverage px changed": int(np.count_nonzero(np.any(probe != base_probe, axis=-1))),
            "max level change": round(diff.max_abs), "px changed": diff.bad_pixels}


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
        relative_change = round(_difference(renderer.render(relative).image, base).max_abs)
        rows.append({
            "offset": offset, "host max px": j["host max px"], "gpu-style max px": j["gpu-style max px"],
            "gain": (j["gpu-style max px"] / j["host max px"]) if j["host max px"] > 0 else math.inf,
            "host: coverage px changed": host["coverage px changed"],
            "gpu-style: coverage px changed": gpu["coverage px changed"],
            "host: max level change": host["max level change"],
            "host diffuse-only: max level change": round(_difference(diffuse, base_diffuse).max_abs),
            "camera_relative: max level change": relative_change,
        })
    at = {r["offset"]: r for r in rows}
    big = max(offsets)
    par = compare(far_scene(big, size=size), renderer)
    par_relative = compare(_camera_relative(far_scene(big, size=size)), renderer)
    return Case("far_coordinates", "Coordinates far from the origin",
                agree=par_relative["coverage_mismatches"] == 0 and par_relative["max_level_difference"] <= 1,
                measured={"offset": big, **at[big], "parity": _figures(par),
                          "parity camera_relative": _figures(par_relative)}, table=rows)


# ------------------------------------------------------------------ shading singularities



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
    return Case("shininess", "Shininess 0, 1, 1e3, 1e5",
                agree=worst <= 1 and all(r["coverage mismatches"] == 0 for r in rows),
                measured={"worst vk/ref": worst}, table=rows)






def case_pow_zero_zero(renderer) -> Case:
    scene = zero_zero_scene()
    r = compare(scene, renderer)
    c = scene.output.width // 2
    expected = 0.05 + 0.4 * 0.5 + 0.3  # ambient + diffuse cos 60 + specular * 1
    level = round(expected * 255)
    vk, ref = int(r["vulkan_image"][c, c, 0]), int(r["reference_image"][c, c, 0])
    return Case("pow_zero_zero", "pow(0, 0): r.v <= 0 with shininess 0",
                agree=vk == ref == level and r["max_level_difference"] <= 1,
                measured={"vulkan": vk, "reference": ref, "expected": level, "expected value": expected,
                          "parity": _figures(r)})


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
    return Case("grazing", "Grazing light (n.l -> 0)", agree=worst <= 1, table=rows,
                measured={"worst vk/ref": worst})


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
    return Case("point_light_on_surface", "A point light at the surface (d -> 0, inverse square)",
                agree=worst <= 1, table=rows, measured={"worst vk/ref": worst})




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
    return Case("normals", "Zero-length and non-unit normals",
                agree=refused is not None and np.array_equal(unit, long) and r["max_level_difference"] <= 1,
                measured={"error": str(refused), "identical": bool(np.array_equal(unit, long)),
                          "parity": _figures(r)})


def case_nonuniform_scale(renderer, size=64) -> Case:
    transform = [{"scale": [1.4, 0.6, 1.0]}, {"rotate": {"axis": [0, 0, 1], "degrees": 30}}]
    scene = sphere_scene("phong", 32.0, subdivisions=128, size=size, transform=transform)
    r = compare(scene, renderer)
    truth = ground_truth(scene, 4)
    err = error_levels(r["vulkan_image"], truth.image, truth.interior)
    # What an unadjusted normal (world_from_object instead of its inverse transpose) would have given.
    naive = _naive_normal_truth(scene)
    wrong = error_levels(naive, truth.image, truth.interior)
    return Case("nonuniform_scale", "Non-uniform scale (the normal matrix)",
                agree=r["coverage_mismatches"] == 0 and r["max_level_difference"] <= 1,
                measured={"vk vs truth interior": err, "naive normal vs truth": wrong, "parity": _figures(r)})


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
    failed = {b["case"] for b in bad} | set(refused)
    huge_ok = [extent for extent in HUGE_EXTENTS if f"huge: vertices {extent:.0e} px off-screen" not in failed]
    return Case("geometry", "Degenerate, sliver, sub-pixel, clip-plane and huge triangles", agree=not bad,
                measured={"refused": refused, "huge exact up to": huge_ok[-1] if huge_ok else None,
                          "disagreeing": [b["case"] for b in bad]}, table=rows)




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
    return Case("limits", "Image-size limits, NaN and Inf",
                agree=r1["max_level_difference"] <= 1 and r2["coverage_mismatches"] == 0,
                measured={"parity 1x1": _figures(r1), "parity 16384x1": _figures(r2)}, table=rows)






# ------------------------------------------------------------------ textures

ELEVATIONS = (10.0, 1.0, 0.1, 0.01)  # degrees above the floor, the grazing rows
UV_SCALES = (1e-6, 1e-3, 1.0, 1e3, 1e5, 1e6, 1e7)  # checker repeats across the floor
WRAP_SCALES = (1e3, 1e6, 1e7)  # the same floor in clamp, mirror and sRGB repeat
FILTERS = (("nearest", False), ("linear", False), ("linear", True))
TEXTURE_SIZES = ((1, 1, 1), (2, 2, 2), (3, 5, 2), (5, 3, 3))  # (width, height, squares)
HUGE_TEXTURE = 8192  # once, at HUGE_TEXTURE_OUTPUT px: its mip chain is ~15 s and ~0.5 GB


def floor_colors(image: np.ndarray, probe: np.ndarray) -> int:
    """Distinct colors among the pixels the floor covers (the coverage probe's lit pixels)."""
    on = np.any(probe[..., :3] > 0, axis=-1)
    return len(np.unique(image[on][:, :3], axis=0)) if on.any() else 0


def floor_interior(probe: np.ndarray) -> np.ndarray:
    """Pixels the floor covers whose four neighbors it covers too: away from its silhouette, where a
    supersampled truth mixes in the background."""
    on = np.any(probe[..., :3] > 0, axis=-1)
    inner = on.copy()
    inner[1:] &= on[:-1]
    inner[:-1] &= on[1:]
    inner[:, 1:] &= on[:, :-1]
    inner[:, :-1] &= on[:, 1:]
    inner[[0, -1]] = False
    inner[:, [0, -1]] = False
    return inner


def texture_row(renderer, group: str, elevation: float, repeats: float, texture=(64, 64, 2),
                filt: str = "linear", mipmaps: bool = True, size: int = 48, distance: float = 3.0,
                half: float = 1.0, supersample: int = 8, wrap: str = "repeat", srgb: bool = False) -> dict:
    """One floor (extremes_scenes.texture_floor_scene): Vulkan against the reference, and the Vulkan image
    against filtering.ground_truth's ray-cast level-0 texels on the floor's interior (supersample^2 rays a
    pixel; 0: not computed) and the floor's mean color against the texels' mean."""
    from .filtering import ground_truth as floor_truth  # noqa: PLC0415

    width, height, squares = texture
    scene = texture_floor_scene(elevation, repeats, (width, height), squares, filt, mipmaps, size, distance, half,
                                wrap, srgb)
    r = compare(scene, renderer)
    # How many texels one float32 ulp of u spans where u is largest: below 1 the texture is resolved, at
    # `width` or more u has no fractional bits left and every fragment reads the same texel column.
    ulp_texels = float(np.spacing(np.float32(repeats))) * width
    row = {"group": group, "elevation deg": elevation, "repeats": repeats, "texture": f"{width}x{height}",
           "filter": filt, "mipmaps": mipmaps, "wrap": wrap + (", sRGB" if srgb else ""), "uv ulp (texels)": ulp_texels,
           "coverage mismatches": r["coverage_mismatches"], "max difference vk/ref": r["max_level_difference"],
           "exact %": 100 * r["fraction_exact"],
           "floor colors vk": floor_colors(r["vulkan_image"], r["vulkan_probe"]),
           "floor colors ref": floor_colors(r["reference_image"], r["reference_probe"])}
    inner = floor_interior(r["vulkan_probe"])
    # Where a pixel spans many repeats its true value is the area mean of the texture: the texel mean.
    texel_mean = scene.materials[0].diffuse_map.texels[..., :3].reshape(-1, 3).mean(axis=0)
    floor_mean = r["vulkan_image"][inner][:, :3].astype(np.float64).mean(axis=0)
    row["vk floor mean - texel mean"] = float(np.max(np.abs(floor_mean - texel_mean)))
    if supersample:  # only where supersample^2 rays resolve what a pixel covers (few repeats)
        truth, _ = floor_truth(scene, supersample, floor_corners(half), repeats)
        err = error_levels(r["vulkan_image"], truth, inner)
        row["vk vs truth rmse"], row["vk vs truth max"] = err["rmse"], err["max"]
    return row


def case_textures(renderer, elevations=ELEVATIONS, scales=UV_SCALES, wrap_scales=WRAP_SCALES, sizes=TEXTURE_SIZES,
                  huge: int | None = HUGE_TEXTURE) -> Case:
    rows = []
    for e in elevations:  # a 200 x 200 floor, 100 repeats, its center 100 away: the horizon at e degrees
        for filt, mipmaps in FILTERS:
            rows.append(texture_row(renderer, "grazing", e, 100.0, filt=filt, mipmaps=mipmaps,
                                    distance=100.0, half=100.0))
    for repeats in scales:
        for filt, mipmaps in FILTERS:
            rows.append(texture_row(renderer, "uv scale", 45.0, repeats, filt=filt, mipmaps=mipmaps,
                                    supersample=8 if repeats <= 1 else 0))
    for repeats in wrap_scales:  # the other addressing paths: clamp and mirror, and sRGB's float path
        for wrap, srgb in (("clamp", False), ("mirror", False), ("repeat", True)):
            for filt, mipmaps in FILTERS[:2]:
                rows.append(texture_row(renderer, "wrap", 45.0, repeats, filt=filt, mipmaps=mipmaps, wrap=wrap,
                                        srgb=srgb, supersample=0))
    for w, h, squares in sizes:
        for filt, mipmaps in FILTERS:
            rows.append(texture_row(renderer, "texture size", 45.0, 3.0, (w, h, squares), filt, mipmaps))
    if huge:
        rows.append(texture_row(renderer, "texture size", 45.0, 1.0, (huge, huge, 64), "linear", True, size=16))
    worst = max(r["max difference vk/ref"] for r in rows)
    mismatches = sum(r["coverage mismatches"] for r in rows)
    label = {("nearest", False): "nearest", ("linear", False): "linear", ("linear", True): "mipmapped"}

    def pick(group, key, value, wrap="repeat"):
        """The rows of one group at one elevation / repeats / texture, by filter label."""
        return {label[(r["filter"], r["mipmaps"])]: r for r in rows
                if r["group"] == group and r[key] == value and r["wrap"] == wrap}

    grazing = [{"elevation": e, **{k: r["vk vs truth rmse"] for k, r in pick("grazing", "elevation deg", e).items()}}
               for e in elevations]
    sizes_rows = [r for r in rows if r["group"] == "texture size"]
    one = [r for r in sizes_rows if r["texture"] == "1x1"]
    measured = {"rows": len(rows), "worst vk/ref": worst, "coverage mismatches": mismatches,
                "all exact": all(r["exact %"] == 100 for r in rows), "grazing": grazing,
                "1x1 colors": max((r["floor colors vk"] for r in one), default=None),
                "1x1 truth max": max((r["vk vs truth max"] for r in one), default=None),
                "tiny": pick("uv scale", "repeats", min(scales)), "huge": pick("uv scale", "repeats", max(scales)),
                # s * 256 W leaves int32 at s = 2^23 / W: the 8-bit path's fixed-point coordinate overflows
                "overflow repeats": 2.0 ** 31 / (256 * 64),
                "huge texture": next((r for r in sizes_rows if r["texture"] == f"{huge}x{huge}"), None)}
    return Case("textures", "Textures: grazing angles, huge and tiny UV scales, 1x1 to 8192² texels",
                agree=worst == 0 and mismatches == 0, measured=measured, table=rows)


# ------------------------------------------------------------------ report

CASES = (case_depth_precision, case_far_coordinates, case_shininess, case_pow_zero_zero, case_grazing,
         case_point_light_on_surface, case_normals, case_nonuniform_scale, case_geometry, case_limits,
         case_textures)


def run_all(renderer, log=None) -> list[Case]:
    log = log or (lambda line: None)
    cases = []
    for fn in CASES:
        t0 = time.perf_counter()
        case = fn(renderer)
        cases.append(case)
        log(f"{case.name}: agree={case.agree} ({time.perf_counter() - t0:.1f} s)")
    return cases



def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m renderer.accuracy.extremes", description=__doc__.splitlines()[0])
    parser.add_argument("--report", metavar="OUT.md", required=True, help="write the Markdown report here")
    args = parser.parse_args(argv)
    from ..atomic import atomic_path
    from ..vulkan import VulkanRenderer
    from .extremes_report import report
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
