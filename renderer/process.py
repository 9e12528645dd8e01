"""The command-line process around renderer.cli.main: what `renderer` and `python -m renderer` run.

Takes the command line (main reads it); hands main's exit code to the OS. Two costs of a short process
are not the command's work, and both are cut here (`renderer render` of the small scene, warm caches,
alternating runs; docs/performance.md, "Start-up", has the figures):
- the cyclic garbage collector, which the start-up's ~250 imports (numpy, the Vulkan binding) run dozens
  of times although what they make lives to the end, and which the interpreter's exit runs once more over
  everything: `run` turns collection off, and `started` (renderer/startup.py, called by the command once
  its heavy modules are loaded) freezes everything alive into the permanent generation, never scanned
  again (that final collection included), and turns collection back on for the command's own work;
- the rest of the interpreter's finalization, which tears down every module one by one just before the
  kernel frees the whole process anyway: once main has returned, the atexit handlers run, stdout and
  stderr are flushed and the process ends with os._exit, unless another (non-daemon) Python thread is
  still running; then the normal exit does what it always did. A flush that fails ends it too: output
  that cannot be written (a full disk) is one `error:` line and exit 2, a reader gone away exit 141.
main() called in-process (the tests, a user's program) goes through neither.
"""

from __future__ import annotations

import os
import sys

from .startup import defer_collection


def run() -> int:
    """The console script's entry: main(), then the quick exit. Returns only when the normal exit must run."""
    defer_collection()
    from .cli import main

    try:
        code = main()
    except SystemExit as exc:  # argparse's --help (0) and usage errors (2): their text is flushed below too
        code = exc.code
    _end(code)
    return code


def _end(code):
    threading = sys.modules.get("threading")  # not imported: no thread was started through it
    if not isinstance(code, int) or (threading is not None and any(
            t.is_alive() and not t.daemon for t in threading.enumerate() if t is not threading.main_thread())):
        return  # a thread the normal exit would wait for
    import atexit

    atexit._run_exitfuncs()  # what the normal exit runs first (weakref.finalize, tempfile cleanups, ...)
    try:
        for stream in (sys.stdout, sys.stderr):
            if stream is not None:  # None: the process was started with that descriptor closed
                stream.flush()
    except BrokenPipeError:  # the reader went away (`renderer info | head -c 10`): quietly, as main() does
        os._exit(141)
    except OSError as exc:  # what was printed cannot be written (a full disk): said as every failed write is
        from .files import write_failure

        try:
            os.write(2, f"error: {write_failure('output', exc)}\n".encode())
        except OSError:
            pass
        os._exit(2)
    except ValueError:
        return  # a stream closed by the command: the normal exit does what it always did
    os._exit(code)
