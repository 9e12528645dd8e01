"""Pipelines: a `PipelineKey` and the frame's target formats -> a VkPipeline, built once and counted.

One descriptor-set layout serves every program as set 0 (binding 0: frame block, binding 1:
object block with a dynamic offset); a program that samples k textures adds set 1 with bindings
0 .. k - 1 (texture_layouts, one per k). SPIR-V comes from `spirv.ShaderCompiler` by
the key's `ProgramKey`; light count and specular on/off go in as specialization
constants. `PipelineCache.built` counts pipelines actually created.

The cache is bounded (least recently used first out, MAX_PIPELINES) so that a long
process rendering many variants (`-D` values, scenes) keeps a steady memory. A
pipeline a live frame still records with is counted in use (`get` .. `release`)
and never evicted; shader modules are bounded the same way (a pipeline does not need
its modules after creation, so they can go at any time).
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

from .. import interfaces, layouts
from ..scene.variant import FrameKey, PipelineKey
from .context import VulkanContext, vk
from .resources import DEPTH_FORMAT, FORMATS
from .spirv import ShaderCompiler
from .textures import texture_set_layout_binding

TOPOLOGIES = {
    "triangle_list": vk.VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST,
    # Strips and fans are drawn as their triangle lists (backend.drawn_indices).
    "triangle_strip": vk.VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST,
    "triangle_fan": vk.VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST,
    "line_list": vk.VK_PRIMITIVE_TOPOLOGY_LINE_LIST,
    "line_strip": vk.VK_PRIMITIVE_TOPOLOGY_LINE_STRIP,
    "point_list": vk.VK_PRIMITIVE_TOPOLOGY_POINT_LIST,
}
# Capture attachments after the color (renderer/interfaces.py CAPTURES): primitive ids, then the varyings, raw.
CAPTURE_FORMATS = [getattr(vk, "VK_FORMAT_" + c.vk_format) for c in interfaces.CAPTURES]  # varyings as float bits
CULL = {"none": vk.VK_CULL_MODE_NONE, "back": vk.VK_CULL_MODE_BACK_BIT, "front": vk.VK_CULL_MODE_FRONT_BIT}


MAX_PIPELINES = 64  # each holds lavapipe's compiled code (~0.1-1 MiB); a frame's own pipelines may exceed it
MAX_MODULES = 64


def attributes_of(key: PipelineKey) -> tuple[interfaces.Attribute, ...]:
    """The vertex attributes the program reads, in binding order (one tightly packed buffer each)."""
    return interfaces.attributes_of(key.program.vertex_normals, key.program.vertex_colors, key.program.texcoords)


def _uniform_bindings() -> list:
    """The frame block and the object block (renderer/layouts.py; dynamic offset: one per draw)."""
    stages = vk.VK_SHADER_STAGE_VERTEX_BIT | vk.VK_SHADER_STAGE_FRAGMENT_BIT
    return [
        vk.VkDescriptorSetLayoutBinding(binding=layouts.FRAME_BLOCK.binding,
                                        descriptorType=vk.VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER,
                                        descriptorCount=1, stageFlags=stages),
        vk.VkDescriptorSetLayoutBinding(binding=layouts.OBJECT_BLOCK.binding,
                                        descriptorType=vk.VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER_DYNAMIC,
                                        descriptorCount=1, stageFlags=stages),
    ]


ALL_CHANNELS = (vk.VK_COLOR_COMPONENT_R_BIT | vk.VK_COLOR_COMPONENT_G_BIT | vk.VK_COLOR_COMPONENT_B_BIT
                | vk.VK_COLOR_COMPONENT_A_BIT)
# The blend stage's factors (reference/blend.py): (rgb source, rgb destination, alpha source, alpha destination).
BLEND_FACTORS = {
    "alpha": (vk.VK_BLEND_FACTOR_SRC_ALPHA, vk.VK_BLEND_FACTOR_ONE_MINUS_SRC_ALPHA,
              vk.VK_BLEND_FACTOR_ONE, vk.VK_BLEND_FACTOR_ONE_MINUS_SRC_ALPHA),
    "add": (vk.VK_BLEND_FACTOR_SRC_ALPHA, vk.VK_BLEND_FACTOR_ONE, vk.VK_BLEND_FACTOR_ZERO, vk.VK_BLEND_FACTOR_ONE),
}


def blend_state(mode: str):
    """The color attachment's blend state of a transparent object: `mode` of BLEND_FACTORS, op ADD."""
    rgb_src, rgb_dst, alpha_src, alpha_dst = BLEND_FACTORS[mode]
    return vk.VkPipelineColorBlendAttachmentState(
        blendEnable=vk.VK_TRUE, srcColorBlendFactor=rgb_src, dstColorBlendFactor=rgb_dst,
        colorBlendOp=vk.VK_BLEND_OP_ADD, srcAlphaBlendFactor=alpha_src, dstAlphaBlendFactor=alpha_dst,
        alphaBlendOp=vk.VK_BLEND_OP_ADD, colorWriteMask=ALL_CHANNELS)


class PipelineCache:
    def __init__(self, ctx: VulkanContext, compiler: ShaderCompiler):
        self.ctx = ctx
        self.compiler = compiler
        self.built = 0
        self.evicted = 0
        self._pipelines: OrderedDict[tuple, object] = OrderedDict()  # least recently used first
        self._in_use: dict[tuple, int] = {}  # key -> frames holding the pipeline
        self._key_of: dict = {}  # pipeline handle -> key
        self._modules: OrderedDict = OrderedDict()
        device = ctx.device
        bindings = _uniform_bindings()
        self.set_layout = vk.vkCreateDescriptorSetLayout(
            device, vk.VkDescriptorSetLayoutCreateInfo(pBindings=bindings), None)
        set_layouts = [self.set_layout]
        self.layout = vk.vkCreatePipelineLayout(
            device, vk.VkPipelineLayoutCreateInfo(pSetLayouts=set_layouts), None)
        self._capture_layouts = None
        self._object_index_layout = None
        self._texture_layouts = {}  # texture count -> texture_layouts()

    def object_index_layout(self):
        """The pipeline layout of frames writing the object_id output: + the object index (a push constant)."""
        if self._object_index_layout is None:
            set_layouts = [self.set_layout]
            ranges = [vk.VkPushConstantRange(stageFlags=vk.VK_SHADER_STAGE_FRAGMENT_BIT, offset=0, size=4)]
            self._object_index_layout = vk.vkCreatePipelineLayout(self.ctx.device, vk.VkPipelineLayoutCreateInfo(
                pSetLayouts=set_layouts, pPushConstantRanges=ranges), None)
        return self._object_index_layout

    def texture_layouts(self, count: int = 1):
        """(set-1 layout, pipeline layout, capture pipeline layout) of programs that sample `count` textures:
        set 0 as for every program, set 1 the textures at bindings 0 .. count - 1 (renderer/vulkan/textures.py).
        Made on first use."""
        if count not in self._texture_layouts:
            device = self.ctx.device
            bindings = [texture_set_layout_binding(binding) for binding in range(count)]
            texture_set = vk.vkCreateDescriptorSetLayout(
                device, vk.VkDescriptorSetLayoutCreateInfo(pBindings=bindings), None)
            set_layouts = [self.set_layout, texture_set]
            # The object index push constant (capture frames, the object_id output) is in both layouts.
            ranges = [vk.VkPushConstantRange(stageFlags=vk.VK_SHADER_STAGE_FRAGMENT_BIT, offset=0, size=4)]
            layout = vk.vkCreatePipelineLayout(device, vk.VkPipelineLayoutCreateInfo(
                pSetLayouts=set_layouts, pPushConstantRanges=ranges), None)
            capture_sets = [self.capture_layouts()[0], texture_set]
            capture = vk.vkCreatePipelineLayout(device, vk.VkPipelineLayoutCreateInfo(
                pSetLayouts=capture_sets, pPushConstantRanges=ranges), None)
            self._texture_layouts[count] = (texture_set, layout, capture)
        return self._texture_layouts[count]

    def layout_of(self, key: PipelineKey):
        """The pipeline layout a program's pipeline is built with and its descriptor sets are bound with."""
        program = key.program
        if program.sampled:
            return self.texture_layouts(len(program.sampled))[2 if program.capture else 1]
        if program.capture:
            return self.capture_layouts()[1]
        return self.object_index_layout() if "object_id" in program.outputs else self.layout

    def capture_layouts(self):
        """(set layout, pipeline layout) of capture pipelines: + the vertex record buffer, + the object index."""
        if self._capture_layouts is None:
            device = self.ctx.device
            bindings = _uniform_bindings() + [
                vk.VkDescriptorSetLayoutBinding(binding=interfaces.VERTEX_CAPTURE_BINDING,
                                                descriptorType=vk.VK_DESCRIPTOR_TYPE_STORAGE_BUFFER_DYNAMIC,
                                                descriptorCount=1, stageFlags=vk.VK_SHADER_STAGE_VERTEX_BIT),
            ]
            set_layout = vk.vkCreateDescriptorSetLayout(
                device, vk.VkDescriptorSetLayoutCreateInfo(pBindings=bindings), None)
            set_layouts = [set_layout]
            ranges = [vk.VkPushConstantRange(stageFlags=vk.VK_SHADER_STAGE_FRAGMENT_BIT, offset=0, size=4)]
            layout = vk.vkCreatePipelineLayout(device, vk.VkPipelineLayoutCreateInfo(
                pSetLayouts=set_layouts, pPushConstantRanges=ranges), None)
            self._capture_layouts = (set_layout, layout)
        return self._capture_layouts

    def _module(self, code: bytes):
        if code not in self._modules:
            info = vk.VkShaderModuleCreateInfo(codeSize=len(code), pCode=code)
            self._modules[code] = vk.vkCreateShaderModule(self.ctx.device, info, None)
            while len(self._modules) > MAX_MODULES:
                _, module = self._modules.popitem(last=False)
                vk.vkDestroyShaderModule(self.ctx.device, module, None)
        self._modules.move_to_end(code)
        return self._modules[code]

    def get(self, key: PipelineKey, frame: FrameKey):
        # The SPIR-V is part of the key: an edited shader file (renderer watch) makes a new pipeline.
        spirv = self.compiler.program(key.program)
        full = (key, frame.color_format, frame.samples, frame.depth_test, frame.reversed_z, frame.guard_depth,
                spirv["vert"], spirv["frag"])
        if full not in self._pipelines:
            pipeline = self._build(key, frame, spirv)
            self._pipelines[full] = pipeline
            self._key_of[pipeline] = full
            self.built += 1
        self._pipelines.move_to_end(full)
        self._in_use[full] = self._in_use.get(full, 0) + 1
        self._evict()
        return self._pipelines[full]

    def release(self, pipelines):
        """A frame no longer records with these pipelines (each handle as often as `get` returned it)."""
        for pipeline in pipelines:
            full = self._key_of.get(pipeline)
            if full is not None and self._in_use.get(full, 0) > 0:
                self._in_use[full] -= 1
        self._evict()

    def __len__(self) -> int:
        return len(self._pipelines)

    def _evict(self):
        excess = len(self._pipelines) - MAX_PIPELINES
        if excess <= 0:
            return
        idle = [k for k in self._pipelines if not self._in_use.get(k)][:excess]  # oldest first
        for full in idle:
            pipeline = self._pipelines.pop(full)
            self._in_use.pop(full, None)
            del self._key_of[pipeline]
            vk.vkDestroyPipeline(self.ctx.device, pipeline, None)
            self.evicted += 1

    def _build(self, key: PipelineKey, frame: FrameKey, spirv: dict[str, bytes]):
        vert, frag = self._module(spirv["vert"]), self._module(spirv["frag"])
        spec_values = np.array([key.light_count, 1 if key.has_specular else 0], dtype=np.int32)
        spec_data = vk.ffi.from_buffer(spec_values)
        entries = [vk.VkSpecializationMapEntry(constantID=0, offset=0, size=4),
                   vk.VkSpecializationMapEntry(constantID=1, offset=4, size=4)]
        spec = vk.VkSpecializationInfo(pMapEntries=entries, dataSize=spec_values.nbytes, pData=spec_data)
        # Stage structs held in names: the binding does not keep list members' strings alive.
        vert_stage = vk.VkPipelineShaderStageCreateInfo(stage=vk.VK_SHADER_STAGE_VERTEX_BIT, module=vert,
                                                        pName="main", pSpecializationInfo=spec)
        frag_stage = vk.VkPipelineShaderStageCreateInfo(stage=vk.VK_SHADER_STAGE_FRAGMENT_BIT, module=frag,
                                                        pName="main", pSpecializationInfo=spec)
        stages = [vert_stage, frag_stage]
        inputs = attributes_of(key)
        bindings = [vk.VkVertexInputBindingDescription(binding=i, stride=a.stride,
                                                       inputRate=vk.VK_VERTEX_INPUT_RATE_VERTEX)
                    for i, a in enumerate(inputs)]
        attributes = [vk.VkVertexInputAttributeDescription(location=a.location, binding=i,
                                                           format=getattr(vk, "VK_FORMAT_" + a.vk_format), offset=0)
                      for i, a in enumerate(inputs)]
        vertex_input = vk.VkPipelineVertexInputStateCreateInfo(pVertexBindingDescriptions=bindings,
                                                               pVertexAttributeDescriptions=attributes)
        # The fixed-function state of each stage (renderer/stages.py), in the pipeline's order.
        # assembly: the topology, no primitive restart (reference/assembly.py).
        assembly = vk.VkPipelineInputAssemblyStateCreateInfo(topology=TOPOLOGIES[key.topology],
                                                             primitiveRestartEnable=vk.VK_FALSE)
        # clip and viewport: one viewport and scissor, set when recording (Frame._record_draws).
        viewport = vk.VkPipelineViewportStateCreateInfo(viewportCount=1, scissorCount=1)
        # rasterize, with culling: counter-clockwise is front (reference/rasterize.py).
        raster = vk.VkPipelineRasterizationStateCreateInfo(
            polygonMode=vk.VK_POLYGON_MODE_FILL, cullMode=CULL[key.cull],
            frontFace=vk.VK_FRONT_FACE_COUNTER_CLOCKWISE, lineWidth=1.0)
        multisample = vk.VkPipelineMultisampleStateCreateInfo(rasterizationSamples=frame.samples)
        # depth, the per-sample test (reference/depth.py); no depth state without a depth attachment.
        # A transparent object tests depth but does not write it (docs/transparency.md). The guard
        # attachment of a frame without depth test (FrameKey.guard_depth) is there, not tested, not written.
        if frame.depth_test:
            depth = vk.VkPipelineDepthStencilStateCreateInfo(
                depthTestEnable=vk.VK_TRUE, depthWriteEnable=vk.VK_FALSE if key.blend else vk.VK_TRUE,
                depthCompareOp=vk.VK_COMPARE_OP_GREATER if frame.reversed_z else vk.VK_COMPARE_OP_LESS)
        elif frame.guard_depth:
            depth = vk.VkPipelineDepthStencilStateCreateInfo(depthTestEnable=vk.VK_FALSE, depthWriteEnable=vk.VK_FALSE,
                                                             depthCompareOp=vk.VK_COMPARE_OP_ALWAYS)
        else:
            depth = None
        # The color write: an opaque object writes the winner's color; a transparent one's blend stage
        # (reference/blend.py) meets the stored color. Then resolve and output: the attachments.
        blend_attachment = vk.VkPipelineColorBlendAttachmentState(blendEnable=vk.VK_FALSE,
                                                                  colorWriteMask=ALL_CHANNELS)
        color_formats = [FORMATS[frame.color_format][0]] + (CAPTURE_FORMATS if key.program.capture else []) + [
            getattr(vk, "VK_FORMAT_" + interfaces.OUTPUT_CAPTURES[name].vk_format) for name in key.program.outputs]
        blend_attachments = [blend_attachment] * len(color_formats)
        if key.blend:  # blend: the color attachment only; the capture and output attachments take the value
            blend_attachments[0] = blend_state(key.blend)
        blend = vk.VkPipelineColorBlendStateCreateInfo(pAttachments=blend_attachments)
        dynamic_states = [vk.VK_DYNAMIC_STATE_VIEWPORT, vk.VK_DYNAMIC_STATE_SCISSOR]
        dynamic = vk.VkPipelineDynamicStateCreateInfo(pDynamicStates=dynamic_states)
        rendering = vk.VkPipelineRenderingCreateInfo(
            pColorAttachmentFormats=color_formats,
            depthAttachmentFormat=DEPTH_FORMAT if depth is not None else vk.VK_FORMAT_UNDEFINED)
        info = vk.VkGraphicsPipelineCreateInfo(
            pNext=rendering, pStages=stages, pVertexInputState=vertex_input, pInputAssemblyState=assembly,
            pViewportState=viewport, pRasterizationState=raster, pMultisampleState=multisample,
            pDepthStencilState=depth, pColorBlendState=blend,
            pDynamicState=dynamic, layout=self.layout_of(key),
            renderPass=None, subpass=0)
        pipelines = [info]
        return vk.vkCreateGraphicsPipelines(self.ctx.device, None, 1, pipelines, None)[0]

    def destroy(self):
        device = self.ctx.device
        for pipeline in self._pipelines.values():
            vk.vkDestroyPipeline(device, pipeline, None)
        self._pipelines.clear()
        self._in_use.clear()
        self._key_of.clear()
        for module in self._modules.values():
            vk.vkDestroyShaderModule(device, module, None)
        self._modules.clear()
        vk.vkDestroyPipelineLayout(device, self.layout, None)
        vk.vkDestroyDescriptorSetLayout(device, self.set_layout, None)
        if self._object_index_layout is not None:
            vk.vkDestroyPipelineLayout(device, self._object_index_layout, None)
            self._object_index_layout = None
        for texture_set, layout, capture in self._texture_layouts.values():
            vk.vkDestroyPipelineLayout(device, capture, None)
            vk.vkDestroyPipelineLayout(device, layout, None)
            vk.vkDestroyDescriptorSetLayout(device, texture_set, None)
        self._texture_layouts = {}
        if self._capture_layouts is not None:
            vk.vkDestroyPipelineLayout(device, self._capture_layouts[1], None)
            vk.vkDestroyDescriptorSetLayout(device, self._capture_layouts[0], None)
            self._capture_layouts = None
