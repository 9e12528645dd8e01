"""Sequences on the command line: a turntable's frames rendered, encoded and written, overlapped.

Takes a session (renderer.api.Session), the scene and the sequence's parameters, and the
output patterns (`-o frame_%04d.png`, `--npy frame_%04d.npy`). The session prepares the scene once
and renders frames two in flight (Session.render_sequence); each finished image goes to one
worker thread that encodes and writes it (zlib and Pillow's encoder release the GIL), so encoding
frame i overlaps rendering frame i + 1. At most `_QUEUE` images wait for the writer, which bounds
memory. Hands back the last frame's details (for --explain). A progress bar with frames/s shows on
stderr when it is a terminal (tqdm's disable=None), or always with progress=True, never with False.
"""

from __future__ import annotations

import sys
from collections import deque

_QUEUE = 2  # images waiting for the writer thread: enough to keep it busy, little memory


def render_frames(session, scene, frames: int, orbit: float, fps: float, paths: dict, png_level: int,
                  progress: bool | None = None, strict: bool = False) -> dict:
    from concurrent.futures import ThreadPoolExecutor

    from tqdm import tqdm

    from .errors import RenderError
    from .output import check_finite, write_npy, write_png

    def write(index, image):
        if "-o" in paths:
            write_png(paths["-o"] % index, image, png_level)
        if "--npy" in paths:
            write_npy(paths["--npy"] % index, image)

    scenes = (scene.at_frame(i, frames, orbit, fps) for i in range(frames))
    details = None
    waiting: deque = deque()
    bar = tqdm(total=frames, desc="rendering", unit="frame", file=sys.stderr,
               disable=None if progress is None else not progress, **bar_size())
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="renderer-png") as writer:
        try:
            for index, (image, details) in enumerate(session.render_sequence(scenes)):
                messages = details["validation_messages"]
                if messages:
                    raise RenderError(f"{len(messages)} validation message(s); first: {messages[0]}")
                check_finite(image, strict, index)
                waiting.append(writer.submit(write, index, image))
                while len(waiting) > _QUEUE or (waiting and waiting[0].done()):
                    waiting.popleft().result()  # in order; a failed write stops the sequence here
                    bar.update(1)
            while waiting:
                waiting.popleft().result()
                bar.update(1)
        finally:
            # The frames before the one that failed are kept whole and all of them written, whatever the
            # failure (a refused frame, a failed write, Ctrl-C): at most _QUEUE writes, so the set on disk is
            # frames 0 to k - 1, as the error says; a write's own error is the one already raised.
            for future in waiting:
                future.exception()
            bar.close()
    return details


def bar_size() -> dict:
    """The terminal's size for tqdm, with 80x24 for a terminal that reports 0x0 (a pty nobody sized, as
    `script` or a CI runner makes): told 0 columns, tqdm prints the counts without the bar, which hid the bar
    on such terminals (0 rows it takes as its default, 20)."""
    import os

    try:
        columns, lines = os.get_terminal_size(sys.stderr.fileno())
    except (OSError, ValueError, AttributeError):
        return {}  # not a terminal: tqdm's disable=None decides
    return {"ncols": columns or 80, "nrows": lines or 24}
