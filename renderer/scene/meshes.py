"""Built-in meshes and mesh files: the object geometry of the scene model.

Each built-in is a function of its documented parameters that returns a `Mesh`
(float64 positions and normals, uint32 triangle-list indices, counter-clockwise
when seen from outside). Mesh files (OBJ, PLY, STL) are read with trimesh, lazily
imported so scenes without files never pay for it; only regular files within the
mesh size limit (renderer/files.py, RENDERER_MAX_MESH_BYTES) are read. A file's
vertices are welded on load (see `weld`): splits made for texture coordinates would
otherwise crease the smooth normals. The loader hands Meshes to the scene model;
`renderer.scene.geometry` turns them into what a backend draws.
"""

from __future__ import annotations

import _thread
import hashlib
import io
import re
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .. import errors, files

TOPOLOGIES = ("triangle_list", "triangle_strip", "triangle_fan", "line_list", "line_strip", "point_list")
MESH_FILE_SUFFIXES = (".obj", ".ply", ".stl")


@dataclass(eq=False)
class Mesh:
    """Vertex arrays of one object, in object space."""

    positions: np.ndarray  # (N, 3) float64
    normals: np.ndarray | None = None  # (N, 3) float64, unit length
    colors: np.ndarray | None = None  # (N, 4) float64
    indices: np.ndarray | None = None  # (M,) uint32
    topology: str = "triangle_list"
    source: Path | None = None  # the mesh file, if it came from one
    welded: str | None = None  # what loading welded, for --explain (mesh files only)
    texcoords: np.ndarray | None = None  # (N, 2) float64 (u, v), v = 0 the texture's first row
    textured: Mesh | None = None  # a file's mesh welded keeping its texture coordinates (see `weld`)

    @property
    def triangle_count(self) -> int:
        n = len(self.indices) if self.indices is not None else len(self.positions)
        if self.topology == "triangle_list":
            return n // 3
        if self.topology in ("triangle_strip", "triangle_fan"):
            return max(n - 2, 0)
        return 0


# Each built-in: parameter name -> (type, default, minimum, maximum).
BUILTIN_PARAMETERS: dict[str, dict[str, tuple]] = {
    "sphere": {"radius": (float, 1.0, 0.0, None), "subdivisions": (int, 32, 3, 2048)},
    "cube": {"size": (float, 2.0, 0.0, None), "subdivisions": (int, 1, 1, 1024)},
    "plane": {"size": (float, 2.0, 0.0, None), "subdivisions": (int, 1, 1, 4096)},
    "torus": {"major_radius": (float, 1.0, 0.0, None), "minor_radius": (float, 0.25, 0.0, None),
              "subdivisions": (int, 32, 3, 2048)},
    "teapot": {"size": (float, 1.0, 0.0, None)},
}


def builtin_size(name: str, params: dict) -> tuple[int, int]:
    """(triangles, vertices) `builtin(name, params)` will make, computed without making it."""
    if name == "teapot":
        return _TEAPOT_SIZE
    n = params.get("subdivisions", BUILTIN_PARAMETERS[name]["subdivisions"][1])
    return {"sphere": (4 * n * (n - 1), (n + 1) * (2 * n + 1)), "cube": (12 * n * n, 6 * (n + 1) ** 2),
            "plane": (2 * n * n, (n + 1) ** 2), "torus": (4 * n * n, (2 * n + 1) * (n + 1))}[name]


_TEAPOT_SIZE = (6320, 3241)  # the bundled OBJ after welding (tests/test_robust.py checks it)


def predicted_bytes(triangles: int, vertices: int) -> int:
    """At least what mesh_bytes will say of a built-in of this size: float64 positions, normals and texture
    coordinates, uint32 indices (the teapot has no normals and no texture coordinates)."""
    return vertices * (2 * 3 + 2) * 8 + triangles * 3 * 4


def builtin(name: str, params: dict) -> Mesh:
    return _BUILDERS[name](**params)


def sphere(radius: float = 1.0, subdivisions: int = 32) -> Mesh:
    """UV sphere: `subdivisions` rings from pole to pole, twice as many segments around y. Every built-in but
    the teapot has texture coordinates (docs/textures.md)."""
    rings, segments = subdivisions, 2 * subdivisions
    theta = np.linspace(0.0, np.pi, rings + 1)  # from +y down to -y
    phi = np.linspace(0.0, 2 * np.pi, segments + 1)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    normals = np.stack([np.sin(t) * np.sin(p), np.cos(t), np.sin(t) * np.cos(p)], axis=-1).reshape(-1, 3)
    # Seam and pole vertices are duplicated so every ring has segments+1 vertices;
    # exact pole normals avoid sin(pi) = 1.2e-16 leaking into x and z.
    normals[: segments + 1] = (0.0, 1.0, 0.0)
    normals[-(segments + 1):] = (0.0, -1.0, 0.0)
    row = segments + 1
    r, s = np.meshgrid(np.arange(rings), np.arange(segments), indexing="ij")
    a = (r * row + s).ravel()
    b, c, d = a + row, a + row + 1, a + 1
    quads = []
    # Skip the degenerate halves of the pole quads.
    top = r.ravel() == 0
    bottom = r.ravel() == rings - 1
    quads.append(np.stack([a, b, c], axis=-1)[~bottom])
    quads.append(np.stack([a, c, d], axis=-1)[~top])
    indices = np.concatenate(quads).astype(np.uint32).ravel()
    positions = (normals * radius).reshape(rings + 1, row, 3)
    positions[:, -1] = positions[:, 0]  # the seam's two copies at one position: sin(2 pi) is not 0
    # u = phi / 2 pi around y from +z, v = theta / pi from the north pole: the seam's u = 0 and 1 are two vertices.
    texcoords = np.stack([p / (2 * np.pi), t / np.pi], axis=-1).reshape(-1, 2)
    return Mesh(positions.reshape(-1, 3), normals.copy(), None, indices, texcoords=texcoords)


def cube(size: float = 2.0, subdivisions: int = 1) -> Mesh:
    """Axis-aligned cube centered at the origin, each face its own grid with a face normal."""
    faces = []
    half = size / 2
    for axis in range(3):
        for sign in (1.0, -1.0):
            n = np.zeros(3)
            n[axis] = sign
            u = np.zeros(3)
            u[(axis + 1) % 3] = 1.0
            v = np.cross(n, u)
            faces.append(_grid(n * half, u * size, v * size, n, subdivisions))
    return _concat(faces)


def plane(size: float = 2.0, subdivisions: int = 1) -> Mesh:
    """Square in the xz plane at y = 0, normal +y, side `size`."""
    return _grid(np.zeros(3), np.array([0.0, 0.0, size]), np.array([size, 0.0, 0.0]),
                 np.array([0.0, 1.0, 0.0]), subdivisions)


def torus(major_radius: float = 1.0, minor_radius: float = 0.25, subdivisions: int = 32) -> Mesh:
    """Torus around y: 2*subdivisions segments around the ring, subdivisions around the tube."""
    around, tube = 2 * subdivisions, subdivisions
    u = np.linspace(0.0, 2 * np.pi, around + 1)
    v = np.linspace(0.0, 2 * np.pi, tube + 1)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    center = np.stack([np.sin(uu), np.zeros_like(uu), np.cos(uu)], axis=-1)
    normal = np.cos(vv)[..., None] * center + np.sin(vv)[..., None] * np.array([0.0, 1.0, 0.0])
    positions = major_radius * center + minor_radius * normal
    positions[-1], positions[:, -1] = positions[0], positions[:, 0]  # the seams closed: sin(2 pi) is not 0
    row = tube + 1
    i, j = np.meshgrid(np.arange(around), np.arange(tube), indexing="ij")
    a = (i * row + j).ravel()
    b, c, d = a + row, a + row + 1, a + 1
    indices = np.stack([a, c, d, a, b, c], axis=-1).astype(np.uint32).ravel()
    texcoords = np.stack([uu / (2 * np.pi), vv / (2 * np.pi)], axis=-1).reshape(-1, 2)  # around the ring, the tube
    return Mesh(positions.reshape(-1, 3), normal.reshape(-1, 3), None, indices, texcoords=texcoords)


def teapot(size: float = 1.0) -> Mesh:
    """Newell's Utah teapot (the bundled OBJ, see renderer/data/PROVENANCE.md), scaled to height `size`."""
    mesh = load_mesh_file(Path(__file__).resolve().parent.parent / "data" / "teapot.obj")
    lo, hi = mesh.positions.min(axis=0), mesh.positions.max(axis=0)
    centre = (lo + hi) / 2
    mesh.positions = (mesh.positions - centre) * (size / (hi[1] - lo[1]))
    return mesh


def _grid(center, u, v, normal, n) -> Mesh:
    """An n x n grid spanning center +- u/2 +- v/2, wound counter-clockwise around `normal`."""
    s = np.linspace(-0.5, 0.5, n + 1)
    s = (s - s[::-1]) / 2  # exactly antisymmetric, so that neighbouring faces of a cube share edge positions
    a, b = np.meshgrid(s, s, indexing="ij")
    positions = center + a[..., None] * u + b[..., None] * v
    row = n + 1
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    p0 = (i * row + j).ravel()
    p1, p2, p3 = p0 + row, p0 + row + 1, p0 + 1
    if np.dot(np.cross(u, v), normal) > 0:
        tris = np.stack([p0, p1, p2, p0, p2, p3], axis=-1)
    else:
        tris = np.stack([p0, p2, p1, p0, p3, p2], axis=-1)
    count = row * row
    texcoords = np.stack([a + 0.5, b + 0.5], axis=-1).reshape(-1, 2)  # (0, 0) at center - u/2 - v/2
    return Mesh(positions.reshape(-1, 3), np.tile(normal, (count, 1)).astype(np.float64), None,
                tris.astype(np.uint32).ravel(), texcoords=texcoords)


def _concat(meshes: list[Mesh]) -> Mesh:
    offsets = np.cumsum([0] + [len(m.positions) for m in meshes[:-1]])
    return Mesh(np.concatenate([m.positions for m in meshes]),
                np.concatenate([m.normals for m in meshes]), None,
                np.concatenate([m.indices + o for m, o in zip(meshes, offsets, strict=True)]).astype(np.uint32),
                texcoords=np.concatenate([m.texcoords for m in meshes])
                if all(m.texcoords is not None for m in meshes) else None)


_BUILDERS = {"sphere": sphere, "cube": cube, "plane": plane, "torus": torus, "teapot": teapot}


def _mesh_source(path: Path):
    """What trimesh reads: OBJ text decoded here, UTF-8 else Latin-1 (an OBJ's numbers are ASCII; a comment in
    another encoding must not refuse the file, and trimesh's own fallback needs charset_normalizer)."""
    if path.suffix.lower() != ".obj":
        return str(path)
    try:
        data = files.read_regular(path, "mesh")
    except OSError as exc:
        raise MeshFileError(f"mesh {path}: {files.refusal(exc)}") from None
    try:
        data.decode("utf-8")
    except UnicodeDecodeError:
        data = data.decode("latin-1").encode("utf-8")
    _check_obj_vertices(path, data)
    return io.BytesIO(data)


_OBJ_VECTOR = re.compile(rb"^[ \t]*(vn?)[ \t]+([^\r\n#]*)", re.MULTILINE)


def _check_obj_vertices(path: Path, data: bytes):
    """Every `v` line has 3 coordinates (x y z, optionally w or r g b) and every `vn` 3 numbers: trimesh
    takes `v 0 1` as a 2D vertex and the mesh breaks far later (its file and line are known only here)."""
    for match in _OBJ_VECTOR.finditer(data):
        fields = match.group(2).split()
        try:
            numbers = [float(f) for f in fields]
        except ValueError:
            numbers = None
        normal = match.group(1) == b"vn"
        if numbers is None or len(numbers) not in ((3,) if normal else (3, 4, 6, 7)):
            line = data.count(b"\n", 0, match.start()) + 1
            wanted = "a normal (vn) needs 3 numbers" if normal else \
                "a vertex (v) needs 3 coordinates (x y z, then optionally w or r g b)"
            got = f"{len(numbers)}" if numbers is not None else "a value that is not a number"
            raise MeshFileError(f"mesh {errors.shown_path(path)}:{line}: {wanted}, got {got}")


class MeshFileError(Exception):
    """A mesh file could not be read; the loader adds file and line of the scene key."""


def load_mesh_file(path: Path) -> Mesh:
    """Triangles of an OBJ, PLY or STL file; normals from the file when it has them."""
    path = Path(path)
    if path.suffix.lower() not in MESH_FILE_SUFFIXES:
        raise MeshFileError(f"unsupported mesh format '{path.suffix}' (supported: OBJ, PLY, STL)")
    reason = files.problem(path, "mesh")  # regular files within RENDERER_MAX_MESH_BYTES only
    if reason is not None:
        raise MeshFileError(f"mesh file not found: {path}" if reason == "file not found" else f"mesh {path}: {reason}")
    import trimesh  # noqa: PLC0415 - heavy import, only for scenes that use mesh files

    try:
        # process=False keeps the file's vertices as written; merging would change normals. trimesh's
        # own arithmetic on a file's infinities (an STL's face normals) must not warn: they are refused below.
        with np.errstate(all="ignore"):
            loaded = trimesh.load(_mesh_source(path), file_type=path.suffix.lower()[1:], process=False,
                                  skip_materials=True)
        if isinstance(loaded, trimesh.Scene):  # several objects in one file: draw them as one mesh
            parts = [g for g in loaded.dump() if isinstance(g, trimesh.Trimesh)]
            loaded = trimesh.util.concatenate(parts) if parts else None
    except MeshFileError:
        raise
    except ModuleNotFoundError:  # trimesh guessing the encoding of text that is not UTF-8 (charset_normalizer)
        raise MeshFileError(f"cannot read mesh {path}: neither a binary {path.suffix[1:].upper()} file nor "
                            "UTF-8 text") from None
    except Exception as exc:  # trimesh raises many kinds; each means "unreadable"
        raise MeshFileError(f"cannot read mesh {path}: {exc}") from None
    faces = getattr(loaded, "faces", None)
    vertices = getattr(loaded, "vertices", None)
    if faces is None or vertices is None or len(faces) == 0 or len(vertices) == 0:
        raise MeshFileError(f"mesh {path} has no triangles")
    positions = np.asarray(vertices, dtype=np.float64)
    if positions.ndim != 2 or positions.shape[1] != 3:
        raise MeshFileError(f"mesh {path} has vertices of {positions.shape[-1]} coordinates, not 3 (x, y, z)")
    if not np.all(np.isfinite(positions)):
        raise MeshFileError(f"mesh {path} has NaN or Inf vertex positions")
    indices = np.asarray(faces, dtype=np.int64).ravel()
    if indices.min() < 0 or indices.max() >= len(positions):
        raise MeshFileError(f"mesh {path} has face indices out of range")
    normals = None
    # trimesh exposes file normals only when the file had them (cached); never recompute here.
    cached = loaded._cache.cache.get("vertex_normals") if hasattr(loaded, "_cache") else None
    if cached is not None and len(cached) == len(positions):
        normals = np.asarray(cached, dtype=np.float64)
        if not np.all(np.isfinite(normals)):
            normals = None
    texcoords = _file_texcoords(loaded, len(positions), path)
    mesh = Mesh(positions, normals, None, indices.astype(np.uint32), source=path.resolve())
    welded = weld(mesh, path.name)
    if texcoords is not None:
        welded.textured = weld_textured(replace(mesh, texcoords=texcoords), path.name)
    return welded


def _file_texcoords(loaded, count: int, path: Path) -> np.ndarray | None:
    """The file's texture coordinates (OBJ `vt`, PLY u, v) per vertex as (u, 1 - v): the files' v runs up
    the image, a texture's rows run down from v = 0."""
    uv = getattr(getattr(loaded, "visual", None), "uv", None)
    if uv is None:
        return None
    uv = np.asarray(uv, dtype=np.float64)
    if uv.ndim != 2 or uv.shape[0] != count or uv.shape[1] < 2:
        return None
    if not np.all(np.isfinite(uv[:, :2])):
        raise MeshFileError(f"mesh {path} has NaN or Inf texture coordinates")
    return np.stack([uv[:, 0], 1.0 - uv[:, 1]], axis=-1)


def weld(mesh: Mesh, name: str) -> Mesh:
    """Merge the vertices a file split for attributes no renderer here uses (texture coordinates).

    OBJ keeps one vertex per (v, vt, vn) triple and STL one per triangle corner, so a seam of the
    texture atlas, or every edge of an STL, is a split: smooth normals computed per split vertex
    crease the shading there. Without normals in the file, vertices at the same position become one
    (the normals computed afterwards are smooth across the seam, as for the file without `vt`); with
    the file's own normals, only vertices with the same position AND normal merge, so a split where
    the normals differ (a crease the file means) stays. Exact equality: nothing near is moved.
    The welded vertices keep the order in which the file first uses them.
    """
    keys = mesh.positions if mesh.normals is None else np.concatenate([mesh.positions, mesh.normals], axis=1)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    if len(first) == len(keys):
        return mesh
    order = np.argsort(first, kind="stable")
    rank = np.empty(len(order), dtype=np.int64)
    rank[order] = np.arange(len(order))
    kept = first[order]
    indices = rank[np.ravel(inverse)][mesh.indices].astype(np.uint32)
    by = "position" if mesh.normals is None else "position and the file's normal"
    note = (f"{name}: welded {len(keys):,} vertices to {len(kept):,} by {by}"
            + (" before computing smooth normals" if mesh.normals is None else ""))
    return Mesh(mesh.positions[kept], None if mesh.normals is None else mesh.normals[kept], None, indices,
                mesh.topology, mesh.source, note)


def weld_textured(mesh: Mesh, name: str) -> Mesh:
    """`weld` for objects that sample a texture: vertices merge only where position, the file's normal (if
    any) and texture coordinates are all equal, so a seam of the texture atlas stays split. Without file
    normals, each vertex gets the smooth normal of its position, computed over the position-welded mesh,
    so the split seam is not creased either."""
    normals = mesh.normals
    if normals is None:
        _, by_position = np.unique(mesh.positions, axis=0, return_inverse=True)
        by_position = np.ravel(by_position)
        first = np.zeros(by_position.max(initial=-1) + 1, dtype=np.int64)
        first[by_position[::-1]] = np.arange(len(by_position))[::-1]
        group_normals = smooth_normals(mesh.positions[first], by_position[mesh.indices].reshape(-1, 3))
        normals = group_normals[by_position]
    keys = np.concatenate([mesh.positions, normals, mesh.texcoords], axis=1)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")
    rank = np.empty(len(order), dtype=np.int64)
    rank[order] = np.arange(len(order))
    kept = first[order]
    indices = rank[np.ravel(inverse)][mesh.indices].astype(np.uint32)
    note = (f"{name}: welded {len(keys):,} vertices to {len(kept):,} by position, normal and texture coordinates"
            if len(kept) < len(keys) else None)
    return Mesh(mesh.positions[kept], normals[kept], None, indices, mesh.topology, mesh.source, note,
                mesh.texcoords[kept])


def smooth_normals(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Per-vertex normals: the area-weighted sum of adjacent face normals, normalized."""
    p = positions[triangles]
    face = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])  # length = 2 * area
    normals = np.zeros_like(positions)
    for corner in range(3):
        np.add.at(normals, triangles[:, corner], face)
    return normalize_or_z(normals)


def normalize_or_z(v: np.ndarray) -> np.ndarray:
    # A vertex of only degenerate faces has no direction; +z is arbitrary but finite
    # (normalize(0) would be NaN in GLSL).
    length = np.linalg.norm(v, axis=1, keepdims=True)
    out = np.divide(v, length, out=np.zeros_like(v), where=length > 0)
    out[length[:, 0] == 0] = (0.0, 0.0, 1.0)
    return out


# Parsed mesh files by content: a batch worker or `renderer watch` loads the same file again and again,
# and parsing (trimesh) is what costs. Keyed by the bytes' SHA-256 and the suffix (the format), bounded.
_PARSED: dict[tuple[str, str], Mesh] = {}
_PARSED_MAX_BYTES = 256 << 20
_parsed_lock = _thread.allocate_lock()  # threading.Lock itself; importing threading cost every start ~1 ms


def load_mesh_file_cached(path: Path) -> Mesh:
    """`load_mesh_file`, parsed once per file content (arrays shared, read-only); errors exactly as uncached."""
    path = Path(path)
    try:
        # read_regular: a FIFO, /dev/zero or a file over the mesh limit must not be read to be hashed
        key = (path.suffix.lower(), hashlib.sha256(files.read_regular(path, "mesh")).hexdigest())
    except OSError:
        return load_mesh_file(path)  # missing, unreadable, not regular or too big: its own message
    with _parsed_lock:
        hit = _PARSED.pop(key, None)
        if hit is not None:
            _PARSED[key] = hit  # most recently used last
    if hit is None:
        hit = load_mesh_file(path)
        for part in (hit, hit.textured):
            for array in () if part is None else (part.positions, part.normals, part.colors, part.indices,
                                                  part.texcoords):
                if array is not None:
                    array.setflags(write=False)
        with _parsed_lock:
            _PARSED[key] = hit
            while len(_PARSED) > 1 and sum(mesh_bytes(m) for m in _PARSED.values()) > _PARSED_MAX_BYTES:
                _PARSED.pop(next(iter(_PARSED)))
    source = path.resolve()  # this path's, for both welds: the parse may be another file's of the same bytes
    return replace(hit, source=source, textured=None if hit.textured is None else replace(hit.textured,
                                                                                        source=source))


def mesh_bytes(mesh: Mesh) -> int:
    own = sum(a.nbytes for a in (mesh.positions, mesh.normals, mesh.colors, mesh.indices, mesh.texcoords)
              if a is not None)
    return own + (mesh_bytes(mesh.textured) if mesh.textured is not None else 0)
