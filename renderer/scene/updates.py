"""Per-frame updates: the next frame of a prepared scene, with another camera and other object poses.

Takes a validated `Scene` and the arguments of `PreparedScene.update` (renderer/scene/prepared.py):
`camera` as a dict of eye/target/up or a (4, 4) `view_from_world` matrix, `poses` as {object name or
index: (4, 4) world_from_object}, `frame` and `time` as the shaders see them. Hands on the `Scene` of
that frame. Each argument is checked, with errors naming the caller's line and the argument; the rest of
the scene is not validated again: meshes, materials, shading and lights are the prepared scene's. A pose
M gives the scene an object written with `transform = [{matrix = M}]` would have, bit for bit, and a
camera the scene with those keys written in [camera].
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..errors import input_error, python_caller
from . import transforms
from .model import Scene

CAMERA_KEYS = ("eye", "target", "up")
ARGUMENTS = ("camera", "poses", "frame", "time")  # PreparedScene.update's


def updated_scene(scene: Scene, camera=None, poses=None, frame=None, time=None) -> Scene:
    """`scene` with the given camera, poses, frame number and time; what is not given stays."""
    changes = {}
    if camera is not None:
        changes["camera"] = _camera(scene, camera)
    if poses is not None:
        changes["objects"] = _posed_objects(scene, poses)
    if frame is not None:
        integer = not isinstance(frame, bool) and isinstance(frame, int | np.integer)
        if not integer or frame < 0:
            _refuse("frame", f"must be a non-negative integer, not {frame!r}", ValueError if integer else TypeError)
        changes["frame"] = int(frame)
    if time is not None:
        number = not isinstance(time, bool) and isinstance(time, int | float | np.integer | np.floating)
        if not number or not math.isfinite(time):
            _refuse("time", f"must be a finite number of seconds, not {time!r}", ValueError if number else TypeError)
        changes["time"] = float(time)
    return replace(scene, **changes) if changes else scene


def _refuse(key: str, message: str, python: type = ValueError):
    raise input_error(message, *python_caller(), key=key, python=python)


def _matrix(value, key: str) -> np.ndarray:
    try:
        m = np.asarray(value)
    except Exception:  # a ragged list and the like
        m = None
    if m is None or m.dtype.kind not in "iuf" or m.shape != (4, 4):
        shown = f"a {m.dtype} array of shape {m.shape}" if m is not None else type(value).__name__
        _refuse(key, f"must be a 4x4 matrix of numbers (a numpy array or 4 rows of 4), not {shown}", TypeError)
    m = m.astype(np.float64)
    if not np.isfinite(m).all():
        _refuse(key, "must hold finite numbers")
    return m


def _camera(scene: Scene, camera):
    from .load import check_view_matrix

    current = scene.camera
    if current.projection == "screen":
        _refuse("camera", "the screen projection applies no camera transform")
    if isinstance(camera, dict):
        import difflib

        for name in camera:
            if name not in CAMERA_KEYS:
                close = difflib.get_close_matches(str(name), CAMERA_KEYS, n=1)
                hint = f" (did you mean '{close[0]}'?)" if close else f" (keys: {', '.join(CAMERA_KEYS)})"
                _refuse(f"camera[{name!r}]", f"unknown key{hint}", TypeError)
        if current.view is not None and not {"eye", "target"} <= set(camera):
            _refuse("camera", "this camera was given as view_from_world: give both eye and target")
        values = {}
        for name in CAMERA_KEYS:
            if name not in camera:
                continue
            try:
                v = np.asarray(camera[name]) if not isinstance(camera[name], str) else None
            except Exception:  # a ragged list and the like
                v = None
            numbers = v is not None and v.dtype.kind in "iuf"
            if not numbers or v.shape != (3,) or not np.isfinite(v).all():
                _refuse(f"camera[{name!r}]", f"must be 3 finite numbers, not {camera[name]!r}",
                        ValueError if numbers else TypeError)
            values[name] = tuple(float(c) for c in v)
        updated = replace(current, view=None, **values)
        try:
            updated.view_from_world()
        except ValueError as exc:
            _refuse("camera", str(exc))
        return updated
    m = _matrix(camera, "camera")

    def error(message):
        _refuse("camera", f"a view_from_world matrix {message}")

    return replace(current, view=check_view_matrix(m, error))


def _posed_objects(scene: Scene, poses) -> tuple:
    if not isinstance(poses, dict):
        _refuse("poses", f"must be a dict of object name (or index) to a 4x4 world_from_object matrix, not "
                f"{type(poses).__name__}", TypeError)
    if scene.camera.projection == "screen" and poses:
        _refuse("poses", "the screen projection applies no transforms")
    names = {obj.name: i for i, obj in enumerate(scene.objects)}
    objects = list(scene.objects)
    for which, pose in poses.items():
        key = f"poses[{which!r}]"
        if isinstance(which, int | np.integer) and not isinstance(which, bool):
            if not 0 <= which < len(objects):
                _refuse(key, f"the scene has objects 0-{len(objects) - 1}")
            index = int(which)
        elif isinstance(which, str):
            if which not in names:
                import difflib

                close = difflib.get_close_matches(which, list(names), n=1)
                hint = f" (did you mean '{close[0]}'?)" if close else f" (objects: {', '.join(names)})"
                _refuse(key, f"the scene has no object named '{which}'{hint}")
            index = names[which]
        else:
            _refuse(key, f"an object is named by a string or an index, not {type(which).__name__}", TypeError)
        m = _matrix(pose, key)
        if abs(np.linalg.det(m[:3, :3])) < 1e-300:
            _refuse(key, "the upper 3x3 is singular (normals cannot be transformed)")
        objects[index] = replace(objects[index], world_from_object=transforms.compose(m))
    return tuple(objects)
