"""The checks and arithmetic both timing loops share (renderer/bench/harness.py, renderer/bench/sequences.py).

Takes images and per-repetition times; hands on whether a peer's image agrees with ours (through the project's
image comparison, renderer.imagediff), the paired ours/theirs ratios, the frames per repetition and the peers'
order in each repetition.
"""

from __future__ import annotations

import statistics

import numpy as np

from .base import TOLERANCE


def check_images(ours: np.ndarray, theirs: np.ndarray, tolerance: int = TOLERANCE) -> dict:
    """Max 8-bit level difference over all channels (renderer.imagediff); `agrees` only within `tolerance`
    everywhere, `bad_pixels` those beyond it."""
    from ..imagediff import DiffOptions, compare_images, image_from_array

    ours, theirs = np.asarray(ours), np.asarray(theirs)
    if ours.shape != theirs.shape:
        return {"agrees": False, "max_diff": None, "bad_pixels": None,
                "reason": f"shape {theirs.shape} != ours {ours.shape}"}
    # Stored samples as they are (alpha "straight"): peers must agree on every channel, alpha included.
    diff = compare_images(image_from_array(ours), image_from_array(theirs),
                          DiffOptions(threshold=tolerance, alpha="straight"))
    max_diff, bad = round(diff.max_abs), diff.bad_pixels
    result = {"agrees": max_diff <= tolerance, "max_diff": max_diff, "bad_pixels": bad}
    if bad:
        result["reason"] = f"{bad} pixel(s) differ by more than {tolerance} levels (max {max_diff})"
    return result


def ratios(ours: list[float], theirs: list[float]) -> dict:
    """ours/theirs pairwise per repetition (same moment, same machine load), and their median.

    Below 1 we are faster. `ratio_of_medians` is given too; the two differ when the load drifted.
    """
    per_rep = [a / b for a, b in zip(ours, theirs, strict=False) if b > 0]
    if not per_rep:
        return {"per_rep": [], "median": None, "ratio_of_medians": None}
    return {"per_rep": [round(r, 4) for r in per_rep], "median": statistics.median(per_rep),
            "ratio_of_medians": statistics.median(ours) / statistics.median(theirs)}


def frames_for(estimate_ms: float, budget_ms: float, limit: int = 20) -> int:
    """Frames per repetition per peer: enough to fill `budget_ms`, at least 1."""
    if estimate_ms <= 0:
        return limit
    return max(1, min(limit, int(budget_ms / estimate_ms)))


def rotation(names: list[str], rep: int) -> list[str]:
    """The order of repetition `rep`: rotated by one each time, so nobody always runs first (or last)."""
    if not names:
        return []
    k = rep % len(names)
    return names[k:] + names[:k]
