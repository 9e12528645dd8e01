"""Geometry preparation: a scene object's mesh -> the vertex arrays a backend draws.

Takes a `SceneObject`, hands on a `DrawGeometry` holding exactly the attributes its
shading uses (no normals for unlit objects, no colors for lit ones), in float32 as
the GPU receives them. Both backends draw the same arrays, so their inputs agree
bit for bit. Normals missing from a lit triangle mesh are computed here (area
weighted, float64); flat shading expands the mesh to a triangle list with one face
normal per triangle, keeping Vulkan's vertex order for strips and fans.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .meshes import normalize_or_z, smooth_normals
from .model import Scene, SceneObject

# Beyond 2^24 float32 clip coordinates are no longer exact integers (ulp >= 2): lavapipe's float32
# clipper then misplaces the intersection points by whole clip units (measured: a triangle at 3e8 px keeps
# half its coverage). Refused rather than drawn wrong.
CLIP_RANGE = float(2**24)


@dataclass(eq=False)
class DrawGeometry:
    """The vertex arrays of one draw, as the backends bind them."""

    positions: np.ndarray  # (N, 3) float32
    normals: np.ndarray | None  # (N, 3) float32
    colors: np.ndarray | None  # (N, 4) float32
    indices: np.ndarray | None  # (M,) uint32
    topology: str
    texcoords: np.ndarray | None = None  # (N, 2) float32, only for objects that sample a diffuse_map

    @property
    def vertex_count(self) -> int:
        return len(self.indices) if self.indices is not None else len(self.positions)


def triangle_vertex_indices(topology: str, count: int) -> np.ndarray:
    """(T, 3) positions in the vertex stream of each triangle, in Vulkan's order.

    Strips: triangle i is (i, i+1, i+2) for even i and (i, i+2, i+1) for odd i;
    fans: (i+1, i+2, 0). The first vertex of each is the provoking vertex.
    """
    if topology == "triangle_list":
        return np.arange(count - count % 3).reshape(-1, 3)
    i = np.arange(max(count - 2, 0))
    if topology == "triangle_strip":
        odd = i % 2
        return np.stack([i, i + 1 + odd, i + 2 - odd], axis=-1)
    if topology == "triangle_fan":
        return np.stack([i + 1, i + 2, np.zeros_like(i)], axis=-1)
    raise ValueError(f"{topology} has no triangles")


def prepare(obj: SceneObject) -> DrawGeometry:
    mesh = obj.mesh
    triangles = mesh.topology.startswith("triangle")
    custom = obj.shader is not None  # a custom program gets every attribute the mesh has or can have
    textured = obj.material.diffuse_map is not None and not custom
    if obj.shading == "flat" and not custom:
        return _flat(mesh, textured)
    normals = colors = None
    if obj.lit or custom:
        normals = mesh.normals
        if normals is None and triangles:
            normals = smooth_normals(mesh.positions, _triangles(mesh))
    if obj.shading == "unlit" or custom:
        colors = mesh.colors
    return DrawGeometry(
        np.ascontiguousarray(mesh.positions, dtype=np.float32),
        None if normals is None else np.ascontiguousarray(normals, dtype=np.float32),
        None if colors is None else np.ascontiguousarray(colors, dtype=np.float32),
        None if mesh.indices is None else np.ascontiguousarray(mesh.indices, dtype=np.uint32),
        mesh.topology,
        np.ascontiguousarray(mesh.texcoords, dtype=np.float32) if textured else None,
    )


def _triangles(mesh) -> np.ndarray:
    """(T, 3) vertex indices of every triangle of a triangle topology."""
    count = len(mesh.indices) if mesh.indices is not None else len(mesh.positions)
    stream = triangle_vertex_indices(mesh.topology, count)
    return mesh.indices[stream] if mesh.indices is not None else stream


def _flat(mesh, textured: bool = False) -> DrawGeometry:
    tris = _triangles(mesh)
    p = mesh.positions[tris]  # (T, 3, 3)
    face = normalize_or_z(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]))
    return DrawGeometry(
        np.ascontiguousarray(p.reshape(-1, 3), dtype=np.float32),
        np.ascontiguousarray(np.repeat(face, 3, axis=0), dtype=np.float32),
        None,
        None,
        "triangle_list",
        np.ascontiguousarray(mesh.texcoords[tris].reshape(-1, 2), dtype=np.float32) if textured else None,
    )


def check_float32(scene: Scene, geometries: list[DrawGeometry]):
    """Refuse values that are finite in the scene (float64) but not in the float32 the GPU receives
    (beyond +-3.4e38): a vertex of 1e39 became inf and drew wrong pixels with exit 0."""
    for i, (obj, geometry) in enumerate(zip(scene.objects, geometries, strict=True)):
        for name, array in (("position", geometry.positions), ("normal", geometry.normals),
                            ("color", geometry.colors), ("texture coordinate", geometry.texcoords)):
            if array is None:
                continue
            bad = ~np.isfinite(array).all(axis=1)
            if bad.any():
                vertex = int(np.argmax(bad))
                raise InputError(f"vertex {vertex}: its {name} is not finite in float32 (beyond +-3.4e38, the "
                                 "GPU's range)", file=scene.path, line=obj.origin.line,
                                 key=f"objects[{i}] ({obj.name})")
    for i, light in enumerate(scene.lights):
        values = np.array([*light.position, *light.color, light.intensity,
                           *(np.asarray(light.color) * light.intensity)])
        with np.errstate(over="ignore"):
            finite = np.isfinite(values.astype(np.float32)).all()
        if not finite:
            raise InputError("position, color or color * intensity is not finite in float32 (beyond +-3.4e38)",
                             file=scene.path, line=light.origin.line if light.origin else None, key=f"lights[{i}]")
    for material in scene.materials:
        values = np.array([*material.ambient, *material.diffuse, *material.specular, material.shininess])
        with np.errstate(over="ignore"):
            finite = np.isfinite(values.astype(np.float32)).all()
        if not finite:
            raise InputError("a value is not finite in float32 (beyond +-3.4e38)", file=scene.path,
                             line=material.origin.line if material.origin else None,
                             key=f"materials ({material.name})")


def check_clip_range(scene: Scene, geometries: list[DrawGeometry]):
    """Refuse geometry whose clip-space x or y exceeds CLIP_RANGE: both backends would draw wrong pixels.
    Values beyond float32 are refused first (check_float32)."""
    check_float32(scene, geometries)
    clip_from_world = scene.clip_from_world()
    for i, (obj, geometry) in enumerate(zip(scene.objects, geometries, strict=True)):
        m = clip_from_world @ obj.world_from_object
        with np.errstate(over="ignore", invalid="ignore"):
            clip = geometry.positions.astype(np.float64) @ m[:2, :3].T + m[:2, 3]
            worst = float(np.abs(clip).max(initial=0.0))
        if not worst <= CLIP_RANGE:  # NaN (inf - inf) is refused too
            raise InputError(f"clip-space coordinates reach {worst:.3g}, beyond float32's exact range (2^24): "
                             "the rasterizer's float32 clipping would misplace edges; split or scale the geometry",
                             file=obj.origin.file, line=obj.origin.line, key=f"objects[{i}]")
