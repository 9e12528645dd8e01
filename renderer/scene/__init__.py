"""The neutral scene model, shared by the Vulkan backend and the numpy reference."""

from .load import load_scene, parse_scene
from .model import Scene

__all__ = ["Scene", "load_scene", "parse_scene"]
