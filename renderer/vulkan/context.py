"""Vulkan context: instance, lavapipe device, queue, command pool, and the validation record.

The only package that imports the `vulkan` binding is this one (renderer.vulkan).
`VulkanContext` opens lavapipe (the loader is pointed at its ICD alone, which also
makes instance creation ~3x faster), optionally with VK_LAYER_KHRONOS_validation,
recording every message so tests can demand zero. `vk_call` turns any binding
failure into one `RenderError`. Frames, pipelines and targets hang off a context.
"""

from __future__ import annotations

import contextlib
import os
import platform
import time
from pathlib import Path

from ..errors import RenderError

VALIDATION_LAYER = "VK_LAYER_KHRONOS_validation"


def _prepare_environment():
    # Both are read when the loader and lavapipe start, so they must be set before import:
    # RENDERER_DRIVER, else the loader's own variables, else the system's lavapipe ICD alone.
    from ..drivers import select

    select(None)
    os.environ.setdefault("LP_NUM_THREADS", str(os.cpu_count() or 1))


_prepare_environment()
try:
    import vulkan as vk  # noqa: E402
except (ImportError, OSError) as exc:  # libvulkan1 missing
    raise RenderError(f"cannot load Vulkan (is libvulkan1 installed?): {exc}") from None


@contextlib.contextmanager
def vk_call(what: str):
    """Any failure of the binding inside this block becomes one RenderError naming `what`."""
    try:
        yield
    except RenderError:
        raise
    except (vk.VkException, vk.VkError) as exc:
        raise RenderError(f"Vulkan failed while {what}: {type(exc).__name__} {exc}".rstrip()) from None
    except KeyError as exc:
        # The binding's table has some error codes with the wrong sign: a real code surfaces as KeyError.
        raise RenderError(f"Vulkan failed while {what}: unknown result code {exc}") from None


def raw_result(result: int) -> int:
    """The result of a call made straight through the binding's cffi library (`vk.lib`): an error code
    raised as the binding's own exception (so `vk_call` words it), a success code (VK_TIMEOUT) returned.
    The per-frame calls go this way: the binding's wrappers build their arguments' arrays and look up
    the function's signature on every call, ~40 us each on this machine against ~3 us straight."""
    if result < 0:
        raise vk.exception_codes[result]
    return result


class VulkanContext:
    """One lavapipe device and everything needed to submit work to it."""

    def __init__(self, validation: bool = False):
        from ..drivers import describe as describe_driver
        from .heap import keep_freed_memory

        # Before the device exists, so lavapipe's queue thread never sees glibc's default trimming.
        self.heap = keep_freed_memory()
        self.validation = validation
        self.driver = describe_driver()  # the ICD the loader reads for this instance (renderer/drivers.py)
        self.messages: list[str] = []
        self._messenger = None
        self.instance = None
        self.device = None
        self.command_pool = None
        self.abandoned = False  # set when a wait was given up (timeout, Ctrl-C): never wait on the device again
        t0 = time.perf_counter()
        with vk_call("creating the instance"):
            self._create_instance()
        t1 = time.perf_counter()
        with vk_call("opening the device"):
            self._open_device()
        self.timings = {"instance_ms": (t1 - t0) * 1e3, "device_ms": (time.perf_counter() - t1) * 1e3}

    # ------------------------------------------------------------ setup

    def _create_instance(self):
        layers = []
        extensions = []
        if self.validation:
            available = [layer.layerName for layer in vk.vkEnumerateInstanceLayerProperties()]
            if VALIDATION_LAYER not in available:
                raise RenderError(f"{VALIDATION_LAYER} is not installed (Debian: vulkan-validationlayers)")
            layers.append(VALIDATION_LAYER)
            extensions.append(vk.VK_EXT_DEBUG_UTILS_EXTENSION_NAME)
        app_info = vk.VkApplicationInfo(pApplicationName="renderer", applicationVersion=1,
                                        pEngineName="renderer", engineVersion=1,
                                        apiVersion=vk.VK_MAKE_VERSION(1, 3, 0))
        messenger_info = None
        if self.validation:
            # Chained into the instance too, so creation and destruction are validated.
            messenger_info = vk.VkDebugUtilsMessengerCreateInfoEXT(
                messageSeverity=vk.VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT
                | vk.VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT,
                messageType=vk.VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT
                | vk.VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT
                | vk.VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT,
                pfnUserCallback=self._on_message,
            )
        info = vk.VkInstanceCreateInfo(pApplicationInfo=app_info, pNext=messenger_info,
                                       ppEnabledLayerNames=layers or None,
                                       ppEnabledExtensionNames=extensions or None)
        try:
            self.instance = vk.vkCreateInstance(info, None)
        except vk.VkErrorIncompatibleDriver:
            raise RenderError("no Vulkan driver found (is mesa-vulkan-drivers installed?)") from None
        if self.validation:
            create = vk.vkGetInstanceProcAddr(self.instance, "vkCreateDebugUtilsMessengerEXT")
            self._messenger = create(self.instance, messenger_info, None)

    def _on_message(self, severity, types, data, user_data):
        # Exceptions here would be swallowed by cffi: only record.
        message = vk.ffi.string(data.pMessage).decode(errors="replace") if data.pMessage else "?"
        self.messages.append(message)
        return 0

    def _open_device(self):
        devices = list(vk.vkEnumeratePhysicalDevices(self.instance))
        if not devices:
            raise RenderError("no Vulkan device (is mesa-vulkan-drivers installed?)")
        chosen = None
        for device in devices:
            props = vk.vkGetPhysicalDeviceProperties(device)
            if props.deviceType == vk.VK_PHYSICAL_DEVICE_TYPE_CPU or "llvmpipe" in props.deviceName:
                chosen = device
                break
        if chosen is None:
            raise RenderError("lavapipe (llvmpipe) Vulkan device not found")
        self.physical_device = chosen
        self.properties = vk.vkGetPhysicalDeviceProperties(chosen)
        self.limits = self.properties.limits
        self.memory_properties = vk.vkGetPhysicalDeviceMemoryProperties(chosen)
        families = vk.vkGetPhysicalDeviceQueueFamilyProperties(chosen)
        self.queue_family = next(i for i, f in enumerate(families) if f.queueFlags & vk.VK_QUEUE_GRAPHICS_BIT)
        priorities = [1.0]
        queue_info = vk.VkDeviceQueueCreateInfo(queueFamilyIndex=self.queue_family, queueCount=1,
                                                pQueuePriorities=priorities)
        # fp16 shader arithmetic ([render] precision = "fp16") needs shaderFloat16.
        supported12 = vk.VkPhysicalDeviceVulkan12Features()
        vk.vkGetPhysicalDeviceFeatures2(chosen, vk.VkPhysicalDeviceFeatures2(pNext=supported12))
        features12 = vk.VkPhysicalDeviceVulkan12Features(shaderFloat16=supported12.shaderFloat16)
        features13 = vk.VkPhysicalDeviceVulkan13Features(pNext=features12, dynamicRendering=vk.VK_TRUE)
        # For stage capture (renderer compare): vertex-stage stores and gl_PrimitiveID in fragments;
        # for fp64 arithmetic: shaderFloat64.
        available = vk.vkGetPhysicalDeviceFeatures(chosen)
        self.can_capture = bool(available.geometryShader and available.vertexPipelineStoresAndAtomics)
        self.precisions = ("fp32",) + (("fp16",) if supported12.shaderFloat16 else ()) + (
            ("fp64",) if available.shaderFloat64 else ())
        features = vk.VkPhysicalDeviceFeatures(geometryShader=available.geometryShader,
                                               vertexPipelineStoresAndAtomics=available.vertexPipelineStoresAndAtomics,
                                               shaderFloat64=available.shaderFloat64,
                                               # A transparent object blends its color attachment only,
                                               # not the capture and output attachments beside it.
                                               independentBlend=available.independentBlend)
        queue_infos = [queue_info]
        info = vk.VkDeviceCreateInfo(pNext=features13, pQueueCreateInfos=queue_infos, pEnabledFeatures=features)
        self.device = vk.vkCreateDevice(chosen, info, None)
        self.queue = vk.vkGetDeviceQueue(self.device, self.queue_family, 0)
        pool_info = vk.VkCommandPoolCreateInfo(queueFamilyIndex=self.queue_family,
                                               flags=vk.VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT)
        self.command_pool = vk.vkCreateCommandPool(self.device, pool_info, None)

    # ------------------------------------------------------------ helpers

    def memory_type(self, type_bits: int, flags: int) -> int:
        for i in range(self.memory_properties.memoryTypeCount):
            if type_bits & (1 << i) and (self.memory_properties.memoryTypes[i].propertyFlags & flags) == flags:
                return i
        raise RenderError("no suitable Vulkan memory type")

    def device_info(self) -> dict:
        """Device and driver identity, recorded beside goldens and reports."""
        driver = vk.VkPhysicalDeviceDriverProperties()
        props2 = vk.VkPhysicalDeviceProperties2(pNext=driver)
        vk.vkGetPhysicalDeviceProperties2(self.physical_device, props2)
        p = self.properties
        api = p.apiVersion
        return {
            "device": p.deviceName,
            "driver_name": vk.ffi.string(driver.driverName).decode(),
            "driver_info": vk.ffi.string(driver.driverInfo).decode(),
            "api_version": f"{api >> 22}.{(api >> 12) & 0x3FF}.{api & 0xFFF}",
            "binding_version": getattr(vk, "__version__", _binding_version()),
            "lp_num_threads": os.environ.get("LP_NUM_THREADS"),
            "heap": self.heap["policy"],  # renderer/vulkan/heap.py: freed memory kept mapped, or glibc's default
            "cpu": platform.processor() or platform.machine(),
            "cpu_flags": _cpu_flags(),
            "max_image_dimension_2d": self.limits.maxImageDimension2D,
            "max_uniform_buffer_range": self.limits.maxUniformBufferRange,
            "min_uniform_buffer_offset_alignment": self.limits.minUniformBufferOffsetAlignment,
            "sub_pixel_precision_bits": self.limits.subPixelPrecisionBits,
            "framebuffer_color_sample_counts": self.limits.framebufferColorSampleCounts,
            "strict_lines": bool(self.limits.strictLines),
            "standard_sample_locations": bool(self.limits.standardSampleLocations),
            "timestamp_period_ns": self.limits.timestampPeriod,
            **self.driver,  # which ICD the loader opened: "system", a project driver, or "custom"
        }

    def destroy(self):
        if self.abandoned:
            return
        if self.device is not None:
            vk.vkDeviceWaitIdle(self.device)
            if self.command_pool is not None:
                vk.vkDestroyCommandPool(self.device, self.command_pool, None)
            vk.vkDestroyDevice(self.device, None)
            self.device = None
        if self.instance is not None:
            if self._messenger is not None:
                destroy = vk.vkGetInstanceProcAddr(self.instance, "vkDestroyDebugUtilsMessengerEXT")
                destroy(self.instance, self._messenger, None)
                self._messenger = None
            vk.vkDestroyInstance(self.instance, None)
            self.instance = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.destroy()


def _binding_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("vulkan")
    except PackageNotFoundError:
        return "unknown"


def _cpu_flags() -> list[str]:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("flags"):
                wanted = {"sse4_1", "sse4_2", "avx", "avx2", "fma", "f16c", "avx512f"}
                return sorted(set(line.split(":", 1)[1].split()) & wanted)
    except OSError:
        pass
    return []
