"""Scenes built in code: a `SceneBuilder` records what the caller says, `build()` validates it into a `Scene`.

Modelled on pbrt-v4's BasicSceneBuilder: one call per scene entity (output, camera, render settings,
lights, materials, objects, the shaders table), each taking the keys of the scene format as keyword
arguments, with the same meaning, defaults and checks as a TOML file. `build()` hands the recorded
tables to `load.validate_scene`, the validation the TOML loader uses too, so a scene is accepted,
refused and explained the same way whichever way it was written. Errors name the caller's file and
line (the call that set the key) and the key path: `error: demo.py:14: objects[0].shading: ...`.

numpy arrays, tuples and numpy scalars are accepted where the format takes arrays and numbers; paths
(mesh files, shaders, twins, include directories) may be `pathlib.Path`s and are relative to
`base_dir` (default: the current directory when the builder was made).
"""

from __future__ import annotations

import copy
import os
import sys
from pathlib import Path

from ..errors import shown_path
from .load import validate_scene
from .model import Scene

_HERE = os.path.normcase(os.path.abspath(__file__))


def _caller() -> tuple[str, int]:
    """File and line of the first frame outside this module: the user's call."""
    frame = sys._getframe(1)
    while frame is not None and os.path.normcase(os.path.abspath(frame.f_code.co_filename)) == _HERE:
        frame = frame.f_back
    if frame is None:
        return "<code>", None
    name = frame.f_code.co_filename
    return (name if name.startswith("<") else shown_path(name)), frame.f_lineno


def _plain(value):
    """numpy arrays and scalars, tuples and paths -> the types TOML would have produced."""
    if hasattr(value, "tolist") and not isinstance(value, str | bytes):
        return _plain(value.tolist())
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    return value


class SceneBuilder:
    """Record a scene call by call; `build()` returns the validated `Scene` (or raises one InputError).

    Each call returns the builder, so calls chain:
    `SceneBuilder().output(width=64, height=48).camera(projection="perspective", eye=[0, 0, 4],
    target=[0, 0, 0], fov_y=40, near=0.1, far=10).object(mesh="sphere").build()`.
    """

    def __init__(self, base_dir: str | Path | None = None):
        self.base_dir = Path.cwd() if base_dir is None else Path(base_dir)
        self._data: dict = {}
        self._where: dict[tuple, tuple[str, int | None]] = {(): _caller()}

    # ------------------------------------------------------------ one call per entity

    def output(self, **keys) -> SceneBuilder:
        """[output]: width, height (required), background, samples, format."""
        return self._table("output", keys)

    def camera(self, **keys) -> SceneBuilder:
        """[camera]: projection (required), eye, target, up, fov_y, near, far, left/right/bottom/top for
        "orthographic"; "screen" takes no other key."""
        return self._table("camera", keys)

    def settings(self, **keys) -> SceneBuilder:
        """[render]: precision, cull, depth_test, reversed_z, camera_relative."""
        return self._table("render", keys)

    def shaders(self, **keys) -> SceneBuilder:
        """[shaders]: vertex, fragment, twin for every object naming none; defines (a dict), include (a list)."""
        return self._table("shaders", keys)

    def light(self, **keys) -> SceneBuilder:
        """One [[lights]] entry: type, position or direction, color, intensity, attenuation."""
        return self._append("lights", keys)

    def material(self, **keys) -> SceneBuilder:
        """One [[materials]] entry: name (required), ambient, diffuse, specular, shininess."""
        return self._append("materials", keys)

    def object(self, **keys) -> SceneBuilder:
        """One [[objects]] entry: mesh (a built-in or a file) with its parameters, or vertices (with colors,
        normals, indices, topology); name, material, shading, transform (a list of one-key dicts:
        {"translate": [x, y, z]}, {"scale": s}, {"rotate": {"axis": [...], "degrees": d}}, {"matrix": m});
        vertex, fragment, twin for custom shaders."""
        return self._append("objects", keys)

    # ------------------------------------------------------------ building

    def build(self, overrides: dict | None = None, defines: dict | None = None,
              include_dirs: list | None = None) -> Scene:
        """The validated Scene. `overrides` sets values by key path (as --set: {"camera.fov_y": 30}),
        `defines` and `include_dirs` add to the shaders table's (as -D and -I)."""
        file = self._where[()][0]
        return validate_scene(copy.deepcopy(self._data), file, self._locate, self.base_dir,
                              {k: _plain(v) for k, v in (overrides or {}).items()}, defines,
                              [os.fspath(d) for d in include_dirs or []])

    def _locate(self, path: tuple) -> tuple[str, int | None]:
        path = tuple(path)
        for cut in range(len(path), -1, -1):
            if path[:cut] in self._where:
                return self._where[path[:cut]]
        return self._where[()]

    def _table(self, name: str, keys: dict) -> SceneBuilder:
        where = _caller()
        table = self._data.setdefault(name, {})
        self._where.setdefault((name,), where)
        for key, value in keys.items():
            table[key] = _plain(value)
            self._where[(name, key)] = where
        return self

    def _append(self, name: str, keys: dict) -> SceneBuilder:
        entries = self._data.setdefault(name, [])
        path = (name, len(entries))
        self._where[path] = _caller()
        entries.append({key: _plain(value) for key, value in keys.items()})
        return self
