"""The prepared scene (renderer/scene/prepared.py): made once, handed to both executors, compare, edges and
the API; each object's geometry prepared exactly once per use (tier: analytic + parity)."""

from __future__ import annotations

from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import renderer
from renderer.equivalence import compare_scene
from renderer.scene import geometry, load_scene
from renderer.scene.prepared import PreparedScene, prepare_scene

pytestmark = pytest.mark.parity  # the test tier (tests/conftest.py: every test has one)

ROOT = Path(__file__).resolve().parent.parent
SMALL = {"output.width": 64, "output.height": 48}


@pytest.fixture
def prepared_objects(monkeypatch):
    """Counts geometry.prepare calls per scene object (by the object's name)."""
    calls = Counter()
    real = geometry.prepare

    def counting(obj):
        calls[obj.name] += 1
        return real(obj)

    monkeypatch.setattr(geometry, "prepare", counting)
    return calls


def _wobble_sin(monkeypatch, error: float):
    from reference import shaders

    twin_globals = vars(shaders.twin_module(ROOT / "scenes" / "shaders" / "wobble_twin.py"))
    real = twin_globals["sin"]
    monkeypatch.setitem(twin_globals, "sin", lambda x: real(x) + np.float32(error))


def test_one_compare_prepares_each_objects_geometry_once(vulkan, prepared_objects):
    scene = load_scene(ROOT / "scenes" / "cubes_perspective.toml", SMALL)
    assert len(scene.objects) > 1
    result = compare_scene(scene, vulkan)
    assert result.equivalent, result.table()
    assert prepared_objects == Counter({obj.name: 1 for obj in scene.objects})


def test_once_also_when_the_judge_re_runs_the_reference(vulkan, monkeypatch, prepared_objects):
    # A sin off by 1e-4 (within its bound) moves the vertices: the judge re-runs the reference from
    # lavapipe's vertex outputs and re-runs the vertex twin at +-bound, all on the same prepared geometry.
    _wobble_sin(monkeypatch, 1e-4)
    scene = load_scene(ROOT / "scenes" / "wobble.toml", {"output.width": 96, "output.height": 72})
    result = compare_scene(scene, vulkan)
    assert result.equivalent, result.table()
    assert result.stages["vertex"].count("built-in precision") > 0
    assert any("re-run" in note for note in result.notes)
    assert prepared_objects == Counter({scene.objects[0].name: 1})


def test_both_executors_take_the_prepared_scene_and_agree(vulkan, prepared_objects):
    import reference

    scene = load_scene(ROOT / "scenes" / "shading_models.toml", SMALL)
    prepared = prepare_scene(scene)
    frame = vulkan.prepare(prepared)
    try:
        assert frame.prepared is prepared and frame.key == prepared.key
        image = frame.submit().image
    finally:
        frame.destroy()
    assert np.array_equal(reference.render(prepared), image)
    assert np.array_equal(reference.render(scene), image)  # a plain scene: prepared by the reference itself
    assert prepared_objects == Counter({obj.name: 2 for obj in scene.objects})


def test_the_capture_keys_share_the_geometry_and_blocks():
    scene = load_scene(ROOT / "scenes" / "shading_models.toml", SMALL)
    plain = prepare_scene(scene)
    capture = plain.with_capture(True)
    assert capture.capture and not plain.capture and capture.key.capture
    assert plain.with_capture(False) is plain and capture.with_capture(False).key == plain.key
    for a, b in zip(plain.objects, capture.objects, strict=True):
        assert a.geometry is b.geometry and a.block is b.block
        assert b.key.program.capture and a.key.program == replace(b.key.program, capture=False)
    assert plain.frame_block is capture.frame_block


def test_another_frame_number_under_the_same_view_takes_every_block_and_key_over():
    """Frames of a still turntable differ in the frame block alone: the objects (blocks, keys, decisions)
    are the previous frame's, the frame block is packed anew; a turned camera makes the objects again."""
    scene = load_scene(ROOT / "scenes" / "shading_models.toml", SMALL)
    first = prepare_scene(scene)
    later = first.with_scene(scene.at_frame(7, 10, 0.0, 30.0))
    assert later.objects is first.objects and later.key is first.key
    assert tuple(later.frame_block["frame_info"][0][:2]) == (7.0, np.float32(7 / 30))
    assert np.array_equal(later.frame_block, prepare_scene(scene.at_frame(7, 10, 0.0, 30.0)).frame_block)
    turned = first.with_scene(scene.at_frame(7, 10, 90.0, 30.0))
    assert turned.objects is not first.objects
    assert not np.array_equal(turned.frame_block, later.frame_block)
    assert all(not np.array_equal(a.block, b.block) for a, b in zip(turned.objects, first.objects, strict=True))


def test_a_sequence_prepares_the_geometry_once(vulkan, prepared_objects):
    scene = load_scene(ROOT / "scenes" / "shading_models.toml", SMALL)
    frames = [scene.at_frame(i, 4, 90.0, 30.0) for i in range(4)]
    images = [r.image for r in vulkan.sequence(frames)]
    assert prepared_objects == Counter({obj.name: 1 for obj in scene.objects})
    assert not np.array_equal(images[0], images[2])  # the camera turned: the uniforms were rewritten
    assert np.array_equal(images[2], vulkan.render(frames[2]).image)


def test_the_api_renders_a_prepared_scene_on_either_backend(prepared_objects):
    path = ROOT / "scenes" / "shading_models.toml"
    prepared = renderer.prepare(path, width=64, height=48)
    assert isinstance(prepared, PreparedScene)
    with renderer.Session() as session:
        first = session.render(prepared)
        second = session.render(prepared)
    reference = renderer.render(prepared, backend="reference")
    assert np.array_equal(first, second) and np.array_equal(first, reference)
    assert np.array_equal(first, renderer.render(path, width=64, height=48))
    assert prepared_objects == Counter({obj.name: 2 for obj in prepared.scene.objects})  # prepare + the path


def test_a_prepared_scene_takes_no_options():
    prepared = renderer.prepare(ROOT / "scenes" / "shading_models.toml", width=64, height=48)
    with pytest.raises(renderer.InputError, match="already validated"):
        renderer.render(prepared, width=32)


def test_the_exact_window_transform_is_the_spec_formula_in_float64():
    from reference.viewport import to_window

    clip = np.array([[1.0, -1.0, 0.5, 2.0], [3.0, 1.0, -1.0, 1.0]])
    window = to_window(clip, 100, 50, dtype=np.float64)
    assert window.dtype == np.float64
    np.testing.assert_array_equal(window, [[75.0, 12.5, 0.25, 0.5], [200.0, 50.0, -1.0, 1.0]])
    # lavapipe's float32 arithmetic lands within float32 rounding of it
    near = to_window(clip.astype(np.float32), 100, 50)
    assert near.dtype == np.float32 and np.allclose(near, window, rtol=1e-6)


def test_the_api_compare_prepares_once_and_takes_a_prepared_scene(prepared_objects):
    path = ROOT / "scenes" / "cubes_perspective.toml"
    report = renderer.compare(path, width=64, height=48)
    names = Counter({obj.name: 1 for obj in load_scene(path, SMALL).objects})
    assert report["equivalent"] and prepared_objects == names
    prepared = renderer.prepare(path, width=64, height=48)
    again = renderer.compare(prepared)
    assert again["equivalent"] and again["scene"] == report["scene"] and again["figures"] == report["figures"]
    assert prepared_objects == names + names


@pytest.mark.parametrize("backend", ["vulkan", "reference"])
def test_an_edge_mask_reuses_the_renders_prepared_scene(backend, prepared_objects):
    from renderer.api import Session
    from renderer.edges import edge_mask

    scene = load_scene(ROOT / "scenes" / "cubes_perspective.toml", SMALL)
    with Session(backend, validation=False) as session:
        _, details = session.render_details(scene)
    assert details["prepared"].scene is scene
    mask = edge_mask(details["prepared"])
    assert np.array_equal(mask, edge_mask(scene)) and mask.any()
    assert prepared_objects == Counter({obj.name: 2 for obj in scene.objects})  # the render's + edge_mask(scene)
