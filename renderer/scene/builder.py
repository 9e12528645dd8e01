"""Scenes built in code: a `SceneBuilder` records what the caller says, `build()` validates it into a `Scene`.

Modelled on pbrt-v4's BasicSceneBuilder: one call per scene entity (output, camera, render settings,
lights, materials, objects, the shaders table), each taking the keys of the scene format as keyword
arguments, with the same meaning, defaults and checks as a TOML file. `build()` hands the recorded
tables to `load.validate_scene`, the validation the TOML loader uses too, so a scene is accepted,
refused and explained the same way whichever way it was written. Errors name the caller's file and
line (the call that set the key) and the key path: `error: demo.py:14: objects[0].shading: ...`.

numpy arrays, tuples and numpy scalars are accepted where the format takes arrays and numbers; paths
(mesh files, shaders, twins, include directories) may be `pathlib.Path`s and are relative to
`base_dir` (default: the current directory when the builder was made). An object's geometry may be a
`trimesh.Trimesh` (`mesh=`) or numpy arrays (`vertices`, `normals`, `colors`, `indices`), kept as arrays
and checked whole, at the call that passed them; integer colors are 0-255, float colors 0-1. A value
that is none of these (a generator, a set, an object) is refused at its call.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import numpy as np

from ..errors import input_error, shown_path
from .load import KNOWN_KEYS, closest, color_array, index_array, number_array, validate_scene
from .model import Scene

_GEOMETRY_KEYS = ("vertices", "normals", "colors", "indices")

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


class _Refused(Exception):
    def __init__(self, message: str, where: tuple = ()):
        self.message, self.where = message, where


def _plain(value, where: tuple = ()):
    """numpy arrays and scalars, tuples and paths -> the types TOML would have produced; any other kind of
    value (a generator, a set, a complex number) raises _Refused naming where it sits."""
    if isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, np.generic):
        if isinstance(value, np.bool_):
            return bool(value)
        if isinstance(value, np.integer):
            return int(value)
        if isinstance(value, np.floating):  # float(longdouble): its .item() and .tolist() are longdoubles
            with np.errstate(over="ignore"):
                return float(value)
        raise _Refused(f"must be a number, not {type(value).__name__}", where)
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "biuf":
            raise _Refused(f"must be an array of numbers, not of {value.dtype}", where)
        return [_plain(v, where + (i,)) for i, v in enumerate(value)] if value.ndim else _plain(value[()], where)
    if isinstance(value, list | tuple):
        return [_plain(v, where + (i,)) for i, v in enumerate(value)]
    if isinstance(value, dict):
        return {str(k): _plain(v, where + (str(k),)) for k, v in value.items()}
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    kind = type(value).__name__
    hint = "; pass a list" if hasattr(value, "__iter__") else ""
    raise _Refused(f"must be a number, a string, a boolean, an array or a table, not {kind}{hint}", where)


def _copy(value):
    """The recorded tables copied for one build (validation fills them in); numpy arrays are shared: no
    step of validation writes them."""
    if isinstance(value, dict):
        return {k: _copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_copy(v) for v in value]
    return value


def _is_trimesh(value) -> bool:
    if isinstance(value, str | os.PathLike):
        return False
    return type(value).__module__.startswith("trimesh.") or (hasattr(value, "vertices") and hasattr(value, "faces"))


def _trimesh_keys(mesh) -> dict:
    """A trimesh.Trimesh -> vertices, indices, and its normals and colors when it has them: normals it
    loaded or was given (trimesh keeps those in its cache; none are computed here, the renderer computes
    its own as for any raw mesh), vertex colors, or face colors (each face's vertices then split)."""
    if not (hasattr(mesh, "vertices") and hasattr(mesh, "faces") and hasattr(mesh, "visual")):
        raise _Refused("must be one trimesh.Trimesh (for a trimesh.Scene: scene.dump(concatenate=True))")
    vertices = np.asarray(mesh.vertices)
    faces = np.asarray(mesh.faces)
    cache = getattr(getattr(mesh, "_cache", None), "cache", {})
    normals = cache.get("vertex_normals")
    normals = None if normals is None or len(normals) != len(vertices) else np.asarray(normals)
    kind = getattr(mesh.visual, "kind", None)
    colors = None
    if kind == "vertex":
        colors = np.asarray(mesh.visual.vertex_colors)
    elif kind == "face":
        if faces.ndim != 2 or faces.shape[1] != 3:
            raise _Refused(f"the trimesh's faces must be (F, 3), not of shape {faces.shape}")
        flat = faces.reshape(-1)
        if flat.size and (flat.min() < 0 or flat.max() >= len(vertices)):
            raise _Refused("the trimesh's faces index vertices it does not have")
        colors = np.repeat(np.asarray(mesh.visual.face_colors), 3, axis=0)
        vertices = vertices[flat]
        normals = None if normals is None else normals[flat]
        faces = np.arange(len(flat)).reshape(-1, 3)
    elif kind is not None:
        raise _Refused(f"the trimesh has {kind} visuals, which the renderer does not draw (mesh.visual = "
                       "mesh.visual.to_color() turns them into vertex colors)")
    keys = {"vertices": vertices, "indices": faces}
    if normals is not None:
        keys["normals"] = normals
    if colors is not None:
        keys["colors"] = colors
    return keys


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
        """[render]: precision, cull, depth_test, reversed_z, camera_relative, interpolation."""
        return self._table("render", keys)

    def shaders(self, **keys) -> SceneBuilder:
        """[shaders]: vertex, fragment, twin for every object naming none; defines (a dict), include (a list)."""
        return self._table("shaders", keys)

    def light(self, **keys) -> SceneBuilder:
        """One [[lights]] entry: type, position or direction, color, intensity, attenuation, name."""
        return self._append("lights", keys)

    def material(self, **keys) -> SceneBuilder:
        """One [[materials]] entry: name (required), ambient, diffuse, specular, shininess, diffuse_map and
        specular_map (a texture's name), opacity (0-1), blend ("alpha" or "add")."""
        return self._append("materials", keys)

    def texture(self, **keys) -> SceneBuilder:
        """One [[textures]] entry: name (required); file (a PNG), procedural ("checker": size, squares, colors)
        or texels (a numpy (H, W, 3 or 4) array: uint8 0-255, or floats 0-1); filter, wrap, srgb, mipmaps."""
        return self._append("textures", keys)

    def object(self, **keys) -> SceneBuilder:
        """One [[objects]] entry: mesh (a built-in or a file) with its parameters, or vertices (with colors,
        normals, indices, topology); name, material, shading, transform (a list of one-key dicts:
        {"translate": [x, y, z]}, {"scale": s}, {"rotate": {"axis": [...], "degrees": d}}, {"matrix": m});
        vertex, fragment, twin for custom shaders."""
        return self._append("objects", keys)

    # ------------------------------------------------------------ building

    def build(self, overrides: dict | None = None, defines: dict | None = None,
              include_dirs: list | None = None, *, _origin: tuple | None = None) -> Scene:
        """The validated Scene. `overrides` sets values by key path (as --set: {"camera.fov_y": 30}),
        `defines` and `include_dirs` add to the shaders table's (as -D and -I). Errors in these name the
        line of the call that passed them."""
        origin = _origin or _caller()
        overrides, defines, include_dirs = options(overrides, defines, include_dirs, origin)
        file = self._where[()][0]
        return validate_scene(_copy(self._data), file, self._locate, self.base_dir, overrides, defines,
                              include_dirs, origin)

    def to_toml(self, directory: str | Path | None = None) -> str:
        """The scene as the text of a TOML scene file that loads to the same scene (for a batch SPEC, or to
        keep). It is validated first (`build()`: what no file could hold is refused here, at this call);
        numpy geometry is written as arrays of numbers, exactly (a float64 as its shortest repr), integer
        colors as the 0-1 values they stand for; paths to meshes, shaders, twins and include folders are
        written relative to `directory`, the folder the file is to be saved in (default: `base_dir`)."""
        self.build(_origin=_caller())
        data = _copy(self._data)
        _relocate(data, self.base_dir, Path(self.base_dir if directory is None else directory))
        return toml_text(data)

    def _locate(self, path: tuple) -> tuple[str, int | None]:
        path = tuple(path)
        for cut in range(len(path), -1, -1):
            if path[:cut] in self._where:
                return self._where[path[:cut]]
        return self._where[()]

    def _table(self, name: str, keys: dict) -> SceneBuilder:
        where = _caller()
        _check_names(keys, (name,), name, where)
        plain = self._plain_keys(keys, (name,), where)
        table = self._data.setdefault(name, {})
        self._where.setdefault((name,), where)
        for key, value in plain.items():
            table[key] = value
            self._where[(name, key)] = where
        return self

    def _append(self, name: str, keys: dict) -> SceneBuilder:
        entries = self._data.setdefault(name, [])
        path = (name, len(entries))
        where = _caller()
        _check_names(keys, path, name, where)
        if name == "objects":
            keys = _object_geometry(keys, path, where)
        plain = self._plain_keys(keys, path, where)
        self._where[path] = where
        entries.append(plain)
        return self

    @staticmethod
    def _plain_keys(keys: dict, path: tuple, where: tuple) -> dict:
        plain = {}
        for key, value in keys.items():
            if isinstance(value, np.ndarray) and ((path[0] == "objects" and key in _GEOMETRY_KEYS)
                                                  or (path[0] == "textures" and key == "texels")):
                plain[key] = value  # checked whole by _object_geometry, validated as an array
                continue
            try:
                plain[key] = _plain(value, (key,))
            except _Refused as refused:
                raise input_error(refused.message, *where, _key(path + refused.where), TypeError) from None
            except RecursionError:
                raise input_error("nested too deeply", *where, _key(path + (key,))) from None
        return plain


_TABLE_ORDER = ("output", "camera", "render", "limits", "shaders", "lights", "materials", "objects")
_PATH_KEYS = ("vertex", "fragment", "twin")


def _relocate(data: dict, base_dir: Path, directory: Path):
    """Paths in `data` (relative to `base_dir`, or absolute) rewritten relative to `directory`: from the real
    paths of both, so that `..` in the result walks the folders the loader will walk."""
    from .meshes import MESH_FILE_SUFFIXES

    target = os.path.realpath(directory)

    def moved(value):
        if not isinstance(value, str):
            return value  # refused by build() already; kept as it is
        return os.path.relpath(os.path.realpath(os.path.join(base_dir, value)), target)

    shaders = data.get("shaders", {})
    for key in _PATH_KEYS:
        if key in shaders:
            shaders[key] = moved(shaders[key])
    if isinstance(shaders.get("include"), list):
        shaders["include"] = [moved(d) for d in shaders["include"]]
    for obj in data.get("objects", []):
        for key in _PATH_KEYS:
            if key in obj:
                obj[key] = moved(obj[key])
        mesh = obj.get("mesh")
        if isinstance(mesh, str) and Path(mesh).suffix.lower() in MESH_FILE_SUFFIXES:
            obj["mesh"] = moved(mesh)


def toml_text(data: dict) -> str:
    """Scene tables (TOML's types, numpy arrays among them) -> TOML text: tables, then arrays of tables."""
    lines: list[str] = []
    for name in sorted(data, key=lambda n: _TABLE_ORDER.index(n) if n in _TABLE_ORDER else len(_TABLE_ORDER)):
        section = data[name]
        entries = section if isinstance(section, list) else [section]
        for table in entries:
            lines.append(f"[[{_toml_key(name)}]]" if isinstance(section, list) else f"[{_toml_key(name)}]")
            lines += [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in table.items()]
            lines.append("")
    return "\n".join(lines)


def _toml_key(key: str) -> str:
    import re

    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else _toml_string(key)


def _toml_string(text: str) -> str:
    import json

    # JSON's escapes are TOML's, but for DEL, which TOML escapes too; astral characters kept as they are
    # (ensure_ascii would write surrogate pairs, which TOML refuses).
    return json.dumps(text, ensure_ascii=False).replace("\x7f", "\\u007f")


def _toml_value(value) -> str:
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        text = repr(value)  # the shortest text that reads back as this very float
        return text if any(c in text for c in ".en") else text + ".0"
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"no TOML form for {type(value).__name__}")  # _plain admits none of these


def _check_names(keys: dict, path: tuple, table: str, where: tuple):
    """A key the scene format does not have is refused at the call that passed it, with the key it most
    likely misspells (the table's known keys, as a TOML file's are hinted)."""
    known = KNOWN_KEYS[table]
    for key in keys:
        if key not in known:
            close = closest(key, [k for k in known if k not in keys])
            hint = f" (did you mean '{close}'?)" if close else f" (keys: {', '.join(known)})"
            raise input_error(f"unknown key{hint}", *where, _key(path + (key,)), TypeError)


def _key(path: tuple) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _object_geometry(keys: dict, path: tuple, where: tuple) -> dict:
    """An object's trimesh and numpy geometry, converted and checked whole at the call that passed it."""
    keys = dict(keys)

    def refuse(sub, message, python=ValueError):
        raise input_error(message, *where, _key(path + tuple(sub)), python)

    if _is_trimesh(keys.get("mesh")):
        if any(k in keys for k in ("vertices", "indices")):
            refuse(("vertices",), "an object has either `mesh` or `vertices`, not both")
        try:
            geometry = _trimesh_keys(keys.pop("mesh"))
        except _Refused as refused:
            refuse(("mesh",), refused.message, TypeError)
        for key, value in geometry.items():
            keys.setdefault(key, value)  # the caller's own normals or colors win
    arrays = {}
    for key in _GEOMETRY_KEYS:
        value = keys.get(key)
        if value is not None and not isinstance(value, list | tuple | str | dict) and hasattr(value, "__array__"):
            arrays[key] = np.array(value)  # a copy: the caller may go on changing theirs
    if not arrays:
        return keys
    def at(key):
        return lambda sub, message, python=ValueError: refuse((key, *sub), message, python)

    if "vertices" in arrays:
        arrays["vertices"] = number_array(arrays["vertices"], (3,), at("vertices"))
    if "normals" in arrays:
        arrays["normals"] = number_array(arrays["normals"], (3,), at("normals"))
    if "colors" in arrays:
        arrays["colors"] = color_array(arrays["colors"], at("colors"))
    if "indices" in arrays:
        topology = keys.get("topology", "triangle_list")
        width = {"triangle_list": 3, "line_list": 2}.get(topology) if isinstance(topology, str) else None
        vertices = keys.get("vertices")
        count = len(vertices) if isinstance(vertices, list | tuple | np.ndarray) else None
        if count is not None:
            arrays["indices"] = index_array(arrays["indices"], count, width, at("indices"))
    keys.update(arrays)
    return keys


def options(overrides, defines, include_dirs, origin: tuple) -> tuple[dict, dict, list]:
    """The API's and build()'s overrides, defines and include_dirs, checked: a dict, a dict, a list of
    paths; errors at `origin`, the caller's (file, line)."""
    def refuse(key, message, python=TypeError):
        raise input_error(message, *origin, key, python)

    if overrides is None:
        overrides = {}
    if not isinstance(overrides, dict):
        refuse("overrides", f"must be a dict of key path to value ({{'camera.fov_y': 30}}), not "
               f"{type(overrides).__name__}")
    plain = {}
    for name, value in overrides.items():
        if not isinstance(name, str):
            refuse("overrides", f"a key path is a string such as 'camera.fov_y', not {type(name).__name__}")
        try:
            plain[name] = _plain(value)
        except _Refused as refused:
            refuse(f"overrides[{name!r}]", refused.message)
    if defines is None:
        defines = {}
    if not isinstance(defines, dict):
        refuse("defines", f"must be a dict of macro name to value ({{'BANDS': 4}}), not {type(defines).__name__}")
    for name, value in defines.items():
        if not isinstance(name, str):
            refuse("defines", f"a macro name is a string, not {type(name).__name__}")
        if isinstance(value, bool) or not isinstance(value, int | float | str) or (
                isinstance(value, float) and not math.isfinite(value)):
            refuse(f"defines[{name!r}]", f"must be a string or a finite number, not {value!r}")
    if include_dirs is None:
        include_dirs = []
    if isinstance(include_dirs, str | os.PathLike) or not isinstance(include_dirs, list | tuple):
        refuse("include_dirs", f"must be a list of folder paths, not {type(include_dirs).__name__}")
    dirs = []
    for i, d in enumerate(include_dirs):
        if not isinstance(d, str | os.PathLike):
            refuse(f"include_dirs[{i}]", f"must be a path (a string or a pathlib.Path), not {type(d).__name__}")
        dirs.append(os.fspath(d))
    return plain, dict(defines), dirs
