"""docs/scene-format.md, claim by claim, where the key-table contract (tests/test_scene_contract.py) does not
reach: what the keys do to the loaded scene and the image, with values taken from the document and inputs
chosen so that each claim is decisive (several objects, non-square images and textures, both sides of every
edge, a transform whose steps do not commute).

Load-only tests are tier `unit`; the few renders (screen-space, 16x12) are tier `analytic` and run on both
executors through the `backend` fixture.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from renderer.errors import InputError
from renderer.scene import geometry, meshes, parse_scene

unit = pytest.mark.unit
analytic = pytest.mark.analytic

HEAD = ("[output]\nwidth = 16\nheight = 12\n[camera]\nprojection = 'perspective'\neye = [0, 0, 5]\n"
        "target = [0, 0, 0]\nfov_y = 40\nnear = 0.5\nfar = 20\n")


def load(objects: str, head: str = HEAD, **kwargs):
    return parse_scene(head + objects, "scene.toml", **kwargs)


def refused(text: str, **kwargs) -> InputError:
    with pytest.raises(InputError) as info:
        parse_scene(text, "scene.toml", **kwargs)
    return info.value


def world(obj, points) -> np.ndarray:
    p = np.asarray(points, np.float64)
    return p @ obj.world_from_object[:3, :3].T + obj.world_from_object[:3, 3]


def ndc(scene, points) -> np.ndarray:
    p = np.concatenate([np.asarray(points, np.float64), np.ones((len(points), 1))], axis=1)
    clip = p @ scene.clip_from_world().T
    return clip[:, :3] / clip[:, 3:]


# ---- transforms ------------------------------------------------------------------------------------------


@unit
def test_transform_steps_apply_in_list_order_the_first_first():
    """"`transform`: steps applied in list order (the first acts first on the vertices)": scale 2 then
    translate 3 takes x = 1 to 5; translate then scale takes it to 8."""
    scene = load("[[objects]]\nmesh = 'cube'\ntransform = [{scale = 2}, {translate = [3, 0, 0]}]\n"
                 "[[objects]]\nmesh = 'cube'\ntransform = [{translate = [3, 0, 0]}, {scale = 2}]\n")
    first, second = scene.objects
    np.testing.assert_allclose(world(first, [[1, 0, 0]]), [[5, 0, 0]])
    np.testing.assert_allclose(world(second, [[1, 0, 0]]), [[8, 0, 0]])


@unit
def test_rotate_then_translate_in_list_order():
    """"steps applied in list order (the first acts first on the vertices)": rotating +90 degrees about z
    first and translating along x second takes (1, 0, 0) to (3, 1, 0); the other order to (0, 4, 0)."""
    scene = load("[[objects]]\nmesh = 'cube'\ntransform = [{rotate = {axis = [0, 0, 1], degrees = 90}}, "
                 "{translate = [3, 0, 0]}]\n"
                 "[[objects]]\nmesh = 'cube'\ntransform = [{translate = [3, 0, 0]}, "
                 "{rotate = {axis = [0, 0, 1], degrees = 90}}]\n")
    first, second = scene.objects
    np.testing.assert_allclose(world(first, [[1, 0, 0]]), [[3, 1, 0]], atol=1e-12)
    np.testing.assert_allclose(world(second, [[1, 0, 0]]), [[0, 4, 0]], atol=1e-12)


@unit
def test_scale_takes_one_number_for_every_axis_or_three_for_x_y_z():
    """"`{scale = s}` or `{scale = [x, y, z]}`": a number scales every axis alike, an array each axis by its
    own component, in x, y, z order."""
    scene = load("[[objects]]\nmesh = 'cube'\ntransform = [{scale = 3}]\n"
                 "[[objects]]\nmesh = 'cube'\ntransform = [{scale = [2, 3, 4]}]\n")
    uniform, per_axis = scene.objects
    np.testing.assert_allclose(world(uniform, [[1, 1, 1]]), [[3, 3, 3]])
    np.testing.assert_allclose(world(per_axis, [[1, 1, 1], [1, 0, 0], [0, 1, 0], [0, 0, 1]]),
                               [[2, 3, 4], [2, 0, 0], [0, 3, 0], [0, 0, 4]])


@unit
def test_rotate_array_form_is_the_table_form_and_right_handed():
    """"`{rotate = {axis = [x, y, z], degrees = d}}` (or `{rotate = [[x, y, z], d]}`)": both forms give one
    rotation, about the axis by d degrees, right-handed (+90 about z takes x to y, about x takes y to z)."""
    scene = load("[[objects]]\nmesh = 'cube'\ntransform = [{rotate = {axis = [1, 2, 2], degrees = 37}}]\n"
                 "[[objects]]\nmesh = 'cube'\ntransform = [{rotate = [[1, 2, 2], 37]}]\n"
                 "[[objects]]\nmesh = 'cube'\ntransform = [{rotate = [[0, 0, 1], 90]}]\n"
                 "[[objects]]\nmesh = 'cube'\ntransform = [{rotate = {axis = [2, 0, 0], degrees = 90}}]\n")
    table, array, about_z, about_x = scene.objects
    np.testing.assert_array_equal(table.world_from_object, array.world_from_object)
    axis = np.array([1, 2, 2]) / 3.0
    np.testing.assert_allclose(world(table, [axis]), [axis], atol=1e-12)  # the axis stays put
    # A vector perpendicular to the axis turns by 37 degrees about it (right-handed: towards axis x v).
    v = np.array([2, -1, 0]) / math.sqrt(5)
    expected = v * math.cos(math.radians(37)) + np.cross(axis, v) * math.sin(math.radians(37))
    np.testing.assert_allclose(world(table, [v])[0], expected, atol=1e-12)
    np.testing.assert_allclose(world(about_z, [[1, 0, 0]]), [[0, 1, 0]], atol=1e-12)
    np.testing.assert_allclose(world(about_x, [[0, 1, 0]]), [[0, 0, 1]], atol=1e-12)


@unit
def test_a_matrix_step_is_four_rows_and_composes_in_order():
    """"`{matrix = [[...] x 4]}`": the 4 arrays are the matrix's rows (a translation is the last column), and
    the step takes its place in the list order like any other."""
    m = "[[2, 0, 0, 5], [0, 1, 0, 6], [0, 0, 1, 7], [0, 0, 0, 1]]"
    scene = load(f"[[objects]]\nmesh = 'cube'\ntransform = [{{matrix = {m}}}]\n"
                 f"[[objects]]\nmesh = 'cube'\ntransform = [{{matrix = {m}}}, {{scale = 10}}]\n"
                 f"[[objects]]\nmesh = 'cube'\ntransform = [{{scale = 10}}, {{matrix = {m}}}]\n")
    alone, then_scale, scale_first = scene.objects
    np.testing.assert_array_equal(alone.world_from_object,
                                  [[2, 0, 0, 5], [0, 1, 0, 6], [0, 0, 1, 7], [0, 0, 0, 1]])
    np.testing.assert_allclose(world(alone, [[1, 1, 1]]), [[7, 7, 8]])
    np.testing.assert_allclose(world(then_scale, [[1, 1, 1]]), [[70, 70, 80]])
    np.testing.assert_allclose(world(scale_first, [[1, 1, 1]]), [[25, 16, 17]])


# ---- camera ----------------------------------------------------------------------------------------------


@unit
def test_fov_y_is_the_vertical_field_of_view_of_a_non_square_image():
    """"`fov_y`: degrees": the full vertical angle; on a 16x12 image the horizontal extent follows the
    aspect 16/12. Framebuffer y points down (view up lands on the top row, NDC y = -1)."""
    scene = load("[[objects]]\nmesh = 'cube'\n")
    d = 5.0  # the eye at z = 5 looks at the origin: the plane z = 0 is d away
    half = d * math.tan(math.radians(40 / 2))
    corners = ndc(scene, [[0, half, 0], [half * 16 / 12, 0, 0], [-half * 16 / 12, -half, 0]])
    np.testing.assert_allclose(corners[:, :2], [[0, -1], [1, 0], [-1, 1]], atol=1e-12)


@unit
def test_orthographic_bounds_land_on_the_image_edges():
    """"`left`, `right`, `bottom`, `top`: ... orthographic only": the view box's sides, here asymmetric, land
    on the image's left, right, bottom and top edges; near at depth 0 and far at depth 1."""
    head = ("[output]\nwidth = 16\nheight = 12\n[camera]\nprojection = 'orthographic'\neye = [0, 0, 0]\n"
            "target = [0, 0, -1]\nleft = -1\nright = 3\nbottom = -2\ntop = 0.5\nnear = -1\nfar = 4\n")
    scene = load("[[objects]]\nmesh = 'cube'\n", head)
    got = ndc(scene, [[-1, -2, 1], [3, 0.5, -4]])
    np.testing.assert_allclose(got, [[-1, 1, 0], [1, -1, 1]], atol=1e-12)


@unit
def test_reversed_z_puts_near_at_one_and_far_at_zero():
    """"`reversed_z`: near -> 1, far -> 0"; without it near -> 0, far -> 1."""
    plain = load("[[objects]]\nmesh = 'cube'\n")
    reversed_ = load("[render]\nreversed_z = true\n[[objects]]\nmesh = 'cube'\n")
    at = [[0, 0, 5 - 0.5], [0, 0, 5 - 20]]  # on the near and the far plane
    np.testing.assert_allclose(ndc(plain, at)[:, 2], [0, 1], atol=1e-12)
    np.testing.assert_allclose(ndc(reversed_, at)[:, 2], [1, 0], atol=1e-12)


@unit
def test_near_must_be_positive_for_perspective_only():
    """"`near`, `far`: numbers, `far > near` (`near > 0` for perspective)": an orthographic camera takes a
    negative near, a perspective one refuses it."""
    ortho = HEAD.replace("'perspective'", "'orthographic'").replace("fov_y = 40\n", "left = -1\nright = 1\n"
                                                                   "bottom = -1\ntop = 1\n")
    assert load("[[objects]]\nmesh = 'cube'\n", ortho.replace("near = 0.5", "near = -2")).camera.near == -2
    error = refused(HEAD.replace("near = 0.5", "near = -2") + "[[objects]]\nmesh = 'cube'\n")
    assert error.key == "camera.near"


@unit
def test_camera_keys_of_the_other_projection_are_refused():
    """"`fov_y`: perspective only"; "`left`, `right`, `bottom`, `top`: orthographic only"."""
    error = refused(HEAD.replace("fov_y = 40\n", "fov_y = 40\nleft = -1\n") + "[[objects]]\nmesh = 'cube'\n")
    assert error.key == "camera.left"
    ortho = HEAD.replace("'perspective'", "'orthographic'").replace(
        "fov_y = 40\n", "fov_y = 40\nleft = -1\nright = 1\nbottom = -1\ntop = 1\n")
    assert refused(ortho + "[[objects]]\nmesh = 'cube'\n").key == "camera.fov_y"


# ---- the screen projection --------------------------------------------------------------------------------

SCREEN = "[output]\nwidth = 16\nheight = 12\n{extra}[camera]\nprojection = 'screen'\n{render}"


@unit
@pytest.mark.parametrize("key, value", [("eye", "[0, 0, 1]"), ("near", "0.1"), ("fov_y", "40"),
                                        ("left", "-1")])
def test_the_screen_projection_takes_no_camera_keys(key, value):
    """"The `"screen"` projection ...: no camera keys"."""
    text = SCREEN.format(extra="", render="") + f"{key} = {value}\n[[objects]]\nvertices = " \
        "[[0, 0, 0.5], [4, 0, 0.5], [0, 4, 0.5]]\n"
    assert refused(text).key == f"camera.{key}"


@unit
def test_the_screen_projection_takes_no_transforms_and_only_unlit_shading():
    """"no camera keys, no object transforms, unlit shading only"."""
    base = SCREEN.format(extra="", render="") + "[[objects]]\nvertices = [[0, 0, 0.5], [4, 0, 0.5], [0, 4, 0.5]]\n"
    assert parse_scene(base + "shading = 'unlit'\n", "scene.toml").objects[0].shading == "unlit"
    assert refused(base + "transform = [{translate = [1, 0, 0]}]\n").key == "objects[0].transform"
    for shading in ("phong", "blinn", "gouraud", "flat"):
        assert refused(base + f"shading = '{shading}'\n").key == "objects[0].shading"


@analytic
def test_screen_vertices_are_framebuffer_pixels_from_the_top_left_y_down(backend):
    """"The `"screen"` projection takes vertex x, y as framebuffer pixels (origin top-left, y down)": a
    rectangle from x 2 to 10 and y 1 to 4 on a 16x12 image covers exactly those pixels; `background` fills
    the rest."""
    quad = "[[2, 1, 0.5], [10, 1, 0.5], [10, 4, 0.5], [2, 1, 0.5], [10, 4, 0.5], [2, 4, 0.5]]"
    text = SCREEN.format(extra="background = [0.2, 0.4, 0.6, 1]\n", render="") + \
        f"[[objects]]\nvertices = {quad}\ncolors = {[[1, 1, 1]] * 6}\n"
    image = backend(text)
    assert image.shape[:2] == (12, 16)
    inside = np.zeros((12, 16), bool)
    inside[1:4, 2:10] = True
    assert (image[inside] == [255, 255, 255, 255]).all()
    assert (image[~inside] == [51, 102, 153, 255]).all()


@analytic
@pytest.mark.parametrize("near_first", [True, False])
def test_screen_z_is_depth_the_nearer_wins_in_either_order(backend, near_first):
    """"z as depth in [0, 1]" with "`depth_test`: D32 depth, LESS": of two overlapping objects the one at the
    smaller z shows, whichever is drawn first; "`false`: no depth buffer at all": the later one shows."""
    def square(z):
        return f"[[0, 0, {z}], [16, 0, {z}], [16, 12, {z}], [0, 0, {z}], [16, 12, {z}], [0, 12, {z}]]"

    near = f"[[objects]]\nvertices = {square(0.25)}\ncolors = {[[1, 0, 0]] * 6}\n"
    far = f"[[objects]]\nvertices = {square(0.75)}\ncolors = {[[0, 0, 1]] * 6}\n"
    body = near + far if near_first else far + near
    tested = backend(SCREEN.format(extra="", render="") + body)
    assert (tested[..., :3] == [255, 0, 0]).all()
    untested = backend(SCREEN.format(extra="", render="[render]\ndepth_test = false\n") + body)
    assert (untested[..., :3] == ([0, 0, 255] if near_first else [255, 0, 0])).all()


# ---- built-in meshes -------------------------------------------------------------------------------------

BUILTIN_SUBDIVISIONS = {"sphere": (3, 2048), "torus": (3, 2048), "cube": (1, 1024), "plane": (1, 4096)}


@unit
@pytest.mark.parametrize("name", sorted(BUILTIN_SUBDIVISIONS))
def test_subdivisions_run_over_the_documented_span_exactly(name, monkeypatch):
    """"`subdivisions` runs 3-2048 for the sphere and the torus, 1-1024 for the cube and 1-4096 for the plane
    (and the scene's triangle limit holds)": both ends accepted, one beyond each refused. (The mesh itself is
    not built at the top end: only the validation is under test.)"""
    built = []
    real = meshes.builtin

    def small(kind, params):
        built.append(params["subdivisions"])
        return real(kind, {**params, "subdivisions": BUILTIN_SUBDIVISIONS[kind][0]})

    monkeypatch.setattr(meshes, "builtin", small)
    lo, hi = BUILTIN_SUBDIVISIONS[name]
    for n in (lo, hi):
        load(f"[[objects]]\nmesh = '{name}'\nsubdivisions = {n}\n")
    assert built == [lo, hi]
    for n in (lo - 1, hi + 1):
        error = refused(HEAD + f"[[objects]]\nmesh = '{name}'\nsubdivisions = {n}\n")
        assert error.key == "objects[0].subdivisions", (n, error)


@unit
@pytest.mark.parametrize("name, key", [("sphere", "radius"), ("cube", "size"), ("plane", "size"),
                                       ("torus", "major_radius"), ("torus", "minor_radius"), ("teapot", "size")])
def test_sizes_and_radii_are_above_zero(name, key):
    """"Sizes and radii are > 0": 0 and below refused, a small positive value accepted."""
    for value in (0, -1):
        assert refused(HEAD + f"[[objects]]\nmesh = '{name}'\n{key} = {value}\n").key == f"objects[0].{key}"
    assert len(load(f"[[objects]]\nmesh = '{name}'\n{key} = 0.001\n").objects) == 1


@unit
def test_a_sphere_has_its_radius_and_its_rings_and_twice_as_many_segments():
    """"`sphere` (`radius` 1, `subdivisions` 32: rings pole to pole, twice as many segments)": radius 2.5 and
    6 subdivisions give every vertex at 2.5, 7 latitudes (poles included), 12 segments around y."""
    mesh = load("[[objects]]\nmesh = 'sphere'\nradius = 2.5\nsubdivisions = 6\n").objects[0].mesh
    p = np.asarray(mesh.positions)
    np.testing.assert_allclose(np.linalg.norm(p, axis=1), 2.5, rtol=1e-12)
    assert len(np.unique(np.round(p[:, 1], 9))) == 7
    equator = p[np.abs(p[:, 1]) < 1e-9]
    angles = np.unique(np.round(np.degrees(np.arctan2(equator[:, 0], equator[:, 2])) % 360, 6) % 360)
    np.testing.assert_allclose(angles, np.arange(12) * 30.0, atol=1e-6)
    assert mesh.triangle_count == 2 * 6 * 12 - 2 * 12


@unit
@pytest.mark.parametrize("n", [1, 3])
def test_the_plane_lies_in_xz_at_y_0_facing_plus_y_with_n_by_n_cells(n):
    """"`plane` (`size` 2, `subdivisions` 1; in xz at y = 0, normal +y)": side `size`, centered, every normal
    +y and every triangle wound counter-clockwise seen from +y (its front face), an n x n grid of cells."""
    mesh = load(f"[[objects]]\nmesh = 'plane'\nsize = 3\nsubdivisions = {n}\n").objects[0].mesh
    p = np.asarray(mesh.positions)
    assert (p[:, 1] == 0).all()
    np.testing.assert_allclose(p[:, [0, 2]].min(axis=0), [-1.5, -1.5])
    np.testing.assert_allclose(p[:, [0, 2]].max(axis=0), [1.5, 1.5])
    np.testing.assert_array_equal(mesh.normals, np.tile([0.0, 1.0, 0.0], (len(p), 1)))
    tri = p[np.asarray(mesh.indices).reshape(-1, 3)]
    face = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert (face[:, 1] > 0).all() and np.allclose(face[:, [0, 2]], 0)
    assert mesh.triangle_count == 2 * n * n
    np.testing.assert_allclose(np.unique(p[:, 0]), np.linspace(-1.5, 1.5, n + 1))
    np.testing.assert_allclose(np.abs(face[:, 1]).sum() / 2, 9.0)  # the triangles tile the 3 x 3 square once


@unit
def test_the_cube_has_size_as_its_edge_and_subdivisions_per_face_edge():
    """"`cube` (`size` 2, `subdivisions` 1 per face edge)": size 3 spans -1.5..1.5 on every axis, each of the
    6 faces an n x n grid (4 distinct coordinates along an edge for n = 3), normals outward, triangles wound
    counter-clockwise seen from outside."""
    mesh = load("[[objects]]\nmesh = 'cube'\nsize = 3\nsubdivisions = 3\n").objects[0].mesh
    p = np.asarray(mesh.positions)
    np.testing.assert_allclose(p.min(axis=0), [-1.5] * 3)
    np.testing.assert_allclose(p.max(axis=0), [1.5] * 3)
    assert mesh.triangle_count == 6 * 2 * 3 * 3
    np.testing.assert_allclose(np.unique(np.round(p[:, 0], 12)), [-1.5, -0.5, 0.5, 1.5])
    n = np.asarray(mesh.normals)
    np.testing.assert_allclose(np.abs(p[np.arange(len(p)), np.argmax(np.abs(n), axis=1)]), 1.5)
    assert (np.einsum("ij,ij->i", n, p) > 0).all()  # outward
    idx = np.asarray(mesh.indices).reshape(-1, 3)
    tri = p[idx]
    face = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert (np.einsum("ij,ij->i", face, n[idx[:, 0]]) > 0).all()


@unit
def test_the_torus_takes_its_major_and_minor_radius_by_name():
    """"`torus` (`major_radius` 1, `minor_radius` 0.25, ...)": major 2 and minor 0.5 put the tube's centre
    circle at distance 2 from the y axis and the surface between 1.5 and 2.5 from it, within y -0.5..0.5."""
    mesh = load("[[objects]]\nmesh = 'torus'\nmajor_radius = 2\nminor_radius = 0.5\nsubdivisions = 8\n"
                ).objects[0].mesh
    p = np.asarray(mesh.positions)
    ring = np.hypot(p[:, 0], p[:, 2])
    np.testing.assert_allclose([ring.min(), ring.max()], [1.5, 2.5], atol=1e-12)
    np.testing.assert_allclose([p[:, 1].min(), p[:, 1].max()], [-0.5, 0.5], atol=1e-12)
    np.testing.assert_allclose((ring - 2) ** 2 + p[:, 1] ** 2, 0.25, atol=1e-12)


@unit
def test_the_teapot_is_scaled_to_the_height_size():
    """"`teapot` (`size` 1: Newell's Utah teapot, bundled, scaled to that height)": size 3 makes it 3 high."""
    mesh = load("[[objects]]\nmesh = 'teapot'\nsize = 3\n").objects[0].mesh
    assert math.isclose(float(np.ptp(np.asarray(mesh.positions)[:, 1])), 3.0, rel_tol=1e-9)


@unit
def test_a_parameter_of_another_built_in_names_the_built_ins_own():
    """"a parameter of another built-in mesh names the built-in's own (`size` on a sphere: its parameters are
    radius, subdivisions)": here `radius` on a cube and `subdivisions` on the teapot."""
    error = refused(HEAD + "[[objects]]\nmesh = 'cube'\nradius = 1\n")
    assert error.key == "objects[0].radius" and "its parameters: size, subdivisions" in error.message
    error = refused(HEAD + "[[objects]]\nmesh = 'teapot'\nsubdivisions = 4\n")
    assert error.key == "objects[0].subdivisions" and "its parameters: size" in error.message


# ---- raw vertices ----------------------------------------------------------------------------------------


@unit
def test_index_rows_flatten_in_order_and_are_checked_against_the_vertex_count():
    """"`indices`: integers, checked against the vertex count; for `triangle_list` and `line_list` also rows
    of 3 or 2 (`[[0, 1, 2], [2, 3, 0]]`)": rows read in order equal the flat list; index N-1 is accepted, N
    refused; a row of the wrong length refused."""
    quad = "vertices = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]\nshading = 'unlit'\n"
    rows = load(f"[[objects]]\n{quad}indices = [[0, 1, 2], [2, 3, 0]]\n").objects[0].mesh
    flat = load(f"[[objects]]\n{quad}indices = [0, 1, 2, 2, 3, 0]\n").objects[0].mesh
    assert rows.indices.tolist() == flat.indices.tolist() == [0, 1, 2, 2, 3, 0]
    lines = load(f"[[objects]]\n{quad}topology = 'line_list'\nindices = [[3, 0], [1, 2]]\n").objects[0].mesh
    assert lines.indices.tolist() == [3, 0, 1, 2]
    assert refused(HEAD + f"[[objects]]\n{quad}indices = [0, 1, 4]\n").key == "objects[0].indices[2]"
    assert refused(HEAD + f"[[objects]]\n{quad}indices = [[0, 1, 2, 3]]\n").key == "objects[0].indices[0]"
    assert refused(HEAD + f"[[objects]]\n{quad}topology = 'line_list'\nindices = [[0, 1, 2]]\n"
                   ).key == "objects[0].indices[0]"


@unit
def test_vertex_colors_are_bounded_0_1_on_rgba8_only():
    """"`colors`: ... within 0 and 1 on `rgba8` (a value outside is refused); the float formats take any
    value and keep it": 0 and 1 accepted on rgba8, -0.001 and 1.001 refused; rgba16f keeps 1.7 and -0.5."""
    tri = "vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\nshading = 'unlit'\n"
    ok = load(f"[[objects]]\n{tri}colors = [[0, 0, 0], [1, 1, 1], [0, 1, 0]]\n").objects[0].mesh
    np.testing.assert_array_equal(ok.colors[:, :3], [[0, 0, 0], [1, 1, 1], [0, 1, 0]])
    for bad, at in (("-0.001", "objects[0].colors[1][2]"), ("1.001", "objects[0].colors[1][2]")):
        assert refused(HEAD + f"[[objects]]\n{tri}colors = [[0, 0, 0], [1, 1, {bad}], [0, 1, 0]]\n").key == at
    head = HEAD.replace("height = 12\n", "height = 12\nformat = 'rgba16f'\n")
    kept = load(f"[[objects]]\n{tri}colors = [[1.7, -0.5, 0], [1, 1, 1], [0, 1, 0]]\n", head).objects[0].mesh
    np.testing.assert_array_equal(kept.colors[0], [1.7, -0.5, 0, 1])


@unit
def test_a_lit_mesh_without_normals_gets_area_weighted_smooth_normals():
    """"A lit triangle mesh without normals gets smooth, area-weighted normals computed on load": a vertex
    shared by a triangle of area 8 facing +z and one of area 0.5 facing +x gets the normal of (0.5, 0, 8)."""
    scene = load("[[objects]]\nvertices = [[0, 0, 0], [4, 0, 0], [0, 4, 0], [0, 1, 0], [0, 0, 1]]\n"
                 "indices = [[0, 1, 2], [0, 3, 4]]\n")
    assert scene.objects[0].mesh.normals is None and scene.objects[0].shading == "phong"
    normals = geometry.prepare(scene.objects[0]).normals
    expected = np.array([0.5, 0, 8]) / np.linalg.norm([0.5, 0, 8])
    np.testing.assert_allclose(normals[0], expected, rtol=1e-6)
    np.testing.assert_allclose(normals[1], [0, 0, 1], atol=1e-7)
    np.testing.assert_allclose(normals[3], [1, 0, 0], atol=1e-7)


# ---- lights, materials, textures -------------------------------------------------------------------------


@unit
def test_attenuation_inverse_square_is_for_point_lights_only():
    """"`attenuation`: `"none"`, `"inverse_square"` (point lights only)"."""
    point = load("[[lights]]\ntype = 'point'\nposition = [0, 2, 0]\nattenuation = 'inverse_square'\n"
                 "[[objects]]\nmesh = 'cube'\n")
    assert point.lights[0].attenuation == "inverse_square"
    error = refused(HEAD + "[[lights]]\ntype = 'directional'\ndirection = [0, -1, 0]\n"
                    "attenuation = 'inverse_square'\n[[objects]]\nmesh = 'cube'\n")
    assert error.key == "lights[0].attenuation"


@unit
def test_point_lights_need_a_position_and_directional_ones_a_direction():
    """"`position`: xyz; point lights (required there)"; "`direction`: ... directional lights (required
    there)": each is required by its own type and refused by the other."""
    cube = "[[objects]]\nmesh = 'cube'\n"
    assert refused(HEAD + "[[lights]]\ntype = 'point'\n" + cube).key == "lights[0].position"
    assert refused(HEAD + "[[lights]]\ntype = 'directional'\n" + cube).key == "lights[0].direction"
    assert refused(HEAD + "[[lights]]\ntype = 'point'\nposition = [0, 1, 0]\ndirection = [0, -1, 0]\n" + cube
                   ).key == "lights[0].direction"
    assert refused(HEAD + "[[lights]]\ntype = 'directional'\ndirection = [0, -1, 0]\nposition = [0, 1, 0]\n"
                   + cube).key == "lights[0].position"


@unit
@pytest.mark.parametrize("shading, accepted", [("phong", True), ("blinn", True), ("gouraud", False),
                                               ("flat", False), ("unlit", False)])
def test_a_specular_map_is_refused_on_gouraud_flat_and_unlit(shading, accepted):
    """"`specular_map`: ... Phong and Blinn multiply the specular color by it, per fragment; refused on
    gouraud, flat and unlit objects"."""
    text = (HEAD + "[[textures]]\nname = 't'\nprocedural = 'checker'\n[[materials]]\nname = 'm'\n"
            f"specular_map = 't'\n[[objects]]\nmesh = 'sphere'\nsubdivisions = 4\nmaterial = 'm'\n"
            f"shading = '{shading}'\n")
    if accepted:
        assert parse_scene(text, "scene.toml").objects[0].material.specular_map.name == "t"
    else:
        assert refused(text).key == "objects[0].shading"


@unit
def test_transparency_below_opacity_one_or_with_add_and_only_on_rgba8():
    """"`opacity`: 0 to 1; below 1 the material is transparent ...; needs `format = "rgba8"`"; "`blend`:
    ... `"add"` (...: transparent at any opacity)": opacity 1 with alpha blending is opaque and allowed on
    rgba16f; opacity 0.999, or add at opacity 1, is transparent and refused there."""
    cube = "[[objects]]\nmesh = 'cube'\nmaterial = 'm'\n"
    rgba8 = load("[[materials]]\nname = 'a'\nopacity = 0.999\n[[materials]]\nname = 'b'\nblend = 'add'\n"
                 "[[materials]]\nname = 'm'\nopacity = 1\n" + cube)
    assert [m.transparent for m in rgba8.materials] == [True, True, False]
    f16 = HEAD.replace("height = 12\n", "height = 12\nformat = 'rgba16f'\n")
    assert load("[[materials]]\nname = 'm'\nopacity = 1\n" + cube, f16).materials[0].transparent is False
    assert refused(f16 + "[[materials]]\nname = 'm'\nopacity = 0.999\n" + cube).key == "materials[0].opacity"
    assert refused(f16 + "[[materials]]\nname = 'm'\nblend = 'add'\n" + cube).key == "materials[0].blend"


@unit
def test_a_checker_size_is_width_then_height_and_squares_at_most_the_smaller_side():
    """"`size`: [width, height] in texels"; "`squares`: squares per side (at most the smaller side)": [8, 4]
    is 8 wide and 4 high; with 4 squares per side each square is 2 x 1 texels, the first (top-left) white;
    squares = 4 is accepted on [8, 4] and 5 refused."""
    def scene(squares):
        return (HEAD + f"[[textures]]\nname = 't'\nprocedural = 'checker'\nsize = [8, 4]\nsquares = {squares}\n"
                "[[materials]]\nname = 'm'\ndiffuse_map = 't'\n[[objects]]\nmesh = 'plane'\nmaterial = 'm'\n")

    texels = parse_scene(scene(4), "scene.toml").materials[0].diffuse_map.texels
    assert texels.shape == (4, 8, 4)
    white = (texels[..., :3] == 255).all(axis=-1)
    expected = ((np.arange(8)[None, :] // 2 + np.arange(4)[:, None]) % 2) == 0
    np.testing.assert_array_equal(white, expected)
    assert refused(scene(5)).key == "textures[0].squares"


@unit
def test_a_diffuse_map_needs_texture_coordinates():
    """"`diffuse_map`: ... the object's mesh needs texture coordinates": the sphere has them, the teapot
    does not (refused at the object's material)."""
    text = (HEAD + "[[textures]]\nname = 't'\nprocedural = 'checker'\n[[materials]]\nname = 'm'\n"
            "diffuse_map = 't'\n[[objects]]\nmesh = 'MESH'\nmaterial = 'm'\n")
    assert parse_scene(text.replace("MESH", "sphere"), "scene.toml").objects[0].mesh.texcoords is not None
    assert refused(text.replace("MESH", "teapot")).key == "objects[0].material"


# ---- shaders: defines and includes -----------------------------------------------------------------------


@unit
def test_defines_from_the_options_add_and_win(tmp_path):
    """"`defines`: table of name = string or number (`-D` adds and wins)": the scene's A and B with -D B and C
    give A from the scene, B from -D, C from -D; "`include`: array of directories (`-I` adds)": the scene's
    folder first, then the option's."""
    (tmp_path / "inc").mkdir()
    (tmp_path / "more").mkdir()
    scene = load("[shaders]\ndefines = {A = 1, B = 'scene'}\ninclude = ['inc']\n[[objects]]\nmesh = 'cube'\n",
                 base_dir=tmp_path, defines={"B": "option", "C": 2.5}, include_dirs=[str(tmp_path / "more")])
    assert dict(scene.defines) == {"A": "1", "B": "option", "C": "2.5"}
    assert list(scene.include_dirs) == [(tmp_path / "inc").resolve(), (tmp_path / "more").resolve()]


@unit
def test_the_shaders_table_serves_every_object_that_names_none(tmp_path):
    """"[shaders] `vertex`, `fragment`, `twin`: paths relative to the scene, for every object that names
    none"; an object's own "`vertex`, `fragment`, `twin`: custom shaders of this object", default "the
    `[shaders]` table's": of three objects, one names its own fragment shader, the others take the table's
    (several objects, so the first and the last are not the same)."""
    folder = tmp_path / "glsl"
    folder.mkdir()
    for name in ("all.vert", "all.frag", "own.frag"):
        (folder / name).write_text("void main() {}\n")
    scene = load("[shaders]\nvertex = 'glsl/all.vert'\nfragment = 'glsl/all.frag'\n"
                 "[[objects]]\nmesh = 'cube'\n[[objects]]\nmesh = 'cube'\nfragment = 'glsl/own.frag'\n"
                 "[[objects]]\nmesh = 'cube'\n", base_dir=tmp_path)
    here = folder.resolve()
    held = [(o.shader.vertex, o.shader.fragment) for o in scene.objects]
    assert held == [(here / "all.vert", here / "all.frag"), (here / "all.vert", here / "own.frag"),
                    (here / "all.vert", here / "all.frag")]


@analytic
def test_unlit_shows_vertex_colors_else_the_materials_diffuse_color(backend):
    """"Unlit shows vertex colors, else the material's diffuse color. Colors go to the image as computed
    (linear values, no sRGB transfer)": a left triangle with vertex colors and a material, a right one with
    the material only; the first shows its vertex color, the second the diffuse (0.2, 0.4, 0.6) -> 51, 102,
    153, not its sRGB encoding."""
    left = "[[0, 0, 0.5], [8, 0, 0.5], [0, 12, 0.5]]"
    right = "[[16, 0, 0.5], [16, 12, 0.5], [8, 12, 0.5]]"
    text = (SCREEN.format(extra="", render="") + "[[materials]]\nname = 'm'\ndiffuse = [0.2, 0.4, 0.6]\n"
            f"[[objects]]\nvertices = {left}\ncolors = {[[1, 0.6, 0]] * 3}\nmaterial = 'm'\n"
            f"[[objects]]\nvertices = {right}\nmaterial = 'm'\n")
    image = backend(text)
    assert tuple(image[1, 1]) == (255, 153, 0, 255)
    assert tuple(image[10, 14]) == (51, 102, 153, 255)


@unit
def test_flat_shading_uses_each_triangles_face_normal():
    """"flat once per triangle, with the face normal": a bent strip of two triangles sharing an edge, with
    smooth normals of its own, draws each triangle's three corners with that triangle's face normal."""
    scene = load("[[objects]]\nvertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]\n"
                 "normals = [[1, 1, 1], [1, 1, 1], [1, 1, 1], [1, 1, 1]]\n"
                 "indices = [[0, 1, 2], [0, 3, 1]]\nshading = 'flat'\n")
    drawn = geometry.prepare(scene.objects[0])
    np.testing.assert_allclose(drawn.normals, [[0, 0, 1]] * 3 + [[0, 1, 0]] * 3, atol=1e-7)


@unit
@pytest.mark.parametrize("mode", ["L", "LA", "RGB", "RGBA", "P", "I;16", "16-bit RGBA"])
def test_a_texture_file_of_8192_texels_a_side_is_taken_and_of_8193_refused(tmp_path, mode):
    """scene-format.md: a texture `file` is "a PNG of 1-16 bits (grey, grey + alpha, RGB, RGBA, palette; 16 bits
    are rounded to 8), at most 8192 texels a side": the edge itself on every kind of PNG, both ways round."""
    import png
    from PIL import Image

    for width, height, ok in ((8192, 1, True), (1, 8192, True), (8193, 1, False), (1, 8193, False)):
        path = tmp_path / f"t{width}x{height}.png"
        if mode == "16-bit RGBA":  # pypng: Pillow writes no 16-bit colour PNG
            with open(path, "wb") as f:
                png.Writer(width, height, greyscale=False, alpha=True, bitdepth=16).write(
                    f, [[40000] * (4 * width)] * height)
        elif mode == "I;16":
            Image.fromarray(np.full((height, width), 40000, np.uint16)).save(path)
        else:
            Image.new(mode, (width, height)).save(path)
        scene = (f"[[textures]]\nname = 't'\nfile = '{path.name}'\n[[materials]]\nname = 'm'\ndiffuse_map = 't'\n"
                 "[[objects]]\nmesh = 'plane'\nmaterial = 'm'\n")
        if ok:
            texels = load(scene, base_dir=tmp_path).objects[0].material.diffuse_map.texels
            assert texels.shape[:2] == (height, width), (mode, width, height)
        else:
            with pytest.raises(InputError, match=f"{width}x{height}, over 8192 texels a side"):
                load(scene, base_dir=tmp_path)
