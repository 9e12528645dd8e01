"""One definition per interface: the compiled programs agree with renderer/interfaces.py, and the built-in
programs' twins (vertex, fragment, phong, blinn) serve custom twins (tiers: unit, parity)."""

from __future__ import annotations

import array
from pathlib import Path

import numpy as np
import pytest

from renderer import interfaces
from renderer.equivalence import compare_scene
from renderer.scene.builder import SceneBuilder
from renderer.scene.variant import ProgramKey

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

_OP_NAME, _OP_VARIABLE, _OP_DECORATE = 5, 59, 71
_LOCATION, _FLAT = 30, 14
_INPUT, _OUTPUT = 1, 3


def located_variables(spirv: bytes, storage: int) -> dict[str, tuple[int, bool]]:
    """{name: (location, flat)} of the module's Input or Output variables that have a Location."""
    words = array.array("I", spirv)
    names, kinds, locations, flat = {}, {}, {}, set()
    i = 5
    while i < len(words):
        count, opcode = words[i] >> 16, words[i] & 0xFFFF
        ops = words[i + 1:i + count]
        if opcode == _OP_NAME:
            names[ops[0]] = b"".join(w.to_bytes(4, "little") for w in ops[1:]).split(b"\0")[0].decode()
        elif opcode == _OP_VARIABLE:
            kinds[ops[1]] = ops[2]
        elif opcode == _OP_DECORATE and ops[1] == _LOCATION:
            locations[ops[0]] = ops[2]
        elif opcode == _OP_DECORATE and ops[1] == _FLAT:
            flat.add(ops[0])
        i += count
    return {names[v]: (loc, v in flat) for v, loc in locations.items() if kinds.get(v) == storage}


PROGRAMS = [ProgramKey(shading, shading != "unlit", colors, capture=capture)
            for shading in ("phong", "blinn", "gouraud", "flat", "unlit") for colors in (False, True)
            for capture in (False, True) if colors is False or shading == "unlit"]


@pytest.mark.parametrize("program", PROGRAMS, ids=lambda p: f"{p.shading}-colors{int(p.vertex_colors)}"
                                                              f"-capture{int(p.capture)}")
def test_builtin_programs_have_the_tables_locations(program):
    from renderer.vulkan.spirv import ShaderCompiler

    spirv = ShaderCompiler().program(program)
    smooth, flat = program.varyings()
    expected = {name: (interfaces.VARYING[name].location, name in flat) for name in smooth + flat}
    assert located_variables(spirv["vert"], _OUTPUT) == expected
    assert located_variables(spirv["frag"], _INPUT) == expected
    attributes = interfaces.attributes_of(program.vertex_normals, program.vertex_colors)
    assert located_variables(spirv["vert"], _INPUT) == {a.name: (a.location, False) for a in attributes}
    outputs = {"out_color": (0, False)}
    if program.capture:
        outputs.update({f"capture_{c.name}": (c.location, False) for c in interfaces.CAPTURES})
    assert located_variables(spirv["frag"], _OUTPUT) == outputs


LIFT_VERT = """#include "lighting.glsl"
void main() {
    vec4 p = vec4(position + vec3(0.0, 0.25, 0.0), 1.0);
    gl_Position = object.clip_from_object * p;
    world_position = (object.world_from_object * p).xyz;
    world_normal = mat3(object.normal_from_object) * normal;
    vertex_color = vec4(phong(world_position, normalize(world_normal)), 1.0);
}
"""
BLINN_FRAG = """#include "lighting.glsl"
void main() {
    out_color = vec4(blinn(world_position, normalize(world_normal)), 1.0);
}
"""
TWIN = """import numpy as np
from reference import shaders

def vertex(u, attributes, *, key, defines):  # the built-in vertex stage, on lifted positions
    lifted = dict(attributes, position=attributes["position"] + np.array([0, 0.25, 0], np.float32))
    return shaders.vertex(u, lifted, key=key, defines=defines)

def fragment(u, varyings, *, key, defines):
    rgb = shaders.MODEL(u, varyings["world_position"], shaders.normalize(varyings["world_normal"]), key=key)
    return np.concatenate([rgb, np.ones((len(rgb), 1), rgb.dtype)], axis=1)
"""


def three_spheres(base_dir: Path):
    """A custom vertex shader over the built-in phong (left) and gouraud (middle) fragment stages, and a
    custom blinn fragment shader (right)."""
    b = SceneBuilder(base_dir).output(width=48, height=32)
    b.camera(projection="perspective", eye=[0, 0.5, 4], target=[0, 0, 0], fov_y=40, near=0.5, far=10)
    b.light(type="point", position=[2, 3, 3])
    b.material(name="shiny", diffuse=[0.6, 0.3, 0.2], specular=[0.8, 0.8, 0.8], shininess=24)
    sphere = {"mesh": "sphere", "subdivisions": 10, "material": "shiny", "twin": "twin.py"}
    for x, keys in ((-1.1, {"shading": "phong", "vertex": "lift.vert"}),
                    (0.0, {"shading": "gouraud", "vertex": "lift.vert"}), (1.1, {"fragment": "blinn.frag"})):
        b.object(**sphere, **keys, transform=[{"scale": [0.5, 0.5, 0.5]}, {"translate": [x, 0, 0]}])
    return b.build()


@pytest.mark.parametrize("model, equivalent", [("blinn", True), ("phong", False)])
def test_custom_twins_built_on_the_builtin_twins_match_lavapipe(vulkan, tmp_path: Path, model, equivalent):
    # The same GLSL each time; the twin's fragment() calls reference.shaders.blinn (exact) or phong (the
    # wrong model: must be caught, so the comparison has teeth here).
    for name, text in {"lift.vert": LIFT_VERT, "blinn.frag": BLINN_FRAG,
                       "twin.py": TWIN.replace("MODEL", model)}.items():
        (tmp_path / name).write_text(text)
    scene = three_spheres(tmp_path)
    result = compare_scene(scene, vulkan)
    assert result.stages["coverage"].elements > 0 and result.stages["varyings"].elements > 0
    if equivalent:  # each object drew
        import reference

        stages = reference.render_stages(scene, "fp32")
        assert set(np.unique(stages.object[..., 0])) >= {0, 1, 2}
    assert result.equivalent is equivalent, result.table()
    if equivalent:
        assert all(s.mismatches == 0 for s in result.stages.values()), result.table()
    else:
        assert result.stages["color"].count("unknown") > 0
