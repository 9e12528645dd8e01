"""Specular maps and samplers in custom shaders, bound by name (docs/textures.md, docs/shaders.md).

Unit: the binding rule over generated shader files, the refusals with their file, line and key, the variant
(nothing sampled where nothing is declared); analytic: a specular map lands on the pixels it should; parity:
custom shaders sampling textures are equivalent on lavapipe, their twins' errors are named.
"""

from __future__ import annotations

import random
import re
import textwrap
from pathlib import Path

import numpy as np
import pytest
from runseed import fresh_seeds
from test_textures import CHECKER_FROM_ABOVE

from renderer.equivalence import compare_scene
from renderer.errors import InputError
from renderer.scene import load_scene, parse_scene, samplers
from renderer.scene.prepared import prepare_scene

ROOT = Path(__file__).resolve().parent.parent

# ------------------------------------------------------------------ unit: the binding rule


def _shader_file(rng: random.Random) -> tuple[str, list[tuple[str, int]]]:
    """A fragment shader text mixing bindable declarations with code, comments and look-alikes that are
    not declarations (commented out, in a block comment, a sampler2D parameter), and the declarations'
    (name, line) it holds."""
    lines, expected = [], []
    names = [f"tex{i}" for i in range(rng.randint(0, 6))]
    pending = list(names)
    while pending or rng.random() < 0.3:
        r = rng.random()
        if pending and r < 0.4:
            name = pending.pop(0)
            indent = " " * rng.randint(0, 4)
            space = " " * rng.randint(1, 3)
            comment = rng.choice(["", "  // its texture", " //"])
            end = rng.choice([";", " ;"])
            lines.append(f"{indent}uniform{space}sampler2D{space}{name}{end}{comment}")
            expected.append((name, len(lines)))
        elif r < 0.55:
            lines.append(f"// uniform sampler2D commented{len(lines)};")
        elif r < 0.7:
            lines += ["/* not bound:", f"uniform sampler2D inside{len(lines)};", "*/"]
        elif r < 0.8:
            lines.append("vec4 fetch(sampler2D s, vec2 p) { return texture(s, p); }")
        else:
            lines.append(rng.choice(["#include \"lighting.glsl\"", "float k = 0.5;", "", "#define TILES 4.0"]))
    lines.append("void main() { out_color = vec4(1.0); }")
    return "\n".join(lines) + "\n", expected


@pytest.mark.unit
@pytest.mark.parametrize("seed", fresh_seeds("sampler declarations", 40, 0, 10**9))
def test_every_declaration_is_found_and_bound_in_order_on_its_line(seed):
    """The rule over generated files (fresh seeds; the seed is in the test id)."""
    rng = random.Random(seed)
    text, expected = _shader_file(rng)
    assert samplers.declarations(text) == expected
    out = samplers.bound(text)
    assert out.count("\n") == text.count("\n")  # the compiler's line numbers stay the file's
    out_lines, in_lines = out.split("\n"), text.split("\n")
    for k, (name, line) in enumerate(expected):
        assert out_lines[line - 1].strip() == f"layout(set = 1, binding = {k}) uniform sampler2D {name};"
    changed = {i + 1 for i, (a, b) in enumerate(zip(in_lines, out_lines, strict=True)) if a != b}
    assert changed == {line for _, line in expected}


@pytest.mark.unit
@pytest.mark.parametrize("line, words", [
    ("layout(binding = 0) uniform sampler2D checker;", "without a layout"),
    ("uniform samplerCube sky;", "alone on its line"),
    ("uniform sampler2D a; uniform sampler2D b;", "alone on its line"),
    ("uniform sampler2D checker[2];", "alone on its line"),
])
def test_a_sampler_the_renderer_cannot_bind_is_refused_at_its_line(line, words):
    with pytest.raises(samplers.SamplerError) as info:
        samplers.declarations(f"// head\n\n{line}\nvoid main() {{}}\n")
    assert info.value.line == 3 and words in str(info.value)


# Every sampler type GLSL 4.50 declares (float, integer and unsigned; shadow ones for float): none but
# sampler2D is one the renderer binds.
SAMPLER_TYPES = [f"{kind}sampler{shape}" for kind in ("", "i", "u")
                 for shape in ("1D", "2D", "3D", "Cube", "2DRect", "1DArray", "2DArray", "CubeArray", "Buffer",
                               "2DMS", "2DMSArray")] + [
    f"sampler{shape}Shadow" for shape in ("1D", "2D", "Cube", "2DRect", "1DArray", "2DArray", "CubeArray")]


@pytest.mark.unit
@pytest.mark.parametrize("kind", [t for t in SAMPLER_TYPES if t != "sampler2D"])
def test_every_other_sampler_type_is_refused_at_its_line(kind):
    """docs/shaders.md: "The second is any other sampler uniform: with a `layout(...)`, an array, another sampler
    type, two on a line": each type GLSL has but sampler2D, integer and unsigned ones too, refused by the
    renderer naming its line (not left to glslang's error about bindings)."""
    with pytest.raises(samplers.SamplerError) as info:
        samplers.declarations(f"// head\n\nuniform {kind} ids;\nvoid main() {{}}\n")
    assert info.value.line == 3 and "alone on its line" in str(info.value)


@pytest.mark.unit
def test_a_sampler_declared_twice_or_in_a_vertex_shader_is_refused():
    with pytest.raises(samplers.SamplerError, match="declared twice") as info:
        samplers.declarations("uniform sampler2D a;\nuniform sampler2D a;\n")
    assert info.value.line == 2
    with pytest.raises(samplers.SamplerError, match="fragment shaders only"):
        samplers.declarations("uniform sampler2D a;\n", stage="vertex")


SCENE = """\
[output]
width = 32
height = 32

[camera]
projection = "perspective"
eye = [0, 0, 3]
target = [0, 0, 0]
fov_y = 40
near = 0.5
far = 10

[[lights]]
type = "directional"
direction = [0, 0, -1]

[[textures]]
name = "checker"
procedural = "checker"
size = [8, 8]
squares = 4

[[textures]]
name = "ramp"
procedural = "checker"
size = [2, 2]
squares = 2
filter = "linear"
wrap = "clamp"

[[materials]]
name = "m"
diffuse = [0.8, 0.7, 0.6]
specular = [0.5, 0.5, 0.5]
shininess = 16

[[objects]]
mesh = "sphere"
subdivisions = 12
material = "m"
fragment = "s.frag"
twin = "s_twin.py"
"""

FRAG = """\
#include "lighting.glsl"
uniform sampler2D ramp;
uniform sampler2D checker;
void main() {
    vec3 lit = phong(world_position, normalize(world_normal));
    out_color = vec4(lit * texture(checker, uv * 3.0).rgb + 0.25 * texture(ramp, uv).rgb, 1.0);
}
"""

TWIN = """\
import numpy as np
from reference.shaders import normalize, phong, texture

def fragment(u, varyings, *, key, defines, textures):
    f32 = np.float32
    uv = varyings["uv"]
    lit = phong(u, varyings["world_position"], normalize(varyings["world_normal"]), key=key)
    rgb = lit * texture(textures["checker"], uv * f32(3.0))[:, :3] + f32(0.25) * texture(textures["ramp"], uv)[:, :3]
    return np.concatenate([rgb, np.ones((len(rgb), 1), f32)], axis=1)
"""


def _write(tmp_path: Path, frag: str = FRAG, twin: str = TWIN, scene: str = SCENE) -> Path:
    (tmp_path / "s.frag").write_text(frag)
    (tmp_path / "s_twin.py").write_text(twin)
    (tmp_path / "s.toml").write_text(scene)
    return tmp_path / "s.toml"


@pytest.mark.unit
def test_declared_samplers_name_the_scene_textures_in_declaration_order(tmp_path):
    scene = load_scene(_write(tmp_path))
    obj = scene.objects[0]
    assert [t.name for t in obj.shader.textures] == ["ramp", "checker"]
    program = prepare_scene(scene).objects[0].key.program
    assert program.samplers == ("ramp", "checker") == program.sampled
    assert program.texcoords and {"HAS_TEXCOORDS", "CONSUMES_UV"} <= set(program.defines())
    assert "HAS_DIFFUSE_MAP" not in program.defines() and "HAS_SPECULAR_MAP" not in program.defines()


@pytest.mark.unit
def test_a_sampler_naming_no_texture_is_refused_at_its_line(tmp_path):
    path = _write(tmp_path, FRAG.replace("uniform sampler2D checker;", "uniform sampler2D chekcer;"))
    with pytest.raises(InputError) as info:
        load_scene(path)
    error = info.value
    assert error.file.endswith("s.frag") and error.line == 3 and error.key == "objects[0].fragment"
    assert "names no texture" in error.message and "did you mean 'checker'" in error.message


@pytest.mark.unit
def test_a_sampler_in_the_shaders_table_file_is_named_by_that_key(tmp_path):
    scene = SCENE.replace('fragment = "s.frag"\ntwin = "s_twin.py"\n', "").replace(
        "[[objects]]", '[shaders]\nfragment = "s.frag"\ntwin = "s_twin.py"\n\n[[objects]]')
    path = _write(tmp_path, "layout(binding = 2) uniform sampler2D checker;\n" + FRAG, scene=scene)
    with pytest.raises(InputError) as info:
        load_scene(path)
    assert (info.value.line, info.value.key) == (1, "shaders.fragment") and "without a layout" in info.value.message


@pytest.mark.unit
def test_a_shader_without_samplers_gets_no_sampler_descriptor_or_texcoords(tmp_path):
    frag = "#include \"lighting.glsl\"\nvoid main() { out_color = vec4(phong(world_position, " \
           "normalize(world_normal)), 1.0); }\n"
    program = prepare_scene(load_scene(_write(tmp_path, frag))).objects[0].key.program
    assert program.sampled == () and not program.texcoords
    assert not {"HAS_TEXCOORDS", "CONSUMES_UV"} & set(program.defines())
    # Every shipped scene without a map or a sampler compiles without any of it.
    for path in sorted((ROOT / "scenes").glob("*.toml")):
        for obj in prepare_scene(load_scene(path)).objects:
            p = obj.key.program
            if not p.sampled:
                assert not p.texcoords and not {"HAS_TEXCOORDS", "CONSUMES_UV", "HAS_SPECULAR_MAP"} & set(p.defines())


@pytest.mark.parity
def test_the_twin_reads_only_what_its_shader_declares(vulkan, tmp_path):
    import reference

    path = _write(tmp_path, twin=TWIN.replace('textures["ramp"]', 'textures["grid"]'))
    with pytest.raises(InputError) as info:
        reference.render(load_scene(path))
    error = info.value
    assert error.file.endswith("s_twin.py") and error.key == "fragment()"
    assert "declares no `uniform sampler2D grid;`" in error.message and "ramp, checker" in error.message


@pytest.mark.parity
def test_a_shader_sampling_two_textures_is_equivalent(vulkan, tmp_path):
    scene = load_scene(_write(tmp_path))
    result = compare_scene(scene, vulkan)
    assert result.equivalent, result.table()
    assert all(stage.mismatches == 0 for stage in result.stages.values()), result.table()


@pytest.mark.parity
def test_the_two_textures_scene_is_equivalent_in_every_stage(vulkan):
    result = compare_scene(load_scene(ROOT / "scenes" / "two_textures.toml"), vulkan)
    assert result.equivalent and all(stage.mismatches == 0 for stage in result.stages.values()), result.table()


@pytest.mark.parity
def test_a_compile_error_in_a_sampling_shader_names_the_users_file_and_line(vulkan, tmp_path):
    path = _write(tmp_path, FRAG.replace("out_color = vec4(lit", "out_color = vec4(lti"))
    with pytest.raises(InputError) as info:
        vulkan.render(load_scene(path))
    assert re.search(r"s\.frag:6: fragment shader does not compile: 'lti' : undeclared identifier", str(info.value))
    assert "bound/" not in str(info.value)


# ------------------------------------------------------------------ specular maps

PLANE = CHECKER_FROM_ABOVE + """\
[[materials]]
name = "m"
diffuse = [0, 0, 0]
specular = [0.5, 0.5, 0.5]
shininess = 0
specular_map = "c"
[[objects]]
mesh = "plane"
material = "m"
"""


@pytest.mark.analytic
@pytest.mark.parametrize("shading", ["phong", "blinn"])
def test_a_specular_map_scales_the_specular_term_per_fragment(backend, shading):
    # Black diffuse, shininess 0 (the specular factor is 1 wherever n.l > 0): color = specular * map, exactly
    # 0.5 -> 128 (127.5, half to even) on the white squares and 0 on the black ones.
    img = backend(PLANE + f'shading = "{shading}"\n')
    assert set(np.unique(img[..., 0]).tolist()) == {0, 128}
    white = img[..., 0] == 128
    assert white[:4, :4].all() and white[4:, 4:].all() and not white[:4, 4:].any() and not white[4:, :4].any()


@pytest.mark.unit
@pytest.mark.parametrize("shading, words", [
    ("gouraud", "lights per vertex"), ("flat", "lights per vertex"), ("unlit", "has no specular term")])
def test_a_specular_map_on_a_per_vertex_or_unlit_model_is_refused(shading, words):
    with pytest.raises(InputError) as info:
        parse_scene(PLANE + f'shading = "{shading}"\n', "scene.toml")
    error = info.value
    assert (error.file, error.key) == ("scene.toml", "objects[0].shading") and error.line is not None
    assert words in error.message and "specular_map" in error.message


@pytest.mark.unit
def test_a_specular_map_is_bound_after_the_diffuse_map_and_only_when_used():
    both = PLANE.replace('specular_map = "c"', 'specular_map = "c"\ndiffuse_map = "c"')
    program = prepare_scene(parse_scene(both, "s.toml")).objects[0].key.program
    assert program.sampled == ("diffuse_map", "specular_map")
    assert {"HAS_DIFFUSE_MAP", "HAS_SPECULAR_MAP", "HAS_TEXCOORDS", "CONSUMES_UV"} <= set(program.defines())
    alone = prepare_scene(parse_scene(PLANE, "s.toml")).objects[0].key.program
    assert alone.sampled == ("specular_map",) and "HAS_DIFFUSE_MAP" not in alone.defines()
    none = prepare_scene(parse_scene(PLANE.replace('specular_map = "c"\n', ""), "s.toml")).objects[0].key.program
    assert none.sampled == () and "HAS_SPECULAR_MAP" not in none.defines()
    with pytest.raises(InputError) as info:
        parse_scene(PLANE.replace('specular_map = "c"', 'specular_map = "d"'), "s.toml")
    assert info.value.key == "materials[0].specular_map" and "unknown texture 'd'" in info.value.message


@pytest.mark.parity
def test_diffuse_and_specular_maps_together_are_equivalent(vulkan):
    text = textwrap.dedent("""\
    [output]
    width = 48
    height = 48
    samples = 4
    [camera]
    projection = "perspective"
    eye = [0, 1, 3]
    target = [0, 0, 0]
    fov_y = 40
    near = 0.5
    far = 10
    [[lights]]
    type = "point"
    position = [1, 2, 2]
    [[textures]]
    name = "a"
    procedural = "checker"
    size = [16, 16]
    squares = 4
    filter = "linear"
    [[textures]]
    name = "b"
    procedural = "checker"
    size = [5, 3]
    squares = 3
    colors = [[0.9, 0.5, 0.3], [0.2, 0.6, 0.8]]
    wrap = "mirror"
    srgb = true
    [[materials]]
    name = "m"
    diffuse = [0.7, 0.6, 0.5]
    specular = [0.9, 0.9, 0.9]
    shininess = 24
    diffuse_map = "a"
    specular_map = "b"
    [[objects]]
    mesh = "sphere"
    subdivisions = 16
    material = "m"
    shading = "blinn"
    [[objects]]
    mesh = "torus"
    material = "m"
    transform = [{translate = [0, -0.8, 0]}]
    """)
    result = compare_scene(parse_scene(text, "maps.toml"), vulkan)
    assert result.equivalent and all(stage.mismatches == 0 for stage in result.stages.values()), result.table()


@pytest.mark.parity
def test_a_sampler_declared_in_an_included_file_is_named_there(vulkan, tmp_path):
    (tmp_path / "lib.glsl").write_text("// helpers\nuniform sampler2D checker;\n")
    path = _write(tmp_path, FRAG.replace("uniform sampler2D checker;", '#include "lib.glsl"'))
    with pytest.raises(InputError) as info:
        vulkan.render(load_scene(path))
    message = str(info.value)
    assert "lib.glsl:2:" in message and "not in an included file" in message and "bound/" not in message


@pytest.mark.unit
def test_texture_files_sampled_by_a_specular_map_or_a_shader_are_the_scenes_inputs(tmp_path):
    from PIL import Image

    from renderer.cliargs import scene_files

    Image.fromarray(np.zeros((2, 2, 3), np.uint8), "RGB").save(tmp_path / "wood.png")
    wood = 'file = "wood.png"'
    path = _write(tmp_path, scene=SCENE.replace('procedural = "checker"\nsize = [8, 8]\nsquares = 4', wood))
    assert (tmp_path / "wood.png").resolve() in scene_files(load_scene(path))
    plane = PLANE.replace('procedural = "checker"\nsize = [2, 2]\nsquares = 2', wood)
    assert (tmp_path / "wood.png").resolve() in scene_files(parse_scene(plane, str(path), base_dir=tmp_path))
