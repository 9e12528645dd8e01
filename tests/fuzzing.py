"""Hostile scenes for the fuzz suite (tests/test_fuzz.py) and the long run (benchmarks/fuzz.py).

Two hypothesis strategies hand on TOML text: `structured_scenes` builds scenes key by key, mostly
well-formed (so that many load and render) with every value sometimes replaced by something hostile —
wrong types, huge or non-finite numbers, 4,301-digit integers, control characters, long strings, deep
nesting, unknown keys, paths to FIFOs and devices; `mutated_scenes` splices random text into a valid
scene. `check_outcome` is the property: loading gives a Scene or ONE InputError line, rendering gives
a finite image of the asked size or an InputError, nothing else (no crash, no other exception).
"""

from __future__ import annotations

import math

from hypothesis import strategies as st

SMALL = st.integers(min_value=1, max_value=24)
WILD_INTS = st.sampled_from([0, -1, 3, 16385, 2**31, 2**63, 10**30, 10**400, 9 * 10**4300])  # the last: 4,301 digits
WILD_FLOATS = st.sampled_from([0.0, -0.0, 1e-300, -1e-300, 1e-45, 1e38, 1e39, 3.5e38, 1e300, math.inf,
                               -math.inf, math.nan, 2.0**24, 2.0**25])
WILD_STRINGS = st.sampled_from(["", "\x1b]0;PWNED\x07\nerror: forged", "é", "a" * 5000, "../" * 90 + "x.obj",
                                "/dev/zero", "/dev/null", "/proc/self/mem", "m" * 300 + ".obj", "\u2028", "sphere",
                                "cube", "teapot", "nope.obj", "x.frag"])


HOSTILE = st.one_of(WILD_INTS, WILD_FLOATS, WILD_STRINGS, st.booleans(), st.lists(st.integers(-3, 3), max_size=5),
                    st.recursive(st.integers(0, 1), lambda s: st.lists(s, min_size=1, max_size=2), max_leaves=8))


def _wild(inner):
    """Mostly `inner`; one time in 40 a hostile value of any kind (a scene has ~20 values: about half
    of the scenes carry one, the other half get far enough to render)."""
    # 17, not 0: hypothesis draws the ends of a range far more often than 1 in 40
    return st.integers(0, 39).flatmap(lambda k: HOSTILE if k == 17 else inner)


def _vec(n, lo=-4.0, hi=4.0):
    return st.lists(st.floats(lo, hi, allow_nan=False), min_size=n, max_size=n)


@st.composite
def structured_scenes(draw) -> str:
    doc: dict = {}
    size = draw(st.tuples(SMALL, SMALL))
    doc["output"] = {"width": draw(_wild(st.just(size[0]))), "height": draw(_wild(st.just(size[1])))}
    if draw(st.booleans()):
        doc["output"]["samples"] = draw(_wild(st.sampled_from([1, 4])))
    if draw(st.booleans()):
        doc["output"]["format"] = draw(_wild(st.sampled_from(["rgba8", "rgba16f", "rgba32f"])))
    if draw(st.booleans()):
        doc["output"]["background"] = draw(_wild(_vec(4, 0.0, 1.0)))
    projection = draw(st.sampled_from(["screen", "perspective", "orthographic"]))
    camera = {"projection": draw(_wild(st.just(projection)))}
    if projection != "screen":
        camera.update(eye=draw(_wild(st.just([0.0, 0.0, 4.0]) | _vec(3))), target=draw(_wild(st.just([0.0] * 3))),
                      near=draw(_wild(st.just(0.1))), far=draw(_wild(st.just(50.0))))
        if projection == "perspective":
            camera["fov_y"] = draw(_wild(st.floats(1.0, 170.0)))
        else:
            camera.update(left=-2.0, right=2.0, bottom=-2.0, top=2.0)
    doc["camera"] = camera
    if draw(st.booleans()):
        doc["render"] = {k: draw(_wild(st.booleans())) for k in draw(st.sets(st.sampled_from(
            ["depth_test", "reversed_z", "camera_relative"]), max_size=2))}
        if draw(st.booleans()):
            doc["render"]["cull"] = draw(_wild(st.sampled_from(["none", "back", "front"])))
    lights = []
    for _ in range(draw(st.integers(0, 3))):
        if draw(st.booleans()):
            lights.append({"type": "point", "position": draw(_wild(_vec(3)))})
        else:
            lights.append({"type": "directional", "direction": draw(_wild(_vec(3) | st.just([1e-300, 0, -1e-300])))})
        if draw(st.booleans()):
            lights[-1]["intensity"] = draw(_wild(st.floats(0, 4)))
    if lights:
        doc["lights"] = lights
    if draw(st.booleans()):
        doc["materials"] = [{"name": "m", "diffuse": draw(_wild(_vec(3, 0, 1))),
                             "specular": draw(_wild(_vec(3, 0, 1))), "shininess": draw(_wild(st.floats(0, 200)))}]
    objects = []
    for _ in range(draw(st.integers(1, 2))):
        obj: dict = {}
        if projection == "screen" or draw(st.booleans()):
            w, h = size
            corner = st.lists(st.floats(-4, 28, allow_nan=False), min_size=3, max_size=3)
            count = draw(st.sampled_from([3, 6, 3, 6, 4, 5, 2, 1, 7]))
            vertices = [draw(_wild(corner)) for _ in range(count)]
            obj["vertices"] = [[v[0], v[1], min(max(v[2] / 28, 0), 1)] if isinstance(v, list) and len(v) == 3
                               and all(isinstance(c, float) for c in v) else v for v in vertices]
            if draw(st.booleans()):
                obj["topology"] = draw(_wild(st.sampled_from(["triangle_list", "triangle_strip", "triangle_fan",
                                                              "line_list", "line_strip", "point_list"])))
            if draw(st.booleans()):
                obj["colors"] = [draw(_wild(_vec(3, 0, 1))) for _ in range(len(vertices))]
            if draw(st.booleans()):
                n = draw(st.sampled_from([3, 6, 3, 4, 1]))
                obj["indices"] = [draw(_wild(st.integers(0, count - 1))) for _ in range(n)]
        else:
            obj["mesh"] = draw(_wild(st.sampled_from(["sphere", "cube", "plane", "torus"])))
            if draw(st.booleans()):
                obj["subdivisions"] = draw(_wild(st.integers(1, 6)))
        if draw(st.booleans()):
            obj["shading"] = draw(_wild(st.sampled_from(["phong", "blinn", "gouraud", "flat", "unlit"])))
        if doc.get("materials") and draw(st.booleans()):
            obj["material"] = "m"
        if draw(st.booleans()):
            obj["transform"] = draw(st.lists(st.one_of(
                st.fixed_dictionaries({"scale": _wild(st.floats(0.1, 3))}),
                st.fixed_dictionaries({"translate": _wild(_vec(3))}),
                st.fixed_dictionaries({"rotate": st.fixed_dictionaries({"axis": _wild(_vec(3)),
                                                                        "degrees": _wild(st.floats(-360, 360))})}),
            ), max_size=3))
        objects.append(obj)
    doc["objects"] = objects
    if draw(st.integers(0, 9)) == 5:  # an unknown or hostile key somewhere
        section = draw(st.sampled_from(["output", "camera"]))
        doc[section][draw(WILD_STRINGS) or "k"] = draw(_wild(st.integers()))
    return dumps(doc)


@st.composite
def mutated_scenes(draw, base: str) -> str:
    """`base` with a few random slices replaced by random text (printable, control and non-ASCII)."""
    text = base
    for _ in range(draw(st.integers(1, 4))):
        at = draw(st.integers(0, len(text)))
        cut = draw(st.integers(0, 12))
        insert = draw(st.one_of(st.text(max_size=12), st.sampled_from(["[", "]", "{", "}", "=", '"', "'", "\n",
                                                                      "[[objects]]\n", "1e39", "nan", "9" * 400,
                                                                      "[" * 200, "."])))
        text = text[:at] + insert + text[at + cut:]
    return text


# ---------------------------------------------------------------- a small TOML writer


def _key(k: str) -> str:
    return k if k and all(c.isalnum() or c in "_-" for c in k) and k.isascii() else _string(k)


def _string(s: str) -> str:
    out = []
    for ch in s:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ch.isprintable() and ch != "\x7f":
            out.append(ch)
        else:
            out.append(f"\\u{ord(ch):04x}" if ord(ch) < 0x10000 else f"\\U{ord(ch):08x}")
    return '"' + "".join(out) + '"'


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v) if abs(v) < 10**4300 else "9" * 4301
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def dumps(doc: dict) -> str:
    lines = []
    for name, section in doc.items():
        if isinstance(section, list):
            for table in section:
                lines.append(f"[[{name}]]")
                lines += [f"{_key(k)} = {_value(v)}" for k, v in table.items()]
        else:
            lines.append(f"[{name}]")
            lines += [f"{_key(k)} = {_value(v)}" for k, v in section.items()]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------- the property


def check_outcome(text: str, renderer=None) -> str:
    """Load `text` (and render it with `renderer` if it loads): returns "refused", "rendered" or "loaded".
    Raises AssertionError for anything but a Scene or an InputError with a one-line, printable message."""
    import numpy as np

    from renderer.errors import InputError
    from renderer.scene import parse_scene

    try:
        scene = parse_scene(text, "fuzz.toml")
    except InputError as exc:
        message = str(exc)
        assert message.isprintable() and message, repr(message)
        return "refused"
    if renderer is None:
        return "loaded"
    try:
        image = renderer.render(scene).image
    except InputError as exc:
        assert str(exc).isprintable(), repr(str(exc))
        return "refused"
    assert image.shape == (scene.output.height, scene.output.width, 4), image.shape
    assert np.isfinite(image.astype(np.float32)).all()
    return "rendered"
