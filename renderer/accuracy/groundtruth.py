"""Analytic ground truth: what a sphere-and-plane scene should look like, per pixel, in float64.

Takes a `Scene` whose objects are the built-in `sphere` and `plane` meshes (recognized by regenerating
the built-in and comparing arrays, so any tessellation works) under any affine `world_from_object`
(a non-uniform scale makes an ellipsoid, which is modeled exactly: rays are intersected in object
space and normals carried by the inverse transpose). Hands on a `GroundTruth`: the supersampled
average of the clamped color (`linear`), its UNORM8 conversion (`image`, exactly like an rgba8
attachment: round(clamp(c) * 255), half to even), and masks of which pixels are fully covered by one
object (`interior`) so silhouette aliasing can be told apart from shading error.

The camera is the scene's own: `Scene.clip_from_world()` inverted, so perspective and orthographic,
Vulkan's y-down framebuffer and the [0, 1] depth range come from renderer.scene.transforms and cannot
drift from what the backends use. Sample (i, j) of pixel (x, y) sits at (x + (i + 0.5)/n, y + (j +
0.5)/n): with n = 1 that is the pixel center at +0.5. The lighting is README's formula (Phong r.v,
Blinn n.h, s = 0 where n.l <= 0, 0^0 = 1, inverse-square 1/d^2), evaluated per sample with the exact
surface normal. Gouraud's and flat's truth is that per-pixel Phong: the point is to measure what
interpolating colors costs. There are no shadows, because the renderer has none.

Anything it cannot model raises `UnsupportedScene` with the object and the reason: other meshes, raw
vertices, custom shaders, projective object transforms, the screen camera, depth_test = false.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..scene import meshes, transforms
from ..scene.model import Material, Scene, SceneObject

# Rays per chunk: bounds memory (a few (N, 3) float64 arrays) whatever the image size.
_CHUNK = 1 << 17


class UnsupportedScene(ValueError):
    """The scene has something the analytic ground truth does not model."""


@dataclass
class GroundTruth:
    linear: np.ndarray  # (H, W, 4) float64: mean over the pixel's samples of the clamped color
    image: np.ndarray  # (H, W, 4) uint8: `linear` converted like a UNORM8 attachment
    coverage: np.ndarray  # (H, W) float64: fraction of the pixel's samples that hit any object
    interior: np.ndarray  # (H, W) bool: every sample hit the same object
    object_id: np.ndarray  # (H, W) int: that object's index where interior, -1 elsewhere
    supersample: int


@dataclass(frozen=True)
class _Shape:
    kind: str  # "sphere" | "plane"
    size: float  # sphere radius, or plane side
    index: int
    obj: SceneObject
    object_from_world: np.ndarray
    normal_from_object: np.ndarray
    mirrored: bool  # det < 0: the mesh's outside is clockwise on screen, i.e. a back face


def to_unorm8(color: np.ndarray) -> np.ndarray:
    """Exactly the UNORM8 conversion: clamp to [0, 1], x 255, round to nearest (half to even)."""
    c = np.nan_to_num(np.asarray(color, dtype=np.float64), nan=0.0)
    return np.rint(np.clip(c, 0.0, 1.0) * 255.0).astype(np.uint8)


def identify(obj: SceneObject, index: int = 0) -> tuple[str, float]:
    """("sphere", radius) or ("plane", size) if the object's mesh is that built-in; else UnsupportedScene."""
    where = f"objects[{index}] ({obj.name})"
    if obj.shader is not None:
        raise UnsupportedScene(f"{where}: custom shaders have no analytic ground truth")
    m = obj.mesh
    if m.source is not None or m.topology != "triangle_list" or m.indices is None or m.normals is None:
        raise UnsupportedScene(f"{where}: only the built-in sphere and plane meshes have a ground truth")
    n = len(m.positions)
    # UV sphere with k rings has (k + 1)(2k + 1) vertices; a plane with s subdivisions (s + 1)^2.
    k = int(round((-3 + math.sqrt(1 + 8 * n)) / 4))
    if k >= 3 and (k + 1) * (2 * k + 1) == n:
        radius = float(m.positions[0, 1])
        if radius > 0 and _same(m, meshes.sphere(radius, k)):
            return "sphere", radius
    s = int(round(math.sqrt(n))) - 1
    if s >= 1 and (s + 1) ** 2 == n:
        size = float(m.positions[:, 2].max() - m.positions[:, 2].min())
        if size > 0 and _same(m, meshes.plane(size, s)):
            return "plane", size
    raise UnsupportedScene(f"{where}: only the built-in sphere and plane meshes have a ground truth")


def _same(a: meshes.Mesh, b: meshes.Mesh) -> bool:
    scale = float(np.abs(b.positions).max()) or 1.0
    return (a.positions.shape == b.positions.shape and np.array_equal(a.indices, b.indices)
            and np.allclose(a.positions, b.positions, rtol=0, atol=1e-12 * scale)
            and np.allclose(a.normals, b.normals, rtol=0, atol=1e-12))


def _shapes(scene: Scene) -> list[_Shape]:
    if scene.camera.projection == "screen":
        raise UnsupportedScene("camera.projection: the screen camera has no lighting space to model")
    if not scene.render.depth_test:
        # Without a depth buffer the last triangle drawn wins, which depends on the tessellation order.
        raise UnsupportedScene("render.depth_test: the ground truth models depth-tested scenes only")
    shapes = []
    for i, obj in enumerate(scene.objects):
        kind, size = identify(obj, i)
        if obj.shading not in ("phong", "blinn", "gouraud", "flat", "unlit"):
            raise UnsupportedScene(f"objects[{i}].shading: '{obj.shading}' is not modeled")
        w = obj.world_from_object
        if not np.array_equal(w[3], [0.0, 0.0, 0.0, 1.0]):
            raise UnsupportedScene(f"objects[{i}].transform: a projective matrix is not modeled")
        shapes.append(_Shape(kind, size, i, obj, np.linalg.inv(w), transforms.normal_matrix(w),
                             bool(np.linalg.det(w[:3, :3]) < 0)))
    return shapes


def ground_truth(scene: Scene, supersample: int = 4) -> GroundTruth:
    """The analytic image of `scene` with supersample x supersample rays per pixel, box-filtered."""
    shapes = _shapes(scene)
    out = scene.output
    w, h, n = out.width, out.height, int(supersample)
    if n < 1:
        raise ValueError("supersample must be >= 1")
    world_from_clip = np.linalg.inv(scene.clip_from_world())
    # Reversed-Z (where the renderer has it) puts the near plane at depth 1: t must still grow away
    # from the eye, so that the smallest t is the visible surface.
    near_depth = 1.0 if getattr(scene.render, "reversed_z", False) else 0.0
    eye = scene.camera.position()
    background = np.clip(np.asarray(out.background, dtype=np.float64), 0.0, 1.0)
    offsets = (np.arange(n) + 0.5) / n

    total = w * h * n * n
    color_sum = np.zeros((h * w, 4))
    hits = np.zeros(h * w)
    first_id = np.full(h * w, -2)
    same = np.ones(h * w, bool)
    # Ray r: pixel p = r // (n*n), sub-sample q = r % (n*n); chunks of rays never split a pixel's samples.
    per_chunk = max(1, _CHUNK // (n * n)) * n * n
    for start in range(0, total, per_chunk):
        r = np.arange(start, min(start + per_chunk, total))
        pixel, sub = r // (n * n), r % (n * n)
        px = pixel % w + offsets[sub % n]
        py = pixel // w + offsets[sub // n]
        # Framebuffer -> NDC: the viewport maps x_d in [-1, 1] to [0, W], y_d likewise with y down.
        ndc = np.stack([2 * px / w - 1, 2 * py / h - 1], axis=-1)
        p0 = _unproject(world_from_clip, ndc, near_depth)  # on the near plane
        p1 = _unproject(world_from_clip, ndc, 1.0 - near_depth)  # on the far plane
        d = p1 - p0
        best_t = np.full(len(r), np.inf)
        best_id = np.full(len(r), -1)
        best_n = np.zeros((len(r), 3))
        for shape in shapes:
            t, normal = _intersect(shape, p0, d, scene.render.cull)
            closer = t < best_t  # LESS: on a tie the earlier object keeps the sample
            best_t[closer] = t[closer]
            best_id[closer] = shape.index
            best_n[closer] = normal[closer]
        color = np.tile(background, (len(r), 1))
        for shape in shapes:
            sel = best_id == shape.index
            if np.any(sel):
                p = p0[sel] + best_t[sel, None] * d[sel]
                color[sel, :3] = shade(scene, shape.obj, p, best_n[sel], eye)
                color[sel, 3] = 1.0
        np.add.at(color_sum, pixel, color)
        np.add.at(hits, pixel, best_id >= 0)
        # A pixel is interior when all its samples name the same object (none counts as -1).
        unseen = first_id[pixel] == -2
        first_id[pixel[unseen]] = best_id[unseen]
        same[pixel[best_id != first_id[pixel]]] = False
    linear = (color_sum / (n * n)).reshape(h, w, 4)
    interior = (same & (first_id >= 0)).reshape(h, w)
    object_id = np.where(interior, first_id.reshape(h, w), -1)
    return GroundTruth(linear, to_unorm8(linear), (hits / (n * n)).reshape(h, w), interior, object_id, n)


def _unproject(world_from_clip: np.ndarray, ndc: np.ndarray, depth: float) -> np.ndarray:
    clip = np.concatenate([ndc, np.full((len(ndc), 1), depth), np.ones((len(ndc), 1))], axis=1)
    world = clip @ world_from_clip.T
    return world[:, :3] / world[:, 3:]


def _intersect(shape: _Shape, p0: np.ndarray, d: np.ndarray, cull: str) -> tuple[np.ndarray, np.ndarray]:
    """Nearest visible hit parameter t in [0, 1] along p0 + t d (inf if none) and the world normal there.

    The ray is taken into object space by the inverse affine map, which keeps t: the world hit point is
    p0 + t d. Culling removes hits whose facing (seen from the eye, flipped by a mirroring transform)
    the scene culls, so a culled front hemisphere exposes the inside of the back one, as on the GPU."""
    m = shape.object_from_world
    o = p0 @ m[:3, :3].T + m[:3, 3]
    v = d @ m[:3, :3].T
    candidates = []
    if shape.kind == "sphere":
        r = shape.size
        a = np.einsum("ij,ij->i", v, v)
        b = np.einsum("ij,ij->i", o, v)
        c = np.einsum("ij,ij->i", o, o) - r * r
        disc = b * b - a * c
        ok = disc >= 0
        root = np.sqrt(np.where(ok, disc, 0.0))
        # The stable pair of roots: q = -(b + sign(b) sqrt(disc)), t = q / a and c / q.
        q = -(b + np.copysign(root, b))
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = np.where(ok, q / a, np.inf)
            t2 = np.where(ok & (q != 0), c / q, np.inf)
        for t in (np.minimum(t1, t2), np.maximum(t1, t2)):
            finite = np.where(np.isfinite(t), t, 0.0)  # missed rays: any finite normal, never used
            candidates.append((t, (o + finite[:, None] * v) / r))
    else:
        half = shape.size / 2
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -o[:, 1] / v[:, 1]
        p = o + np.nan_to_num(t, nan=0.0, posinf=0.0, neginf=0.0)[:, None] * v
        inside = np.isfinite(t) & (np.abs(p[:, 0]) <= half) & (np.abs(p[:, 2]) <= half)
        candidates.append((np.where(inside, t, np.inf), np.tile([0.0, 1.0, 0.0], (len(o), 1))))
    best_t = np.full(len(o), np.inf)
    best_n = np.zeros((len(o), 3))
    for t, n_obj in candidates:
        n_world = n_obj @ shape.normal_from_object.T
        n_world /= np.linalg.norm(n_world, axis=1, keepdims=True) + 1e-300
        back = (np.einsum("ij,ij->i", d, n_world) > 0) ^ shape.mirrored
        visible = (t >= 0) & (t <= 1) & (t < best_t)
        if cull == "back":
            visible &= ~back
        elif cull == "front":
            visible &= back
        best_t = np.where(visible, t, best_t)
        best_n[visible] = n_world[visible]
    return best_t, best_n


def shade(scene: Scene, obj: SceneObject, p: np.ndarray, n: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """README's lighting formula in float64 at world points p with unit normals n; (N, 3), clamped."""
    m: Material = obj.material
    if obj.shading == "unlit":
        return np.tile(np.clip(np.asarray(m.diffuse, dtype=np.float64), 0, 1), (len(p), 1))
    blinn = obj.shading == "blinn"
    kd, ks, ka = (np.asarray(c, dtype=np.float64) for c in (m.diffuse, m.specular, m.ambient))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        v = eye - p
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        total = np.zeros((len(p), 3))
        for light in scene.lights:
            att = 1.0
            if light.type == "point":
                to_light = np.asarray(light.position, dtype=np.float64) - p
                d2 = np.einsum("ij,ij->i", to_light, to_light)
                l_vec = to_light / np.sqrt(d2)[:, None]
                if light.attenuation == "inverse_square":
                    att = (1.0 / d2)[:, None]
            else:
                direction = -np.asarray(light.direction, dtype=np.float64)
                l_vec = np.tile(direction / np.linalg.norm(direction), (len(p), 1))
            n_dot_l = np.einsum("ij,ij->i", n, l_vec)
            if blinn:
                h = l_vec + v
                h /= np.linalg.norm(h, axis=1, keepdims=True)
                cos_angle = np.einsum("ij,ij->i", n, h)
            else:
                r = 2 * n_dot_l[:, None] * n - l_vec  # reflect(-l, n)
                cos_angle = np.einsum("ij,ij->i", r, v)
            s = specular_power(cos_angle, m.shininess)
            s = np.where(n_dot_l > 0, s, 0.0)
            radiance = np.asarray(light.color, dtype=np.float64) * light.intensity
            total += (kd * np.maximum(n_dot_l, 0)[:, None] + ks * s[:, None]) * radiance * att
        return np.clip(ka + total, 0.0, 1.0)


def specular_power(cos_angle: np.ndarray, shininess: float) -> np.ndarray:
    """max(x, 0)^shininess with 0^0 := 1 (the shader's definition of pow's undefined case)."""
    if shininess == 0:
        return np.ones_like(cos_angle)
    return np.power(np.maximum(cos_angle, 0.0), shininess)


def error_levels(image: np.ndarray, truth: np.ndarray, mask: np.ndarray | None = None) -> dict:
    """Max, RMSE and 99th percentile of |image - truth| in 8-bit levels over the RGB channels
    (RMSE over every channel value; max and p99 over each pixel's worst channel), within `mask`."""
    a = np.asarray(image, dtype=np.float64)[..., :3]
    b = np.asarray(truth, dtype=np.float64)[..., :3]
    if a.shape != b.shape:
        raise ValueError(f"image {a.shape} and truth {b.shape} differ in size")
    if np.asarray(image).dtype != np.uint8:  # float formats: compare in the same 8-bit levels
        a = np.clip(a, 0, 1) * 255.0
    diff = np.abs(a - b)
    if mask is not None:
        diff = diff[np.asarray(mask, bool)]
    diff = diff.reshape(-1, 3)
    if diff.size == 0:
        return {"max": 0.0, "rmse": 0.0, "p99": 0.0}
    worst = diff.max(axis=1)
    return {"max": float(worst.max()), "rmse": float(np.sqrt(np.mean(diff ** 2))),
            "p99": float(np.percentile(worst, 99))}
