"""Scene refusals as a user reads them, whole (tier: unit): the exact line of each, where the wording is the
contract (the form a value must take, what a key belongs to); the did-you-mean choice among several near
spellings; the files a scene reads; the built-in meshes' predicted sizes and shapes, and the closed-winding
cache, over generated parameters (a fresh seed each run, printed)."""

from __future__ import annotations

import os
import textwrap
from pathlib import Path

import numpy as np
import pytest
from runseed import fresh_seeds
from test_scene_validation import BASE

import renderer
from renderer.errors import InputError
from renderer.scene import geometry, load_scene, meshes, parse_scene
from renderer.scene.load import closest

pytestmark = pytest.mark.unit

SEED = int.from_bytes(os.urandom(4), "big")
RAW = 'vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]'


def _message(text: str, base_dir=None) -> str:
    with pytest.raises(InputError) as info:
        parse_scene(textwrap.dedent(text), "scene.toml", base_dir=base_dir)
    return str(info.value)


def test_a_twin_without_a_custom_shader_is_refused_at_its_key(tmp_path):
    (tmp_path / "t.py").write_text("def vertex(inputs, uniforms):\n    return inputs\n")
    text = BASE.replace('material = "m"', 'material = "m"\ntwin = "t.py"')
    assert _message(text, tmp_path) == ("scene.toml:23: objects[0].twin: a numpy twin belongs to a custom `vertex` "
                                        "or `fragment` shader")


@pytest.mark.parametrize("rotate", ["[1, 2]", "[[0, 1, 0], [0, 1, 0]]", "[30, 40]", "[[0, 1, 0], 30, 1]"])
def test_a_rotation_array_of_another_form_is_told_both_forms(rotate):
    text = BASE.replace('material = "m"', f'material = "m"\ntransform = [{{rotate = {rotate}}}]')
    assert _message(text) == ("scene.toml:23: objects[0].transform[0].rotate: must be a table {axis = [x, y, z], "
                              "degrees = d} or an array [[x, y, z], d] (an axis and an angle in degrees)")


def test_indices_of_another_shape_are_told_the_shapes_they_may_have():
    scene = renderer.SceneBuilder().output(width=8, height=8)
    with pytest.raises(InputError) as info:
        scene.object(vertices=[[0, 0, 0], [1, 0, 0], [0, 1, 0]], indices=np.zeros((1, 1, 3), int))
    assert info.value.message.endswith("must be a (K,) or (F, 3) array, not of shape (1, 1, 3)"), str(info.value)


def test_a_map_on_a_mesh_without_coordinates_names_the_mesh():
    textures = '\n[[textures]]\nname = "t"\nprocedural = "checker"\n'
    mapped = BASE.replace('name = "m"', 'name = "m"\ndiffuse_map = "t"')
    raw = _message(mapped.replace('mesh = "sphere"', RAW + "\nindices = [0, 1, 2]") + textures)
    assert raw.endswith("material 'm' has a diffuse_map, but this mesh has no texture coordinates (OBJ `vt`, PLY u "
                        "v, `texcoords` of raw vertices; the teapot has none)"), raw
    teapot = _message(mapped.replace('mesh = "sphere"', 'mesh = "teapot"') + textures)
    assert "but mesh teapot.obj has no texture coordinates" in teapot, teapot


def test_a_texture_file_that_is_not_a_file_says_what_it_is(tmp_path):
    text = BASE + f'\n[[textures]]\nname = "t"\nfile = "{tmp_path}"\n'
    assert _message(text) == f"scene.toml:26: textures[0].file: texture {tmp_path}: a directory, not a regular file"


def test_an_override_of_a_kind_toml_has_not_is_named_by_its_key():
    with pytest.raises(InputError) as info:
        renderer.render(renderer.SceneBuilder().output(width=8, height=8), overrides={"camera.fov_y": {1, 2}})
    assert info.value.key == "overrides['camera.fov_y']", str(info.value)
    assert info.value.message == ("must be a number, a string, a boolean, an array or a table, not set; pass a "
                                  "list")


@pytest.mark.parametrize(("word", "choices", "best"), [
    ("colr", ["color", "cols"], "color"), ("colr", ["cols", "color"], "color"),  # one edit each: the likelier
    ("widht", ["width", "wide"], "width"), ("widht", ["wide", "width"], "width"),
    ("samples", ["sample", "samples_x"], "sample"),  # fewer edits wins whatever the order
    ("hieght", ["weight", "height"], "height"), ("hieght", ["height", "weight"], "height")])
def test_the_hint_is_the_likeliest_of_several_near_spellings(word, choices, best):
    assert closest(word, choices) == best


def test_a_scene_reads_only_its_own_file_when_its_meshes_are_built_in(tmp_path):
    from renderer.cliargs import scene_files

    path = tmp_path / "s.toml"
    path.write_text(BASE.replace('mesh = "sphere"', 'mesh = "plane"') +
                    f'\n[[objects]]\n{RAW}\nindices = [0, 1, 2]\n')
    assert scene_files(load_scene(path)) == {path.resolve()}


def _parameters(rng, name):
    n = int(rng.integers(1, 40))
    return {"sphere": {"subdivisions": max(n, 3), "radius": float(rng.uniform(0.1, 4))},
            "cube": {"subdivisions": n, "size": float(rng.uniform(0.1, 4))},
            "plane": {"subdivisions": n, "size": float(rng.uniform(0.1, 4))},
            "torus": {"subdivisions": max(n, 3), "major_radius": 1.0, "minor_radius": 0.3}}[name]


@pytest.mark.parametrize("name", ["sphere", "cube", "plane", "torus", "teapot"])
def test_a_built_in_meshs_predicted_size_is_its_size(name):
    """builtin_size (what the limits check before building) against the mesh built."""
    rng = np.random.default_rng(SEED)
    print(f"seed {SEED}")
    for _ in range(1 if name == "teapot" else 8):
        params = {} if name == "teapot" else _parameters(rng, name)
        mesh = meshes.builtin(name, params)
        assert meshes.builtin_size(name, params) == (mesh.triangle_count, len(mesh.positions)), (name, params)


def test_the_plane_lies_in_xz_facing_up_across_its_size():
    rng = np.random.default_rng(SEED)
    print(f"seed {SEED}")
    for _ in range(8):
        params = _parameters(rng, "plane")
        mesh = meshes.builtin("plane", params)
        half = params["size"] / 2
        assert np.all(mesh.positions[:, 1] == 0), params
        assert np.allclose(np.abs(mesh.positions[:, [0, 2]]).max(axis=0), half), params
        assert np.all(mesh.normals == [0, 1, 0]), params
        corners = mesh.positions[mesh.indices.reshape(-1, 3)]
        faces = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        assert np.all(faces[:, 1] > 0) and np.allclose(faces[:, [0, 2]], 0), params  # wound to face +y


def test_the_closed_winding_follows_new_positions():
    """The winding is cached with the mesh, and recomputed when its positions are other arrays."""
    mesh = meshes.builtin("sphere", {"subdivisions": 8})
    outward = geometry.closed_winding(mesh)
    assert outward != 0 and geometry.closed_winding(mesh) == outward
    mesh.positions = mesh.positions * np.array([-1.0, 1.0, 1.0])  # mirrored: the same triangles turn inside out
    assert geometry.closed_winding(mesh) == -outward


def test_a_custom_shaders_files_are_in_its_pipeline_key():
    """The key decides what is compiled: the user's files and "custom" for a replaced fragment shader; a
    custom shader gets every light."""
    from renderer.scene.prepared import prepare_scene

    root = Path(__file__).resolve().parent.parent / "scenes"
    scene = parse_scene(textwrap.dedent(BASE.replace('material = "m"', 'material = "m"\n'
                                                     'vertex = "shaders/wobble.vert"\n'
                                                     'fragment = "shaders/toon.frag"')),
                        "scene.toml", base_dir=root)
    program = prepare_scene(scene).key.pipelines[0].program
    assert program.shading == "custom"
    assert program.vertex_shader == str(scene.objects[0].shader.vertex)
    assert program.fragment_shader == str(scene.objects[0].shader.fragment)
    assert prepare_scene(scene).key.pipelines[0].light_count == 1


def test_a_key_read_but_missing_from_its_table_is_a_developers_error():
    """KNOWN_KEYS is what unknown keys are hinted from: a key the loader reads must be listed there."""
    from renderer.scene import load

    ctx = load._Context("scene.toml", lambda path: ("scene.toml", None), ".")
    table = load._Table(ctx, {}, ("output",), ("width",))
    with pytest.raises(AssertionError) as info:
        table.take("height", "int", default=1)
    assert str(info.value) == "output: 'height' is read but not in its table of known keys"


def test_a_trimesh_with_face_colors_splits_each_faces_vertices():
    import trimesh

    box = trimesh.creation.box()
    box.visual.face_colors = np.arange(len(box.faces) * 4).reshape(-1, 4) % 256
    normals = np.asarray(box.vertex_normals)  # computed: trimesh keeps them in its cache, which is read
    scene = renderer.SceneBuilder().output(width=8, height=8)
    scene.camera(projection="perspective", eye=[3, 2, 4], target=[0, 0, 0], fov_y=40, near=0.1, far=10)
    scene.object(name="box", mesh=box, shading="phong")
    mesh = scene.build().objects[0].mesh
    assert len(mesh.positions) == 3 * len(box.faces)
    assert np.allclose(mesh.normals, normals[np.asarray(box.faces).reshape(-1)], rtol=0, atol=1e-12)
    assert np.array_equal(mesh.indices, np.arange(3 * len(box.faces)))
    assert np.array_equal(mesh.positions, np.asarray(box.vertices)[np.asarray(box.faces).reshape(-1)])
    assert np.array_equal(mesh.colors * 255, np.repeat(box.visual.face_colors, 3, axis=0))


def test_the_explain_lines_say_which_attributes_are_left_out():
    from renderer.scene.prepared import prepare_scene
    from renderer.scene.variant import explain

    def left_out(shadings):
        text = BASE.split("[[objects]]")[0]
        text += "".join(f'\n[[objects]]\nmesh = "cube"\nshading = "{s}"\n' for s in shadings)
        return {line for line in explain(prepare_scene(parse_scene(text, "scene.toml")).key)
                if line.startswith("left out: normal")}

    assert left_out(["unlit"]) == {"left out: normal attribute (no lit object)"}
    assert left_out(["unlit", "phong"]) == {"left out: normal attribute of unlit objects"}
    assert left_out(["phong", "gouraud"]) == set()


def test_transparent_objects_are_sorted_by_the_centre_of_their_vertices():
    """Two transparent triangles with the same transform, one nearer the camera by its vertices alone:
    the farther is drawn first whatever the scene order."""
    from renderer.scene.prepared import prepare_scene

    def order(first_z, second_z):
        scene = renderer.SceneBuilder().output(width=8, height=8)
        scene.camera(projection="perspective", eye=[0, 0, 5], target=[0, 0, 0], fov_y=40, near=0.1, far=20)
        scene.material(name="glass", opacity=0.5)
        for name, z in (("a", first_z), ("b", second_z)):
            scene.object(name=name, vertices=[[0, 0, z], [1, 0, z], [0, 1, z]], material="glass", shading="unlit")
        return prepare_scene(scene.build()).key.order

    assert order(-2.0, 1.0) == (0, 1) and order(1.0, -2.0) == (1, 0)


@pytest.mark.parametrize("planes", [1, 2, 3, 4])
def test_a_16_bit_texture_is_read_at_8_bits_rounded(planes, tmp_path):
    """docs/textures.md: a 16-bit channel v becomes round(v * 255 / 65535); grey spreads to r, g, b; a missing
    alpha is 255. Written by pypng (Pillow cannot write 16-bit colour), read through the scene format."""
    import png

    rng = np.random.default_rng(SEED + planes)
    values = rng.integers(0, 65536, (5, 7, planes), dtype=np.uint32)
    values[0, :4, 0] = [0, 65535, 128, 386]  # 386 / 257 = 1.502: rounds up, 128 / 257 = 0.498: down
    path = tmp_path / "deep.png"
    with open(path, "wb") as f:
        png.Writer(7, 5, greyscale=planes < 3, alpha=planes in (2, 4), bitdepth=16).write(
            f, values.reshape(5, -1).tolist())
    text = (BASE.replace('name = "m"', 'name = "m"\ndiffuse_map = "t"')
            + f'\n[[textures]]\nname = "t"\nfile = "{path}"\n')
    texels = parse_scene(text, "scene.toml").materials[0].diffuse_map.texels
    expected = np.floor(values * 255 / 65535 + 0.5).astype(np.uint8)
    assert list(texels[0, :4, 0]) == [0, 255, 0, 2]
    colour = expected[..., :3] if planes >= 3 else np.repeat(expected[..., :1], 3, axis=2)
    alpha = expected[..., -1] if planes in (2, 4) else np.full((5, 7), 255, np.uint8)
    assert np.array_equal(texels[..., :3], colour) and np.array_equal(texels[..., 3], alpha)



@pytest.mark.parametrize("name", ["HAS_LIGHT", "SHADING_X", "GL_Y", "9LIVES"])
def test_a_define_of_a_name_the_renderer_keeps_or_no_macro_can_have_is_refused(name):
    text = BASE + f"\n[shaders]\ndefines = {{{name} = 1}}\n" if name[0].isalpha() else (
        BASE + f'\n[shaders]\ndefines = {{"{name}" = 1}}\n')
    line = text.count("\n")
    assert _message(text) == (f"scene.toml:{line}: shaders.defines.{name}: '{name}' is not a usable macro name "
                              "(letters, digits, _; not SHADING_*, HAS_*, GL_*)")


@pytest.mark.parametrize("value", ["true", "[1]", "{a = 1}"])
def test_a_define_whose_value_is_neither_a_string_nor_a_number_is_refused(value):
    text = BASE + f"\n[shaders]\ndefines = {{A = {value}}}\n"
    assert _message(text) == (f"scene.toml:{text.count(chr(10))}: shaders.defines.A: a define's value is a string "
                              "or a number")


def test_malformed_toml_is_tomls_own_words_without_its_position_at_the_line():
    import re
    import tomllib

    text = BASE + "\nbroken = \n"
    try:
        tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        words = re.sub(r"\s*\(at line \d+, column \d+\)", "", str(exc))
    assert words and "line" not in words
    assert _message(text) == f"scene.toml:{text.count(chr(10))}: malformed TOML: {words}"


def test_an_array_of_another_width_is_told_the_widths_it_may_have():
    from renderer.scene.builder import SceneBuilder

    b = SceneBuilder().camera(projection="screen").output(width=8, height=8)
    with pytest.raises(InputError) as info:
        b.object(vertices=[[0, 0, 0.5], [4, 0, 0.5], [0, 4, 0.5]], colors=np.zeros((3, 5))).build()
    assert str(info.value).endswith("must be a non-empty (N, 3 or 4) array, not of shape (3, 5)")


def test_the_default_cull_is_auto():
    assert parse_scene(BASE, "scene.toml").render.cull == "auto"


@pytest.mark.parametrize("samples, fmt, per_pixel", [(1, "rgba32f", 16 + 4), (4, "rgba8", 4 * 5 + 4 * 4),
                                                     (4, "rgba32f", 16 * 5 + 4 * 4)])
def test_the_render_targets_limit_counts_color_resolve_and_depth_per_sample(samples, fmt, per_pixel):
    """Color at each sample and its resolve at 4x, and a 4-byte depth per sample, within 4 GiB: the
    largest height that fits at the widest width is accepted, one row more refused with the figure."""
    from renderer.scene.load import MAX_ATTACHMENT_BYTES, MAX_DIMENSION

    height = MAX_ATTACHMENT_BYTES // (MAX_DIMENSION * per_pixel)
    head = BASE.replace("width = 64\nheight = 48", f"width = {MAX_DIMENSION}\nheight = {{h}}\nsamples = {samples}\n"
                        f'format = "{fmt}"')
    assert height < MAX_DIMENSION
    assert parse_scene(head.format(h=height), "scene.toml").output.height == height
    message = _message(head.format(h=height + 1))
    gib = MAX_DIMENSION * (height + 1) * per_pixel / 2**30
    assert message.endswith(f"output.width: {MAX_DIMENSION}x{height + 1} at {samples} sample(s) of {fmt} needs "
                            f"{gib:.1f} GiB of render targets (limit 4 GiB)")


def test_flat_shading_with_a_custom_vertex_shader_is_refused_at_the_shading_key(tmp_path):
    (tmp_path / "v.vert").write_text("#version 450\nvoid main() {}\n")
    text = BASE.replace('material = "m"', 'material = "m"\nvertex = "v.vert"\nshading = "flat"')
    assert _message(text, tmp_path) == ("scene.toml:24: objects[0].shading: flat shading needs the built-in "
                                        "vertex shader")


@pytest.mark.parametrize("shading, why", [
    ("unlit", "unlit shading has no specular term"),
    ("gouraud", "gouraud shading lights per vertex, where a map would be sampled only at the vertices"),
    ("flat", "flat shading lights per vertex, where a map would be sampled only at the vertices"),
])
def test_a_specular_map_off_phong_and_blinn_is_told_why_that_shading_cannot_apply_it(tmp_path, shading, why):
    """docs/scene-format.md: specular_map is refused on gouraud, flat and unlit objects; the message says why."""
    from PIL import Image

    Image.fromarray(np.zeros((4, 4, 3), np.uint8)).save(tmp_path / "t.png")
    text = BASE.replace('[[materials]]\nname = "m"',
                        '[[textures]]\nname = "t"\nfile = "t.png"\n[[materials]]\nname = "m"\nspecular_map = "t"')
    text = text.replace('material = "m"', f'material = "m"\nshading = "{shading}"')
    assert _message(text, tmp_path) == (f"scene.toml:27: objects[0].shading: material 'm' has a specular_map, which "
                                        f"Phong and Blinn apply per fragment; {why} (use shading = \"phong\" or "
                                        f"\"blinn\")")


@pytest.mark.parametrize("bits", [8, 16])
def test_a_texture_file_over_8192_texels_a_side_is_refused_with_its_size(tmp_path, bits):
    """docs/scene-format.md, textures.file: a PNG of at most 8192 texels a side; one past it is refused with its
    size and the limit, in 8-bit and 16-bit files alike (they are read by different readers)."""
    from PIL import Image

    def png(width, height):
        path = tmp_path / f"t{width}x{height}.png"
        Image.fromarray(np.zeros((height, width), np.uint8 if bits == 8 else np.uint16)).save(path)
        return path

    def scene(path):
        return BASE + f'\n[[textures]]\nname = "t"\nfile = "{path}"\n'

    for size in ((8192, 1), (1, 8192)):
        parse_scene(scene(png(*size)), "scene.toml")
    for width, height in ((8193, 1), (2, 8193)):
        path = png(width, height)
        assert _message(scene(path)) == (f"scene.toml:26: textures[0].file: texture {path} is {width}x{height}, "
                                         "over 8192 texels a side")


@pytest.mark.parametrize("before", ["", "// a comment\n", "#version 450\n\n", "/* a block\n   comment */\n",
                                    "#include \"lighting.glsl\"\nvec3 f(vec3 v) { return v; }\n\n"])
def test_a_sampler_refusal_names_the_shader_files_own_line(tmp_path, before):
    """docs/shaders.md: a `uniform sampler2D NAME;` that names no texture, and a sampler uniform the renderer
    cannot bind, are refused naming the shader file, its line (1-based, comments and blank lines counted) and
    the object's key."""
    line = before.count("\n") + 1
    frag = tmp_path / "mix.frag"
    text = BASE.replace('material = "m"', 'material = "m"\nfragment = "mix.frag"')
    text += '\n[[textures]]\nname = "checker"\nprocedural = "checker"\n'
    for declaration, message in [
            ("uniform sampler2D chekcer;", "`uniform sampler2D chekcer;` names no texture (textures: checker) "
                                           "(did you mean 'checker'?)"),
            ("layout(binding = 0) uniform sampler2D checker;",
             "the renderer binds a texture declared as `uniform sampler2D NAME;`, alone on its line and without "
             "a layout (NAME: a [[textures]] entry)")]:
        frag.write_text(before + declaration + "\nvoid main() {}\n")
        assert _message(text, tmp_path) == f"{frag}:{line}: objects[0].fragment: {message}"


def test_an_integer_of_more_than_4300_digits_is_malformed_toml_saying_why():
    """Python reads no integer of more than 4,300 digits: the scene is refused as malformed TOML naming that,
    not with the conversion's own message; 4,300 digits are read (and then judged as any other number)."""
    text = BASE.replace("width = 64", "width = 1" + "0" * 4300)
    assert _message(text) == "scene.toml: malformed TOML: an integer has more than 4,300 digits"
    assert "malformed" not in _message(BASE.replace("width = 64", "width = 1" + "0" * 4299))


@pytest.mark.parametrize("seed", fresh_seeds("geometry_budget_bytes", 2, 0, 2**31))
def test_the_geometry_budget_counts_the_documented_bytes_to_the_byte(seed):
    """docs/reliability.md, Budgets: a built-in mesh counts 64 bytes a vertex and 12 a triangle, once however
    many objects share it, and every object 48 bytes a vertex: a limit of exactly that is accepted, one byte
    less refused at the object that passes it (generated built-ins, a fresh seed each run)."""
    rng = np.random.default_rng(seed)
    name = ["sphere", "cube", "plane", "torus"][rng.integers(4)]
    n = int(rng.integers(3, 40))
    copies = int(rng.integers(1, 4))
    triangles, vertices = meshes.builtin_size(name, {"subdivisions": n})
    total = 64 * vertices + 12 * triangles + copies * 48 * vertices
    objects = f'\n[[objects]]\nmesh = "{name}"\nsubdivisions = {n}\nmaterial = "m"\n' * copies

    def scene(limit):
        body = BASE.split("[[objects]]")[0] + objects.lstrip("\n")
        return body + f"\n[limits]\ngeometry_bytes = {limit}\n"

    parse_scene(scene(total), "scene.toml")
    with pytest.raises(InputError) as info:
        parse_scene(scene(total - 1), "scene.toml")
    assert info.value.key == f"objects[{copies - 1}].mesh", (seed, name, n, copies)
    assert "over the limit of" in info.value.message


RAW3 = 'vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]'


@pytest.mark.parametrize("edit, line, key", [
    (('mesh = "sphere"', "vertices = []"), 21, "objects[0].vertices"),
    (('mesh = "sphere"', RAW3 + "\nnormals = []"), 22, "objects[0].normals"),
    (('mesh = "sphere"', RAW3 + "\ncolors = []"), 22, "objects[0].colors"),
    (('mesh = "sphere"', RAW3 + "\ntexcoords = []"), 22, "objects[0].texcoords"),
    (("eye = [0, 0, 3]\ntarget = [0, 0, 0]\n", "view_from_world = []\n"), 7, "camera.view_from_world"),
    (('material = "m"', 'material = "m"\ntransform = [{matrix = []}]'), 23, "objects[0].transform[0].matrix"),
])
def test_an_empty_array_where_rows_are_taken_is_refused_as_empty(edit, line, key):
    """Every key that takes rows of numbers (vertices and their attributes, a camera's or a transform's
    matrix), given an empty array where it applies, is refused as one, not read as no rows."""
    assert _message(BASE.replace(*edit)) == f"scene.toml:{line}: {key}: must be a non-empty array of arrays"


@pytest.mark.parametrize("count", [1, 2, 4])
def test_an_override_of_an_entry_the_scene_lacks_lists_its_names_and_indices(count):
    """docs/api.md: overrides address an entry of an array of tables by its name as by its index; a name no
    entry has is refused listing the names and the indices 0 to count - 1, an index past the last likewise,
    and the last index is taken."""
    names = [f"thing{i}" for i in range(count)]
    text = BASE.replace('[[objects]]\nmesh = "sphere"\nmaterial = "m"\n', "".join(
        f'[[objects]]\nname = "{n}"\nmesh = "cube"\nmaterial = "m"\n' for n in names))
    listed = ", ".join(f"'{n}'" for n in names)
    with pytest.raises(InputError) as info:
        parse_scene(text, "scene.toml", overrides={"objects.lamp.shading": "flat"})
    assert str(info.value) == (f"command line: objects.lamp.shading: objects has no entry named 'lamp' "
                               f"({listed}; or an index 0-{count - 1})")
    with pytest.raises(InputError) as info:
        parse_scene(text, "scene.toml", overrides={f"objects.{count}.shading": "flat"})
    assert str(info.value) == f"command line: objects.{count}.shading: the scene has no element {count} here"
    scene = parse_scene(text, "scene.toml", overrides={f"objects.{count - 1}.shading": "flat"})
    assert scene.objects[count - 1].shading == "flat"


@pytest.mark.parametrize("line, words", [
    ("v 1 2", "a vertex (v) needs 3 coordinates (x y z, then optionally w or r g b), got 2"),
    ("v 1 2 3 4 5", "a vertex (v) needs 3 coordinates (x y z, then optionally w or r g b), got 5"),
    ("v 1 x 2", "a vertex (v) needs 3 coordinates (x y z, then optionally w or r g b), got a value that is not a "
                "number"),
    ("vn 0 0", "a normal (vn) needs 3 numbers, got 2"),
    ("vn 0 x 1", "a normal (vn) needs 3 numbers, got a value that is not a number"),
])
def test_an_obj_line_of_the_wrong_count_is_refused_with_what_it_has(tmp_path, line, words):
    """A mesh file's vertex or normal line of the wrong count of numbers, or not numbers, is refused naming the
    file, its line and what the line has."""
    (tmp_path / "m.obj").write_text(f"v 0 0 0\nv 1 0 0\nv 0 1 0\n{line}\nf 1 2 3\n")
    text = BASE.replace('mesh = "sphere"', 'mesh = "m.obj"')
    assert _message(text, tmp_path) == f"scene.toml:21: objects[0].mesh: mesh {tmp_path / 'm.obj'}:4: {words}"


_TEXTURE = '\n[[textures]]\nname = "t"\n'
_RAW_OBJECT = BASE.replace('mesh = "sphere"', 'vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]')
_CAMERA_EYE = 'eye = [0, 0, 3]\ntarget = [0, 0, 0]\n'


def _object_key(text: str) -> str:
    return BASE.replace('material = "m"', f'material = "m"\n{text}')


def _view(rows: str) -> str:
    return BASE.replace(_CAMERA_EYE, f"view_from_world = {rows}\n")


@pytest.mark.parametrize("text, message", [
    (BASE + _TEXTURE + 'procedural = "checker"\n' + _TEXTURE + 'procedural = "checker"\n',
     "scene.toml:29: textures[1].name: texture 't' is defined twice"),
    (BASE + _TEXTURE, "scene.toml:24: textures[0]: a texture needs `file` (a PNG), `procedural` (one of checker) or "
                      "`texels` (an array)"),
    (BASE + _TEXTURE + 'texels = [[[0, 0, 0], [1, 1]]]\n',
     "scene.toml:26: textures[0].texels: must be an (H, W, 3) or (H, W, 4) array of numbers"),
    (BASE + _TEXTURE + 'texels = [[0, 0, 0], [1, 1, 1]]\n',
     "scene.toml:26: textures[0].texels: must be an (H, W, 3) or (H, W, 4) array, not of shape (2, 3)"),
    (BASE + _TEXTURE + 'texels = [[["a", "b", "c"]]]\n',
     "scene.toml:26: textures[0].texels: must be an array of numbers, not of <U1"),
    (BASE + _TEXTURE + 'texels = [[[0, 256, 0]]]\n',
     "scene.toml:26: textures[0].texels: integer texels are from 0 to 255"),
    (BASE + _TEXTURE + 'texels = [[[0, -1, 0]]]\n',
     "scene.toml:26: textures[0].texels: integer texels are from 0 to 255"),
    (BASE + _TEXTURE + 'texels = [[[0, 1.5, 0]]]\n',
     "scene.toml:26: textures[0].texels: float texels are from 0 to 1 (integers: 0 to 255)"),
    (_RAW_OBJECT.replace('material = "m"', 'material = "m"\nnormals = [[0, 0, 1], [0, 0, 1]]'),
     "scene.toml:23: objects[0].normals: 2 normals for 3 vertices"),
    (_object_key("transform = [{matrix = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]}]"),
     "scene.toml:23: objects[0].transform[0].matrix: must be 4 rows of 4 numbers"),
    (_object_key("transform = [{matrix = [[0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}]"),
     "scene.toml:23: objects[0].transform[0].matrix: the upper 3x3 is singular (normals cannot be transformed)"),
    (_object_key("transform = 3"), "scene.toml:23: objects[0].transform: must be an array, not an integer"),
    (_view("[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, -3]]"),
     "scene.toml:7: camera.view_from_world: must be 4 rows of 4 numbers"),
    (_view("[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, -3], [0, 0, 1, 1]]"),
     "scene.toml:7: camera.view_from_world: must be an affine map: its last row 0 0 0 1"),
    (_view("[[0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, -3], [0, 0, 0, 1]]"),
     "scene.toml:7: camera.view_from_world: the upper 3x3 is singular (the eye's position cannot be found)"),
    (_view("[[1, 0, 0, inf], [0, 1, 0, 0], [0, 0, 1, -3], [0, 0, 0, 1]]"),
     "scene.toml:7: camera.view_from_world[0][3]: must be finite, got inf"),
    (BASE.replace("[output]\nwidth = 64\nheight = 48\n", ""), "scene.toml: output: required table [output] is missing"),
    (BASE[:BASE.index("[camera]")] + BASE[BASE.index("[[lights]]"):],
     "scene.toml: camera: required table [camera] is missing"),
    (BASE.replace("[output]\nwidth = 64\nheight = 48\n", "output = 3\n"),
     "scene.toml:1: output: must be a table, not an integer"),
    (BASE.replace('mesh = "sphere"', 'mesh = "a\\u0000b.obj"'), "scene.toml:21: objects[0].mesh: a path cannot hold a "
                                                                 "NUL byte"),
], ids=lambda value: value[:40] if isinstance(value, str) and not value.startswith("[") else None)
def test_every_structural_refusal_of_the_loader_whole(text, message):
    """The refusals a one-key edit of the record (test_scene_refusals.py) cannot reach: a second entry, a
    table missing or given as a value, arrays of the wrong shape, kind or range in texels, normals, matrices
    and view matrices, a path no file system can hold."""
    assert _message(text) == message


@pytest.mark.parametrize("overrides, message", [
    ({"output.width.x": 3}, "command line: output.width.x: this key holds a value, not a table"),
    ({"camera.eye.0.x": 1}, "command line: camera.eye.0.x: this key holds a value, not a table"),
    ({"output..width": 3}, "command line: --set output..width: not a key path"),
    ({"": 3}, "command line: --set : not a key path"),
    ({3: 3}, "command line: an override's key is a dotted key path string, not an integer"),
])
def test_an_override_of_a_path_that_cannot_be_set_is_refused_whole(overrides, message):
    with pytest.raises(InputError) as info:
        parse_scene(textwrap.dedent(BASE), "scene.toml", overrides=overrides)
    assert str(info.value) == message
