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


# ---------------------------------------------------------------- files a scene reads: meshes, shaders, includes

FILE_SCENE = ('[output]\nwidth = 12\nheight = 12\n[camera]\nprojection = "perspective"\neye = [0, 0, 4]\n'
              'target = [0, 0, 0]\nfov_y = 40\nnear = 0.1\nfar = 10\n[[lights]]\ntype = "directional"\n'
              'direction = [0, 0, -1]\n')
SECRET = "hunter2_SECRET_VALUE"  # in a file beside the scene's folder: no error may ever echo it
FOLDERS = st.sampled_from(["s", 'we"ird', "back\\slash", "new\nline", "sp ace", "é", "a" * 120])
_NUMBER = st.sampled_from(["0", "1", "-1", "0.5", "2", "1e39", "nan", "inf", "-0", "1e-300", "x", "", "9" * 400])
_COORD = st.sampled_from(["0", "1", "-1", "0.5", "2", "-0", "1e-3"])
_SOUND_OBJ_LINE = st.one_of(
    st.lists(_COORD, min_size=3, max_size=3).map(lambda xs: "v " + " ".join(xs)),
    st.lists(st.sampled_from(["1", "2", "3", "4", "5", "-1"]), min_size=3, max_size=4).map(
        lambda xs: "f " + " ".join(xs)),
)
_HOSTILE_OBJ_LINE = st.one_of(
    st.lists(_NUMBER, max_size=8).map(lambda xs: "v " + " ".join(xs)),
    st.lists(_NUMBER, max_size=4).map(lambda xs: "vn " + " ".join(xs)),
    st.lists(st.sampled_from(["1", "2", "3", "4", "-1", "0", "99", "1/1/1", "2//2", "x", "1/", "4294967296"]),
             max_size=5).map(lambda xs: "f " + " ".join(xs)),
    st.sampled_from(["", "# c", "o obj", "g g", "s 1", "usemtl m", "mtllib nope.mtl", "vt 0 0", "l 1 2", "\x00",
                     "é", "v", "f", "\r"]),
    st.text(max_size=16),
)
# One line in 12 hostile: most files get far enough for trimesh and the loader's own checks.
_OBJ_LINE = st.integers(0, 11).flatmap(lambda k: _HOSTILE_OBJ_LINE if k == 5 else _SOUND_OBJ_LINE)
_TRIANGLE = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"


@st.composite
def mesh_files(draw) -> tuple[str, bytes]:
    """(suffix, content): an OBJ of hostile lines, a PLY header and body out of step, a binary STL whose
    triangle count disagrees with its length, or random bytes under any of the three names."""
    kind = draw(st.sampled_from(["obj", "obj", "ply", "stl", "random"]))
    if kind == "obj":
        lines = draw(st.lists(_OBJ_LINE, max_size=10))
        text = (_TRIANGLE if draw(st.booleans()) else "") + "\n".join(lines) + "\n"
        return ".obj", text.encode("utf-8")
    if kind == "ply":
        count = draw(st.sampled_from([0, 1, 3, 4, 10**9, -1]))
        faces = draw(st.sampled_from([0, 1, 2, 10**9]))
        rows = ["0 0 0", "1 0 0", "0 1 0", "3 0 1 2", "3 0 1 9", "x", "1e39 0 0", "nan 0 0", "4 0 1 2 3", ""]
        body = "\n".join(draw(st.lists(st.sampled_from(rows), max_size=8)))
        header = (f"ply\nformat {draw(st.sampled_from(['ascii', 'binary_little_endian', 'nonsense']))} 1.0\n"
                  f"element vertex {count}\nproperty float x\nproperty float y\nproperty float z\n"
                  f"element face {faces}\nproperty list uchar int vertex_indices\nend_header\n")
        return ".ply", (header + body + "\n").encode()
    if kind == "stl":
        import struct

        triangles = draw(st.integers(0, 3))
        claimed = draw(st.sampled_from([triangles, 0, 1, 2**32 - 1, triangles + 1]))
        facets = b"".join(struct.pack("<12fH", *draw(st.lists(st.sampled_from([0.0, 1.0, -1.0, math.nan, 3.4e38,
                                                                                 math.inf]), min_size=12,
                                                               max_size=12)), 0) for _ in range(triangles))
        return ".stl", b"\0" * 80 + struct.pack("<I", claimed) + facets
    return draw(st.sampled_from([".obj", ".ply", ".stl"])), draw(st.binary(max_size=200))


_INCLUDE_NAMES = ["a.glsl", "b.glsl", "m.frag", "lib/c.glsl", "missing.glsl", "../secret.txt", "../../secret.txt",
                  "/etc/hostname", "lib/../a.glsl", "fifo.glsl"]
_BODIES = ["", "float f_NAME() { return 1.0; }\n", "float f_NAME();\n", "float \u00e9 = 1.0;\n", "#version 450\n",
           "// \u00e9 in a comment\n", "#define X(a) X(a) X(a)\n", "void main() { }\n", "}\n"]


@st.composite
def shader_trees(draw) -> dict:
    """A scene whose custom fragment shader and its includes form a random graph: self and mutual
    includes with or without guards, names reaching out of the scene's folder, missing files, a FIFO,
    non-ASCII text, bodies that do not link; the scene's folder sometimes has a hostile name. Returns
    {"folder", "files": {relative path: bytes}, "scene"} for `write_case`."""
    files = {}
    for name in ("m.frag", "a.glsl", "b.glsl", "lib/c.glsl"):
        if name != "m.frag" and not draw(st.booleans()):
            continue
        guard = draw(st.booleans())
        stem = name.replace("/", "_").replace(".", "_").upper()
        lines = [f"#ifndef {stem}\n#define {stem}\n"] if guard else []
        for include in draw(st.lists(st.sampled_from(_INCLUDE_NAMES), max_size=3)):
            lines.append(f'#include "{include}"\n')
        lines.append(draw(st.sampled_from(_BODIES)).replace("NAME", stem))
        if name == "m.frag":
            lines.append(draw(st.sampled_from(["void main() { out_color = vec4(1.0); }\n",
                                               "void mian() { out_color = vec4(1.0); }\n",
                                               "void main() { out_color = vec4(f_M_FRAG()); }\n", ""])))
        if guard:
            lines.append("#endif\n")
        files[name] = "".join(lines).encode()
    scene = FILE_SCENE + '[[objects]]\nmesh = "sphere"\nsubdivisions = 4\nfragment = "m.frag"\n'
    if draw(st.booleans()):
        scene += '[shaders]\ninclude = ["lib"]\n'
    return {"folder": draw(FOLDERS), "files": files, "scene": scene, "fifo": "fifo.glsl"}


@st.composite
def mesh_scenes(draw) -> dict:
    """A scene naming one hostile mesh file (mesh_files), or a FIFO or /dev/zero under a mesh's name."""
    suffix, data = draw(mesh_files())
    special = draw(st.sampled_from([None] * 9 + ["fifo", "zero", "dir"]))
    scene = FILE_SCENE + f'[[objects]]\nmesh = "m{suffix}"\n'
    return {"folder": draw(FOLDERS), "files": {} if special else {f"m{suffix}": data}, "scene": scene,
            "fifo": f"m{suffix}" if special == "fifo" else None, "zero": f"m{suffix}" if special == "zero" else None,
            "dir": f"m{suffix}" if special == "dir" else None}


def write_case(case: dict, root) -> str:
    """Lay a case out under `root` (a fresh folder): its files in case["folder"], the secret beside it;
    returns the scene's path."""
    import os
    from pathlib import Path

    root = Path(root)
    (root / "secret.txt").write_text(SECRET + "\n")
    folder = root / case["folder"]
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "secret.txt").unlink(missing_ok=True)
    for name, data in case["files"].items():
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).write_bytes(data)
    (folder / "lib").mkdir(exist_ok=True)
    if case.get("fifo"):
        os.mkfifo(folder / case["fifo"])
    if case.get("zero"):
        os.symlink("/dev/zero", folder / case["zero"])
    if case.get("dir"):
        (folder / case["dir"]).mkdir()
    (folder / "scene.toml").write_text(case["scene"])
    return str(folder / "scene.toml")


def check_file_case(scene_path: str) -> str:
    """Loading the scene gives a Scene or one printable InputError line that never echoes the secret."""
    from renderer.errors import InputError
    from renderer.scene import load_scene

    try:
        load_scene(scene_path)
    except InputError as exc:
        message = str(exc)
        assert message and message.isprintable(), repr(message)
        assert SECRET not in message, message
        return "refused"
    return "loaded"


# ---------------------------------------------------------------- batch SPECs


@st.composite
def spec_texts(draw) -> str:
    """A batch SPEC: jobs naming good, missing, device and folder scenes, names long or hostile, sweeps
    and frames up to 10^8, sometimes a [limits] table. Scenes are relative to the SPEC's folder, which
    holds `good.toml` (see check_spec)."""
    doc: dict = {}
    if draw(st.integers(0, 4)) == 0:
        doc["limits"] = {"jobs": draw(st.sampled_from([1, 10, 1000, 0, -1]))}
    jobs = []
    for _ in range(draw(st.integers(0, 3))):
        job: dict = {"scene": draw(st.sampled_from(["good.toml", "good.toml", "missing.toml", "/dev/zero", ".",
                                                    "/dev/null", "fifo.toml", ""]))}
        if draw(st.booleans()):
            job["name"] = draw(st.sampled_from(["a" * 300, "é" * 200, "x", "../up", "a/b", ".hidden", "", "n" * 255,
                                                "\x1b[2J"]))
        if draw(st.booleans()):
            width = draw(st.sampled_from([1, 2, 10, 1000]))
            job["sweep"] = {"output.width": list(range(1, width + 1)),
                            **({"output.height": list(range(1, width + 1))} if draw(st.booleans()) else {})}
        if draw(st.booleans()):
            job["frames"] = draw(st.sampled_from([1, 3, 100_001, 10**8, 0, -1]))  # 100,001: just over the limit
        if draw(st.booleans()):
            job["set"] = {"output.width": draw(_wild(st.just(8)))}
        jobs.append(job)
    if jobs:
        doc["jobs"] = jobs
    return dumps(doc)


def check_spec(text: str, folder) -> str:
    """load_spec gives jobs within the limit whose PNG names fit a file system, or one InputError line."""
    import os
    from pathlib import Path

    from renderer.batching.spec import MAX_JOBS, load_spec
    from renderer.errors import InputError

    folder = Path(folder)
    (folder / "good.toml").write_text(FILE_SCENE)
    if not (folder / "fifo.toml").exists():
        os.mkfifo(folder / "fifo.toml")
    (folder / "spec.toml").write_text(text, encoding="utf-8")
    try:
        jobs = load_spec(folder / "spec.toml")
    except InputError as exc:
        assert str(exc) and str(exc).isprintable(), repr(str(exc))
        return "refused"
    assert len(jobs) <= MAX_JOBS
    assert all(len(job.output.encode()) <= 255 for job in jobs), [job.output for job in jobs]
    return "loaded"
