"""Clip stage: primitives in homogeneous clip space -> primitives inside the view volume.

Takes clip-space positions (P, k, 4) float32 with their smooth varyings (P, k, C) in the twins' dtype
(k = 3 triangles, 2 lines, 1 point); hands on a `Clipped` set in clip space: positions, varyings, which
vertices the clipper made (`made`: the viewport stage transforms those differently), and for each output
primitive the input primitive it came from (`source`) and its rank among that primitive's pieces
(`piece`), so that API order survives clipping. The viewport stage (viewport.py) then fills in the window
coordinates; `skip_null_fan_triangles` runs after it, because lavapipe's clipper tests its fan triangles
in window space. Flat varyings are not carried: the clipper copies the provoking vertex's flat values onto
the fan, so the caller looks them up through `source`.

Vulkan spec (vertexpostproc.adoc, "Primitive Clipping"): the view volume is -w <= x <= w, -w <= y <= w,
0 <= z <= w; attributes of a new vertex are c = t c1 + (1 - t) c2 in clip space. The spec does not
say how the clipped polygon is cut into triangles; everything below that is lavapipe's choice (Mesa
src/gallium/auxiliary/draw: draw_llvm.c generate_clipmask, draw_pipe_clip.c do_clip_tri/do_clip_line):

* Outcodes per vertex use strict tests: x > w, x + w < 0, y > w, y + w < 0, z < 0, z > w, with unordered
  comparisons (a NaN coordinate sets the bit). A vertex exactly on a plane is inside.
* All vertices inside: passed on untouched. All outside one common plane: dropped. Otherwise the
  triangle is clipped for real, in float32, with no guard band: Sutherland-Hodgman over the planes set
  in the OR of the outcodes, lowest bit first (x<=w, x>=-w, y<=w, y>=-w, z>=0, z<=w).
* Distance d = dot4(clip, plane) summed left to right in float32. A vertex is kept when d >= 0; a new
  vertex is made on each edge from a kept vertex to one with d < 0 or back (different_sign: d_prev >= 0
  ? d < 0 : !(d < 0)), interpolated from whichever end is nearer the plane: t = |d_a| / (d - d_prev)
  with the matching sign, v = v_a + t (v_b - v_a), for position and varyings (a going-out tie
  -d == d_prev starts from the inside vertex, a coming-in tie from the outside one). Measured: every
  depth and varying of the clipped triangles of the near-plane and point-light scenes bit-identical
  (interpolating always from the outside vertex, as older Mesa did, missed by up to 736 ulps).
  A non-finite distance discards the whole triangle.
* The polygon is emitted as a fan anchored at its first vertex, (p0, p_{i-1}, p_i) (flatshade_first:
  Vulkan's provoking vertex is the first); fan triangles whose window-space cross product is exactly
  zero are skipped, except the fan's first (emit_poly's is_tri_null rule: it skips a null triangle after
  a non-null one or after a null one, so only piece 0 survives being null). It reads the window
  coordinates lavapipe computed for the new vertices, hence `skip_null_fan_triangles` after the viewport.
* Lines (Mesa 22.3) are clipped against all six planes by parametric t0/t1 (do_clip_line), in outcode
  bit order. Measured: clipping them in z only (as if a guard band applied to lines) leaves the
  rectangle's corners past the framebuffer edge; lavapipe 22.3's lines end exactly at the edge with a
  square cut perpendicular to the line, which drops samples near the border (most 4x line mismatches).
  From Mesa 23 (rules.py: line_clip_xy False) lines get the points' guard band: z planes only.
* Points skip x/y clipping (llvmpipe rasterizes them against a guard band and scissors to the
  framebuffer; a point's square is axis-aligned, so anything outside x/y lands off-screen either way)
  and are dropped when outside 0 <= z <= w.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

# Plane i in lavapipe's order: distance = dot(clip, PLANES[i]) >= 0 is inside.
PLANES = np.array([[-1, 0, 0, 1], [1, 0, 0, 1], [0, -1, 0, 1], [0, 1, 0, 1], [0, 0, 1, 0], [0, 0, -1, 1]],
                  dtype=np.float32)
XY_BITS = 0b001111
Z_BITS = 0b110000
MAX_POLY = 3 + 6  # each plane adds at most one vertex to a convex polygon


@dataclass
class Clipped:
    clip: np.ndarray  # (P, k, 4) float32
    varyings: np.ndarray  # (P, k, C)
    made: np.ndarray  # (P, k) bool: a vertex the clipper made (not one of the vertex stage's)
    source: np.ndarray  # (P,) int64: input primitive
    piece: np.ndarray  # (P,) int64: fan index within the input primitive
    stats: dict
    fanned: np.ndarray | None = None  # (P,) bool: a triangle of a clipped polygon's fan (triangles only)
    window: np.ndarray | None = None  # (P, k, 4) float32 x_f, y_f, z_f, 1/w: filled by viewport.transform


def outcodes(clip: np.ndarray) -> np.ndarray:
    """(...,) int bit mask of the planes a vertex is strictly outside (NaN counts as outside)."""
    x, y, z, w = (clip[..., i] for i in range(4))
    with np.errstate(invalid="ignore", over="ignore"):
        bits = [~(x <= w), ~(x + w >= 0), ~(y <= w), ~(y + w >= 0), ~(z >= 0), ~(z <= w)]
    mask = np.zeros(clip.shape[:-1], np.int64)
    for i, b in enumerate(bits):
        mask |= b.astype(np.int64) << i
    return mask


def plane_distance(clip: np.ndarray, plane: int) -> np.ndarray:
    """dot4(clip, plane) exactly as draw_pipe_clip.c's dot4: ((a0 b0 + a1 b1) + a2 b2) + a3 b3 in float32."""
    p = PLANES[plane]
    c = clip.astype(np.float32)
    with np.errstate(invalid="ignore", over="ignore"):
        return ((c[..., 0] * p[0] + c[..., 1] * p[1]) + c[..., 2] * p[2]) + c[..., 3] * p[3]


def _lerp(t, out, inside):
    # LINTERP(t, out, in) = out + t * (in - out)
    with np.errstate(invalid="ignore", over="ignore"):
        return out + t[:, None] * (inside - out)


def triangles(clip: np.ndarray, varyings: np.ndarray, clip_xy: bool = True,
              codes: np.ndarray | None = None) -> Clipped:
    """With `clip_xy` False only the z planes clip (see rules.triangles_clip_xy). `codes`: the (P, 3)
    outcodes of `clip` when the caller has them (a vertex's outcode is a function of the vertex alone, so
    the pipeline computes it once per vertex instead of once per triangle corner)."""
    clip = np.asarray(clip, np.float32)
    count, c_dim = len(clip), varyings.shape[-1]
    codes = outcodes(clip) if codes is None else codes
    if not clip_xy:
        codes = codes & ~XY_BITS
    any_out = codes[:, 0] | codes[:, 1] | codes[:, 2]
    all_out = codes[:, 0] & codes[:, 1] & codes[:, 2]
    inside = any_out == 0
    straddle = (any_out != 0) & (all_out == 0)

    # Untouched triangles: the vertex stage's own vertices.
    keep = np.flatnonzero(inside)
    todo = np.flatnonzero(straddle)
    stats = {"triangles_in": count, "trivially_accepted": len(keep), "trivially_rejected":
             int(np.count_nonzero(all_out != 0)), "clipped": len(todo)}
    if not len(todo):  # nothing clipped for real: the kept rows are already in API order, one piece each
        if len(keep) < count:
            clip, varyings = clip[keep], varyings[keep]
        return Clipped(clip, varyings, np.zeros((len(keep), 3), bool), keep, np.zeros(len(keep), np.int64), stats,
                       fanned=np.zeros(len(keep), bool))
    parts = [(clip[keep], varyings[keep], np.zeros((len(keep), 3), bool), keep, np.zeros(len(keep), np.int64)),
             _clip_polygons(clip[todo], varyings[todo], any_out[todo], todo)]

    out_clip = np.concatenate([p[0] for p in parts])
    out_var = np.concatenate([p[1] for p in parts]) if parts else np.zeros((0, 3, c_dim), varyings.dtype)
    made = np.concatenate([p[2] for p in parts])
    source = np.concatenate([p[3] for p in parts])
    piece = np.concatenate([p[4] for p in parts])
    fanned = np.concatenate([np.zeros(len(keep), bool)] + [np.ones(len(p[3]), bool) for p in parts[1:]])
    order = np.lexsort((piece, source))
    return Clipped(out_clip[order], out_var[order], made[order], source[order], piece[order], stats,
                   fanned=fanned[order])


def skip_null_fan_triangles(clipped: Clipped) -> Clipped:
    """emit_poly's is_tri_null rule on window coordinates (after viewport.transform): a fan triangle
    whose window-space cross product is exactly zero is skipped unless it is its polygon's first piece.
    Triangles the clipper did not touch are never tested (they do not pass through emit_poly)."""
    w = clipped.window
    tested = np.flatnonzero(clipped.fanned & (clipped.piece > 0))
    t = w[tested]
    with np.errstate(invalid="ignore", over="ignore"):
        e1 = t[:, 1, :3] - t[:, 0, :3]
        e2 = t[:, 2, :3] - t[:, 0, :3]
        vx = e1[:, 1] * e2[:, 2] - e1[:, 2] * e2[:, 1]
        vy = e1[:, 0] * e2[:, 2] - e1[:, 2] * e2[:, 0]
        vz = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
        null = (vx * vx + vy * vy + vz * vz) == 0
    if not null.any():  # the usual case: nothing to drop, nothing to copy
        return dataclasses.replace(clipped, stats=dict(clipped.stats, triangles_out=len(w)))
    keep = np.ones(len(w), bool)
    keep[tested[null]] = False
    stats = dict(clipped.stats, triangles_out=int(np.count_nonzero(keep)))
    return Clipped(clipped.clip[keep], clipped.varyings[keep], clipped.made[keep], clipped.source[keep],
                   clipped.piece[keep], stats, clipped.fanned[keep], w[keep])


def _clip_polygons(clip, varyings, masks, source):
    """Sutherland-Hodgman on B triangles at once; loops run over planes and polygon slots, never rows."""
    b_count = len(clip)
    c_dim = varyings.shape[-1]
    # Vertex record: clip xyzw, varyings, "made by the clipper" flag (decides the window transform).
    poly_clip = np.zeros((b_count, MAX_POLY + 1, 4), np.float32)
    poly_var = np.zeros((b_count, MAX_POLY + 1, c_dim), varyings.dtype)
    poly_new = np.zeros((b_count, MAX_POLY + 1), bool)
    poly_clip[:, :3] = clip
    poly_var[:, :3] = varyings
    n = np.full(b_count, 3, np.int64)
    for plane in range(6):
        active = np.flatnonzero(((masks >> plane) & 1).astype(bool) & (n >= 3))
        if not len(active):
            continue
        pc, pv, pn, na = poly_clip[active], poly_var[active], poly_new[active], n[active]
        d = plane_distance(pc, plane)  # (A, MAX_POLY+1)
        valid = np.arange(MAX_POLY + 1)[None, :] < na[:, None]
        bad = np.any(~np.isfinite(d) & valid, axis=1)
        oc = np.zeros(len(active), np.int64)
        out_clip = np.zeros_like(pc)
        out_var = np.zeros_like(pv)
        out_new = np.zeros_like(pn)
        r = np.arange(len(active))
        for i in range(1, MAX_POLY + 1):
            live = (i <= na) & ~bad
            if not live.any():
                break
            cur = np.where(i == na, 0, i)  # inlist[n] = inlist[0]
            prev = i - 1
            d_prev, d_cur = d[:, prev], d[r, cur]
            emit_prev = live & ~(d_prev < 0)
            lr = np.flatnonzero(emit_prev)
            out_clip[lr, oc[lr]] = pc[lr, prev]
            out_var[lr, oc[lr]] = pv[lr, prev]
            out_new[lr, oc[lr]] = pn[lr, prev]
            oc[lr] += 1
            # different_sign: dp_prev >= 0 ? dp < 0 : !(dp < 0)
            differ = live & np.where(d_prev >= 0, d_cur < 0, ~(d_cur < 0))
            lr = np.flatnonzero(differ)
            if len(lr):
                dc, dp = d_cur[lr], d_prev[lr]
                going_out = dc < 0
                v_cur_c, v_prev_c = pc[lr, cur[lr]], pc[lr, prev]
                v_cur_v, v_prev_v = pv[lr, cur[lr]], pv[lr, prev]
                with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
                    # Interpolate from the vertex nearer the plane (ties: going out, from the
                    # inside vertex; coming in, from the outside one).
                    denom = dc - dp
                    from_cur = np.where(going_out, -dc < dp, ~(-dp < dc))
                    t = np.where(from_cur, dc / denom, -dp / denom).astype(np.float32)
                    g = from_cur[:, None]
                out_c = np.where(g, v_cur_c, v_prev_c)  # the vertex interpolated from
                in_c = np.where(g, v_prev_c, v_cur_c)
                out_v = np.where(g, v_cur_v, v_prev_v)
                in_v = np.where(g, v_prev_v, v_cur_v)
                out_clip[lr, oc[lr]] = _lerp(t, out_c, in_c)
                out_var[lr, oc[lr]] = _lerp(t.astype(pv.dtype), out_v, in_v)
                out_new[lr, oc[lr]] = True
                oc[lr] += 1
        oc[bad] = 0
        out_clip[:, MAX_POLY:] = 0
        poly_clip[active], poly_var[active], poly_new[active] = out_clip, out_var, out_new
        n[active] = np.minimum(oc, MAX_POLY)
    # The polygon as a fan (p0, p_{i-1}, p_i); skip_null_fan_triangles drops its null pieces later.
    tris_c, tris_v, tris_new, src, piece = [], [], [], [], []
    for i in range(2, MAX_POLY):
        sel = np.flatnonzero(i < n)
        if not len(sel):
            break
        idx = np.array([0, i - 1, i])
        tris_c.append(poly_clip[sel][:, idx])
        tris_v.append(poly_var[sel][:, idx])
        tris_new.append(poly_new[sel][:, idx])
        src.append(source[sel])
        piece.append(np.full(len(sel), i - 2, np.int64))
    if not tris_c:
        return (np.zeros((0, 3, 4), np.float32), np.zeros((0, 3, c_dim), varyings.dtype), np.zeros((0, 3), bool),
                np.zeros(0, np.int64), np.zeros(0, np.int64))
    return (np.concatenate(tris_c), np.concatenate(tris_v), np.concatenate(tris_new), np.concatenate(src),
            np.concatenate(piece))


def lines(clip: np.ndarray, varyings: np.ndarray, clip_xy: bool = True) -> Clipped:
    """do_clip_line against all six planes; t0/t1 from the outside end of each segment.

    With `clip_xy` False (rules.line_clip_xy, Mesa 23 and later: draw_pipe_clip.c clip_line_guard_xy),
    a line outside only x/y planes passes unclipped (dropped only when both ends have w <= 0), one
    outside a z plane is clipped against the z planes alone, and one with both ends outside a common
    plane (x/y included) is dropped."""
    clip = np.asarray(clip, np.float32)
    codes = outcodes(clip)
    any_out = codes[:, 0] | codes[:, 1]
    all_out = codes[:, 0] & codes[:, 1]
    finite = np.all(np.isfinite(clip), axis=(1, 2))
    keep = finite & (all_out == 0)
    if not clip_xy:
        xy_only = (any_out != 0) & ((any_out & ~XY_BITS) == 0)
        behind = (clip[:, 0, 3] <= 0) & (clip[:, 1, 3] <= 0)
        keep = finite & np.where(xy_only, ~behind, all_out == 0)
        any_out = np.where(xy_only, 0, any_out & ~XY_BITS)
        # A clipped line keeps its ends' whole outcodes: do_clip_line re-interpolates every end with a
        # non-zero clipmask, x/y bits included, even at t = 0 (docs/exactness.md, "Line ends the clipper
        # rewrites").
        codes = np.where(xy_only[:, None], 0, codes)
    c, v, mask = clip[keep].copy(), varyings[keep].copy(), any_out[keep]
    src = np.flatnonzero(keep)
    new0 = np.zeros(len(c), bool)
    new1 = np.zeros(len(c), bool)
    t0 = np.zeros(len(c), np.float32)
    t1 = np.zeros(len(c), np.float32)
    alive = np.ones(len(c), bool)
    for plane in range(6):
        act = ((mask >> plane) & 1).astype(bool) & alive
        d0 = plane_distance(c[:, 0], plane)
        d1 = plane_distance(c[:, 1], plane)
        with np.errstate(invalid="ignore", divide="ignore"):
            ta = np.where(d1 < 0, d1 / (d1 - d0), 0).astype(np.float32)
            tb = np.where(d0 < 0, d0 / (d0 - d1), 0).astype(np.float32)
        t1 = np.where(act & (d1 < 0), np.maximum(t1, ta), t1)
        t0 = np.where(act & (d0 < 0), np.maximum(t0, tb), t0)
        alive &= ~(act & (t0 + t1 >= 1))
    new0 = (codes[keep][:, 0] != 0) & alive
    new1 = (codes[keep][:, 1] != 0) & alive
    c0 = np.where(new0[:, None], _lerp(t0, c[:, 0], c[:, 1]), c[:, 0])
    c1 = np.where(new1[:, None], _lerp(t1, c[:, 1], c[:, 0]), c[:, 1])
    v0 = np.where(new0[:, None], _lerp(t0.astype(v.dtype), v[:, 0], v[:, 1]), v[:, 0])
    v1 = np.where(new1[:, None], _lerp(t1.astype(v.dtype), v[:, 1], v[:, 0]), v[:, 1])
    out_c = np.stack([c0, c1], axis=1)[alive]
    out_v = np.stack([v0, v1], axis=1)[alive]
    made = np.stack([new0, new1], axis=1)[alive]
    src = src[alive]
    return Clipped(out_c, out_v, made, src, np.zeros(len(src), np.int64),
                   {"lines_in": len(clip), "lines_out": len(src)})


def points(clip: np.ndarray, varyings: np.ndarray) -> Clipped:
    clip = np.asarray(clip, np.float32)
    codes = outcodes(clip[:, 0]) & Z_BITS
    keep = np.flatnonzero((codes == 0) & np.all(np.isfinite(clip[:, 0]), axis=1))
    c = clip[keep]
    return Clipped(c, varyings[keep], np.zeros((len(keep), 1), bool), keep, np.zeros(len(keep), np.int64),
                   {"points_in": len(clip), "points_out": len(keep)})
