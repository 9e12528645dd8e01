"""How long device work may run: `--timeout SECONDS` / RENDERER_TIMEOUT, and Ctrl-C during a frame.

Takes the limit from the command line (`set_timeout`) or the environment; hands the
Vulkan executor `timeout()` and the `DeadlineExceeded` error it raises when a frame
is still running at the limit. lavapipe cannot cancel a running shader, so the waiter
gives the device up instead (`abandoned` on the context): nothing waits for it any
more, and the CLI ends the process at once with `os._exit`, which also ends
lavapipe's threads. Outputs are written only after a frame completes, so an
abandoned frame leaves none.
"""

from __future__ import annotations

import math
import os

from .errors import InputError

DEFAULT_TIMEOUT = 60.0  # seconds per frame: far beyond any sane offscreen frame here, short of "forever"
ENV = "RENDERER_TIMEOUT"
_timeout: float | None = None


class DeadlineExceeded(InputError):
    """A frame ran past the timeout: the scene (its shaders) asked for more work than allowed."""


def parse_seconds(text: str, where: str) -> float:
    """A positive, finite number of seconds, or one InputError naming `where`."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"{where}: must be a positive number of seconds, got '{text}'",
                         file="environment" if where == ENV else "command line")
    return value


def set_timeout(seconds: float | None):
    """Set the per-frame limit for this process (None: back to RENDERER_TIMEOUT or the default)."""
    global _timeout
    _timeout = seconds


def timeout() -> float:
    """The per-frame limit in seconds: --timeout, else RENDERER_TIMEOUT, else DEFAULT_TIMEOUT."""
    if _timeout is not None:
        return _timeout
    raw = os.environ.get(ENV)
    return DEFAULT_TIMEOUT if raw in (None, "") else parse_seconds(raw, ENV)
