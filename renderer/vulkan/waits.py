"""Waiting for the device with a deadline and an ear for Ctrl-C.

Takes a context and a submitted fence; returns once the fence signals. It waits in
short slices so that SIGINT (raised by Python between slices) and the timeout of
`renderer.deadline` are noticed within one slice. On either, the context is marked
`abandoned`: its frames and the device are then never waited for or destroyed (a
vkDeviceWaitIdle would sit out the runaway shader), and the caller ends the process.
"""

from __future__ import annotations

import time

from .. import deadline
from .context import raw_result, vk

SLICE_NS = 50_000_000  # 50 ms: Ctrl-C and the deadline are seen this quickly
_abandoned: list = []  # contexts given up in this process


def abandoned() -> bool:
    """Whether some device of this process is still running work nobody waits for."""
    return bool(_abandoned)


def wait_for_fence(ctx, fence, what: str = "the frame", fences=None):
    """`fences`: the fence in a cffi VkFence[1] the caller keeps (a frame waited for every frame)."""
    limit = deadline.timeout()
    start = time.monotonic()
    if fences is None:
        fences = vk.ffi.new("VkFence[1]", [fence])
    try:
        while True:
            if raw_result(vk.lib.vkWaitForFences(ctx.device, 1, fences, vk.VK_TRUE, SLICE_NS)) != vk.VK_TIMEOUT:
                return
            elapsed = time.monotonic() - start
            if elapsed >= limit:
                raise deadline.DeadlineExceeded(
                    f"{what} was still running after {elapsed:.1f} s (limit {limit:g} s: --timeout or "
                    f"{deadline.ENV}); a shader loops too long, or raise the limit")
    except BaseException:
        ctx.abandoned = True  # KeyboardInterrupt or the deadline: the device is still busy, never wait for it
        _abandoned.append(ctx)
        raise
