"""Parity: the same scene through the reference and the Vulkan backend, compared.

`compare_backends(scene)` renders the scene twice on each side: as written (color) and as a coverage
probe, a copy in which every object is unlit in a color that encodes its index, on a transparent
background, in rgba8. The probe's alpha counts the covered samples of each pixel (k/S after the
resolve) and its red/green encode which object won, so comparing probe images compares coverage and
visibility exactly, independent of shading and of objects that happen to match the background color.
The color figures come from the project's one image comparison (renderer.imagediff). Lives beside
compare, above both executors: the reference package does not import the Vulkan one. Imports the Vulkan
backend lazily: only callers of compare_backends need it.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from reference import render, rules

from .scene.meshes import Mesh
from .scene.model import Material, Scene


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


def compare_images(ref: np.ndarray, vk: np.ndarray) -> dict:
    """Level figures of two renders (uint8 or float arrays), from renderer.imagediff: a pixel's difference
    is its largest channel difference in levels, alpha included (a NaN on one side counts as infinite)."""
    from .imagediff import DiffOptions, image_from_array
    from .imagediff import compare_images as diff  # noqa: PLC0415

    # Stored values, colour under alpha 0 included: the two executors must agree on every sample.
    result = diff(image_from_array(ref, "reference"), image_from_array(vk, "vulkan"), DiffOptions(alpha="straight"))
    per_pixel = result.diff
    return {
        "max_level_difference": float(result.max_abs),
        "fraction_exact": float(np.mean(per_pixel == 0)),
        "pixels_differing": int(np.count_nonzero(per_pixel > 0)),
        "pixels_over_one_level": int(np.count_nonzero(per_pixel > 1)),
    }


def compare_backends(scene: Scene, renderer=None, precision: str = "fp32", generation=None,
                     linear_path: bool = False) -> dict:
    """Reference vs Vulkan: coverage mismatches (probe pixels that differ), max level difference,
    fraction of exactly equal pixels, and the images themselves under "images". The reference follows
    the rules of the device's generation, or `generation` (a rules.RuleSet) when given. `linear_path`:
    both frames drawn with the color attachment alone (VulkanRenderer.render), as lavapipe's rules are
    measured."""
    own = renderer is None
    if own:
        from renderer.vulkan import VulkanRenderer  # noqa: PLC0415 - only parity needs the GPU side

        renderer = VulkanRenderer()
    try:
        vk = renderer.render(scene, linear_path=linear_path).image
        probe = coverage_probe(scene)
        vk_probe = renderer.render(probe, linear_path=linear_path).image
        if generation is None:
            generation = rules.for_renderer(renderer)  # the reference follows the device's generation
    finally:
        if own:
            renderer.close()
    with rules.using(generation, linear_path=linear_path):
        ref = render(scene, precision)
        ref_probe = render(probe, precision)
    probe_diff = np.any(ref_probe != vk_probe, axis=-1)
    result = compare_images(ref, vk)
    result.update({
        "coverage_mismatches": int(np.count_nonzero(probe_diff)),
        "coverage_mismatch_pixels": np.argwhere(probe_diff)[:20].tolist(),
        "pixels": int(ref.shape[0] * ref.shape[1]),
        "rules": generation.name,
        "images": {"reference": ref, "vulkan": vk, "reference_probe": ref_probe, "vulkan_probe": vk_probe},
    })
    return result
