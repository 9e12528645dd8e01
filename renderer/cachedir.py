"""Where the project caches what it computed once: SPIR-V modules, driver calibrations.

Takes RENDERER_CACHE_DIR, else XDG_CACHE_HOME/renderer, else ~/.cache/renderer; hands on the folder (not
created here). No import beyond the standard library: the reference reads calibrations through it too.
"""

from __future__ import annotations

import os
from pathlib import Path


def cache_dir() -> Path:
    root = os.environ.get("RENDERER_CACHE_DIR")
    if root:
        return Path(root)
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "renderer"
