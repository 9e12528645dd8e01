"""The reference peer: the numpy reference pipeline, `reference.render(prepared)`, timed beside the others.

Takes a parsed `Scene`, prepared once (renderer/scene/prepared.py: geometry, keys, uniform blocks) as our
Vulkan frame is, so a frame times what the reference does per frame - every pipeline stage - and not the
scene model's geometry preparation, which no peer repeats per frame; hands on its RGBA8 image (the
harness times it on the main cases only). Unavailable when `import reference` has no render().
"""

from __future__ import annotations

import numpy as np

from .base import Unavailable, import_peer


class ReferencePeer:
    """The numpy reference pipeline, `reference.render(scene)`, if it exists yet."""
    name = "reference"

    def open(self) -> dict:
        reference = import_peer("reference", "import reference failed")
        if not callable(getattr(reference, "render", None)):
            raise Unavailable("reference has no render(scene) yet")
        self.module = reference
        return {"version": getattr(reference, "__version__", "checkout"), "device": "numpy " + np.__version__}

    def prepare(self, scene):
        return _ReferenceFrame(self.module, scene)

    def close(self):
        pass


class _ReferenceFrame:

    def __init__(self, module, scene):
        from ..scene.prepared import as_prepared

        self.module, self.prepared = module, as_prepared(scene)

    def render(self) -> np.ndarray:
        return np.asarray(self.module.render(self.prepared))

    def close(self):
        pass

