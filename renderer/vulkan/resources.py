"""GPU resources: host-visible buffers and render-target images, each destroyed exactly once.

lavapipe has one memory type that is device-local and host-visible at once, so
buffers are filled through a persistent mapping with no staging copy, and a
linear image (`Image(linear=True)`) can be rendered into and read by the host in
place, with no image-to-buffer copy. `Resources` owns everything it creates and
frees it in reverse order.
"""

from __future__ import annotations

import numpy as np

from .context import VulkanContext, vk

FORMATS = {
    "rgba8": (vk.VK_FORMAT_R8G8B8A8_UNORM, np.uint8),
    "rgba16f": (vk.VK_FORMAT_R16G16B16A16_SFLOAT, np.float16),
    "rgba32f": (vk.VK_FORMAT_R32G32B32A32_SFLOAT, np.float32),
}
DEPTH_FORMAT = vk.VK_FORMAT_D32_SFLOAT


class Buffer:
    def __init__(self, ctx: VulkanContext, size: int, usage: int):
        self.size = max(int(size), 4)
        device = ctx.device
        self.handle = vk.vkCreateBuffer(device, vk.VkBufferCreateInfo(
            size=self.size, usage=usage, sharingMode=vk.VK_SHARING_MODE_EXCLUSIVE), None)
        req = vk.vkGetBufferMemoryRequirements(device, self.handle)
        flags = vk.VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | vk.VK_MEMORY_PROPERTY_HOST_COHERENT_BIT
        self.memory = vk.vkAllocateMemory(device, vk.VkMemoryAllocateInfo(
            allocationSize=req.size, memoryTypeIndex=ctx.memory_type(req.memoryTypeBits, flags)), None)
        vk.vkBindBufferMemory(device, self.handle, self.memory, 0)
        self.mapped = vk.vkMapMemory(device, self.memory, 0, self.size, 0)

    def write(self, data: np.ndarray, offset: int = 0):
        raw = np.ascontiguousarray(data).view(np.uint8).ravel()
        np.frombuffer(self.mapped, dtype=np.uint8, count=raw.size, offset=offset)[:] = raw

    def read(self, dtype, count: int, out: np.ndarray | None = None) -> np.ndarray:
        """A copy of the first `count` values; into `out` (reused across frames: no page faults) if given."""
        view = np.frombuffer(self.mapped, dtype=dtype, count=count)
        if out is None:
            return view.copy()
        np.copyto(out.reshape(-1), view)
        return out

    def destroy(self, device):
        vk.vkUnmapMemory(device, self.memory)
        vk.vkDestroyBuffer(device, self.handle, None)
        vk.vkFreeMemory(device, self.memory, None)


def linear_target_supported(ctx: VulkanContext, fmt: int, width: int, height: int, pixel_bytes: int) -> bool:
    """Whether a width x height `fmt` image can be a color attachment in linear tiling (then the host
    reads it in place); otherwise the frame renders optimal-tiled and copies to a buffer."""
    props = vk.vkGetPhysicalDeviceFormatProperties(ctx.physical_device, fmt)
    if not props.linearTilingFeatures & vk.VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BIT:
        return False
    try:
        limits = vk.vkGetPhysicalDeviceImageFormatProperties(
            ctx.physical_device, fmt, vk.VK_IMAGE_TYPE_2D, vk.VK_IMAGE_TILING_LINEAR,
            vk.VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT, 0)
    except vk.VkErrorFormatNotSupported:
        return False
    return (width <= limits.maxExtent.width and height <= limits.maxExtent.height
            and width * height * pixel_bytes <= limits.maxResourceSize)


class Image:
    def __init__(self, ctx: VulkanContext, width: int, height: int, fmt: int, usage: int, samples: int,
                 aspect: int, linear: bool = False, levels: int = 1):
        device = ctx.device
        info = vk.VkImageCreateInfo(
            imageType=vk.VK_IMAGE_TYPE_2D, format=fmt, extent=vk.VkExtent3D(width, height, 1), mipLevels=levels,
            arrayLayers=1, samples=samples, tiling=vk.VK_IMAGE_TILING_LINEAR if linear else vk.VK_IMAGE_TILING_OPTIMAL,
            usage=usage, sharingMode=vk.VK_SHARING_MODE_EXCLUSIVE, initialLayout=vk.VK_IMAGE_LAYOUT_UNDEFINED)
        self.handle = vk.vkCreateImage(device, info, None)
        req = vk.vkGetImageMemoryRequirements(device, self.handle)
        flags = vk.VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | vk.VK_MEMORY_PROPERTY_HOST_COHERENT_BIT if linear else 0
        self.memory = vk.vkAllocateMemory(device, vk.VkMemoryAllocateInfo(
            allocationSize=req.size, memoryTypeIndex=ctx.memory_type(req.memoryTypeBits, flags)), None)
        vk.vkBindImageMemory(device, self.handle, self.memory, 0)
        self.mapped = None
        self._views = {}  # (dtype, width): the (H, W, 4) array over the mapping that read() copies from
        if linear:
            layout = vk.vkGetImageSubresourceLayout(device, self.handle, vk.VkImageSubresource(
                aspectMask=aspect, mipLevel=0, arrayLayer=0))
            self.row_pitch, self.offset = int(layout.rowPitch), int(layout.offset)
            self.mapped = vk.vkMapMemory(device, self.memory, 0, req.size, 0)
            self.height = height
        self.aspect = aspect
        self.range = vk.VkImageSubresourceRange(aspectMask=aspect, baseMipLevel=0, levelCount=levels,
                                                baseArrayLayer=0, layerCount=1)
        self.view = vk.vkCreateImageView(device, vk.VkImageViewCreateInfo(
            image=self.handle, viewType=vk.VK_IMAGE_VIEW_TYPE_2D, format=fmt, subresourceRange=self.range), None)

    def read(self, dtype, width: int, out: np.ndarray | None = None) -> np.ndarray:
        """A linear image's (H, W, 4) pixels copied out of the mapping (into `out` if given): the array
        handed back owns its memory, so it stays valid after this image is re-rendered or destroyed."""
        view = self._views.get((dtype, width))
        if view is None:  # made once per image: the mapping lives as long as the image
            itemsize = np.dtype(dtype).itemsize
            rows = np.frombuffer(self.mapped, dtype=np.uint8, count=self.row_pitch * self.height,
                                 offset=self.offset)
            view = rows.reshape(self.height, self.row_pitch)[:, :width * 4 * itemsize].view(dtype)
            view = self._views[(dtype, width)] = view.reshape(self.height, width, 4)
        if out is None:
            return view.copy()
        np.copyto(out, view)
        return out

    def destroy(self, device):
        self._views = {}
        if self.mapped is not None:
            vk.vkUnmapMemory(device, self.memory)
        vk.vkDestroyImageView(device, self.view, None)
        vk.vkDestroyImage(device, self.handle, None)
        vk.vkFreeMemory(device, self.memory, None)


def image_barrier(cb, image: Image, old, new, src_stage, dst_stage, src_access, dst_access):
    """Record one image memory barrier over the whole image: layout old -> new, in one queue family."""
    barrier = vk.VkImageMemoryBarrier(
        srcAccessMask=src_access, dstAccessMask=dst_access, oldLayout=old, newLayout=new,
        srcQueueFamilyIndex=vk.VK_QUEUE_FAMILY_IGNORED, dstQueueFamilyIndex=vk.VK_QUEUE_FAMILY_IGNORED,
        image=image.handle, subresourceRange=image.range)
    barriers = [barrier]
    vk.vkCmdPipelineBarrier(cb, src_stage, dst_stage, 0, 0, None, 0, None, 1, barriers)


class Resources:
    """Owner of a frame's buffers and images."""

    def __init__(self, ctx: VulkanContext):
        self.ctx = ctx
        self._owned: list = []

    def buffer(self, size: int, usage: int) -> Buffer:
        b = Buffer(self.ctx, size, usage)
        self._owned.append(b)
        return b

    def array_buffer(self, array: np.ndarray, usage: int) -> Buffer:
        b = self.buffer(array.nbytes, usage)
        b.write(array)
        return b

    def image(self, width, height, fmt, usage, samples=1, aspect=vk.VK_IMAGE_ASPECT_COLOR_BIT,
              linear: bool = False, levels: int = 1) -> Image:
        """`levels` mip levels, all in the view (and in image_barrier's range)."""
        img = Image(self.ctx, width, height, fmt, usage, samples, aspect, linear, levels)
        self._owned.append(img)
        return img

    def destroy(self):
        device = self.ctx.device
        while self._owned:
            self._owned.pop().destroy(device)
