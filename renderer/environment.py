"""Where images come from: the host (interpreter, platform, numpy) and the device (driver, Mesa and LLVM versions).

Takes a Vulkan context's device_info() (or opens a context to ask); hands on the JSON-ready records written
beside goldens, in comparison reports (renderer compare, which also chooses the reference's rules by
mesa_version) and in benchmark and accuracy reports. The project's one environment collector.
"""

from __future__ import annotations

import numpy as np


def host_environment() -> dict:
    """The Python side of where images come from: interpreter, platform, numpy. Recorded beside goldens
    (with environment() under "renderer") and in benchmark and accuracy reports."""
    import platform
    import sys

    return {"python": sys.version.split()[0], "implementation": platform.python_implementation(),
            "platform": platform.platform(), "machine": platform.machine(), "numpy": np.__version__}


def environment(device_info: dict | None = None, *, host: bool = False) -> dict:
    """Where images come from: device, driver (Mesa and LLVM versions), binding, CPU. Recorded beside
    goldens and in comparison reports. Pass a context's device_info() to avoid opening another device;
    `host` adds host_environment()'s keys in front."""
    import re

    if device_info is None:
        from .vulkan.context import VulkanContext

        with VulkanContext() as ctx:
            device_info = ctx.device_info()
    env = dict(device_info)
    # "Mesa 25.0.7-2~bpo12+1 (LLVM 15.0.6)": the upstream version, without the Debian revision.
    mesa = re.search(r"Mesa (\d+(?:\.\d+)*(?:-devel|-rc\d+)?)", env["driver_info"])
    llvm = re.search(r"LLVM ([\w.\-]+)", env["driver_info"] + " " + env["device"])
    env["mesa_version"] = mesa.group(1) if mesa else "unknown"
    env["llvm_version"] = llvm.group(1) if llvm else "unknown"
    return {**host_environment(), **env} if host else env
