"""Render outputs beyond color: depth (window and linear), world-space normals, object ids, the camera.

Takes what an executor's depth, rasterize and interpolate stages hand on for sample 0 of each pixel - the
depth attachment (H, W), the winning object's index (H, W; -1 = none) and the interpolated `world_normal`
varying (H, W, 3; NaN or 0 where none) - and the `Scene`; hands on the dict `renderer.render(scene,
outputs=...)` returns (docs/api.md). Both executors feed it the very arrays `renderer compare` judges, so
the outputs agree bit for bit whenever the comparison does. Which stages an executor must keep is
`needs(outputs)`: the depth attachment for depth; for ids and normals an attachment each, written by a
variant of the fragment stage compiled for them (shaders/outputs_frag.glsl). Imports neither executor.
"""

from __future__ import annotations

import numpy as np

from .errors import input_error

OUTPUTS = ("color", "depth", "normal", "object_id")
# The files a batch job's `outputs` write, per output: (the array's key in the dict, suffix). Ids as a
# 16-bit grey PNG, the float arrays as .npy.
OUTPUT_FILES = {"depth": (("depth", ".npy"), ("linear_depth", ".npy")), "normal": (("normal", ".npy"),),
                "object_id": (("object_id", ".png"),)}


def encode(key: str, array: np.ndarray) -> bytes:
    """An output's file bytes, as `renderer render` writes them: ids a 16-bit grey PNG, the rest .npy."""
    import io

    if key == "object_id":
        from .output import encode_png

        return encode_png(array[..., None])
    buffer = io.BytesIO()
    np.save(buffer, array)
    return buffer.getvalue()


def check_outputs(outputs, origin: tuple) -> tuple[str, ...]:
    """`outputs=` as given (a name or an iterable of names) -> the names, in OUTPUTS' order; errors at
    `origin`, the caller's (file, line)."""
    import difflib

    if isinstance(outputs, str):
        outputs = (outputs,)
    try:
        names = list(outputs)
    except TypeError:
        raise input_error(f"must be a tuple of output names ({', '.join(OUTPUTS)}), not {type(outputs).__name__}",
                          *origin, key="outputs", python=TypeError) from None
    for name in names:
        if not isinstance(name, str):
            raise input_error(f"an output name is a string ({', '.join(OUTPUTS)}), not {type(name).__name__}",
                              *origin, key="outputs", python=TypeError)
        if name not in OUTPUTS:
            close = difflib.get_close_matches(name, OUTPUTS, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise input_error(f"{name!r} is not one of {', '.join(OUTPUTS)}{hint}", *origin, key="outputs")
    if not names:
        raise input_error(f"names no output (outputs: {', '.join(OUTPUTS)})", *origin, key="outputs")
    return tuple(name for name in OUTPUTS if name in names)


def needs(outputs: tuple[str, ...]) -> tuple[bool, tuple[str, ...]]:
    """(keep the depth attachment, the outputs written to attachments of their own) for these outputs."""
    from .interfaces import OUTPUT_CAPTURES

    return "depth" in outputs, tuple(name for name in OUTPUT_CAPTURES if name in outputs)


def check_scene(scene, outputs: tuple[str, ...], origin: tuple = (None, None), key: str = "outputs"):
    """Refuse an output the scene cannot have: depth without the depth test (there is no depth buffer),
    ids of more objects than uint16 numbers. `key`: what the error names (`outputs`, a CLI option)."""
    if "depth" in outputs and not scene.render.depth_test:
        raise input_error("the depth output needs render.depth_test = true (without the test there is no "
                          "depth buffer)", *origin, key=key)
    if "object_id" in outputs and len(scene.objects) >= np.iinfo(np.uint16).max:
        raise input_error(f"object ids are uint16: at most {np.iinfo(np.uint16).max - 1} objects, the scene has "
                          f"{len(scene.objects)}", *origin, key=key)


def camera(scene) -> dict:
    """The matrices the frame was rendered with (float64, column vectors: clip = clip_from_world @ world),
    reversed Z included, and the viewport (x, y, width, height, min depth, max depth)."""
    from .scene.model import REVERSE_Z

    out = scene.output
    clip_from_view = scene.camera.clip_from_view(out.width, out.height)
    if scene.render.reversed_z:
        clip_from_view = REVERSE_Z @ clip_from_view
    return {"clip_from_world": scene.clip_from_world(), "view_from_world": scene.view_from_world(),
            "clip_from_view": clip_from_view,
            "viewport": np.array([0.0, 0.0, out.width, out.height, 0.0, 1.0])}


def linear_depth(window: np.ndarray, scene) -> np.ndarray:
    """Window depth -> the distance in front of the camera along its viewing axis (-z in view space),
    float32; the background's clear value gives the far plane's distance. The viewport maps clip z / w to
    [0, 1] as is, so a window depth d solves d = (P[2,2] z + P[2,3]) / (P[3,2] z + P[3,3]) for
    P = clip_from_view: z = (P[2,3] - d P[3,3]) / (d P[3,2] - P[2,2]), in float64. The "screen" camera has
    no view space: its linear depth is the window depth."""
    d = window.astype(np.float64)
    if scene.camera.projection == "screen":
        return d.astype(np.float32)
    p = camera(scene)["clip_from_view"]
    return (-(p[2, 3] - d * p[3, 3]) / (d * p[3, 2] - p[2, 2])).astype(np.float32)


def assemble(scene, outputs: tuple[str, ...], color: np.ndarray, depth: np.ndarray | None,
             object_index: np.ndarray | None, normal: np.ndarray | None) -> dict:
    """The outputs' dict from sample 0 of each pixel's depth, winning object index and world_normal."""
    result: dict = {}
    if "color" in outputs:
        result["color"] = color
    if "object_id" in outputs:
        result["object_id"] = (np.asarray(object_index) + 1).astype(np.uint16)
        result["object_names"] = {i + 1: obj.name for i, obj in enumerate(scene.objects)}
    if "depth" in outputs:
        window = np.ascontiguousarray(depth, np.float32)
        result["depth"] = window
        result["linear_depth"] = linear_depth(window, scene)
    if "normal" in outputs:
        values = np.asarray(normal, np.float32)[..., :3]
        result["normal"] = np.where(np.isnan(values), np.float32(0.0), values)
    result.update(camera(scene))
    return result
