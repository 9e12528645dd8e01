"""Stage-by-stage equivalence: the Vulkan backend's captured stages against the numpy reference's.

Takes a scene; renders it on lavapipe with the capture variant (renderer/vulkan: vertex records from a
storage buffer, the primitive id, raw varyings and the D32 depth from extra attachments) and with the
reference (`reference.render_stages`); hands on a `Comparison`: per stage (vertex, coverage, depth,
varyings, color) the largest difference, in absolute terms and in float32 ulps, the number of differing
elements, and the cause of every one of them. A difference is explained only when it fits a budget
derived from the arithmetic (Vulkan's SPIR-V precision rules: add and multiply correctly rounded,
division 2.5 ulp, inversesqrt 2 ulp, exp2/log2 3 + 2|x| ulp, pow as exp2(y log2 x)) or a rasterization
rule; the rest is "unknown", and one unknown makes the scene not equivalent.

Causes: "arithmetic ulp" (a chain of correctly rounded operations, fused or reordered by the compiler),
"clip-generated vertex" (the primitive was clipped: the clipper's new vertices are computed in float32
in lavapipe's order), "edge tie" (a sample within the vertex difference plus half a sub-pixel step of
an edge), "interpolation ulp" (plane-equation setup and evaluation), "transcendental approximation
(pow)", "output rounding" (a value within its error budget of a UNORM rounding boundary), "unknown".

At 4x MSAA coverage, depth and varyings are compared at sample 0 (what a SAMPLE_ZERO resolve keeps)
and the varyings at the pixel center (where lavapipe evaluates them); color is the resolved image.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import InputError
from .scene.geometry import prepare
from .scene.model import Scene
from .scene.variant import pipeline_key

STAGES = ("vertex", "coverage", "depth", "varyings", "color")
CAUSES = ("arithmetic ulp", "clip-generated vertex", "edge tie", "interpolation ulp",
          "transcendental approximation (pow)", "output rounding", "unknown")
CAUSE_COLORS = {  # diff image: each differing pixel colored by its cause
    "clip-generated vertex": (255, 140, 0), "edge tie": (0, 200, 255), "interpolation ulp": (80, 220, 80),
    "transcendental approximation (pow)": (200, 80, 255), "output rounding": (255, 255, 0),
    "arithmetic ulp": (160, 160, 255), "unknown": (255, 0, 0),
}
U = 2.0 ** -24  # unit roundoff of float32
VARYING_WIDTH = {"world_position": 3, "world_normal": 3, "vertex_color": 4}
# Roundings on the longest path of each computation, on ONE side; a difference between two
# implementations may use twice the budget. Counted from the shaders and lavapipe's setup code:
ROUNDINGS_MATRIX_ROW = 4  # dot of a matrix row with (x, y, z, 1): 3 multiplies + 3 adds, fused to 4
ROUNDINGS_PLANE = 12  # plane setup: 2 differences, 2 products, a difference, a division (2.5 ulp) ...
ROUNDINGS_PERSPECTIVE = 6  # ... and for varyings a/w, 1/w, and the final division (2.5 ulp)
ROUNDINGS_SHADE_PER_LIGHT = 40  # three normalize (dot, inversesqrt 2 ulp, scale), dots, products, sums
ROUNDINGS_POW = 100  # pow = exp2(y log2 x), relative (see _shading_budget)


def float_ulps(a: np.ndarray, b: np.ndarray, floor: float = 0.0) -> np.ndarray:
    """|a - b| in float32 ulps of the larger magnitude, values below `floor` counted at `floor`.

    The floor keeps a component that crosses zero (a normal's x near 0 while y is 1) from reading as
    millions of ulps: stages pass 2^-8 of the quantity's largest magnitude, the scale its arithmetic works at.
    """
    a64, b64 = np.asarray(a, np.float64), np.asarray(b, np.float64)
    magnitude = np.maximum(np.maximum(np.abs(a64), np.abs(b64)), floor).astype(np.float32)
    return np.rint(np.abs(a64 - b64) / np.spacing(magnitude)).astype(np.int64)


def _floor(values: np.ndarray) -> float:
    finite = np.abs(values[np.isfinite(values)])
    return float(finite.max(initial=0.0)) / 256


@dataclass
class StageResult:
    elements: int = 0
    mismatches: int = 0
    max_abs: float = 0.0
    max_ulp: int = 0
    causes: dict = field(default_factory=dict)
    max_ulp_by_cause: dict = field(default_factory=dict)

    def add(self, cause: str, count: int = 1, ulps: np.ndarray | None = None):
        if count:
            self.causes[cause] = self.causes.get(cause, 0) + int(count)
            if ulps is not None and np.size(ulps):
                worst = int(np.max(ulps))
                self.max_ulp_by_cause[cause] = max(self.max_ulp_by_cause.get(cause, 0), worst)

    def as_dict(self) -> dict:
        return {"elements": int(self.elements), "mismatches": int(self.mismatches), "max_abs": float(self.max_abs),
                "max_ulp": int(self.max_ulp), "causes": dict(sorted(self.causes.items())),
                "max_ulp_by_cause": dict(sorted(self.max_ulp_by_cause.items()))}


@dataclass
class Comparison:
    stages: dict  # name -> StageResult
    cause_map: np.ndarray  # (H, W) index into CAUSES + 1 of each differing pixel, 0 where equal
    vulkan_image: np.ndarray
    reference_image: np.ndarray
    environment: dict
    notes: list = field(default_factory=list)

    @property
    def equivalent(self) -> bool:
        return all("unknown" not in s.causes for s in self.stages.values())

    def report(self) -> dict:
        return {"equivalent": self.equivalent, "stages": {k: v.as_dict() for k, v in self.stages.items()},
                "environment": self.environment, "notes": self.notes,
                "figures": figures(self)}

    def table(self) -> str:
        rows = []
        if "reference_rules" in self.environment:  # which generation's rules the reference followed
            env = self.environment
            rows.append(f"reference rules: {env['reference_rules']} (lavapipe Mesa {env.get('mesa_version', '?')}, "
                        f"driver {env.get('driver', '?')})")
        rows.append(f"{'stage':<10} {'elements':>10} {'mismatches':>10} {'max_abs':>10} {'max_ulp':>9}  causes")
        for name, s in self.stages.items():
            causes = ", ".join(f"{c}: {n}" for c, n in sorted(s.causes.items())) or "-"
            rows.append(f"{name:<10} {s.elements:>10} {s.mismatches:>10} {s.max_abs:>10.3g} {s.max_ulp:>9}  {causes}")
        rows.append("equivalent" if self.equivalent else "NOT equivalent: some differences have no known cause")
        return "\n".join(rows)

    def diff_image(self) -> np.ndarray:
        """The Vulkan render dimmed, each differing pixel colored by its cause (CAUSE_COLORS)."""
        base = _to_levels(self.vulkan_image)[..., :3]
        grey = base.mean(axis=-1, keepdims=True) * 0.3 + 20
        out = np.repeat(grey, 3, axis=-1)
        for i, cause in enumerate(CAUSES, start=1):
            out[self.cause_map == i] = CAUSE_COLORS[cause]
        rgba = np.concatenate([out, np.full(out.shape[:2] + (1,), 255.0)], axis=-1)
        return np.clip(np.rint(rgba), 0, 255).astype(np.uint8)


def figures(c: Comparison) -> dict:
    """The numbers the README reports."""
    color = c.stages["color"]
    levels = np.abs(_to_levels(c.vulkan_image) - _to_levels(c.reference_image)).max(axis=-1)
    return {
        "coverage_mismatches": c.stages["coverage"].mismatches,
        "depth_max_ulp": c.stages["depth"].max_ulp,
        "depth_max_ulp_unclipped": c.stages["depth"].max_ulp_by_cause.get("interpolation ulp", 0),
        "varyings_max_ulp": c.stages["varyings"].max_ulp,
        "varyings_max_ulp_unclipped": c.stages["varyings"].max_ulp_by_cause.get("interpolation ulp", 0),
        "color_max_level_difference": float(levels.max(initial=0)),
        "color_fraction_exact": float((levels == 0).mean()),
        "color_mismatches": color.mismatches,
    }


def _to_levels(image: np.ndarray) -> np.ndarray:
    image = np.asarray(image)
    if image.dtype == np.uint8:
        return image.astype(np.float64)
    return image.astype(np.float64) * 255.0


# ------------------------------------------------------------------ running both sides


def compare_scene(scene: Scene, renderer=None) -> Comparison:
    """Render `scene` with capture on lavapipe and with the reference, and judge every stage."""
    import reference

    from .vulkan import VulkanRenderer

    own = renderer is None
    renderer = renderer or VulkanRenderer()
    try:
        frame = renderer.prepare(scene, capture=True)
        try:
            vk_image = frame.submit().image
            captured = frame.read_captures()
        finally:
            frame.destroy()
        from .api import environment as describe

        environment = describe(renderer.ctx.device_info())
    finally:
        if own:
            renderer.close()
    from reference import rules

    # The reference follows the rules of the device's lavapipe generation (refused when unknown).
    generation = rules.for_device(environment)
    environment["reference_rules"] = generation.name
    with rules.using(generation, capture=True):
        stages = reference.render_stages(scene, scene.render.precision)
    return judge(scene, captured, vk_image, stages, environment)


class _ObjectInfo:
    """Per object: its pipeline key, the reference's primitives and vertex positions, clipping, twins."""

    def __init__(self, scene: Scene, index: int, ref_vertex: dict):
        obj = scene.objects[index]
        self.geometry = geometry = prepare(obj)
        self.key = pipeline_key(scene, obj, geometry)
        self.kind = ref_vertex["kind"]
        self.primitives = np.asarray(ref_vertex["primitives"])
        self.clip = np.asarray(ref_vertex["gl_Position"], np.float64)
        w = self.clip[:, 3:4]
        with np.errstate(divide="ignore", invalid="ignore"):
            ndc = self.clip[:, :3] / w
        width, height = scene.output.width, scene.output.height
        self.window = np.stack([(ndc[:, 0] + 1) * width / 2, (ndc[:, 1] + 1) * height / 2, ndc[:, 2]], axis=-1)
        x, y, z, ww = (self.clip[:, i] for i in range(4))
        outside = (x > ww) | (x < -ww) | (y > ww) | (y < -ww) | (z < 0) | (z > ww) | ~np.isfinite(self.clip).all(-1)
        self.clipped = outside[self.primitives].any(axis=1) if len(self.primitives) else np.zeros(0, bool)
        used = np.unique(self.primitives) if len(self.primitives) else np.zeros(0, np.int64)
        self.used_vertices = used
        self.ref_vertex = ref_vertex  # the reference's per-vertex outputs, by GLSL name
        self.vertex_error_px = 0.0  # set by the vertex stage: how far the two sides' vertices are apart
        self.twin_tolerance = _twin_tolerance(obj)


def _twin_tolerance(obj) -> dict:
    """A custom shader's twin may declare absolute budgets per stage (TOLERANCE = {"vertex": 1e-6})."""
    if obj.shader is None or obj.shader.twin is None:
        return {}
    from reference.shaders import _TWINS

    module = _TWINS.get(obj.shader.twin)
    return dict(getattr(module, "TOLERANCE", {}) or {})


def judge(scene: Scene, captured: dict, vk_image: np.ndarray, stages, environment: dict) -> Comparison:
    # Clipped primitives may have vertices at w <= 0 whose window coordinates are infinite: their
    # budgets come out NaN, fail every test, and fall to "clip-generated vertex", as they should.
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        return _judge(scene, captured, vk_image, stages, environment)


def _judge(scene: Scene, captured: dict, vk_image: np.ndarray, stages, environment: dict) -> Comparison:
    out = scene.output
    height, width = out.height, out.width
    objects = [_ObjectInfo(scene, i, stages.vertex[i]) for i in range(len(scene.objects))]
    result = {name: StageResult() for name in STAGES}
    cause_map = np.zeros((height, width), np.int8)
    notes = []
    if out.samples > 1:
        notes.append("4x MSAA: coverage, depth and varyings compared at sample 0; color after resolve")

    _judge_vertex(scene, objects, captured["vertex"], stages.vertex, result["vertex"])
    coverage_ok, cov_cause = _judge_coverage(scene, objects, captured["primitive"], stages, result["coverage"])
    for i, cause in enumerate(CAUSES, start=1):
        cause_map[cov_cause == cause] = i
    matched = coverage_ok & (captured["primitive"][..., 0] > 0)
    obj_at = captured["primitive"][..., 0].astype(np.int64) - 1
    prim_at = captured["primitive"][..., 1].astype(np.int64)
    if "depth" in captured and stages.depth is not None:
        _judge_depth(objects, captured["depth"], stages.depth[..., 0], matched, obj_at, prim_at, result["depth"],
                     out.samples)
    else:
        notes.append("depth: not compared (depth_test = false: there is no depth buffer)")
    varyings_differ = _judge_varyings(objects, captured, stages.varyings, matched, obj_at, prim_at,
                                      result["varyings"])
    color_cause = _judge_color(objects, vk_image, stages, obj_at, varyings_differ, cov_cause, result["color"])
    for i, cause in enumerate(CAUSES, start=1):
        cause_map[(cause_map == 0) & (color_cause == cause)] = i
    return Comparison(result, cause_map, vk_image, stages.image, environment, notes)


# ------------------------------------------------------------------ the stages


def _linear_budget(matrix: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """Both sides' rounding of M @ v, per component: 2 * gamma_n * sum_j |m_ij v_j| (Higham's dot bound)."""
    gamma = ROUNDINGS_MATRIX_ROW * U / (1 - ROUNDINGS_MATRIX_ROW * U)
    return 2 * gamma * (np.abs(vectors) @ np.abs(matrix).T) + np.finfo(np.float32).tiny


def _judge_vertex(scene, objects, vk_records, ref_vertex, r: StageResult):
    from reference.shaders import Uniforms

    for index, (info, records, ref) in enumerate(zip(objects, vk_records, ref_vertex, strict=True)):
        used = info.used_vertices
        if not len(used):
            continue
        obj = scene.objects[index]
        u = Uniforms.of(scene, obj, np.float64)
        position = np.asarray(info.geometry.positions, np.float64)[used]
        homogeneous = np.concatenate([position, np.ones((len(used), 1))], axis=1)
        checks = [("gl_Position", records[used, 0], np.asarray(ref["gl_Position"])[used],
                   _linear_budget(u.clip_from_object, homogeneous))]
        for slot, name in ((1, "world_position"), (2, "world_normal"), (3, "vertex_color")):
            if name not in ref:
                continue
            c = VARYING_WIDTH[name]
            refv = np.asarray(ref[name])[used][:, :c]
            if name == "world_position":
                budget = _linear_budget(u.world_from_object, homogeneous)[:, :3]
            elif name == "world_normal":
                normal = np.asarray(info.geometry.normals, np.float64)[used]
                budget = _linear_budget(u.normal_from_object[:3, :3], normal)
            else:  # lit per vertex (Gouraud, flat) or passed through (unlit colors)
                budget = _shading_budget(info, np.abs(refv)) if info.key.light_count else np.zeros_like(refv)
            checks.append((name, records[used, slot, :c], refv, budget))
        window_error = 0.0
        for name, vk_values, ref_values, budget in checks:
            vk_values = np.asarray(vk_values, np.float32)
            ref_values = np.asarray(ref_values, np.float32)
            diff = np.abs(vk_values.astype(np.float64) - ref_values)
            differ = vk_values != ref_values
            r.elements += vk_values.size
            r.mismatches += int(differ.sum())
            if differ.any():
                r.max_abs = max(r.max_abs, float(diff[differ].max()))
                r.max_ulp = max(r.max_ulp, int(float_ulps(vk_values, ref_values, _floor(ref_values))[differ].max()))
            budget = budget + info.twin_tolerance.get("vertex", 0.0)
            within = diff <= budget
            r.add("arithmetic ulp", int((differ & within).sum()))
            r.add("unknown", int((differ & ~within).sum()))
            if name == "gl_Position" and differ.any():
                w = np.maximum(np.abs(ref_values[:, 3:4]), 1e-30)
                px = diff[:, :2] / w * (np.array([scene.output.width, scene.output.height]) / 2)
                window_error = float(np.nanmax(px))
        info.vertex_error_px = window_error


def _shading_budget(info: _ObjectInfo, magnitude: np.ndarray) -> np.ndarray:
    """A lit value's budget: the op count per light, both sides, plus pow's when specular is on.

    pow(x, y) = exp2(y log2 x): log2's 3 ulp scaled by |y log2 x| = |log2 s| <= 24 for any s that
    matters in float32, plus exp2's 3 + 2|x| ulp, is at most ~100 ulp relative; both sides, 200."""
    per_light = 2 * ROUNDINGS_SHADE_PER_LIGHT * U
    budget = per_light * max(info.key.light_count, 1) * (magnitude + 1e-3)
    if info.key.specular:
        budget = budget + 2 * ROUNDINGS_POW * U * (magnitude + 1e-3) * info.key.light_count
    return budget


def _judge_coverage(scene, objects, vk_primitive, stages, r: StageResult):
    height, width = vk_primitive.shape[:2]
    ref_obj = stages.object[..., 0].astype(np.int64)
    ref_prim = np.where(stages.coverage[..., 0] < 0, 0, stages.coverage[..., 0]).astype(np.int64)
    vk_obj = vk_primitive[..., 0].astype(np.int64) - 1
    vk_prim = vk_primitive[..., 1].astype(np.int64)
    same = (vk_obj == ref_obj) & ((vk_obj < 0) | (vk_prim == ref_prim))
    r.elements = height * width
    r.mismatches = int((~same).sum())
    causes = np.full((height, width), "", dtype=object)
    offset = _sample0_offset(scene.output.samples)
    ys, xs = np.nonzero(~same)
    for y, x in zip(ys.tolist(), xs.tolist(), strict=True):
        px, py = x + offset[0], y + offset[1]
        cause = "unknown"
        candidates = [(vk_obj[y, x], vk_prim[y, x]), (ref_obj[y, x], ref_prim[y, x])]
        candidates = [(o, p) for o, p in candidates if o >= 0]
        if any(objects[o].clipped[p] for o, p in candidates if p < len(objects[o].clipped)):
            cause = "clip-generated vertex"
        elif candidates and all(objects[o].kind == "triangle" for o, _ in candidates):
            slack = max(objects[o].vertex_error_px for o, _ in candidates) + 0.5 / 256
            if any(_edge_distance(objects[o], p, px, py) <= slack for o, p in candidates):
                cause = "edge tie"
        causes[y, x] = cause
        r.add(cause)
    if r.mismatches:
        r.max_abs = 1.0
    return same, causes


def _sample0_offset(samples: int) -> tuple[float, float]:
    # Vulkan's standard sample locations: sample 0 of 4 sits at (0.375, 0.125) in the pixel.
    return (0.375, 0.125) if samples == 4 else (0.5, 0.5)


def _edge_distance(info: _ObjectInfo, prim: int, px: float, py: float) -> float:
    """Distance in pixels from (px, py) to the nearest edge of triangle `prim` (window coordinates)."""
    v = info.window[info.primitives[prim]][:, :2]
    best = np.inf
    for a, b in ((v[0], v[1]), (v[1], v[2]), (v[2], v[0])):
        d = b - a
        length = np.hypot(*d)
        if length == 0:
            continue
        t = np.clip(np.dot([px - a[0], py - a[1]], d) / length**2, 0, 1)
        best = min(best, float(np.hypot(px - (a[0] + t * d[0]), py - (a[1] + t * d[1]))))
    return best


def _barycentric(info: _ObjectInfo, prims: np.ndarray, px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """(N, 3) screen-space barycentric coordinates of (px, py) in each triangle; outside [0, 1] when the
    point is outside (at 4x MSAA varyings are evaluated at the pixel center, which may be)."""
    w = info.window[info.primitives[prims]][..., :2]
    e1, e2 = w[:, 1] - w[:, 0], w[:, 2] - w[:, 0]
    area2 = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    dx, dy = px - w[:, 0, 0], py - w[:, 0, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        b1 = (dx * e2[:, 1] - dy * e2[:, 0]) / area2
        b2 = (e1[:, 0] * dy - e1[:, 1] * dx) / area2
    return np.nan_to_num(np.stack([1 - b1 - b2, b1, b2], axis=-1), nan=1e6, posinf=1e6, neginf=-1e6)


def _plane_scale(info: _ObjectInfo, prims: np.ndarray, values: np.ndarray, px=None, py=None,
                 perspective: bool = False) -> np.ndarray:
    """Per element: the magnitude the plane arithmetic works at, times the setup's condition.

    The evaluated value is sum_i b_i v_i (screen-space barycentrics b, or b_i / w_i normalized for
    perspective-correct varyings); rounding errors scale with sum_i |b_i| |v_i|, which exceeds max |v|
    when the point lies outside the triangle (extrapolation), and the plane setup divides by the
    area, so slivers (extent much larger than height) amplify it.
    """
    window = info.window[info.primitives[prims]][..., :2]  # (N, 3, 2) for triangles, (N, 2, 2) lines
    extent = np.ptp(window, axis=1).max(axis=-1)
    values = values if values.ndim == 3 else values[..., None]  # (N, k, channels)
    value_range = np.ptp(values, axis=1).max(axis=-1)  # the largest per-channel range over the vertices
    magnitude = np.abs(values).max(axis=-1)
    if window.shape[1] != 3:
        return magnitude.max(axis=1) * (1 + extent)
    e1, e2 = window[:, 1] - window[:, 0], window[:, 2] - window[:, 0]
    area2 = np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    longest = np.max([np.hypot(*e1.T), np.hypot(*e2.T), np.hypot(*(window[:, 2] - window[:, 1]).T)], axis=0)
    height = np.where(longest > 0, area2 / np.maximum(longest, 1e-30), 0)
    condition = 1 + extent / np.maximum(height, 1e-6)
    if px is None:
        return magnitude.max(axis=1) * condition
    b = _barycentric(info, prims, px, py)
    # llvmpipe's planes hold a0 at the framebuffer origin: v = a0 + dv/dx x + dv/dy y with absolute x, y,
    # so the terms (and their rounding) grow with the gradient times the distance from the origin.
    # |grad v| <= (range of v over the vertices) / (the triangle's smallest height).
    distance = np.abs(px) + np.abs(py)
    at_origin = value_range / np.maximum(height, 1e-6) * distance
    if perspective:
        # v = N / D with planes N = v/w and D = 1/w: dv = (dN - v dD) w, and grad N = grad v / w + v grad(1/w),
        # so the origin terms add 2 |v| w |grad(1/w)| (x + y) on top of |grad v| (x + y).
        w = np.abs(info.clip[info.primitives[prims]][..., 3])
        q = b / np.maximum(w, 1e-30)
        b = q / np.maximum(np.abs(q.sum(axis=1, keepdims=True)), 1e-30)
        inv_w = 1 / np.maximum(w, 1e-30)
        at_origin = at_origin + 2 * magnitude.max(axis=1) * w.max(axis=1) * np.ptp(inv_w, axis=1) / np.maximum(
            height, 1e-6) * distance
    return magnitude.max(axis=1) * np.abs(b).sum(axis=1) * condition + at_origin


def _judge_depth(objects, vk_depth, ref_depth, matched, obj_at, prim_at, r: StageResult, samples: int):
    ys, xs = np.nonzero(matched)
    if not len(ys):
        return
    offset = _sample0_offset(samples)
    sample_x, sample_y = xs + offset[0], ys + offset[1]
    vk_values, ref_values = vk_depth[ys, xs], ref_depth[ys, xs]
    r.elements = len(ys)
    differ = vk_values != ref_values
    r.mismatches = int(differ.sum())
    if not differ.any():
        return
    diff = np.abs(vk_values.astype(np.float64) - ref_values)
    r.max_abs = float(diff[differ].max())
    ulps = float_ulps(vk_values, ref_values)  # depth in [0, 1]: plain ulps
    r.max_ulp = int(ulps[differ].max())
    for o in np.unique(obj_at[ys, xs][differ]):
        sel = differ & (obj_at[ys, xs] == o)
        info = objects[o]
        prims = prim_at[ys, xs][sel]
        z = info.window[info.primitives[prims]][..., 2]
        # Both sides' plane arithmetic, plus the depth change the measured vertex difference causes.
        # Depth is evaluated at the sample (sample 0 at 4x), inside the triangle.
        sx, sy = sample_x[sel], sample_y[sel]
        budget = 2 * ROUNDINGS_PLANE * U * _plane_scale(info, prims, z, sx, sy)
        budget += info.vertex_error_px * _depth_gradient(info, prims)
        within = diff[sel] <= budget
        # A clipped primitive's plane comes from the clipper's new vertices: that is the cause there,
        # within budget or not; elsewhere the budget decides.
        clipped = info.clipped[prims]
        u = ulps[sel]
        r.add("interpolation ulp", int((within & ~clipped).sum()), u[within & ~clipped])
        r.add("clip-generated vertex", int(clipped.sum()), u[clipped])
        r.add("unknown", int((~within & ~clipped).sum()), u[~within & ~clipped])


def _depth_gradient(info: _ObjectInfo, prims: np.ndarray) -> np.ndarray:
    """|grad z| per pixel of each triangle: how much depth moves when the vertices move by one pixel."""
    w = info.window[info.primitives[prims]]
    if w.shape[1] != 3:
        return np.zeros(len(prims))
    e1, e2 = w[:, 1] - w[:, 0], w[:, 2] - w[:, 0]
    area2 = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        dzdx = (e1[:, 2] * e2[:, 1] - e2[:, 2] * e1[:, 1]) / area2
        dzdy = (e2[:, 2] * e1[:, 0] - e1[:, 2] * e2[:, 0]) / area2
    return np.nan_to_num(np.abs(dzdx) + np.abs(dzdy), nan=0.0, posinf=0.0)


def _judge_varyings(objects, captured, ref_varyings, matched, obj_at, prim_at, r: StageResult) -> np.ndarray:
    differ_map = np.zeros(matched.shape, bool)
    ys, xs = np.nonzero(matched)
    if not len(ys):
        return differ_map
    objs, prims = obj_at[ys, xs], prim_at[ys, xs]
    for o in np.unique(objs):
        info = objects[o]
        sel = objs == o
        yy, xx, pp = ys[sel], xs[sel], prims[sel]
        smooth, flat = _varying_names(info)
        for name in smooth + flat:
            if name not in ref_varyings or name not in captured:
                continue
            c = VARYING_WIDTH[name]
            ref_values = ref_varyings[name][yy, xx, 0, :c]
            vk_values = captured[name][yy, xx, :c]
            ok = np.isfinite(ref_values).all(-1)
            ref_values, vk_values, p2 = ref_values[ok], vk_values[ok], pp[ok]
            r.elements += ref_values.size
            differ = vk_values != ref_values
            if not differ.any():
                continue
            r.mismatches += int(differ.sum())
            diff = np.abs(vk_values.astype(np.float64) - ref_values)
            r.max_abs = max(r.max_abs, float(diff[differ].max()))
            floor = _floor(np.asarray(info.ref_vertex[name])[..., :c])
            ulps = float_ulps(vk_values, ref_values, floor)
            r.max_ulp = max(r.max_ulp, int(ulps[differ].max()))
            per_vertex = np.asarray(info.ref_vertex[name], np.float64)[info.primitives[p2]][..., :c]  # (N, k, c)
            if name in flat:
                # Not interpolated: the provoking vertex's value, as lit (or passed) in the vertex stage.
                budget = _shading_budget(info, np.abs(ref_values)) if info.key.light_count else 0 * diff
                kind = "arithmetic ulp"
            else:
                # Varyings are evaluated at the pixel center, perspective-correct.
                cx, cy = xx[ok] + 0.5, yy[ok] + 0.5
                scale = _plane_scale(info, p2, per_vertex, cx, cy, perspective=True)
                budget = (2 * (ROUNDINGS_PLANE + ROUNDINGS_PERSPECTIVE) * U * scale)[:, None]
                kind = "interpolation ulp"
            budget = budget + info.twin_tolerance.get("varyings", 0.0)
            within = diff <= budget
            clipped = np.repeat(info.clipped[p2][:, None], c, axis=1)
            if name in flat:
                clipped = np.zeros_like(clipped)  # a flat value is the provoking vertex's, clipped or not
            r.add(kind, int((differ & within & ~clipped).sum()), ulps[differ & within & ~clipped])
            r.add("clip-generated vertex", int((differ & clipped).sum()), ulps[differ & clipped])
            r.add("unknown", int((differ & ~within & ~clipped).sum()), ulps[differ & ~within & ~clipped])
            rows = differ.any(axis=1)
            differ_map[yy[ok][rows], xx[ok][rows]] = True
    return differ_map


def _varying_names(info: _ObjectInfo) -> tuple[tuple, tuple]:
    from reference.shaders import varying_names

    return varying_names(info.key)


def _judge_color(objects, vk_image, stages, obj_at, varyings_differ, cov_cause, r: StageResult) -> np.ndarray:
    vk_levels, ref_levels = _to_levels(vk_image), _to_levels(stages.image)
    diff = np.abs(vk_levels - ref_levels)
    differ = diff > 0
    r.elements = differ.size
    r.mismatches = int(differ.sum())
    causes = np.full(vk_image.shape[:2], "", dtype=object)
    if not differ.any():
        return causes
    r.max_abs = float(diff.max())
    if vk_image.dtype != np.uint8:
        r.max_ulp = int(float_ulps(vk_image, stages.image, 1 / 256)[differ].max())
    else:
        r.max_ulp = 0
    # The reference's float color before conversion: how close each channel is to a rounding boundary.
    float_color = stages.color.astype(np.float64).mean(axis=2)[..., :4] * 255.0
    frac_to_half = np.abs(np.abs(float_color - np.floor(float_color)) - 0.5)
    ys, xs = np.nonzero(differ.any(axis=-1))
    for y, x in zip(ys.tolist(), xs.tolist(), strict=True):
        channels = np.nonzero(differ[y, x])[0]
        big = diff[y, x].max() > 1.0
        if cov_cause[y, x]:
            cause = cov_cause[y, x]
        elif big:
            cause = "unknown"
        else:
            # The object at sample 0, else (an MSAA edge pixel) whichever object covers another sample.
            covering = [int(o) for o in stages.object[y, x] if o >= 0]
            o = int(obj_at[y, x]) if obj_at[y, x] >= 0 else (covering[0] if covering else -1)
            info = objects[o] if o >= 0 else None
            magnitude = np.abs(float_color[y, x, channels]).max()
            budget_levels = 2 * ROUNDINGS_SHADE_PER_LIGHT * U * magnitude * max(
                info.key.light_count if info else 1, 1)
            if (frac_to_half[y, x, channels] <= budget_levels + 1e-6).all():
                cause = "output rounding"
            elif info is not None and info.key.specular:
                cause = "transcendental approximation (pow)"
            elif varyings_differ[y, x] or (info is not None and info.key.light_count):
                cause = "interpolation ulp"
            else:
                cause = "unknown"
        causes[y, x] = cause
        r.add(cause, len(channels))
    return causes


def check_comparable(scene: Scene):
    """Refuse what the comparison cannot judge, before any work."""
    if not scene.objects:
        raise InputError("the scene has no objects: nothing to compare", file=scene.path)
    if scene.render.precision != "fp32":
        # The budgets are float32's; fp16 and fp64 are measured against a ground truth instead.
        raise InputError(f"compare judges fp32 scenes; for {scene.render.precision} use renderer bench --ladder",
                         file=scene.path, key="render.precision")
