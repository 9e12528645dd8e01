"""The command line's start and end (renderer/process.py, the lazy imports): what a warm `renderer render`
loads, when the garbage collector runs, and that the quick exit loses nothing (tier: unit).

Speed itself is shown by `renderer bench` (the whole-process starts), not here: these tests pin the
behaviors the start-up figure rests on, so that an eager import put back fails a test.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

ROOT = Path(__file__).resolve().parent.parent
SMALL = ROOT / "renderer" / "bench" / "scenes" / "small.toml"  # the scene of the bench's start figures

# Modules a warm single-frame render has no use for, with who needs them instead. Each was measured on the
# start (python -X importtime): together ~15 ms of CPU, or much more for the packages.
NOT_FOR_A_WARM_RENDER = {
    "socket": "nothing: temp names use platform.node()",
    "secrets": "nothing: temp names use os.urandom()",
    "hmac": "secrets",
    "subprocess": "glslangValidator, on a SPIR-V cache miss",
    "tempfile": "the SPIR-V compile folder, on a cache miss",
    "renderer.vulkan.compile_errors": "a failed compile",
    "difflib": "the 'did you mean' of a bad scene key",
    "PIL": "renderer diff, goldens (our PNG encoder writes renders)",
    "png": "16-bit PNG reading (diff, goldens)",
    "trimesh": "scenes naming a mesh file",
    "reference": "--backend reference, renderer compare",
    "renderer.equivalence": "renderer compare",
    "renderer.imagediff": "renderer diff",
    "renderer.reports": "the HTML pages",
    "renderer.bench": "renderer bench",
    "renderer.sequence": "--frames N",
    "tqdm": "a sequence's progress bar",
    "watchfiles": "renderer watch",
    "distributed": "renderer batch",
    "jinja2": "docs/extremes.md",
}


def _env(tmp_path, **extra):
    env = dict(os.environ)
    for name in ("RENDERER_DEBUG", "OPENBLAS_NUM_THREADS", "PYTHONDONTWRITEBYTECODE"):
        env.pop(name, None)
    env["RENDERER_CACHE_DIR"] = str(tmp_path / "cache")
    env.update(extra)
    return env


def _renderer(tmp_path, *args, python_options=()):
    return subprocess.run([sys.executable, *python_options, "-m", "renderer", *map(str, args)],
                          capture_output=True, text=True, env=_env(tmp_path), timeout=120)


def test_a_warm_render_imports_only_what_it_uses(tmp_path):
    out = tmp_path / "small.png"
    first = _renderer(tmp_path, "render", SMALL, "-o", out)  # fills this test's own SPIR-V cache
    assert first.returncode == 0, first.stderr
    warm = _renderer(tmp_path, "render", SMALL, "-o", out, python_options=("-X", "importtime"))
    assert warm.returncode == 0, warm.stderr
    imported = {line.rpartition("|")[2].strip() for line in warm.stderr.splitlines()
                if line.startswith("import time:")}
    assert {"numpy", "vulkan", "renderer.vulkan.backend", "renderer.output"} <= imported  # the list is read right
    loaded = {name: why for name, why in NOT_FOR_A_WARM_RENDER.items()
              if any(m == name or m.startswith(name + ".") for m in imported)}
    assert loaded == {}, f"a warm render imported modules it does not need (needed by): {loaded}"


# Run as `python -c`: records, through audit hooks, the collector's state when numpy is imported and when
# the first PNG is opened, then the console script's entry runs the command; an atexit handler prints what
# was recorded, so the quick exit must run handlers and flush stdout for the line to arrive.
_RECORDER = """
import atexit, gc, os, sys
seen = {}
def hook(event, args):
    if event == "import" and args[0] == "numpy":
        seen.setdefault("numpy", (os.environ.get("OPENBLAS_NUM_THREADS"), gc.isenabled()))
    elif event == "open" and str(args[0]).endswith(".png"):
        seen.setdefault("png", (gc.isenabled(), gc.get_freeze_count() > 0))
sys.addaudithook(hook)
atexit.register(lambda: print("seen", sorted(seen.items())))
sys.argv = ["renderer", *sys.argv[1:]]
from renderer.process import run
sys.exit(run())
"""


def _recorded(tmp_path, *args):
    proc = subprocess.run([sys.executable, "-c", _RECORDER, *map(str, args)], capture_output=True, text=True,
                          env=_env(tmp_path), timeout=120)
    assert proc.returncode == 0, proc.stderr
    lines = [line for line in proc.stdout.splitlines() if line.startswith("seen ")]
    assert len(lines) == 1, proc.stdout
    return dict(ast.literal_eval(lines[0][5:]))


def test_collection_waits_for_the_imports_and_resumes_for_the_work(tmp_path):
    out = tmp_path / "small.png"
    seen = _recorded(tmp_path, "render", SMALL, "-o", out)
    assert out.exists()
    # numpy loads with one OpenBLAS thread (the CLI sets it first) and without the collector running ...
    assert seen["numpy"] == ("1", False)
    # ... and by the time the image is written, what the start-up made is frozen and collection is back on.
    assert seen["png"] == (True, True)
    # Commands other than render turn it back on before their work starts: diff reads PNGs with it on.
    assert _recorded(tmp_path, "diff", out, out)["png"] == (True, True)


def test_the_quick_exit_waits_for_a_running_thread(tmp_path):
    # A non-daemon thread still running when main returns: os._exit would kill it, so the normal exit runs
    # and waits for it, as it always did.
    marker = tmp_path / "written-by-the-thread"
    script = ("import sys, threading, time\n"
              f"def late():\n    time.sleep(0.3)\n    open({str(marker)!r}, 'w').write('done')\n"
              "threading.Thread(target=late).start()\n"
              "sys.argv = ['renderer', '--version']\n"
              "from renderer.process import run\n"
              "sys.exit(run())\n")
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=_env(tmp_path),
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip()  # the version line
    assert marker.read_text() == "done"


def test_exit_codes_and_output_survive_the_quick_exit(tmp_path):
    # stdout is a pipe (buffered, not a terminal): every line must be flushed before os._exit.
    out = tmp_path / "small.png"
    proc = _renderer(tmp_path, "render", SMALL, "-o", out, "--explain")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1].startswith("built: ")
    bad = _renderer(tmp_path, "render", tmp_path / "missing.toml", "-o", out)
    assert bad.returncode == 2 and bad.stderr.startswith("error: ") and len(bad.stderr.splitlines()) == 1
    # Started with stdout closed (sys.stdout is None): nothing to flush there, and no traceback.
    closed = subprocess.run(["sh", "-c", 'exec "$0" "$@" >&-', sys.executable, "-m", "renderer", "render", str(SMALL),
                             "-o", str(out), "--explain"], capture_output=False, stderr=subprocess.PIPE, text=True,
                            env=_env(tmp_path), timeout=120)
    assert (closed.returncode, closed.stderr) == (0, "")
