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
from functools import cached_property

import numpy as np

from ..errors import InputError
from .meshes import normalize_or_z, smooth_normals
from .model import Scene, SceneObject

# Beyond 2^24 float32 clip coordinates are no longer exact integers (ulp >= 2): lavapipe's float32
# clipper then misplaces the intersection points by whole clip units (measured: a triangle at 3e8 px keeps
# half its coverage). Refused rather than drawn wrong.
CLIP_RANGE = float(2**24)
CORNERS = np.array([[(c >> k) & 1 for k in range(3)] for c in range(8)], bool)  # a box's 8, as lo/hi picks


# lavapipe's draw module shades, clips and culls a draw in segments (gallium/auxiliary/draw,
# draw_pt_vsplit.c): up to SEGMENT_SIZE = 1024 indices of an indexed draw, up to the llvm middle end's 4096
# vertices of a plain one, a triangle list cut at the last whole triangle. A segment with a vertex outside a
# clip plane runs the draw pipeline, whose cull stage also judges the float determinant
# (reference/rasterize.py float_determinant_cull); the other segments are culled by the fixed-point area
# alone. Measured with slivers the two tests disagree on, one clipped triangle moved through a list of
# 3,000: the slivers culled are exactly those of its segment, 341 triangles indexed, 1365 plain, in plain
# and capture frames alike.
DRAW_SEGMENT_INDICES = 1024
DRAW_SEGMENT_VERTICES = 4096


def draw_segment_triangles(indexed: bool, count: int) -> int:
    """Triangles per draw-module segment of a triangle list of `count` indices (`indexed`) or vertices;
    0 when the whole draw is one segment. (The Vulkan backend draws every triangle topology as a list.)"""
    limit = DRAW_SEGMENT_INDICES if indexed else DRAW_SEGMENT_VERTICES
    return 0 if count <= limit else limit // 3


@dataclass(eq=False)
class DrawGeometry:
    """The vertex arrays of one draw, as the backends bind them."""

    positions: np.ndarray  # (N, 3) float32
    normals: np.ndarray | None  # (N, 3) float32
    colors: np.ndarray | None  # (N, 4) float32
    indices: np.ndarray | None  # (M,) uint32
    topology: str
    texcoords: np.ndarray | None = None  # (N, 2) float32, only for objects that sample a texture

    @property
    def vertex_count(self) -> int:
        return len(self.indices) if self.indices is not None else len(self.positions)

    # Worked out once per geometry: a sequence or a turntable prepares every frame again from the same arrays.
    @cached_property
    def bounds(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(lowest, highest) corner of the float32 positions' box, in float64; None without vertices."""
        if len(self.positions) == 0:
            return None
        with np.errstate(invalid="ignore"):
            return self.positions.min(axis=0).astype(np.float64), self.positions.max(axis=0).astype(np.float64)

    @cached_property
    def not_finite(self) -> tuple[str, int] | None:
        """(attribute, first vertex) of the first value that is not finite in float32, or None."""
        for name, array in (("position", self.positions), ("normal", self.normals), ("color", self.colors),
                            ("texture coordinate", self.texcoords)):
            if array is not None:
                bad = ~np.isfinite(array).all(axis=1)
                if bad.any():
                    return name, int(np.argmax(bad))
        return None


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
    material = obj.material
    textured = (material.diffuse_map is not None or material.specular_map is not None) and not custom
    if custom and obj.shader.textures and obj.shader.vertex is None:
        textured = mesh.texcoords is not None  # mesh.vert hands a sampling fragment shader `uv`
    if obj.shading == "flat" and not custom:
        return _flat(mesh, textured)
    normals = colors = None
    if obj.lit or custom:
        normals = mesh.normals
        if normals is None and triangles:
            normals = smooth_normals(mesh.positions, _triangles(mesh))
    if obj.shading == "unlit" or custom:
        colors = mesh.colors
    with np.errstate(over="ignore"):  # a value beyond float32 becomes inf: refused by name (check_float32)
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
        if geometry.not_finite is not None:
            name, vertex = geometry.not_finite
            raise InputError(f"vertex {vertex}: its {name} is not finite in float32 (beyond +-3.4e38, the "
                             "GPU's range)", file=scene.path, line=obj.origin.line, key=f"objects[{i}] ({obj.name})")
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


def check_clip_range(scene: Scene, geometries: list[DrawGeometry], objects: set[int] | None = None):
    """Refuse geometry whose clip-space x or y exceeds CLIP_RANGE: both backends would draw wrong pixels.
    Values beyond float32 are refused first (check_float32). `objects`: only these objects moved since
    a frame that passed (another frame of the same geometry, lights and camera): only they are checked."""
    if objects is None:
        check_float32(scene, geometries)
    elif not objects:
        return
    clip_from_world = scene.clip_from_world()
    for i, (obj, geometry) in enumerate(zip(scene.objects, geometries, strict=True)):
        if objects is not None and i not in objects:
            continue
        m = clip_from_world @ obj.world_from_object
        if geometry.bounds is not None and np.isfinite(m).all():
            # Clip x and y are linear in the vertex: no vertex beyond the box's corners' range, so a box
            # within range spares the per-vertex pass (a turntable's every frame).
            lo, hi = geometry.bounds
            with np.errstate(over="ignore", invalid="ignore"):
                corners = np.where(CORNERS, hi, lo) @ m[:2, :3].T + m[:2, 3]
                if float(np.abs(corners).max()) <= CLIP_RANGE:
                    continue
        with np.errstate(over="ignore", invalid="ignore"):
            clip = geometry.positions.astype(np.float64) @ m[:2, :3].T + m[:2, 3]
            worst = float(np.abs(clip).max(initial=0.0))
        if not worst <= CLIP_RANGE:  # NaN (inf - inf) is refused too
            raise InputError(f"clip-space coordinates reach {worst:.3g}, beyond float32's exact range (2^24): "
                             "the rasterizer's float32 clipping would misplace edges; split or scale the geometry",
                             file=obj.origin.file, line=obj.origin.line, key=f"objects[{i}]")


def closed_winding(mesh) -> int:
    """+1 when `mesh` is a closed surface wound counter-clockwise seen from outside, -1 when wound the other
    way, 0 when it is not closed (or not a triangle mesh); worked out once per mesh and kept with it.

    Closed and consistently wound: with vertices at the same position taken as one, every edge is used
    exactly once in each direction, so the triangles (snapped to the same fixed-point vertices on the GPU)
    cover every sample as often with front faces as with back faces. The sign is each connected part's
    signed volume; parts that disagree, or enclose no volume (a flat double-sided sheet), give 0."""
    cached = mesh.__dict__.get("_closed_winding")
    if cached is not None and cached[0] is mesh.positions and cached[1] is mesh.indices:
        return cached[2]
    winding = _closed_winding(mesh) if mesh.topology.startswith("triangle") else 0
    mesh.__dict__["_closed_winding"] = (mesh.positions, mesh.indices, winding)
    return winding


def _closed_winding(mesh) -> int:
    positions = np.asarray(mesh.positions, dtype=np.float64)
    if len(positions) < 4:
        return 0
    vertex, first = _same_position(positions)
    tris = vertex[_triangles(mesh)]
    # A triangle with two corners at one position has no area: it covers nothing, drawn or not.
    tris = tris[(tris[:, 0] != tris[:, 1]) & (tris[:, 1] != tris[:, 2]) & (tris[:, 2] != tris[:, 0])]
    if len(tris) < 4:
        return 0
    n = int(vertex.max()) + 1
    start = tris.ravel()
    end = tris[:, [1, 2, 0]].ravel()
    directed = start * n + end
    order = np.sort(directed)
    if (order[1:] == order[:-1]).any():  # an edge used twice in one direction
        return 0
    if not np.array_equal(order, np.sort(end * n + start)):
        return 0  # an edge with no partner the other way: a border, or inconsistent winding
    part = _components(n, start, end)[tris[:, 0]]
    p = positions[first]  # one position per merged vertex
    p = p - (p.min(axis=0) + p.max(axis=0)) / 2  # the volume's terms stay small beside its rounding
    a, b, c = p[tris[:, 0]], p[tris[:, 1]], p[tris[:, 2]]
    six_volume = np.einsum("ij,ij->i", a, np.cross(b, c))
    size = np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1) * np.linalg.norm(c, axis=1)
    parts = part.max() + 1
    volume = np.bincount(part, six_volume, minlength=parts)
    rounding = 1e-12 * np.bincount(part, size, minlength=parts)
    used = np.bincount(part, minlength=parts) > 0
    volume, rounding = volume[used], rounding[used]
    if (np.abs(volume) <= rounding).any():
        return 0
    if (volume > 0).all():
        return 1
    if (volume < 0).all():
        return -1
    return 0


def _same_position(positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(the merged vertex of each vertex, one vertex of each merged one): equal positions merge (-0 = 0)."""
    order = np.lexsort(positions.T[::-1])
    ordered = positions[order]
    new = np.ones(len(order), bool)
    new[1:] = (ordered[1:] != ordered[:-1]).any(axis=1)
    vertex = np.empty(len(order), np.int64)
    vertex[order] = np.cumsum(new) - 1
    return vertex, order[new]


def _components(n: int, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The connected component (its smallest vertex) of each of n vertices joined by the edges u-v: roots
    hooked onto the smaller root, then paths halved, until no edge joins two roots."""
    parent = np.arange(n)
    while True:
        pu, pv = parent[u], parent[v]
        apart = pu != pv
        if not apart.any():
            return parent
        low, high = np.minimum(pu, pv)[apart], np.maximum(pu, pv)[apart]
        np.minimum.at(parent, high, low)
        while True:
            grand = parent[parent]
            if (grand == parent).all():
                break
            parent = grand
