"""Named lights and objects, and the per-frame API (PreparedScene.update, Session.render of a prepared scene
again, Session.frames with updates): names in overrides and updates, only uniforms rewritten, and every
updated frame bit-identical to its scene rendered from scratch (tier: unit + parity)."""

from __future__ import annotations

import os
import random

import numpy as np
import pytest
from scenegen import generate

import renderer
from renderer.errors import InputError
from renderer.scene import load_scene, transforms
from renderer.scene.builder import SceneBuilder
from renderer.scene.load import parse_scene
from renderer.scene.prepared import prepare_scene

BALL_SCENE = """
[output]
width = 48
height = 40
[camera]
projection = "perspective"
eye = [0, 0, 3]
target = [0, 0, 0]
fov_y = 45
near = 0.1
far = 10
[[lights]]
name = "key"
type = "point"
position = [2, 2, 3]
[[lights]]
type = "directional"
direction = [0, -1, 0]
[[materials]]
name = "m"
diffuse = [0.8, 0.3, 0.2]
specular = [0.5, 0.5, 0.5]
[[objects]]
name = "ball"
mesh = "sphere"
subdivisions = 8
material = "m"
[[objects]]
mesh = "cube"
material = "m"
transform = [{scale = 0.3}, {translate = [0.8, 0, 0]}]
"""


def _ball(tmp_path, text=BALL_SCENE, **overrides):
    path = tmp_path / "ball.toml"
    path.write_text(text)
    return load_scene(path, overrides)


# ---------------------------------------------------------------- names


@pytest.mark.unit
def test_lights_and_objects_have_names_written_or_by_index(tmp_path):
    scene = _ball(tmp_path)
    assert [light.name for light in scene.lights] == ["key", "light1"]
    assert [obj.name for obj in scene.objects] == ["ball", "object1"]


@pytest.mark.unit
def test_overrides_address_entries_by_name_as_by_index(tmp_path):
    by_name = _ball(tmp_path, **{"objects.ball.shading": "unlit", "lights.key.intensity": 0.5})
    by_index = _ball(tmp_path, **{"objects.0.shading": "unlit", "lights.0.intensity": 0.5})
    assert by_name.objects[0].shading == by_index.objects[0].shading == "unlit"
    assert by_name.objects[1].shading == "phong"
    assert by_name.lights[0].intensity == by_index.lights[0].intensity == 0.5


@pytest.mark.unit
@pytest.mark.parametrize("key, words", [
    ("objects.bal.shading", ["objects has no entry named 'bal'", "did you mean 'ball'?"]),
    ("lights.kye.intensity", ["lights has no entry named 'kye'", "did you mean 'key'?"]),
    ("materials.n.shininess", ["materials has no entry named 'n'", "'m'"]),
    ("objects.9.shading", ["no element 9"]),
])
def test_an_unknown_name_in_an_override_is_an_error_naming_the_key(tmp_path, key, words):
    with pytest.raises(InputError) as exc:
        _ball(tmp_path, **{key: "unlit"})
    assert exc.value.key == key
    for word in words:
        assert word in str(exc.value)


@pytest.mark.unit
@pytest.mark.parametrize("section, second", [("objects", 'name = "ball"'), ("lights", 'name = "key"'),
                                             ("objects", 'name = "object1"')])
def test_duplicate_names_are_an_error_at_load(tmp_path, section, second):
    marker = "mesh = \"cube\"" if section == "objects" else "direction = [0, -1, 0]"
    text = BALL_SCENE.replace(marker, f"{marker}\n{second}")
    if second == 'name = "object1"':  # the first object takes the second's name by index
        text = BALL_SCENE.replace('name = "ball"', 'name = "object1"').replace(marker, marker)
    with pytest.raises(InputError) as exc:
        _ball(tmp_path, text)
    assert f"{section}[1].name" in str(exc.value) and "taken by" in str(exc.value)


@pytest.mark.unit
def test_the_builder_names_lights_and_refuses_duplicates():
    b = SceneBuilder().output(width=8, height=8).camera(projection="perspective", eye=[0, 0, 3], target=[0, 0, 0],
                                                        fov_y=45, near=0.1, far=10)
    b.light(type="point", position=[1, 1, 1], name="fill").object(name="a", mesh="cube")
    assert b.build().lights[0].name == "fill"
    b.object(name="a", mesh="sphere")
    with pytest.raises(InputError, match="taken by objects"):
        b.build()


@pytest.mark.unit
def test_a_camera_is_given_by_view_from_world_or_by_eye_target_up_not_both(tmp_path):
    view = transforms.look_at((0.5, 0.2, 3.0), (0, 0, 0), (0, 1, 0))
    rows = "[" + ", ".join("[" + ", ".join(repr(float(v)) for v in row) + "]" for row in view) + "]"
    text = BALL_SCENE.replace("eye = [0, 0, 3]\ntarget = [0, 0, 0]\n", f"view_from_world = {rows}\n")
    scene = _ball(tmp_path, text)
    assert np.array_equal(scene.view_from_world(), view)
    assert np.allclose(scene.camera.position(), (0.5, 0.2, 3.0))
    with pytest.raises(InputError, match="either view_from_world or eye"):
        _ball(tmp_path, text.replace("view_from_world", "eye = [0, 0, 3]\nview_from_world"))
    with pytest.raises(InputError, match="last row 0 0 0 1"):
        _ball(tmp_path, text.replace(", 1.0]]", ", 2.0]]"))


# ---------------------------------------------------------------- the per-frame API


def _pose(rng: random.Random, base: np.ndarray) -> np.ndarray:
    """A random rigid turn, a small move and a scale applied after `base` (the object stays about in view)."""
    axis = [rng.uniform(-1, 1) for _ in range(3)]
    turn = transforms.rotate(axis if any(axis) else (0, 1, 0), rng.uniform(-180, 180))
    move = transforms.translate([rng.uniform(-0.3, 0.3) for _ in range(3)])
    return move @ turn @ transforms.scale([rng.uniform(0.7, 1.3)] * 3) @ base


def _frame_updates(rng: random.Random, scene) -> dict:
    """A random update: some objects posed (by name or by index), sometimes the camera moved."""
    if scene.camera.projection == "screen":  # no transforms: the frame number and time change alone
        return {"frame": rng.randrange(100), "time": rng.uniform(0, 5)}
    poses = {obj.name if rng.random() < 0.5 else i: _pose(rng, obj.world_from_object)
             for i, obj in enumerate(scene.objects) if rng.random() < 0.6}
    update = {"poses": poses, "frame": rng.randrange(100)}
    if rng.random() < 0.6:
        update["camera"] = {"eye": np.asarray(scene.camera.eye) + [rng.uniform(-0.3, 0.3) for _ in range(3)]}
    return update


def _from_scratch(text: str, file: str, base_dir, scene, state: dict):
    """The frame's scene as a file with the values every update so far left written in, loaded anew."""
    overrides = {}
    for which, pose in state.get("poses", {}).items():
        index = which if isinstance(which, int) else [o.name for o in scene.objects].index(which)
        overrides[f"objects.{index}.transform"] = [{"matrix": pose.tolist()}]
    if "camera" in state:
        overrides["camera.eye"] = [float(c) for c in state["camera"]["eye"]]
    loaded = parse_scene(text, file, base_dir=base_dir, overrides=overrides)
    from dataclasses import replace

    return replace(loaded, frame=state.get("frame", 0), time=state.get("time", loaded.time))


def _accumulated(state: dict, update: dict, scene) -> dict:
    """What the frames so far leave set: an update that does not name an object or the camera keeps it."""
    names = [o.name for o in scene.objects]
    poses = {**state.get("poses", {})}
    for which, pose in update.get("poses", {}).items():
        poses[which if isinstance(which, int) else names.index(which)] = pose
    return {**state, **update, "poses": poses}


@pytest.mark.parity
def test_an_updated_frame_is_the_frame_rendered_from_scratch_over_generated_scenes(vulkan, tmp_path):
    """Over generated scenes (fresh seeds each run), random poses and camera moves: Session.render of the
    prepared scene after update() gives the image its scene rendered from scratch gives, bit for bit, and
    refuses what from scratch refuses."""
    fresh = int.from_bytes(os.urandom(4), "little")
    seeds = [fresh + i for i in range(10)]
    with renderer.Session(validation=bool(os.environ.get("RENDERER_VALIDATION"))) as session:
        for seed in seeds:
            text = generate(seed, tmp_path)
            file = str(tmp_path / f"seed-{seed}.toml")
            base = parse_scene(text, file, base_dir=tmp_path)
            if base.output.width * base.output.height > 256 * 256:
                continue  # the generator's thin tail of large images: the claim is the same, the time is not
            prepared = renderer.prepare(base)
            session.render(prepared)
            rng = random.Random(seed)
            state: dict = {}
            for _ in range(3):
                update = _frame_updates(rng, base)
                try:
                    scratch = _from_scratch(text, file, tmp_path, base, _accumulated(state, update, base))
                    expected = vulkan.render(scratch).image
                except InputError as exc:  # e.g. a pose taking geometry beyond the clipper's range
                    with pytest.raises(InputError) as refused:
                        prepared.update(**update)
                    assert refused.value.message.split(":")[0] == exc.message.split(":")[0], seed
                    continue
                prepared.update(**update)
                state = _accumulated(state, update, base)
                fresh_prepared = prepare_scene(scratch)  # what is taken over from the last frame is what is made
                assert prepared.key == fresh_prepared.key, seed
                assert [o.block.tobytes() for o in prepared.objects] == [
                    o.block.tobytes() for o in fresh_prepared.objects], seed
                assert prepared.frame_block.tobytes() == fresh_prepared.frame_block.tobytes(), seed
                image = session.render(prepared)
                assert np.array_equal(image, expected, equal_nan=True), f"seed {seed} (fresh {fresh})"


@pytest.mark.parity
def test_updates_rewrite_only_uniforms(tmp_path, monkeypatch):
    """After the first render, update() + render() validates nothing, prepares no geometry, builds no frame
    and no pipeline: the recorded frame is resubmitted with new uniform blocks."""
    from renderer.scene import geometry, load
    from renderer.vulkan import backend

    counts = {"validate": 0, "geometry": 0, "frame": 0}

    def counting(name, real):
        def wrapper(*args, **kwargs):
            counts[name] += 1
            return real(*args, **kwargs)
        return wrapper

    with renderer.Session() as session:
        prepared = renderer.prepare(_ball(tmp_path))
        first = session.render(prepared)
        monkeypatch.setattr(load, "validate_scene", counting("validate", load.validate_scene))
        monkeypatch.setattr(geometry, "prepare", counting("geometry", geometry.prepare))
        monkeypatch.setattr(backend.Frame, "_record", counting("frame", backend.Frame._record))
        images = []
        for k in range(3):
            prepared.update(poses={"ball": transforms.translate((0.1 * k + 0.1, 0, 0))},
                            camera={"eye": (0.1 * k, 0, 3)})
            images.append(session.render(prepared))
            assert session.details["stats"]["pipelines_built"] == 0
        assert counts == {"validate": 0, "geometry": 0, "frame": 0}
        assert not any(np.array_equal(first, image) for image in images)  # the updates did move things


@pytest.mark.parity
def test_frames_with_updates_are_the_updated_frames_one_by_one(tmp_path):
    """Session.frames(prepared, updates) (two in flight) gives what update() + render() gives frame by frame,
    poses persisting until an update names them again; the prepared scene passed in is not changed."""
    rng = random.Random(int.from_bytes(os.urandom(4), "little"))
    scene = _ball(tmp_path)
    updates = []
    for k in range(6):
        update = {"poses": {"ball": _pose(rng, np.eye(4))}} if k % 2 == 0 else {}
        if k % 3 == 0:
            update["camera"] = {"eye": (rng.uniform(-1, 1), rng.uniform(-1, 1), 3.0)}
        if k == 4:
            update["camera"] = transforms.look_at((0.3, 0.1, 2.5), (0, 0, 0), (0, 1, 0))
        if k in (1, 5):  # every keyword update() takes (docs/api.md), the frame number and time too
            update |= {"frame": 10 + k, "time": k / 8}
        updates.append(update)
    with renderer.Session() as session:
        prepared = renderer.prepare(scene)
        sequence = list(session.frames(prepared, updates))
        assert prepared.scene is scene
        one_by_one = []
        for update in updates:
            one_by_one.append(session.render(prepared.update(**update)).copy())
    assert len(sequence) == len(updates)
    for k, (a, b) in enumerate(zip(sequence, one_by_one, strict=True)):
        assert np.array_equal(a, b), k


@pytest.mark.parity
def test_a_turntable_through_frames_is_the_clis_sequence(vulkan, tmp_path):
    scene = _ball(tmp_path)
    with renderer.Session() as session:
        images = list(session.frames(scene, 5, orbit=120))
    for i, image in enumerate(images):
        assert np.array_equal(image, vulkan.render(scene.at_frame(i, 5, 120)).image), i


@pytest.mark.parity
def test_compare_stays_exact_for_an_updated_frame(tmp_path):
    prepared = renderer.prepare(_ball(tmp_path))
    prepared.update(poses={"ball": transforms.compose(transforms.rotate((1, 1, 0), 40), transforms.translate(
        (0.2, -0.1, 0.3))), "object1": transforms.translate((-0.5, 0.2, 0))}, camera={"eye": (0.4, 0.3, 2.8)})
    report = renderer.compare(prepared)
    assert report["equivalent"], report["stages"]


@pytest.mark.unit
@pytest.mark.parametrize("update, key, words", [
    ({"poses": {"bal": np.eye(4)}}, "poses['bal']", "did you mean 'ball'?"),
    ({"poses": {5: np.eye(4)}}, "poses[5]", "objects 0-1"),
    ({"poses": {"ball": np.eye(3)}}, "poses['ball']", "4x4 matrix"),
    ({"poses": {"ball": np.full((4, 4), np.nan)}}, "poses['ball']", "finite"),
    ({"poses": {"ball": np.zeros((4, 4))}}, "poses['ball']", "singular"),
    ({"poses": [np.eye(4)]}, "poses", "must be a dict"),
    ({"camera": {"eyes": (0, 0, 1)}}, "camera['eyes']", "did you mean 'eye'?"),
    ({"camera": {"eye": (0, 0, 0)}}, "camera", "coincide"),
    ({"camera": {"eye": (0, 0)}}, "camera['eye']", "3 finite numbers"),
    ({"camera": np.eye(4) * 2}, "camera", "last row 0 0 0 1"),
    ({"frame": -1}, "frame", "non-negative"),
])
def test_a_bad_update_is_an_error_at_the_callers_line_and_changes_nothing(tmp_path, update, key, words):
    prepared = renderer.prepare(_ball(tmp_path))
    before = prepared.scene
    with pytest.raises(InputError) as exc:
        prepared.update(**update)
    assert exc.value.key == key and words in str(exc.value)
    assert exc.value.file.endswith("test_per_frame.py")
    assert prepared.scene is before


@pytest.mark.unit
def test_an_update_takes_every_frame_number_from_0_and_any_finite_time(tmp_path):
    """docs/api.md: `frame` and `time` are what shaders see as frame.frame_info: the first frame is 0."""
    prepared = renderer.prepare(_ball(tmp_path))
    for frame, time in ((5, 2.5), (0, 0.0), (1, -1.5), (np.int64(2**31), np.float32(1e-3))):
        prepared.update(frame=frame, time=time)
        assert (prepared.scene.frame, prepared.scene.time) == (int(frame), float(time))


@pytest.mark.parity
def test_a_session_keeps_its_frames_across_calls(tmp_path, monkeypatch):
    """Session.frames and Session.render of the same prepared scene again, in any order, record no new frame
    after the first two (a sequence's two in flight), and stopping a sequence early leaves the session usable."""
    from renderer.vulkan import backend

    recorded = []
    real = backend.Frame._record
    monkeypatch.setattr(backend.Frame, "_record", lambda self, *a: (recorded.append(self), real(self, *a))[1])
    with renderer.Session() as session:
        prepared = renderer.prepare(_ball(tmp_path))
        first = session.render(prepared)
        for image in session.frames(prepared, 6):
            assert np.array_equal(image, first)
        assert len(recorded) == 2
        for _ in range(3):
            list(session.frames(prepared, 4))
            assert np.array_equal(session.render(prepared), first)
        for _ in session.frames(prepared, 10):
            break  # the frame still in flight is given up, the other kept
        assert np.array_equal(session.render(prepared), first)
        assert len(recorded) <= 3


@pytest.mark.parity
def test_a_session_keeps_no_frame_beyond_the_size_bound(tmp_path, monkeypatch):
    from renderer import api

    scene = _ball(tmp_path)
    with renderer.Session() as session:
        session.render(scene)
        assert len(session._frames) == 1
        monkeypatch.setattr(api, "KEEP_FRAME_BYTES", 48 * 40 * 4 - 1)  # one byte below this scene's target
        session.render(scene)
        assert session._frames == []
        list(session.frames(scene, 3))
        assert session._frames == []


@pytest.mark.parity
def test_a_refused_update_frees_the_kept_frame_and_the_session_renders_on(tmp_path, monkeypatch):
    from renderer.vulkan import backend

    destroyed = []
    real = backend.Frame.destroy
    monkeypatch.setattr(backend.Frame, "destroy", lambda self: (destroyed.append(self), real(self))[1])
    scene = _ball(tmp_path)
    with renderer.Session() as session:
        first = session.render(scene)
        kept = session._frames[-1]
        from dataclasses import replace

        far = replace(scene, objects=(replace(scene.objects[0], world_from_object=np.diag([1e9, 1e9, 1.0, 1.0])),
                                      scene.objects[1]))
        with pytest.raises(InputError, match="clip-space"):
            session.render(far)
        assert kept in destroyed and session._frames == []
        assert np.array_equal(session.render(scene), first)


@pytest.mark.unit
def test_frame_i_of_a_turntable_turns_the_eye_by_orbit_times_i_over_n():
    """docs/cli.md: `--frames N --orbit DEGREES` turns the camera about its up axis through the target; frame
    i is turned by DEGREES * i / N (so 360 degrees over N frames never repeats frame 0). Over generated
    cameras (a fresh seed each run): the eye keeps its height along up and its distance from the axis, and
    the turn between frame 0 and frame i is that angle (its cosine: the sense of the turn is not documented)."""
    seed = int.from_bytes(os.urandom(4), "little")
    print(f"seed {seed}")
    rng = np.random.default_rng(seed)
    for _ in range(20):
        eye, target, up = rng.uniform(-5, 5, (3, 3))
        axis = up / np.linalg.norm(up)
        offset = eye - target
        if np.linalg.norm(offset - (offset @ axis) * axis) < 0.5:
            continue  # an eye near the axis turns through too small a circle to measure the angle
        frames, orbit = int(rng.integers(2, 13)), float(rng.uniform(-720, 720))
        scene = parse_scene("[output]\nwidth = 4\nheight = 4\n[camera]\nprojection = 'perspective'\n"
                            f"eye = {eye.tolist()}\ntarget = {target.tolist()}\nup = {up.tolist()}\n"
                            "fov_y = 40\nnear = 0.1\nfar = 50\n", "scene.toml")

        def across(scene_at, target=target, axis=axis):
            offset = np.asarray(scene_at.camera.eye) - target
            return offset @ axis, offset - (offset @ axis) * axis

        height, first = across(scene)
        for i in range(frames):
            turned_height, turned = across(scene.at_frame(i, frames, orbit))
            assert turned_height == pytest.approx(height, abs=1e-9), seed
            assert np.linalg.norm(turned) == pytest.approx(np.linalg.norm(first), rel=1e-9), seed
            cosine = turned @ first / (np.linalg.norm(turned) * np.linalg.norm(first))
            assert cosine == pytest.approx(np.cos(np.radians(orbit * i / frames)), abs=1e-9), (seed, i, frames)


@pytest.mark.parity
@pytest.mark.parametrize("output", [{"background": (0.9, 0.1, 0.2, 1.0)}, {"width": 40}, {"height": 36}])
def test_a_kept_frame_is_not_reused_for_a_scene_with_another_output(tmp_path, output):
    """api.md: a Session keeps its last frame for "the next render of the same geometry and variant"; the same
    objects (the very meshes) under another [output] (another background, another size) are rendered with
    that output, as a fresh session renders them."""
    from dataclasses import replace

    scene = _ball(tmp_path)
    other = replace(scene, output=replace(scene.output, **output))
    with renderer.Session() as session:
        session.render(scene)
        got = session.render(other)
    with renderer.Session() as fresh:
        want = fresh.render(other)
    assert got.shape == want.shape == (other.output.height, other.output.width, 4)
    assert np.array_equal(got, want)
