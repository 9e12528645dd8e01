"""The reference frame: every stage in order, over framebuffer tiles, for every object of a scene.

Takes a `Scene`; hands on a `Stages` record. The stages are renderer/stages.py's, in the spec's order:
the per-draw ones (vertex twin, assembly, clip, viewport, and the setup halves of rasterize - culling,
edges - and interpolate - planes) run once per object in `prepare_draw`; the per-pixel ones (rasterize's
coverage, interpolate, the depth test, the fragment twin, the color write, then the resolve) run tile by
tile so memory stays bounded whatever the image size, and for each tile the draws run in scene order, as
the GPU executes them. Only samples that win the depth test (or, with the test off, the last write) are shaded:
the fragment shader has no side effects, so shading the losers could not change the image.

Threads (`_parallel`, RENDERER_REFERENCE_THREADS): objects are prepared, and tiles drawn, on several threads;
each tile owns its part of every output array and each object its Draw, so the result is the serial one bit
for bit, in any order. Primitives are binned to the tiles their boxes overlap once per draw (`_bin`, in
prepare_draw: for triangles beside the planes' set-up and the edges' run table).
"""

from __future__ import annotations

import contextvars
import itertools
import os
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from renderer import interfaces
from renderer.errors import InputError
from renderer.scene import variant
from renderer.scene.geometry import draw_segment_triangles
from renderer.scene.model import Scene
from renderer.scene.prepared import PreparedScene, as_prepared

from . import assembly, blend, clip, depth, interpolate, output, rasterize, resolve, rules, sample, shaders, viewport

TILES = (512, 256)  # tile sizes, pixels, largest first: see _tile_size


@dataclass
class Draw:
    """Everything about one object that does not depend on the pixel being drawn."""

    index: int
    key: object
    uniforms: shaders.Uniforms
    kind: str
    vertex: dict  # the vertex twin's outputs: gl_Position and varyings, per vertex
    primitives: np.ndarray  # (P, k) vertex numbers, API order
    clipped: clip.Clipped
    edges: rasterize.Edges
    planes: interpolate.Planes
    smooth: tuple[tuple[str, int, int], ...]  # (name, first column, width) in the interpolated block
    flat: dict  # name -> (rows, C) provoking-vertex values per rasterized row
    fragment_twin: object = None  # the custom fragment shader's numpy twin, if any
    greater: bool = False  # reversed Z: the depth test is GREATER
    tile_rows: dict = field(default_factory=dict)  # (tile row, tile column) -> the rows to draw there (_bin)
    textures: tuple = ()  # the Textures the fragment stage samples, in key.program.sampled's order
    # Multisampled smooth varyings are read at the centroid (key.program.centroid): the columns of the
    # interpolated block that are (uv stays at the pixel centre), and the generation's centroid rule.
    centroid_columns: tuple[int, ...] = ()
    centroid_w_at_center: bool = True


@dataclass
class Stages:
    """What each stage hands on (renderer/stages.py's names), in the pipeline's order. The per-sample
    images hold the sample's final winner: the fragment that passed the depth test last."""

    # vertex (+ assembly, clip, viewport): per object, the vertex twin's outputs, "primitives" (assembly),
    # "window" (the clipped primitives' window coordinates) and "source" (their input primitive)
    vertex: list
    coverage: np.ndarray | None  # rasterize: (H, W, S) int32 source primitive of the sample's winner, -1 = none
    object: np.ndarray | None  # rasterize: (H, W, S) int16 object index of the winner, -1 = none
    varyings: dict  # interpolate: name -> (H, W, S, C) float32 at the winner's pixel center, NaN elsewhere
    color: np.ndarray | None  # fragment: (H, W, S, 4) float32 out_color, background elsewhere
    depth: np.ndarray | None  # depth: (H, W, S) float32 depth buffer (the winner's depth with the test off)
    samples: np.ndarray | None  # depth (the color write): (H, W, S, 4) stored sample values
    image: np.ndarray  # resolve, output: (H, W, 4) in the Vulkan image's dtype
    stats: dict = field(default_factory=dict)


def _check(scene: Scene, precision: str):
    out = scene.output
    output.storage_dtype(out.format)
    rasterize.sample_offsets(out.samples)
    if scene.render.cull not in ("none", "back", "front", "auto"):
        raise InputError(f"the reference does not model cull mode '{scene.render.cull}'", file=scene.path)
    try:
        return shaders.dtype_of(precision)
    except InputError as exc:
        raise InputError(exc.message, file=scene.path, key="render.precision") from None


def prepare_draw(prepared: PreparedScene, index: int, dtype, vertex_outputs: dict | None = None,
                 tile: int | None = None) -> Draw:
    """The per-draw stages of object `index` of a prepared scene (its geometry, key and uniform bytes);
    with `tile`, the primitives binned to the tiles of that size too (Draw.tile_rows)."""
    scene = prepared.scene
    obj = scene.objects[index]
    out = scene.output
    w, h = out.width, out.height
    geometry, key = prepared.objects[index].geometry, prepared.objects[index].key
    u = shaders.Uniforms.from_blocks(prepared.frame_block, prepared.objects[index].block, dtype)
    twins = {}
    for stage, source in (("vertex", key.program.vertex_shader), ("fragment", key.program.fragment_shader)):
        if source is not None:
            if obj.shader.twin is None:
                raise InputError(f"the custom {stage} shader {source} has no numpy twin (`twin` = a .py file "
                                 "with vertex()/fragment()): the reference cannot render it",
                                 file=obj.origin.file, line=obj.origin.line, key=f"objects[{index}].twin")
            twins[stage] = shaders.load_twin(obj.shader.twin, stage)
    if vertex_outputs is None:
        vertex = shaders.mesh_vert(key, u, geometry.positions, geometry.normals, geometry.colors,
                                   twins.get("vertex"), geometry.texcoords)
    else:  # renderer compare: the downstream stages re-run from the other implementation's vertex outputs
        vertex = vertex_outputs
        if key.program.texcoords and interfaces.UV.name not in vertex:
            # Not captured: mesh.vert copies the texcoord attribute to uv unchanged, on both sides.
            vertex = dict(vertex, **{interfaces.UV.name: geometry.texcoords})
    smooth_names, flat_names = shaders.varying_names(key)
    columns, smooth = [], []
    col = 0
    for name in smooth_names:
        width = vertex[name].shape[1]
        smooth.append((name, col, width))
        columns.append(vertex[name])
        col += width
    per_vertex = (np.concatenate(columns, axis=1) if columns
                  else np.zeros((len(geometry.positions), 0), dtype))
    kind, prims = assembly.assemble(geometry)
    # The fixed-function stages are float32 on the GPU whatever the shaders' precision.
    vertex_clip = vertex["gl_Position"].astype(np.float32, copy=False)
    # take(axis=0), not [prims]: numpy's fancy indexing of rows with a 2-D index is ~9x slower (measured).
    clip_pos = vertex_clip.take(prims, axis=0)
    attrs = per_vertex.take(prims, axis=0)
    samples = out.samples
    generation = rules.active()  # where lavapipe generations differ (reference/rules.py)
    # clip, viewport, then the per-draw halves of rasterize (culling, edge functions) and interpolate (planes)
    if kind == "triangle":
        clip_xy = rules.triangles_clip_xy(scene)
        # Outcodes and window coordinates are functions of the vertex: computed per vertex, then gathered.
        codes = clip.outcodes(vertex_clip).take(prims)
        clipped = clip.triangles(clip_pos, attrs, clip_xy=clip_xy, codes=codes)
        clipped = clip.skip_null_fan_triangles(viewport.transform(clipped, w, h, vertex_clip, prims))
        # A vertex outside a clipping plane sends its segment of the draw through the draw module's
        # pipeline, whose cull stage judges the float determinant too (rasterize.float_determinant_cull).
        outside = (codes if clip_xy else codes & ~clip.XY_BITS).any(axis=1)
        # The backend draws every triangle topology as a list, strips and fans through indices.
        segment = draw_segment_triangles(geometry.indices is not None or geometry.topology != "triangle_list",
                                         3 * len(prims))
        if segment and outside.any():
            ids = np.arange(len(prims)) // segment
            outside = (np.bincount(ids, weights=outside) > 0).take(ids)
        else:
            outside = np.full(len(prims), bool(outside.any()))
        through_clipper = outside.take(clipped.source)
        oriented = rasterize.orient_triangles(clipped.window, key.cull, through_clipper)  # "auto": per object
        keep, flipped = oriented[2], oriented[3]
        window, varyings = clipped.window, clipped.varyings
        if len(keep) < len(window):  # some culled (else keep is 0..P-1)
            window, varyings = window.take(keep, axis=0), varyings.take(keep, axis=0)
        # The edge functions and the planes need only the orientation: built side by side. The binning
        # needs the edges' boxes: it runs beside their run table (a thread is free by then: the planes
        # are the shorter job).
        def edges_and_bins():
            if not tile:
                return rasterize.triangle_edges(oriented, samples), {}
            return rasterize.triangle_edges(oriented, samples, lambda box: _bin(box, w, h, tile),
                                            lambda jobs: _parallel(lambda job: job(), jobs))
        (edges, tile_rows), planes = _parallel(lambda job: job(), [
            edges_and_bins, lambda: interpolate.setup_triangles(window, varyings, flipped, samples)])
    elif kind == "line":
        clipped = viewport.transform(clip.lines(clip_pos, attrs, clip_xy=generation.line_clip_xy), w, h,
                                     vertex_clip, prims)
        edges = rasterize.setup_lines(clipped.window, samples, framebuffer=(w, h),
                                      half_even=generation.iround_half_even)
        planes = interpolate.setup_lines(clipped.window[edges.prim], clipped.varyings[edges.prim],
                                         samples, slip=generation.msaa_line_plane_slip)
    else:
        clipped = viewport.transform(clip.points(clip_pos, attrs), w, h)
        edges = rasterize.setup_points(clipped.window, samples, half_even=generation.iround_half_even)
        planes = interpolate.setup_points(clipped.window[edges.prim], clipped.varyings[edges.prim], samples)
    if kind != "triangle":
        tile_rows = _bin(edges.bbox, w, h, tile) if tile else {}
    if prepared.objects[index].skipped:
        tile_rows = {}  # outside the view volume (renderer/scene/visibility.py): drawn in no tile
    provoking = prims[:, 0].take(clipped.source.take(edges.prim))
    flat = {name: vertex[name].take(provoking, axis=0) for name in flat_names}
    vertex = dict(vertex, kind=kind, primitives=prims, window=clipped.window, source=clipped.source)
    centroid = tuple(c for name, col, n in smooth if name in interfaces.VARYING for c in range(col, col + n))
    return Draw(index, key, u, kind, vertex, prims, clipped, edges, planes, tuple(smooth), flat,
                twins.get("fragment"), scene.render.reversed_z, tile_rows,
                variant.sampled_textures(obj, key.program),
                centroid if key.program.centroid else (), generation.centroid_w_at_center)


def drawing_order(prepared: PreparedScene, draws: list) -> list:
    """The draws in the order every tile runs them: scene order, or with transparent objects the opaque ones
    first, then the rest back to front (variant.draw_order), as the Vulkan executor records them."""
    return [draws[i] for i in prepared.key.order] if prepared.key.order else draws


def _tile_size(width: int, height: int) -> int:
    """The largest of TILES that still gives every thread two tiles (the last size otherwise).

    Large tiles make each numpy call long: two threads overlap only inside numpy's loops, and a call on
    ~40k elements is too short to repay the hand-over of the GIL (measured on the 100k sphere at 1024²,
    two threads: 0.27 s with 256-pixel tiles, 0.24 s with 512). Small ones keep both threads busy on a
    small image and bound the per-tile arrays (memory grows with the tile, not the image)."""
    workers = threads()
    for size in TILES:
        if -(-width // size) * -(-height // size) >= 2 * workers:
            return size
    return TILES[-1]


def render_stages(scene: Scene | PreparedScene, precision: str = "fp32", keep: bool = True, tile: int | None = None,
                  vertex_outputs: list | None = None) -> Stages:
    """Run the reference pipeline on a scene or a prepared scene (renderer/scene/prepared.py: its geometry
    is not prepared again); `keep` records the per-sample stage images (small images only).
    `vertex_outputs` (per object, the vertex stage's dict) replaces the vertex twins' results."""
    prepared = scene if isinstance(scene, PreparedScene) else None
    scene = scene.scene if prepared is not None else scene
    dtype = _check(scene, precision)
    out = scene.output
    width, height, samples, fmt = out.width, out.height, out.samples, out.format
    tile = tile or _tile_size(width, height)
    depth_test = scene.render.depth_test
    # Reversed Z: the clear value (the far plane) is 0 and the test is GREATER (Scene.clip_from_world
    # already flips the projection).
    far = np.float32(0.0 if scene.render.reversed_z else 1.0)
    prepared = as_prepared(prepared or scene)  # the same refusals as the Vulkan side (check_clip_range)
    draws = list(_parallel(lambda i: prepare_draw(prepared, i, dtype, vertex_outputs[i] if vertex_outputs else None,
                                                  tile), range(len(scene.objects))))
    ordered = drawing_order(prepared, draws)
    background = output.encode(np.asarray([out.background], np.float32), fmt)[0]
    image = np.empty((height, width, 4), output.storage_dtype(fmt))
    st = None
    if keep:
        names = {}
        for d in draws:
            for name, _, c in d.smooth:
                names[name] = c
            for name, v in d.flat.items():
                names[name] = v.shape[1]
        st = dict(
            coverage=np.full((height, width, samples), -1, np.int32),
            object=np.full((height, width, samples), -1, np.int16),
            depth=np.full((height, width, samples), far, np.float32),
            varyings={n: np.full((height, width, samples, c), np.nan, np.float32) for n, c in names.items()},
            color=np.broadcast_to(np.asarray(out.background, np.float32),
                                  (height, width, samples, 4)).copy(),
            samples=np.empty((height, width, samples, 4), image.dtype),
        )
    def draw_tile(region):
        tx0, ty0, tx1, ty1 = region
        index = (ty0 // tile, tx0 // tile)
        tw, th = tx1 - tx0, ty1 - ty0
        tile_stats = {"fragments": 0, "shaded": 0, "tiles": 1}
        zbuf = np.full(tw * th * samples, far, np.float32) if depth_test else None
        cbuf = np.empty((tw * th * samples, 4), image.dtype)
        _fill_rows(cbuf, background)
        for d in ordered:
            rows = d.tile_rows.get(index)
            if rows is not None:
                _draw_tile(d, region, rows, samples, fmt, zbuf, cbuf, st, tile_stats)
        tile_samples = cbuf.reshape(th, tw, samples, 4)
        image[ty0:ty1, tx0:tx1] = resolve.average(tile_samples, fmt)
        if st is not None:
            st["samples"][ty0:ty1, tx0:tx1] = tile_samples
            if zbuf is not None:
                st["depth"][ty0:ty1, tx0:tx1] = zbuf.reshape(th, tw, samples)
        return tile_stats

    regions = [(tx0, ty0, min(tx0 + tile, width), min(ty0 + tile, height))
               for ty0 in range(0, height, tile) for tx0 in range(0, width, tile)]
    stats = {"fragments": 0, "shaded": 0, "tiles": 0}
    for tile_stats in _parallel(draw_tile, regions):
        for name, value in tile_stats.items():
            stats[name] += value
    if st is None:
        return Stages([d.vertex for d in draws], None, None, {}, None, None, None, image, stats)
    return Stages([d.vertex for d in draws], st["coverage"], st["object"], st["varyings"], st["color"],
                  st["depth"], st["samples"], image, stats)


def threads() -> int:
    """How many threads draw tiles and prepare objects: RENDERER_REFERENCE_THREADS, else the CPUs this
    process may run on, at most 8 (lavapipe rasterizes on as many threads as there are CPUs)."""
    value = os.environ.get("RENDERER_REFERENCE_THREADS", "")
    if value.strip():
        try:
            count = int(value)
        except ValueError:
            raise InputError(f"must be a whole number, not '{value}'", file="environment",
                             key="RENDERER_REFERENCE_THREADS") from None
        if count < 1:
            raise InputError(f"must be at least 1, not {count}", file="environment",
                             key="RENDERER_REFERENCE_THREADS")
        return count
    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cpus = os.cpu_count() or 1
    return max(1, min(8, cpus))


_POOL: ThreadPoolExecutor | None = None
_POOL_SIZE = 0
_POOL_LOCK = threading.Lock()


def _pool(workers: int) -> ThreadPoolExecutor:
    global _POOL, _POOL_SIZE
    with _POOL_LOCK:
        if _POOL is None or _POOL_SIZE < workers:
            _POOL, _POOL_SIZE = ThreadPoolExecutor(workers, thread_name_prefix="reference"), workers
        return _POOL


def _parallel(job, items) -> list:
    """job(item) for every item (a framebuffer tile, an object), on up to threads() threads; returns the
    results in item order, or raises what a serial loop would: the first failing item's exception.

    Jobs share nothing they write: a tile owns its part of every output array, an object its Draw. numpy
    releases the GIL inside its loops, so two threads overlap on two cores. Each job runs in a copy of
    the caller's context: the active rule set and compare's perturbation direction (context variables)
    must reach the twins. The calling thread runs jobs too and withdraws helpers that have not started,
    so renders started side by side (renderer batch) never wait on each other's queued helpers."""
    items = list(items)
    count = min(threads(), len(items))
    if count <= 1:
        return [job(item) for item in items]
    results = [None] * len(items)
    next_index = itertools.count()
    failures = {}  # item index -> exception; -1: the caller was interrupted

    def worker():
        while True:
            i = next(next_index)  # atomic under the GIL: each index goes to one thread
            # Indices are handed out in order, so every item before a failed one is already being run:
            # stopping at later ones still raises the first failing item's exception.
            if i >= len(items) or any(f < i for f in list(failures)):
                return
            try:
                results[i] = job(items[i])
            except BaseException as exc:  # re-raised in the caller
                failures[i] = exc

    pool = _pool(count - 1)
    helpers = [pool.submit(contextvars.copy_context().run, worker) for _ in range(count - 1)]
    try:
        worker()
        for helper in helpers:
            if not helper.cancel():
                helper.result()
    except BaseException:  # Ctrl-C while waiting: the helpers stop at their next item
        failures[-1] = None
        raise
    if failures:
        raise failures[min(failures)]
    return results


def _row_type(dst: np.ndarray):
    return {4: np.uint32, 8: np.uint64}.get(dst.dtype.itemsize * 4)


def _fill_rows(dst: np.ndarray, value: np.ndarray):
    row = _row_type(dst)
    if row is None:
        dst[:] = value
    else:
        dst.view(row)[:] = np.ascontiguousarray(value).view(row)


def _scatter_rows(dst: np.ndarray, at: np.ndarray, values: np.ndarray):
    """dst[at] = values for (N, 4) rows; rows of 4 bytes / 8 bytes move as one uint32 / uint64 each."""
    row = _row_type(dst)
    if row is None:
        dst[at] = values
        return
    dst.view(row)[at, 0] = np.ascontiguousarray(values).view(row)[:, 0]


def _bin(box: np.ndarray, width: int, height: int, tile: int) -> dict:
    """{(tile row, tile column): ascending rows of the primitives whose pixel box [x0, x1) x [y0, y1)
    overlaps that tile}, once per draw: the tiles then need no test over every primitive each."""
    x0, y0, x1, y1 = np.ascontiguousarray(box.T)  # one transposing copy: the tests below read rows
    inside = (x0 < width) & (x1 > 0) & (y0 < height) & (y1 > 0)
    inside &= (x1 > x0) & (y1 > y0)
    rows = np.flatnonzero(inside)
    if len(rows) < len(box):
        x0, y0, x1, y1 = (v.take(rows) for v in (x0, y0, x1, y1))
    shift = int(tile).bit_length() - 1

    def tiles(v):  # v // tile for v >= 0 (every value below is): a shift for a power-of-two tile
        return v >> shift if tile == 1 << shift else v // tile
    tx_lo, ty_lo = tiles(np.maximum(x0, 0)), tiles(np.maximum(y0, 0))
    tx_n = tiles(np.minimum(x1, width) - 1) - tx_lo + 1
    ty_n = tiles(np.minimum(y1, height) - 1) - ty_lo + 1
    counts = tx_n * ty_n
    if len(counts) and counts.max() > 1:  # boxes over several tiles: one entry per tile they touch
        entry = np.repeat(np.arange(len(rows)), counts)
        k = np.arange(len(entry)) - np.repeat(np.cumsum(counts) - counts, counts)
        rows = rows[entry]
        tx = tx_lo[entry] + k % tx_n[entry]
        ty = ty_lo[entry] + k // tx_n[entry]
    else:
        tx, ty = tx_lo, ty_lo
    if not len(rows):
        return {}
    columns = -(-width // tile)
    key = ty * columns + tx
    order = np.argsort(key, kind="stable")  # stable: each tile's rows stay ascending
    key, rows = key[order], rows[order]
    starts = np.flatnonzero(np.diff(key, prepend=-1))
    ends = np.append(starts[1:], len(key))
    return {divmod(int(key[i]), columns): rows[i:j] for i, j in zip(starts, ends, strict=True)}


def _draw_tile(d: Draw, region, rows, samples, fmt, zbuf, cbuf, st, stats):
    tx0, ty0, tx1, ty1 = region
    tw = tx1 - tx0
    frags = rasterize.cover(d.edges, region, samples, rows)
    if not len(frags.prim):
        return
    stats["fragments"] += len(frags.prim)
    sample_depth = interpolate.at_samples(d.planes, frags.prim, frags.x, frags.y, samples)  # (F, S)
    pixel = frags.y * tw  # (y - ty0) tw + (x - tx0), in place
    pixel += frags.x
    pixel -= ty0 * tw + tx0
    if samples == 1:  # every fragment covers its one sample: the candidates are the fragments
        cand_frag = None
        cand_sample, cand_depth, cand_order = pixel, sample_depth[:, 0], frags.prim
    else:
        cand_frag, cand_sample, cand_depth = [], [], []
        for s in range(samples):
            f = np.flatnonzero((frags.mask >> s) & 1)
            cand_frag.append(f)
            cand_sample.append(pixel[f] * samples + s)
            cand_depth.append(sample_depth[f, s])
        cand_frag = np.concatenate(cand_frag)
        cand_sample = np.concatenate(cand_sample)
        cand_depth = np.concatenate(cand_depth)
        cand_order = frags.prim[cand_frag]
    mode = d.key.blend
    if mode:  # transparent: every passing fragment is blended in order, none writes depth (blend.py)
        win = depth.passing(cand_sample, cand_depth, zbuf, d.greater)
    else:
        win = depth.winners(cand_sample, cand_depth, cand_order, zbuf, d.greater)
    if not len(win):
        return
    passed = None
    if d.centroid_columns and cand_frag is not None:
        # Each fragment's samples that passed the early depth test when it was drawn: its centroid's choice.
        ok = np.zeros(len(cand_sample), bool)
        if mode:
            ok[win] = True
        else:
            ok = depth.passed_in_order(cand_sample, cand_depth, cand_order, zbuf, d.greater)
        # A fragment is a candidate at most once per sample: the bits add up to its mask.
        passed = np.bincount(cand_frag[ok], weights=(1 << (cand_sample[ok] % samples)).astype(np.float64),
                             minlength=len(frags.prim)).astype(np.int64)
    win_frag = win if cand_frag is None else cand_frag[win]
    win_sample = cand_sample[win]
    if zbuf is not None and not mode:
        zbuf[win_sample] = cand_depth[win]
    # Fragment stage, once per winning pixel (at 1x each winner is its own fragment).
    if cand_frag is None:
        shaded, inverse = win_frag, None
    else:
        won = np.zeros(len(frags.prim), bool)
        won[win_frag] = True
        shaded = np.flatnonzero(won)
        inverse = (np.cumsum(won) - 1)[win_frag]
    stats["shaded"] += len(shaded)
    prim, x, y = frags.prim[shaded], frags.x[shaded], frags.y[shaded]
    if passed is None:
        interpolated = interpolate.at_centers(d.planes, prim, x, y)
    else:
        interpolated = interpolate.at_centroids(d.planes, prim, x, y,
                                                interpolate.centroid_offsets(passed[shaded], samples),
                                                d.centroid_w_at_center)
        if len(d.centroid_columns) < interpolated.shape[1]:  # uv too: read at the pixel centre
            centers = interpolate.at_centers(d.planes, prim, x, y)
            rest = [c for c in range(interpolated.shape[1]) if c not in d.centroid_columns]
            interpolated[:, rest] = centers[:, rest]
    varyings = {name: interpolated[:, c:c + n] for name, c, n in d.smooth}
    for name, values in d.flat.items():
        varyings[name] = values[prim]
    color = shaders.mesh_frag(d.key, d.uniforms, varyings, len(shaded), d.fragment_twin, _bound_textures(d, prim, x, y))
    encoded = output.encode(color, fmt)
    if mode:
        source = encoded if inverse is None else encoded[inverse]
        rounds = blend.in_order(win_sample, cand_order[win])
        for chosen in rounds:
            at = win_sample[chosen]
            cbuf[at] = blend.blend(source[chosen], cbuf[at], mode)
        # The stage images hold each sample's last blended fragment (what the capture attachments keep).
        last = _last_of_each(win_sample, rounds)
        win, win_frag, win_sample = win[last], win_frag[last], win_sample[last]
        inverse = last if inverse is None else inverse[last]  # the shaded row of each kept candidate
    else:
        _scatter_rows(cbuf, win_sample, encoded if inverse is None else encoded[inverse])
    if st is not None:
        if inverse is None:
            inverse = slice(None)
        th_pixel = win_sample // samples
        s = win_sample % samples
        yy = ty0 + th_pixel // tw
        xx = tx0 + th_pixel % tw
        st["coverage"][yy, xx, s] = d.clipped.source[d.edges.prim[frags.prim[win_frag]]]
        st["object"][yy, xx, s] = d.index
        st["color"][yy, xx, s] = color[inverse]
        if zbuf is None:
            st["depth"][yy, xx, s] = cand_depth[win]
        for name, arr in st["varyings"].items():
            # A varying this object's program lacks is NaN where it wins ("none"), also over an earlier
            # object's value there: docs/exactness.md, "Varyings of mixed programs".
            arr[yy, xx, s] = varyings[name][inverse].astype(np.float32) if name in varyings else np.nan


def _bound_textures(d: Draw, prim, x, y) -> tuple:
    """The textures the fragment stage samples, in binding order; a mipmapped one sampled by a built-in model
    at `uv` is bound with the texture coordinates at the top-left, top-right and bottom-left pixels of each
    fragment's aligned 2x2 quad, evaluated from the same planes whether or not the primitive covers them
    (lavapipe runs all four as helpers, sample.AtQuads). A custom shader's twin samples at coordinates of its
    own, which the reference has only at the fragments it shades: a mipmapped texture there is refused."""
    if not any(tex.mipmaps for tex in d.textures):
        return d.textures
    if d.key.program.samplers:
        tex = next(tex for tex in d.textures if tex.mipmaps)
        where = tex.origin or None
        raise InputError(f"the reference does not reproduce mipmapped sampling in a custom shader's twin (the "
                         f"level of detail needs the twin's coordinates at each quad's helper pixels): texture "
                         f"'{tex.name}', sampled by object {d.index}; set mipmaps = false to compare, or render "
                         "on Vulkan only", file=where.file if where else None, line=where.line if where else None,
                         key="mipmaps")
    column = next(c for name, c, n in d.smooth if name == interfaces.UV.name)
    x0, y0 = x & ~1, y & ~1
    corners = [interpolate.at_centers(d.planes, prim, qx, qy)[:, column:column + 2]
               for qx, qy in ((x0, y0), (x0 + 1, y0), (x0, y0 + 1))]
    at_quads = np.stack(corners, axis=1).astype(np.float32, copy=False)
    return tuple(sample.AtQuads(tex, at_quads) if tex.mipmaps else tex for tex in d.textures)


def _last_of_each(sample_id: np.ndarray, rounds: list) -> np.ndarray:
    """The indices of each sample's last candidate of `rounds` (blend.in_order)."""
    last = np.full(int(sample_id.max()) + 1, -1, np.int64)
    for chosen in rounds:
        last[sample_id[chosen]] = chosen
    return last[last >= 0]
