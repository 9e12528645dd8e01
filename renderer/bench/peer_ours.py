"""The ours peer: this project's VulkanRenderer on lavapipe, one recorded frame resubmitted per render().

Takes a parsed `Scene`, recorded twice: the timed frames have no timestamp queries (they cost lavapipe
~5% of a 100k frame: measured 1.05x, median of 20 alternating repetitions), and `device_time()` submits a
second recording with timestamps, untimed, for the device time; hands on RGBA8 images, reused from frame
to frame (callers that keep one copy it), for the harness (renderer/bench/harness.py), which compares
every other peer's image with these.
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
        from ..scene.prepared import as_prepared

        prepared = as_prepared(scene)
        return _OursFrame(self.renderer.prepare(prepared), self.renderer.prepare(prepared, timestamps=True))

    def close(self):
        self.renderer.close()


class _OursFrame:
    def __init__(self, frame, timestamped):
        self.frame, self.timestamped = frame, timestamped
        self._out = None  # one image array reused by every frame: no per-frame allocation

    def render(self) -> np.ndarray:
        result = self.frame.submit(out=self._out)
        self._out = result.image
        return result.image  # overwritten by the next frame: callers that keep an image copy it

    def update(self, scene):
        """Another view of the same scene (a turntable's): the uniforms rewritten, or the frame recorded
        again when the scene needs more (another cull decision, an object leaving the view)."""
        if not self.frame.update(scene):
            renderer = self.frame.renderer
            self.frame.destroy()
            self.frame = renderer.prepare(scene)
        if not self.timestamped.update(scene):
            renderer = self.timestamped.renderer
            self.timestamped.destroy()
            self.timestamped = renderer.prepare(scene, timestamps=True)

    def device_time(self) -> float:
        """ms of lavapipe's own time for one frame (timestamps around the recorded commands)."""
        result = self.timestamped.submit(out=self._out)
        self._out = result.image
        return result.stats["device_ms"]

    def close(self):
        self.frame.destroy()
        self.timestamped.destroy()

