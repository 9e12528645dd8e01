"""The Vulkan backend on Mesa lavapipe: the only package that imports the `vulkan` binding."""

from .backend import Frame, RenderResult, VulkanRenderer

__all__ = ["Frame", "RenderResult", "VulkanRenderer"]
