"""The tests of `--shift` in two processes: the net change, then window range bands, in a forked child.

Takes the two images' planes (already made), the common unit, N, the threshold in
the unit and the ignored pixels (what netchange.unexplained takes), and the range
test's cut (shift.py). Hands on a `Forked`: `range_map()` is the range test's map,
its bands taken one at a time by this process and by the child once its net change
is done; `result()` is the net change's map. Both live in memory the two processes
share. Whatever the child did not finish (it failed, was killed, or could not be
started) is worked out here: the maps never depend on who made them.

Why a process: the two tests are numpy passes of many short calls; on two
threads of one process each waits for the interpreter's lock between its calls
(two threads take 1.6-2.5 times one test's wall time), while a child started by
fork reads the parent's planes without a copy and runs on the other core
unhindered. The bands are handed out through a pipe holding every band's first
row (a read of 4 bytes takes one band, atomically; an empty pipe says none is
left). The child runs only numpy arithmetic on arrays it inherited, and leaves
with os._exit (no interpreter shutdown, no buffered output written twice); a
Ctrl-C ends it with its parent, which reaps it.
"""

from __future__ import annotations

import mmap
import os
import signal
import struct
import sys
import warnings

import numpy as np

from renderer.imagediff import netchange, shift

# Below this many pixels the fork (copying the page tables of a big process) costs more than it saves.
MIN_PIXELS = 1 << 20
_ROW = struct.Struct("=i")


def available(pixels: int) -> bool:
    """A fork is worth making: Linux (fork without exec is sound for the numpy work the child does;
    macOS frameworks are not), and an image big enough."""
    return sys.platform == "linux" and hasattr(os, "fork") and pixels >= MIN_PIXELS


def _shared(dtype, shape) -> np.ndarray:
    """An array in anonymous memory shared with the children forked after it is made."""
    size = int(np.prod(shape)) * np.dtype(dtype).itemsize
    return np.frombuffer(mmap.mmap(-1, max(1, size)), dtype, count=int(np.prod(shape))).reshape(shape)


class Forked:
    """The net change and the window range test under way in this process and a forked child."""

    def __init__(self, net_args: tuple, cut):
        self._net_args = net_args
        a, b, c, n = net_args[:4]
        self._range_args = (a, b, c, n, "range", cut)
        self._starts = shift.band_starts(a, c, n, "range")
        self._net = _shared(np.bool_, (a.height, a.width))
        self._map = _shared(shift.map_dtype(c, "range"), (a.height, a.width))
        # Per band (and, last, the net change): 1 once its values are all written.
        self._done = _shared(np.uint8, (len(self._starts) + 1,))
        self._pid = None
        self._read = None
        if len(self._starts) * _ROW.size > 60_000:  # more than a pipe holds unread: no child, all here
            return
        read, write = os.pipe()
        os.write(write, b"".join(_ROW.pack(y0) for y0 in self._starts))
        os.close(write)  # once every band is taken, a read finds the pipe empty and closed: none left
        self._read = read
        with warnings.catch_warnings():
            # Python 3.12+ warns of a fork while other threads run: here numpy's BLAS pool (idle) and a pool
            # of ours waiting for work; the child uses neither, nor any lock they may hold.
            warnings.simplefilter("ignore", DeprecationWarning)
            try:
                pid = os.fork()
            except OSError:
                pid = None  # no process to be had (limits): every band and the net change are taken here
        if pid == 0:
            self._child()
        self._pid = pid

    def _take(self) -> int | None:
        if self._read is None:
            return None
        got = os.read(self._read, _ROW.size)
        return _ROW.unpack(got)[0] if got else None

    def _fill(self, take) -> None:
        index = {y0: k for k, y0 in enumerate(self._starts)}

        def finished(y0):
            self._done[index[y0]] = 1
        shift.fill_bands(*self._range_args, take, self._map, finished)

    def _child(self) -> None:
        code = 1
        try:
            signal.signal(signal.SIGINT, signal.SIG_DFL)  # Ctrl-C ends the child quietly, with its parent
            self._net[:] = netchange.unexplained(*self._net_args)
            self._done[-1] = 1
            self._fill(self._take)
            code = 0
        finally:
            os._exit(code)

    def range_map(self) -> np.ndarray:
        """The range test's map: bands taken here until none is left, then those the child took and did not
        finish (it failed or was killed) worked out here too."""
        self._fill(self._take)
        self._wait()
        left = iter([y0 for k, y0 in enumerate(self._starts) if not self._done[k]])
        self._fill(lambda: next(left, None))
        return self._map

    def result(self) -> np.ndarray:
        """The net change's map: the child's, or worked out here."""
        self._wait()
        if not self._done[-1]:
            self._net[:] = netchange.unexplained(*self._net_args)
            self._done[-1] = 1
        return self._net

    def _wait(self) -> None:
        if self._pid is not None:
            os.waitpid(self._pid, 0)
            self._pid = None
        if self._read is not None:
            os.close(self._read)
            self._read = None

    def cancel(self) -> None:
        """Ends the child if it still runs (the comparison was interrupted), and reaps it."""
        if self._pid is not None:
            try:
                os.kill(self._pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        self._wait()
