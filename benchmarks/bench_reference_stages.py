"""Benchmark: the reference's shading and interpolation stages against a git revision's, side by side (figures).

    PYTHONPATH=. .venv/bin/python benchmarks/bench_reference_stages.py [REV] [--rounds N]

Takes REV (default main) and this checkout. Captures the real inputs once, by wrapping the stage functions
during one render of the 100k-triangle sphere at 1024x1024 (bench_reference.sphere(1024, 158)); loads
REV's reference/gallivm.py, shaders.py and interpolate.py beside the current ones; checks that every
function returns equal arrays (dtype, shape, NaN positions and zero signs included); then times old and
new alternately in this one process (the machine is shared: only the ratio means much) and prints the
median of N rounds of each, and old/new. Last the whole render, with REV's three modules swapped into
reference.pipeline.

    PYTHONPATH=. .venv/bin/python benchmarks/bench_reference_stages.py [REV] --whole [--rounds N]

Instead: the whole render with REV's entire reference package (a copy imported as `reference_rev`)
against this checkout's, images checked equal, alternating, on 1 and on 2 threads
(RENDERER_REFERENCE_THREADS), with the load average before and after.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import reference
from reference import gallivm, interpolate, pipeline, shaders

sys.path.insert(0, str(Path(__file__).parent))
from bench_reference import sphere  # noqa: E402

MODULES = ("gallivm", "shaders", "interpolate")
# (module, function) whose inputs are captured; at most CAPTURED calls each (a tile each).
STAGES = (("shaders", "mesh_vert"), ("interpolate", "setup_triangles"), ("interpolate", "at_samples"),
          ("interpolate", "at_centers"), ("shaders", "mesh_frag"), ("gallivm", "pow"))
CAPTURED = 64


def old_modules(rev: str, where: Path) -> dict:
    """REV's modules, importable beside the current ones (relative imports resolve in `reference`)."""
    root = subprocess.run(["git", "rev-parse", "--show-toplevel"], capture_output=True, text=True,
                          check=True).stdout.strip()
    out = {}
    for name in MODULES:
        text = subprocess.run(["git", "-C", root, "show", f"{rev}:reference/{name}.py"], capture_output=True,
                              text=True, check=True).stdout
        path = where / f"{name}.py"
        path.write_text(text)
        spec = importlib.util.spec_from_file_location(f"reference._rev_{name}", path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module
        spec.loader.exec_module(module)
        out[name] = module
    out["shaders"].gallivm = out["gallivm"]
    return out


def capture(scene) -> dict:
    current = {"gallivm": gallivm, "shaders": shaders, "interpolate": interpolate}
    calls = {stage: [] for stage in STAGES}
    originals = {}
    for stage in STAGES:
        module, name = current[stage[0]], stage[1]
        fn = originals[stage] = getattr(module, name)

        def wrapped(*args, _fn=fn, _stage=stage):
            if len(calls[_stage]) < CAPTURED:
                calls[_stage].append(tuple(a.copy(order="K") if isinstance(a, np.ndarray) else
                                           {k: v.copy(order="K") for k, v in a.items()} if isinstance(a, dict)
                                           else a for a in args))
            return _fn(*args)
        setattr(module, name, wrapped)
    try:
        reference.render(scene)
    finally:
        for (module, name), fn in originals.items():
            setattr(current[module], name, fn)
    return calls


def same(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, interpolate.Planes) or hasattr(a, "dadx"):
        return all(same(getattr(a, f), getattr(b, f)) for f in ("a0", "dadx", "dady", "samples"))
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype != b.dtype or a.shape != b.shape:
        return False
    if a.dtype.kind != "f":
        return np.array_equal(a, b)
    return np.array_equal(a, b, equal_nan=True) and np.array_equal(np.signbit(a), np.signbit(b))


def fresh(args, planes_type, layout=np.asarray):
    """Planes rebuilt (no cached columns) in the implementation's own class, as each draw starts; `layout`
    gives the planes the memory order that implementation's setup hands on."""
    return tuple(planes_type(*(layout(v) for v in (a.a0, a.dadx, a.dady)), a.samples) if hasattr(a, "dadx")
                 else a for a in args)


def timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def side_by_side(label: str, old, new, rounds: int):
    old_t, new_t = [], []
    for _ in range(rounds):
        old_t.append(timed(old))
        new_t.append(timed(new))
    o, n = float(np.median(old_t)), float(np.median(new_t))
    print(f"{label:28s} old={o * 1e3:8.1f}ms new={n * 1e3:8.1f}ms old/new={o / n:5.2f}", flush=True)


def whole(rev: str, scene, rounds: int):
    """REV's whole reference package against this one, alternating, on 1 and 2 threads."""
    import importlib
    import os
    root = subprocess.run(["git", "rev-parse", "--show-toplevel"], capture_output=True, text=True,
                          check=True).stdout.strip()
    with tempfile.TemporaryDirectory() as tmp:
        archive = subprocess.run(["git", "-C", root, "archive", rev, "reference"], capture_output=True,
                                 check=True).stdout
        subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
        Path(tmp, "reference").rename(Path(tmp, "reference_rev"))
        sys.path.insert(0, tmp)
        old = importlib.import_module("reference_rev")
        print(f"whole render (100k sphere): {rev} (old) against this checkout (new), median of {rounds} rounds; "
              f"load {os.getloadavg()[0]:.2f}")
        saved = os.environ.get("RENDERER_REFERENCE_THREADS")
        try:
            for count in (1, 2):
                os.environ["RENDERER_REFERENCE_THREADS"] = str(count)
                assert same(old.render(scene), reference.render(scene)), "the images differ"
                side_by_side(f"{count} thread(s)", lambda: old.render(scene), lambda: reference.render(scene),
                             rounds)
        finally:
            if saved is None:
                os.environ.pop("RENDERER_REFERENCE_THREADS", None)
            else:
                os.environ["RENDERER_REFERENCE_THREADS"] = saved
        print(f"load {os.getloadavg()[0]:.2f}")


def main():
    argv = [a for a in sys.argv[1:]]
    rounds = 9
    if "--rounds" in argv:
        i = argv.index("--rounds")
        rounds = int(argv[i + 1])
        del argv[i:i + 2]
    full = "--whole" in argv
    if full:
        argv.remove("--whole")
    rev = argv[0] if argv else "main"
    scene = sphere(1024, 158)
    if full:
        whole(rev, scene, rounds)
        return
    with tempfile.TemporaryDirectory() as tmp:
        old = old_modules(rev, Path(tmp))
        calls = capture(scene)
        current = {"gallivm": gallivm, "shaders": shaders, "interpolate": interpolate}
        print(f"reference stages: {rev} (old) against this checkout (new), median of {rounds} rounds")
        for stage in STAGES:
            module, name = stage
            f_old, f_new = getattr(old[module], name), getattr(current[module], name)
            args = calls[stage]
            planes = module == "interpolate" and name != "setup_triangles"
            for a in args:
                a_old = fresh(a, old["interpolate"].Planes, np.ascontiguousarray) if planes else a
                a_new = fresh(a, interpolate.Planes) if planes else a
                assert same(f_old(*a_old), f_new(*a_new)), f"{module}.{name}: the results differ"
            # The interpolation calls of a draw share its planes (their column copies are made once).
            # REV's setup_triangles handed on (P, K) rows; this one hands on (K, P) rows' transposes.
            old_args = [fresh(a, old["interpolate"].Planes, np.ascontiguousarray) if planes else a for a in args]
            if name == "mesh_frag":  # REV's at_centers may hand on (F, C) rows: as it would, C-contiguous
                old_args = [a[:2] + ({k: np.ascontiguousarray(v) for k, v in a[2].items()},) + a[3:] for a in args]
            new_args = [fresh(a, interpolate.Planes) if planes else a for a in args]
            if planes:
                for group in (old_args, new_args):
                    first = group[0][0]
                    group[:] = [(first,) + a[1:] for a in group]
            side_by_side(f"{module}.{name} x{len(args)}", lambda f=f_old, calls=old_args: [f(*a) for a in calls],
                         lambda f=f_new, calls=new_args: [f(*a) for a in calls], rounds)

        def render(modules):
            pipeline.interpolate, pipeline.shaders = modules
            try:
                return reference.render(scene)
            finally:
                pipeline.interpolate, pipeline.shaders = interpolate, shaders
        old_pair, new_pair = (old["interpolate"], old["shaders"]), (interpolate, shaders)
        assert same(render(old_pair), render(new_pair)), "the images differ"
        side_by_side("whole render (100k sphere)", lambda: render(old_pair), lambda: render(new_pair), rounds)


if __name__ == "__main__":
    main()
