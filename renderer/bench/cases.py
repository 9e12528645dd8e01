"""The scenes of `renderer bench`, built in code through renderer.scene.builder.SceneBuilder.

Takes the run's mode (quick or full); hands on `Case`s (a name, a title, a validated `Scene`, its group
on the ladders) to the harness (renderer/bench/harness.py), which renders each with every peer. The
small scene of the whole-process figures is a scene file (renderer/bench/scenes/small.toml, package
data), because those figures run `renderer render FILE` as a user would; `small_tables` hands its
camera, light and material to scenes built from it.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from ..scene.builder import SceneBuilder
from .base import ROOT

SMALL_SCENE_FILE = Path(__file__).resolve().parent / "scenes" / "small.toml"
SMALL_SCENE = SMALL_SCENE_FILE.read_text()


def small_tables() -> dict:
    """The small scene's tables, as TOML gives them: for scenes made from its camera, light and material."""
    return tomllib.loads(SMALL_SCENE)


def small_scene():
    from ..scene import load_scene

    return load_scene(SMALL_SCENE_FILE)


def _camera(builder: SceneBuilder, size: int, eye_z: float) -> SceneBuilder:
    # cull = "none": the same work as the peers, which draw every triangle (the closed-mesh case of
    # sequences.measure_closed is the one that culls).
    return (builder.output(width=size, height=size).settings(cull="none")
            .camera(projection="perspective", eye=[0, 0, eye_z], target=[0, 0, 0], fov_y=45, near=0.1, far=10))


def sphere_scene(subdivisions: int = 158, size: int = 1024, lights: int = 1):
    """The Phong sphere of the benchmarks; subdivisions 158 is 99,224 triangles (4 s^2 - 4 s)."""
    b = _camera(SceneBuilder(), size, 2.6)
    for i in range(lights):
        if lights == 1:
            position, color, intensity = (2.0, 2.0, 3.0), (1.0, 1.0, 1.0), 1.0
        else:
            # Spread around the front of the sphere, dim enough that the sum does not clip everywhere.
            angle = 2 * math.pi * i / lights
            position = (round(3 * math.cos(angle), 4), round(3 * math.sin(angle), 4), 3.0)
            color = (0.5 + 0.5 * math.cos(angle), 0.5 + 0.5 * math.sin(angle), 0.6)
            intensity = 0.15
        b.light(type="point", position=list(position), color=[round(c, 4) for c in color], intensity=intensity)
    b.material(name="m", diffuse=[0.8, 0.3, 0.2], specular=[0.5, 0.5, 0.5], shininess=32)
    b.object(mesh="sphere", subdivisions=subdivisions, material="m", shading="phong")
    return b.build()


def triangle_scene():
    """One triangle at 1024x1024: the fixed per-frame cost."""
    b = _camera(SceneBuilder(), 1024, 3.0).light(type="point", position=[2, 2, 3])
    b.material(name="m", diffuse=[0.8, 0.3, 0.2], specular=[0.5, 0.5, 0.5])
    b.object(vertices=[[-0.5, -0.4, 0], [0.5, -0.4, 0], [0, 0.5, 0]], normals=[[0, 0, 1], [0, 0, 1], [0, 0, 1]],
             material="m", shading="phong")
    return b.build()


@dataclass
class Case:
    name: str
    title: str
    scene: object  # a Scene
    group: str = "main"  # "main", "triangles" (ladder), "pixels" (ladder)
    reference: bool = False  # the numpy reference is slow: only on the main cases
    x: float = 0.0  # the ladder's axis value (triangles or pixels)


def build_cases(quick: bool) -> list[Case]:
    from ..scene import load_scene

    def sphere(name, title, group="main", x=0.0, reference=False, **kw):
        return Case(name, title, sphere_scene(**kw), group, reference, x)

    cases = [
        sphere("phong100k", "100k-triangle Phong sphere, 1 light, 1024x1024", reference=True),
        sphere("phong100k_16", "100k-triangle Phong sphere, 16 lights, 1024x1024", lights=16, reference=True),
        Case("triangle", "one triangle, 1024x1024 (fixed per-frame cost)", triangle_scene(), reference=True),
    ]
    bunny = ROOT / "scenes" / "bunny.toml"
    if bunny.exists():
        cases.append(Case("bunny", "Stanford bunny (69k triangles, 2 lights), 400x400", load_scene(bunny),
                          reference=True))
    for s in ((16, 50, 500) if not quick else (16, 50)):
        tris = 4 * s * s - 4 * s
        cases.append(sphere(f"tris_{tris}", f"sphere, {tris:,} triangles, 1024x1024", "triangles", tris,
                            subdivisions=s))
    for size in ((256, 512, 2048, 4096) if not quick else (256, 512)):
        cases.append(sphere(f"pixels_{size}", f"100k sphere at {size}x{size}", "pixels", size * size, size=size))
    return cases
