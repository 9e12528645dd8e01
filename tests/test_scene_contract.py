"""The scene format's documented contract, generated from docs/scene-format.md's key table (tier: unit).

The table is parsed; every row's default is what the loader gives when the key is left out, every range's
boundary is accepted exactly at its limit and refused one step beyond, every listed choice is accepted and a
wrong one refused. A row added to the table without a way to check it here fails the test, so the document
and the loader cannot drift apart unseen.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from runseed import fresh_seeds

from renderer.errors import InputError
from renderer.scene import parse_scene

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "scene-format.md"


@dataclass(frozen=True)
class Row:
    section: str  # "output", "camera", "render", "lights", "materials", "shaders", "objects"
    key: str
    takes: str
    default: str
    required: bool


def doc_rows() -> list[Row]:
    text = DOC.read_text()
    table = text[text.index("| key | takes | default |"):].split("\n\n", 1)[0].splitlines()[2:]
    rows, section = [], None
    for line in table:
        key_cell, takes, default = (c.strip() for c in line.strip().strip("|").split("|"))
        header = re.fullmatch(r"\**`\[+(\w+)\]+`\**.*", key_cell)
        if header:
            section = header.group(1)
            continue
        for key in re.findall(r"`(\w+)`", key_cell):
            rows.append(Row(section, key, takes, default, key_cell.startswith("**")))
    return rows


ROWS = doc_rows()

BASE = {
    "output": {"width": 64, "height": 48},
    "camera": {"projection": "perspective", "eye": [0, 0, 3], "target": [0, 0, 0], "fov_y": 45, "near": 0.1,
               "far": 10},
    "lights": [{"type": "point", "position": [1, 1, 1]}],
    "materials": [{"name": "m"}],
    "objects": [{"mesh": "sphere", "material": "m"}],
}


def toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {toml_value(v)}" for k, v in value.items()) + "}"
    return repr(value)


def scene_text(data: dict) -> str:
    out = []
    for section, body in data.items():
        for table in body if isinstance(body, list) else [body]:
            out.append(f"[[{section}]]" if isinstance(body, list) else f"[{section}]")
            out.extend(f"{k} = {toml_value(v)}" for k, v in table.items())
    return "\n".join(out) + "\n"


def scene_data(changes: dict | None = None, base: dict | None = None) -> dict:
    """The base scene's tables with `changes` ({(section, key): value}, None leaves the key out) applied."""
    data = {s: [dict(t) for t in b] if isinstance(b, list) else dict(b) for s, b in (base or BASE).items()}
    if any(section == "textures" for section, _ in changes or {}) and "textures" not in data:
        data["textures"] = [{"name": "t", "procedural": "checker"}]  # a texture's keys: one the material uses
        data["materials"][0]["diffuse_map"] = "t"
    for (section, key), value in (changes or {}).items():
        table = data.setdefault(section, [{}] if section in ("lights", "textures", "materials", "objects") else {})
        target = table[0] if isinstance(table, list) else table
        if value is None:
            target.pop(key, None)
        else:
            target[key] = value
    return data


def load(changes: dict | None = None, base: dict | None = None):
    return parse_scene(scene_text(scene_data(changes, base)), "scene.toml")


def literal(cell: str):
    """The value of a default cell's first literal (`[0, 0, 0, 1]`, `"rgba8"`, `triangle_list`, 32), else None."""
    match = re.match(r"`([^`]+)`", cell) or re.fullmatch(r"(-?[\d.]+)", cell)
    if not match:
        return None
    text = match.group(1)
    if re.fullmatch(r"[a-z_]+", text) and text not in ("true", "false"):
        return text  # a bare choice name (`triangle_list`)
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return None


def _checker_run(texels) -> int:
    """The width in texels of a checker's first square (where its first row first changes color)."""
    row = texels[0, :, :3].astype(int)
    changes = np.flatnonzero((row != row[0]).any(axis=1))
    return int(changes[0]) if len(changes) else texels.shape[1]


def _checker_squares(texels) -> int:
    return texels.shape[1] // _checker_run(texels)


def _checker_colors(texels) -> list:
    """The checker's two colors, 0-1: its top-left square's and the next square's along the first row."""
    return [(texels[0, 0, :3] / 255).tolist(), (texels[0, _checker_run(texels), :3] / 255).tolist()]


# (section, key) -> what the loaded scene holds for it.
READ = {
    ("output", "background"): lambda s: s.output.background,
    ("output", "samples"): lambda s: s.output.samples,
    ("output", "format"): lambda s: s.output.format,
    ("camera", "up"): lambda s: s.camera.up,
    ("render", "precision"): lambda s: s.render.precision,
    ("render", "cull"): lambda s: s.render.cull,
    ("render", "depth_test"): lambda s: s.render.depth_test,
    ("render", "reversed_z"): lambda s: s.render.reversed_z,
    ("render", "camera_relative"): lambda s: s.render.camera_relative,
    ("render", "interpolation"): lambda s: s.render.interpolation,
    ("lights", "color"): lambda s: s.lights[0].color,
    ("lights", "intensity"): lambda s: s.lights[0].intensity,
    ("lights", "attenuation"): lambda s: s.lights[0].attenuation,
    ("textures", "size"): lambda s: list(s.materials[0].diffuse_map.texels.shape[1::-1]),
    ("textures", "squares"): lambda s: _checker_squares(s.materials[0].diffuse_map.texels),
    ("textures", "colors"): lambda s: _checker_colors(s.materials[0].diffuse_map.texels),
    ("textures", "filter"): lambda s: s.materials[0].diffuse_map.filter,
    ("textures", "wrap"): lambda s: s.materials[0].diffuse_map.wrap,
    ("textures", "srgb"): lambda s: s.materials[0].diffuse_map.srgb,
    ("textures", "mipmaps"): lambda s: s.materials[0].diffuse_map.mipmaps,
    ("materials", "ambient"): lambda s: s.materials[0].ambient,
    ("materials", "diffuse"): lambda s: s.materials[0].diffuse,
    ("materials", "specular"): lambda s: s.materials[0].specular,
    ("materials", "shininess"): lambda s: s.materials[0].shininess,
    ("materials", "opacity"): lambda s: s.materials[0].opacity,
    ("materials", "blend"): lambda s: s.materials[0].blend,
    ("shaders", "defines"): lambda s: dict(s.defines),
    ("shaders", "include"): lambda s: list(s.include_dirs),
    ("objects", "topology"): lambda s: s.objects[0].mesh.topology,
    ("objects", "shading"): lambda s: s.objects[0].shading,
}
DEFAULTS = [r for r in ROWS if not r.required and literal(r.default) is not None]


def test_the_table_is_read_whole():
    sections = {r.section for r in ROWS}
    assert sections == {"output", "camera", "render", "lights", "textures", "materials", "shaders", "objects"}
    assert {("output", "width"), ("camera", "fov_y"), ("materials", "shininess"), ("objects", "transform")} <= {
        (r.section, r.key) for r in ROWS}
    assert all((r.section, r.key) in READ for r in DEFAULTS), [r for r in DEFAULTS if (r.section, r.key) not in READ]


@pytest.mark.parametrize("row", DEFAULTS, ids=[f"{r.section}.{r.key}" for r in DEFAULTS])
def test_a_key_left_out_takes_its_documented_default(row):
    base = BASE
    if row.section == "objects" and row.key == "topology":
        base = {**BASE, "objects": [{"vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "material": "m"}]}
    scene = load({(row.section, row.key): None}, base)
    value = READ[(row.section, row.key)](scene)
    expected = literal(row.default)
    if isinstance(expected, list) and expected and isinstance(expected[0], int | float):
        np.testing.assert_array_equal(np.asarray(value, float), np.asarray(expected, float))
    else:
        assert value == expected


def test_the_defaults_the_table_says_in_words():
    scene = load({("objects", "name"): "kept"})
    assert scene.objects[0].name == "kept"
    two = load({("objects", "mesh"): "cube"})
    assert two.objects[0].name == "object0"
    plain = load({("objects", "material"): None})
    grey = plain.objects[0].material
    assert grey.ambient == (0.1, 0.1, 0.1) and grey.diffuse == (0.8, 0.8, 0.8) and grey.specular == (0, 0, 0)
    np.testing.assert_array_equal(plain.objects[0].world_from_object, np.eye(4))
    assert plain.objects[0].shader is None
    screen = parse_scene("[output]\nwidth = 4\nheight = 4\n[camera]\nprojection = 'screen'\n[[objects]]\n"
                         "vertices = [[0, 0, 0.5], [4, 0, 0.5], [0, 4, 0.5]]\n", "scene.toml")
    assert screen.objects[0].shading == "unlit" and screen.lights == ()


# ---- ranges, from the "takes" column: accepted at the limit, refused one step beyond -----------------------

def bound_cases():
    """(id, changes, accepted) for every documented bound of the table."""
    cases = []
    for row in ROWS:
        where = (row.section, row.key)
        span = re.match(r"integer (\d+)\.\.(\d+)", row.takes)
        if span:
            lo, hi = int(span.group(1)), int(span.group(2))
            cases += [(f"{row.key}={lo}", {where: lo}, True), (f"{row.key}={hi}", {where: hi}, True),
                      (f"{row.key}={lo - 1}", {where: lo - 1}, False), (f"{row.key}={hi + 1}", {where: hi + 1}, False)]
        if re.search(r"(^|, )>= 0", row.takes):
            value = [0, 0, 0] if row.takes.startswith("rgb") else 0
            below = [0, -1e-6, 0] if row.takes.startswith("rgb") else -1e-6
            cases += [(f"{row.section}.{row.key}=0", {where: value}, True),
                      (f"{row.section}.{row.key}<0", {where: below}, False)]
        if row.takes.startswith("0 to 1"):
            cases += [(f"{row.key}=0", {where: 0.0}, True), (f"{row.key}=1", {where: 1.0}, True),
                      (f"{row.key}<0", {where: -1e-6}, False), (f"{row.key}>1", {where: 1 + 1e-6}, False)]
        if "0 < fov_y < 180" in row.takes:
            cases += [("fov_y=0", {where: 0}, False), ("fov_y=180", {where: 180}, False),
                      ("fov_y=tiny", {where: 1e-3}, True), ("fov_y=179.999", {where: 179.999}, True)]
        if row.key == "samples":
            assert row.takes.startswith("1 or 4")
            cases += [(f"samples={n}", {where: n}, n in (1, 4)) for n in (0, 1, 2, 3, 4, 8)]
    near, far = ("camera", "near"), ("camera", "far")
    cases += [("far=near", {near: 1.0, far: 1.0}, False), ("far>near", {near: 1.0, far: 1.0 + 1e-6}, True),
              ("perspective near=0", {near: 0}, False)]
    ortho = {("camera", "projection"): "orthographic", ("camera", "fov_y"): None, ("camera", "left"): -1,
             ("camera", "right"): 1, ("camera", "bottom"): -1, ("camera", "top"): 1}
    cases += [("ortho", ortho, True), ("ortho near=0", {**ortho, near: 0, far: 1}, True),
              ("right=left", {**ortho, ("camera", "right"): -1}, False),
              ("top=bottom", {**ortho, ("camera", "top"): -1}, False)]
    cases += [("direction=0", {("lights", "type"): "directional", ("lights", "position"): None,
                               ("lights", "direction"): [0, 0, 0]}, False)]
    return cases


BOUNDS = bound_cases()


@pytest.mark.parametrize("changes, accepted", [c[1:] for c in BOUNDS], ids=[c[0] for c in BOUNDS])
def test_every_documented_bound_holds_exactly_at_its_limit(changes, accepted):
    text = scene_text(scene_data(changes))
    changes = {k: v for k, v in changes.items() if v is not None}
    if accepted:
        scene = parse_scene(text, "scene.toml")
        for (section, key), value in changes.items():
            holder = {"output": scene.output, "camera": scene.camera, "lights": scene.lights[0],
                      "materials": scene.materials[0]}[section]
            got = getattr(holder, key)
            assert (np.asarray(got, float) == np.asarray(value, float)).all() if not isinstance(value, str) \
                else got == value
    else:
        with pytest.raises(InputError) as info:
            parse_scene(text, "scene.toml")
        section = next(iter(changes))[0]
        assert re.match(rf"{section}(\[0\])?\.", info.value.key), info.value


def test_at_most_sixteen_lights():
    light = {"type": "point", "position": [1, 1, 1]}
    data = {**BASE, "lights": [light] * 16}
    assert len(parse_scene(scene_text(data), "scene.toml").lights) == 16
    with pytest.raises(InputError) as info:
        parse_scene(scene_text({**BASE, "lights": [light] * 17}), "scene.toml")
    assert info.value.key == "lights[16]" and "at most 16" in info.value.message


# ---- choices: every listed one accepted, a wrong one refused with the list ---------------------------------

CHOICE_KEYS = {("output", "format"), ("render", "precision"), ("render", "cull"), ("lights", "attenuation"),
               ("textures", "filter"), ("textures", "wrap"), ("objects", "shading"), ("objects", "topology"),
               ("materials", "blend")}


def choice_cases():
    cases = []
    for row in ROWS:
        if (row.section, row.key) not in CHOICE_KEYS:
            continue
        names = re.findall(r'`"?([a-z_0-9]+)"?`', row.takes.removeprefix("with `vertices`:"))
        assert len(names) >= 2, row
        cases += [(row, name) for name in names]
    return cases


CHOICES = choice_cases()


@pytest.mark.parametrize("row, name", CHOICES, ids=[f"{r.section}.{r.key}={n}" for r, n in CHOICES])
def test_every_listed_choice_is_accepted(row, name):
    changes = {(row.section, row.key): name}
    if row.key == "topology":
        changes = {("objects", "vertices"): [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0, 2, 0], [1, 2, 0]],
                   ("objects", "mesh"): None, ("objects", "topology"): name,
                   ("objects", "normals"): [[0, 0, 1]] * 6}
    scene = load(changes)
    assert READ[(row.section, row.key)](scene) == name


@pytest.mark.parametrize("where", sorted(CHOICE_KEYS), ids=lambda w: f"{w[0]}.{w[1]}")
def test_a_choice_not_listed_is_refused_with_the_list(where):
    changes = {where: "quads"}
    if where == ("objects", "topology"):
        changes.update({("objects", "mesh"): None, ("objects", "vertices"): [[0, 0, 0], [1, 0, 0], [0, 1, 0]]})
    with pytest.raises(InputError) as info:
        load(changes)
    listed = ("lights", "textures", "materials", "objects")
    assert info.value.key == f"{where[0]}[0].{where[1]}" if where[0] in listed else \
        info.value.key == f"{where[0]}.{where[1]}"
    assert "not one of" in info.value.message


def test_built_in_mesh_parameters_take_their_documented_defaults():
    # "sphere (radius 1, subdivisions 32: rings pole to pole, twice as many segments)", "cube (size 2)", ...
    sphere = load().objects[0].mesh
    radii = np.linalg.norm(np.asarray(sphere.positions, float), axis=1)
    assert np.allclose(radii, 1.0, atol=1e-6)
    # 32 rings pole to pole and 64 segments: the quads less the poles' degenerate halves.
    assert sphere.triangle_count == 2 * 32 * 64 - 2 * 64
    rings = load({("objects", "subdivisions"): 5}).objects[0].mesh
    assert rings.triangle_count == 2 * 5 * 10 - 2 * 10
    heights = np.unique(np.round(np.asarray(rings.positions, float)[:, 1], 9))
    assert len(heights) == 5 + 1  # a ring of vertices at each of the 6 heights, poles included
    cube = load({("objects", "mesh"): "cube"}).objects[0].mesh
    assert np.allclose(np.abs(np.asarray(cube.positions, float)).max(axis=0), 1.0)  # size 2: -1..1
    plane = load({("objects", "mesh"): "plane"}).objects[0].mesh
    p = np.asarray(plane.positions, float)
    assert np.allclose(p[:, 1], 0) and np.allclose(np.abs(p[:, [0, 2]]).max(axis=0), 1.0)
    torus = load({("objects", "mesh"): "torus"}).objects[0].mesh
    t = np.asarray(torus.positions, float)
    ring = np.hypot(t[:, 0], t[:, 2])
    assert math.isclose(ring.max(), 1.25, abs_tol=1e-6) and math.isclose(ring.min(), 0.75, abs_tol=1e-6)
    teapot = load({("objects", "mesh"): "teapot"}).objects[0].mesh
    height = np.ptp(np.asarray(teapot.positions, float)[:, 1])
    assert math.isclose(height, 1.0, rel_tol=1e-6)


# ---- topologies: the vertices of each triangle in Vulkan's order (the spec's "Triangle Strips" and "Triangle
# Fans", provoking vertex first), which the reference and the edge masks take from one function -------------

@pytest.mark.parametrize("count", range(0, 9))
def test_each_topology_assembles_its_triangles_in_vulkans_order(count):
    from renderer.scene.geometry import triangle_vertex_indices

    by_hand = {
        "triangle_list": [[3 * t, 3 * t + 1, 3 * t + 2] for t in range(count // 3)],
        "triangle_strip": [[i, i + 1, i + 2] if i % 2 == 0 else [i, i + 2, i + 1] for i in range(count - 2)],
        "triangle_fan": [[i + 1, i + 2, 0] for i in range(count - 2)],
    }
    for topology, expected in by_hand.items():
        got = triangle_vertex_indices(topology, count)
        assert got.reshape(-1, 3).tolist() == expected, topology
    for topology in ("line_list", "line_strip", "point_list"):
        with pytest.raises(ValueError, match=f"{topology} has no triangles"):
            triangle_vertex_indices(topology, count)


@pytest.mark.parametrize("topology", ["triangle_strip", "triangle_fan"])
def test_every_triangle_of_a_strip_and_a_fan_faces_the_same_way(backend, topology):
    # Counter-clockwise as seen with back faces culled: every triangle of a well-formed strip or fan is drawn
    # (a strip's odd triangles reversed would face away and vanish). Screen y points down.
    strip = [[2, 2, 0.5], [2, 14, 0.5], [10, 2, 0.5], [10, 14, 0.5], [18, 2, 0.5], [18, 14, 0.5]]
    fan = [[10, 8, 0.5], [18, 8, 0.5], [10, 1, 0.5], [2, 8, 0.5], [10, 15, 0.5], [18, 8, 0.5]]
    text = ("[output]\nwidth = 20\nheight = 16\n[camera]\nprojection = 'screen'\n[render]\ncull = 'back'\n"
            f"[[objects]]\ntopology = '{topology}'\nvertices = {strip if topology == 'triangle_strip' else fan}\n"
            f"colors = {[[1, 1, 1]] * 6}\n")
    image = backend(text)
    inside = ([(4, 4), (4, 12), (13, 4), (16, 12)] if topology == "triangle_strip"
              else [(14, 6), (6, 6), (6, 10), (14, 10)])  # one pixel inside each of the four triangles
    for x, y in inside:
        assert tuple(image[y, x]) == (255, 255, 255, 255), (x, y, tuple(image[y, x]))
    assert tuple(image[0, 19]) == (0, 0, 0, 255)  # outside every triangle: the background
    flipped = text.replace("cull = 'back'", "cull = 'front'")
    assert (backend(flipped)[..., :3] == 0).all()  # every triangle faces the camera: culling fronts leaves none


def test_every_listed_precision_is_one_the_renderer_implements():
    """The table's precisions are all implemented (shaders/precision.glsl): the accuracy ladder sweeps
    IMPLEMENTED_PRECISIONS, so a name missing there would drop that precision from it unseen."""
    from renderer.scene.model import IMPLEMENTED_PRECISIONS

    listed = [name for row, name in CHOICES if (row.section, row.key) == ("render", "precision")]
    assert sorted(listed) == sorted(IMPLEMENTED_PRECISIONS) == ["fp16", "fp32", "fp64"]


# ---- misspelt keys: hinted with the key of the table they most likely misspell (docs/cli.md) ---------------

BUILDER_CALLS = {"output": "output", "camera": "camera", "render": "settings", "shaders": "shaders",
                 "lights": "light", "materials": "material", "textures": "texture", "objects": "object"}


def _swapped(key: str, rng) -> str:
    """`key` with two different neighbouring letters swapped, at a random place."""
    places = [i for i in range(len(key) - 1) if key[i] != key[i + 1]]
    i = places[rng.integers(len(places))]
    return key[:i] + key[i + 1] + key[i] + key[i + 2:]


@pytest.mark.parametrize("front", ["toml", "builder"])
@pytest.mark.parametrize("seed", fresh_seeds("misspelt_key_hint", 2, 0, 2**31))
def test_a_misspelt_key_beside_every_other_key_is_hinted_as_the_one_left(front, seed):
    """docs/cli.md: a key a table does not have is refused first, with the known key it most likely misspells.
    Here every other key of the table is given too, so the one key left is the only one it can mean, and the
    hint names it (in a file and from Python alike), whatever the values (unknown keys are refused first)."""
    import renderer

    rng = np.random.default_rng(seed)
    for section, call in BUILDER_CALLS.items():
        keys = [r.key for r in ROWS if r.section == section]
        meant = keys[rng.integers(len(keys))]
        typo = _swapped(meant, rng)
        assert typo not in keys
        given = {k: 0 for k in keys if k != meant} | {typo: 0}
        with pytest.raises(InputError) as info:
            if front == "toml":
                load({(section, k): v for k, v in given.items()} | {(section, meant): None})
            else:
                getattr(renderer.SceneBuilder(), call)(**given)
        assert info.value.message == f"unknown key (did you mean '{meant}'?)", (section, typo)
        assert info.value.key.endswith(f".{typo}"), info.value.key


@pytest.mark.parametrize("seed", fresh_seeds("edit_distance_edits", 3, 0, 2**31))
def test_each_documented_edit_is_one_edit(seed):
    """docs/cli.md: the hint is the known key of the fewest edits, an edit being a letter added, dropped,
    changed, or two neighbours swapped: each kind is one edit, two far apart are two, and a key is 0 from
    itself; the count is the same either way round."""
    from renderer.scene.load import edit_distance

    rng = np.random.default_rng(seed)
    keys = sorted({r.key for r in ROWS if len(r.key) >= 4})
    letters = "abcdefghijklmnopqrstuvwxyz_"

    def edit(word, i):
        kind = rng.integers(4)
        if kind == 0:
            return word[:i] + letters[rng.integers(len(letters))] + word[i:]
        if kind == 1:
            return word[:i] + word[i + 1:]
        if kind == 2:
            return word[:i] + letters[(letters.index(word[i]) + 1 + rng.integers(len(letters) - 1)) % len(letters)] \
                + word[i + 1:]
        return word[:i] + word[i + 1] + word[i] + word[i + 2:] if word[i] != word[i + 1] else word[:i] + word[i + 1:]

    for key in keys:
        assert edit_distance(key, key) == 0
        once = edit(key, int(rng.integers(len(key) - 1)))
        assert edit_distance(once, key) == edit_distance(key, once) == 1, (key, once)
        if len(key) >= 8:
            twice = edit(edit(key, len(key) - 2), 0)  # the second edit well before the first
            assert edit_distance(twice, key) == 2, (key, twice)


@pytest.mark.parametrize("cwd", ["elsewhere", "scene folder's parent", "scene folder"])
def test_every_path_in_a_scene_is_relative_to_the_scene_whatever_the_working_directory(tmp_path, monkeypatch,
                                                                                        cwd):
    """scene-format.md: a mesh file, a texture's file, vertex, fragment and twin are "relative to the scene",
    and so is `[shaders] include`; `-I` (the command line's) is relative to where the command runs. Each
    path kind is given, the scene loaded from another working directory (and from its own), and every path
    the loaded scene holds checked to be the one beside the scene file."""
    from renderer.output import encode_png
    from renderer.scene import load_scene

    folder = tmp_path / "project" / "scenes"
    for sub in ("meshes", "shaders", "lib", "tex"):
        (folder / sub).mkdir(parents=True)
    (folder / "meshes" / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
    (folder / "shaders" / "m.vert").write_text('#include "lighting.glsl"\nvoid main() { gl_Position = '
                                              "vec4(position, 1.0); }\n")
    (folder / "shaders" / "m.frag").write_text('#include "here.glsl"\nvoid main() { out_color = vec4(c()); }\n')
    (folder / "shaders" / "m_twin.py").write_text("")
    (folder / "lib" / "here.glsl").write_text("vec4 c() { return vec4(1.0); }\n")
    (folder / "tex" / "t.png").write_bytes(encode_png(np.full((2, 2, 4), 255, np.uint8)))
    text = ('[output]\nwidth = 4\nheight = 4\n[camera]\nprojection = "screen"\n[shaders]\ninclude = ["lib"]\n'
            '[[textures]]\nname = "t"\nfile = "tex/t.png"\n'
            '[[materials]]\nname = "m"\ndiffuse_map = "t"\n'
            '[[objects]]\nmesh = "meshes/tri.obj"\nmaterial = "m"\n'
            '[[objects]]\nmesh = "meshes/tri.obj"\nvertex = "shaders/m.vert"\nfragment = "shaders/m.frag"\n'
            'twin = "shaders/m_twin.py"\n')
    (folder / "s.toml").write_text(text)
    run_in = {"elsewhere": tmp_path / "elsewhere", "scene folder's parent": folder.parent, "scene folder": folder}[cwd]
    run_in.mkdir(exist_ok=True)
    (run_in / "given").mkdir(exist_ok=True)
    monkeypatch.chdir(run_in)
    scene = load_scene(Path("..", *folder.relative_to(tmp_path).parts, "s.toml") if cwd == "elsewhere" else
                       folder.relative_to(run_in) / "s.toml" if cwd != "scene folder" else Path("s.toml"),
                       include_dirs=["given"])  # a -I folder, relative to the working directory
    here = folder.resolve()
    textured, shaded = scene.objects
    held = {"include": scene.include_dirs[0], "-I": scene.include_dirs[1], "mesh": textured.mesh.source,
            "texture": textured.material.diffuse_map.source, "vertex": shaded.shader.vertex,
            "fragment": shaded.shader.fragment, "twin": shaded.shader.twin}
    assert held == {"include": here / "lib", "-I": (run_in / "given").resolve(), "mesh": here / "meshes" / "tri.obj",
                    "texture": here / "tex" / "t.png", "vertex": here / "shaders" / "m.vert",
                    "fragment": here / "shaders" / "m.frag", "twin": here / "shaders" / "m_twin.py"}
