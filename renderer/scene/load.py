"""Scene loading: a TOML file in, a validated `Scene` out.

Every key is checked for type, range and spelling; anything wrong raises one
`InputError` naming the file, the line and the key (`objects[1].shading`). Mesh
files are read here too, so a missing or broken mesh is reported against the scene
line that names it. The result is the neutral model of `renderer.scene.model`.
"""

from __future__ import annotations

import copy
import math
import re
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np

from .. import files
from ..errors import InputError, input_error, shown_path
from . import meshes, samplers, transforms
from . import textures as texture_images
from .locate import KeyLines
from .model import (
    BLEND_MODES,
    CULL_MODES,
    DEFAULT_MATERIAL,
    FORMATS,
    INTERPOLATIONS,
    LIT_SHADINGS,
    MAX_LIGHTS,
    PRECISIONS,
    PROJECTIONS,
    SHADINGS,
    TEXTURE_FILTERS,
    TEXTURE_WRAPS,
    Camera,
    CustomShader,
    Light,
    Material,
    Origin,
    Output,
    RenderSettings,
    Scene,
    SceneObject,
    Texture,
)

MAX_DIMENSION = 16384  # Vulkan backend re-checks against the device's maxImageDimension2D
MAX_ATTACHMENT_BYTES = 4 << 30  # all render targets of one frame; beyond this is not a sane offscreen render
_BYTES_PER_PIXEL = {"rgba8": 4, "rgba16f": 8, "rgba32f": 16}
_MISSING = object()
# The geometry budget ([limits]): one plane at its maximum subdivisions (2 x 4096^2 triangles) fits, two
# do not (they took 4.5 GB). Bytes: the meshes' own arrays and what each draw prepares per vertex.
MAX_TRIANGLES = 1 << 25
MAX_GEOMETRY_BYTES = 4 << 30
_PREPARED_BYTES_PER_VERTEX = 2 * 3 * 8  # world positions and normals, float64

# Every key of every table of the scene format, by table: a misspelled key is hinted from here (not only
# from the keys this scene's table happened to read), and `_Table.take` refuses to read a key missing here.
# The builder checks its calls' keys against the same table.
KNOWN_KEYS: dict[str, tuple[str, ...]] = {
    "scene": ("output", "camera", "render", "limits", "lights", "textures", "materials", "shaders", "objects"),
    "output": ("width", "height", "background", "samples", "format"),
    "camera": ("projection", "eye", "target", "up", "fov_y", "near", "far", "left", "right", "bottom", "top",
               "view_from_world"),
    "render": ("precision", "cull", "depth_test", "reversed_z", "camera_relative", "interpolation"),
    "limits": ("triangles", "geometry_bytes"),
    "lights": ("name", "type", "position", "direction", "attenuation", "color", "intensity"),
    "textures": ("name", "file", "procedural", "texels", "size", "squares", "colors", "filter", "wrap", "srgb",
                 "mipmaps"),
    "materials": ("name", "ambient", "diffuse", "specular", "shininess", "diffuse_map", "specular_map", "opacity",
                  "blend"),
    "shaders": ("vertex", "fragment", "twin", "defines", "include"),
    "objects": ("name", "mesh", "vertices", "colors", "normals", "texcoords", "indices", "topology", "shading",
                "material",
                "transform", "vertex", "fragment", "twin",
                *dict.fromkeys(k for params in meshes.BUILTIN_PARAMETERS.values() for k in params)),
    "transform": ("translate", "rotate", "scale", "matrix"),
    "rotate": ("axis", "degrees"),
}


# The origin of options given on the command line (-D, -I, --set): their errors name it, and the options as typed.
COMMAND_LINE = ("command line", None)


def load_scene(path: str | Path, overrides: dict | None = None, defines: dict | None = None,
               include_dirs: list | None = None, options_origin: tuple = COMMAND_LINE) -> Scene:
    """Read and validate the scene at `path`.

    `overrides` replaces values by dotted key path (--set); `defines` and `include_dirs` add to the
    [shaders] table's (-D, -I); their errors name `options_origin`."""
    path = Path(path)
    shown = str(path)
    try:
        # Regular files only, within a size limit: a FIFO would block, /dev/zero would fill memory.
        text = files.read_regular(path, "scene").decode("utf-8")
    except FileNotFoundError:
        raise InputError("scene file not found", file=shown) from None
    except OSError as exc:
        raise InputError(f"cannot read scene file: {files.refusal(exc)}", file=shown) from None
    except UnicodeDecodeError as exc:
        raise InputError(f"cannot read scene file: not UTF-8 text ({exc.reason} at byte {exc.start})",
                         file=shown) from None
    return parse_scene(text, shown, base_dir=path.parent, overrides=overrides, defines=defines,
                       include_dirs=include_dirs, options_origin=options_origin)


def parse_scene(text: str, file: str = "<scene>", base_dir: Path | None = None,
                overrides: dict | None = None, defines: dict | None = None,
                include_dirs: list | None = None, options_origin: tuple = COMMAND_LINE,
                override_origins: dict | None = None) -> Scene:
    data = parse_toml(text, file)
    lines = KeyLines(text)
    return validate_scene(data, file, lambda path: (file, lines.line_of(path)), base_dir, overrides, defines,
                          include_dirs, options_origin, override_origins)


def parse_toml(text: str, file: str) -> dict:
    """TOML text -> its tables, or one InputError at `file` and the line tomllib names (scenes, SPECs)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        message = str(exc)
        match = re.search(r"\(at line (\d+), column \d+\)", message)
        line = int(match.group(1)) if match else None
        message = re.sub(r"\s*\(at line \d+, column \d+\)", "", message)
        raise InputError(f"malformed TOML: {message}", file=file, line=line) from None
    except RecursionError:
        raise InputError("malformed TOML: arrays or tables nested too deeply", file=file) from None
    except ValueError as exc:  # an integer of more than 4,300 digits (Python's conversion limit)
        message = "an integer has more than 4,300 digits" if "digits" in str(exc) else str(exc)
        raise InputError(f"malformed TOML: {message}", file=file) from None


def validate_scene(data: dict, file: str, locate, base_dir: Path | None = None, overrides: dict | None = None,
                   defines: dict | None = None, include_dirs: list | None = None,
                   options_origin: tuple = COMMAND_LINE, override_origins: dict | None = None) -> Scene:
    """The one validation of every scene, whoever wrote it: `data` holds TOML's types (tables as dicts,
    arrays as lists), `locate(key_path) -> (file, line)` says where each key was written, for errors
    and origins. parse_scene (TOML text) and SceneBuilder (code) are its two clients. `data` is
    modified by `overrides`: pass a copy you want to keep. `options_origin` is the (file, line) errors in
    overrides, defines and include_dirs name: the command line, or the Python call that passed them;
    `override_origins` names another for some overrides (dotted key -> (file, line): a batch SPEC's line)."""
    ctx = _Context(file, locate, base_dir or Path("."))
    ctx.options_origin = options_origin
    for dotted, value in (overrides or {}).items():
        origin = tuple((override_origins or {}).get(dotted, options_origin))
        path = _apply_override(data, dotted, value, origin)
        ctx.overridden.append(path)
        ctx.override_origins[path] = origin
    scene = _build_scene(ctx, data)
    if defines or include_dirs:
        merged = dict(scene.defines)
        # From the command line an option is named as typed (-D NAME, -I DIR); from Python (an origin at the
        # caller's line) by its argument's key, as the call wrote it.
        python = tuple(options_origin) != COMMAND_LINE
        for name, value in (defines or {}).items():
            merged[_check_define(name, value, None, options_origin, python)] = str(value)
        dirs = list(scene.include_dirs)
        for i, d in enumerate(include_dirs or []):
            if not _is_dir(Path(d)):
                if python:
                    raise InputError(f"not a directory: {d}", *options_origin, key=f"include_dirs[{i}]")
                raise InputError(f"-I {d}: not a directory", *options_origin)
            dirs.append(Path(d).resolve())
        scene = replace(scene, defines=tuple(sorted(merged.items())), include_dirs=tuple(dirs))
    _check_shader_includes(scene, base_dir)
    return scene


def _is_dir(path: Path) -> bool:
    try:
        return path.is_dir()
    except (OSError, ValueError):  # a name too long, a NUL byte
        return False


def _check_shader_includes(scene: Scene, base_dir: Path | None):
    """What custom shaders #include, before glslang reads it: glslang would block forever on a FIFO and
    expand a cycle until the timeout, and an include may reach only the scene's folder, the shaders' own
    folders, the include folders ([shaders] include, -I) and the project's headers."""
    project_shaders = Path(__file__).resolve().parent.parent.parent / "shaders"  # as renderer/vulkan/spirv.py
    sources = [source for obj in scene.objects if obj.shader is not None
               for source in (obj.shader.vertex, obj.shader.fragment) if source is not None]
    roots = [Path(base_dir or "."), *scene.include_dirs, project_shaders, *(Path(s).parent for s in sources)]
    checked: set = set()
    for source in sources:
        # The search glslang makes: the user's file is included by the wrapper through -I its folder.
        files.check_includes(source, [Path(source).parent, *scene.include_dirs, project_shaders], checked, roots)


def _check_define(name: str, value, ctx_error, origin: tuple = COMMAND_LINE, python: bool = False) -> str:
    message = None
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name) or name.startswith(("SHADING_", "HAS_", "GL_")):
        message = f"'{name}' is not a usable macro name (letters, digits, _; not SHADING_*, HAS_*, GL_*)"
    elif isinstance(value, str) and not (value.isascii() and value.isprintable()):
        message = f"the value {value!r} is not printable ASCII (GLSL source is ASCII)"
    if message is not None:
        if ctx_error is None:
            if python:
                raise InputError(message, *origin, key=f"defines[{name!r}]")
            raise InputError(f"-D {name}: {message}", *origin)
        ctx_error(message)
    return name


class _Context:
    def __init__(self, file: str, locate, base_dir: Path):
        self.file = file
        self.locate = locate  # key path -> (file, line) where it was written
        self.base_dir = base_dir
        self.overridden: list[tuple] = []  # key paths set on the command line (--set, --width, ...)
        self.options_origin: tuple = COMMAND_LINE  # or the Python call that passed the overrides
        self.override_origins: dict[tuple, tuple] = {}  # key path of an override -> where it was given
        self._meshes: dict = {}  # one build or read per distinct mesh of the scene
        self.output_format = "rgba8"  # [output] format, once read: what range a vertex color may have
        self.max_triangles = MAX_TRIANGLES  # [limits] (_build_limits)
        self.max_geometry_bytes = MAX_GEOMETRY_BYTES
        self._triangles = 0
        self._geometry_bytes = 0

    def charge_geometry(self, path: tuple, triangles: int, vertices: int, mesh_bytes: int):
        """Count one object's geometry against [limits] before it is built: `mesh_bytes` for its mesh
        (0 when shared with an earlier object), and per object the world-space positions and normals
        its draw prepares."""
        self._triangles += triangles
        self._geometry_bytes += mesh_bytes + vertices * _PREPARED_BYTES_PER_VERTEX
        if self._triangles > self.max_triangles:
            self.error(path + ("mesh",), f"the scene's geometry reaches {self._triangles:,} triangles here, over "
                       f"the limit of {self.max_triangles:,} (raise it with [limits] triangles = N, or "
                       "--set limits.triangles=N)")
        if self._geometry_bytes > self.max_geometry_bytes:
            self.error(path + ("mesh",), f"the scene's geometry reaches {files.size_text(self._geometry_bytes)} "
                       f"here, over the limit of {files.size_text(self.max_geometry_bytes)} (raise it with "
                       "[limits] geometry_bytes = N, or --set limits.geometry_bytes=N)")

    def has_mesh(self, key) -> bool:
        return key in self._meshes

    def shared_mesh(self, key, make) -> meshes.Mesh:
        """The mesh `key` names, made once per scene: 34,000 teapots in a 1 MB scene read the OBJ 34,000
        times (289 s). Objects get their own Mesh sharing the arrays, which are read-only so that no
        object can change another's geometry."""
        if key not in self._meshes:
            mesh = make()
            for array in (mesh.positions, mesh.normals, mesh.colors, mesh.indices, mesh.texcoords):
                if array is not None:
                    array.setflags(write=False)
            self._meshes[key] = mesh
        return copy.copy(self._meshes[key])  # a shallow copy: dataclasses.replace costs 5x more

    def error(self, path: tuple, message: str, python: type = ValueError):
        """Raise the InputError at `path`: also a ValueError, or a TypeError for a value of the wrong type."""
        path = tuple(path)
        given = next((o for o in self.overridden if path[:len(o)] == o), None)
        if given is not None:
            file, line = self.override_origins.get(given, self.options_origin)
        else:
            file, line = self.locate(path)
        raise input_error(message, file, line, _dotted(path), python)

    def origin(self, path: tuple) -> Origin:
        return Origin(*self.locate(path))


def _dotted(path: tuple) -> str:
    out = ""
    for part in path:
        if isinstance(part, str) and len(part) > 64:  # echo a key, not a megabyte
            part = f"{part[:40]}...({len(part)} characters)"
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else part)
    return out


def _apply_override(data: dict, dotted: str, value, origin: tuple = COMMAND_LINE) -> tuple:
    """Set `value` at the dotted key path (`materials.0.shininess`, `objects.ball.transform`: an entry of
    an array of tables by index or by its `name`) before validation; return the path, names as indices."""
    if not isinstance(dotted, str):
        raise input_error(f"an override's key is a dotted key path string, not {_type_name(dotted)}", *origin,
                          python=TypeError)
    parts: list = [int(p) if p.isdigit() else p for p in dotted.split(".")]
    if not dotted or any(p == "" for p in parts):
        raise input_error(f"--set {dotted}: not a key path", *origin)
    node = data
    for i, part in enumerate(parts[:-1]):
        nxt = parts[i + 1]
        if isinstance(node, list):
            parts[i] = part = _element_index(node, part, parts[:i], dotted, origin)
            node = node[part]
        elif isinstance(node, dict):
            node = node.setdefault(part, [] if isinstance(nxt, int) else {})
        else:
            raise input_error("this key holds a value, not a table", *origin, key=dotted)
    if isinstance(node, list):
        parts[-1] = _element_index(node, parts[-1], parts[:-1], dotted, origin)
    if not isinstance(node, list | dict):
        raise input_error("this key holds a value, not a table", *origin, key=dotted)
    node[parts[-1]] = value
    return tuple(parts)


_DEFAULT_NAMES = {("objects",): "object", ("lights",): "light"}  # the names of entries given none (below)


def _element_index(entries: list, part, above: list, dotted: str, origin: tuple) -> int:
    """The index of the entry `part` (an index, or the `name` an entry was given) of an array of tables."""
    if isinstance(part, int) or not entries:
        if not isinstance(part, int) or part >= len(entries):
            raise input_error(f"the scene has no element {part} here", *origin, key=dotted)
        return part
    names = [e.get("name") if isinstance(e, dict) else None for e in entries]
    if part in names:
        return names.index(part)
    prefix = _DEFAULT_NAMES.get(tuple(above))
    if prefix is not None:  # an unnamed entry answers to the name the loader gives it (object0, light1, ...)
        names = [f"{prefix}{i}" if n is None else n for i, n in enumerate(names)]
        if part in names:
            return names.index(part)
    section = ".".join(str(p) for p in above) or "this array"
    known = [n for n in names if isinstance(n, str)]
    listed = ", ".join(f"'{n}'" for n in known) if known else "none has a name"
    raise input_error(f"{section} has no entry named '{part}' ({listed}; or an index 0-{len(entries) - 1})"
                      f"{_suggest(part, known)}", *origin, key=dotted)


class _Table:
    """One TOML table being validated: `take` each known key, then `finish` rejects the rest."""

    def __init__(self, ctx: _Context, data, path: tuple, known: tuple[str, ...]):
        self.ctx = ctx
        self.path = path
        self.known = known  # every key this kind of table has (KNOWN_KEYS): what a misspelling is hinted from
        if not isinstance(data, dict):
            ctx.error(path, f"must be a table, not {_type_name(data)}", TypeError)
        self.data = data
        self.taken: set[str] = set()
        # An unknown key first: a misspelled required key (`widht`) or one read with has() (`materal`)
        # would otherwise be reported as missing, or its table refused for what the key was to say.
        for key in data:
            if key not in known:
                # The likeliest key the table lacks; failing one, a key it holds (`--set output.widht=3` on a
                # scene that sets width: the key meant is the one already there).
                hint = (_suggest(key, [k for k in known if k not in data])
                        or _suggest(key, [k for k in known if k in data]))
                ctx.error(path + (key,), f"unknown key{hint}", TypeError)

    def has(self, key: str) -> bool:
        self._known(key)
        return key in self.data

    def _known(self, key: str):
        if key not in self.known:  # a key read but missing from KNOWN_KEYS: it could not be hinted
            raise AssertionError(f"{_dotted(self.path) or 'the top level'}: '{key}' is read but not in its "
                                 "table of known keys")

    def take(self, key: str, kind: str, default=_MISSING, choices=None, minimum=None, maximum=None,
             above=None, below=None):
        self._known(key)
        self.taken.add(key)
        path = self.path + (key,)
        if key not in self.data:
            if default is _MISSING:
                self.ctx.error(path, "required key is missing")
            return default
        value = _check_kind(self.ctx, path, self.data[key], kind)
        if choices is not None and value not in choices:
            hint = _suggest(value, choices)
            self.ctx.error(path, f"{_shown(value)} is not one of {', '.join(map(str, choices))}{hint}")
        for v in np.ravel(value) if kind.startswith("vec") else [value]:
            if minimum is not None and v < minimum:
                self.ctx.error(path, f"must be >= {minimum}, got {v}")
            if maximum is not None and v > maximum:
                self.ctx.error(path, f"must be <= {maximum}, got {v}")
            if above is not None and not v > above:
                self.ctx.error(path, f"must be > {above}, got {v}")
            if below is not None and not v < below:
                self.ctx.error(path, f"must be < {below}, got {v}")
        return value

    def reject(self, key: str, why: str):
        self._known(key)
        if key in self.data:
            self.ctx.error(self.path + (key,), why)
        self.taken.add(key)

    def finish(self):
        for key in self.data:
            if key not in self.taken:  # a key of this table (unknown ones are refused first) that does not apply
                self.ctx.error(self.path + (key,), "this key does not apply here", TypeError)


def closest(word, choices) -> str | None:
    """The choice `word` most likely misspells, or None: the fewest edits (insert, delete, substitute, swap
    two neighbours), at most a third of the choice's length (at least 1); ties go to difflib's likeness."""
    import difflib

    word = str(word)
    best, best_key = None, None
    for choice in dict.fromkeys(str(c) for c in choices):
        edits = edit_distance(word, choice)
        if edits > max(1, len(choice) // 3):
            continue
        key = (edits, -difflib.SequenceMatcher(None, word, choice).ratio())
        if best_key is None or key < best_key:
            best, best_key = choice, key
    if best is None:  # no near spelling: difflib's looser likeness (a word spelled another way)
        close = difflib.get_close_matches(word, [str(c) for c in choices], n=1)
        best = close[0] if close else None
    return best


def edit_distance(a: str, b: str) -> int:
    """Optimal string alignment distance: inserts, deletes, substitutions and swaps of neighbours."""
    if abs(len(a) - len(b)) > 8:  # far apart: not a misspelling; spare the quadratic table
        return abs(len(a) - len(b))
    previous2, previous = None, list(range(len(b) + 1))
    for i in range(1, len(a) + 1):
        row = [i] + [0] * len(b)
        for j in range(1, len(b) + 1):
            row[j] = min(previous[j] + 1, row[j - 1] + 1, previous[j - 1] + (a[i - 1] != b[j - 1]))
            if i > 1 and j > 1 and a[i - 1] == b[j - 2] and a[i - 2] == b[j - 1]:
                row[j] = min(row[j], previous2[j - 2] + 1)
        previous2, previous = previous, row
    return previous[-1]


def _suggest(word, choices) -> str:
    if not isinstance(word, str):  # a number is not a misspelling (3 for samples 1 or 4)
        return ""
    close = closest(word, choices)
    return f" (did you mean '{close}'?)" if close else ""


def _shown(value) -> str:
    """A value as a message quotes it: a string in quotes, a number as written."""
    return f"'{value}'" if isinstance(value, str) else str(value)


def _type_name(value) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "an array",
            dict: "a table"}.get(type(value), type(value).__name__)


def _check_number(ctx, path, value) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        ctx.error(path, f"must be a number, not {_type_name(value)}", TypeError)
    try:
        number = float(value)
    except OverflowError:  # an integer beyond float64's range (~1.8e308)
        ctx.error(path, f"must be finite, got an integer of {len(str(abs(value)))} digits (too large for a number)")
    if not math.isfinite(number):
        ctx.error(path, f"must be finite, got {value}")
    return number


def _check_kind(ctx: _Context, path: tuple, value, kind: str):
    if kind in ("str", "path"):
        if not isinstance(value, str):
            ctx.error(path, f"must be a string, not {_type_name(value)}", TypeError)
        if kind == "path" and "\0" in value:  # TOML spells it "\u0000"; no file system can
            ctx.error(path, "a path cannot hold a NUL byte")
        return value
    if kind == "bool":
        if not isinstance(value, bool):
            ctx.error(path, f"must be true or false, not {_type_name(value)}", TypeError)
        return value
    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            ctx.error(path, f"must be an integer, not {_type_name(value)}", TypeError)
        return value
    if kind == "float":
        return _check_number(ctx, path, value)
    if kind in ("vec3", "vec4"):
        n = int(kind[-1])
        if not isinstance(value, list) or len(value) != n:
            ctx.error(path, f"must be an array of {n} numbers")
        return tuple(_check_number(ctx, path + (i,), v) for i, v in enumerate(value))
    if kind == "array":  # a list, or from the builder a numpy array of geometry
        if not isinstance(value, list | np.ndarray):
            ctx.error(path, f"must be an array, not {_type_name(value)}", TypeError)
        return value
    if kind == "list":
        if not isinstance(value, list):
            ctx.error(path, f"must be an array, not {_type_name(value)}", TypeError)
        return value
    raise AssertionError(kind)


def number_array(value: np.ndarray, widths: tuple[int, ...], error) -> np.ndarray:
    """A numpy array of any integer or float dtype, (N, width) -> float64, finite; `error(subpath, message,
    python)` raises (the scene's error at the key, or the builder's at its call)."""
    if value.dtype.kind not in "iuf":
        error((), f"must be an array of numbers, not of {value.dtype}", TypeError)
    if value.ndim != 2 or value.shape[1] not in widths or len(value) == 0:
        error((), f"must be a non-empty (N, {' or '.join(map(str, widths))}) array, not of shape {value.shape}")
    with np.errstate(over="ignore", invalid="ignore"):  # a longdouble beyond float64 becomes inf: refused
        out = value.astype(np.float64)
    bad = ~np.isfinite(out)
    if bad.any():
        i, j = (int(k) for k in np.argwhere(bad)[0])
        error((i, j), f"must be finite, got {value[i, j]}")
    return out


def color_array(value: np.ndarray, error) -> np.ndarray:
    """Colors (N, 3 or 4) -> float64: an integer dtype (uint8, as trimesh keeps colors) holds 0-255, refused
    outside it and scaled to 0-1 (not clamped to white); a float dtype is taken as a list is (the shader's
    values: 0-1 on rgba8, beyond it on the float formats)."""
    rows = number_array(value, (3, 4), error)
    if value.dtype.kind not in "iu":
        return rows
    bad = (rows < 0) | (rows > 255)
    if bad.any():
        i, j = (int(k) for k in np.argwhere(bad)[0])
        error((i, j), f"must be within 0 and 255 (an array of {value.dtype} holds 0-255 integers), got "
              f"{value[i, j]}")
    return rows / 255.0


def index_array(value: np.ndarray, n: int, width: int | None, error) -> np.ndarray:
    """Indices as a flat (K,) or, for a list topology, a (F, width) numpy array of any integer dtype (or
    floats holding whole numbers) -> uint32, each checked against the vertex count `n`."""
    if value.dtype.kind not in "iuf":
        error((), f"must be an array of integers, not of {value.dtype}", TypeError)
    if value.ndim == 2 and width is not None and value.shape[1] == width:
        flat = value.reshape(-1)
    elif value.ndim == 1:
        flat = value
    else:
        rows = f"(K,) or (F, {width}) array" if width else "(K,) array (rows are for triangle_list and line_list)"
        error((), f"must be a {rows}, not of shape {value.shape}")
    where = (lambda k: divmod(int(k), width)) if value.ndim == 2 else (lambda k: (int(k),))
    if value.dtype.kind == "f":
        with np.errstate(invalid="ignore"):
            bad = ~np.isfinite(flat) | (flat != np.floor(flat))
        if bad.any():
            k = int(np.argmax(bad))
            error(where(k), f"must be an integer, got {flat[k]}")
    bad = (flat < 0) | (flat >= n)
    if bad.any():
        k = int(np.argmax(bad))
        error(where(k), f"index {flat[k]} is out of range for {n} vertices")
    return flat.astype(np.uint32)


def _array_error(ctx: _Context, path: tuple):
    return lambda sub, message, python=ValueError: ctx.error(path + tuple(sub), message, python)


def _number_rows(ctx: _Context, path: tuple, rows, widths: tuple[int, ...]) -> np.ndarray:
    """An array of equal-length number arrays -> float64 (N, width); every element checked."""
    if isinstance(rows, np.ndarray):  # from the builder: numpy arrays are checked whole
        return number_array(rows, widths, _array_error(ctx, path))
    if not isinstance(rows, list) or not rows:
        ctx.error(path, "must be a non-empty array of arrays")
    width = None
    for i, row in enumerate(rows):
        if not isinstance(row, list) or len(row) not in widths or (width is not None and len(row) != width):
            want = " or ".join(str(w) for w in widths) if width is None else f"{width} numbers, as row 0 has"
            ctx.error(path + (i,), f"must be an array of {want}" + (" numbers" if width is None else ""))
        width = len(row)
        for j, v in enumerate(row):
            _check_number(ctx, path + (i, j), v)
    return np.asarray(rows, dtype=np.float64)


# ---------------------------------------------------------------- sections


def _build_scene(ctx: _Context, data: dict) -> Scene:
    top = _Table(ctx, data, (), KNOWN_KEYS["scene"])
    output = _build_output(ctx, _section(top, "output", required=True))
    ctx.output_format = output.format
    camera = _build_camera(ctx, _section(top, "camera", required=True))
    render = _build_render(ctx, _section(top, "render"))
    if render.reversed_z and camera.projection == "screen":
        ctx.error(("render", "reversed_z"), "the screen projection takes depth as given; reversed_z does not apply")
    _build_limits(ctx, _section(top, "limits"))
    lights = tuple(_build_light(ctx, t, ("lights", i)) for i, t in enumerate(_array(top, "lights")))
    if len(lights) > MAX_LIGHTS:
        ctx.error(("lights", MAX_LIGHTS), f"{len(lights)} lights; the shaders support at most {MAX_LIGHTS}")
    texture_list = [_build_texture(ctx, t, ("textures", i)) for i, t in enumerate(_array(top, "textures"))]
    textures: dict[str, Texture] = {}
    for i, tex in enumerate(texture_list):
        if tex.name in textures:
            ctx.error(("textures", i, "name"), f"texture '{tex.name}' is defined twice")
        textures[tex.name] = tex
    materials = tuple(_build_material(ctx, t, ("materials", i), textures)
                      for i, t in enumerate(_array(top, "materials")))
    shader_defaults, defines, include_dirs = _build_shaders(ctx, _section(top, "shaders"))
    by_name: dict[str, Material] = {}
    for i, m in enumerate(materials):
        if m.name in by_name:
            ctx.error(("materials", i, "name"), f"material '{m.name}' is defined twice")
        by_name[m.name] = m
    objects = tuple(_build_object(ctx, t, ("objects", i), by_name, camera, i, shader_defaults, textures)
                    for i, t in enumerate(_array(top, "objects")))
    for section, entries in (("lights", lights), ("objects", objects)):
        _check_unique_names(ctx, section, [e.name for e in entries])
    top.finish()
    return Scene(ctx.file, output, camera, lights, materials, objects, render, defines, include_dirs)


def _check_unique_names(ctx: _Context, section: str, names: list[str]):
    """Overrides and per-frame updates address lights and objects by name: one name, one entry (an
    unnamed entry is called light3 / object3 by its index, and a written name may not take that)."""
    first: dict[str, int] = {}
    for i, name in enumerate(names):
        if name in first:
            ctx.error((section, i, "name"), f"the name '{name}' is taken by {section}[{first[name]}]; "
                      f"each of the {section} needs a name of its own")
        first[name] = i


_SHADER_KEYS = ("vertex", "fragment", "twin")


def _shader_file(ctx: _Context, t: _Table, key: str) -> Path | None:
    if not t.has(key):
        t.taken.add(key)
        return None
    value = t.take(key, "path")
    try:
        path = (ctx.base_dir / value).resolve()
    except (OSError, ValueError, RuntimeError) as exc:
        ctx.error(t.path + (key,), f"{value}: {exc}")
    if key == "twin" and path.suffix != ".py":
        ctx.error(t.path + (key,), "a numpy twin is a Python file (.py)")
    if key != "twin" and any(ch in path.name for ch in '"\\\n'):
        # The wrapper #includes the file by name (renderer/vulkan/spirv.py); its folder may hold any character.
        ctx.error(t.path + (key,), f"{value}: a shader's file name cannot hold '\"', '\\' or a newline "
                  "(GLSL's #include has no escapes); rename the file")
    reason = files.problem(path, "shader")
    if reason is not None:
        ctx.error(t.path + (key,), f"file not found: {value}" if reason == "file not found" else f"{value}: {reason}")
    return path


def _build_limits(ctx: _Context, t: _Table):
    """[limits]: the geometry budget, checked object by object before each mesh is built."""
    ctx.max_triangles = t.take("triangles", "int", default=MAX_TRIANGLES, minimum=1)
    ctx.max_geometry_bytes = t.take("geometry_bytes", "int", default=MAX_GEOMETRY_BYTES, minimum=1)
    t.finish()


def _build_shaders(ctx: _Context, t: _Table):
    """The scene-wide [shaders] table: default custom shaders, #defines, include directories."""
    files = {key: _shader_file(ctx, t, key) for key in _SHADER_KEYS}
    defines = defines_table(ctx, t)
    include_dirs = []
    for i, d in enumerate(t.take("include", "list", default=[])):
        here = t.path + ("include", i)
        if isinstance(d, str):
            _check_kind(ctx, here, d, "path")  # a NUL byte refused as at every other path key
        if not isinstance(d, str) or not _is_dir(ctx.base_dir / d):
            ctx.error(here, f"not a directory: {d}")
        include_dirs.append((ctx.base_dir / d).resolve())
    t.finish()
    return files, tuple(sorted(defines.items())), tuple(include_dirs)


def defines_table(ctx: _Context, t: _Table) -> dict[str, str]:
    """`t.defines` (a scene's [shaders], a SPEC job): macro name -> its value as text, each checked."""
    defines = {}
    for name, value in _table_value(t, "defines").items():
        here = t.path + ("defines", name)
        _check_define(name, value, lambda message, here=here: ctx.error(here, message))
        if isinstance(value, bool) or not isinstance(value, int | float | str):
            ctx.error(here, "a define's value is a string or a number")
        defines[name] = str(value)
    return defines


def _table_value(t: _Table, key: str) -> dict:
    t._known(key)
    t.taken.add(key)
    value = t.data.get(key, {})
    if not isinstance(value, dict):
        t.ctx.error(t.path + (key,), f"must be a table, not {_type_name(value)}")
    return value


def _section(top: _Table, key: str, required: bool = False, known: tuple[str, ...] | None = None) -> _Table:
    """The table `top.key` (`known`: its keys; default the scene format's table of that name)."""
    top._known(key)
    top.taken.add(key)
    known = KNOWN_KEYS[key] if known is None else known
    if key not in top.data:
        if required:
            top.ctx.error((key,), f"required table [{key}] is missing")
        return _Table(top.ctx, {}, (key,), known)
    return _Table(top.ctx, top.data[key], (key,), known)


def _array(top: _Table, key: str) -> list[dict]:
    top._known(key)
    top.taken.add(key)
    value = top.data.get(key, [])
    if not isinstance(value, list):
        top.ctx.error((key,), f"must be an array of tables ([[{key}]]), not {_type_name(value)}")
    return value


def _build_output(ctx: _Context, t: _Table) -> Output:
    width = t.take("width", "int", minimum=1, maximum=MAX_DIMENSION)
    height = t.take("height", "int", minimum=1, maximum=MAX_DIMENSION)
    background = t.take("background", "vec4", default=Output.background)  # the model's defaults
    samples = t.take("samples", "int", default=Output.samples, choices=(1, 4))
    fmt = t.take("format", "str", default=Output.format, choices=FORMATS)
    t.finish()
    # Color (+ resolve at 4x) and D32 depth, per sample.
    per_pixel = _BYTES_PER_PIXEL[fmt] * (samples + (1 if samples > 1 else 0)) + 4 * samples
    if width * height * per_pixel > MAX_ATTACHMENT_BYTES:
        ctx.error(("output", "width"), f"{width}x{height} at {samples} sample(s) of {fmt} needs "
                  f"{width * height * per_pixel / 2**30:.1f} GiB of render targets "
                  f"(limit {MAX_ATTACHMENT_BYTES / 2**30:.0f} GiB)")
    return Output(width, height, background, samples, fmt)


def _build_camera(ctx: _Context, t: _Table) -> Camera:
    projection = t.take("projection", "str", choices=PROJECTIONS)
    if projection == "screen":
        for key in ("eye", "target", "up", "fov_y", "near", "far", "left", "right", "bottom", "top"):
            t.reject(key, "the screen projection applies no camera transform; remove this key")
        t.finish()
        return Camera("screen")
    view = None
    if t.has("view_from_world"):
        for key in ("eye", "target", "up"):
            t.reject(key, "a camera has either view_from_world or eye/target/up, not both")
        view = _view_matrix(ctx, t.take("view_from_world", "list"), ("camera", "view_from_world"))
        eye, target, up = Camera.eye, Camera.target, Camera.up
    else:
        eye = t.take("eye", "vec3")
        target = t.take("target", "vec3")
        up = t.take("up", "vec3", default=(0.0, 1.0, 0.0))
    near = t.take("near", "float", above=0.0 if projection == "perspective" else None)
    far = t.take("far", "float", above=near)
    kwargs = {}
    if projection == "perspective":
        kwargs["fov_y"] = t.take("fov_y", "float", above=0.0, below=180.0)
        for key in ("left", "right", "bottom", "top"):
            t.reject(key, "only the orthographic projection takes left/right/bottom/top")
    else:
        t.reject("fov_y", "only the perspective projection takes fov_y")
        kwargs["left"] = t.take("left", "float")
        kwargs["right"] = t.take("right", "float", above=kwargs["left"])
        kwargs["bottom"] = t.take("bottom", "float")
        kwargs["top"] = t.take("top", "float", above=kwargs["bottom"])
    t.finish()
    camera = Camera(projection, eye, target, up, near=near, far=far, view=view, **kwargs)
    try:
        camera.view_from_world()
    except ValueError as exc:
        key = "target" if "coincide" in str(exc) else "up"
        ctx.error(("camera", key), str(exc))
    return camera


def _view_matrix(ctx: _Context, rows, path: tuple) -> tuple:
    """[camera] view_from_world: 4 rows of 4 finite numbers, an invertible affine map (last row 0 0 0 1)."""
    m = _number_rows(ctx, path, rows, (4,))
    return check_view_matrix(m, lambda message: ctx.error(path, message))


def check_view_matrix(m: np.ndarray, error) -> tuple:
    """A view_from_world matrix as the Camera holds it, or error(message) for one no camera can be."""
    if m.shape != (4, 4):
        error("must be 4 rows of 4 numbers")
    if not np.isfinite(m).all():
        error("must hold finite numbers")
    if not np.array_equal(m[3], [0.0, 0.0, 0.0, 1.0]):
        error("must be an affine map: its last row 0 0 0 1")
    if abs(np.linalg.det(m[:3, :3])) < 1e-300:
        error("the upper 3x3 is singular (the eye's position cannot be found)")
    return tuple(tuple(float(v) for v in row) for row in m)


def _build_render(ctx: _Context, t: _Table) -> RenderSettings:
    # The model's defaults, as for [output] and materials.
    precision = t.take("precision", "str", default=RenderSettings.precision, choices=PRECISIONS)
    cull = t.take("cull", "str", default=RenderSettings.cull, choices=CULL_MODES)
    depth_test = t.take("depth_test", "bool", default=RenderSettings.depth_test)
    reversed_z = t.take("reversed_z", "bool", default=RenderSettings.reversed_z)
    camera_relative = t.take("camera_relative", "bool", default=RenderSettings.camera_relative)
    interpolation = t.take("interpolation", "str", default=RenderSettings.interpolation, choices=INTERPOLATIONS)
    if reversed_z and not depth_test:
        ctx.error(("render", "reversed_z"), "reversed_z needs depth_test = true")
    t.finish()
    return RenderSettings(precision, cull, depth_test, reversed_z, camera_relative, interpolation)


def _build_light(ctx: _Context, raw, path: tuple) -> Light:
    t = _Table(ctx, raw, path, KNOWN_KEYS["lights"])
    kind = t.take("type", "str", choices=("point", "directional"))
    kwargs = {}
    if kind == "point":
        kwargs["position"] = t.take("position", "vec3")
        t.reject("direction", "a point light has a position, not a direction")
        kwargs["attenuation"] = t.take("attenuation", "str", default="none", choices=("none", "inverse_square"))
    else:
        direction = t.take("direction", "vec3")
        if not any(direction):
            ctx.error(path + ("direction",), "must be a non-zero vector")
        kwargs["direction"] = direction
        t.reject("position", "a directional light has a direction, not a position")
        kwargs["attenuation"] = t.take("attenuation", "str", default="none", choices=("none",))
    kwargs["color"] = t.take("color", "vec3", default=(1.0, 1.0, 1.0), minimum=0.0)
    kwargs["intensity"] = t.take("intensity", "float", default=1.0, minimum=0.0)
    kwargs["name"] = t.take("name", "str", default=f"light{path[-1]}")
    t.finish()
    return Light(kind, origin=ctx.origin(path), **kwargs)


def _build_texture(ctx: _Context, raw, path: tuple) -> Texture:
    """[[textures]]: a PNG `file`, or `procedural = "checker"` with its size, squares and colors."""
    t = _Table(ctx, raw, path, KNOWN_KEYS["textures"])
    name = t.take("name", "str")
    source = None
    sources = [key for key in t.data if key in ("file", "procedural", "texels")]  # as written: the second is wrong
    if len(sources) > 1:
        ctx.error(path + (sources[1],), f"a texture has one of `file`, `procedural` or `texels`, not both "
                  f"`{sources[0]}` and `{sources[1]}`")
    if t.has("texels"):
        texels = _texels(ctx, path + ("texels",), t.take("texels", "array"))
        for key in ("size", "squares", "colors"):
            t.reject(key, "only a procedural texture takes this key; texels have their own size and colors")
    elif t.has("file"):
        value = t.take("file", "path")
        for key in ("size", "squares", "colors"):
            t.reject(key, "only a procedural texture takes this key; a file has its own size and colors")
        source = (ctx.base_dir / value).resolve()
        try:
            texels = texture_images.read_png(ctx.base_dir / value)
        except texture_images.TextureFileError as exc:
            ctx.error(path + ("file",), str(exc))
    elif t.has("procedural"):
        kind = t.take("procedural", "str", choices=texture_images.PROCEDURALS)
        size = t.take("size", "list", default=[64, 64])
        if len(size) != 2 or any(isinstance(v, bool) or not isinstance(v, int) for v in size):
            ctx.error(path + ("size",), "must be an array of 2 integers: [width, height]")
        for i, v in enumerate(size):
            if not 1 <= v <= texture_images.MAX_TEXTURE_SIZE:
                ctx.error(path + ("size", i), f"must be from 1 to {texture_images.MAX_TEXTURE_SIZE}, got {v}")
        squares = t.take("squares", "int", default=8, minimum=1, maximum=min(size))
        colors = t.take("colors", "list", default=[[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]])
        if len(colors) != 2:
            ctx.error(path + ("colors",), "must be an array of 2 colors")
        rows = []
        for i, c in enumerate(colors):
            if not isinstance(c, list) or len(c) not in (3, 4):
                ctx.error(path + ("colors", i), "must be an array of 3 or 4 numbers")
            rows.append(np.asarray([_check_number(ctx, path + ("colors", i, j), v) for j, v in enumerate(c)]))
        for i, c in enumerate(rows):
            if c.min() < 0.0 or c.max() > 1.0:
                ctx.error(path + ("colors", i), "a texture's color components are from 0 to 1")
        assert kind == "checker"
        texels = texture_images.checker(size[0], size[1], squares, rows[0], rows[1])
    else:
        ctx.error(path, "a texture needs `file` (a PNG), `procedural` (one of "
                  f"{', '.join(texture_images.PROCEDURALS)}) or `texels` (an array)")
    texels.setflags(write=False)
    texture = Texture(name, texels,
                      filter=t.take("filter", "str", default="nearest", choices=TEXTURE_FILTERS),
                      wrap=t.take("wrap", "str", default="repeat", choices=TEXTURE_WRAPS),
                      srgb=t.take("srgb", "bool", default=False), origin=ctx.origin(path), source=source,
                      mipmaps=t.take("mipmaps", "bool", default=False))
    t.finish()
    return texture


def _texels(ctx: _Context, path: tuple, value) -> np.ndarray:
    """`texels`: (H, W, 3 or 4) numbers, uint8-valued 0-255 integers or 0-1 floats -> (H, W, 4) uint8."""
    array = np.asarray(value) if isinstance(value, np.ndarray) else None
    if array is None:
        try:
            array = np.asarray(value)  # integers stay integers (0-255), any float makes floats (0-1)
        except (ValueError, TypeError):
            ctx.error(path, "must be an (H, W, 3) or (H, W, 4) array of numbers")
    if array.ndim != 3 or array.shape[2] not in (3, 4) or 0 in array.shape:
        ctx.error(path, f"must be an (H, W, 3) or (H, W, 4) array, not of shape {array.shape}")
    if max(array.shape[:2]) > texture_images.MAX_TEXTURE_SIZE:
        ctx.error(path, f"{array.shape[1]}x{array.shape[0]} texels, over {texture_images.MAX_TEXTURE_SIZE} a side")
    if array.dtype.kind not in "biuf":
        ctx.error(path, f"must be an array of numbers, not of {array.dtype}")
    if array.dtype.kind == "f":
        if not np.all(np.isfinite(array)) or array.min() < 0.0 or array.max() > 1.0:
            ctx.error(path, "float texels are from 0 to 1 (integers: 0 to 255)")
        array = np.rint(array * 255.0)
    elif array.size and (array.min() < 0 or array.max() > 255):
        ctx.error(path, "integer texels are from 0 to 255")
    texels = array.astype(np.uint8)
    if texels.shape[2] == 3:
        texels = np.concatenate([texels, np.full(texels.shape[:2] + (1,), 255, np.uint8)], axis=2)
    return np.ascontiguousarray(texels)


def _build_material(ctx: _Context, raw, path: tuple, textures: dict | None = None) -> Material:
    t = _Table(ctx, raw, path, KNOWN_KEYS["materials"])
    maps = {}
    for key in ("diffuse_map", "specular_map"):
        maps[key] = None
        if t.has(key):
            tname = t.take(key, "str")
            textures = textures or {}
            if tname not in textures:
                known = ", ".join(textures) or "none defined"
                ctx.error(path + (key,), f"unknown texture '{tname}' (textures: {known})"
                          f"{_suggest(tname, list(textures))}")
            maps[key] = textures[tname]
    material = Material(
        name=t.take("name", "str"),
        # The defaults are the model's (docs/scene-format.md lists the same; test_scene_contract checks it).
        ambient=t.take("ambient", "vec3", default=Material.ambient, minimum=0.0),
        diffuse=t.take("diffuse", "vec3", default=Material.diffuse, minimum=0.0),
        specular=t.take("specular", "vec3", default=Material.specular, minimum=0.0),
        shininess=t.take("shininess", "float", default=Material.shininess, minimum=0.0),
        origin=ctx.origin(path),
        diffuse_map=maps["diffuse_map"],
        specular_map=maps["specular_map"],
        opacity=t.take("opacity", "float", default=Material.opacity, minimum=0.0, maximum=1.0),
        blend=t.take("blend", "str", default=Material.blend, choices=BLEND_MODES),
    )
    if material.transparent and ctx.output_format != "rgba8":
        # lavapipe blends float attachments in float32 (not reproduced by the reference): rgba8 only.
        key = "opacity" if material.opacity < 1.0 else "blend"
        ctx.error(path + (key,), f"a transparent material needs output.format = \"rgba8\" (blending is "
                  f"reproduced in 8-bit UNORM only), not \"{ctx.output_format}\"")
    t.finish()
    return material


def _build_object(ctx: _Context, raw, path: tuple, materials: dict[str, Material], camera: Camera,
                  index: int, shader_defaults: dict, textures: dict | None = None) -> SceneObject:
    t = _Table(ctx, raw, path, KNOWN_KEYS["objects"])
    own = {key: _shader_file(ctx, t, key) for key in _SHADER_KEYS}
    files = {key: own[key] or shader_defaults[key] for key in _SHADER_KEYS}
    shader = CustomShader(**files) if files["vertex"] or files["fragment"] else None
    if shader is not None:
        sampled = tuple(_declared_textures(files[stage], stage, _dotted(path + (stage,)) if own[stage] else
                                           f"shaders.{stage}", textures or {})
                        for stage in ("vertex", "fragment"))
        shader = replace(shader, textures=sampled[1])
    if files["twin"] and shader is None:
        ctx.error(path + ("twin",), "a numpy twin belongs to a custom `vertex` or `fragment` shader")
    name = t.take("name", "str", default=f"object{index}")
    screen = camera.projection == "screen"
    if t.has("mesh") and t.has("vertices"):
        ctx.error(path + ("vertices",), "an object has either `mesh` or `vertices`, not both")
    if t.has("mesh"):
        mesh = _build_mesh(ctx, t, path)
    elif t.has("vertices"):
        mesh = _build_raw_geometry(ctx, t, path)
    else:
        ctx.error(path, "an object needs `mesh` (a built-in or a file) or `vertices`")

    if shader is not None and shader.fragment is not None:
        t.reject("shading", "a custom fragment shader replaces the shading model; remove `shading`")
    shading = t.take("shading", "str", default="unlit" if screen else "phong", choices=SHADINGS)
    if shader is not None and shader.vertex is not None and shading == "flat":
        ctx.error(path + ("shading",), "flat shading needs the built-in vertex shader")
    if screen and shading != "unlit" and shader is None:
        ctx.error(path + ("shading",), "the screen projection has no lighting space; use shading = \"unlit\"")
    triangles = mesh.topology.startswith("triangle")
    if shading == "flat" and not triangles:
        ctx.error(path + ("shading",), f"flat shading needs triangles, not {mesh.topology}")
    if shading in LIT_SHADINGS and not triangles and mesh.normals is None and shader is None:
        ctx.error(path + ("shading",), f"lit shading of {mesh.topology} needs `normals` "
                  "(or use shading = \"unlit\")")

    material = DEFAULT_MATERIAL
    if t.has("material"):
        mname = t.take("material", "str")
        if mname not in materials:
            known = ", ".join(materials) or "none defined"
            ctx.error(path + ("material",), f"unknown material '{mname}' (materials: {known})"
                      f"{_suggest(mname, list(materials))}")
        material = materials[mname]
    if shader is not None and shader.textures and shader.vertex is None and mesh.textured is not None:
        mesh = copy.copy(mesh.textured)  # a file's mesh welded keeping its coordinates: mesh.vert hands on uv
    if material.diffuse_map is not None or material.specular_map is not None:
        mesh = _textured_mesh(ctx, path, mesh, material, shader, shading,
                              "shading" if t.has("shading") else "material")

    world_from_object = np.eye(4)
    if t.has("transform"):
        if screen:
            ctx.error(path + ("transform",), "the screen projection applies no transforms")
        world_from_object = _build_transform(ctx, t.take("transform", "list"), path + ("transform",))
    t.finish()
    return SceneObject(name, mesh, material, shading, world_from_object, ctx.origin(path), shader)


def _declared_textures(path: Path | None, stage: str, key: str, textures: dict) -> tuple:
    """The textures a custom shader file's `uniform sampler2D NAME;` lines name, in order (samplers.py); a
    name of no [[textures]] entry, or a declaration the renderer cannot bind, names the file and line."""
    if path is None:
        return ()
    try:
        text = files.read_regular(path, "shader").decode("utf-8", "replace")
    except OSError as exc:
        raise InputError(f"cannot read shader: {files.refusal(exc)}", file=shown_path(path), key=key) from None
    try:
        declared = samplers.declarations(text, stage)
    except samplers.SamplerError as exc:
        raise InputError(str(exc), file=shown_path(path), line=exc.line, key=key) from None
    found = []
    for name, line in declared:
        if name not in textures:
            known = ", ".join(textures) or "none defined"
            raise InputError(f"`uniform sampler2D {name};` names no texture (textures: {known})"
                             f"{_suggest(name, list(textures))}", file=shown_path(path), line=line, key=key)
        found.append(textures[name])
    return tuple(found)


def _textured_mesh(ctx: _Context, path: tuple, mesh: meshes.Mesh, material: Material, shader,
                   shading: str, shading_key: str) -> meshes.Mesh:
    """The object's mesh with texture coordinates (a file's mesh welded keeping them), or a refusal.
    `shading_key`: the key a refused shading is named by (`shading`, or `material` when it is the default)."""
    which = "diffuse_map" if material.diffuse_map is not None else "specular_map"
    if shader is not None:
        ctx.error(path + ("material",), f"material '{material.name}' has a {which}; the built-in shading "
                  "models sample it, a custom shader samples the textures it declares (`uniform sampler2D "
                  "NAME;`, docs/shaders.md)")
    if material.specular_map is not None and shading not in ("phong", "blinn"):
        # Gouraud and flat sum the specular term per vertex, unlit has none: docs/textures.md.
        why = "has no specular term" if shading == "unlit" else "lights per vertex, where a map would be sampled " \
            "only at the vertices"
        ctx.error(path + (shading_key,),
                  f"material '{material.name}' has a specular_map, which Phong and Blinn apply per fragment; "
                  f"{shading} shading {why} (use shading = \"phong\" or \"blinn\")")
    if mesh.textured is not None:
        return copy.copy(mesh.textured)
    if mesh.texcoords is None:
        what = f"mesh {mesh.source.name}" if mesh.source is not None else "this mesh"
        ctx.error(path + ("material",), f"material '{material.name}' has a {which}, but {what} has no "
                  "texture coordinates (OBJ `vt`, PLY u v, `texcoords` of raw vertices; the teapot has none)")
    if not mesh.topology.startswith("triangle"):
        ctx.error(path + ("material",), f"a {which} needs triangles, not {mesh.topology}")
    return mesh


def _build_mesh(ctx: _Context, t: _Table, path: tuple) -> meshes.Mesh:
    value = t.take("mesh", "path")
    t.reject("topology", "`topology` applies to raw `vertices`; meshes are triangle lists")
    if value in meshes.BUILTIN_PARAMETERS:
        params = {}
        for key, (kind, default, lo, hi) in meshes.BUILTIN_PARAMETERS[value].items():
            params[key] = t.take(key, "int" if kind is int else "float", default=default,
                                 minimum=lo if kind is int else None, maximum=hi,
                                 above=lo if kind is float else None)
        _reject_parameters(t, f"not a parameter of the built-in {value} (its parameters: "
                           f"{', '.join(params) or 'none'})", keep=params)
        key = (value, tuple(sorted(params.items())))
        triangles, vertices = meshes.builtin_size(value, params)
        ctx.charge_geometry(path, triangles, vertices,
                            0 if ctx.has_mesh(key) else meshes.predicted_bytes(triangles, vertices))
        return ctx.shared_mesh(key, lambda: meshes.builtin(value, params))
    if Path(value).suffix.lower() not in meshes.MESH_FILE_SUFFIXES:
        ctx.error(path + ("mesh",), f"unknown built-in mesh '{value}' (built-ins: "
                  f"{', '.join(meshes.BUILTIN_PARAMETERS)}; or a path to an .obj, .ply or .stl file)"
                  f"{_suggest(value, list(meshes.BUILTIN_PARAMETERS))}")
    _reject_parameters(t, "a mesh file takes no parameters (they belong to the built-in meshes)")
    try:
        # Once per scene (34,000 objects naming one file), and across scenes by content (meshes.py).
        shared = ctx.has_mesh(("file", value))
        mesh = ctx.shared_mesh(("file", value), lambda: meshes.load_mesh_file_cached(ctx.base_dir / value))
    except meshes.MeshFileError as exc:
        ctx.error(path + ("mesh",), str(exc))
    # A file's size is known only once read (its bytes are within RENDERER_MAX_MESH_BYTES).
    ctx.charge_geometry(path, mesh.triangle_count, len(mesh.positions), 0 if shared else meshes.mesh_bytes(mesh))
    return mesh


def _reject_parameters(t: _Table, why: str, keep=()):
    for params in meshes.BUILTIN_PARAMETERS.values():
        for key in params:
            if key not in keep:
                t.reject(key, why)


def _build_raw_geometry(ctx: _Context, t: _Table, path: tuple) -> meshes.Mesh:
    _reject_parameters(t, "raw `vertices` take no parameters (they belong to the built-in meshes)")
    positions = _number_rows(ctx, path + ("vertices",), t.take("vertices", "array"), (3,))
    n = len(positions)
    topology = t.take("topology", "str", default="triangle_list", choices=meshes.TOPOLOGIES)
    width = {"triangle_list": 3, "line_list": 2}.get(topology)
    colors = normals = indices = None
    if t.has("colors"):
        raw = t.take("colors", "array")
        if isinstance(raw, np.ndarray):
            colors = color_array(raw, _array_error(ctx, path + ("colors",)))
        else:  # numbers as the shader gets them (a float format keeps values beyond 0-1)
            colors = _number_rows(ctx, path + ("colors",), raw, (3, 4))
        if len(colors) != n:
            ctx.error(path + ("colors",), f"{len(colors)} colors for {n} vertices")
        if ctx.output_format == "rgba8" and not (isinstance(raw, np.ndarray) and raw.dtype.kind in "iu"):
            # 8-bit output clamps: 102 meant as 0-255 would render white. The float formats keep any value.
            bad = (colors < 0) | (colors > 1)
            if bad.any():
                i, j = (int(k) for k in np.argwhere(bad)[0])
                ctx.error(path + ("colors", i, j), f"must be within 0 and 1 on rgba8 output, got {colors[i, j]:g} "
                          "(from Python, an integer numpy array such as np.uint8 holds 0-255 colors; the float "
                          "formats keep values beyond 0-1)")
        if colors.shape[1] == 3:
            colors = np.concatenate([colors, np.ones((n, 1))], axis=1)
    if t.has("normals"):
        normals = _number_rows(ctx, path + ("normals",), t.take("normals", "array"), (3,))
        if len(normals) != n:
            ctx.error(path + ("normals",), f"{len(normals)} normals for {n} vertices")
        lengths = np.linalg.norm(normals, axis=1)
        if np.any(lengths == 0):
            ctx.error(path + ("normals", int(np.argmin(lengths))), "a normal must be non-zero")
        normals = normals / lengths[:, None]
    texcoords = None
    if t.has("texcoords"):
        texcoords = _number_rows(ctx, path + ("texcoords",), t.take("texcoords", "array"), (2,))
        if len(texcoords) != n:
            ctx.error(path + ("texcoords",), f"{len(texcoords)} texture coordinates for {n} vertices")
    if t.has("indices"):
        raw = t.take("indices", "array")
        if isinstance(raw, np.ndarray):
            indices = index_array(raw, n, width, _array_error(ctx, path + ("indices",)))
        else:
            flat = []
            for i, v in enumerate(raw):
                if isinstance(v, list) and width is not None:  # rows: [[0, 1, 2], [2, 3, 0]] for a list topology
                    if len(v) != width:
                        ctx.error(path + ("indices", i), f"a row of {topology} indices holds {width} integers, "
                                  f"not {len(v)}")
                    flat += [((i, j), w) for j, w in enumerate(v)]
                else:
                    flat.append(((i,), v))
            for where, v in flat:
                if isinstance(v, bool) or not isinstance(v, int):
                    ctx.error(path + ("indices", *where), f"must be an integer, not {_type_name(v)}", TypeError)
                if not 0 <= v < n:
                    ctx.error(path + ("indices", *where), f"index {v} is out of range for {n} vertices")
            indices = np.asarray([v for _, v in flat], dtype=np.uint32)
    count = len(indices) if indices is not None else n
    need = {"triangle_list": 3, "line_list": 2}.get(topology)
    if need and count % need:
        ctx.error(path + ("indices" if indices is not None else "vertices",),
                  f"{topology} needs a multiple of {need} vertices, got {count}")
    minimum = {"triangle_strip": 3, "triangle_fan": 3, "line_strip": 2, "point_list": 1}.get(topology, need)
    if count < minimum:
        ctx.error(path + ("vertices",), f"{topology} needs at least {minimum} vertices, got {count}")
    return meshes.Mesh(positions, normals, colors, indices, topology, texcoords=texcoords)


def _build_transform(ctx: _Context, steps: list, path: tuple) -> np.ndarray:
    result = []
    for i, step in enumerate(steps):
        here = path + (i,)
        if not isinstance(step, dict) or len(step) != 1:
            ctx.error(here, "each transform step is a table with one key: translate, rotate, scale or matrix")
        (kind, value), = step.items()
        if kind == "translate":
            result.append(transforms.translate(_check_kind(ctx, here + (kind,), value, "vec3")))
        elif kind == "scale":
            if isinstance(value, list):
                s = _check_kind(ctx, here + (kind,), value, "vec3")
            else:
                s = (_check_number(ctx, here + (kind,), value),) * 3
            if any(c == 0 for c in s):
                ctx.error(here + (kind,), "a zero scale flattens the object (its normal matrix is singular)")
            result.append(transforms.scale(s))
        elif kind == "rotate":
            if isinstance(value, list):  # [[x, y, z], degrees] or [degrees, [x, y, z]]: one reading only
                shapes = [isinstance(v, list) for v in value]
                if len(value) != 2 or shapes.count(True) != 1:
                    ctx.error(here + (kind,), "must be a table {axis = [x, y, z], degrees = d} or an array "
                              "[[x, y, z], d] (an axis and an angle in degrees)", TypeError)
                value = dict(zip(("axis", "degrees") if shapes[0] else ("degrees", "axis"), value, strict=True))
            r = _Table(ctx, value, here + (kind,), KNOWN_KEYS["rotate"])
            axis = r.take("axis", "vec3")
            degrees = r.take("degrees", "float")
            r.finish()
            if not any(axis):
                ctx.error(here + (kind, "axis"), "must be a non-zero vector")
            result.append(transforms.rotate(axis, degrees))
        elif kind == "matrix":
            m = _number_rows(ctx, here + (kind,), value, (4,))
            if m.shape != (4, 4):
                ctx.error(here + (kind,), "must be 4 rows of 4 numbers")
            if abs(np.linalg.det(m[:3, :3])) < 1e-300:
                ctx.error(here + (kind,), "the upper 3x3 is singular (normals cannot be transformed)")
            result.append(m)
        else:
            ctx.error(here + (kind,), f"unknown transform step '{kind}'"
                      f"{_suggest(kind, KNOWN_KEYS['transform'])}", TypeError)
    with np.errstate(over="ignore", invalid="ignore"):
        composed = transforms.compose(*result)
    if not np.isfinite(composed).all():  # 60,000 steps of scale 1.5, or 1e300 twice: inf, then NaN pixels
        ctx.error(path, "the composed transform is not finite (its entries overflow float64)")
    return composed
