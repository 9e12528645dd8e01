"""Texture images for the fragment stage: a frame's `Texture`s -> sampled images, samplers, descriptor sets.

Made only for frames whose variant samples a texture (ProgramKey.sampled: a diffuse_map, a specular_map, a
custom shader's samplers). Each distinct texture becomes one optimal-tiled RGBA8 image (R8G8B8A8_SRGB with
srgb = true) of one mip level, or with mipmaps = true of its whole box-filtered chain (Texture.levels, made
on the host), filled once from a staging buffer by a one-time command buffer, then kept in
SHADER_READ_ONLY_OPTIMAL; each textured object gets a descriptor set (set 1, binding k: the k-th texture its
program samples) with the textures' samplers. What the sampler settings mean for the values sampled:
docs/textures.md.
"""

from __future__ import annotations

import numpy as np

from ..scene.model import Texture
from .context import VulkanContext, vk
from .resources import Resources, image_barrier
from .waits import wait_for_fence

WRAPS = {"repeat": vk.VK_SAMPLER_ADDRESS_MODE_REPEAT, "clamp": vk.VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE,
         "mirror": vk.VK_SAMPLER_ADDRESS_MODE_MIRRORED_REPEAT}
FILTERS = {"nearest": vk.VK_FILTER_NEAREST, "linear": vk.VK_FILTER_LINEAR}
MIPMAP_MODES = {"nearest": vk.VK_SAMPLER_MIPMAP_MODE_NEAREST, "linear": vk.VK_SAMPLER_MIPMAP_MODE_LINEAR}


def texture_set_layout_binding(binding: int = 0):
    """Set 1, binding k: the k-th texture of ProgramKey.sampled (mesh.frag's diffuse_map is binding 0)."""
    return vk.VkDescriptorSetLayoutBinding(binding=binding,
                                           descriptorType=vk.VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER,
                                           descriptorCount=1, stageFlags=vk.VK_SHADER_STAGE_FRAGMENT_BIT)


class FrameTextures:
    """The sampled images and samplers of one frame's textures, and one descriptor set per textured object."""

    def __init__(self, ctx: VulkanContext, resources: Resources, set_layouts: list, textures: list[tuple]):
        """`textures`: per object, the textures its program samples in binding order (() for none), with
        `set_layouts`: per object, its set-1 layout (pipelines.texture_layouts), or None."""
        self.ctx = ctx
        self.samplers = []
        self.pool = None
        self._images = {}  # id(texture) -> Image
        self.sets: list = [None] * len(textures)
        device = ctx.device
        distinct = {id(t): t for sampled in textures for t in sampled}
        for key, texture in distinct.items():
            self._images[key] = self._upload(resources, texture)
        count = sum(bool(sampled) for sampled in textures)
        sizes = [vk.VkDescriptorPoolSize(type=vk.VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER,
                                         descriptorCount=sum(len(sampled) for sampled in textures))]
        self.pool = vk.vkCreateDescriptorPool(device, vk.VkDescriptorPoolCreateInfo(maxSets=count, pPoolSizes=sizes),
                                              None)
        samplers = {}
        for i, sampled in enumerate(textures):
            if not sampled:
                continue
            layouts = [set_layouts[i]]
            descriptor_set = vk.vkAllocateDescriptorSets(device, vk.VkDescriptorSetAllocateInfo(
                descriptorPool=self.pool, pSetLayouts=layouts))[0]
            writes = []
            for binding, texture in enumerate(sampled):
                if id(texture) not in samplers:
                    samplers[id(texture)] = self._sampler(texture)
                image_info = [vk.VkDescriptorImageInfo(sampler=samplers[id(texture)],
                                                       imageView=self._images[id(texture)].view,
                                                       imageLayout=vk.VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL)]
                writes.append(vk.VkWriteDescriptorSet(
                    dstSet=descriptor_set, dstBinding=binding, descriptorCount=1,
                    descriptorType=vk.VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, pImageInfo=image_info))
            vk.vkUpdateDescriptorSets(device, len(writes), writes, 0, None)
            self.sets[i] = descriptor_set

    def _sampler(self, texture: Texture):
        wrap = WRAPS[texture.wrap]
        filt = FILTERS[texture.filter]
        # One mip level and maxLod = VK_LOD_CLAMP_NONE: lavapipe then samples with no mip filter at all.
        # With mipmaps the filter names the mip mode too (linear: trilinear); no bias, no LOD clamp: the
        # LOD is the implicit one, on lavapipe's fast path for nearest (docs/textures.md).
        mode = MIPMAP_MODES[texture.filter] if texture.mipmaps else vk.VK_SAMPLER_MIPMAP_MODE_NEAREST
        info = vk.VkSamplerCreateInfo(magFilter=filt, minFilter=filt, mipmapMode=mode,
                                      addressModeU=wrap, addressModeV=wrap, addressModeW=wrap, mipLodBias=0.0,
                                      anisotropyEnable=vk.VK_FALSE, maxAnisotropy=1.0, compareEnable=vk.VK_FALSE,
                                      compareOp=vk.VK_COMPARE_OP_ALWAYS, minLod=0.0, maxLod=vk.VK_LOD_CLAMP_NONE,
                                      borderColor=vk.VK_BORDER_COLOR_FLOAT_TRANSPARENT_BLACK,
                                      unnormalizedCoordinates=vk.VK_FALSE)
        sampler = vk.vkCreateSampler(self.ctx.device, info, None)
        self.samplers.append(sampler)
        return sampler

    def _upload(self, resources: Resources, texture: Texture):
        """The texels into a new optimal-tiled image, through a staging buffer, waited for here."""
        ctx, device = self.ctx, self.ctx.device
        width, height = texture.size
        fmt = vk.VK_FORMAT_R8G8B8A8_SRGB if texture.srgb else vk.VK_FORMAT_R8G8B8A8_UNORM
        levels = texture.levels
        image = resources.image(width, height, fmt, vk.VK_IMAGE_USAGE_SAMPLED_BIT | vk.VK_IMAGE_USAGE_TRANSFER_DST_BIT,
                                levels=len(levels))
        # The levels one after another; each level's bytes start at a multiple of 4 (a texel is 4 bytes),
        # the offset alignment vkCmdCopyBufferToImage needs for RGBA8.
        staging = resources.array_buffer(np.concatenate([level.reshape(-1) for level in levels]),
                                         vk.VK_BUFFER_USAGE_TRANSFER_SRC_BIT)
        cb = vk.vkAllocateCommandBuffers(device, vk.VkCommandBufferAllocateInfo(
            commandPool=ctx.command_pool, level=vk.VK_COMMAND_BUFFER_LEVEL_PRIMARY, commandBufferCount=1))[0]
        fence = vk.vkCreateFence(device, vk.VkFenceCreateInfo(), None)
        try:
            vk.vkBeginCommandBuffer(cb, vk.VkCommandBufferBeginInfo(
                flags=vk.VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT))
            # Image memory barrier: UNDEFINED -> TRANSFER_DST_OPTIMAL before the copy writes it.
            image_barrier(cb, image, vk.VK_IMAGE_LAYOUT_UNDEFINED, vk.VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                          vk.VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, vk.VK_PIPELINE_STAGE_TRANSFER_BIT, 0,
                          vk.VK_ACCESS_TRANSFER_WRITE_BIT)
            regions, offset = [], 0
            for mip, level in enumerate(levels):
                regions.append(vk.VkBufferImageCopy(
                    bufferOffset=offset, bufferRowLength=0, bufferImageHeight=0,
                    imageSubresource=vk.VkImageSubresourceLayers(aspectMask=vk.VK_IMAGE_ASPECT_COLOR_BIT,
                                                                 mipLevel=mip, baseArrayLayer=0, layerCount=1),
                    imageOffset=vk.VkOffset3D(0, 0, 0), imageExtent=vk.VkExtent3D(level.shape[1], level.shape[0], 1)))
                offset += level.nbytes
            vk.vkCmdCopyBufferToImage(cb, staging.handle, image.handle, vk.VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                                      len(regions), regions)
            # Image memory barrier: TRANSFER_DST_OPTIMAL -> SHADER_READ_ONLY_OPTIMAL; every later fragment
            # shader read (the frames' submits come after this wait) sees the copy's writes.
            image_barrier(cb, image, vk.VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                          vk.VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, vk.VK_PIPELINE_STAGE_TRANSFER_BIT,
                          vk.VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT, vk.VK_ACCESS_TRANSFER_WRITE_BIT,
                          vk.VK_ACCESS_SHADER_READ_BIT)
            vk.vkEndCommandBuffer(cb)
            buffers = [cb]
            submit = vk.VkSubmitInfo(pCommandBuffers=buffers)
            vk.vkQueueSubmit(ctx.queue, 1, [submit], fence)
            wait_for_fence(ctx, fence, "the texture upload")
        finally:
            vk.vkDestroyFence(device, fence, None)
            vk.vkFreeCommandBuffers(device, ctx.command_pool, 1, [cb])
        return image

    def destroy(self):
        device = self.ctx.device
        if self.pool is not None:
            vk.vkDestroyDescriptorPool(device, self.pool, None)
            self.pool = None
        for sampler in self.samplers:
            vk.vkDestroySampler(device, sampler, None)
        self.samplers = []
