"""`renderer calibrate`'s search: the reference's rules for a lavapipe generation that was not measured.

Takes the driver this process selects (`--driver`, RENDERER_DRIVER or the loader's variables). Renders a set
of probes once on it:
- rasterization: the generation sweep's random screen-space scenes (triangle lists, strips, fans,
  axis-aligned quads, line lists and strips, points; 1x and 4x; depth test on and off; clipped or inside;
  vertices on pixel centres, edges and sub-pixel ties), each as written and as a coverage probe
  (renderer.parity.coverage_probe);
- shader math: one custom vertex shader (probe.vert beside this file) evaluating dot products of every
  width, length, distance, normalize, reflect, inversesqrt, pow, exp2 and log2 on random arguments,
  captured per vertex;
- scenes: the shipped demo scenes, as written and as coverage probes;
then runs the reference on each under every combination of the switches of `reference.rules.RuleSet`.
Hands on the combination that reproduces every probe exactly (images, coverage and vertex records, bit for
bit), recorded in the cache keyed by the driver's identity, where `reference.rules.for_device` finds it;
or, when no combination does, the probes that differ under the closest one, with their stage.
"""

from __future__ import annotations

import itertools
import json
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from reference import rules

# The record's reading lives in reference/rules.py (which selects rule sets from it); named here too.
from reference.rules import calibration_identity as identity
from reference.rules import calibration_key as identity_key
from reference.rules import calibrations_dir, switches

HERE = Path(__file__).resolve().parent
SWEEP_KINDS = {"triangle_list": 3, "triangle_strip": 5, "triangle_fan": 5, "quad": 6, "line_list": 2,
               "line_strip": 4, "point_list": 1}


def sweep_scene(kind: str, samples: int, depth: bool, clipped: bool, seed: int, n: int = 20, size: int = 32):
    """`n` random primitives of `kind` in screen space, on and off pixel centers and sub-pixel ties."""
    from renderer.scene.builder import SceneBuilder

    rng = np.random.default_rng(seed)
    b = SceneBuilder().output(width=size, height=size, samples=samples).camera(projection="screen")
    b.settings(depth_test=depth)
    k = SWEEP_KINDS[kind]
    margin = 4.0 if clipped else -0.5
    for _ in range(n):
        if kind == "quad":  # two triangles of an axis-aligned rectangle, as a list
            x0, x1 = np.sort(rng.uniform(-margin, size + margin, 2))
            y0, y1 = np.sort(rng.uniform(-margin, size + margin, 2))
            xy = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y0], [x1, y1], [x0, y1]])
        else:
            xy = rng.uniform(-margin, size + margin, (k, 2))
        if rng.random() < 0.5:
            xy = np.round(xy * 2) / 2  # on pixel centers and pixel edges
        if rng.random() < 0.3:
            xy = xy + rng.choice([-1, 1]) / 256
        if rng.random() < 0.3:  # half a sub-pixel step: a rounding tie for the snap
            xy = np.round(xy * 256) / 256 + rng.choice([-1, 1]) / 512
        v = np.concatenate([xy, rng.uniform(0, 1, (k, 1))], axis=1)
        topology = "triangle_list" if kind == "quad" else kind
        b.object(topology=topology, vertices=v.tolist(), colors=rng.uniform(0, 1, (k, 4)).tolist())
    return b.build()


def sweep_cases():
    """(label, kind, samples, depth, clipped) of every sweep case."""
    for kind in SWEEP_KINDS:
        for samples in (1, 4):
            for depth in (False, True):
                for clipped in (True, False):
                    label = f"{kind} {samples}x {'depth' if depth else 'no-depth'} {'clip' if clipped else 'in'}"
                    yield label, kind, samples, depth, clipped


def math_probe_scene(count: int = 3000, seed: int = 11, folder: Path = HERE, stem: str = "probe"):
    """Points whose custom vertex shader (folder/stem.vert, with stem.frag and stem_twin.py; probe.vert here)
    evaluates shader built-ins on random per-vertex arguments, for the capture to record."""
    from renderer.scene import parse_scene

    rng = np.random.default_rng(seed)
    position = np.stack([rng.uniform(0.01, 1, count), rng.uniform(0.01, 1, count), rng.uniform(-20, 20, count)], 1)
    normal = rng.uniform(-1, 1, (count, 3))
    text = ("[output]\nwidth = 8\nheight = 8\n[camera]\nprojection = 'orthographic'\neye = [0, 0, 5]\n"
            "target = [0, 0, 0]\nleft = -1\nright = 1\nbottom = -1\ntop = 1\nnear = 1\nfar = 9\n"
            "[[lights]]\ntype = 'directional'\ndirection = [0, 0, -1]\n"
            f"[[objects]]\ntopology = 'point_list'\nvertex = '{stem}.vert'\nfragment = '{stem}.frag'\n"
            f"twin = '{stem}_twin.py'\nvertices = {position.tolist()}\nnormals = {normal.tolist()}\n")
    return parse_scene(text, str(folder / f"{stem}.toml"), base_dir=folder)


def centroid_probe_scene(seed: int = 5, n: int = 24, size: int = 32):
    """Triangles in perspective at 4x, in rgba32f, with vertex colors: each partly covered pixel reads its
    colors at a centroid, times a w read either there or at the pixel centre (centroid_w_at_center), which
    the quotient by the constant 1.0 cancels only up to a float32 rounding the float image keeps."""
    from renderer.scene.builder import SceneBuilder

    rng = np.random.default_rng(seed)
    b = SceneBuilder().output(width=size, height=size, samples=4, format="rgba32f")
    b.camera(projection="perspective", eye=[0, 0, 4], target=[0, 0, 0], fov_y=40, near=0.5, far=20)
    for _ in range(n):
        center = rng.uniform([-1.2, -1.2, -3], [1.2, 1.2, 1.5])
        b.object(topology="triangle_list", vertices=(center + rng.uniform(-0.8, 0.8, (3, 3))).tolist(),
                 colors=rng.uniform(0, 1, (3, 4)).tolist(), shading="unlit")
    return b.build()


def candidates(series: tuple[int, int]) -> list[rules.RuleSet]:
    names = switches()
    out = []
    for values in itertools.product((False, True), repeat=len(names)):
        label = ",".join(n for n, v in zip(names, values, strict=True) if v) or "none"
        out.append(rules.RuleSet(f"candidate[{label}]", series, "calibration candidate",
                                 **dict(zip(names, values, strict=True))))
    return out


@dataclass
class Probe:
    """One probe's lavapipe results, rendered once; `mismatches(rule_set)` runs the reference under it."""
    label: str
    stage: str  # where it can differ: "rasterization" (image + coverage probe) or "vertex" (records)
    scene: object
    vulkan: dict = field(default_factory=dict)

    def mismatches(self, rule_set: rules.RuleSet) -> int:
        import reference
        from renderer.parity import coverage_probe

        if self.stage == "vertex":
            prepared = self.vulkan["prepared"]
            with rules.using(rule_set):
                stages = reference.render_stages(prepared, self.scene.render.precision)
            count = 0
            for index, ref in enumerate(stages.vertex):
                for name, values in ref.items():
                    if name == "primitives" or name not in self.vulkan["records"][index]:
                        continue
                    refv = np.asarray(values, np.float32)
                    vk = self.vulkan["records"][index][name][:, :refv.shape[1]]
                    count += int(np.count_nonzero((vk != refv) & ~(np.isnan(vk) & np.isnan(refv))))
            return count
        with rules.using(rule_set, linear_path=True):  # the probes are drawn as lavapipe draws them alone
            image = reference.render(self.scene, "fp32")
            probe = reference.render(coverage_probe(self.scene), "fp32")
        return (int(np.count_nonzero(np.any(image != self.vulkan["image"], axis=-1)))
                + int(np.count_nonzero(np.any(probe != self.vulkan["probe"], axis=-1))))


def render_probes(renderer, seeds: int = 2, scenes=()) -> list[Probe]:
    """Every probe, rendered once on `renderer`'s lavapipe."""
    from renderer.parity import coverage_probe

    probes = []
    for label, kind, samples, depth, clipped in sweep_cases():
        for seed in range(seeds):
            scene = sweep_scene(kind, samples, depth, clipped, seed)
            probes.append(Probe(f"sweep {label} seed {seed}", "rasterization", scene))
    probes.append(Probe("centroid (4x perspective triangles, vertex colors, rgba32f)", "rasterization",
                        centroid_probe_scene()))
    for path in scenes:
        from renderer.scene import load_scene

        probes.append(Probe(f"scene {Path(path).name}", "rasterization", load_scene(path)))
    for probe in probes:
        # With the color attachment alone (no guard against llvmpipe's linear path): the rules describe
        # lavapipe, linear_rgba8 included, not only the frames the renderer draws.
        probe.vulkan = {"image": renderer.render(probe.scene, linear_path=True).image,
                        "probe": renderer.render(coverage_probe(probe.scene), linear_path=True).image}
    probes.append(math_probe(renderer))
    return probes


def math_probe(renderer) -> Probe:
    """The shader-math probe, rendered on `renderer`'s lavapipe with its vertex records captured."""
    scene = math_probe_scene()
    frame = renderer.prepare(scene, capture=True)
    try:
        frame.submit()
        records = frame.read_captures()["vertex"]
    finally:
        frame.destroy()
    return Probe("shader math (probe.vert: dot, length, distance, normalize, reflect, pow, exp2, log2)",
                 "vertex", scene, {"prepared": frame.prepared.with_capture(False), "records": records})


def _nearest_measured(series: tuple[int, int]) -> rules.RuleSet:
    """The measured generation a calibration prefers among equally exact candidates: the newest one not
    newer than the device, else the oldest."""
    older = [r for r in rules.measured_rule_sets() if r.series <= series]
    return max(older, key=lambda r: r.series) if older else min(rules.measured_rule_sets(), key=lambda r: r.series)


@dataclass
class Calibration:
    device_info: dict
    probes: list
    table: dict  # candidate name -> {probe label: mismatches}
    chosen: rules.RuleSet | None
    exact: list
    seconds: float

    def closest(self) -> tuple[str, dict]:
        """The candidate with the fewest differing probes, and its row of probe -> mismatching elements."""
        complete = {name: row for name, row in self.table.items() if len(row) == len(self.probes)}
        name = min(complete, key=lambda n: sum(1 for v in complete[n].values() if v))
        return name, complete[name]

    def record(self) -> dict:
        counts = {"rasterization": sum(p.stage == "rasterization" for p in self.probes),
                  "shader_math": sum(p.stage == "vertex" for p in self.probes)}
        return {"schema": 1, "key": identity_key(self.device_info), "identity": identity(self.device_info),
                "mesa_version": self.device_info.get("mesa_version"),
                "rules": {name: getattr(self.chosen, name) for name in switches()} if self.chosen else None,
                "probes": counts, "exact_candidates": len(self.exact),
                "preferred": _nearest_measured(self.series).name, "seconds": round(self.seconds, 1)}

    @property
    def series(self) -> tuple[int, int]:
        parsed = rules.parse_version(self.device_info.get("mesa_version") or self.device_info.get("driver_info", ""))
        return parsed[:2] if parsed else (0, 0)


def calibrate(renderer, seeds: int = 2, scenes=(), progress=None) -> Calibration:
    """Render the probes on `renderer`'s lavapipe and try every switch combination on them."""
    from renderer.environment import environment

    t0 = time.perf_counter()
    info = environment(renderer.ctx.device_info())
    parsed = rules.parse_version(info.get("mesa_version") or info.get("driver_info", ""))
    series = parsed[:2] if parsed else (0, 0)
    probes = render_probes(renderer, seeds, scenes)
    table = {}
    preferred = _nearest_measured(series)
    pool = candidates(series)
    # The preferred generation's own switches first: the likely answer is found, and reported, early.
    pool.sort(key=lambda c: sum(getattr(c, n) != getattr(preferred, n) for n in switches()))
    passed = {}
    for candidate in pool:
        # A candidate is out at its first probe that differs; the shader-math probe (one render, most
        # telling for arithmetic) goes first, then the rasterization probes.
        row = {}
        for probe in sorted(probes, key=lambda p: p.stage != "vertex"):
            row[probe.label] = probe.mismatches(candidate)
            if row[probe.label]:
                break
        table[candidate.name] = row
        passed[candidate.name] = sum(1 for v in row.values() if v == 0)
        if progress:
            progress(candidate, row)
    exact = [c for c in pool if len(table[c.name]) == len(probes) and not any(table[c.name].values())]
    chosen = None
    if exact:
        chosen = replace(exact[0], name=f"calibrated-mesa-{series[0]}.{series[1]}",
                         measured=f"calibrated on {info.get('driver_info')}")
    else:
        # None reproduces the driver: every probe under the candidate that got furthest, for the report.
        closest = max(pool, key=lambda c: passed[c.name])
        table[closest.name] = {probe.label: probe.mismatches(closest) for probe in probes}
    return Calibration(info, probes, table, chosen, exact, time.perf_counter() - t0)


def save(calibration: Calibration) -> Path:
    from renderer.atomic import write_text_atomic

    path = calibrations_dir() / f"{identity_key(calibration.device_info)}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(path, json.dumps(calibration.record(), indent=1, sort_keys=True) + "\n")
    return path


def forget(device_info: dict) -> None:
    path = calibrations_dir() / f"{identity_key(device_info)}.json"
    path.unlink(missing_ok=True)


