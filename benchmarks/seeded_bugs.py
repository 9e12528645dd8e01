"""Hand-made single-point bugs in renderer/, each put into a scratch copy alone, against the suite's tests.

Takes bug ids (default all of BUGS); copies the work tree (as benchmarks/mutation.py does), runs each bug's
test files on the copy unmutated once (they must pass), then with the one edit applied, and hands on which
bugs the tests caught (they failed) and the rate, printed and written to docs/testing.md between the
`seeded:begin` / `seeded:end` markers. Each bug runs only the test files of the part it breaks: a bug those
catch is caught by the whole suite too, so the rate is a lower bound of the suite's. The bugs are edits of a
copy; the tree itself is never changed. Prints figures; asserts nothing; not part of CI (minutes).

These are not the bugs of the issue that asked for the suite to be mended (a material default, the default
--timeout, a bare -D's value, golden_dir from a subfolder, a minimum, a size limit, the readback, edge
masks of lines and points, 270 degree rotations, flush and fsync): the classes are the same, the edits new.

Run: .venv/bin/python benchmarks/seeded_bugs.py [ID ...]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from mutation import ROOT, copy_tree  # noqa: E402

DOC = ROOT / "docs" / "testing.md"
BEGIN, END = "<!-- seeded:begin -->", "<!-- seeded:end -->"


@dataclass(frozen=True)
class Bug:
    id: str
    what: str  # the bug as a user would meet it
    file: str
    old: str
    new: str
    tests: tuple[str, ...]


BUGS = [
    Bug("png16-scale", "16-bit PNGs scaled by 65280, not 65535", "renderer/output.py",
        "np.float32(65535.0)", "np.float32(65280.0)", ("tests/test_cli.py",)),
    Bug("look-at-up", "the camera's up vector flipped (cross product order)", "renderer/scene/transforms.py",
        "true_up = np.cross(right, forward)", "true_up = np.cross(forward, right)", ("tests/test_transforms.py",)),
    Bug("ortho-offset", "an off-centre orthographic box shifted the wrong way in y", "renderer/scene/transforms.py",
        "m[1, 3] = (top + bottom) / (top - bottom)", "m[1, 3] = -(top + bottom) / (top - bottom)",
        ("tests/test_transforms.py", "tests/test_render_analytic.py")),
    Bug("aspect", "the perspective's aspect ratio inverted", "renderer/scene/transforms.py",
        "right = top * aspect", "right = top / aspect", ("tests/test_transforms.py",)),
    Bug("strip-winding", "odd triangles of a strip keep the even winding", "renderer/scene/geometry.py",
        "return np.stack([i, i + 1 + odd, i + 2 - odd], axis=-1)", "return np.stack([i, i + 1, i + 2], axis=-1)",
        ("tests/test_scene_contract.py", "tests/test_render_analytic.py")),
    Bug("fan-provoking", "a fan's provoking vertex is the centre, not the first of each triangle",
        "renderer/scene/geometry.py", "np.stack([i + 1, i + 2, np.zeros_like(i)], axis=-1)",
        "np.stack([np.zeros_like(i), i + 1, i + 2], axis=-1)",
        ("tests/test_scene_contract.py", "tests/test_render_analytic.py")),
    Bug("sphere-segments", "the sphere has as many segments as rings, not twice", "renderer/scene/meshes.py",
        "rings, segments = subdivisions, 2 * subdivisions", "rings, segments = subdivisions, subdivisions",
        ("tests/test_scene_contract.py", "tests/test_api.py", "tests/test_prepared.py")),
    Bug("max-bad-slack", "--max-bad 0.7% of 1000 pixels allows 6, not 7 (float rounding)",
        "renderer/imagediff/compare.py",
        "int(math.floor(self.percent / 100.0 * compared_pixels + 1e-9))",
        "int(math.floor(self.percent / 100.0 * compared_pixels))",
        ("tests/test_imagediff.py", "tests/test_imagediff_ci.py")),
    Bug("threshold-inclusive", "a pixel exactly at the threshold counts as bad", "renderer/imagediff/compare.py",
        "    over = pixel_map > cut\n", "    over = pixel_map >= cut\n",
        ("tests/test_imagediff.py", "tests/test_imagediff_ci.py")),
    Bug("png16-read", "16-bit PNGs read with a maximum of 65280", "renderer/imagediff/io.py",
        "maxval=65535.0", "maxval=65280.0", ("tests/test_imagediff.py", "tests/test_imagediff_ci.py")),
    Bug("edge-step", "the edge mask's sub-pixel step 1/255 instead of 1/256", "renderer/edges.py",
        "tolerance = subpixels / 256.0", "tolerance = subpixels / 255.0", ("tests/test_edges.py",)),
    Bug("limit-zero", "RENDERER_MAX_*_BYTES=0 accepted (every file refused as too big)", "renderer/files.py",
        "    if value <= 0:\n", "    if value < 0:\n", ("tests/test_files.py",)),
    Bug("sweep-other-host", "a temporary of another machine sharing the folder removed when its pid is free here",
        "renderer/tempfiles.py", "if match is None or match.group(1) != HOST:", "if match is None:",
        ("tests/test_robust.py", "tests/test_atomic.py")),
    Bug("timeout-zero", "--timeout 0 accepted (every frame times out at once)", "renderer/deadline.py",
        "if not (math.isfinite(value) and value > 0):", "if not (math.isfinite(value) and value >= 0):",
        ("tests/test_cli_contract.py",)),
    Bug("same-file-by-name", "-o naming the scene file by another path (./s.toml, a link) overwrites it",
        "renderer/cliargs.py", "if out is not None and same_file(scene, out):",
        "if out is not None and str(scene) == str(out):", ("tests/test_cli_contract.py", "tests/test_robust.py")),
    Bug("fp16-define", "precision = \"fp16\" renders in fp32 (its define dropped)", "renderer/scene/variant.py",
        'if self.precision != "fp32":', 'if self.precision == "fp64":',
        ("tests/test_render_analytic.py",)),
    Bug("results-from-root", "--golden-results taken relative to the rootdir, not where pytest runs",
        "renderer/pytest_plugin.py", "results = Path(config.invocation_params.dir, results_opt)",
        "results = root / results_opt", ("tests/test_pytest_plugin.py",)),
    Bug("no-sweep", "the first write into a folder leaves the temporaries of killed writers",
        "renderer/atomic.py", "    tempfiles.sweep(parent, tempfiles.OUTPUT_TEMP)\n", "\n",
        ("tests/test_atomic.py",)),
    Bug("mesh-limit-kind", "the mesh size limit 64 MiB, not the documented 512 MiB", "renderer/files.py",
        '"mesh": ("RENDERER_MAX_MESH_BYTES", 512 << 20)', '"mesh": ("RENDERER_MAX_MESH_BYTES", 64 << 20)',
        ("tests/test_files.py", "tests/test_robust.py")),
    Bug("light-color-default", "a light without color is grey (0.8), not white", "renderer/scene/load.py",
        't.take("color", "vec3", default=(1.0, 1.0, 1.0), minimum=0.0)',
        't.take("color", "vec3", default=(0.8, 0.8, 0.8), minimum=0.0)', ("tests/test_scene_contract.py",)),
]


def run_tests(tree: Path, tests: tuple[str, ...], env: dict) -> int:
    python = str(ROOT / ".venv" / "bin" / "python")
    return subprocess.run([python, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-p", "no:xdist", *tests],
                          cwd=tree, env=env, capture_output=True, text=True).returncode


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("bugs", nargs="*", help="bug ids (default: all)")
    parser.add_argument("--no-doc", action="store_true")
    args = parser.parse_args()
    chosen = [b for b in BUGS if not args.bugs or b.id in args.bugs]
    scratch = Path(tempfile.mkdtemp(prefix="renderer-seeded-"))
    tree = scratch / "tree"
    copy_tree(tree)
    env = dict(os.environ, PYTHONPATH=str(tree), PYTHONDONTWRITEBYTECODE="1")
    env.pop("RENDERER_VALIDATION", None)
    results = []
    try:
        clean = {}
        for bug in chosen:
            path = tree / bug.file
            original = path.read_text()
            old, new = bug.old, bug.new
            if original.count(old) != 1:
                sys.exit(f"seeded: {bug.id}: {old!r} occurs {original.count(old)} times in {bug.file}")
            if bug.tests not in clean:
                clean[bug.tests] = run_tests(tree, bug.tests, env)
                if clean[bug.tests] != 0:
                    sys.exit(f"seeded: the tests {' '.join(bug.tests)} fail without any bug (exit {clean[bug.tests]})")
            start = time.monotonic()
            path.write_text(original.replace(old, new))
            try:
                code = run_tests(tree, bug.tests, env)
            finally:
                path.write_text(original)
            if code not in (0, 1, 2):
                sys.exit(f"seeded: {bug.id}: pytest exit {code} (not a pass or a failure)")
            results.append((bug, code != 0, time.monotonic() - start))
            print(f"seeded: {bug.id}: {'caught' if code else 'ESCAPED'} ({time.monotonic() - start:.0f} s)", flush=True)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    caught = sum(c for _, c, _ in results)
    print(f"seeded: {caught} of {len(results)} caught: {100 * caught / len(results):.0f}%")
    if not args.no_doc and not args.bugs:
        lines = ["| bug | file | test files run: caught |", "|---|---|---|"]
        lines += [f"| {b.what} | `{b.file}` | {' '.join(b.tests) if c else '**escaped**'} |" for b, c, _ in results]
        lines.append(f"\n{caught} of {len(results)} caught ({100 * caught / len(results):.0f}%).")
        text = DOC.read_text()
        head, rest = text.split(BEGIN, 1)
        tail = rest.split(END, 1)[1]
        DOC.write_text(head + BEGIN + "\n" + "\n".join(lines) + "\n" + END + tail)


if __name__ == "__main__":
    main()
