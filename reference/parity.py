"""Parity: the same scene through the reference and the Vulkan backend, compared.

`compare_backends(scene)` renders the scene twice on each side: as written (color) and as a coverage
probe, a copy in which every object is unlit in a color that encodes its index, on a transparent
background, in rgba8. The probe's alpha counts the covered samples of each pixel (k/S after the
resolve) and its red/green encode which object won, so comparing probe images compares coverage and
visibility exactly, independent of shading and of objects that happen to match the background color.
Imports the Vulkan backend lazily: only callers of compare_backends need it.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from renderer.scene.meshes import Mesh
from renderer.scene.model import Material, Scene

from . import render, rules


def coverage_probe(scene: Scene) -> Scene:
    """Same geometry, depth and cull; unlit objects colored by index; rgba8 on (0, 0, 0, 0)."""
    objects = []
    for i, obj in enumerate(scene.objects):
        m = obj.mesh
        mesh = Mesh(m.positions, None, None, m.indices, m.topology)
        ident = i + 1
        color = ((ident % 256) / 255.0, (ident // 256 % 256) / 255.0, 0.0)
        material = Material(f"probe{i}", diffuse=color)
        # A custom vertex shader still places the geometry; a custom fragment shader gives way to unlit.
        shader = replace(obj.shader, fragment=None) if obj.shader and obj.shader.vertex else None
        objects.append(replace(obj, mesh=mesh, material=material, shading="unlit", shader=shader))
    out = replace(scene.output, background=(0.0, 0.0, 0.0, 0.0), format="rgba8")
    return replace(scene, objects=tuple(objects), output=out)


def _levels(a: np.ndarray, fmt: str) -> np.ndarray:
    a = a.astype(np.float64)
    return a if fmt == "rgba8" else a * 255.0


def compare_images(ref: np.ndarray, vk: np.ndarray, fmt: str) -> dict:
    diff = np.abs(_levels(ref, fmt) - _levels(vk, fmt))
    diff = np.where(np.isnan(diff), np.inf, diff)
    per_pixel = diff.max(axis=-1)
    return {
        "max_level_difference": float(per_pixel.max()) if per_pixel.size else 0.0,
        "fraction_exact": float(np.mean(np.all(ref == vk, axis=-1))) if per_pixel.size else 1.0,
        "pixels_differing": int(np.count_nonzero(per_pixel > 0)),
        "pixels_over_one_level": int(np.count_nonzero(per_pixel > 1)),
    }


def compare_backends(scene: Scene, renderer=None, precision: str = "fp32", generation=None) -> dict:
    """Reference vs Vulkan: coverage mismatches (probe pixels that differ), max level difference,
    fraction of exactly equal pixels, and the images themselves under "images". The reference follows
    the rules of the device's generation, or `generation` (a rules.RuleSet) when given."""
    own = renderer is None
    if own:
        from renderer.vulkan import VulkanRenderer  # noqa: PLC0415 - only parity needs the GPU side

        renderer = VulkanRenderer()
    try:
        vk = renderer.render(scene).image
        probe = coverage_probe(scene)
        vk_probe = renderer.render(probe).image
        if generation is None:
            generation = rules.for_renderer(renderer)  # the reference follows the device's generation
    finally:
        if own:
            renderer.close()
    with rules.using(generation):
        ref = render(scene, precision)
        ref_probe = render(probe, precision)
    probe_diff = np.any(ref_probe != vk_probe, axis=-1)
    result = compare_images(ref, vk, scene.output.format)
    result.update({
        "coverage_mismatches": int(np.count_nonzero(probe_diff)),
        "coverage_mismatch_pixels": np.argwhere(probe_diff)[:20].tolist(),
        "pixels": int(ref.shape[0] * ref.shape[1]),
        "rules": generation.name,
        "images": {"reference": ref, "vulkan": vk, "reference_probe": ref_probe, "vulkan_probe": vk_probe},
    })
    return result
