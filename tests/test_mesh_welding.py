"""Mesh files are welded before smooth normals are computed (tier: unit + one render).

Spot's OBJ splits 2,930 positions into 3,225 vertices along its texture seams. Without welding the smooth
normals crease along every seam; welded, the mesh shades exactly like the same file without its `vt` lines.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from renderer.scene import meshes, parse_scene
from renderer.scene.geometry import prepare

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

ROOT = Path(__file__).resolve().parent.parent
SPOT = ROOT / "tests" / "data" / "meshes" / "spot.obj"


@pytest.fixture(scope="module")
def spot_without_vt(tmp_path_factory) -> Path:
    """The same mesh with texture coordinates removed (faces keep only the position index)."""
    out = []
    for line in SPOT.read_text().splitlines():
        if line.startswith("vt "):
            continue
        if line.startswith("f "):
            line = "f " + " ".join(corner.split("/")[0] for corner in line.split()[1:])
        out.append(line)
    path = tmp_path_factory.mktemp("spot") / "spot_novt.obj"
    path.write_text("\n".join(out) + "\n")
    return path


def _scene_text(mesh: Path, size: int = 96) -> str:
    return f"""
[output]
width = {size}
height = {size}
[camera]
projection = "perspective"
eye = [1.6, 0.6, 2.2]
target = [0, 0.1, 0]
fov_y = 35
near = 0.1
far = 10
[[lights]]
type = "directional"
direction = [-0.3, -0.5, -1]
[[materials]]
name = "m"
diffuse = [0.8, 0.7, 0.6]
specular = [0.3, 0.3, 0.3]
shininess = 24
[[objects]]
name = "spot"
mesh = "{mesh.as_posix()}"
material = "m"
"""


def _scene(mesh: Path, size: int = 96):
    return parse_scene(_scene_text(mesh, size), "<test>")


def _corner_normals(mesh_path: Path) -> np.ndarray:
    """The normal drawn at each triangle corner, in triangle order: independent of vertex numbering."""
    scene = _scene(mesh_path)
    geometry = prepare(scene.objects[0])
    return geometry.normals[geometry.indices]


def test_spot_is_welded_by_position(spot_without_vt):
    welded = meshes.load_mesh_file(SPOT)
    assert len(welded.positions) == 2930
    assert welded.normals is None
    assert welded.welded == "spot.obj: welded 3,225 vertices to 2,930 by position before computing smooth normals"
    # Shading the seamed file equals shading the file without texture coordinates, corner by corner.
    np.testing.assert_array_equal(_corner_normals(SPOT), _corner_normals(spot_without_vt))


def test_welding_keeps_the_files_normals_and_their_creases(tmp_path):
    # A cube-like corner: two faces share positions but the file gives each face its own normal (a crease),
    # and one position appears twice with the same normal (a texture split only).
    (tmp_path / "crease.obj").write_text("""
v 0 0 0
v 1 0 0
v 0 1 0
v 0 0 1
vt 0 0
vt 1 0
vt 0 1
vt 1 1
vn 0 0 1
vn 0 1 0
f 1/1/1 2/2/1 3/3/1
f 1/4/1 3/3/1 2/2/1
f 1/1/2 4/2/2 2/3/2
""")
    mesh = meshes.load_mesh_file(tmp_path / "crease.obj")
    assert mesh.normals is not None
    # Position 1 with normal 1 appears under two vt: merged. Positions 1 and 2 with normal 2 stay apart from
    # the same positions with normal 1 (6 of the 7 OBJ vertices remain).
    keys = {(tuple(p), tuple(n)) for p, n in zip(mesh.positions, mesh.normals, strict=True)}
    assert len(keys) == len(mesh.positions) == 6
    corner_normals = mesh.normals[mesh.indices.reshape(-1, 3)]
    np.testing.assert_array_equal(corner_normals[2], [[0, 1, 0]] * 3)
    np.testing.assert_array_equal(corner_normals[0], [[0, 0, 1]] * 3)
    assert "by position and the file's normal" in mesh.welded


@pytest.mark.parametrize("suffix", ["stl", "ply"])
def test_stl_and_ply_are_welded(tmp_path, suffix):
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=2)
    corners = sphere.vertices[sphere.faces].reshape(-1, 3)  # every triangle corner its own vertex, as STL stores
    split = trimesh.Trimesh(corners, np.arange(len(corners)).reshape(-1, 3), process=False)
    path = tmp_path / f"ball.{suffix}"
    split.export(path)
    mesh = meshes.load_mesh_file(path)
    assert len(mesh.positions) == len(sphere.vertices)
    assert mesh.welded.startswith(f"ball.{suffix}: welded {len(corners):,} vertices to {len(sphere.vertices):,}")
    # Welded, each corner's smooth normal points outward along the sphere's radius (to within the facets).
    normals = prepare(_scene(path).objects[0]).normals.astype(np.float64)
    radial = mesh.positions / np.linalg.norm(mesh.positions, axis=1, keepdims=True)
    assert np.min(np.sum(normals * radial, axis=1)) > 0.99


def test_seams_render_like_the_mesh_without_them(render, spot_without_vt):
    with_seams = render(_scene(SPOT))
    without = render(_scene(spot_without_vt))
    assert (with_seams[..., :3] > 0).sum() > 1000  # the cow is in the picture
    np.testing.assert_array_equal(with_seams, without)


def test_explain_says_what_was_welded(tmp_path):
    scene = tmp_path / "spot.toml"
    scene.write_text(_scene_text(SPOT, 16))
    proc = subprocess.run([sys.executable, "-m", "renderer", "render", str(scene), "--explain"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert "mesh: spot: spot.obj: welded 3,225 vertices to 2,930 by position" in proc.stdout


def test_an_objs_texture_coordinates_are_kept_as_u_and_one_minus_v(tmp_path):
    # docs/textures.md: a file's v runs up the image, a texture's rows run down from v = 0.
    path = tmp_path / "quad.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvt 0.25 0.75\n"
                    "f 1/1 2/2 3/3\nf 2/2 4/4 3/3\n")
    textured = meshes.load_mesh_file(path).textured
    pairs = {tuple(p[:2]): tuple(t) for p, t in zip(textured.positions, textured.texcoords, strict=True)}
    assert pairs == {(0, 0): (0, 1), (1, 0): (1, 1), (0, 1): (0, 0), (1, 1): (0.25, 0.25)}


def test_a_mesh_parsed_once_for_two_files_names_each_file_in_both_welds(tmp_path):
    """A parse is shared by files of the same bytes (meshes.load_mesh_file_cached), but each mesh names its own
    file, the weld that keeps texture coordinates too: `renderer watch` follows it, a batch ships it."""
    obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n"
    first, second = tmp_path / "a.obj", tmp_path / "b.obj"
    first.write_text(obj)
    second.write_text(obj)
    for path in (first, second, first):
        mesh = meshes.load_mesh_file_cached(path)
        assert mesh.textured is not None
        assert (mesh.source, mesh.textured.source) == (path.resolve(), path.resolve())
    scene = parse_scene('[output]\nwidth = 4\nheight = 4\n[camera]\nprojection = "screen"\n'
                        '[[textures]]\nname = "t"\nprocedural = "checker"\n'
                        '[[materials]]\nname = "m"\ndiffuse_map = "t"\n'
                        '[[objects]]\nmesh = "a.obj"\nmaterial = "m"\n[[objects]]\nmesh = "b.obj"\nmaterial = "m"\n',
                        base_dir=tmp_path)
    assert [o.mesh.source for o in scene.objects] == [first.resolve(), second.resolve()]
