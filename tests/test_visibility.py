"""cull = "auto" and the frustum skip (renderer/scene/visibility.py), over generated scenes with fresh seeds.

Closed meshes (sphere, cube, torus, with their winding flipped or not) are scattered around and through
the view volume under random rotations, non-uniform and mirroring scales, perspective and orthographic
cameras, reversed-Z and 1x/4x, thin plates whose two sides are a depth rounding apart: off-screen objects,
objects cut by the near plane and cameras inside an object all occur. Each scene is rendered on lavapipe and
by the reference and it is checked that

- skipping changes no pixel: the image equals the one drawn with every object recorded;
- the reference, following the same decisions, gives lavapipe's image bit for bit;
- every pixel where "auto" differs from "none" is one where, with "none", the winning fragment of one of
  its samples came from a triangle that "auto" culls (a back face won by a depth rounding): computed per
  pixel from the reference's coverage stage and the triangles its draw keeps under each mode.

The seed is fresh each run (RENDERER_VISIBILITY_SEED to repeat one) and printed with any failure.
"""

from __future__ import annotations

import dataclasses
import os
import random
import secrets
from pathlib import Path

import numpy as np
import pytest

import reference
from reference import pipeline as reference_pipeline
from renderer.scene import meshes, parse_scene
from renderer.scene.geometry import closed_winding
from renderer.scene.prepared import prepare_scene
from renderer.scene.variant import frame_key

ROOT = Path(__file__).resolve().parent.parent
SEED = int(os.environ.get("RENDERER_VISIBILITY_SEED") or secrets.randbits(32))
SCENES = 16


def _flipped(mesh):
    return meshes.Mesh(mesh.positions, mesh.normals, None, mesh.indices.reshape(-1, 3)[:, [0, 2, 1]].ravel().copy())


@pytest.mark.unit
def test_closed_winding_of_built_ins_and_their_damage():
    rng = random.Random(SEED)
    for _ in range(6):
        n = rng.randint(3, 40)
        for mesh in (meshes.sphere(rng.uniform(0.1, 5), n), meshes.cube(rng.uniform(0.1, 5), rng.randint(1, 12)),
                     meshes.torus(rng.uniform(0.5, 2), rng.uniform(0.05, 0.4), n)):
            assert closed_winding(mesh) == 1, SEED
            assert closed_winding(_flipped(mesh)) == -1, SEED
            triangles = mesh.indices.reshape(-1, 3)
            holed = np.delete(triangles, rng.randrange(len(triangles)), axis=0)
            assert closed_winding(meshes.Mesh(mesh.positions, None, None, holed.ravel().copy())) == 0, SEED
            one_flipped = triangles.copy()
            t = rng.randrange(len(triangles))
            one_flipped[t] = one_flipped[t, [0, 2, 1]]
            assert closed_winding(meshes.Mesh(mesh.positions, None, None, one_flipped.ravel().copy())) == 0, SEED
            # A triangle with two corners at one position has no area: added anywhere, the mesh stays closed.
            i, j = rng.sample(range(len(mesh.positions)), 2)
            for degenerate in ([i, i, j], [i, j, j], [j, i, j]):
                flat = np.concatenate([triangles, [degenerate]]).ravel().copy()
                assert closed_winding(meshes.Mesh(mesh.positions, None, None, flat)) == 1, (SEED, degenerate)
    plane = meshes.plane()
    assert closed_winding(plane) == 0
    sheet = meshes._concat([plane, _flipped(plane)])  # closed, but encloses nothing
    assert closed_winding(sheet) == 0
    outward, inward = meshes.sphere(1.0, 8), _flipped(meshes.sphere(0.5, 8))
    assert closed_winding(meshes._concat([outward, meshes.sphere(0.5, 8)])) == 1
    assert closed_winding(meshes._concat([outward, inward])) == 0  # parts wound against each other


def _scene(rng: random.Random) -> str:
    perspective = rng.random() < 0.7
    size = rng.choice([32, 48, 64, 80])
    lines = ["[output]", f"width = {size}", f"height = {rng.choice([32, 48, 64])}",
             f"samples = {rng.choice([1, 1, 4])}", "[camera]"]
    eye = [rng.uniform(-6, 6), rng.uniform(-4, 4), rng.uniform(-6, 6)]
    lines += [f"projection = \"{'perspective' if perspective else 'orthographic'}\"", f"eye = {eye}",
              f"target = {[rng.uniform(-1, 1) for _ in range(3)]}", f"near = {rng.uniform(0.05, 2.0)}",
              f"far = {rng.uniform(8, 30)}"]
    if perspective:
        lines.append(f"fov_y = {rng.uniform(20, 90)}")
    else:
        half = rng.uniform(1, 5)
        lines += [f"left = {-half}", f"right = {half}", f"bottom = {-half}", f"top = {half}"]
    lines += ["[render]", f"reversed_z = {str(rng.random() < 0.3).lower()}",
              "[[lights]]", "type = \"directional\"", "direction = [-0.3, -1.0, -0.5]"]
    for _ in range(rng.randint(1, 6)):
        mesh = rng.choice(["sphere", "cube", "torus"])
        lines += ["[[objects]]", f"mesh = \"{mesh}\"", f"shading = \"{rng.choice(['phong', 'flat', 'gouraud'])}\""]
        lines.append(f"subdivisions = {rng.randint(3, 16) if mesh != 'cube' else rng.randint(1, 4)}")
        scale = [rng.choice([-1, 1]) * rng.uniform(0.3, 2.0) for _ in range(3)]
        if rng.random() < 0.3:  # a thin plate: its two sides a depth rounding apart
            scale[rng.randrange(3)] *= 10.0 ** rng.uniform(-6, -3)
        axis = [rng.uniform(-1, 1) for _ in range(3)]
        spread = 12 if rng.random() < 0.5 else 4  # half of them far and wide: many are off-screen
        where = [rng.uniform(-spread, spread) for _ in range(3)]
        turn = f"{{rotate = {{axis = {axis}, degrees = {rng.uniform(0, 360)}}}}}"
        lines.append(f"transform = [{{scale = {scale}}}, {turn}, {{translate = {where}}}]")
    return "\n".join(lines) + "\n"


def unexplained(prepared_auto, prepared_none, auto_image, none_image) -> tuple[int, list]:
    """(how many pixels differ between the "auto" and "none" images, those of them not explained): a pixel
    is explained when, with "none", one of its samples was won by a triangle that "auto" culls."""
    ys, xs = np.nonzero((auto_image != none_image).any(axis=-1))
    if not len(ys):
        return 0, []
    stages = reference.render_stages(prepared_none)
    culled = {i: set(_culled_sources(prepared_auto, i, prepared_none).tolist())
              for i, o in enumerate(prepared_auto.objects) if o.key.cull != "none"}
    left = []
    for y, x in zip(ys.tolist(), xs.tolist(), strict=True):
        winners = zip(stages.object[y, x].tolist(), stages.coverage[y, x].tolist(), strict=True)
        if not any(source in culled.get(obj, ()) for obj, source in winners):
            left.append((x, y))
    return len(ys), left


def _culled_sources(prepared, index: int, prepared_none=None) -> np.ndarray:
    """The input triangles of object `index` that its "auto" cull mode removes: those the reference's draw
    keeps under "none" and not under that mode (by the snapped area, and, for a segment of the draw that
    went through the clipper, by the float determinant too: rasterize.orient_triangles)."""
    draw = reference_pipeline.prepare_draw(prepared, index, np.float32)
    if prepared_none is None:  # the same draw with nothing culled
        prepared_none = prepared.with_scene(dataclasses.replace(
            prepared.scene, render=dataclasses.replace(prepared.scene.render, cull="none")))
    kept_none = reference_pipeline.prepare_draw(prepared_none, index, np.float32)
    return np.setdiff1d(kept_none.clipped.source[kept_none.edges.prim], draw.clipped.source[draw.edges.prim])


@pytest.mark.parity
def test_skip_and_auto_over_generated_scenes(vulkan):
    rng = random.Random(SEED)
    skipped = auto_culled = differing = 0
    for number in range(SCENES):
        text = _scene(rng)
        where = f"seed {SEED}, scene {number}:\n{text}"
        scene = parse_scene(text, "<visibility>")
        auto = dataclasses.replace(scene, render=dataclasses.replace(scene.render, cull="auto"))
        none = dataclasses.replace(scene, render=dataclasses.replace(scene.render, cull="none"))
        for variant in (auto, none):
            prepared = prepare_scene(variant)
            image = vulkan.render(prepared).image
            objects = tuple(dataclasses.replace(o, skipped=None) for o in prepared.objects)
            unskipped = dataclasses.replace(prepared, objects=objects,
                                            key=frame_key(variant, [o.key for o in objects], False))
            assert np.array_equal(vulkan.render(unskipped).image, image), where
            assert np.array_equal(reference.render(variant), image), where
            skipped += sum(o.skipped is not None for o in prepared.objects)
        prepared_auto, prepared_none = prepare_scene(auto), prepare_scene(none)
        auto_image, none_image = vulkan.render(prepared_auto).image, vulkan.render(prepared_none).image
        auto_culled += sum(o.key.cull != "none" for o in prepared_auto.objects)
        count, left = unexplained(prepared_auto, prepared_none, auto_image, none_image)
        differing += count
        assert not left, f"pixels (x, y) {left} differ with no culled winner; {where}"
    print(f"seed {SEED}: {SCENES} scenes, {skipped} objects skipped, {auto_culled} culled by auto, "
          f"{differing} pixels auto != none")
    assert skipped and auto_culled, f"seed {SEED}: the generator made no skipped or auto-culled object"


@pytest.mark.unit
def test_explain_names_each_decision_and_custom_vertex_shaders_are_never_skipped_or_culled():
    from renderer.scene import load_scene
    from renderer.scene.variant import explain

    far_right = [{"translate": [40, 0, 0]}]
    scene = load_scene(ROOT / "scenes" / "wobble.toml", {"render.cull": "auto", "objects.0.transform": far_right})
    decision = prepare_scene(scene).key.draws[0]
    assert decision.skipped is None and decision.cull == "none"  # the shader may move it back into view
    cubes = load_scene(ROOT / "scenes" / "cubes_perspective.toml", {"render.cull": "auto",
                                                                    "objects.3.transform": far_right})
    lines = explain(prepare_scene(cubes).key)
    assert "object 3 (object3): not drawn, outside the view volume: every corner of its bounding box is beyond " \
           "the right plane" in lines
    assert "object 0 (object0): cull=back (auto: closed, seen from outside)" in lines
    mirrored = load_scene(ROOT / "scenes" / "cubes_perspective.toml",
                          {"render.cull": "auto", "objects.0.transform": [{"scale": [-1, 1, 1]}]})
    assert prepare_scene(mirrored).key.draws[0].cull == "front"
