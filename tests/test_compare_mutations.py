"""The mutation catalog: small injected bugs that `renderer compare` must catch (tier: parity).

Each mutation is a one-place source edit - in the GLSL the Vulkan side compiles (a patched copy of
shaders/ handed to a fresh renderer), in the numpy reference (the module's source edited and executed in
place, restored afterwards) or in a shipped twin - and one shipped scene, rendered small, on which it must
make the comparison NOT equivalent with unknown > 0. The unmutated scenes stay equivalent (zero false
alarms: tests/test_compare.py runs every shipped scene at full size; here the same small renders).
The catch rate goes to tests/results/mutations.json and the README.
"""

from __future__ import annotations

import importlib
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

import pytest

from renderer.equivalence import compare_scene
from renderer.scene import load_scene

pytestmark = pytest.mark.parity  # the test tier (tests/conftest.py: every test has one)

ROOT = Path(__file__).resolve().parent.parent
VALIDATION = os.environ.get("RENDERER_VALIDATION", "1") != "0"  # as tests/conftest.py
SMALL = {"output.width": 96, "output.height": 64}


@dataclass(frozen=True)
class Mutation:
    name: str
    side: str  # "glsl" (a file in shaders/), "reference" (a module), "twin" (a file in scenes/shaders/)
    scene: str  # a shipped scene's stem
    target: str  # the file or module edited
    edits: tuple  # (old, new) pairs: each old text must occur in the target

    @property
    def id(self) -> str:
        return f"{self.side}:{self.name}"


L, V, F = "lighting.glsl", "mesh.vert", "mesh.frag"
GOURAUD_PER_FRAGMENT = ("defined(SHADING_PHONG) || defined(SHADING_BLINN)",
                        "defined(SHADING_PHONG) || defined(SHADING_BLINN) || defined(SHADING_GOURAUD)")
CATALOG = [
    # ---- the GLSL the Vulkan side runs
    Mutation("diffuse x 1.001", "glsl", "shading_models", L,
             (("(real3(object.diffuse.rgb) *", "(real3(object.diffuse.rgb) * real(1.001) *"),)),
    Mutation("specular + 1e-4", "glsl", "shading_models", L,
             (("real3(object.specular.rgb) * s)", "(real3(object.specular.rgb) + real(1e-4)) * s)"),)),
    Mutation("shininess + 0.5", "glsl", "shininess_sweep", L,
             (("return REAL_POW(max(cos_angle, real(0.0)), shininess);",
               "return REAL_POW(max(cos_angle, real(0.0)), shininess + real(0.5));"),)),
    Mutation("specular not zeroed where n.l <= 0", "glsl", "near_plane", L,
             (("if (HAS_SPECULAR && n_dot_l > real(0.0)) {", "if (HAS_SPECULAR) {"),)),
    Mutation("1/d instead of 1/d^2", "glsl", "point_lights", L,
             (("att = real(1.0) / distance_squared;", "att = real(1.0) / sqrt(distance_squared);"),)),
    Mutation("Blinn half-vector unnormalized", "glsl", "shading_models", L,
             (("real3 h = normalize(l + v);", "real3 h = (l + v) * real(0.5);"),)),
    Mutation("diffuse not clamped at n.l < 0", "glsl", "teapot", L,
             (("* max(n_dot_l, real(0.0)) +", "* n_dot_l +"),)),
    Mutation("reflect(l, n) for reflect(-l, n)", "glsl", "shininess_sweep", L,
             (("real3 r = reflect(-l, n);", "real3 r = reflect(l, n);"),)),
    Mutation("view vector unnormalized", "glsl", "shininess_sweep", L,
             (("real3 v = normalize(real3(frame.camera_position.xyz) - world_position);",
               "real3 v = real3(frame.camera_position.xyz) - world_position;"),)),
    Mutation("ambient x 1.01", "glsl", "cubes_perspective", L,
             (("clamp(real3(object.ambient.rgb) + sum", "clamp(real3(object.ambient.rgb) * real(1.01) + sum"),)),
    Mutation("no clamp to [0, 1]", "glsl", "shading_models", L,
             (("return vec3(clamp(real3(object.ambient.rgb) + sum, real(0.0), real(1.0)));",
               "return vec3(real3(object.ambient.rgb) + sum);"),)),
    Mutation("normal by the model matrix", "glsl", "shininess_sweep", V,
             (("    world_normal = mat3(object.normal_from_object) * normal;\n#elif",
               "    world_normal = mat3(object.world_from_object) * normal;\n#elif"),)),
    Mutation("depth + 1e-7 w", "glsl", "cubes_perspective", V,
             (("    gl_PointSize = 1.0;", "    gl_PointSize = 1.0;\n    gl_Position.z += 1e-7 * gl_Position.w;"),)),
    Mutation("xy + 1/1024 px", "glsl", "triangle_strip_fan", V,
             (("    gl_PointSize = 1.0;", "    gl_PointSize = 1.0;\n    gl_Position.xy += gl_Position.w * "
               "(2.0 / 1024.0) / frame.frame_info.zw;"),)),
    Mutation("+1 level on a share of pixels", "glsl", "teapot", F,
             (("    out_color = vec4(object.diffuse.rgb, 1.0);\n#endif\n",
               "    out_color = vec4(object.diffuse.rgb, 1.0);\n#endif\n"
               "    if (int(gl_FragCoord.x + gl_FragCoord.y) % 13 == 0) out_color.g += 1.0 / 255.0;\n"),)),
    Mutation("Gouraud lit per fragment", "glsl", "shading_models", V + "," + F,
             (GOURAUD_PER_FRAGMENT,)),
    Mutation("texture LOD bias 1/256", "glsl", "checker_floor", F,
             (("vec3 map = texture(diffuse_map, uv).rgb;", "vec3 map = texture(diffuse_map, uv, 0.00390625).rgb;"),)),
    # ---- the numpy reference
    Mutation("fill rule flipped", "reference", "triangle_strip_fan", "reference.rasterize",
             (("top_left = (dcdx < 0) | ((dcdx == 0) & (dcdy > 0))",
               "top_left = (dcdx > 0) | ((dcdx == 0) & (dcdy < 0))"),)),
    Mutation("clipper t x 1.05", "reference", "near_plane", "reference.clip",
             (("t = np.where(from_cur, dc / denom, -dp / denom).astype(np.float32)",
               "t = (np.where(from_cur, dc / denom, -dp / denom) * 1.05).astype(np.float32)"),)),
    Mutation("clipper t one ulp up", "reference", "near_plane", "reference.clip",
             (("t = np.where(from_cur, dc / denom, -dp / denom).astype(np.float32)",
               "t = np.nextafter(np.where(from_cur, dc / denom, -dp / denom).astype(np.float32), np.float32(2))"),)),
    Mutation("+1 level on every covered pixel", "reference", "cubes_orthographic", "reference.output",
             (("return np.rint(np.clip(c, np.float32(0), np.float32(1)) * np.float32(255)).astype(np.uint8)",
               "return np.minimum(np.rint(np.clip(c, np.float32(0), np.float32(1)) * np.float32(255)) + 1, "
               "255).astype(np.uint8)"),)),
    Mutation("UNORM truncated, not rounded", "reference", "cubes_orthographic", "reference.output",
             (("return np.rint(np.clip(c, np.float32(0), np.float32(1)) * np.float32(255)).astype(np.uint8)",
               "return np.floor(np.clip(c, np.float32(0), np.float32(1)) * np.float32(255)).astype(np.uint8)"),)),
    Mutation("pow correctly rounded (numpy's)", "reference", "shading_models", "reference.shaders",
             (("return gallivm.pow(base.astype(np.float32), np.float32(shininess)).astype(dt)",
               "return np.power(base.astype(np.float32), np.float32(shininess)).astype(dt)"),)),
    Mutation("normalize as v * inversesqrt", "reference", "shading_models", "reference.shaders",
             (("return v / np.sqrt(dot(v, v))[..., None]", "return v * inversesqrt(dot(v, v))[..., None]"),)),
    Mutation("draw order reversed (transparent first)", "reference", "glass_sphere", "reference.pipeline",
             (("return [draws[i] for i in prepared.key.order] if prepared.key.order else draws",
               "return [draws[i] for i in prepared.key.order][::-1] if prepared.key.order else draws"),)),
    Mutation("transparent objects write depth", "reference", "glass_sphere", "reference.pipeline",
             (("    if zbuf is not None and not mode:", "    if zbuf is not None:"),)),
    Mutation("dot products summed in the other generation's order", "reference", "shading_models",
             "reference.shaders",
             (("    if rules.active().dot_last_first:", "    if not rules.active().dot_last_first:"),)),
    Mutation("matrix product first column first", "reference", "cubes_perspective", "reference.shaders",
             (("    out = m[None, :, n - 1] * v[:, n - 1:n]\n    for j in range(n - 2, -1, -1):",
               "    out = m[None, :, 0] * v[:, 0:1]\n    for j in range(1, n):"),)),
    Mutation("specular not zeroed where n.l <= 0", "reference", "near_plane", "reference.shaders",
             (("s = np.where(lit, specular_power(np.where(lit, cos_angle, zero), shininess), zero)",
               "s = specular_power(cos_angle, shininess)"),)),
    Mutation("1/d instead of 1/d^2", "reference", "point_lights", "reference.shaders",
             (("att = (one / distance_squared)[..., None]", "att = (one / np.sqrt(distance_squared))[..., None]"),)),
    Mutation("Blinn half-vector unnormalized", "reference", "shading_models", "reference.shaders",
             (("h = normalize(l + v)", "h = (l + v) * np.asarray(0.5, dt)"),)),
    Mutation("normal by the model matrix", "reference", "shininess_sweep", "reference.shaders",
             (('        out["world_normal"] = mat_vec(u.normal_from_object[:3, :3], normal)\n'
               '    elif shading in ("gouraud", "flat"):',
               '        out["world_normal"] = mat_vec(u.world_from_object[:3, :3], normal)\n'
               '    elif shading in ("gouraud", "flat"):'),)),
    Mutation("Gouraud lit per fragment", "reference", "shading_models", "reference.shaders",
             (('    return key.program.varyings()',
               '    return (("world_position", "world_normal"), ()) if key.program.shading == "gouraud" '
               'else key.program.varyings()'),
              ('    elif shading in ("phong", "blinn"):\n        out["world_position"]',
               '    elif shading in ("phong", "blinn", "gouraud"):\n        out["world_position"]'),
              ('    if shading in ("phong", "blinn"):\n        model = ',
               '    if shading in ("phong", "blinn", "gouraud"):\n        model = '))),
    Mutation("perspective-incorrect varyings", "reference", "near_plane", "reference.interpolate",
             (("return np.concatenate([window[..., 2:3].astype(dt), oow, varyings * oow], axis=-1)",
               "return np.concatenate([window[..., 2:3].astype(dt), oow * 0 + 1, varyings], axis=-1)"),)),
    Mutation("depth plane origin at the pixel corner", "reference", "cubes_perspective", "reference.interpolate",
             (("origin = dt.type(0.5 if samples == 1 else 0.0)", "origin = dt.type(0.0)"),)),
    Mutation("resolve divides by 255", "reference", "shading_models", "reference.resolve",
             (("return stored.astype(np.float32) * np.float32(1.0 / 255.0)",
               "return stored.astype(np.float32) / np.float32(255.0)"),)),
    Mutation("viewport y half a pixel off", "reference", "lines_points", "reference.viewport",
             (("translate = np.array([width / 2, height / 2, 0.0], dtype=np.float32)",
               "translate = np.array([width / 2, height / 2 + 0.5, 0.0], dtype=np.float32)"),)),
    Mutation("back-face cull keeps the back faces", "reference", "cubes_perspective", "reference.rasterize",
             (("    if cull == \"back\":\n        return area2 > 0",
               "    if cull == \"back\":\n        return area2 < 0"),)),
    Mutation("mip LOD biased by 1/256", "reference", "checker_floor", "reference.sample",
             (("lod = (np.float32(exponent - 1) + _mantissa(rho2)) * np.float32(0.5)",
               "lod = (np.float32(exponent - 1) + _mantissa(rho2)) * np.float32(0.5) + np.float32(1 / 256)"),)),
    Mutation("mip texel one to the right", "reference", "checker_floor", "reference.sample",
             (("        x0 = x0 & last\n", "        x0 = (x0 + 1) & last\n"),)),
    Mutation("mip weight rounded, not truncated", "reference", "checker_floor", "reference.sample",
             (("return np.trunc(np.asarray(fraction, np.float32) * np.float32(256.0)).astype(np.int64)",
               "return np.rint(np.asarray(fraction, np.float32) * np.float32(256.0)).astype(np.int64)"),)),
    # ---- the shipped twins of the custom shaders
    Mutation("toon: one band more", "twin", "custom_shaders", "toon_twin.py",
             (('bands = int(defines.get("BANDS", 3))', 'bands = int(defines.get("BANDS", 3)) + 1'),)),
    Mutation("checker: cell 4% larger", "twin", "custom_shaders", "checker_twin.py",
             (('cell_size = dt(float(defines.get("CELL", 0.25)))',
               'cell_size = dt(float(defines.get("CELL", 0.25)) * 1.04)'),)),
    Mutation("normals: bias + 1e-3", "twin", "custom_shaders", "normals_twin.py",
             (("rgb = n * dt(0.5) + dt(0.5)", "rgb = n * dt(0.5) + dt(0.501)"),)),
    Mutation("wobble: amplitude x 1.001", "twin", "wobble", "wobble_twin.py",
             (('amplitude = dt(float(defines["AMPLITUDE"]))', 'amplitude = dt(float(defines["AMPLITUDE"]) * 1.001)'),)),
    Mutation("wobble: sin frequency 8.001", "twin", "wobble", "wobble_twin.py",
             (("sin(position[:, 1] * dt(8.0)", "sin(position[:, 1] * dt(8.001)"),)),
]


def _patch(text: str, edits, where: str) -> str:
    for old, new in edits:
        assert old in text, f"{where}: the mutation's original text is not there: {old!r}"
        text = text.replace(old, new)
    return text


class _SourceEdit:
    """Execute an edited copy of a module's source in the module's own namespace; restore it after."""

    def __init__(self, namespace: dict, path: Path, edits):
        self.namespace, self.path, self.edits = namespace, Path(path), edits

    def __enter__(self):
        self.saved = dict(self.namespace)
        source = _patch(self.path.read_text(), self.edits, self.path.name)
        exec(compile(source, str(self.path), "exec"), self.namespace)  # noqa: S102 - a test's own edit

    def __exit__(self, *exc):
        self.namespace.clear()
        self.namespace.update(self.saved)


def _namespace(m: Mutation) -> tuple[dict, Path]:
    if m.side == "reference":
        module = importlib.import_module(m.target)
        return module.__dict__, Path(module.__file__)
    from reference.shaders import twin_module

    path = ROOT / "scenes" / "shaders" / m.target
    return vars(twin_module(path)), path


def _scene(stem: str):
    return load_scene(ROOT / "scenes" / f"{stem}.toml", SMALL)


def run_mutation(m: Mutation, vulkan, tmp_path: Path):
    if m.side == "glsl":
        from renderer.vulkan import VulkanRenderer

        shader_dir = tmp_path / "shaders"
        shutil.copytree(ROOT / "shaders", shader_dir)
        paths = [shader_dir / name for name in m.target.split(",")]
        for old, _ in m.edits:  # each edit applies to the files that have its text
            assert any(old in p.read_text() for p in paths), f"{m.id}: {old!r} is in none of {m.target}"
        for path in paths:
            text = path.read_text()
            path.write_text(_patch(text, [(old, new) for old, new in m.edits if old in text], path.name))
        with VulkanRenderer(validation=VALIDATION) as renderer:
            renderer.compiler.shader_dir = shader_dir
            result = compare_scene(_scene(m.scene), renderer)
            assert renderer.validation_messages == []
        return result
    with _SourceEdit(*_namespace(m), m.edits):
        return compare_scene(_scene(m.scene), vulkan)


@pytest.mark.parametrize("stem", sorted({m.scene for m in CATALOG}))
def test_unmutated_small_scenes_have_no_false_alarm(vulkan, stem):
    result = compare_scene(_scene(stem), vulkan)
    assert result.equivalent and all(s.mismatches == 0 for s in result.stages.values()), result.table()


@pytest.mark.parametrize("mutation", CATALOG, ids=[m.id for m in CATALOG])
def test_each_mutation_is_caught_as_unknown(vulkan, tmp_path, mutation, record_property):
    result = run_mutation(mutation, vulkan, tmp_path)
    unknown = {name: s.count("unknown") for name, s in result.stages.items() if s.count("unknown")}
    # Reported to the session's controller (under xdist too): tests/conftest.py judges the catch rate there.
    record_property("catalog_mutation", {"id": mutation.id, "scene": mutation.scene,
                                         "caught": not result.equivalent and bool(unknown), "unknown": unknown})
    assert not result.equivalent and unknown, f"{mutation.id} escaped:\n{result.table()}"


def catalog_summary(results: dict) -> dict:
    """The catch rate the README reports, from every mutation's result (tests/conftest.py writes it to
    tests/results/mutations.json)."""
    caught = sum(v["caught"] for v in results.values())
    sides = {side: sum(1 for m in CATALOG if m.side == side) for side in ("glsl", "reference", "twin")}
    summary = {"mutations": len(CATALOG), "caught": caught, "catch_rate": caught / len(CATALOG),
               "by_side": sides, "per_mutation": {m.id: results[m.id] for m in CATALOG if m.id in results}}
    return summary


CATCH_RATE = 0.95  # tests/conftest.py fails a run that ran the whole catalog below it, serial or under xdist


def test_catalog_catch_rate():
    """The catalog's shape; its rate is judged where every result arrives (tests/conftest.py)."""
    assert len(CATALOG) >= 30 and len({m.id for m in CATALOG}) == len(CATALOG)
    summary = catalog_summary({m.id: {"scene": m.scene, "caught": i % 2 == 0, "unknown": {}}
                               for i, m in enumerate(CATALOG)})
    assert summary["caught"] == (len(CATALOG) + 1) // 2 and summary["catch_rate"] == summary["caught"] / len(CATALOG)
    assert sum(summary["by_side"].values()) == len(CATALOG)
