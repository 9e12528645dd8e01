"""Stage-by-stage equivalence: the Vulkan backend's captured stages against the numpy reference's.

Takes a scene; renders it on lavapipe with the capture variant (renderer/vulkan: vertex records from a
storage buffer, the primitive id, raw varyings and the D32 depth from extra attachments) and with the
reference (`reference.render_stages`); hands on a `Comparison` (alias `CompareResult`): per compared
stage (vertex, coverage, depth, varyings, color: the outputs of the pipeline stages vertex, rasterize,
depth, interpolate and output, see STAGE_OF) the number of elements, the differing ones, the largest
difference, and for every differing element its cause with the budget computed for that element.

Exact by default. The reference reproduces lavapipe bit for bit - vertex outputs, coverage, depth,
varyings and the final color (reference/shaders.py, reference/gallivm.py) - so any difference is
"unknown", and fails the comparison, unless one of these per-element explanations holds:

- "built-in precision": a custom shader's numpy twin called a GLSL built-in whose Vulkan precision is
  bounded, not exact (reference.shaders.sin, cos, exp, exp2, log, log2). The twin is re-run with such
  results moved by -bound or +bound at that element's own arguments, each call on its own (_corners); the
  element is explained when the captured value lies within the interval the runs span (its budget: the
  interval's half-width). An element those re-runs do not move has budget 0, as has every element of a twin
  with no such call: it must be exact. A vertex outside that interval is explained only by a witness:
  the twin, its built-ins' results moved by a few ulps within their bounds, reproducing every captured
  output of the vertex bit for bit (_Judge._vertex_witness).
- "upstream difference": an element of a later stage that differs from the reference but is reproduced
  exactly when the reference's later stages are re-run from lavapipe's own captured vertex outputs.
  Budget 0: the recomputation must match bit for bit. (It explains nothing by itself: the vertex
  differences that caused it are judged in the vertex stage.)

There are no category-based causes and no slack: no "edge tie" (the fill rule is reproduced, so a tie
decided the other way is a bug), no "interpolation ulp" (interpolation is reproduced), no output
rounding allowance (the UNORM conversion is reproduced).

At 4x MSAA coverage, depth and varyings are compared at sample 0 (what a SAMPLE_ZERO resolve keeps)
and the varyings at the pixel center (where lavapipe evaluates them); color is the resolved image.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from . import interfaces
from .errors import InputError
from .scene.model import Scene
from .scene.prepared import PreparedScene, as_prepared

# The report's stage names (JSON keys: a user contract, kept) and the pipeline stage (renderer/stages.py)
# whose output each one judges: coverage is what rasterize decides, varyings what interpolate hands the
# fragment stage, depth the per-sample test's buffer, color the output image (after the resolve).
STAGE_OF = {"vertex": "vertex", "coverage": "rasterize", "depth": "depth", "varyings": "interpolate",
            "color": "output"}
STAGES = tuple(STAGE_OF)  # the report's order
CAUSES = ("built-in precision", "upstream difference", "unknown")
CAUSE_COLORS = {  # the --diff image's legend: each differing pixel colored by its cause
    "built-in precision": (200, 80, 255), "upstream difference": (0, 200, 255), "unknown": (255, 0, 0),
}
CAUSE_MEANING = {  # the legend's words (README, HTML report)
    "built-in precision": "a twin's GLSL built-in within its Vulkan precision bound at that element",
    "upstream difference": "reproduced exactly by the reference re-run from lavapipe's vertex outputs",
    "unknown": "no computed budget explains it: the comparison fails",
}
WORST = 16  # the report's list of the largest differences
CORNER_CALLS = 4  # up to this many bounded calls in one twin invocation, each is moved on its own (2^n runs)
WITNESS_ULPS = 64  # how far the witness search moves every bounded built-in's result alike, in its ulps
NOT_A_NUMBER = float(np.finfo(np.float32).max)  # the difference of a NaN or infinity against a number (JSON-safe)


def float_ulps(a: np.ndarray, b: np.ndarray, floor: float = 0.0) -> np.ndarray:
    """|a - b| in float32 ulps of the larger magnitude, values below `floor` counted at `floor`.

    The floor keeps a component that crosses zero (a normal's x near 0 while y is 1) from reading as
    millions of ulps: stages pass 2^-8 of the quantity's largest magnitude, the scale its arithmetic works at.
    """
    a64, b64 = np.asarray(a, np.float64), np.asarray(b, np.float64)
    magnitude = np.maximum(np.maximum(np.abs(a64), np.abs(b64)), floor).astype(np.float32)
    with np.errstate(invalid="ignore", over="ignore"):
        ulps = np.abs(a64 - b64) / np.spacing(magnitude)
    return np.rint(np.nan_to_num(ulps, nan=2.0**62, posinf=2.0**62)).astype(np.int64)


def _differ(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Elementwise a != b, where two NaNs are the same value and a NaN against a number differs."""
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype.kind != "f" and b.dtype.kind != "f":
        return a != b
    return (a != b) & ~(np.isnan(a) & np.isnan(b))


def _json_float(value: float) -> float:
    return float(min(np.nan_to_num(value, nan=NOT_A_NUMBER), NOT_A_NUMBER))


def _floor(values: np.ndarray) -> float:
    finite = np.abs(values[np.isfinite(values)])
    return float(finite.max(initial=0.0)) / 256


@dataclass
class CauseStat:
    """One cause in one stage: how many elements, the largest difference, the largest budget used."""

    elements: int = 0
    max_diff: float = 0.0
    budget: float = 0.0

    def as_dict(self) -> dict:
        return {"elements": int(self.elements), "max_diff": _json_float(self.max_diff),
                "budget": _json_float(self.budget)}


@dataclass
class StageResult:
    elements: int = 0
    mismatches: int = 0
    max_abs: float = 0.0
    max_ulp: int = 0
    causes: dict = field(default_factory=dict)  # cause -> CauseStat
    worst: list = field(default_factory=list)  # candidate entries for Comparison.worst

    def add(self, cause: str, diffs, budgets=0.0, xs=None, ys=None, stage: str = ""):
        """Record differing elements of one cause: their differences, budgets and positions."""
        diffs = np.atleast_1d(np.asarray(diffs, np.float64))
        if not diffs.size:
            return
        budgets = np.broadcast_to(np.asarray(budgets, np.float64), diffs.shape)
        stat = self.causes.setdefault(cause, CauseStat())
        stat.elements += int(diffs.size)
        stat.max_diff = max(stat.max_diff, float(np.nanmax(diffs, initial=0.0)))
        stat.budget = max(stat.budget, float(np.nanmax(budgets, initial=0.0)))
        if xs is not None:
            xs = np.broadcast_to(np.asarray(xs), diffs.shape)
            ys = np.broadcast_to(np.asarray(ys), diffs.shape)
            top = np.argsort(-np.nan_to_num(diffs, nan=NOT_A_NUMBER, posinf=NOT_A_NUMBER), kind="stable")[:WORST]
            self.worst.extend({"x": int(xs[i]), "y": int(ys[i]), "stage": stage, "cause": cause,
                               "diff": _json_float(diffs[i]), "budget": _json_float(budgets[i])} for i in top)

    def count(self, cause: str) -> int:
        stat = self.causes.get(cause)
        return stat.elements if stat else 0

    def as_dict(self) -> dict:
        return {"elements": int(self.elements), "mismatches": int(self.mismatches), "max_abs": float(self.max_abs),
                "max_ulp": int(self.max_ulp),
                "causes": {c: s.as_dict() for c, s in sorted(self.causes.items())}}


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
        return self.unknown == 0

    @property
    def unknown(self) -> int:
        return sum(s.count("unknown") for s in self.stages.values())

    @property
    def worst(self) -> list:
        """The (up to) 16 largest differences over all stages, largest first (unknown first among equals).
        Units are each stage's own: absolute for vertex, depth and varyings, 8-bit levels for color."""
        entries = [e for s in self.stages.values() for e in s.worst]
        entries.sort(key=lambda e: (-e["diff"], e["cause"] != "unknown"))
        return entries[:WORST]

    def report(self) -> dict:
        return {"equivalent": self.equivalent, "stages": {k: v.as_dict() for k, v in self.stages.items()},
                "legend": {c: list(CAUSE_COLORS[c]) for c in CAUSES}, "worst": self.worst,
                "environment": self.environment, "notes": self.notes, "figures": figures(self)}

    def table(self) -> str:
        rows = []
        if "reference_rules" in self.environment:  # which generation's rules the reference followed
            env = self.environment
            calibrated = f"; {env['reference_rules_calibrated']}" if env.get("reference_rules_calibrated") else ""
            rows.append(f"reference rules: {env['reference_rules']} (lavapipe Mesa {env.get('mesa_version', '?')}, "
                        f"driver {env.get('driver', '?')}{calibrated})")
        rows.append(f"{'stage':<10} {'elements':>10} {'mismatches':>10} {'max_abs':>10} {'max_ulp':>9}  causes")
        for name, s in self.stages.items():
            causes = ", ".join(f"{c}: {st.elements} (max {st.max_diff:.3g}, budget {st.budget:.3g})"
                               for c, st in sorted(s.causes.items())) or "-"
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


CompareResult = Comparison


def figures(c: Comparison) -> dict:
    """The numbers the README reports."""
    vk, ref = _to_levels(c.vulkan_image), _to_levels(c.reference_image)
    levels = np.where(_differ(vk, ref), np.nan_to_num(np.abs(vk - ref), nan=NOT_A_NUMBER, posinf=NOT_A_NUMBER),
                      0.0).max(axis=-1)
    return {
        "mismatches": {name: s.mismatches for name, s in c.stages.items()},
        "coverage_mismatches": c.stages["coverage"].mismatches,
        "depth_max_ulp": c.stages["depth"].max_ulp,
        "varyings_max_ulp": c.stages["varyings"].max_ulp,
        "color_max_level_difference": float(levels.max(initial=0)),
        "color_fraction_exact": float((levels == 0).mean()),
        "color_mismatches": c.stages["color"].mismatches,
        "unknown": c.unknown,
    }


def _to_levels(image: np.ndarray) -> np.ndarray:
    """float64 levels (1 = 1/255 of full scale), as the image comparison (renderer.imagediff) reads them."""
    from .imagediff import image_from_array

    return image_from_array(image).levels


# ------------------------------------------------------------------ running both sides


def compare_scene(scene: Scene | PreparedScene, renderer=None) -> Comparison:
    """Render `scene` with capture on lavapipe and with the reference, and judge every stage. The scene is
    prepared once (renderer/scene/prepared.py): the capture frame, every reference run and the judge share
    its geometry and uniform blocks."""
    source = scene
    scene = scene.scene if isinstance(scene, PreparedScene) else scene
    import reference

    from .vulkan import VulkanRenderer

    own = renderer is None
    renderer = renderer or VulkanRenderer()
    try:
        frame = renderer.prepare(source, capture=True)
        prepared = frame.prepared.with_capture(False)  # the reference's keys: the same geometry
        try:
            vk_image = frame.submit().image
            captured = frame.read_captures()
        finally:
            frame.destroy()
        from .environment import environment as describe

        environment = describe(renderer.ctx.device_info())
    finally:
        if own:
            renderer.close()
    from reference import shaders

    called = shaders.record_calls()
    with reference_context(environment):  # every reference run: the first, and the judge's re-runs
        stages = reference.render_stages(prepared, scene.render.precision)
        return judge(prepared, captured, vk_image, stages, environment, called)


def reference_context(environment: dict):
    """The context all of a comparison's reference runs happen in (the first, and the judge's re-runs):
    the rasterization rules of the device's lavapipe generation, selected from `environment` (the
    driver version; a generation without measured rules is refused) and recorded in it. No frame the
    renderer draws takes llvmpipe's linear path (rules.linear_rgba8): the capture variant's and the
    plain frame's are the same path."""
    from reference import rules

    generation = rules.for_device(environment)
    environment["reference_rules"] = generation.name
    if generation.calibrated:
        environment["reference_rules_calibrated"] = generation.calibrated
    return rules.using(generation)


class _Side:
    """What the judge needs of one reference run: per-sample stage images at sample 0, and the image."""

    def __init__(self, stages):
        self.stages = stages
        self.obj = stages.object[..., 0].astype(np.int64)
        self.prim = np.where(stages.coverage[..., 0] < 0, 0, stages.coverage[..., 0]).astype(np.int64)
        self.depth = stages.depth[..., 0] if stages.depth is not None else None
        self.image = stages.image


def judge(scene: Scene | PreparedScene, captured: dict, vk_image: np.ndarray, stages, environment: dict,
          called: set = frozenset()) -> Comparison:
    """`called`: the (stage, built-in) pairs the twins called while `stages` was rendered."""
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        return _Judge(as_prepared(scene), captured, vk_image, stages, called).run(environment)


class _Judge:
    def __init__(self, prepared: PreparedScene, captured: dict, vk_image: np.ndarray, stages, called):
        self.prepared, self.scene, self.captured, self.vk_image = prepared, prepared.scene, captured, vk_image
        self.a = _Side(stages)
        self.b = None  # the reference re-run from lavapipe's vertex outputs, when those differ
        self.called = set(called)  # (stage, built-in) pairs the twins used
        self.calls = dict(getattr(called, "calls", {}))  # per stage, the most bounded calls of one invocation
        self.result = {name: StageResult() for name in STAGES}
        out = self.scene.output
        self.cause_map = np.zeros((out.height, out.width), np.int8)
        self.vk_obj = captured["primitive"][..., 0].astype(np.int64) - 1
        self.vk_prim = captured["primitive"][..., 1].astype(np.int64)

    def run(self, environment: dict) -> Comparison:
        scene = self.scene
        notes = []
        if scene.output.samples > 1:
            notes.append("4x MSAA: coverage, depth and varyings compared at sample 0; color after resolve")
        if self._vertex():
            notes.append("the vertex stages differ: later stages also judged against the reference re-run "
                         "from lavapipe's own vertex outputs")
            self.b = _Side(_rerun(self.prepared, self.captured["vertex"], self.a.stages))
        same = self._coverage()
        if "depth" in self.captured and self.a.depth is not None:
            self._depth(same)
        else:
            notes.append("depth: not compared (depth_test = false: there is no depth buffer)")
        self._varyings(same)
        self._color()
        return Comparison(self.result, self.cause_map, self.vk_image, self.a.image, environment, notes)

    def _mark(self, ys, xs, cause: str):
        """Pixel map for the diff image: unknown wins over the explained causes."""
        index = CAUSES.index(cause) + 1
        current = self.cause_map[ys, xs]
        self.cause_map[ys, xs] = np.where((current == 0) | (index == len(CAUSES)), index, current)

    # -------------------------------------------------------------- vertex

    def _vertex(self) -> bool:
        """Per vertex and component, bit equality; a twin's bounded built-ins may explain a difference."""
        r = self.result["vertex"]
        any_differ = False
        for index, ref in enumerate(self.a.stages.vertex):
            used = np.unique(np.asarray(ref["primitives"])) if len(ref["primitives"]) else np.zeros(0, np.int64)
            if not len(used):
                continue
            records = self.captured["vertex"][index]
            window = _pixel(np.asarray(ref["gl_Position"], np.float64)[used], self.scene.output)
            interval = None
            judged = []
            unmovable = np.zeros(len(used), bool)  # vertices where an element no built-in moves differs
            for name in interfaces.VERTEX_RECORDS:
                if name not in ref:
                    continue
                refv = np.asarray(ref[name], np.float32)[used]
                c = refv.shape[1]
                vk = records[name][used, :c]
                differ = _differ(vk, refv)
                r.elements += refv.size
                if not differ.any():
                    continue
                any_differ = True
                diff = np.nan_to_num(np.abs(vk.astype(np.float64) - refv), nan=NOT_A_NUMBER, posinf=NOT_A_NUMBER)
                r.mismatches += int(differ.sum())
                r.max_abs = max(r.max_abs, float(diff[differ].max()))
                r.max_ulp = max(r.max_ulp, int(float_ulps(vk, refv, _floor(refv))[differ].max()))
                if interval is None:
                    interval = self._vertex_interval(index)
                within = np.zeros_like(differ)
                budget = np.zeros(diff.shape)
                fixed = np.ones_like(differ)  # elements no bounded built-in moves: never explained
                if interval is not None and name in interval[0]:
                    lo, hi = interval[0][name][used], interval[1][name][used]
                    within = (vk >= lo) & (vk <= hi)
                    budget = np.maximum(hi - refv, refv - lo)
                    fixed = lo == hi
                judged.append((differ, diff, within, budget))
                unmovable |= (differ & fixed).any(axis=1)
            if not judged:
                continue
            outside = np.zeros(len(used), bool)
            for differ, _, within, _ in judged:
                outside |= (differ & ~within).any(axis=1)
            # Outside the interval, a vertex is still explained when the twin reproduces it bit for bit with
            # its built-ins at results within their bounds (the interval's rounding allowance is an estimate;
            # a witness is not) - unless an element that no built-in moves differs there (budget 0).
            searched = outside & ~unmovable
            if interval is not None and searched.any():
                witnessed = self._vertex_witness(index, used[searched])
                rows = np.flatnonzero(searched)[witnessed]
                for _, diff, within, budget in judged:
                    within[rows] = True
                    budget[rows] = np.maximum(budget[rows], diff[rows])  # what the witness's moved results give
            for differ, diff, within, budget in judged:
                vi, ci = np.nonzero(differ)
                wx, wy = window[vi, 0], window[vi, 1]
                ok = within[vi, ci]
                budget = budget[vi, ci]
                r.add("built-in precision", diff[vi, ci][ok], budget[ok], wx[ok], wy[ok], "vertex")
                r.add("unknown", diff[vi, ci][~ok], budget[~ok], wx[~ok], wy[~ok], "vertex")
                out = self.scene.output
                on_screen = (wx >= 0) & (wx < out.width) & (wy >= 0) & (wy < out.height)
                self._mark(wy[on_screen & ok], wx[on_screen & ok], "built-in precision")
                self._mark(wy[on_screen & ~ok], wx[on_screen & ~ok], "unknown")
        return any_differ

    def _corners(self, stage: str) -> list[tuple[int, ...]]:
        """The directions of the interval runs, one per bounded call of an invocation of the stage's twin:
        every corner of the box the calls' results may lie in when there are at most CORNER_CALLS calls
        (two calls moved alike can cancel in an output that depends on both: c * z - s * x with z = x),
        else every call at -bound and every call at +bound."""
        calls = self.calls.get(stage, 1)
        if 1 < calls <= CORNER_CALLS:
            return list(itertools.product((-1, 1), repeat=calls))
        return [(-1,), (1,)]

    def _vertex_witness(self, index: int, vertices: np.ndarray) -> np.ndarray:
        """Per vertex of `vertices`, whether the object's twin, run in float32 with each bounded built-in's
        result moved by a few of its ulps (all calls alike by up to WITNESS_ULPS, or each call on its own by
        up to 2 when the twin makes at most 3 calls), every moved result within its Vulkan bound at that
        vertex, reproduces every captured output of the vertex bit for bit. Such a run is a witness: the
        GLSL arithmetic with a built-in result the precision table allows gives exactly lavapipe's vertex."""
        from reference import shaders

        prepared = self.prepared.objects[index]
        geometry, key = prepared.geometry, prepared.key
        twin = shaders.load_twin(self.scene.objects[index].shader.twin, "vertex")
        records = self.captured["vertex"][index]
        uniforms = shaders.Uniforms.from_blocks(self.prepared.frame_block, prepared.block, np.float32)

        def reproduces(offsets, at):
            # The twin runs on every vertex, as in the reference's own run (a twin may read a vertex's index
            # from its position in the arrays, as a shader reads gl_VertexIndex); only `at` is judged.
            with shaders.moved_by_ulps(offsets) as moves:
                out = shaders.mesh_vert(key, uniforms, geometry.positions, geometry.normals, geometry.colors, twin)
            same = moves.within(len(geometry.positions))[at]
            for name in interfaces.VERTEX_RECORDS:
                if name in out:
                    mine = np.asarray(out[name], np.float32)[at]
                    same &= ~_differ(records[name][at, :mine.shape[1]], mine).any(axis=1)
            return same, moves.calls

        found = np.zeros(len(vertices), bool)
        _, calls = reproduces((0,), vertices[:1])
        steps = [k for m in range(1, WITNESS_ULPS + 1) for k in (m, -m)]
        candidates = [(k,) for k in steps]
        if 1 < calls <= 3:
            candidates += list(itertools.product(range(-2, 3), repeat=calls))
        for offsets in candidates:
            left = np.flatnonzero(~found)
            if not len(left):
                break
            same, _ = reproduces(offsets, vertices[left])
            found[left[same]] = True
        return found

    def _vertex_interval(self, index: int):
        """(low, high) per output name, or None when the object's vertex twin calls no bounded built-in.

        The twin re-run with its bounded built-ins at the corners of their bounds (_corners) spans the
        values the exact arithmetic can take (for an output multilinear in the results, as the shaders'
        sums of products are); the float32 evaluation adds its own rounding, which the re-runs do not
        span (it is not monotonic at the ulp level): that element's rounding is measured as the
        distance of its float32 result from a float64 run of the same twin, and the interval widened
        by twice that plus one ulp. An element that the re-runs at every corner leave where it
        was, in float32 and in float64, does not depend on any bounded built-in: its interval is its
        own value (budget 0), so a twin that is off there is unknown however many built-ins it calls
        elsewhere.
        """
        if not any(stage == "vertex" for stage, _ in self.called):
            return None
        from reference import shaders

        scene = self.scene
        obj = scene.objects[index]
        if obj.shader is None or obj.shader.vertex is None or obj.shader.twin is None:
            return None
        prepared = self.prepared.objects[index]
        geometry, key = prepared.geometry, prepared.key
        twin = shaders.load_twin(obj.shader.twin, "vertex")

        def run(dtype, direction=0):
            with shaders.perturbed(direction):
                uniforms = shaders.Uniforms.from_blocks(self.prepared.frame_block, prepared.block, dtype)
                return shaders.mesh_vert(key, uniforms, geometry.positions, geometry.normals, geometry.colors, twin)

        corners = self._corners("vertex")
        runs = [self.a.stages.vertex[index]] + [run(np.float32, corner) for corner in corners]
        try:
            exact = [run(np.float64, 0)] + [run(np.float64, corner) for corner in corners]
        except InputError:  # a twin written for float32 only: no measured rounding, one ulp remains
            exact = [runs[0]] * len(runs)
        low, high = {}, {}
        for name in runs[0]:
            if name not in interfaces.OUTPUT_WIDTH:
                continue
            stack = np.stack([np.asarray(r[name], np.float32) for r in runs]).astype(np.float64)
            nominal = stack[0]
            exact_stack = np.stack([np.asarray(r[name], np.float64) for r in exact])
            # Moved in float32, or in float64 where float32's rounding happens to hide it at every
            # corner (a silhouette vertex's w: the push along the normal cancels to within an ulp).
            moved = _differ(stack[1:], nominal[None]).any(axis=0) | \
                _differ(exact_stack[1:], exact_stack[:1]).any(axis=0)
            rounding = 2 * np.abs(nominal - exact_stack[0]) + np.spacing(np.abs(nominal).astype(np.float32))
            low[name] = np.where(moved, stack.min(axis=0) - rounding, nominal)
            high[name] = np.where(moved, stack.max(axis=0) + rounding, nominal)
        return low, high

    # -------------------------------------------------------------- coverage, depth, varyings

    def _explain(self, r: StageResult, stage: str, diff, ys, xs, reproduced):
        """Differing elements: "upstream difference" where the re-run reproduces lavapipe, else unknown."""
        reproduced = np.asarray(reproduced, bool) if self.b is not None else np.zeros(np.shape(diff), bool)
        r.add("upstream difference", diff[reproduced], 0.0, xs[reproduced], ys[reproduced], stage)
        r.add("unknown", diff[~reproduced], 0.0, xs[~reproduced], ys[~reproduced], stage)
        self._mark(ys[reproduced], xs[reproduced], "upstream difference")
        self._mark(ys[~reproduced], xs[~reproduced], "unknown")

    def _coverage(self) -> np.ndarray:
        r = self.result["coverage"]
        same = _same_primitive(self.vk_obj, self.vk_prim, self.a)
        r.elements = same.size
        r.mismatches = int((~same).sum())
        if r.mismatches:
            r.max_abs = 1.0
            ys, xs = np.nonzero(~same)
            reproduced = _same_primitive(self.vk_obj, self.vk_prim, self.b)[ys, xs] if self.b else None
            self._explain(r, "coverage", np.ones(len(ys)), ys, xs, reproduced)
        return same & (self.vk_obj >= 0)

    def _depth(self, matched: np.ndarray):
        r = self.result["depth"]
        ys, xs = np.nonzero(matched)
        vk, ref = self.captured["depth"][ys, xs], self.a.depth[ys, xs]
        r.elements = len(ys)
        differ = _differ(vk, ref)
        r.mismatches = int(differ.sum())
        if not r.mismatches:
            return
        diff = np.nan_to_num(np.abs(vk.astype(np.float64) - ref), nan=NOT_A_NUMBER, posinf=NOT_A_NUMBER)
        r.max_abs = float(diff[differ].max())
        r.max_ulp = int(float_ulps(vk, ref)[differ].max())
        reproduced = None
        if self.b is not None:
            reproduced = ~_differ(self.b.depth[ys, xs], vk)[differ] & _same_primitive(
                self.vk_obj, self.vk_prim, self.b)[ys, xs][differ]
        self._explain(r, "depth", diff[differ], ys[differ], xs[differ], reproduced)

    def _varyings(self, matched: np.ndarray):
        r = self.result["varyings"]
        ys, xs = np.nonzero(matched)
        if not len(ys):
            return
        ref_all = self.a.stages.varyings
        for name in sorted(ref_all):
            if name not in self.captured:
                continue
            c = interfaces.VARYING[name].width
            ref = ref_all[name][ys, xs, 0, :c]
            ok = np.isfinite(ref).all(-1)  # NaN: the winning object has no such varying
            y2, x2, ref = ys[ok], xs[ok], ref[ok]
            vk = self.captured[name][y2, x2, :c]
            r.elements += ref.size
            differ = _differ(vk, ref)
            if not differ.any():
                continue
            r.mismatches += int(differ.sum())
            diff = np.nan_to_num(np.abs(vk.astype(np.float64) - ref), nan=NOT_A_NUMBER, posinf=NOT_A_NUMBER)
            r.max_abs = max(r.max_abs, float(diff[differ].max()))
            r.max_ulp = max(r.max_ulp, int(float_ulps(vk, ref, _floor(ref))[differ].max()))
            pi, ci = np.nonzero(differ)
            reproduced = None
            if self.b is not None:
                rerun = self.b.stages.varyings[name][y2, x2, 0, :c]
                same_prim = _same_primitive(self.vk_obj, self.vk_prim, self.b)[y2, x2]
                reproduced = (~_differ(rerun, vk) & same_prim[:, None])[pi, ci]
            self._explain(r, "varyings", diff[pi, ci], y2[pi], x2[pi], reproduced)

    # -------------------------------------------------------------- color

    def _color(self):
        r = self.result["color"]
        vk = _to_levels(self.vk_image)
        ref = _to_levels(self.a.image)
        differ = _differ(vk, ref)
        diff = np.where(differ, np.nan_to_num(np.abs(vk - ref), nan=NOT_A_NUMBER, posinf=NOT_A_NUMBER), 0.0)
        r.elements = differ.size
        r.mismatches = int(differ.sum())
        if not r.mismatches:
            return
        r.max_abs = float(diff.max())
        if self.vk_image.dtype != np.uint8:
            r.max_ulp = int(float_ulps(self.vk_image, self.a.image, 1 / 256)[differ].max())
        ys, xs, cs = np.nonzero(differ)
        d = diff[ys, xs, cs]
        explained = np.zeros(len(ys), bool)
        if self.b is not None:
            explained = ~_differ(self.b.image[ys, xs], self.vk_image[ys, xs]).any(axis=-1)
            r.add("upstream difference", d[explained], 0.0, xs[explained], ys[explained], "color")
            self._mark(ys[explained], xs[explained], "upstream difference")
        rest = ~explained
        builtin = np.zeros(len(ys), bool)
        budget = np.zeros(len(ys))
        if rest.any() and any(stage == "fragment" for stage, _ in self.called):
            lo, hi = self._color_interval()
            v = vk[ys, xs, cs]
            builtin = rest & (v >= lo[ys, xs, cs]) & (v <= hi[ys, xs, cs])
            budget = (hi[ys, xs, cs] - lo[ys, xs, cs]) / 2
            r.add("built-in precision", d[builtin], budget[builtin], xs[builtin], ys[builtin], "color")
            self._mark(ys[builtin], xs[builtin], "built-in precision")
        unknown = rest & ~builtin
        r.add("unknown", d[unknown], budget[unknown], xs[unknown], ys[unknown], "color")
        self._mark(ys[unknown], xs[unknown], "unknown")

    def _color_interval(self):
        """Per pixel and channel, the level interval of the fragment twins' bounded built-ins: the reference
        re-run from lavapipe's vertex outputs with every such result at -bound and +bound."""
        from reference import shaders

        base = self.b if self.b is not None else self.a
        images = [_to_levels(base.image)]
        for corner in self._corners("fragment"):
            # From lavapipe's vertex outputs: the vertex twin's built-ins must not move the geometry here.
            with shaders.perturbed(corner):
                images.append(_to_levels(_rerun(self.prepared, self.captured["vertex"], self.a.stages).image))
        stack = np.stack(images)
        return stack.min(axis=0), stack.max(axis=0)


def _same_primitive(vk_obj, vk_prim, side: _Side | None) -> np.ndarray:
    return (vk_obj == side.obj) & ((vk_obj < 0) | (vk_prim == side.prim))


def _pixel(clip: np.ndarray, out) -> np.ndarray:
    """Integer pixel position of each vertex (for the report's list), -1 where it has none (w <= 0)."""
    from reference.viewport import to_window

    xy = to_window(clip, out.width, out.height, dtype=np.float64)[:, :2]  # the exact transform
    good = np.isfinite(xy).all(axis=-1) & (clip[:, 3] > 0)
    return np.where(good[:, None], np.clip(np.floor(np.nan_to_num(xy)), -1, 1 << 30), -1).astype(np.int64)


def _rerun(prepared: PreparedScene, records, stages):
    """The reference again, its vertex stage replaced by lavapipe's captured records (None: its own twins)."""
    import reference

    outputs = None
    if records is not None:
        outputs = []
        for index, ref in enumerate(stages.vertex):
            vertex = {}
            for name in interfaces.VERTEX_RECORDS:
                if name in ref:
                    own = np.asarray(ref[name])
                    vertex[name] = records[index][name][:, :own.shape[1]].astype(own.dtype)
            outputs.append(vertex)
    return reference.render_stages(prepared, prepared.scene.render.precision, vertex_outputs=outputs)


def check_comparable(scene: Scene):
    """Refuse what the comparison cannot judge, before any work."""
    if not scene.objects:
        raise InputError("the scene has no objects: nothing to compare", file=scene.path)
    if scene.render.precision != "fp32":
        # The reference is bit-exact in float32 only; fp16 and fp64 are measured against a ground truth instead.
        raise InputError(f"compare judges fp32 scenes; for {scene.render.precision} use renderer bench --ladder",
                         file=scene.path, key="render.precision")
