"""The ours peer: this project's VulkanRenderer on lavapipe, one recorded frame resubmitted per render().

Takes a parsed `Scene` (VulkanRenderer.prepare with timestamps, so each frame reports its device time);
hands on RGBA8 images, reused from frame to frame (callers that keep one copy it), for the harness
(renderer/bench/harness.py), which compares every other peer's image with these.
"""

from __future__ import annotations

import numpy as np


class OursPeer:
    """This project: VulkanRenderer on lavapipe, one recorded frame resubmitted."""
    name = "ours"

    def open(self) -> dict:
        from ..vulkan import VulkanRenderer

        self.renderer = VulkanRenderer()
        info = self.renderer.ctx.device_info()
        return {"device": info["device"], "driver_info": info["driver_info"], "api": info["api_version"],
                "binding": info["binding_version"], "setup_ms": self.renderer.setup_ms, "driver": info["driver"],
                "driver_icd": info["driver_icd"]}

    def prepare(self, scene):
        return _OursFrame(self.renderer.prepare(scene, timestamps=True))

    def close(self):
        self.renderer.close()


class _OursFrame:
    def __init__(self, frame):
        self.frame = frame
        self.device_ms = None
        self._out = None  # one image array reused by every frame: no per-frame allocation

    def render(self) -> np.ndarray:
        result = self.frame.submit(out=self._out)
        self._out = result.image
        self.device_ms = result.stats.get("device_ms")
        return result.image  # overwritten by the next frame: callers that keep an image copy it

    def close(self):
        self.frame.destroy()

