"""Shader stage twins: numpy versions of shaders/mesh.vert, shaders/mesh.frag and lighting.glsl.

Takes the float32 uniform values `renderer.layouts.pack_frame` / `pack_object` produce (the very bytes
the Vulkan side uploads) and the vertex arrays of `renderer.scene.geometry.prepare`; hands on
`gl_Position` plus the named varyings (vertex stage) and `out_color` per fragment (fragment stage).
The built-in programs have the interface of a custom shader's twin - `vertex(u, attributes, *, key,
defines)`, `fragment(u, varyings, *, key, defines)` - and lighting.glsl's `phong`/`blinn` are here for
custom twins to call; `Uniforms` has one field per uniform-block member of renderer/layouts.py.

Names and order of operations follow the GLSL line by line so the two can be read side by side. Every
value is held in `dtype` (float32 by default, float64 with precision="fp64"); numpy rounds each add and
multiply like the GPU does. lavapipe fuses nothing in shader code: llvmpipe asks NIR to lower every
ffma to fmul + fadd (lp_screen.c gallivm_nir_options, lower_ffma32), and gallivm emits no contract
flags. One reordering Mesa's compiler does make: two products plus a term, x1*y1 + x2*y2 + g, computes
as (x1*y1 + g) + x2*y2 (NIR's DPH rule; docs/exactness.md), which in lighting.glsl is the sum of two
lights. Matrix products follow Mesa's SPIR-V front end (mat_vec: last column first). What lavapipe
computes for the rest, measured by probing it with a custom vertex shader over random arguments
(every case 100% bit-identical): dot products summed first component first; inversesqrt(x) as 1 / sqrt(x),
both correctly rounded, and `a * inversesqrt(b)` as that product; GLSL normalize(v) as v / sqrt(dot(v, v))
(a true division, as measured: consistent with NIR building normalize as v / length(v)); reflect as
written; pow with gallivm's exp2/log2 polynomials (reference/gallivm.py). With these the lit colors are
bit-identical too. Built-ins Vulkan only bounds (sin, cos, exp, exp2, log, log2) are offered to twins
with their bound, which `renderer compare` applies per element.

The rows are vertices (vertex stage) or fragments (fragment stage): every function is vectorized over
the leading axis, so a "vec3" here is an (N, 3) array. The interpolated varyings come as transposes of
(3, N) arrays (interpolate.at_centers), so each component is one contiguous row and the element-wise
arithmetic below runs along long rows; the values do not depend on the layout.
"""

from __future__ import annotations

import contextvars
import importlib.util
import sys
import threading
from dataclasses import make_dataclass
from pathlib import Path

import numpy as np

from renderer import interfaces, layouts
from renderer.errors import InputError, shown_path
from renderer.scene.variant import PipelineKey

from . import gallivm, rules, sample

DTYPES = {"fp32": np.float32, "fp64": np.float64}


def dtype_of(precision: str):
    if precision not in DTYPES:
        raise InputError(f"the reference twins implement precision fp32 and fp64, not '{precision}'",
                         key="precision")
    return DTYPES[precision]


def _from_blocks(cls, frame: np.ndarray, obj: np.ndarray, dtype=np.float32):
    """From the packed float32 std140 blocks, so the twins read exactly the GPU's values; fp64 widens
    those float32 values (it does not recompute them from the float64 scene). Matrices: row-major."""
    blocks = {"frame": frame, "object": obj}
    values = {}
    for block, name, kind in layouts.twin_members():
        packed = blocks[block.instance]
        value = layouts.matrix(packed, name) if kind == "mat4" else packed[name][0]
        values[name] = np.asarray(value, dtype=np.float32).astype(dtype)
    return cls(**values)


def _of(cls, scene, obj, dtype=np.float32):
    return cls.from_blocks(layouts.pack_frame(scene), layouts.pack_object(scene, obj), dtype)


# The uniform blocks as the shaders see them (`frame.*`, `object.*`: u.camera_position, u.clip_from_object,
# ...), one field per member of renderer/layouts.py's blocks (the reserved guard left out), in the twins'
# dtype: vec4 -> (4,), vec4[n] -> (n, 4), mat4 -> (4, 4) in row-major (math) order.
Uniforms = make_dataclass(
    "Uniforms", [(name, np.ndarray) for _, name, _ in layouts.twin_members()], frozen=True,
    namespace={"from_blocks": classmethod(_from_blocks), "of": classmethod(_of), "__module__": __name__})


# ------------------------------------------------------------------ GLSL built-ins, row-vectorized


def dot(a, b):
    # GLSL dot(a, b) = a.x*b.x + a.y*b.y + a.z*b.z, each product and sum rounded on its own, in the order
    # of the generation (rules.RuleSet.dot_last_first): 22.3 and 25.0 sum the first component first,
    # ((x + y) + z) + w; 26.1 the last first, x + (y + (z + w)). length and distance follow, measured.
    n = a.shape[-1]
    if rules.active().dot_last_first:
        out = a[..., n - 1] * b[..., n - 1]
        for i in range(n - 2, -1, -1):
            out = a[..., i] * b[..., i] + out
        return out
    out = a[..., 0] * b[..., 0]
    for i in range(1, n):
        out = out + a[..., i] * b[..., i]
    return out


def inversesqrt(x):
    # lavapipe: lp_build_rsqrt = lp_build_rcp(lp_build_sqrt(x)), a true division (its RSQRTPS path is off).
    one = np.ones((), dtype=x.dtype)
    return one / np.sqrt(x)


def normalize(v):
    # GLSL normalize(v) on lavapipe is v / sqrt(dot(v, v)), NOT v * inversesqrt(dot(v, v)): the two
    # differ in the last bit of ~half the components (measured). normalize(0) is NaN there as here.
    with np.errstate(divide="ignore", invalid="ignore"):
        return v / np.sqrt(dot(v, v))[..., None]


def reflect(i, n):
    # GLSL reflect(I, N) = I - 2 * dot(N, I) * N.
    two = np.asarray(2.0, dtype=i.dtype)
    return i - (two * dot(n, i))[..., None] * n


def mat_vec(m, v):
    """mat4 * vec4 (or mat3 * vec3) for row vectors, in lavapipe's order: the last column first,
    out = m.c0 v.x + (m.c1 v.y + (m.c2 v.z + m.c3 v.w)), every product and sum rounded on its own.

    Mesa's SPIR-V front end (vtn_alu.c matrix_multiply) builds a column-major matrix times a vector as
    fmul(c[n-1], v[n-1]) followed by ffma(c[j], v[j], acc) for j = n-2 down to 0, and llvmpipe asks
    NIR to lower every ffma back to fmul + fadd (lp_screen.c: lower_ffma32), so nothing is fused; the
    multiply by vec4(position, 1.0).w = 1 is exact. Measured: identical to lavapipe's gl_Position,
    world position and normal on every vertex the demo scenes draw.

    Computed on component rows: m as (R, C, 1) and v as (1, C, N), so each product is a (1, R, N) block
    of long rows instead of (N, R) rows of R (several times faster); the indexing reads as for row vectors.
    The result is handed on as (N, R) rows.
    """
    n = m.shape[1]
    m, v = m[:, :, None], v.T[None]
    out = m[None, :, n - 1] * v[:, n - 1:n]
    for j in range(n - 2, -1, -1):
        out = m[None, :, j] * v[:, j:j + 1] + out
    return np.ascontiguousarray(out[0].T)


def pow(x, y):  # noqa: A001 - the GLSL name
    """GLSL pow as lavapipe computes it (float32 only, like GLSL): bit-exact, no error bound needed."""
    return gallivm.pow(np.asarray(x, np.float32), np.asarray(y, np.float32))


# GLSL built-ins that lavapipe does NOT compute like numpy may, each with its Vulkan precision bound
# (Vulkan spec, "Precision and Operation of SPIR-V Instructions"). A twin calls these instead of
# np.sin etc.; `renderer compare` then re-runs the twin with every such result moved by +bound and
# by -bound (`perturbed`), and a difference is the built-in's only where that element's own interval
# covers it. Outside [-pi, pi] Vulkan gives sin and cos no bound; we add the argument's own rounding
# (|x| ulp) to the 2^-11, so a twin should reduce large arguments itself.
# Per thread (context variables): comparisons may run side by side (renderer batch).
# The directions (-1 or +1) of the bounds, per call of a twin invocation (the last repeating); () for none.
_PERTURBATION = contextvars.ContextVar("perturbation", default=())
_CALLED = contextvars.ContextVar("called", default=None)  # set of (stage, built-in) pairs twins called
_CALL_INDEX = contextvars.ContextVar("call_index", default=None)  # [calls so far] of the twin invocation running
_STAGE = contextvars.ContextVar("stage", default="vertex")  # the twin stage running (_call_twin)
_ULP_MOVES = contextvars.ContextVar("ulp_moves", default=None)  # a moved_by_ulps run (the witness search)


class CalledBuiltins(set):
    """The (stage, built-in) pairs twins called, and `calls[stage]`: the most bounded calls one invocation of
    that stage's twin made (compare's interval runs move each call on its own when there are few)."""

    def __init__(self):
        super().__init__()
        self.calls: dict[str, int] = {}


def record_calls() -> CalledBuiltins:
    """Start recording which bounded built-ins the twins call (in this context); returns the live set."""
    called = CalledBuiltins()
    _CALLED.set(called)
    return called


def _bounded(name: str, value, bound):
    counter = _CALL_INDEX.get()
    index = 0
    if counter is not None:
        index = counter[0]
        counter[0] += 1
    called = _CALLED.get()
    if called is not None:
        stage = _STAGE.get()
        called.add((stage, name))
        called.calls[stage] = max(called.calls.get(stage, 0), index + 1)
    value = np.asarray(value)
    moves = _ULP_MOVES.get()
    if moves is not None:
        return moves.move(value, bound)
    directions = _PERTURBATION.get()
    if directions:
        direction = directions[min(index, len(directions) - 1)]
        return (value + direction * bound).astype(value.dtype)
    return value


def _trig_bound(x):
    x = np.asarray(x)
    return np.float64(2.0 ** -11) + np.where(np.abs(x) <= np.pi, 0.0, np.abs(x) * np.finfo(np.float32).eps)


def _exp_bound(x, value):
    return (3 + 2 * np.abs(np.asarray(x, np.float64))) * np.spacing(np.abs(np.asarray(value, np.float32)))


def _log_bound(x, value):
    inside = (np.asarray(x) >= 0.5) & (np.asarray(x) <= 2.0)
    return np.where(inside, 2.0 ** -21, 3 * np.spacing(np.abs(np.asarray(value, np.float32))))


def sin(x):
    return _bounded("sin", np.sin(x), _trig_bound(x))


def cos(x):
    return _bounded("cos", np.cos(x), _trig_bound(x))


def exp(x):
    value = np.exp(x)
    return _bounded("exp", value, _exp_bound(x, value))


def exp2(x):
    value = np.exp2(x)
    return _bounded("exp2", value, _exp_bound(x, value))


def log(x):
    with np.errstate(divide="ignore", invalid="ignore"):
        value = np.log(x)
    return _bounded("log", value, _log_bound(x, value))


def log2(x):
    with np.errstate(divide="ignore", invalid="ignore"):
        value = np.log2(x)
    return _bounded("log2", value, _log_bound(x, value))


class moved_by_ulps:
    """with moved_by_ulps((k0, k1, ...)) as moves: the i-th bounded built-in call of the run returns its value
    moved by k_i of its own ulps (the last k repeating for further calls), a candidate result of the
    built-in that compare's witness search tries. `moves.within(n)` says per row of n (vertices) whether every
    call's moved value stayed within that call's Vulkan bound there (a call on anything but n rows counts
    for every row), and `moves.calls` how many calls the run made."""

    def __init__(self, offsets):
        self.offsets = tuple(int(k) for k in offsets) or (0,)
        self.calls = 0
        self.inside = []  # per moved call, where its result stayed within the bound

    def move(self, value, bound):
        k = self.offsets[min(self.calls, len(self.offsets) - 1)]
        self.calls += 1
        if not k:
            return value
        moved = (value.astype(np.float64) + k * np.spacing(np.abs(value)).astype(np.float64)).astype(value.dtype)
        self.inside.append(np.abs(moved.astype(np.float64) - value) <= bound)
        return moved

    def within(self, rows: int) -> np.ndarray:
        ok = np.ones(rows, bool)
        for inside in self.inside:
            if inside.ndim and inside.shape[0] == rows:
                ok &= inside.reshape(rows, -1).all(axis=1)
            else:
                ok &= bool(np.all(inside))
        return ok

    def __enter__(self):
        self.token = _ULP_MOVES.set(self)
        return self

    def __exit__(self, *exc):
        _ULP_MOVES.reset(self.token)


class perturbed:
    """with perturbed(+1): every bounded built-in returns value + bound; with perturbed((+1, -1)): the i-th
    bounded call of each twin invocation value + d_i * bound, the last d repeating (compare's interval runs,
    at the corners of the box the built-ins' results may lie in)."""

    def __init__(self, direction):
        self.directions = (int(direction),) if np.isscalar(direction) else tuple(int(d) for d in direction)

    def __enter__(self):
        self.token = _PERTURBATION.set(self.directions)

    def __exit__(self, *exc):
        _PERTURBATION.reset(self.token)


# ------------------------------------------------------------------ lighting.glsl


def specular_power(cos_angle, shininess):
    """s = max(x, 0)^shininess; shininess == 0 gives 1 (pow(0, 0) is undefined in GLSL)."""
    dt = cos_angle.dtype
    if shininess == 0.0:
        return np.ones_like(cos_angle)
    base = np.maximum(cos_angle, np.asarray(0.0, dt))
    # GLSL pow is float32 only (fp64 converts around it: precision.glsl REAL_POW); lavapipe's is gallivm's.
    return gallivm.pow(base.astype(np.float32), np.float32(shininess)).astype(dt)


def shade(u: Uniforms, world_position, n, light_count: int, has_specular: bool, blinn: bool, diffuse=None,
          specular=None):
    """lighting.glsl `shade`: L = clamp(ambient + sum_i (kd max(n.l,0) + ks s) radiance_i att_i, 0, 1).
    `diffuse`: kd per fragment (N, 3) (SURFACE_DIFFUSE: the material's times its diffuse_map), else u.diffuse;
    `specular`: ks per fragment likewise (SURFACE_SPECULAR: times the specular_map), else u.specular."""
    dt = world_position.dtype
    kd = u.diffuse[:3, None] if diffuse is None else np.ascontiguousarray(diffuse.T)
    ks = u.specular[:3, None] if specular is None else np.ascontiguousarray(specular.T)
    zero = np.asarray(0.0, dt)
    one = np.asarray(1.0, dt)
    v = normalize(u.camera_position[None, :3] - world_position)
    total = np.zeros_like(world_position)  # GLSL `sum`
    shininess = float(u.specular[3])
    for i in range(light_count):  # LIGHT_COUNT is a specialization constant: a loop over lights, not pixels
        light = u.light_vector[i]
        radiance = u.light_radiance[i]
        l = np.broadcast_to(light[None, :3], world_position.shape)
        att = one
        if light[3] != 0.0:
            to_light = light[None, :3] - world_position
            distance_squared = dot(to_light, to_light)
            with np.errstate(divide="ignore", invalid="ignore"):
                l = to_light * inversesqrt(distance_squared)[..., None]
                if radiance[3] != 0.0:
                    att = (one / distance_squared)[..., None]
        n_dot_l = dot(n, l)
        s = np.zeros_like(n_dot_l)
        if has_specular:
            lit = n_dot_l > zero
            if blinn:
                h = normalize(l + v)
                cos_angle = dot(n, h)
            else:
                r = reflect(-l, n)
                cos_angle = dot(r, v)
            s = np.where(lit, specular_power(np.where(lit, cos_angle, zero), shininess), zero)
        # Built as (3, N) rows, transposed: per component the same two products and one sum, contiguous.
        term = (kd * np.maximum(n_dot_l, zero)[None, :] + ks * s[None, :]).T
        if i == 0 and light_count == 2:  # the ambient joins first: docs/exactness.md, "Light sum order"
            total = u.ambient[None, :3] + term * radiance[None, :3] * att
            continue
        total = total + term * radiance[None, :3] * att
    if light_count == 2:
        return np.clip(total, zero, one)
    return np.clip(u.ambient[None, :3] + total, zero, one)


def phong(u: Uniforms, world_position, n, *, key: PipelineKey):
    """lighting.glsl phong(p, n): for custom twins too (LIGHT_COUNT and HAS_SPECULAR come from `key`)."""
    return shade(u, world_position, n, key.light_count, key.has_specular, blinn=False)


def blinn(u: Uniforms, world_position, n, *, key: PipelineKey):
    """lighting.glsl blinn(p, n)."""
    return shade(u, world_position, n, key.light_count, key.has_specular, blinn=True)


# ------------------------------------------------------------------ mesh.vert / mesh.frag
# The built-in programs are twins like a custom shader's: vertex(u, attributes, *, key, defines) returns
# {"gl_Position": (N, 4), <varying>: (N, width)}; fragment(u, varyings, *, key, defines) returns out_color.


def vertex(u: Uniforms, attributes: dict, *, key: PipelineKey, defines: dict | None = None) -> dict:
    """mesh.vert main(), over the rows of `attributes` (position; normal, color when the object has them)."""
    position = attributes["position"]
    normal, color = attributes.get("normal"), attributes.get("color")
    dt = position.dtype
    shading = key.program.shading
    one = np.ones((len(position), 1), dt)
    object_position = np.concatenate([position, one], axis=1)
    out = {"gl_Position": mat_vec(u.clip_from_object, object_position)}
    if shading == "custom":  # every varying of interface_frag.glsl, for the user's fragment shader
        out["world_position"] = mat_vec(u.world_from_object, object_position)[:, :3]
        out["world_normal"] = (mat_vec(u.normal_from_object[:3, :3], normal) if normal is not None
                               else np.zeros((len(position), 3), dt))
        out["vertex_color"] = (color if color is not None
                               else np.concatenate([np.broadcast_to(u.diffuse[None, :3], (len(position), 3)),
                                                    one], axis=1))
    elif shading in ("phong", "blinn"):
        out["world_position"] = mat_vec(u.world_from_object, object_position)[:, :3]
        out["world_normal"] = mat_vec(u.normal_from_object[:3, :3], normal)
    elif shading in ("gouraud", "flat"):
        p = mat_vec(u.world_from_object, object_position)[:, :3]
        n = normalize(mat_vec(u.normal_from_object[:3, :3], normal))
        out["vertex_color"] = np.concatenate([phong(u, p, n, key=key), one], axis=1)
    elif shading == "unlit" and key.program.vertex_colors:
        out["vertex_color"] = color
    if key.program.texcoords:
        out[interfaces.UV.name] = attributes["texcoord"]
    return out


def fragment(u: Uniforms, varyings: dict, *, key: PipelineKey, defines: dict | None = None, diffuse_map=None,
             specular_map=None):
    """mesh.frag main(): out_color per fragment row; unlit without colors: one color, (4,), for all.
    `diffuse_map`, `specular_map`: the material's Textures when the program samples them."""
    texel = None
    if key.program.diffuse_map:
        # texture() returns float32 whatever the shaders' precision: precision.glsl's real is for lighting.
        texel = sample.texture(diffuse_map, varyings[interfaces.UV.name])
    specular = None
    if key.program.specular_map:
        specular = sample.texture(specular_map, varyings[interfaces.UV.name])[:, :3]
    color = _shaded(u, varyings, key, None if texel is None else texel[:, :3], specular)
    if key.program.opacity:  # HAS_OPACITY: alpha = opacity (times the map's alpha)
        color = np.array(color, copy=True)
        color[..., 3] = u.diffuse[3] if texel is None else np.float32(u.diffuse[3]) * texel[:, 3]
    return color


def _shaded(u: Uniforms, varyings: dict, key: PipelineKey, texel, specular=None):
    """mesh.frag's color before the opacity: lit, vertex-colored or the material's, times the map's rgb;
    `specular`: the specular_map's rgb (Phong and Blinn only)."""
    shading = key.program.shading
    if shading in ("phong", "blinn"):
        model = blinn if shading == "blinn" else phong
        kd = ks = None
        if texel is not None:  # surface_diffuse = object.diffuse.rgb * map, in float (vec3)
            kd = (u.diffuse[None, :3].astype(np.float32) * texel).astype(u.diffuse.dtype)
        if specular is not None:  # surface_specular = object.specular.rgb * map, likewise
            ks = (u.specular[None, :3].astype(np.float32) * specular).astype(u.specular.dtype)
        rgb = shade(u, varyings["world_position"], normalize(varyings["world_normal"]), key.light_count,
                    key.has_specular, blinn=model is blinn, diffuse=kd, specular=ks)
        return np.concatenate([rgb, np.ones((len(rgb), 1), rgb.dtype)], axis=1)
    if "vertex_color" in varyings:
        if texel is None:
            return varyings["vertex_color"]
        color = varyings["vertex_color"].astype(np.float32, copy=True)
        color[:, :3] = color[:, :3] * texel
        return color
    if texel is not None:
        rgb = u.diffuse[None, :3].astype(np.float32) * texel
        return np.concatenate([rgb, np.ones((len(rgb), 1), np.float32)], axis=1)
    return np.concatenate([u.diffuse[:3], np.ones(1, u.diffuse.dtype)])


def varying_names(key: PipelineKey) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(smooth, flat) varyings the program passes from its vertex to its fragment stage, by GLSL name."""
    return key.program.varyings()


def load_twin(path: Path, stage: str):
    """The `vertex` or `fragment` function of a custom shader's numpy twin module."""
    module = twin_module(path)
    fn = getattr(module, stage, None)
    if not callable(fn):
        raise InputError(f"the numpy twin has no {stage}() function for the custom {stage} shader", file=str(path))
    return fn


def twin_module(path: Path):
    """The numpy twin module at `path`, imported once per path and shared by every run of the process (the
    reference, renderer compare's re-runs; tests set its globals to inject bugs)."""
    with _TWINS_LOCK:  # objects are prepared on several threads (pipeline._parallel): import each path once
        module = _TWINS.get(path)
        if module is None:
            spec = importlib.util.spec_from_file_location(f"renderer_twin_{len(_TWINS)}", path)
            module = importlib.util.module_from_spec(spec)
            # No __pycache__ in the user's scene folder: a render writes only the outputs it was asked for.
            writes_bytecode, sys.dont_write_bytecode = sys.dont_write_bytecode, True
            try:
                spec.loader.exec_module(module)
            except Exception as exc:  # the user's module: any failure to import is their input error
                raise InputError(f"the numpy twin does not import: {type(exc).__name__}: {exc}",
                                 file=str(path)) from None
            finally:
                sys.dont_write_bytecode = writes_bytecode
            _TWINS[path] = module
    return module


_TWINS: dict = {}
_TWINS_LOCK = threading.RLock()


# GLSL texture(sampler, uv) for twins: texture(textures["checker"], uv), lavapipe's sampling (reference/sample.py).
texture = sample.texture


class Textures(dict):
    """A custom fragment twin's `textures`: the shader's declared samplers by GLSL name -> Texture, for
    `sample(textures["checker"], uv)`. A name the shader does not declare is the twin's error, named so."""

    def __init__(self, named: dict, twin):
        super().__init__(named)
        self._twin = twin

    def __missing__(self, name):
        code = self._twin.__code__
        declared = ", ".join(self) or "none"
        raise InputError(f"textures[{name!r}]: the fragment shader declares no `uniform sampler2D {name};` "
                         f"(it declares: {declared}); a twin samples what its shader declares",
                         file=shown_path(code.co_filename), line=code.co_firstlineno, key=f"{code.co_name}()")


def _call_twin(twin, stage: str, key: PipelineKey, *args, **keywords):
    _STAGE.set(stage)
    token = _CALL_INDEX.set([0])  # bounded calls are counted per invocation (per thread: a context each)
    try:
        return twin(*args, key=key, defines=dict(key.program.user_defines), **keywords)
    except InputError:
        raise
    except Exception as exc:  # the user's code failed: say where, never a traceback
        raise InputError(f"the numpy twin's {stage}() failed: {type(exc).__name__}: {exc}",
                         file=twin.__code__.co_filename) from None
    finally:
        _CALL_INDEX.reset(token)


def _checked_vertex_outputs(out, twin, key: PipelineKey, count: int) -> dict[str, np.ndarray]:
    """A vertex twin's result, checked: a dict with gl_Position and every varying the fragment stage reads,
    each (count, width). A mistake names the twin's file, its vertex() function and the key."""
    code = twin.__code__
    where = {"file": shown_path(code.co_filename), "line": code.co_firstlineno, "key": f"{twin.__name__}()"}
    smooth, flat = varying_names(key)
    needed = ("gl_Position",) + smooth + flat
    promise = f"a vertex twin returns a dict of {', '.join(needed)} (the fragment stage reads the varyings)"
    if not isinstance(out, dict):
        raise InputError(f"returned {type(out).__name__}, not a dict; {promise}", **where)
    checked = dict(out)
    for name in needed:
        if name not in out:
            raise InputError(f"returned no '{name}'; {promise}", **where)
        value = np.asarray(out[name])
        width = interfaces.OUTPUT_WIDTH[name]
        if value.shape != (count, width):
            raise InputError(f"'{name}' has shape {value.shape}, not ({count}, {width})", **where)
        checked[name] = value
    return checked


def mesh_vert(key: PipelineKey, u: Uniforms, position, normal=None, color=None, twin=None,
              texcoord=None) -> dict[str, np.ndarray]:
    """The vertex stage: the built-in `vertex` twin, or with a custom vertex shader its numpy twin's
    vertex(u, attributes, key=, defines=) (`twin`), whose result is checked. Returns {"gl_Position": (N, 4),
    <varying name>: (N, C)}."""
    dt = u.clip_from_object.dtype
    attributes = {"position": np.asarray(position).astype(dt)}
    if texcoord is not None:  # a vec2 attribute: float32 as bound, whatever the precision
        attributes["texcoord"] = np.asarray(texcoord, np.float32)
    if normal is not None:
        attributes["normal"] = np.asarray(normal).astype(dt)
    if color is not None:
        attributes["color"] = np.asarray(color).astype(dt)
    if key.program.vertex_shader is None:
        return vertex(u, attributes, key=key)
    out = _call_twin(twin, "vertex", key, u, attributes)
    return _checked_vertex_outputs(out, twin, key, len(position))


def mesh_frag(key: PipelineKey, u: Uniforms, varyings: dict[str, np.ndarray], count: int,
              twin=None, textures: tuple = ()) -> np.ndarray:
    """The fragment stage: `out_color` (count, 4) from the interpolated (or flat) varyings, by the
    built-in `fragment` twin or, with a custom fragment shader, its numpy twin's fragment(u, varyings,
    key=, defines=) (`twin`). `textures`: the Textures the program samples, in key.program.sampled's order
    (a custom twin gets them as its `textures` keyword, by GLSL name)."""
    dt = u.diffuse.dtype
    named = dict(zip(key.program.sampled, textures, strict=True))
    if key.program.fragment_shader is None:
        color = fragment(u, varyings, key=key, **named)
        return color if color.ndim == 2 else np.repeat(color.astype(dt)[None], count, axis=0)
    if key.program.samplers:
        out = _call_twin(twin, "fragment", key, u, varyings, textures=Textures(named, twin))
    else:
        out = _call_twin(twin, "fragment", key, u, varyings)
    out = np.asarray(out, dtype=dt)
    if out.shape != (count, 4):
        raise InputError(f"the numpy twin's fragment() returned shape {out.shape}, not ({count}, 4)",
                         file=twin.__code__.co_filename)
    return out
