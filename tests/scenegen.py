"""Random valid scenes over the whole scene format, for the exactness tier and benchmark.

`generate(seed, scene_dir)` hands on the TOML text of one scene that loads (tests/test_exactness.py
checks it over many seeds): 0-16 lights of both types with and without attenuation, materials with
ambient, specular zero or not and shininess 0, integer or not, every shading model mixed in one
scene, the built-in meshes and the shipped mesh files, raw vertices of every topology (with colors,
normals, indices), transforms with non-uniform scale, mirroring and matrices, perspective,
orthographic and screen cameras, near- and far-plane cuts, sizes from 1x1 to 2048 (mostly small),
1x/4x, every output format, culling ("auto" too), reversed-Z, camera-relative, no depth test, custom shaders
with their twins. Paths to meshes and shaders are written relative to `scene_dir`, where the scene
file is to live. The same seed gives the same text. Used by tests/test_exactness.py and
benchmarks/exactness.py; the scene's cost is kept small on average (a reference render and a
capture render of it should take well under a second): large images and the 70k-triangle bunny are
a thin tail.
"""

from __future__ import annotations

import math
import os
import random
from pathlib import Path

from fuzzing import dumps

ROOT = Path(__file__).resolve().parent.parent
MESH_FILES = (ROOT / "tests" / "data" / "meshes" / "spot.obj", ROOT / "scenes" / "meshes" / "stanford-bunny.obj")
SCENE_SHADERS = ROOT / "scenes" / "shaders"
TEST_SHADERS = ROOT / "tests" / "shaders"
# (vertex, fragment, twin): custom shaders that ship with a twin. A vertex-only program feeds the built-in
# fragment stage of the object's shading model; a fragment-only one replaces the shading model. (Not
# lambert.vert with stripes.frag: stripes_twin.py loads lambert_twin.py beside it, a file `renderer batch`
# does not know to ship.)
CUSTOM_PROGRAMS = (
    (None, SCENE_SHADERS / "toon.frag", SCENE_SHADERS / "toon_twin.py"),
    (None, SCENE_SHADERS / "normals.frag", SCENE_SHADERS / "normals_twin.py"),
    (None, SCENE_SHADERS / "checker.frag", SCENE_SHADERS / "checker_twin.py"),
    (None, TEST_SHADERS / "stripes.frag", TEST_SHADERS / "stripes_twin.py"),
    (TEST_SHADERS / "lambert.vert", TEST_SHADERS / "lambert.frag", TEST_SHADERS / "lambert_twin.py"),
    (SCENE_SHADERS / "wobble.vert", None, SCENE_SHADERS / "wobble_twin.py"),
    (TEST_SHADERS / "lambert.vert", None, TEST_SHADERS / "lambert_twin.py"),
)
# Drawn in wobble's place half the time (so that the scenes of the seeds that draw no wobble stay as they
# were): two bounded built-ins of one argument, sin and cos, in every output.
TWIST = (SCENE_SHADERS / "twist.vert", None, SCENE_SHADERS / "twist_twin.py")
TOPOLOGIES = ("triangle_list", "triangle_strip", "triangle_fan", "line_list", "line_strip", "point_list")
LIT = ("phong", "blinn", "gouraud", "flat")


def generate(seed: int, scene_dir: str | os.PathLike = ROOT) -> str:
    """The TOML text of scene number `seed`, its file paths relative to `scene_dir`."""
    return dumps(generate_document(seed, scene_dir))


def generate_document(seed: int, scene_dir: str | os.PathLike = ROOT) -> dict:
    """The scene as TOML's data (tables as dicts), before it is written out."""
    doc = _Scene(random.Random(seed), Path(scene_dir)).document()
    # A multisampled scene reads its varyings at the pixel centre one time in three: drawn from a stream of
    # its own, so that the rest of every seed's scene stays what it was.
    if doc.get("output", {}).get("samples") == 4 and random.Random(f"interpolation {seed}").random() < 1 / 3:
        doc.setdefault("render", {})["interpolation"] = "center"
    return doc


class _Scene:
    def __init__(self, rng: random.Random, scene_dir: Path):
        self.rng = rng
        self.scene_dir = scene_dir
        self.defines: dict = {}

    # ------------------------------------------------------------ small draws

    def chance(self, p: float) -> bool:
        return self.rng.random() < p

    def uniform(self, lo: float, hi: float, digits: int = 4) -> float:
        return round(self.rng.uniform(lo, hi), digits)

    def vec(self, n: int, lo: float, hi: float) -> list[float]:
        return [self.uniform(lo, hi) for _ in range(n)]

    def nonzero_vec(self, lo: float = -1.0, hi: float = 1.0) -> list[float]:
        while True:
            v = self.vec(3, lo, hi)
            if math.dist(v, (0, 0, 0)) > 0.05:
                return v

    def path(self, target: Path) -> str:
        return os.path.relpath(target, self.scene_dir)

    def size(self) -> int:
        """Mostly small (quick), a tail up to 2048; 1 itself now and then."""
        r = self.rng.random()
        if r < 0.04:
            return 1
        if r < 0.88:
            return int(round(math.exp(self.rng.uniform(math.log(2), math.log(96)))))
        if r < 0.98:
            return self.rng.randint(97, 400)
        return self.rng.randint(401, 2048)

    # ------------------------------------------------------------ sections

    def document(self) -> dict:
        rng = self.rng
        doc: dict = {}
        width, height = (1, 1) if self.chance(0.02) else (self.size(), self.size())
        if width * height > 600 * 600:  # a large image stays one long dimension, not a large area
            height = min(height, 96)
        output: dict = {"width": width, "height": height}
        if self.chance(0.25):
            output["samples"] = 4
        elif self.chance(0.1):
            output["samples"] = 1
        fmt = rng.choice(["rgba8", "rgba8", "rgba8", "rgba16f", "rgba32f", None])
        if fmt:
            output["format"] = fmt
        if self.chance(0.5):
            output["background"] = self.vec(4, 0.0, 1.0)
        doc["output"] = output
        projection = rng.choice(["perspective", "perspective", "perspective", "orthographic", "orthographic",
                                 "screen"])
        doc["camera"] = self.camera(projection)
        render = self.render(projection)
        if render:
            doc["render"] = render
        screen = projection == "screen"
        if not screen:
            lights = self.lights()
            if lights:
                doc["lights"] = lights
        materials = self.materials()
        if materials:
            doc["materials"] = materials
        names = [m["name"] for m in materials]
        count = rng.choice([1, 1, 2, 2, 3, 3, 4, 5, 6])
        objects = [self.screen_object(width, height) if screen else self.object(names) for _ in range(count)]
        if self.defines or self.chance(0.1):
            doc["shaders"] = {"defines": self.defines or {"UNUSED": 1}}
        doc["objects"] = _unique_names(objects)
        return doc

    def camera(self, projection: str) -> dict:
        if projection == "screen":
            return {"projection": "screen"}
        rng = self.rng
        target = self.vec(3, -0.3, 0.3) if self.chance(0.5) else [0.0, 0.0, 0.0]
        distance = self.uniform(2.0, 8.0)
        direction = self.nonzero_vec()
        norm = math.dist(direction, (0, 0, 0))
        eye = [round(t + distance * d / norm, 4) for t, d in zip(target, direction, strict=True)]
        camera: dict = {"projection": projection, "eye": eye, "target": target}
        up = [0.0, 1.0, 0.0]
        if self.chance(0.3):
            up = self.nonzero_vec()
        # up must not be parallel to the view direction
        view = [t - e for t, e in zip(target, eye, strict=True)]
        cross = (up[1] * view[2] - up[2] * view[1], up[2] * view[0] - up[0] * view[2],
                 up[0] * view[1] - up[1] * view[0])
        if math.dist(cross, (0, 0, 0)) < 0.1 * math.dist(up, (0, 0, 0)) * math.dist(view, (0, 0, 0)):
            up = [1.0, 0.0, 0.0] if abs(view[0]) < abs(view[1]) else [0.0, 1.0, 0.0]
        if up != [0.0, 1.0, 0.0] or self.chance(0.2):
            camera["up"] = up
        r = rng.random()
        if r < 0.15:  # the near plane cuts through the objects
            near = self.uniform(max(distance - 1.6, 0.05), distance - 0.2)
        elif r < 0.25:
            near = self.uniform(0.001, 0.05)
        else:
            near = self.uniform(0.05, 1.0)
        if projection == "orthographic" and self.chance(0.2):
            near = -self.uniform(0.0, 3.0)
        r = rng.random()
        if r < 0.1:  # the far plane cuts through them
            far = max(near + 0.1, self.uniform(distance - 1.0, distance + 1.0))
        elif r < 0.15:
            far = self.uniform(1e3, 1e5, 1)
        else:
            far = near + self.uniform(distance + 2.0, 40.0)
        camera["near"], camera["far"] = near, round(far, 4)
        if projection == "perspective":
            camera["fov_y"] = self.uniform(10.0, 120.0, 2)
        else:
            half = self.uniform(0.8, 4.0)
            aspect = self.uniform(0.5, 2.0)
            cx, cy = self.vec(2, -0.5, 0.5)
            camera.update(left=round(cx - half * aspect, 4), right=round(cx + half * aspect, 4),
                          bottom=round(cy - half, 4), top=round(cy + half, 4))
        return camera

    def render(self, projection: str) -> dict:
        render: dict = {}
        if self.chance(0.4):
            render["cull"] = self.rng.choice(["none", "back", "front", "auto", "auto"])
        if self.chance(0.15):
            render["depth_test"] = False
        elif self.chance(0.1):
            render["depth_test"] = True
        if projection != "screen" and render.get("depth_test", True) and self.chance(0.25):
            render["reversed_z"] = True
        if projection != "screen" and self.chance(0.2):
            render["camera_relative"] = True
        if self.chance(0.05):
            render["precision"] = "fp32"
        return render

    def lights(self) -> list[dict]:
        r = self.rng.random()
        count = 0 if r < 0.1 else self.rng.randint(1, 3) if r < 0.7 else self.rng.randint(4, 16)
        lights = []
        for _ in range(count):
            if self.chance(0.5):
                light: dict = {"type": "point", "position": self.vec(3, -5.0, 5.0)}
                if self.chance(0.3):
                    light["attenuation"] = "inverse_square"
                elif self.chance(0.1):
                    light["attenuation"] = "none"
            else:
                light = {"type": "directional", "direction": self.nonzero_vec()}
            if self.chance(0.4):
                light["color"] = self.vec(3, 0.0, 1.0)
            if self.chance(0.4):
                light["intensity"] = self.rng.choice([0.0, self.uniform(0.0, 3.0), self.uniform(5.0, 30.0)])
            lights.append(light)
        return lights

    def materials(self) -> list[dict]:
        materials = []
        for i in range(self.rng.choice([0, 1, 1, 2, 3, 4])):
            m: dict = {"name": f"m{i}"}
            if self.chance(0.6):
                m["ambient"] = self.vec(3, 0.0, 0.3)
            if self.chance(0.8):
                m["diffuse"] = self.vec(3, 0.0, 1.0)
            if self.chance(0.6):
                m["specular"] = self.vec(3, 0.0, 1.0) if self.chance(0.85) else [0.0, 0.0, 0.0]
            r = self.rng.random()
            if r < 0.1:
                m["shininess"] = 0.0
            elif r < 0.45:
                m["shininess"] = float(self.rng.choice([1, 2, 4, 5, 8, 10, 16, 20, 32, 50, 64, 100, 128]))
            elif r < 0.85:
                m["shininess"] = self.uniform(0.05, 200.0, 3)
            materials.append(m)
        return materials

    # ------------------------------------------------------------ objects

    def transform(self) -> list[dict]:
        steps = []
        for _ in range(self.rng.choice([0, 1, 1, 2, 3, 4])):
            kind = self.rng.choice(["translate", "rotate", "rotate", "scale", "scale3", "mirror", "matrix"])
            if kind == "translate":
                steps.append({"translate": self.vec(3, -1.2, 1.2)})
            elif kind == "rotate":
                steps.append({"rotate": {"axis": self.nonzero_vec(), "degrees": self.uniform(-360.0, 360.0, 2)}})
            elif kind == "scale":
                steps.append({"scale": self.uniform(0.3, 1.6)})
            elif kind == "scale3":
                steps.append({"scale": [self.uniform(0.2, 2.0) * self.rng.choice([1, 1, 1, -1]) for _ in range(3)]})
            elif kind == "mirror":
                axis = self.rng.randrange(3)
                steps.append({"scale": [-1.0 if a == axis else 1.0 for a in range(3)]})
            else:
                rows = [[round(self.uniform(-1.0, 1.0) + (1.0 if i == j else 0.0), 4) for j in range(3)]
                        + [self.uniform(-1, 1)] for i in range(3)]
                if abs(_det3(rows)) < 0.05:
                    rows = [[1.0 if i == j else 0.0 for j in range(3)] + [rows[i][3]] for i in range(3)]
                steps.append({"matrix": rows + [[0.0, 0.0, 0.0, 1.0]]})
        return steps

    def mesh(self, obj: dict):
        rng = self.rng
        r = rng.random()
        if r < 0.04:
            obj["mesh"] = self.path(MESH_FILES[0])
            obj["_scale"] = 1.0
            return
        if r < 0.05:
            obj["mesh"] = self.path(MESH_FILES[1])
            obj["_scale"] = 8.0  # the bunny is 0.15 across
            return
        name = rng.choice(["sphere", "sphere", "cube", "plane", "torus", "teapot"])
        obj["mesh"] = name
        if name in ("sphere", "torus") and self.chance(0.8):
            obj["subdivisions"] = rng.randint(3, 24)
        elif name == "cube" and self.chance(0.5):
            obj["subdivisions"] = rng.randint(1, 4)
        elif name == "plane" and self.chance(0.5):
            obj["subdivisions"] = rng.randint(1, 8)
        if name == "sphere" and self.chance(0.4):
            obj["radius"] = self.uniform(0.2, 1.5)
        elif name in ("cube", "plane") and self.chance(0.4):
            obj["size"] = self.uniform(0.3, 3.0)
        elif name == "torus" and self.chance(0.4):
            obj["major_radius"] = self.uniform(0.4, 1.2)
            obj["minor_radius"] = self.uniform(0.05, 0.4)
        elif name == "teapot" and self.chance(0.4):
            obj["size"] = self.uniform(0.3, 1.5)

    def raw(self, obj: dict, *, lo: list[float], hi: list[float], zrange=None) -> str:
        rng = self.rng
        topology = rng.choice(TOPOLOGIES)
        n = rng.randint(1, 12)
        minimum = {"triangle_list": 3, "triangle_strip": 3, "triangle_fan": 3, "line_list": 2, "line_strip": 2,
                   "point_list": 1}[topology]
        n = max(n, minimum)
        use_indices = self.chance(0.3)
        count = rng.randint(minimum, 15) if use_indices else n
        multiple = {"triangle_list": 3, "line_list": 2}.get(topology, 1)
        count -= count % multiple
        if not use_indices:
            n = count
        vertices = []
        for _ in range(n):
            v = [self.uniform(lo[a], hi[a], 3) for a in range(3)]
            if zrange is not None:
                v[2] = self.uniform(*zrange, 3)
            vertices.append(v)
        obj["vertices"] = vertices
        if topology != "triangle_list" or self.chance(0.5):
            obj["topology"] = topology
        if self.chance(0.5):
            width = rng.choice([3, 4])
            obj["colors"] = [self.vec(width, 0.0, 1.0) for _ in range(n)]
        if use_indices:
            obj["indices"] = [rng.randrange(n) for _ in range(count)]
        return topology

    def object(self, materials: list[str]) -> dict:
        rng = self.rng
        obj: dict = {}
        if self.chance(0.7):
            self.mesh(obj)
            triangles, has_normals = True, True
        else:
            topology = self.raw(obj, lo=[-1.5] * 3, hi=[1.5] * 3)
            triangles = topology.startswith("triangle")
            has_normals = self.chance(0.5)
            if has_normals:
                obj["normals"] = [self.nonzero_vec() for _ in obj["vertices"]]
        program = None
        if obj.get("mesh") and self.chance(0.25):
            program = rng.choice(CUSTOM_PROGRAMS)
            if program[0] is not None and program[0].name == "wobble.vert" and self.chance(0.5):
                program = TWIST
            vertex, fragment, twin = program
            if vertex is not None:
                obj["vertex"] = self.path(vertex)
            if fragment is not None:
                obj["fragment"] = self.path(fragment)
            obj["twin"] = self.path(twin)
            if vertex is not None and vertex.name == "wobble.vert":
                self.defines.setdefault("AMPLITUDE", self.uniform(0.01, 0.2))
            if vertex is not None and vertex.name == "twist.vert":
                self.defines.setdefault("TWIST", self.uniform(-12.0, 12.0))
            if fragment is not None and fragment.name == "toon.frag" and self.chance(0.5):
                self.defines.setdefault("BANDS", rng.randint(2, 6))
            if fragment is not None and fragment.name == "checker.frag" and self.chance(0.5):
                self.defines.setdefault("CELL", self.uniform(0.05, 0.5))
        if program is None or program[1] is None:
            choices = ["phong", "blinn", "gouraud", "unlit"]
            if triangles and program is None:
                choices.append("flat")
            if program is not None and program[2].name == "wobble_twin.py":
                choices = ["phong", "blinn"]  # its twin hands on no vertex_color, which gouraud and unlit read
            if not triangles and not has_normals:
                choices = ["unlit"]
            shading = rng.choice(choices)
            if shading != "phong" or self.chance(0.3):
                obj["shading"] = shading
        if materials and self.chance(0.8):
            obj["material"] = rng.choice(materials)
        scale = obj.pop("_scale", None)
        steps = self.transform()
        if scale is not None and scale != 1.0:
            steps.insert(0, {"scale": scale})
        if steps:
            obj["transform"] = steps
        if self.chance(0.2):
            obj["name"] = f"o{rng.randrange(1000)}"
        return _ordered(obj)

    def screen_object(self, width: int, height: int) -> dict:
        obj: dict = {}
        self.raw(obj, lo=[-0.2 * width, -0.2 * height, 0.0], hi=[1.2 * width, 1.2 * height, 1.0], zrange=(0.0, 1.0))
        if self.chance(0.5):
            obj["shading"] = "unlit"
        return _ordered(obj)


def _unique_names(objects: list[dict]) -> list[dict]:
    """Object names drawn at random may repeat (the loader refuses that): a repeat gets its index appended,
    with no draw from the generator, so that every other part of a seed's scene stays as it was."""
    taken: set[str] = set()
    for i, obj in enumerate(objects):
        if "name" in obj:
            if obj["name"] in taken:
                obj["name"] = f"{obj['name']}_{i}"
            taken.add(obj["name"])
    return objects


_ORDER = ("name", "mesh", "vertices", "topology", "colors", "normals", "indices")


def _ordered(obj: dict) -> dict:
    """Keys in a readable order: geometry first."""
    return {k: obj[k] for k in sorted(obj, key=lambda k: (_ORDER.index(k) if k in _ORDER else len(_ORDER)))}


def _det3(rows) -> float:
    (a, b, c), (d, e, f), (g, h, i) = (r[:3] for r in rows)
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)


# ------------------------------------------------------------------ textured scenes

TEXTURE_WRAPS = ("repeat", "clamp", "mirror")


def generate_textured(seed: int, scene_dir: str | os.PathLike = ROOT) -> str:
    """The TOML text of textured scene number `seed`: scene `seed` of `generate` (the same draws: its seeds
    keep their scenes), then from a second generator seeded by the same number, 1-3 procedural checker
    textures (sizes 1-64 a side, powers of two and not, every wrap mode and filter, sRGB or not) as the diffuse_map
    of most materials, texture coordinates on raw triangles (within [0, 1], up to +-40 or tiny ranges),
    and a textured material on most triangle objects (the built-ins' and spot.obj's own coordinates); then
    from a third generator, specular maps on copies of some textured materials, for their Phong and Blinn
    objects."""
    return dumps(generate_textured_document(seed, scene_dir))


def generate_textured_document(seed: int, scene_dir: str | os.PathLike = ROOT) -> dict:
    doc = generate_document(seed, scene_dir)
    _Textures(random.Random(f"textured-{seed}")).apply(doc)
    _specular_maps(random.Random(f"specular-{seed}"), doc)
    return doc


def generate_mipmapped(seed: int, scene_dir: str | os.PathLike = ROOT) -> str:
    """The TOML text of mipmapped scene number `seed`: textured scene `seed` (generate_textured: its seeds
    keep their scenes), then from a third generator seeded by the same number, `mipmaps = true` on each of
    its textures with probability 0.7 (every filter, wrap and encoding the textured scenes draw)."""
    return dumps(generate_mipmapped_document(seed, scene_dir))


def generate_mipmapped_document(seed: int, scene_dir: str | os.PathLike = ROOT) -> dict:
    doc = generate_textured_document(seed, scene_dir)
    rng = random.Random(f"mipmapped-{seed}")
    for texture in doc.get("textures", []):
        if rng.random() < 0.7:
            texture["mipmaps"] = True
    return doc


def _specular_maps(rng: random.Random, doc: dict):
    """From a third generator (the draws above keep theirs): for some textured materials, a copy with a
    specular_map (beside the diffuse_map or in its place, with a specular color) that most of the material's
    Phong and Blinn objects take instead (the models that apply one; its other objects keep the original)."""
    default = "unlit" if doc["camera"]["projection"] == "screen" else "phong"
    names = [t["name"] for t in doc.get("textures", [])]
    materials = doc.get("materials", [])
    taken = {m["name"] for m in materials}
    for m in list(materials):
        users = [o for o in doc["objects"] if o.get("material") == m["name"]
                 and o.get("shading", default) in ("phong", "blinn")]
        if "diffuse_map" not in m or not users or rng.random() < 0.2:
            continue
        copy = dict(m, name=f"{m['name']}_specular", specular_map=rng.choice(names))
        while copy["name"] in taken:
            copy["name"] += "_"
        taken.add(copy["name"])
        if rng.random() < 0.3:
            del copy["diffuse_map"]
        if not any(copy.get("specular", [0.0])):
            copy["specular"] = [round(rng.uniform(0.2, 1.0), 4) for _ in range(3)]
            copy["shininess"] = rng.choice([0, 1, 8, 32, 100])
        materials.append(copy)
        for obj in users:
            if rng.random() < 0.8:
                obj["material"] = copy["name"]


class _Textures:
    def __init__(self, rng: random.Random):
        self.rng = rng

    def side(self) -> int:
        r = self.rng.random()
        if r < 0.05:
            return 1
        if r < 0.5:
            return 2 ** self.rng.randint(1, 6)
        return self.rng.randint(2, 64)

    def color(self) -> list[float]:
        return [round(self.rng.random(), 4) for _ in range(self.rng.choice([3, 4]))]

    def apply(self, doc: dict):
        rng = self.rng
        textures = []
        for i in range(rng.randint(1, 3)):
            size = [self.side(), self.side()]
            textures.append({"name": f"t{i}", "procedural": "checker", "size": size,
                             "squares": rng.randint(1, min(size)), "colors": [self.color(), self.color()],
                             "wrap": rng.choice(TEXTURE_WRAPS), "srgb": rng.random() < 0.3})
            if textures[-1]["wrap"] == "repeat" and rng.random() < 0.5:
                del textures[-1]["wrap"]
            if rng.random() < 0.6:
                textures[-1]["filter"] = rng.choice(["linear", "linear", "nearest"])
        doc["textures"] = textures
        materials = doc.setdefault("materials", [])
        if not materials:
            materials.append({"name": "textured"})
        for m in materials:
            if rng.random() < 0.8:
                m["diffuse_map"] = rng.choice(textures)["name"]
        textured = [m["name"] for m in materials if "diffuse_map" in m]
        screen = doc["camera"]["projection"] == "screen"
        for obj in doc["objects"]:
            self.object(obj, textured, [m["name"] for m in materials], screen)

    def object(self, obj: dict, textured: list[str], names: list[str], screen: bool):
        rng = self.rng
        triangles = obj.get("mesh") is not None or obj.get("topology", "triangle_list").startswith("triangle")
        if screen and triangles and textured and rng.random() < 0.8:
            obj["material"] = rng.choice(textured)
        elif textured and triangles and "material" not in obj and rng.random() < 0.7:
            obj["material"] = rng.choice(textured)
        if obj.get("material") not in textured:
            return
        # What samples no map: custom shaders, meshes without texture coordinates, points and lines.
        mesh = str(obj.get("mesh", ""))
        if any(k in obj for k in ("vertex", "fragment")) or mesh == "teapot" or mesh.endswith("stanford-bunny.obj") \
                or not triangles:
            untextured = [n for n in names if n not in textured]
            if untextured:
                obj["material"] = rng.choice(untextured)
            else:
                del obj["material"]
            return
        if "vertices" in obj:
            r = rng.random()
            lo, hi = (0.0, 1.0) if r < 0.4 else (-40.0, 40.0) if r < 0.6 else (-3.0, 3.0)
            if r > 0.85:  # a tiny range: one texel or two across the whole object
                centre = rng.uniform(-2.0, 2.0)
                lo, hi = centre, centre + rng.uniform(1e-4, 1e-2)
            obj["texcoords"] = [[round(rng.uniform(lo, hi), 6) for _ in range(2)] for _ in obj["vertices"]]


# ------------------------------------------------------------------ transparent scenes


def generate_transparent(seed: int, scene_dir: str | os.PathLike = ROOT) -> str:
    """The TOML text of transparent scene number `seed`: textured scene `seed` (generate_textured: the same
    draws, so its seeds keep their scenes), in rgba8 (blending is offered there only), then from its own
    generator seeded by the same number: most materials transparent, with opacities from 0 to 1 (0, 1 with
    blend = "add", and values between), blend "alpha" or "add", and most objects without a material given
    a transparent one, so that transparent objects overlap each other and the opaque ones."""
    return dumps(generate_transparent_document(seed, scene_dir))


def generate_transparent_document(seed: int, scene_dir: str | os.PathLike = ROOT) -> dict:
    doc = generate_textured_document(seed, scene_dir)
    rng = random.Random(f"transparent-{seed}")
    doc["output"].pop("format", None)  # rgba8, the default
    materials = doc.setdefault("materials", [])
    materials.append({"name": "glass", "diffuse": [round(rng.random(), 4) for _ in range(3)],
                      "opacity": round(rng.uniform(0.05, 0.95), 4)})
    for m in materials:
        r = rng.random()
        if r < 0.7:
            m["opacity"] = rng.choice([0.0, round(rng.random(), 4), round(rng.random(), 4), 0.5])
        if rng.random() < 0.25:
            m["blend"] = "add"
    # A material with a map goes only to objects that can sample it: the others take plain ones.
    plain = [m["name"] for m in materials if "diffuse_map" not in m and "specular_map" not in m and (
        m.get("opacity", 1.0) < 1.0 or m.get("blend") == "add")]
    for obj in doc["objects"]:
        if "material" not in obj and rng.random() < 0.8:
            obj["material"] = rng.choice(plain)
    return doc
