"""Hand-made single-point bugs in renderer/ and reference/, each put into a scratch copy alone, against the tests.

Takes bug ids (default all of BUGS) or `--set N` (the N-th list, as the comments in BUGS number them);
copies the work tree (as benchmarks/mutation.py does), runs each bug's
test files on the copy unmutated once (they must pass), then with the one edit applied, and hands on which
bugs the tests caught (they failed) and the rate, printed and written to docs/testing.md between the
`seeded:begin` / `seeded:end` markers (a run of some of the bugs rewrites only their rows; the total is
counted over the table). Each bug runs only the test files of the part it breaks: a bug those
catch is caught by the whole suite too, so the rate is a lower bound of the suite's. The bugs are edits of a
copy; the tree itself is never changed. Prints figures; asserts nothing; not part of CI (minutes).

These are not the bugs of the issue that asked for the suite to be mended (a material default, the default
--timeout, a bare -D's value, golden_dir from a subfolder, a minimum, a size limit, the readback, edge
masks of lines and points, 270 degree rotations, flush and fsync): the classes are the same, the edits new.

Run: .venv/bin/python benchmarks/seeded_bugs.py [ID ... | --set N]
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


SET_START = None  # in BUGS: where the next list begins

_LISTED = [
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
        "pixel_map > cut) if masked.any() else pixel_map > cut",
        "pixel_map >= cut) if masked.any() else pixel_map >= cut",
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
    SET_START,
    # A second set, written from the documents' contracts (scene-format.md, cli.md, diff.md, batch.md) in
    # modules the first set leaves alone, before reading which tests exist; each names the test files a
    # developer of that part would run.
    Bug("checker-first-color", "a checker's first color on the second square, not the top-left one",
        "renderer/scene/textures.py", "np.where(odd[..., None], unorm8(color_b), unorm8(color_a))",
        "np.where(odd[..., None], unorm8(color_a), unorm8(color_b))", ("tests/test_textures.py",)),
    Bug("srgb-as-unorm", "an srgb = true texture sampled without decoding", "renderer/vulkan/textures.py",
        "vk.VK_FORMAT_R8G8B8A8_SRGB if texture.srgb else vk.VK_FORMAT_R8G8B8A8_UNORM",
        "vk.VK_FORMAT_R8G8B8A8_UNORM", ("tests/test_textures.py", "tests/test_samplers.py")),
    Bug("mirror-as-repeat", "wrap = \"mirror\" repeats instead", "renderer/vulkan/textures.py",
        '"mirror": vk.VK_SAMPLER_ADDRESS_MODE_MIRRORED_REPEAT', '"mirror": vk.VK_SAMPLER_ADDRESS_MODE_REPEAT',
        ("tests/test_textures.py", "tests/test_samplers.py")),
    Bug("cache-cap", "the SPIR-V cache's default cap 16 MiB, not the documented 32 MiB",
        "renderer/vulkan/spirvcache.py", "DEFAULT_MAX_BYTES = 32 << 20", "DEFAULT_MAX_BYTES = 16 << 20",
        ("tests/test_cli_contract.py",)),
    Bug("lp-threads-override", "a user's LP_NUM_THREADS overwritten by the core count", "renderer/vulkan/context.py",
        'os.environ.setdefault("LP_NUM_THREADS", str(os.cpu_count() or 1))',
        'os.environ["LP_NUM_THREADS"] = str(os.cpu_count() or 1)', ("tests/test_drivers.py", "tests/test_startup.py")),
    Bug("loader-variables-ignored", "a user's VK_ICD_FILENAMES replaced by the system driver", "renderer/drivers.py",
        "    elif any(os.environ.get(v) for v in LOADER_VARIABLES):\n", "    elif False:\n",
        ("tests/test_drivers.py",)),
    Bug("ids-from-zero", "--ids numbers objects from 0, not index + 1", "renderer/outputs.py",
        "(np.asarray(object_index) + 1).astype(np.uint16)", "np.asarray(object_index).astype(np.uint16)",
        ("tests/test_outputs.py",)),
    Bug("job-name-suffix", "a batch job's default name keeps the scene file's suffix (teapot.toml)",
        "renderer/batching/spec.py", "name = Path(scene).stem", "name = Path(scene).name",
        ("tests/test_batch_spec_contract.py", "tests/test_batch.py")),
    Bug("whole-float-id", "a swept whole float named 8.0 in job ids, not 8", "renderer/batching/spec.py",
        "        return str(int(value))\n", "        return str(value)\n",
        ("tests/test_batch_spec_contract.py", "tests/test_batch.py")),
    Bug("sweep-first-fastest", "a sweep's first key varies fastest, not slowest", "renderer/batching/spec.py",
        "list(itertools.product(*sweep.values()))",
        "[c[::-1] for c in itertools.product(*reversed(list(sweep.values())))]",
        ("tests/test_batch_spec_contract.py", "tests/test_batch.py")),
    Bug("file-safe-plus", "a '+' in a swept string replaced by '_' in job ids", "renderer/batching/spec.py",
        'r"[^A-Za-z0-9._+-]"', 'r"[^A-Za-z0-9._-]"', ("tests/test_batch_spec_contract.py", "tests/test_batch.py")),
    Bug("resume-edited-png", "--resume keeps a job whose PNG was changed on disk since", "renderer/batching/run.py",
        'return regular_sha256(out / job.output) == old.get("sha256")',
        "return regular_sha256(out / job.output) is not None", ("tests/test_batch.py",)),
    Bug("batch-png-in-place", "a batch job's PNG written in place, not atomically", "renderer/batching/run.py",
        "            write_bytes_atomic(self.out / job.output, png)\n",
        "            (self.out / job.output).write_bytes(png)\n",
        ("tests/test_batch.py", "tests/test_batch_spec_contract.py")),
    Bug("shift-max", "diff --shift 16 refused (the documented range is 0..16)", "renderer/imagediff/cli.py",
        "int(text) > MAX_SHIFT", "int(text) >= MAX_SHIFT",
        ("tests/test_imagediff.py", "tests/test_imagediff_contract.py", "tests/test_imagediff_motion.py")),
    Bug("mask-threshold-default", "diff's --mask-threshold defaults to 254, not 255", "renderer/imagediff/cli.py",
        "default=255.0,", "default=254.0,",
        ("tests/test_imagediff.py", "tests/test_imagediff_contract.py")),
    Bug("alpha-default", "diff's --alpha defaults to straight, not premultiplied", "renderer/imagediff/cli.py",
        'choices=ALPHA_MODES, default="premultiplied"', 'choices=ALPHA_MODES, default="straight"',
        ("tests/test_imagediff.py", "tests/test_imagediff_ci.py")),
    Bug("crops-shown", "the diff page draws 12 spot crops, not 24", "renderer/reports/diff_page.py",
        "CROPS_SHOWN = 24", "CROPS_SHOWN = 12", ("tests/test_reports.py", "tests/test_imagediff.py")),
    Bug("orbit-last-frame", "a turntable's last frame at the full orbit (360 degrees repeats the first frame)",
        "renderer/scene/model.py", "orbit_degrees * frame / frames)", "orbit_degrees * frame / max(frames - 1, 1))",
        ("tests/test_per_frame.py", "tests/test_cli.py")),
    Bug("auto-cull-mirror", "cull = \"auto\" culls back faces of a mirrored closed mesh",
        "renderer/scene/visibility.py", "if (determinant > 0) == (winding > 0):", "if winding > 0:",
        ("tests/test_visibility.py",)),
    Bug("array-table-lines", "an error in the n-th [[objects]] names the line of the one before",
        "renderer/scene/locate.py", "index = self._array_counts.get(name, 0)",
        "index = self._array_counts.get(name, 1)",
        ("tests/test_key_lines.py", "tests/test_scene_messages.py")),
    SET_START,
    # A third set, written from the documents' contracts (reference.md, transparency.md, reliability.md,
    # api.md, batch.md, reports.md, scene-format.md) in the reference's stages and the renderer modules the
    # first two sets leave alone, before reading which tests exist; the test files are the ones that name
    # the module or its contract, as a developer of that part would find them.
    Bug("add-blend-alpha", "blend = \"add\" adds the source alpha to the stored alpha (it keeps it)",
        "reference/blend.py", "        out[:, 3] = stored[:, 3]\n",
        "        out[:, 3] = np.minimum(255, alpha[:, 0].astype(np.int32) + stored[:, 3])\n",
        ("tests/test_blend.py",)),
    Bug("half-to-nearest", "the reference writes rgba16f rounded to nearest, not toward zero", "reference/output.py",
        "        return to_half_toward_zero(c)\n", "        return c.astype(np.float16)\n",
        ("tests/test_reference_stages.py", "tests/test_reference_parity.py")),
    Bug("resolve-divide", "the 4x resolve decodes UNORM8 as k / 255, not k * (1/255)", "reference/resolve.py",
        "stored.astype(np.float32) * np.float32(1.0 / 255.0)", "stored.astype(np.float32) / np.float32(255.0)",
        ("tests/test_reference_stages.py", "tests/test_reference_parity.py")),
    Bug("unorm8-half-up", "the reference's UNORM8 rounds halves up, not to even", "reference/output.py",
        "np.rint(np.clip(c, np.float32(0), np.float32(1)) * np.float32(255))",
        "np.floor(np.clip(c, np.float32(0), np.float32(1)) * np.float32(255) + np.float32(0.5))",
        ("tests/test_reference_stages.py", "tests/test_reference_parity.py")),
    Bug("line-snap-even", "lines snapped half to even on Mesa 22.3 (its util_iround rounds half away from zero)",
        "reference/rasterize.py", "return np.trunc(np.where(f >= 0, f + half, f - half)).astype(np.int64)",
        "return np.rint(f).astype(np.int64)", ("tests/test_reference_stages.py", "tests/test_reference_parity.py")),
    Bug("ref-threads-uncapped", "the reference's default thread count not capped at 8", "reference/pipeline.py",
        "return max(1, min(8, cpus))", "return max(1, cpus)", ("tests/test_reference_tiles.py",)),
    Bug("ref-threads-zero", "RENDERER_REFERENCE_THREADS=0 accepted", "reference/pipeline.py",
        "        if count < 1:\n", "        if count < 0:\n", ("tests/test_reference_tiles.py",)),
    Bug("shininess-zero", "shininess = 0 in the reference is pow(x, 0), NaN where x is 0 (the format says 1)",
        "reference/shaders.py", "    if shininess == 0.0:\n", "    if shininess < 0.0:\n",
        ("tests/test_reference_stages.py", "tests/test_reference_parity.py", "tests/test_analytic_lighting.py")),
    Bug("escape-ascii", "an error message's newline or ESC echoed raw (the fast path tests ASCII, not printable)",
        "renderer/errors.py", "    if text.isprintable():\n", "    if text.isascii():\n",
        ("tests/test_robust.py", "tests/test_reliability.py")),
    Bug("main-hint", "a misspelled main ('mian') gets no did-you-mean", "renderer/vulkan/compile_errors.py",
        'n=1, cutoff=0.5)', 'n=1, cutoff=0.8)', ("tests/test_reliability.py", "tests/test_custom_shaders.py")),
    Bug("cache-evict-newest", "the SPIR-V disk cache removes the most recently used entries first",
        "renderer/vulkan/spirvcache.py", "key=lambda record: record[1])", "key=lambda record: -record[1])",
        ("tests/test_reliability.py", "tests/test_robust.py", "tests/test_cli_contract.py")),
    Bug("cache-evict-to-cap", "the SPIR-V disk cache trimmed to its cap, not to 3/4 of it",
        "renderer/vulkan/spirvcache.py", "if total <= cap * 3 // 4:", "if total <= cap:",
        ("tests/test_reliability.py", "tests/test_robust.py", "tests/test_cli_contract.py")),
    Bug("pipeline-fifo", "the pipeline cache evicts the oldest built, not the least recently used",
        "renderer/vulkan/pipelines.py", "        self._pipelines.move_to_end(full)\n", "",
        ("tests/test_robust.py", "tests/test_api.py")),
    Bug("lights-limit", "a scene with 16 lights refused (at most 16 are allowed)", "renderer/scene/load.py",
        "if len(lights) > MAX_LIGHTS:", "if len(lights) >= MAX_LIGHTS:",
        ("tests/test_scene_validation.py", "tests/test_scene_contract.py")),
    Bug("triangle-budget", "the default triangle budget 16,777,216, not 33,554,432", "renderer/scene/load.py",
        "MAX_TRIANGLES = 1 << 25", "MAX_TRIANGLES = 1 << 24",
        ("tests/test_scene_validation.py", "tests/test_robust.py", "tests/test_reliability.py")),
    Bug("update-up-reset", "prepared.update(camera={eye}) resets up to [0, 1, 0] (the rest should stay)",
        "renderer/scene/updates.py", "        values = {}\n", "        values = {\"up\": (0.0, 1.0, 0.0)}\n",
        ("tests/test_per_frame.py", "tests/test_scene_preparation.py")),
    Bug("update-frame-zero", "prepared.update(frame=0) refused", "renderer/scene/updates.py",
        "        if not integer or frame < 0:",
        "        if not integer or frame <= 0:",
        ("tests/test_per_frame.py", "tests/test_scene_preparation.py")),
    Bug("digest-without-files",
        "a job's inputs_sha256 leaves out the shipped files (--resume keeps a job whose mesh changed)",
        "renderer/batching/inputs.py", "identity = [text, sorted(files.items()), sorted(dirs),",
        "identity = [text, sorted(dirs),", ("tests/test_batch.py", "tests/test_batch_spec_contract.py")),
    Bug("id-200-bytes", "a job id of exactly 200 bytes shortened (only longer ones are)", "renderer/batching/spec.py",
        "if len(job_id.encode()) <= MAX_ID_BYTES:", "if len(job_id.encode()) < MAX_ID_BYTES:",
        ("tests/test_batch_spec_contract.py", "tests/test_reliability.py")),
    Bug("summary-passed-first", "the golden summary lists passed checks before the failures",
        "renderer/reports/golden_summary.py",
        'key=lambda r: (r.get("status") not in BAD,', 'key=lambda r: (r.get("status") in BAD,',
        ("tests/test_pytest_plugin.py", "tests/test_reports.py")),
    Bug("crop-zoom", "the reports' crops enlarged 4x, not 8x", "renderer/reports/page.py",
        "ZOOM = 8 ", "ZOOM = 4 ", ("tests/test_reports.py", "tests/test_imagediff_contract.py")),
    SET_START,
    # A fourth set, written from the documents' contracts (cli.md, reliability.md, api.md, batch.md,
    # scene-format.md, diff.md, the plugin's options) before reading which tests exist, over the modules of
    # the issue's list and the other renderer/ modules the first three sets leave alone (outputs, sequence,
    # deadline, cachedir, drivers, api, cliargs): documented defaults, boundaries, precedence between an
    # option and the environment or an ini, paths relative to another folder, and odd shapes of output.
    Bug("ids-npy-refused", "--ids I.npy refused (only .png accepted)", "renderer/output.py",
        'if option == "--ids" and path.suffix.lower() not in (".png", ".npy"):',
        'if option == "--ids" and path.suffix.lower() not in (".png",):',
        ("tests/test_outputs.py", "tests/test_cli_contract.py")),
    Bug("nonfinite-all-channels", "a pixel with one NaN channel left out of the NaN/Inf count (only all-NaN "
        "pixels counted)", "renderer/output.py", "count = int(np.count_nonzero(~np.isfinite(image).all(axis=-1)))",
        "count = int(np.count_nonzero(~np.isfinite(image).any(axis=-1)))",
        ("tests/test_robust.py", "tests/test_outputs.py")),
    Bug("id-names-from-0", "object_names keyed from 0 (id 1 names the second object)", "renderer/outputs.py",
        'result["object_names"] = {i + 1: obj.name', 'result["object_names"] = {i: obj.name',
        ("tests/test_outputs.py", "tests/test_api.py")),
    Bug("normal-background-nan", "the normal output NaN on the background, not 0", "renderer/outputs.py",
        'result["normal"] = np.where(np.isnan(values), np.float32(0.0), values)', 'result["normal"] = values',
        ("tests/test_outputs.py", "tests/test_api.py")),
    Bug("sequence-png-level", "--png-level ignored by a sequence's frames (written at the default level)",
        "renderer/sequence.py", 'write_png(paths["-o"] % index, image, png_level)',
        'write_png(paths["-o"] % index, image)',
        ("tests/test_outputs.py", "tests/test_per_frame.py", "tests/test_cli_contract.py")),
    Bug("timeout-env-wins", "RENDERER_TIMEOUT wins over --timeout", "renderer/deadline.py",
        "    if _timeout is not None:\n        return _timeout\n    raw = os.environ.get(ENV)\n",
        "    raw = os.environ.get(ENV)\n    if _timeout is not None and not raw:\n        return _timeout\n",
        ("tests/test_cli_contract.py", "tests/test_robust.py")),
    Bug("cache-dir-home", "with neither RENDERER_CACHE_DIR nor XDG_CACHE_HOME the cache is ~/cache/renderer, "
        "not ~/.cache/renderer", "renderer/cachedir.py", 'Path.home() / ".cache"', 'Path.home() / "cache"',
        ("tests/test_reliability.py", "tests/test_cli_contract.py")),
    Bug("texture-limit", "the PNG texture size limit 128 MiB, not the documented 256 MiB", "renderer/files.py",
        '("RENDERER_MAX_TEXTURE_BYTES", 256 << 20)', '("RENDERER_MAX_TEXTURE_BYTES", 128 << 20)',
        ("tests/test_files.py", "tests/test_textures.py")),
    Bug("png-level-9", "--png-level 9 refused (the range is 0-9)", "renderer/cli.py",
        '"--png-level", type=_int, choices=range(10)', '"--png-level", type=_int, choices=range(9)',
        ("tests/test_cli_contract.py", "tests/test_cli.py")),
    Bug("help-on-stderr", "renderer with no command prints the help on stderr, not stdout", "renderer/cli.py",
        "            parser.print_help()\n            return 2\n",
        "            parser.print_help(sys.stderr)\n            return 2\n",
        ("tests/test_cli_contract.py", "tests/test_cli_commands.py")),
    Bug("orbit-two-frames", "--orbit with --frames 2 refused (N >= 2 is allowed)", "renderer/cliargs.py",
        "if args.orbit and args.frames < 2:", "if args.orbit and args.frames < 3:",
        ("tests/test_cli_contract.py", "tests/test_per_frame.py")),
    Bug("temp-suffix", "an atomic write's temporary loses the destination's suffix (.tmp, not .tmp.png)",
        "renderer/atomic.py", 'tmp = parent / f".{dest.name}.{tempfiles.tag()}.tmp{dest.suffix}"',
        'tmp = parent / f".{dest.name}.{tempfiles.tag()}.tmp"', ("tests/test_atomic.py",)),
    Bug("failed-write-leaves-temp", "a write that fails leaves its temporary file behind", "renderer/atomic.py",
        "        with contextlib.suppress(OSError):\n            tmp.unlink()\n",
        "        with contextlib.suppress(OSError):\n            pass\n",
        ("tests/test_atomic.py", "tests/test_robust.py")),
    Bug("driver-env-wins", "RENDERER_DRIVER wins over --driver", "renderer/drivers.py",
        'if spec is None and os.environ.get("RENDERER_DRIVER"):', 'if os.environ.get("RENDERER_DRIVER"):',
        ("tests/test_drivers.py",)),
    Bug("batch-not-equivalent-exit", "batch --compare exits 0 when a job is not equivalent",
        "renderer/batching/run.py",
        'code = 0 if summary["failed"] == 0 and summary.get("not_equivalent", 0) == 0 else 1',
        'code = 0 if summary["failed"] == 0 else 1', ("tests/test_batch.py",)),
    Bug("batch-retried-all", "batch.json's summary.retried counts every job, not those started more than once",
        "renderer/batching/run.py", '"retried": sum(r.get("attempts", 1) > 1',
        '"retried": sum(r.get("attempts", 1) >= 1',
        ("tests/test_batch.py",)),
    Bug("jobs-limit-equal", "a SPEC of exactly its [limits] jobs refused (only more are)", "renderer/batching/spec.py",
        "if start + count > max_jobs:", "if start + count >= max_jobs:",
        ("tests/test_batch_spec_contract.py", "tests/test_batch.py")),
    Bug("include-from-cwd", "a [shaders] include folder resolved against the working directory, not the "
        "scene's folder", "renderer/scene/load.py", "include_dirs.append((ctx.base_dir / d).resolve())",
        "include_dirs.append(Path(d).resolve())",
        ("tests/test_scene_contract.py", "tests/test_custom_shaders.py", "tests/test_scene_validation.py")),
    Bug("height-16384", "output.height = 16384 refused (the range is 1..16384)", "renderer/scene/load.py",
        'height = t.take("height", "int", minimum=1, maximum=MAX_DIMENSION)',
        'height = t.take("height", "int", minimum=1, maximum=MAX_DIMENSION - 1)',
        ("tests/test_scene_validation.py", "tests/test_scene_contract.py")),
    Bug("grow-no-diagonal", "a point's or line's edge mask grown to a plus, not by a pixel all round "
        "(the diagonal neighbours left out)", "renderer/edges.py", "grown[:, 1:] |= grown[:, :-1].copy()",
        "grown[:, 1:] |= mask[:, :-1]", ("tests/test_edges.py",)),
    Bug("edge-tolerance-2", "the edge mask's default tolerance 2 sub-pixel steps, not the documented 3",
        "renderer/edges.py", "subpixels: float = 3.0", "subpixels: float = 2.0", ("tests/test_edges.py",)),
    Bug("ignore-zero-width", "diff --ignore X,Y,0,H accepted (W and H must be positive)",
        "renderer/imagediff/compare.py", "    if w <= 0 or h <= 0:\n", "    if w < 0 or h <= 0:\n",
        ("tests/test_imagediff.py", "tests/test_imagediff_contract.py")),
    Bug("ini-threshold-wins", "the ini's golden_threshold wins over --golden-threshold", "renderer/pytest_plugin.py",
        'if given is None and config.getini("golden_" + what):', 'if config.getini("golden_" + what):',
        ("tests/test_pytest_plugin.py", "tests/test_pytest_plugin_contract.py")),
    Bug("hash-library-at-root", "--golden-generate-hash-library written relative to the rootdir, not where "
        "pytest runs", "renderer/pytest_plugin.py",
        "state.generate_hash_library = Path(config.invocation_params.dir, generate)",
        "state.generate_hash_library = Path(root, generate)",
        ("tests/test_pytest_plugin.py", "tests/test_pytest_plugin_contract.py")),
    Bug("frames-fps-zero", "Session.frames(fps=0) accepted (fps must be > 0)", "renderer/api.py",
        "low is not None and not value > low):", "low is not None and value < low):",
        ("tests/test_api.py", "tests/test_per_frame.py")),
    SET_START,
    # A fifth set, written from the documents' contracts (compare.md, diff.md, reports.md, api.md, batch.md,
    # shaders.md, drivers.md, cli.md) before the tests were read, in renderer modules the first four lists
    # leave alone (equivalence, sequences, readback, pieces, calibration, the quick exit, compile errors, the
    # defines' merge; imagediff's spots, shift, net change, report and bands; the compare page; a batch's
    # worker and Python entry; the builder, prepared updates, samplers, Session.frames); each names the test
    # files that name its module or contract.
    Bug("worst-eight", "compare's report lists at most 8 worst differences, not 16", "renderer/equivalence.py",
        "WORST = 16  #", "WORST = 8  #", ("tests/test_compare.py",)),
    # doc: compare.md "worst, up to 16 differences ..., the largest first"
    Bug("worst-smallest-first", "compare's worst differences listed smallest first", "renderer/equivalence.py",
        'entries.sort(key=lambda e: (-e["diff"], e["cause"] != "unknown"))',
        'entries.sort(key=lambda e: (e["diff"], e["cause"] != "unknown"))', ("tests/test_compare.py",)),
    # doc: compare.md "the largest first"
    Bug("upstream-colour", "compare --diff colours an upstream difference (0, 255, 200), not cyan (0, 200, 255)",
        "renderer/equivalence.py", '"upstream difference": (0, 200, 255), "unknown"',
        '"upstream difference": (0, 255, 200), "unknown"', ("tests/test_compare.py", "tests/test_reports.py")),
    # doc: compare.md's diff image legend
    Bug("sequence-npy-or-png", "a sequence given both -o and --npy writes no .npy frames", "renderer/sequence.py",
        '        if "--npy" in paths:\n', '        elif "--npy" in paths:\n',
        ("tests/test_outputs.py", "tests/test_per_frame.py", "tests/test_cli.py")),
    # doc: cli.md, -o and --npy patterns for --frames
    Bug("linear-read-view", "an image read from a linear target is a view that the next frame overwrites",
        "renderer/vulkan/resources.py",
        "        if out is None:\n            return view.copy()\n        np.copyto(out, view)",
        "        if out is None:\n            return view\n        np.copyto(out, view)",
        ("tests/test_readback.py", "tests/test_api.py", "tests/test_per_frame.py")),
    # doc: api.md "Each image is a new array the caller may keep."
    Bug("piece-first-vertex", "a plain draw recorded in pieces draws its first piece again for every piece",
        "renderer/vulkan/backend.py", "vk.vkCmdDraw(cb, count, 1, first, 0)", "vk.vkCmdDraw(cb, count, 1, 0, 0)",
        ("tests/test_flush_pieces.py",)),
    # doc: performance.md, pieces give the whole draw's image
    Bug("calibrate-keeps-record", "a calibration that finds no rule set keeps the driver's earlier record",
        "renderer/calibration/cli.py", "    if result.chosen is None:\n        forget(info)\n",
        "    if result.chosen is None:\n", ("tests/test_calibration.py",)),
    # doc: drivers.md "removes any record for the driver; exits 1"
    Bug("quick-exit-no-atexit", "the command's quick exit skips the atexit handlers", "renderer/process.py",
        "    atexit._run_exitfuncs()", "    pass", ("tests/test_startup.py", "tests/test_robust.py")),
    # doc: process.py / performance.md "Start-up": once main has returned, the atexit handlers run
    Bug("progress-off-on-terminal", "a sequence shows no progress bar on a terminal unless --progress",
        "renderer/sequence.py", "disable=None if progress is None else not progress",
        "disable=True if progress is None else not progress",
        ("tests/test_per_frame.py", "tests/test_cli_contract.py", "tests/test_cli.py", "tests/test_speed.py")),
    # doc: cli.md "A progress bar with frames/s shows on stderr when it is a terminal"
    Bug("errors-shown-six", "a compile error line lists the first 6 errors, not 8", "renderer/vulkan/compile_errors.py",
        "MAX_SHOWN = 8  #", "MAX_SHOWN = 6  #", ("tests/test_reliability.py", "tests/test_custom_shaders.py")),
    # doc: shaders.md "every error of the stage, each with its file and line (the first 8, then a count)"
    Bug("define-loses", "a -D NAME=VALUE loses to the scene's [shaders] define of the same name",
        "renderer/scene/load.py",
        "merged[_check_define(name, value, None, options_origin, python)] = str(value)",
        "merged.setdefault(_check_define(name, value, None, options_origin, python), str(value))",
        ("tests/test_custom_shaders.py", "tests/test_scene_contract.py", "tests/test_cli_contract.py")),
    # doc: shaders.md "-D NAME=VALUE and -I DIR on the command line add to them (and win)"
    Bug("spots-fewest-first", "diff's spots of equal largest difference listed fewest bad pixels first, not most",
        "renderer/imagediff/spots.py",
        'spots.sort(key=lambda s: (-s["max_abs"], -s["bad_pixels"], s["y"], s["x"]))',
        'spots.sort(key=lambda s: (-s["max_abs"], s["bad_pixels"], s["y"], s["x"]))',
        ("tests/test_imagediff.py", "tests/test_imagediff_ci.py")),
    # doc: docs/diff.md, Spots: "Spots are ordered worst first (largest difference, then most bad pixels)."
    Bug("offset-match-down", "diff --offset-match N misses a match N pixels below (a sprite moved down fails)",
        "renderer/imagediff/shift.py",
        "    for dy in range(-n, n + 1):\n",
        "    for dy in range(-n, n):\n",
        ("tests/test_imagediff.py", "tests/test_imagediff_motion.py", "tests/test_imagediff_contract.py")),
    # doc: docs/diff.md, usage table: "`--offset-match N` | strict position deviation: a pixel passes if one
    #      pixel of the other image at most N away matches it on every channel within the threshold, checked both ways"
    Bug("netchange-sigmas", "--shift's rounding-and-noise allowance 3 standard deviations, not the documented 6",
        "renderer/imagediff/netchange.py",
        "SIGMAS = 6.0", "SIGMAS = 3.0",
        ("tests/test_imagediff_motion.py", "tests/test_imagediff_contract.py")),
    # doc: docs/diff.md, Motion: "and *rounding, noise and lattice*, 6 standard deviations of the sum of
    #      independent errors ... 6·√(|T|·((s_A² + s_B²)/12 + t²/3) + Σ_T (B − A)²)"
    Bug("netchange-half-x", "--shift's net-change tiles offset by half a tile along y only (two tilings, not four)",
        "renderer/imagediff/netchange.py",
        "            for half_x in {0, size // 2}:\n",
        "            for half_x in {0}:\n",
        ("tests/test_imagediff_motion.py", "tests/test_imagediff_contract.py")),
    # doc: docs/diff.md, Motion: "Tiles are 32 pixels square and every doubling of that up to the image's
    #      smaller side (less N on each side), each size in four tilings offset by half a tile"
    Bug("json-shift-mode-always", "diff's JSON thresholds.shift_mode is \"range\" without --shift or --offset-match, "
        "not null", "renderer/imagediff/report.py",
        '"shift_mode": o.shift_mode if o.shift else None,',
        '"shift_mode": o.shift_mode,',
        ("tests/test_imagediff.py", "tests/test_imagediff_contract.py")),
    # doc: docs/diff.md, JSON fields: "`shift` (N of `--shift` or `--offset-match`, 0 if neither), `shift_mode`
    #      (`range`, `offset`, or null)"
    Bug("alpha-only-both", "diff compares no alpha unless both images store it (a translucent RGBA equals its RGB)",
        "renderer/imagediff/bands.py",
        'has_alpha = (a.has_alpha or b.has_alpha) and alpha != "ignore"',
        'has_alpha = (a.has_alpha and b.has_alpha) and alpha != "ignore"',
        ("tests/test_imagediff.py", "tests/test_imagediff_ci.py")),
    # doc: docs/diff.md, Channel layouts: "no alpha is opaque: an image without alpha against one with alpha is
    #      compared as if its alpha were full scale everywhere" ... "while a translucent pixel against a file
    #      without alpha is a difference in alpha (`reason` `layout` when nothing else differs)."
    Bug("compare-legend-shifted", "the compare page's legend gives each cause the pixel count of the one before "
        "(the first cause the equal pixels)", "renderer/reports/compare_page.py",
        "idx = causes.index(cause) + 1 if cause in causes else None",
        "idx = causes.index(cause) if cause in causes else None",
        ("tests/test_reports.py",)),
    # doc: docs/reports.md: "`renderer compare SCENE --html OUT.html`: EQUIVALENT / NOT EQUIVALENT, the
    #      cause-colored image with its legend (pixels per cause)"
    Bug("frames-last-unequal", "diff of two animations reports the last unequal frame, not the first",
        "renderer/imagediff/compare.py",
        "pick = unequal[0] if unequal else",
        "pick = unequal[-1] if unequal else",
        ("tests/test_imagediff.py", "tests/test_imagediff_ci.py")),
    # doc: docs/diff.md, Animations: "The statistics, heatmap and report are those of the first unequal frame
    #      (or, when all are equal, of the frame with the most bad pixels)"
    Bug("worker-file-from-scene-dir", "a batch job's shader or include error names the file relative to the "
        "scene's folder (lib/broken.glsl), not as the user sees it (scenes/lib/broken.glsl)",
        "renderer/batching/worker.py",
        'exc.file = os.path.relpath(path[len(tree):], task["client_cwd"])',
        'exc.file = os.path.relpath(path[len(tree):], task["scene_dir"])',
        ("tests/test_batch.py", "tests/test_batch_spec_contract.py")),
    # doc: docs/batch.md: "... and a shader error inside an include named by the include's path as the user sees it,
    #      never a worker's copy" (example: error: scenes/lib/broken.glsl:3: ...)
    Bug("worker-override-origins", "a batch job's invalid override named `command line:`, not the SPEC line "
        "that set it", "renderer/batching/worker.py",
        'override_origins=task.get("origins"))', "override_origins=None)",
        ("tests/test_batch.py", "tests/test_batch_spec_contract.py")),
    # doc: docs/batch.md: "except that an invalid override is named by the SPEC line that set it (`spec.toml:7:`) where
    #      render says `command line:`" (example: error: spec.toml:22: materials[0].shininess: ...)
    Bug("builder-job-name-from-1", "renderer.batch names a SceneBuilder job job1, job2, ... (job<index> + 1), "
        "not job0, job1, ...", "renderer/batching/python.py",
        'path = folder / f"job{i}.toml"', 'path = folder / f"job{i + 1}.toml"',
        ("tests/test_batch.py", "tests/test_api.py")),
    # doc: docs/api.md: "where `scene` may also be a `SceneBuilder` (written with `to_toml` to a temporary folder; its
    #      default name is `job<index>`)" (example: job0_shininess-8 ok (72, 96, 4))
    Bug("batch-record-path-relative", "renderer.batch(..., outdir=\"out\") records each PNG's path as given "
        "(out/x.png), not its absolute path", "renderer/batching/python.py",
        'record["path"] = None if png is None else str(png.resolve())',
        'record["path"] = None if png is None else str(png)',
        ("tests/test_batch.py", "tests/test_api.py")),
    # doc: docs/api.md: "With `outdir`, the PNGs and batch.json are written there and each record has `path`, the PNG's
    #      absolute path"
    Bug("to-toml-default-cwd", "SceneBuilder(base_dir=D).to_toml() writes mesh/shader/include paths relative "
        "to the current directory, not to base_dir", "renderer/scene/builder.py",
        "Path(self.base_dir if directory is None else directory)",
        "Path(Path.cwd() if directory is None else directory)",
        ("tests/test_scene_builder_contract.py", "tests/test_api.py")),
    # doc: docs/api.md: "paths to meshes, shaders, twins and include folders relative to `directory`, the folder the
    #      file is to be saved in (default `base_dir`)"
    Bug("update-frame-info-stale", "prepared.update(frame=, time=) alone (and a turntable without orbit) keeps "
        "the previous frame block: shaders see the old frame.frame_info", "renderer/scene/prepared.py",
        "return PreparedScene(scene, previous.objects, layouts.pack_frame(scene), previous.key, capture, outputs)",
        "return PreparedScene(scene, previous.objects, previous.frame_block, previous.key, capture, outputs)",
        ("tests/test_prepared.py", "tests/test_per_frame.py", "tests/test_custom_shaders.py")),
    # doc: docs/api.md: "`frame`, `time`: what shaders see as `frame.frame_info`." and "Each image is bit-identical to
    #      the image of that frame's scene written out and rendered from scratch"
    Bug("sampler-trailing-comment", "`uniform sampler2D NAME;  // comment` refused as a sampler the renderer "
        "cannot bind", "renderer/scene/samplers.py",
        r'[A-Za-z_][A-Za-z0-9_]*[ \t]*;[ \t]*(//.*)?$")', r'[A-Za-z_][A-Za-z0-9_]*[ \t]*;[ \t]*$")',
        ("tests/test_samplers.py", "tests/test_custom_shaders.py", "tests/test_textures.py")),
    # doc: docs/shaders.md: "every line of the shader file that is `uniform sampler2D NAME;` (alone on its line, a
    #      trailing `//` comment allowed; ...) names the texture NAME" (example: uniform sampler2D checker;   // the
    #      scene's [[textures]] entry "checker")
    Bug("frames-updates-in-place", "session.frames(prepared, updates) leaves `prepared` at the last update "
        "(it updates the caller's scene, not a copy)", "renderer/api.py",
        "    current = copy.copy(base)\n", "    current = base\n",
        ("tests/test_api.py", "tests/test_per_frame.py")),
    # doc: docs/api.md: "`session.frames(prepared, updates)` ... it works on a copy, so `prepared` itself is left as it
    #      was"
    SET_START,
    # A sixth set, written the same way (from scene-format.md, textures.md, culling.md, transparency.md, api.md,
    # cli.md, batch.md, diff.md, compare.md, reports.md, drivers.md and reliability.md, before the tests were read),
    # spread over eighteen renderer modules; each runs the test files its writer named from docs/testing.md's
    # table and, for a bug against api.md, batch.md, cli.md, compare.md, shaders.md, drivers.md or diff.md, that
    # document's tests/test_doc_claims_*.py (written from the documents, blind to this list).
    Bug('object-name-from-1',
        'an unnamed object is named object1, object2, ... (index + 1), not object0, object1',
        'renderer/scene/load.py',
        'name = t.take("name", "str", default=f"object{index}")',
        'name = t.take("name", "str", default=f"object{index + 1}")',
        ('tests/test_scene_contract.py', 'tests/test_api.py')),
    Bug('texture-filter-linear',
        'a texture without `filter` is sampled bilinearly, not nearest',
        'renderer/scene/load.py',
        'filter=t.take("filter", "str", default="nearest", choices=TEXTURE_FILTERS)',
        'filter=t.take("filter", "str", default="linear", choices=TEXTURE_FILTERS)',
        ('tests/test_scene_contract.py', 'tests/test_textures.py')),
    Bug('mip-mean-truncated',
        "a mip level's texels are the integer mean rounded down, not half up",
        'renderer/scene/textures.py',
        'out[r0:r1] = (sums + count // 2) // count',
        'out[r0:r1] = sums // count',
        ('tests/test_mipmaps.py', 'tests/test_textures.py')),
    Bug('mip-side-rounded-up',
        "a mip level's odd side is halved rounding up (5 x 3 -> 3 x 2, a level too many)",
        'renderer/scene/textures.py',
        'half = max(1, size // 2)',
        'half = max(1, (size + 1) // 2)',
        ('tests/test_mipmaps.py', 'tests/test_textures.py')),
    Bug('auto-cull-custom-fragment',
        'cull = "auto" culls back faces of a closed mesh drawn by a custom fragment shader (only a custom vertex '
        'shader keeps them)',
        'renderer/scene/visibility.py',
        '    if obj.shader is not None:\n',
        '    if obj.shader is not None and obj.shader.vertex is not None:\n',
        ('tests/test_visibility.py', 'tests/test_explain_record.py')),
    Bug('auto-cull-transparent',
        'cull = "auto" culls the back faces of a transparent closed mesh',
        'renderer/scene/visibility.py',
        '    if obj.material.transparent:\n        return "none", "auto: transparent (its back faces show through '
        'its front faces)"\n',
        '',
        ('tests/test_visibility.py', 'tests/test_blend.py')),
    Bug('skip-custom-vertex',
        "an object drawn by a custom vertex shader is skipped when its mesh's box is outside the view volume",
        'renderer/scene/visibility.py',
        'if not capture and not custom_vertex and corners is not None:',
        'if not capture and corners is not None:',
        ('tests/test_visibility.py', 'tests/test_custom_shaders.py')),
    Bug('screen-order-minus-z',
        'with the screen projection transparent objects are drawn nearest first (sorted by -z, not z)',
        'renderer/scene/variant.py',
        'depth[i] = float(view[2] / view[3]) if scene.camera.projection == "screen" else -float(view[2] / view[3])',
        'depth[i] = -float(view[2] / view[3])',
        ('tests/test_blend.py', 'tests/test_explain_record.py')),
    Bug('sphere-v-from-south',
        "the built-in sphere's texture v runs from 0 at the south pole, not the north",
        'renderer/scene/meshes.py',
        'texcoords = np.stack([p / (2 * np.pi), t / np.pi], axis=-1)',
        'texcoords = np.stack([p / (2 * np.pi), 1 - t / np.pi], axis=-1)',
        ('tests/test_textures.py', 'tests/test_builtin_meshes.py', 'tests/test_samplers.py')),
    Bug('teapot-size-largest-side',
        "the teapot's size scales its largest side (its width), not its height",
        'renderer/scene/meshes.py',
        'mesh.positions = (mesh.positions - centre) * (size / (hi[1] - lo[1]))',
        'mesh.positions = (mesh.positions - centre) * (size / (hi - lo).max())',
        ('tests/test_scene_contract.py', 'tests/test_builtin_meshes.py')),
    Bug('transform-last-first',
        "an object's transform steps applied last first (translate then scale scales the translation)",
        'renderer/scene/transforms.py',
        '        m = t @ m\n',
        '        m = m @ t\n',
        ('tests/test_transforms.py', 'tests/test_scene_builder_contract.py', 'tests/test_scene_contract.py')),
    Bug('to-toml-include-kept',
        'SceneBuilder.to_toml(directory) leaves [shaders] include folders relative to base_dir (only meshes, shaders '
        'and twins are moved)',
        'renderer/scene/builder.py',
        'shaders["include"] = [moved(d) for d in shaders["include"]]',
        'shaders["include"] = list(shaders["include"])',
        ('tests/test_scene_builder_contract.py', 'tests/test_api.py', 'tests/test_doc_claims_api.py')),
    Bug('sampler-comments-read',
        'a commented-out `// uniform sampler2D NAME;` line (or one with a trailing // comment) refused as a sampler '
        'the renderer cannot bind',
        'renderer/scene/samplers.py',
        'for number, line in enumerate(_code_lines(text), start=1):',
        'for number, line in enumerate(raw, start=1):',
        ('tests/test_samplers.py', 'tests/test_custom_shaders.py', 'tests/test_doc_claims_cli.py')),
    Bug('viewport-height-width',
        "the outputs' viewport is (0, 0, H, W, 0, 1), not (0, 0, W, H, 0, 1)",
        'renderer/outputs.py',
        '"viewport": np.array([0.0, 0.0, out.width, out.height, 0.0, 1.0])',
        '"viewport": np.array([0.0, 0.0, out.height, out.width, 0.0, 1.0])',
        ('tests/test_outputs.py', 'tests/test_api.py', 'tests/test_doc_claims_api.py')),
    Bug('linear-depth-is-window',
        'render --linear-depth L.npy writes the window depth, not the distance along the view axis',
        'renderer/cli.py',
        'array = outputs["linear_depth" if option == "--linear-depth" else OUTPUT_OPTIONS[option]]',
        'array = outputs[OUTPUT_OPTIONS[option]]',
        ('tests/test_outputs.py', 'tests/test_cli_contract.py', 'tests/test_cli.py', 'tests/test_doc_claims_cli.py')),
    Bug('api-samples-dropped',
        "renderer.render(scene, samples=4) (and prepare, Session.render) renders at the scene's samples",
        'renderer/api.py',
        '("output.height", height), ("output.samples", samples),',
        '("output.height", height),',
        ('tests/test_api.py', 'tests/test_scene_builder_contract.py', 'tests/test_doc_claims_api.py')),
    Bug('sweep-label-no-index',
        'a swept `camera.eye.2` is named `eye` in job ids, not `eye2`',
        'renderer/batching/spec.py',
        'label = names[-1] + (parts[-1] if parts[-1].isdigit() and names[-1] != parts[-1] else "")',
        'label = names[-1]',
        ('tests/test_batch_spec_contract.py', 'tests/test_batch.py', 'tests/test_doc_claims_api.py')),
    Bug('record-scene-joined',
        "batch.json's `scene` is the SPEC's folder joined with the scene path, not the path as written in the SPEC "
        '(and --resume then reruns every job of a SPEC in another folder)',
        'renderer/batching/run.py',
        'record = {"id": job.id, "scene": job.scene,',
        'record = {"id": job.id, "scene": job.shown,',
        ('tests/test_batch.py', 'tests/test_doc_claims_api.py')),
    Bug('lost-workers-finisher',
        "batch.json's lost_workers lists the worker that finished the job (every job started once has its own worker "
        'there)',
        'renderer/batching/run.py',
        '                if record["worker"] in lost:\n                    lost.remove(record["worker"])\n',
        '',
        ('tests/test_batch.py', 'tests/test_doc_claims_api.py')),
    Bug('max-bad-percent-of-all',
        'diff --max-bad P% with --ignore allows P% of all the pixels, the ignored ones included',
        'renderer/imagediff/compare.py',
        'allowed = o.max_bad.allowed(n_judged)',
        'allowed = o.max_bad.allowed(a.width * a.height)',
        ('tests/test_imagediff.py', 'tests/test_imagediff_contract.py',
         'tests/test_imagediff_ci.py', 'tests/test_doc_claims_diff.py')),
    Bug('psnr-inf-as-na',
        "diff's line says `psnr n/a dB` for identical images, not `psnr inf dB`",
        'renderer/imagediff/compare.py',
        'f"psnr {_fmt(self.psnr, \'inf\' if self.rmse == 0 else \'n/a\')} dB{extra}")',
        'f"psnr {_fmt(self.psnr, \'n/a\')} dB{extra}")',
        ('tests/test_imagediff.py', 'tests/test_imagediff_contract.py', 'tests/test_doc_claims_diff.py')),
    Bug('unknown-not-red',
        'compare --diff colours a pixel by the first cause found there, so an unknown difference after an explained '
        'one is not red',
        'renderer/equivalence.py',
        'np.where((current == 0) | (index == len(CAUSES)), index, current)',
        'np.where(current == 0, index, current)',
        ('tests/test_compare.py', 'tests/test_compare_twins.py',
         'tests/test_reports.py', 'tests/test_doc_claims_cli.py')),
    Bug('summary-links-leave',
        'the golden summary links an artifact path with `..` (outside the results folder)',
        'renderer/reports/golden_summary.py',
        'if path.is_absolute() or ".." in path.parts or ":" in path.parts[0]:',
        'if path.is_absolute() or ":" in path.parts[0]:',
        ('tests/test_pytest_plugin.py', 'tests/test_reports.py')),
    Bug('icd-plain-name-first',
        "a driver folder holding lvp_icd.json and lvp_icd.x86_64.json gives lvp_icd.json (this machine's "
        'architecture not first)',
        'renderer/drivers.py',
        'return 0 if machine and middle == f".{machine}" else 1 if middle == "" else 2',
        'return 0 if middle == "" else 1 if machine and middle == f".{machine}" else 2',
        ('tests/test_drivers.py', 'tests/test_doc_claims_cli.py')),
    Bug('sequence-strict-ignored',
        'render --frames N --strict warns about NaN or Inf pixels and writes the frames (exit 0) instead of exit 1 '
        'with nothing written',
        'renderer/sequence.py',
        'check_finite(image, strict, index)',
        'check_finite(image, frame=index)',
        ('tests/test_per_frame.py', 'tests/test_robust.py', 'tests/test_cli_contract.py')),
    SET_START,
    # A seventh set, written by a writer who had read none of the tests, from fourteen documents, over twenty
    # renderer modules (no more than two bugs in one), once every user document had been read claim by claim
    # against the tests; each runs the files its writer chose and its document's tests/test_doc_claims_*.py.
    Bug('png-level-default-6',
        'render writes its PNGs at zlib level 6 unless --png-level says otherwise, not 1',
        'renderer/output.py',
        'DEFAULT_PNG_LEVEL = 1  #',
        'DEFAULT_PNG_LEVEL = 6  #',
        ('tests/test_cli_contract.py', 'tests/test_cli.py', 'tests/test_doc_claims_cli.py')),
    Bug('interrupt-exit-1',
        'Ctrl-C during render, watch or compare exits 1, not 130',
        'renderer/cli.py',
        '        print("error: interrupted", file=sys.stderr)\n        return 130\n',
        '        print("error: interrupted", file=sys.stderr)\n        return 1\n',
        ('tests/test_cli_commands.py', 'tests/test_reliability.py', 'tests/test_doc_claims_cli.py')),
    Bug('crop-size-16',
        "the report pages' crops are 16x16-pixel windows, not 24x24",
        'renderer/reports/page.py',
        'CROP_SIZE = 24  #',
        'CROP_SIZE = 16  #',
        ('tests/test_reports.py', 'tests/test_imagediff.py', 'tests/test_doc_claims_reliability.py')),
    Bug('results-missing-not-first',
        'results.json and index.html list a missing golden among the passed checks, not first with the failures',
        'renderer/pytest_plugin.py',
        'records.sort(key=lambda r: (r.get("status") not in ("failed", "missing", "error"), r.get("nodeid", ""),',
        'records.sort(key=lambda r: (r.get("status") not in ("failed", "error"), r.get("nodeid", ""),',
        ('tests/test_pytest_plugin.py', 'tests/test_pytest_plugin_contract.py', 'tests/test_doc_claims_diff.py')),
    Bug('second-unnamed-check-2',
        'a second unnamed golden check in one test is named NAME_2, not NAME_1',
        'renderer/pytest_plugin.py',
        'name = f"{module}.{test}" if self._count == 0 else f"{module}.{test}_{self._count}"',
        'name = f"{module}.{test}" if self._count == 0 else f"{module}.{test}_{self._count + 1}"',
        ('tests/test_pytest_plugin.py', 'tests/test_pytest_plugin_contract.py', 'tests/test_doc_claims_diff.py')),
    Bug('frame-id-3-digits',
        "a turntable job's id ends in _017, not _0017",
        'renderer/batching/spec.py',
        'job_id = _short_id(base if frame is None else f"{base}_{frame:04d}")',
        'job_id = _short_id(base if frame is None else f"{base}_{frame:03d}")',
        ('tests/test_batch_spec_contract.py', 'tests/test_batch.py', 'tests/test_doc_claims_reliability.py',
         'tests/test_doc_claims_api.py')),
    Bug('batch-no-linear-depth',
        'a batch job with outputs = ["depth"] writes <id>.depth.npy but no <id>.linear_depth.npy',
        'renderer/outputs.py',
        'OUTPUT_FILES = {"depth": (("depth", ".npy"), ("linear_depth", ".npy")), "normal": (("normal", ".npy"),),',
        'OUTPUT_FILES = {"depth": (("depth", ".npy"),), "normal": (("normal", ".npy"),),',
        ('tests/test_batch_spec_contract.py', 'tests/test_outputs.py', 'tests/test_batch.py',
         'tests/test_doc_claims_reliability.py', 'tests/test_doc_claims_api.py')),
    Bug('screen-linear-depth',
        'linear_depth of a `screen` scene is computed through clip_from_view (-depth), not the window depth itself',
        'renderer/outputs.py',
        '    if scene.camera.projection == "screen":\n        return d.astype(np.float32)\n',
        '',
        ('tests/test_outputs.py', 'tests/test_api.py', 'tests/test_doc_claims_api.py')),
    Bug('summary-three-digits',
        "diff's summary line gives its figures to three significant digits, not four",
        'renderer/imagediff/compare.py',
        '    return f"{value:.4g}"\n',
        '    return f"{value:.3g}"\n',
        ('tests/test_imagediff.py', 'tests/test_imagediff_contract.py', 'tests/test_doc_claims_diff.py')),
    Bug('animation-frame-0-based',
        'diff of two animations names the first unequal frame from 0 (`frame 1 of 3` for the second)',
        'renderer/imagediff/compare.py',
        'gate = f"frame {self.frame + 1} of {self.frames}: {gate}"',
        'gate = f"frame {self.frame} of {self.frames}: {gate}"',
        ('tests/test_imagediff.py', 'tests/test_imagediff_ci.py', 'tests/test_doc_claims_diff.py')),
    Bug('frames-bad-pixels-empty-list',
        'diff --json of two still images gives frames.bad_pixels [], not null',
        'renderer/imagediff/report.py',
        '"bad_pixels": list(result.frame_bad_pixels) or None}',
        '"bad_pixels": list(result.frame_bad_pixels)}',
        ('tests/test_imagediff.py', 'tests/test_imagediff_contract.py', 'tests/test_doc_claims_diff.py')),
    Bug('truth-corner-rays',
        "the accuracy ground truth casts its rays from sub-pixel corners: the one-ray truth is the pixel's corner, "
        'not its centre',
        'renderer/accuracy/groundtruth.py',
        '    offsets = (np.arange(n) + 0.5) / n\n',
        '    offsets = np.arange(n) / n\n',
        ('tests/test_accuracy.py',)),
    Bug('add-opaque-at-1',
        'a material with blend = "add" and opacity 1 is drawn as opaque (replacing what is behind it)',
        'renderer/scene/model.py',
        '        return self.opacity < 1.0 or self.blend == "add"\n',
        '        return self.opacity < 1.0\n',
        ('tests/test_blend.py', 'tests/test_scene_contract.py', 'tests/test_doc_claims_render.py')),
    Bug('auto-cull-near-w-only',
        'cull = "auto" culls back faces of a closed mesh whose box reaches in front of the near plane (only w > 0 is '
        'tested)',
        'renderer/scene/visibility.py',
        'if not ((clip[:, 2] > err[:, 2]) & (clip[:, 3] > err[:, 3])).all():',
        'if not (clip[:, 3] > err[:, 3]).all():',
        ('tests/test_visibility.py', 'tests/test_explain_record.py', 'tests/test_doc_claims_render.py')),
    Bug('errors-count-zero-more',
        'a shader with exactly 8 compile errors says `(and 0 more error(s))`',
        'renderer/vulkan/compile_errors.py',
        '    if len(shown) > MAX_SHOWN:\n',
        '    if len(shown) >= MAX_SHOWN:\n',
        ('tests/test_custom_shaders.py', 'tests/test_reliability.py', 'tests/test_doc_claims_cli.py')),
    Bug('include-shader-folder-last',
        "the shader file's own folder is searched after the scene's include folders and shaders/: a same-named file "
        "there (inc/t.frag, shaders/mesh.frag) is compiled in place of the user's",
        'renderer/vulkan/spirv.py',
        'return user, wrapper, [str(user.parent)] + includes, defines',
        'return user, wrapper, includes + [str(user.parent)], defines',
        ('tests/test_custom_shaders.py', 'tests/test_files.py', 'tests/test_doc_claims_cli.py')),
    Bug('spec-limit-variable',
        'RENDERER_MAX_SPEC_BYTES is ignored (the limit reads RENDERER_MAX_SPECS_BYTES)',
        'renderer/files.py',
        '"spec": ("RENDERER_MAX_SPEC_BYTES", 16 << 20)',
        '"spec": ("RENDERER_MAX_SPECS_BYTES", 16 << 20)',
        ('tests/test_files.py', 'tests/test_batch_spec_contract.py', 'tests/test_doc_claims_reliability.py')),
    Bug('plane-subdivisions-2048',
        'a plane with subdivisions = 4096 refused (the documented range is 1-4096)',
        'renderer/scene/meshes.py',
        '"plane": {"size": (float, 2.0, 0.0, None), "subdivisions": (int, 1, 1, 4096)},',
        '"plane": {"size": (float, 2.0, 0.0, None), "subdivisions": (int, 1, 1, 2048)},',
        ('tests/test_scene_contract.py', 'tests/test_builtin_meshes.py', 'tests/test_doc_claims_scene.py')),
    Bug('driver-one-variable',
        "--driver sets VK_ICD_FILENAMES alone: a user's VK_DRIVER_FILES still wins in the loader",
        'renderer/drivers.py',
        '    for variable in LOADER_VARIABLES:\n        os.environ[variable] = icd\n',
        '    os.environ["VK_ICD_FILENAMES"] = icd\n',
        ('tests/test_drivers.py', 'tests/test_startup.py', 'tests/test_doc_claims_cli.py')),
    Bug('legend-no-unknown',
        "compare's report legend leaves out `unknown` (red)",
        'renderer/equivalence.py',
        '"legend": {c: list(CAUSE_COLORS[c]) for c in CAUSES}',
        '"legend": {c: list(CAUSE_COLORS[c]) for c in CAUSES if c != "unknown"}',
        ('tests/test_compare.py', 'tests/test_reports.py', 'tests/test_doc_claims_cli.py')),
    Bug('mip-chain-stops-at-side-1',
        "a non-square mipmapped texture's chain stops when its shorter side reaches 1 (5 x 3 -> 2 x 1, no 1 x 1)",
        'renderer/scene/textures.py',
        '    while max(levels[-1].shape[:2]) > 1:\n',
        '    while min(levels[-1].shape[:2]) > 1:\n',
        ('tests/test_mipmaps.py', 'tests/test_textures.py', 'tests/test_doc_claims_render.py')),
    Bug('checker-color-truncated',
        "a checker's 0-1 colors become bytes truncated (0.85 -> 216), not rounded (217)",
        'renderer/scene/textures.py',
        '    return np.rint(c * 255.0).astype(np.uint8)\n',
        '    return (c * 255.0).astype(np.uint8)\n',
        ('tests/test_textures.py', 'tests/test_samplers.py', 'tests/test_doc_claims_render.py')),
    Bug('squares-up-to-larger-side',
        'a checker with more squares than its smaller side (size [64, 4], squares 8) accepted',
        'renderer/scene/load.py',
        'squares = t.take("squares", "int", default=8, minimum=1, maximum=min(size))',
        'squares = t.take("squares", "int", default=8, minimum=1, maximum=max(size))',
        ('tests/test_scene_contract.py', 'tests/test_textures.py', 'tests/test_doc_claims_scene.py')),
    Bug('screen-shading-phong',
        'an object of a `screen` scene without `shading` is refused (its default is phong, not unlit)',
        'renderer/scene/load.py',
        'shading = t.take("shading", "str", default="unlit" if screen else "phong", choices=SHADINGS)',
        'shading = t.take("shading", "str", default="phong", choices=SHADINGS)',
        ('tests/test_scene_contract.py', 'tests/test_scene_validation.py', 'tests/test_doc_claims_scene.py')),
    Bug('pose-index-past-end',
        'prepared.update(poses={N: M}) with N the object count raises IndexError (an internal failure) instead of '
        'the one-line refusal',
        'renderer/scene/updates.py',
        '            if not 0 <= which < len(objects):\n',
        '            if not 0 <= which <= len(objects):\n',
        ('tests/test_api.py', 'tests/test_per_frame.py', 'tests/test_doc_claims_api.py')),
    SET_START,
    # An eighth set, written the same way as the seventh (blind to the tests, sixteen documents, twenty-one
    # renderer modules, no more than two bugs in one), after the seventh's escapes were pinned.
    Bug('skip-margin-1px',
        "an object 1-2 pixels beyond the view's side is skipped (1 pixel to spare, not 2)",
        'renderer/scene/visibility.py',
        'PIXEL_MARGIN = 2.0',
        'PIXEL_MARGIN = 1.0',
        ('tests/test_scene_preparation.py', 'tests/test_explain_record.py', 'tests/test_prepared.py',
         'tests/test_doc_claims_render.py')),
    Bug('skip-plane-names-swapped',
        '--explain names an object beyond the right plane as beyond the left one',
        'renderer/scene/visibility.py',
        'PLANES = ("left", "right", "bottom", "top", "near", "far")',
        'PLANES = ("right", "left", "bottom", "top", "near", "far")',
        ('tests/test_explain_record.py', 'tests/test_scene_preparation.py', 'tests/test_doc_claims_render.py')),
    Bug('transparent-before-opaque',
        'transparent objects drawn before the opaque ones (draw order: ...)',
        'renderer/scene/variant.py',
        'return tuple(opaque + far_first)',
        'return tuple(far_first + opaque)',
        ('tests/test_blend.py', 'tests/test_explain_record.py', 'tests/test_prepared.py',
         'tests/test_doc_claims_render.py')),
    Bug('png16-grey-alpha-dropped',
        'a 16-bit grey + alpha PNG texture loses its alpha (read as opaque)',
        'renderer/scene/textures.py',
        '2: lambda: np.concatenate([grey, grey, grey, bytes8[..., 1:2]], axis=2),',
        '2: lambda: np.concatenate([grey, grey, grey, alpha], axis=2),',
        ('tests/test_textures.py', 'tests/test_scene_contract.py', 'tests/test_doc_claims_render.py')),
    Bug('texture-8192-refused',
        'an 8-bit PNG texture exactly 8192 texels wide refused (only wider ones should be)',
        'renderer/scene/textures.py',
        '            if max(width, height) > MAX_TEXTURE_SIZE:',
        '            if max(width, height) >= MAX_TEXTURE_SIZE:',
        ('tests/test_textures.py', 'tests/test_scene_contract.py', 'tests/test_files.py',
         'tests/test_doc_claims_scene.py')),
    Bug('texture-wrap-clamp',
        'a texture without `wrap` is clamped to its edge, not repeated',
        'renderer/scene/load.py',
        'wrap=t.take("wrap", "str", default="repeat", choices=TEXTURE_WRAPS)',
        'wrap=t.take("wrap", "str", default="clamp", choices=TEXTURE_WRAPS)',
        ('tests/test_scene_contract.py', 'tests/test_textures.py', 'tests/test_doc_claims_scene.py')),
    Bug('camera-up-z',
        'a camera without `up` takes +z as up, not [0, 1, 0]',
        'renderer/scene/load.py',
        'up = t.take("up", "vec3", default=(0.0, 1.0, 0.0))',
        'up = t.take("up", "vec3", default=(0.0, 0.0, 1.0))',
        ('tests/test_scene_contract.py', 'tests/test_scene_validation.py', 'tests/test_transforms.py',
         'tests/test_doc_claims_scene.py')),
    Bug('torus-minor-half',
        'a torus without minor_radius has a tube of 0.5, not 0.25',
        'renderer/scene/meshes.py',
        '"minor_radius": (float, 0.25, 0.0, None)',
        '"minor_radius": (float, 0.5, 0.0, None)',
        ('tests/test_scene_contract.py', 'tests/test_builtin_meshes.py', 'tests/test_scene_messages.py',
         'tests/test_doc_claims_scene.py')),
    Bug('cli-fps-24',
        "render --frames N without --fps runs at 24 fps (frame_info's time = frame / 24)",
        'renderer/cli.py',
        'render.add_argument("--fps", type=float, default=30.0,',
        'render.add_argument("--fps", type=float, default=24.0,',
        ('tests/test_cli_commands.py', 'tests/test_cli_contract.py', 'tests/test_custom_shaders.py',
         'tests/test_doc_claims_reliability.py', 'tests/test_doc_claims_api.py')),
    Bug('version-line-words',
        "a shader with its own #version is told to 'delete this line', not 'remove this line'",
        'renderer/vulkan/compile_errors.py',
        'f"(shaders/interface_{stage}.glsl) before this file; remove this line")',
        'f"(shaders/interface_{stage}.glsl) before this file; delete this line")',
        ('tests/test_custom_shaders.py', 'tests/test_cli.py', 'tests/test_doc_claims_cli.py')),
    Bug('include-project-first',
        "the project's shaders/ searched before the scene's include folders and -I (a user's lighting.glsl in an "
        "include folder loses to the project's)",
        'renderer/vulkan/spirv.py',
        'includes = [str(d) for d in program.include_dirs] + [str(self.shader_dir)]',
        'includes = [str(self.shader_dir)] + [str(d) for d in program.include_dirs]',
        ('tests/test_custom_shaders.py', 'tests/test_scene_contract.py', 'tests/test_doc_claims_cli.py')),
    Bug('offset-match-label',
        "diff --offset-match N's line says `, offset N`, not `, offset-match N`",
        'renderer/imagediff/compare.py',
        'motion = f", {\'shift\' if o.shift_mode == \'range\' else \'offset-match\'} {o.shift}"',
        'motion = f", {\'shift\' if o.shift_mode == \'range\' else \'offset\'} {o.shift}"',
        ('tests/test_imagediff.py', 'tests/test_imagediff_motion.py', 'tests/test_doc_claims_diff.py')),
    Bug('size-reason-words',
        'diff of two sizes says `different: sizes differ: ...`, not `size differs: ...`',
        'renderer/imagediff/compare.py',
        'reason=f"size differs: A is {a.width}x{a.height}, B is {b.width}x{b.height}"',
        'reason=f"sizes differ: A is {a.width}x{a.height}, B is {b.width}x{b.height}"',
        ('tests/test_imagediff.py', 'tests/test_imagediff_contract.py', 'tests/test_doc_claims_diff.py')),
    Bug('batch-fps-25',
        "a batch turntable job without `fps` runs at 25 fps, not 30 (render --fps's default)",
        'renderer/batching/spec.py',
        'orbit or 0.0, 30.0 if fps is None else fps',
        'orbit or 0.0, 25.0 if fps is None else fps',
        ('tests/test_batch_spec_contract.py', 'tests/test_batch.py', 'tests/test_doc_claims_reliability.py',
         'tests/test_doc_claims_api.py')),
    Bug('scene-limit-kib',
        'the scene size limit is 64 KiB, not 64 MiB (a 100 KB scene of inline vertices refused)',
        'renderer/files.py',
        '"scene": ("RENDERER_MAX_SCENE_BYTES", 64 << 20),',
        '"scene": ("RENDERER_MAX_SCENE_BYTES", 64 << 10),',
        ('tests/test_files.py', 'tests/test_robust.py', 'tests/test_doc_claims_reliability.py')),
    Bug('object-id-limit-65535',
        'outputs="object_id" accepted on a scene of 65,535 objects (id 65,535 overflows nothing, but the limit is '
        '65,534)',
        'renderer/outputs.py',
        'if "object_id" in outputs and len(scene.objects) >= np.iinfo(np.uint16).max:',
        'if "object_id" in outputs and len(scene.objects) > np.iinfo(np.uint16).max:',
        ('tests/test_api.py', 'tests/test_cli_commands.py', 'tests/test_doc_claims_api.py')),
    Bug('summary-passed-open',
        'the golden summary shows passed checks expanded, not collapsed',
        'renderer/reports/golden_summary.py',
        'return (f\'<details class="check {esc(status)}" id="check-{n}"><summary>{head}</summary>\'',
        'return (f\'<details open class="check {esc(status)}" id="check-{n}"><summary>{head}</summary>\'',
        ('tests/test_pytest_plugin.py', 'tests/test_reports.py', 'tests/test_doc_claims_reliability.py')),
    Bug('diff-threshold-default-1',
        'renderer diff without --threshold lets 1-level differences pass',
        'renderer/imagediff/cli.py',
        'p.add_argument("--threshold", type=_argtype(cmp.parse_levels, "levels"), default=0.0,',
        'p.add_argument("--threshold", type=_argtype(cmp.parse_levels, "levels"), default=1.0,',
        ('tests/test_imagediff.py', 'tests/test_imagediff_ci.py', 'tests/test_doc_claims_diff.py')),
    Bug('json-no-ignored-pixels',
        'diff --json leaves out `ignored_pixels`',
        'renderer/imagediff/report.py',
        '        "ignored_pixels": result.ignored_pixels,\n',
        '',
        ('tests/test_imagediff.py', 'tests/test_imagediff_contract.py', 'tests/test_doc_claims_diff.py')),
    Bug('shared-golden-name-no-folder',
        "with one shared golden folder a default name leaves out the test's folder (test_render.test_same, not "
        'tests/alpha/test_render.test_same)',
        'renderer/pytest_plugin.py',
        'owner = state.root if state.override_dir else test_file.parent',
        'owner = test_file.parent',
        ('tests/test_pytest_plugin.py', 'tests/test_pytest_plugin_contract.py', 'tests/test_doc_claims_diff.py')),
    Bug('driver-unknown-words',
        "an unknown --driver is 'not a driver name ..., an ICD json or a driver folder'",
        'renderer/drivers.py',
        'is neither a driver name ({names}){hint} nor an ICD json or driver folder"',
        'is not a driver name ({names}){hint}, an ICD json or a driver folder"',
        ('tests/test_drivers.py', 'tests/test_cli_commands.py', 'tests/test_doc_claims_cli.py')),
    Bug('input-error-not-valueerror',
        'a plain InputError (a missing file, a value out of range) is no ValueError',
        'renderer/errors.py',
        'return super().__new__(InputValueError if cls is InputError else cls, *args, **kwargs)',
        'return super().__new__(cls, *args, **kwargs)',
        ('tests/test_api.py', 'tests/test_scene_validation.py', 'tests/test_doc_claims_api.py')),
    Bug('sequence-time-one-ahead',
        "a turntable's frame i sees time (i + 1) / fps, so frame 0 is not at time 0",
        'renderer/scene/model.py',
        'time=frame / fps)',
        'time=(frame + 1) / fps)',
        ('tests/test_custom_shaders.py', 'tests/test_cli_commands.py', 'tests/test_builtin_meshes.py',
         'tests/test_doc_claims_cli.py')),
    Bug('record-no-include',
        "batch.json's job record leaves out `include` for a job with include folders",
        'renderer/batching/run.py',
        '        if job.include_dirs:\n            record["include"] = list(job.include_dirs)\n',
        '',
        ('tests/test_batch.py', 'tests/test_batch_spec_contract.py', 'tests/test_doc_claims_reliability.py',
         'tests/test_doc_claims_api.py')),
    Bug('peer-2-levels-refused',
        'a peer 2 levels off ours is refused (only within 1, not within 2)',
        'renderer/bench/checks.py',
        '"agrees": max_diff <= tolerance',
        '"agrees": max_diff < tolerance',
        ('tests/test_bench_peers.py', 'tests/test_speed.py')),
    SET_START,
    # A ninth set, written the same way (blind to the tests, from the documents' claims at their edges:
    # a limit's exact value, a deeper level of an order, one input kind of several, another folder).
    # doc: docs/scene-format.md: "| `attenuation` | `"none"`, `"inverse_square"` (point lights only) | `"none"` |"
    Bug("directional-inverse-square-accepted",
        'a directional light with attenuation = "inverse_square" is accepted (and dimmed by 1/d^2) instead of '
        "refused at its key",
        "renderer/scene/load.py",
        'kwargs["attenuation"] = t.take("attenuation", "str", default="none", choices=("none",))',
        'kwargs["attenuation"] = t.take("attenuation", "str", default="none", choices=("none", "inverse_square"))',
        ("tests/test_scene_validation.py", "tests/test_scene_contract.py", "tests/test_doc_claims_scene.py")),
    # doc: docs/scene-format.md: "| **`left`**, **`right`**, **`bottom`**, **`top`** | numbers, `right > left`,
    #      `top > bottom`; orthographic only (required there) | |"
    Bug("ortho-top-equal-bottom",
        "an orthographic camera with top = bottom passes validation (no `camera.top: must be > ...` error; the "
        "render then fails on a zero-height box)",
        "renderer/scene/load.py",
        'kwargs["top"] = t.take("top", "float", above=kwargs["bottom"])',
        'kwargs["top"] = t.take("top", "float", minimum=kwargs["bottom"])',
        ("tests/test_scene_validation.py", "tests/test_scene_contract.py", "tests/test_doc_claims_scene.py")),
    # doc: docs/culling.md: "| `depth_test = true` | without it the last face drawn wins, back or front |"
    Bug("auto-cull-without-depth-test",
        'cull = "auto" culls the back faces of a closed mesh when depth_test = false (a back face drawn later '
        "should show)",
        "renderer/scene/visibility.py",
        '    if not scene.render.depth_test:\n'
        '        return "none", "auto: depth_test = false (a back face drawn later would be seen)"\n',
        "",
        ("tests/test_visibility.py", "tests/test_explain_record.py", "tests/test_doc_claims_render.py")),
    # doc: docs/api.md: "| `clip_from_world`, `view_from_world`, `clip_from_view` | always | (4, 4) float64, column
    #      vectors (`clip = clip_from_world @ [x, y, z, 1]`), reversed Z included; Vulkan clip space: y down, z in
    #      [0, w] |"
    Bug("outputs-clip-from-view-unreversed",
        "with reversed_z = true the outputs' clip_from_view leaves out the reversal (and linear_depth, computed "
        "through it, is wrong)",
        "renderer/outputs.py",
        "    if scene.render.reversed_z:\n        clip_from_view = REVERSE_Z @ clip_from_view\n",
        "",
        ("tests/test_outputs.py", "tests/test_api.py", "tests/test_doc_claims_api.py")),
    # doc: docs/api.md: "`options` are the command line's, by their Python names: `overrides` (a dict of key path
    #      to value, as `--set`), `defines` (as `-D`), `include_dirs` (as `-I`), `width`, `height`, `samples`,
    #      `precision`."
    Bug("api-precision-dropped",
        'renderer.render(scene, precision="fp64") (and prepare, Session.render) renders at the scene\'s precision',
        "renderer/api.py",
        '("output.samples", samples),\n                        ("render.precision", precision)):',
        '("output.samples", samples)):',
        ("tests/test_api.py", "tests/test_scene_builder_contract.py", "tests/test_doc_claims_api.py")),
    # doc: docs/diff.md: "Inside a `--mask` the mask tolerance still covers its pixels when it is the higher of the
    #      two."
    Bug("fail-above-ignores-mask",
        "diff --mask M --fail-above 64 fails on a masked pixel 100 levels off (the mask tolerance 255 no longer "
        "covers it)",
        "renderer/imagediff/compare.py",
        "n_fatal = int(np.count_nonzero(_over(pixel_map, masked, judged, cap, max(cap, cut_m))))",
        "n_fatal = int(np.count_nonzero(_over(pixel_map, masked, judged, cap, cap)))",
        ("tests/test_imagediff.py", "tests/test_imagediff_contract.py", "tests/test_imagediff_ci.py",
         "tests/test_doc_claims_diff.py")),
    # doc: docs/diff.md: "A mask pixel is *on* where any colour channel is nonzero and, if the mask has alpha, alpha
    #      is nonzero too — so black-and-white masks and painted RGBA masks with a transparent background both work."
    Bug("mask-alpha-ignored",
        "an RGBA mask's transparent pixels count as on wherever their colour is nonzero (alpha is not looked at)",
        "renderer/imagediff/compare.py",
        "    if mask.has_alpha:\n        on &= lv[:, :, -1] != 0\n",
        "",
        ("tests/test_imagediff.py", "tests/test_imagediff_contract.py", "tests/test_doc_claims_diff.py")),
    # doc: docs/diff.md: "Differences up to 1e-4 levels above the threshold count as within it: this absorbs float
    #      rounding (a float32 image holding k/255 is about 1.5e-5 levels from the 8-bit k)"
    Bug("diff-epsilon-too-small",
        "a float32 .npy holding k/255 against the 8-bit PNG of k is different at --threshold 0 (the 1e-4 level "
        "slack shrunk to 1e-6)",
        "renderer/imagediff/compare.py",
        "EPSILON = 1e-4",
        "EPSILON = 1e-6",
        ("tests/test_imagediff.py", "tests/test_imagediff_ci.py", "tests/test_imagediff_contract.py",
         "tests/test_doc_claims_diff.py")),
    # doc: docs/diff.md: "a grey or RGB PNG with a `tRNS` colour key is grey+alpha or RGBA, that colour transparent"
    Bug("trns-grey-opaque",
        "a grey PNG with a tRNS colour key is read as opaque grey (only RGB colour keys become alpha)",
        "renderer/imagediff/io.py",
        'elif mode in ("L", "RGB") and "transparency" in im.info:',
        'elif mode == "RGB" and "transparency" in im.info:',
        ("tests/test_imagediff.py", "tests/test_imagediff_ci.py", "tests/test_imagediff_contract.py",
         "tests/test_doc_claims_diff.py")),
    # doc: docs/diff.md: "16-bit PNGs are read through pypng at full precision (...); a 16-bit PNG with an sBIT
    #      chunk (say 12 significant bits) is read at that full scale (4095 is full)."
    Bug("sbit-full-scale-65535",
        "a 16-bit PNG with a 12-bit sBIT is read against 65535, so its white (4095) is 16 times too dark",
        "renderer/imagediff/io.py",
        'maxval = float(2 ** int(info["bitdepth"]) - 1)',
        "maxval = 65535.0",
        ("tests/test_imagediff.py", "tests/test_imagediff_ci.py", "tests/test_pytest_plugin.py",
         "tests/test_doc_claims_diff.py")),
    # doc: docs/diff.md: "| `frames` | `a`, `b`: frame counts; `compared`: frames compared (0 when the counts
    #      differ); ..."
    Bug("json-frames-compared-on-mismatch",
        "diff --json of a 3-frame against a 2-frame animation gives frames.compared 2, not 0 (and 1 for a size "
        "mismatch)",
        "renderer/imagediff/report.py",
        '"compared": result.frames if result.comparable else 0,',
        '"compared": result.frames,',
        ("tests/test_imagediff.py", "tests/test_imagediff_contract.py", "tests/test_doc_claims_diff.py")),
    # doc: docs/diff.md: "Spots are ordered worst first (largest difference, then most bad pixels, then top to
    #      bottom and left to right)."
    Bug("spots-left-to-right-first",
        "diff's spots of equal difference and count are listed left to right before top to bottom",
        "renderer/imagediff/spots.py",
        'spots.sort(key=lambda s: (-s["max_abs"], -s["bad_pixels"], s["y"], s["x"]))',
        'spots.sort(key=lambda s: (-s["max_abs"], -s["bad_pixels"], s["x"], s["y"]))',
        ("tests/test_imagediff.py", "tests/test_reports.py", "tests/test_doc_claims_diff.py")),
    # doc: docs/diff.md: "| `--update-goldens` | goldens that are missing or out of tolerance are written
    #      (atomically) and the test passes; goldens still within tolerance, and their records, are left byte for
    #      byte alone, so re-running never churns files in git |"
    Bug("update-rewrites-passing-goldens",
        "pytest --update-goldens rewrites every golden within tolerance too (its NAME.json gets a new time; "
        "status `updated`, not `passed`)",
        "renderer/pytest_plugin.py",
        '                if result.equal:\n                    self._record(place, "passed", result.summary(), golden)',
        '                if result.equal and not self._state.update:\n'
        '                    self._record(place, "passed", result.summary(), golden)',
        ("tests/test_pytest_plugin.py", "tests/test_pytest_plugin_contract.py", "tests/test_pytest_plugin_runs.py",
         "tests/test_doc_claims_diff.py")),
    # doc: docs/diff.md: "`image`: a numpy array, a PNG/`.npy` path, or a scene `.toml` path, which is rendered with
    #      `render_options`. A relative path not found from the current directory is looked up beside the test
    #      file."
    Bug("check-path-beside-rootdir",
        "golden_image.check(\"scene.toml\") in tests/sub/test_x.py looks the path up under the rootdir, not beside "
        "the test file",
        "renderer/pytest_plugin.py",
        "beside = Path(self._node.path).parent / path",
        "beside = self._state.root / path",
        ("tests/test_pytest_plugin.py", "tests/test_pytest_plugin_contract.py", "tests/test_doc_claims_diff.py")),
    # doc: docs/batch.md: "A key may not be in both `set` and `sweep`, nor `output.width` in `set` or `sweep` beside
    #      `width` (the same for `height` and `samples`)."
    Bug("sweep-size-beside-width",
        "a SPEC job with width = 320 and sweep = { \"output.width\" = [...] } is accepted (the sweep silently wins)",
        "renderer/batching/spec.py",
        "            if dotted in overrides or dotted in sweep:\n",
        "            if dotted in overrides:\n",
        ("tests/test_batch_spec_contract.py", "tests/test_batch.py", "tests/test_doc_claims_reliability.py")),
    # doc: docs/batch.md: "`<value>` the value as written (a whole float as an integer, `true`/`false`, a string with
    #      any character but letters, digits and `._+-` as `_`)"
    Bug("sweep-bool-capitalised",
        "a swept boolean is named True/False in job ids (teapot_reversed_z-True), not true/false",
        "renderer/batching/spec.py",
        '        return "true" if value else "false"\n',
        "        return str(value)\n",
        ("tests/test_batch_spec_contract.py", "tests/test_batch.py", "tests/test_doc_claims_reliability.py")),
    # doc: docs/batch.md: "`--width`, `--height` and `--samples` on the command line apply to every job and win over
    #      the SPEC's."
    Bug("batch-size-option-loses",
        "renderer batch --width 64 loses to a job's own width (or set output.width) in the SPEC",
        "renderer/batching/run.py",
        "overrides=job.overrides | size,",
        "overrides=size | job.overrides,",
        ("tests/test_batch.py", "tests/test_batch_spec_contract.py", "tests/test_doc_claims_reliability.py")),
    # doc: docs/batch.md: "The job's record lists them under `outputs`, each `{"file": ..., "sha256": ...}`;
    #      `--resume` keeps a job only when each is still on disk unchanged."
    Bug("resume-outputs-unchecked",
        "--resume keeps a job whose <id>.depth.npy (or another output array) was edited since the last run",
        "renderer/batching/run.py",
        '!= job.output_files or any(\n'
        '            regular_sha256(out / name) != kept[key].get("sha256") for key, name in job.output_files.items()):',
        "!= job.output_files:",
        ("tests/test_batch.py", "tests/test_batch_spec_contract.py", "tests/test_doc_claims_reliability.py")),
    # doc: docs/api.md: "Paths in job tables are relative to the current directory."
    Bug("job-table-paths-from-temp",
        'renderer.batch([{"scene": "scenes/teapot.toml"}]) looks the scene (and include folders) up in its '
        "temporary folder, not the current directory: the job fails with scene file not found",
        "renderer/batching/python.py",
        "lambda path: origin, os.getcwd())",
        "lambda path: origin, str(folder))",
        ("tests/test_batch.py", "tests/test_api.py", "tests/test_doc_claims_api.py")),
    # doc: docs/shaders.md: "A second declaration of one name is refused as such (`` `uniform sampler2D checker;` is
    #      declared twice ``)."
    Bug("sampler-twice-not-refused",
        "a fragment shader declaring `uniform sampler2D checker;` twice gets glslang's redefinition error instead "
        "of the renderer's `is declared twice`",
        "renderer/scene/samplers.py",
        "if any(name == other for other, _ in found):",
        "if any(name == other for other, _ in found[:-1]):",
        ("tests/test_samplers.py", "tests/test_custom_shaders.py", "tests/test_doc_claims_cli.py")),
    # doc: docs/transparency.md: "An object's distance is the view-space depth of its bounding sphere's centre (...).
    #      Objects at the same depth keep their scene order."
    Bug("transparent-ties-reversed",
        "transparent objects at the same depth are drawn in reverse scene order (draw order: 0, 2, 1)",
        "renderer/scene/variant.py",
        "far_first = sorted(transparent, key=lambda i: -depth[i] if np.isfinite(depth[i]) else 0.0)",
        "far_first = sorted(transparent, key=lambda i: depth[i] if np.isfinite(depth[i]) else 0.0)[::-1]",
        ("tests/test_blend.py", "tests/test_explain_record.py", "tests/test_doc_claims_render.py")),
    # doc: docs/textures.md: "each `cube` face of normal n along axis a: u from 0 to 1 along axis (a + 1) mod 3 (x to
    #      y, y to z, z to x), v along n x u"
    Bug("cube-v-flipped",
        "a textured built-in cube shows each face's map upside down (v runs along u x n, not n x u)",
        "renderer/scene/meshes.py",
        "            v = np.cross(n, u)\n",
        "            v = np.cross(u, n)\n",
        ("tests/test_builtin_meshes.py", "tests/test_textures.py", "tests/test_samplers.py",
         "tests/test_doc_claims_render.py")),
    # doc: docs/api.md: "relative paths (mesh files, shaders, twins, include directories) resolve against `base_dir`,
    #      by default the current directory when the builder was made."
    Bug("builder-base-dir-at-build",
        "a SceneBuilder made in one folder and built after os.chdir resolves its mesh and shader paths against the "
        "new current directory",
        "renderer/scene/builder.py",
        "self.base_dir = Path.cwd() if base_dir is None else Path(base_dir)",
        'self.base_dir = Path(".") if base_dir is None else Path(base_dir)',
        ("tests/test_scene_builder_contract.py", "tests/test_api.py", "tests/test_doc_claims_api.py")),
    # doc: docs/cli.md: "The reference renders fp32 and fp64; `renderer compare` judges fp32 scenes (its budgets are
    #      float32's)." (and docs/batch.md: "A job that `renderer compare` refuses (an fp16 or fp64 scene, no
    #      objects) fails with compare's error line, before it is rendered.")
    Bug("compare-accepts-fp64",
        "renderer compare of a precision = \"fp64\" scene runs (and judges it against float32 budgets) instead of "
        "exit 2 naming render.precision",
        "renderer/equivalence.py",
        'if scene.render.precision != "fp32":',
        'if scene.render.precision == "fp16":',
        ("tests/test_compare.py", "tests/test_cli_commands.py", "tests/test_doc_claims_cli.py")),
    # doc: docs/reliability.md: "**Outputs never overwrite inputs.** `-o`, `--npy`, `--edges` (every frame of a
    #      sequence), and `compare`'s `--report`, `--diff`, `--html` may not name the scene or any file it reads
    #      (meshes, shaders, what they include, twins)."
    Bug("sequence-last-frame-unchecked",
        "render --frames 4 -o tex_%04d.png overwrites the scene's texture tex_0003.png (the last frame's name is "
        "not checked against the inputs)",
        "renderer/cliargs.py",
        'for index in range(frames) if "%" in str(out) and frames > 1 else [None]:',
        'for index in range(frames - 1) if "%" in str(out) and frames > 1 else [None]:',
        ("tests/test_cli_contract.py", "tests/test_robust.py", "tests/test_per_frame.py",
         "tests/test_doc_claims_cli.py")),
    SET_START,
    # A tenth set, written the same way (blind to the tests, from the documents' claims at their edges), over
    # 25 modules, one bug each.
    # doc: docs/reliability.md: "in a sequence, nothing from that frame on: the frames before it are written whole,
    #      and the error says so: `frame 2: 24 pixels are NaN or Inf (--strict); frames 0-1 were written, none after
    #      them`"
    Bug("strict-written-range-one-over",
        "render --frames N --strict stopped at frame 2 says `frames 0-2 were written`, not `frames 0-1` (frame 2 was "
        "not written)",
        "renderer/output.py",
        'else f"frames 0-{frame - 1} were written, none after them")',
        'else f"frames 0-{frame} were written, none after them")',
        ("tests/test_robust.py", "tests/test_per_frame.py", "tests/test_doc_claims_reliability.py",
         "tests/test_cli_contract.py")),
    # doc: docs/cli.md: "`renderer render SCENE -o A.png --edges EDGES.png` also writes the mask of pixels where two
    #      correct rasterizers may legitimately differ (an edge of a primitive visible there passes within 3
    #      sub-pixel steps of the pixel center, the conformance suite's PARTIAL class), for `renderer diff A.png
    #      B.png --mask EDGES.png`."
    Bug("edge-at-three-steps-unmarked",
        "--edges leaves out a pixel whose center an edge passes at exactly 3 sub-pixel steps (3/256 px): only "
        "nearer edges mark it",
        "renderer/edges.py",
        "    near = distance <= tolerance\n",
        "    near = distance < tolerance\n",
        ("tests/test_edges.py", "tests/test_doc_claims_cli.py")),
    # doc: docs/reliability.md: "**Temporaries** are named after their machine and process,
    #      `.OUT.png.renderer-HOST-PID-XXXXXXXX.tmp.png` beside an output and `renderer-spv-HOST-PID-*` in the temp
    #      folder; the first write into a folder (and the first compile of a process) removes this machine's whose
    #      process no longer runs (after `kill -9`)."
    Bug("sweep-misses-suffixed-temps",
        "a killed writer's `.out.png.renderer-HOST-PID-XXXXXXXX.tmp.png` is never removed by later writes into the "
        "folder (only temporaries ending in plain .tmp are recognised)",
        "renderer/tempfiles.py",
        r'\.tmp(\.[^.]*)?$")',
        r'\.tmp$")',
        ("tests/test_atomic.py", "tests/test_robust.py", "tests/test_doc_claims_reliability.py")),
    # doc: docs/reliability.md: "opened without blocking, and refused unless they are a regular file within a size
    #      limit and (for text) valid UTF-8."
    Bug("file-at-limit-refused",
        "a scene (mesh, shader, SPEC...) of exactly RENDERER_MAX_*_BYTES bytes is refused as over the limit",
        "renderer/files.py",
        "    if st.st_size > cap:\n",
        "    if st.st_size >= cap:\n",
        ("tests/test_files.py", "tests/test_robust.py", "tests/test_doc_claims_reliability.py")),
    # doc: docs/api.md: "Objects, lights and materials may carry a `name` (objects without one are `object0`,
    #      `object1`, ... by index, lights `light0`, ...); overrides address them by name as by index
    #      (`{"objects.ball.shading": "flat"}`)."
    Bug("unnamed-light-default-name-unknown",
        "--set lights.light0.intensity=2 on a scene whose light has no name is refused (`lights has no entry named "
        "'light0'`); only objects answer to their default names",
        "renderer/scene/load.py",
        '_DEFAULT_NAMES = {("objects",): "object", ("lights",): "light"}',
        '_DEFAULT_NAMES = {("objects",): "object"}',
        ("tests/test_scene_contract.py", "tests/test_cli_contract.py", "tests/test_api.py",
         "tests/test_doc_claims_api.py")),
    # doc: docs/scene-format.md: "| `background` | rgba | `[0, 0, 0, 1]` (opaque black) |"
    Bug("background-default-transparent",
        "a scene without output.background renders a transparent black background (alpha 0), not opaque black",
        "renderer/scene/model.py",
        "background: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)",
        "background: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)",
        ("tests/test_scene_contract.py", "tests/test_api.py", "tests/test_doc_claims_scene.py")),
    # doc: docs/textures.md: "**OBJ files**: the `vt` lines, as (u, 1 - v): an OBJ's v runs up its image."
    Bug("obj-vt-not-flipped",
        "an OBJ's (or PLY's) texture coordinates are taken as (u, v), not (u, 1 - v): a textured spot.obj shows its "
        "map upside down",
        "renderer/scene/meshes.py",
        "return np.stack([uv[:, 0], 1.0 - uv[:, 1]], axis=-1)",
        "return np.stack([uv[:, 0], uv[:, 1]], axis=-1)",
        ("tests/test_textures.py", "tests/test_mesh_welding.py", "tests/test_doc_claims_render.py")),
    # doc: docs/diff.md: "NaN in both images at the same place is equal; NaN or inf in only one is an infinite
    #      difference, always bad."
    Bug("nan-both-sides-bad",
        "diff of two float .npy images with NaN at the same pixel counts that pixel as bad (an infinite difference)",
        "renderer/imagediff/bands.py",
        "    same = (x == y) | (np.isnan(x) & np.isnan(y))\n",
        "    same = x == y\n",
        ("tests/test_imagediff.py", "tests/test_imagediff_contract.py", "tests/test_doc_claims_diff.py")),
    # doc: docs/diff.md: "**`rmse`**: equal when the RMSE over the compared pixels is at most `--threshold` levels.
    #      Masked pixels are left out of this RMSE (that is how the mask relaxes it); `--max-bad` is not used;
    #      `bad_pixels` is still counted per pixel against the thresholds, for the heatmap and the report."
    Bug("rmse-gate-counts-masked",
        "diff --metric rmse --mask M sums the masked pixels' squared differences into the gate's RMSE (over the "
        "unmasked count), so a difference inside the mask fails the comparison",
        "renderer/imagediff/compare.py",
        "gate_sq = sum(squares[:stat_ch]) - sum(m_squares[:stat_ch])",
        "gate_sq = sum(squares[:stat_ch])",
        ("tests/test_imagediff.py", "tests/test_imagediff_contract.py", "tests/test_doc_claims_diff.py")),
    # doc: docs/diff.md: "| `channels`, `formats` | `a`, `b`: channel counts as stored, and e.g. `"64x64 RGBA
    #      16-bit"` (`, 3 frames` for animations) |"
    Bug("formats-frames-one-short",
        "diff --json of a 3-frame APNG gives formats \"... 8-bit, 2 frames\" (the frames after the first), not "
        "\", 3 frames\"",
        "renderer/imagediff/io.py",
        'frames = f", {self.frame_count} frames" if self.frames else ""',
        'frames = f", {len(self.frames)} frames" if self.frames else ""',
        ("tests/test_imagediff.py", "tests/test_imagediff_contract.py", "tests/test_doc_claims_diff.py")),
    # doc: docs/diff.md: "When the images cannot be compared (a size or frame-count mismatch) no heatmap is written
    #      (said on stderr); the JSON and HTML are still written."
    Bug("heatmap-note-on-stdout",
        "diff --heatmap of two sizes prints its `note: ... not written` on stdout (even with -q), not on stderr",
        "renderer/imagediff/cli.py",
        "        print(note, file=sys.stderr)\n",
        "        print(note)\n",
        ("tests/test_imagediff.py", "tests/test_imagediff_ci.py", "tests/test_doc_claims_diff.py")),
    # doc: docs/diff.md: "| `spots` | every spot, worst first: `x`, `y`, `w`, `h` (the tile), `bad_pixels`, `worst`
    #      (`[x, y]` of its largest bad difference), `max_abs` (that difference, levels; null for NaN/inf) |"
    Bug("spot-worst-y-x",
        "diff --json gives each spot's worst pixel as [y, x], not [x, y]",
        "renderer/imagediff/spots.py",
        '"worst": [x0 + wx, y0 + wy],',
        '"worst": [y0 + wy, x0 + wx],',
        ("tests/test_imagediff.py", "tests/test_imagediff_contract.py", "tests/test_doc_claims_diff.py")),
    # doc: docs/diff.md: "and then, under **"and N more spots"**, a table of every further spot: its tile, bad
    #      pixels, worst pixel and its level."
    Bug("more-spots-counts-all",
        "the diff page of 42 spots heads its list `and 42 more spots`, not `and 18 more spots` (the 24 cropped ones "
        "counted again)",
        "renderer/reports/diff_page.py",
        "and {len(spots) - CROPS_SHOWN:,} more spots",
        "and {len(spots):,} more spots",
        ("tests/test_reports.py", "tests/test_imagediff.py", "tests/test_doc_claims_diff.py")),
    # doc: docs/diff.md: "`test_render.TestA.test_x` inside a class (parametrized ids sanitized, `test_img_1` for
    #      `test_img[1]`; a second unnamed check in one test adds `_1`, `_2`, ...)."
    Bug("param-id-trailing-underscore",
        "the default golden of test_img[1] is named test_render.test_img_1_, not test_render.test_img_1",
        "renderer/pytest_plugin.py",
        'return re.sub(r"[^A-Za-z0-9_.\\-]+", "_", text).strip("._")',
        'return re.sub(r"[^A-Za-z0-9_.\\-]+", "_", text).strip(".")',
        ("tests/test_pytest_plugin.py", "tests/test_pytest_plugin_contract.py", "tests/test_doc_claims_diff.py")),
    # doc: docs/diff.md: "which is yellow (255, 255, 0) at `t = 0`, orange (255, 140, 0) at 1/3, red (230, 0, 0) at
    #      2/3 and magenta (255, 0, 255) at 1, linear in between, rounded to whole levels;"
    Bug("heatmap-orange-165",
        "the heatmap's ramp passes through (255, 165, 0) at a third, not orange (255, 140, 0): every bad pixel "
        "between yellow and red is drawn lighter",
        "renderer/imagediff/report.py",
        "[255, 140, 0]",
        "[255, 165, 0]",
        ("tests/test_imagediff.py", "tests/test_reports.py", "tests/test_doc_claims_diff.py")),
    # doc: docs/batch.md: "an interrupted batch (Ctrl-C, exit 130) leaves a batch.json of the jobs done, with
    #      `"complete": false` in its summary, so that `--resume` picks up from there."
    Bug("interrupted-batch-looks-complete",
        "a batch interrupted by Ctrl-C (exit 130) leaves a batch.json whose summary has no `\"complete\": false`",
        "renderer/batching/run.py",
        "        if partial or interrupted:\n",
        "        if partial:\n",
        ("tests/test_batch.py", "tests/test_doc_claims_reliability.py", "tests/test_batch_spec_contract.py")),
    # doc: docs/api.md: "its vertex colors, or its face colors (each face's vertices then split so that each face
    #      has its color)"
    Bug("trimesh-face-colors-tiled",
        "object(mesh=trimesh) with face colors gives split vertex k the color of face k mod F, not of its own face "
        "(faces come out in other faces' colors)",
        "renderer/scene/builder.py",
        "colors = np.repeat(np.asarray(mesh.visual.face_colors), 3, axis=0)",
        "colors = np.tile(np.asarray(mesh.visual.face_colors), (3, 1))",
        ("tests/test_scene_builder_contract.py", "tests/test_api.py", "tests/test_doc_claims_api.py",
         "tests/test_python_user.py")),
    # doc: docs/api.md: "`session.render(prepared)` after `prepared.update(...)` is the same frame by frame."
    Bug("frames-updates-not-cumulative",
        "session.frames(prepared, updates) applies each update to the original prepared scene: a pose set in update "
        "0 and not named in update 1 is gone in frame 1",
        "renderer/api.py",
        "        current.update(**update)\n        yield copy.copy(current)\n",
        "        yield copy.copy(base).update(**update)\n",
        ("tests/test_api.py", "tests/test_per_frame.py", "tests/test_doc_claims_api.py")),
    # doc: docs/reliability.md: "Compile and link errors name your file and line: a misspelled `main` (`there is no
    #      main() (is 'mian' meant to be main?)`), a function declared but never defined (at its declaration)."
    Bug("undefined-function-line-above",
        "a function declared but never defined is reported one line above its declaration (`f.frag:2:` for a "
        "declaration on line 3)",
        "renderer/vulkan/compile_errors.py",
        r'line=text.count("\n", 0, found.start()) + 1)',
        r'line=text.count("\n", 0, found.start()))',
        ("tests/test_custom_shaders.py", "tests/test_reliability.py", "tests/test_doc_claims_cli.py")),
    # doc: docs/cli.md: "write the API's outputs of the same render ([api.md](api.md), "Depth, normals and object
    #      ids"), each with `-o` or alone, for one frame (not with `--frames`)."
    Bug("output-option-alone-refused",
        "render SCENE --depth D.npy (or --ids, --normals, --linear-depth) without -o is refused with `nothing to "
        "write`",
        "renderer/cli.py",
        "if not args.output and not args.npy and not args.explain and not args.edges and not extra:",
        "if not args.output and not args.npy and not args.explain and not args.edges:",
        ("tests/test_outputs.py", "tests/test_cli_contract.py", "tests/test_doc_claims_cli.py")),
    # doc: docs/cli.md: "`watch`: renders, then re-renders whenever the scene, a mesh file, a custom shader,
    #      anything a shader `#include`s, or a twin changes, printing the time and the pipeline variant each time;"
    Bug("twin-not-a-scene-file",
        "renderer watch does not re-render when a twin is edited, and compare --html naming the scene's twin "
        "overwrites it (the twin is left out of the files the scene reads)",
        "renderer/cliargs.py",
        "(obj.shader.vertex, obj.shader.fragment, obj.shader.twin) if p is not None}",
        "(obj.shader.vertex, obj.shader.fragment) if p is not None}",
        ("tests/test_cli_commands.py", "tests/test_robust.py", "tests/test_doc_claims_cli.py",
         "tests/test_reliability.py")),
    # doc: docs/drivers.md: "Lavapipe ICDs are found by any `lvp_icd*.json` name, this machine's architecture first
    #      (`renderer/drivers.py`, the one place that knows the names; `python -m renderer.drivers --suite-icds`
    #      lists the system's and the project's for scripts)."
    Bug("icd-plain-name-not-found",
        "a driver folder holding only lvp_icd.json (the 25.0 and 26.1 packages, Debian 13's system) has no ICD: "
        "--driver mesa-25.0 is `neither a driver name ...`",
        "renderer/drivers.py",
        'folder.glob("lvp_icd*.json")',
        'folder.glob("lvp_icd.*.json")',
        ("tests/test_drivers.py", "tests/test_doc_claims_cli.py")),
    # doc: docs/cli.md: "shaders see `frame.frame_info` = (frame, frame / fps, width, height), derived from the frame
    #      number alone, so a sequence is bit-identical when rendered again."
    Bug("frame-info-height-width",
        "shaders see frame.frame_info.zw = (height, width), not (width, height): a custom shader dividing "
        "gl_FragCoord by it is off on a non-square image",
        "renderer/layouts.py",
        "(scene.frame, scene.time, scene.output.width, scene.output.height)",
        "(scene.frame, scene.time, scene.output.height, scene.output.width)",
        ("tests/test_custom_shaders.py", "tests/test_layouts.py", "tests/test_per_frame.py",
         "tests/test_doc_claims_cli.py")),
    # doc: docs/textures.md: "`procedural = "checker"` makes `squares` x `squares` cells over `size` texels; cell
    #      column k covers texels x with floor(x * squares / width) = k (rows likewise), the first color at the
    #      top-left cell."
    Bug("checker-rows-by-width",
        "a checker of size [64, 32] has its rows of cells cut by the width (4 rows of 8-texel cells), not squares "
        "rows over its height",
        "renderer/scene/textures.py",
        "    ys = (np.arange(height) * squares) // height\n",
        "    ys = (np.arange(height) * squares) // width\n",
        ("tests/test_textures.py", "tests/test_doc_claims_render.py")),
    # doc: docs/batch.md: "A bar on stderr shows jobs done / total, the failures and jobs/s, as `render --frames`
    #      does: on a terminal (an unsized one too, as `script` or a CI runner makes), never when stderr is a file or
    #      a pipe, unless `--progress` (always) or `--no-progress` (never) says otherwise."
    Bug("unsized-terminal-no-bar",
        "render --frames N (and batch) on a terminal that reports 0x0 (script, a CI runner) shows no progress bar",
        "renderer/sequence.py",
        'return {"ncols": columns or 80, "nrows": lines or 24}',
        'return {"ncols": columns, "nrows": lines}',
        ("tests/test_per_frame.py", "tests/test_batch.py", "tests/test_cli_contract.py", "tests/test_speed.py")),
    SET_START,
    # An eleventh set, written the same way (blind to the tests, from the documents' claims at their edges),
    # over 25 modules, one bug each.
    # doc: docs/diff.md: "Whatever the child does not finish (it fails, is killed, or cannot be started) the parent
    #      works out itself, so the verdict never depends on it"
    Bug("forked-net-change-left-undone",
        "diff --shift N of a million-pixel pair whose forked child cannot be started (or is killed) skips the net "
        "change: a highlight made narrower passes, where the same pair through the API fails",
        "renderer/imagediff/forked.py",
        "        if not self._done[-1]:\n",
        "        if not self._done[0]:\n",
        ("tests/test_imagediff_forked.py", "tests/test_imagediff_motion.py", "tests/test_doc_claims_diff.py")),
    # doc: docs/diff.md: "| `files` | `a`, `b`, `mask` (paths as given; mask null if none) |"
    Bug("diff-a-b-swapped",
        "renderer diff A B takes B as the reference: the JSON's files.a is B's path, the stdout line ends "
        "`[B vs A]`, the heatmap is drawn over B and a size mismatch says `A is` of B's size",
        "renderer/imagediff/cli.py",
        "return fa.result(), fb.result()",
        "return fb.result(), fa.result()",
        ("tests/test_imagediff.py", "tests/test_imagediff_ci.py", "tests/test_imagediff_contract.py",
         "tests/test_doc_claims_diff.py")),
    # doc: docs/diff.md: "**palette** images are expanded to their RGB or RGBA colours (RGBA when the palette has
    #      transparency)"
    Bug("palette-transparency-dropped",
        "a palette PNG with transparent entries is read as opaque RGB (and one without as RGBA): a translucent "
        "golden rewritten as a palette (optipng) differs from its RGBA original",
        "renderer/imagediff/io.py",
        'im = im.convert("RGBA" if "transparency" in im.info else "RGB")',
        'im = im.convert("RGB" if "transparency" in im.info else "RGBA")',
        ("tests/test_imagediff.py", "tests/test_imagediff_contract.py", "tests/test_doc_claims_diff.py")),
    # doc: docs/diff.md: "A in dim grey where nothing differs;"
    Bug("heatmap-equal-pixels-blue-green",
        "diff --heatmap paints every pixel that does not differ at all blue-green (as `differs, but within "
        "tolerance`), not A in dim grey",
        "renderer/imagediff/report.py",
        "within = (diff > 0) & ~bad & ~ignored",
        "within = (diff >= 0) & ~bad & ~ignored",
        ("tests/test_imagediff.py", "tests/test_imagediff_ci.py", "tests/test_reports.py",
         "tests/test_doc_claims_diff.py")),
    # doc: docs/diff.md: "A tile reaching past the image (by N) or holding an ignored pixel is not tested."
    Bug("net-change-tests-ignored-tiles",
        "diff --shift N --ignore X,Y,W,H tests the net change of tiles holding ignored pixels: a changed overlay "
        "inside the rectangle fails its tiles, and the moved pixels around it count as bad",
        "renderer/imagediff/netchange.py",
        "if ignored is not None and ignored.any():",
        "if ignored is not None and ignored.all():",
        ("tests/test_imagediff_motion.py", "tests/test_imagediff.py", "tests/test_doc_claims_diff.py",
         "tests/test_imagediff_contract.py")),
    # doc: docs/cli.md: "The size options `--width`, `--height` and `--samples` (override `output.width`,
    #      `output.height`, `output.samples`) are taken by every command that renders: `render`, `watch`,
    #      `compare`, and `batch`, where they apply to every job and win over the SPEC's `set`."
    Bug("batch-samples-option-ignored",
        "renderer batch SPEC -o OUT --samples 4 renders every job at the scene's own samples (1x); --width and "
        "--height still apply",
        "renderer/batching/cli.py",
        'for name in ("width", "height", "samples")',
        'for name in ("width", "height")',
        ("tests/test_batch.py", "tests/test_cli_contract.py", "tests/test_cli_commands.py",
         "tests/test_doc_claims_cli.py")),
    # doc: docs/batch.md: "For each job it reads the scene text and, after applying the job's overrides, every file
    #      the scene names: mesh files, custom vertex and fragment shaders, every file their `#include`s can resolve
    #      to (...), and twins."
    Bug("batch-twin-not-shipped",
        "a batch job whose scene names a numpy twin (scenes/custom_shaders.toml) fails on the worker with "
        "`...twin: file not found: ...`: the twin is not shipped with the scene's other files",
        "renderer/batching/inputs.py",
        '_SHADER_KEYS = ("vertex", "fragment", "twin")',
        '_SHADER_KEYS = ("vertex", "fragment")',
        ("tests/test_batch.py", "tests/test_batch_spec_contract.py")),
    # doc: docs/diff.md: "With `--update-goldens` too, goldens are updated as usual and their hashes go into FILE."
    Bug("generate-library-skips-update",
        "pytest --update-goldens --golden-generate-hash-library FILE writes FILE but creates or updates no golden "
        "(every check is only `hashed`)",
        "renderer/pytest_plugin.py",
        "if self._state.generate_hash_library is not None and not self._state.update:",
        "if self._state.generate_hash_library is not None:",
        ("tests/test_pytest_plugin.py", "tests/test_pytest_plugin_contract.py", "tests/test_pytest_plugin_runs.py",
         "tests/test_doc_claims_diff.py")),
    # doc: docs/diff.md: "`renderer render SCENE -o A.png --edges EDGES.png` writes the edge mask of a rendering:
    #      pixels whose centers a visible edge passes within 3 sub-pixel steps of, where two correct rasterizers may
    #      break ties differently."
    Bug("edges-png-inverted",
        "render --edges EDGES.png writes the mask inverted (edge pixels black, every other pixel white), so "
        "diff --mask EDGES.png relaxes everything but the edges",
        "renderer/cli.py",
        "np.where(edge_mask(prepared)[..., None], 255, 0)",
        "np.where(edge_mask(prepared)[..., None], 0, 255)",
        ("tests/test_edges.py", "tests/test_cli.py", "tests/test_doc_claims_cli.py", "tests/test_doc_claims_diff.py")),
    # doc: docs/reliability.md: "**Outputs never overwrite inputs.** `-o` and `--npy` (every frame of a sequence),
    #      `--edges`, and `compare`'s `--report`, `--diff`, `--html` may not name the scene or any file it reads
    #      (meshes, shaders, what they include, twins)."
    Bug("specular-map-file-overwritable",
        "render -o spec.png where spec.png is a material's specular_map texture overwrites it (a diffuse_map's file "
        "is still refused), and watch does not re-render when that texture changes",
        "renderer/cliargs.py",
        "for t in (m.diffuse_map, m.specular_map)",
        "for t in (m.diffuse_map,)",
        ("tests/test_robust.py", "tests/test_cli_commands.py", "tests/test_samplers.py",
         "tests/test_doc_claims_reliability.py")),
    # doc: docs/cli.md: "also writes the mask of pixels where two correct rasterizers may legitimately differ (an
    #      edge of a primitive visible there passes within 3 sub-pixel steps of the pixel center, the conformance
    #      suite's PARTIAL class)"
    Bug("edges-steep-edges-unmarked",
        "--edges marks only edges more horizontal than vertical: a near-vertical triangle edge passing through pixel "
        "centers leaves its pixels out of the mask",
        "renderer/edges.py",
        "for transpose in (False, True):",
        "for transpose in (False,):",
        ("tests/test_edges.py", "tests/test_doc_claims_cli.py")),
    # doc: docs/reliability.md: "a file outside the folders a shader may include from: the scene's folder, the
    #      folders of the shaders the scene names, the `[shaders] include` folders, `-I` folders and the renderer's
    #      own headers. The error names the path; the file is never read"
    Bug("include-root-prefix-sibling",
        '`#include "../scenes-private/x.glsl"` from a shader of scenes/ is read and compiled: a sibling folder whose '
        "name starts with an allowed folder's name counts as inside it",
        "renderer/files.py",
        "real.startswith(root.rstrip(os.sep) + os.sep)",
        "real.startswith(root.rstrip(os.sep))",
        ("tests/test_files.py", "tests/test_custom_shaders.py", "tests/test_robust.py",
         "tests/test_doc_claims_reliability.py")),
    # doc: docs/reliability.md: "**Temporaries** are named after their machine and process,
    #      `.OUT.png.renderer-HOST-PID-XXXXXXXX.tmp.png` beside an output and `renderer-spv-HOST-PID-*` in the temp
    #      folder; the first write into a folder (and the first compile of a process) removes this machine's whose
    #      process no longer runs (after `kill -9`)."
    Bug("compile-folders-never-swept",
        "a killed compile's `renderer-spv-HOST-PID-*` folder stays in the temp folder forever: the first compile of "
        "later processes no longer recognises it",
        "renderer/tempfiles.py",
        r'spv-([A-Za-z0-9]+)-(\d+)-")',
        r'spv-([A-Za-z0-9]+)-(\d+)$")',
        ("tests/test_atomic.py", "tests/test_robust.py", "tests/test_doc_claims_reliability.py")),
    # doc: docs/compare.md: "per cause `{"elements": int, "max_diff": float, "budget": float}` (the largest difference
    #      and the largest budget computed for an element of that cause"
    Bug("cause-max-diff-zero",
        "compare's report gives every cause's max_diff as 0.0 (and the table `max 0`), however far its elements "
        "are off, while `worst` lists their differences",
        "renderer/equivalence.py",
        "float(np.nanmax(diffs, initial=0.0))",
        "float(np.nanmin(diffs, initial=0.0))",
        ("tests/test_compare.py", "tests/test_compare_mutations.py", "tests/test_compare_twins.py")),
    # doc: docs/reports.md: "failures first, each with expected / actual / heatmap thumbnails (click for the
    #      full-size file)"
    Bug("summary-no-heatmap-thumbnail",
        "the golden summary's failure cards show the expected and actual thumbnails but no heatmap",
        "renderer/reports/golden_summary.py",
        '("actual", "actual (this run)"), ("heatmap", "heatmap")))',
        '("actual", "actual (this run)")))',
        ("tests/test_reports.py", "tests/test_pytest_plugin.py", "tests/test_pytest_plugin_runs.py")),
    # doc: docs/shaders.md: "a `-D` define is named only when the error comes from its expansion"
    Bug("define-blamed-for-its-line",
        "with -D BANDS=4, an undeclared identifier on a line that also uses BANDS is reported `(in the expansion of "
        "-D BANDS=4)`, though the define has nothing to do with it",
        "renderer/vulkan/compile_errors.py",
        "\n              and _from_expansion(name, defines, text, file, line, message, rerun)]",
        "]",
        ("tests/test_custom_shaders.py", "tests/test_robust.py", "tests/test_doc_claims_render.py")),
    # doc: docs/drivers.md: "PATH is an ICD json or a folder holding one."
    Bug("driver-folder-needs-complete",
        "--driver /usr/share/vulkan/icd.d (a folder holding lvp_icd.x86_64.json) is refused as `neither a driver "
        "name ... nor an ICD json or driver folder`: only folders scripts/drivers.sh marked complete are taken",
        "renderer/drivers.py",
        "icd = _icd_in(path) or lavapipe_icd(path)",
        "icd = _icd_in(path)",
        ("tests/test_drivers.py", "tests/test_cli_commands.py")),
    # doc: docs/api.md: "`session.frames(prepared, updates)` takes an iterable of updates (dicts of `update()`'s
    #      keywords) and yields one image per update"
    Bug("frames-update-time-refused",
        "session.frames(prepared, [{\"frame\": 3, \"time\": 0.1}]) is refused (`update() got an unexpected keyword "
        "argument 'time'`), though prepared.update(time=0.1) takes it",
        "renderer/scene/updates.py",
        'ARGUMENTS = ("camera", "poses", "frame", "time")',
        'ARGUMENTS = ("camera", "poses", "frame")',
        ("tests/test_api.py", "tests/test_per_frame.py", "tests/test_doc_claims_api.py")),
    # doc: docs/drivers.md: "(triangle lists, strips, fans, axis-aligned quads, line lists and strips, points; 1x
    #      and 4x; depth test on and off; clipped and inside; vertices on pixel centres, edges and sub-pixel ties;
    #      `--seeds` scenes per case, 56 cases)"
    Bug("calibrate-no-4x-probes",
        "renderer calibrate probes 1x only (28 cases, 56 rasterization probes at --seeds 2): msaa_line_plane_slip is "
        "never told apart, so two combinations reproduce every probe",
        "renderer/calibration/search.py",
        "for samples in (1, 4):",
        "for samples in (1,):",
        ("tests/test_calibration.py",)),
    # doc: docs/shaders.md: "The second is any other sampler uniform: with a `layout(...)`, an array, another
    #      sampler type, two on a line."
    Bug("integer-sampler-not-refused",
        "`uniform isampler2D ids;` in a custom fragment shader is not refused by the renderer at its line: glslang's "
        "`requires layout(binding=X)` compile error comes instead",
        "renderer/scene/samplers.py",
        r'_UNIFORM_SAMPLER = re.compile(r"\buniform\b.*\b[iu]?sampler\w*|',
        r'_UNIFORM_SAMPLER = re.compile(r"\buniform\b.*\bsampler\w*|',
        ("tests/test_samplers.py", "tests/test_custom_shaders.py", "tests/test_doc_claims_render.py")),
    # doc: docs/transparency.md: "The built-in shading models write the material's opacity as the fragment's alpha"
    Bug("opacity-not-in-block",
        "a material of opacity 0.35 is drawn at alpha 1 (its object.diffuse.a is 1): an \"alpha\" blend covers what "
        "is behind it as an opaque object would",
        "renderer/layouts.py",
        'block["diffuse"][0] = (*m.diffuse, m.opacity)',
        'block["diffuse"][0] = (*m.diffuse, 1.0)',
        ("tests/test_blend.py", "tests/test_layouts.py", "tests/test_doc_claims_render.py")),
    # doc: docs/accuracy.md: "**Error**, in 8-bit levels over RGB: RMSE over every channel value, p99 and max of
    #      each pixel's worst channel."
    Bug("p99-over-channels",
        "bench --ladder's (and --filtering's) p99 error is the 99th percentile of every channel value, not of each "
        "pixel's worst channel (it comes out lower)",
        "renderer/accuracy/groundtruth.py",
        '"p99": float(np.percentile(worst, 99))',
        '"p99": float(np.percentile(diff, 99))',
        ("tests/test_accuracy.py",)),
    # doc: docs/scene-format.md: "| **`fov_y`** | degrees, 0 < fov_y < 180; perspective only (required there) | |"
    Bug("fov-180-accepted",
        "a perspective camera with fov_y = 180 passes validation (no `camera.fov_y: must be < 180.0`) and renders "
        "a degenerate frame; 200 is refused as `must be <= 180.0`",
        "renderer/scene/load.py",
        'kwargs["fov_y"] = t.take("fov_y", "float", above=0.0, below=180.0)',
        'kwargs["fov_y"] = t.take("fov_y", "float", above=0.0, maximum=180.0)',
        ("tests/test_scene_validation.py", "tests/test_scene_refusals.py", "tests/test_doc_claims_scene.py")),
    # doc: docs/reliability.md: "A record is parsed against that schema and must name the key it is stored under,
    #      so a malformed, truncated, swapped or replaced entry (a FIFO in its place included) is removed and
    #      recompiled, with one warning per process."
    Bug("cache-record-key-unchecked",
        "two SPIR-V cache entries swapped on disk (KEY.spv and KEY.json of another key) are used as they are: a "
        "render draws the other variant's shader, with no warning and no recompile",
        "renderer/vulkan/spirvcache.py",
        'isinstance(meta, dict) and meta.get("key") == key and isinstance(meta.get("size"), int)',
        'isinstance(meta, dict) and isinstance(meta.get("size"), int)',
        ("tests/test_robust.py", "tests/test_reliability.py", "tests/test_doc_claims_reliability.py")),
    # doc: docs/api.md: "`to_toml(directory=None)` writes the builder's scene as the text of a TOML scene file that
    #      loads to the same scene: validated first (what `build()` refuses, it refuses), numpy and trimesh geometry
    #      as arrays of numbers written exactly"
    Bug("to-toml-exponent-float",
        "SceneBuilder.to_toml() writes a float whose repr has an exponent (1e-05, a trimesh vertex's 1.2e-17) as "
        "`1e-05.0`, so the text it returns does not load",
        "renderer/scene/builder.py",
        'return text if any(c in text for c in ".en") else text + ".0"',
        'return text if any(c in text for c in ".n") else text + ".0"',
        ("tests/test_scene_builder_contract.py", "tests/test_api.py", "tests/test_doc_claims_api.py")),
    SET_START,
    # doc: docs/drivers.md: "`renderer compare` chooses from the device it rendered on and prints it on its first
    #      line, `reference rules: mesa-26.1 (lavapipe Mesa 26.1.6, driver mesa-26.1)`; the report's `environment`
    #      has `reference_rules`."
    Bug("mesa-version-no-patch",
        "renderer info (and every compare report's environment, and compare's first line) gives mesa_version as "
        "the major.minor alone: `22.3`, not `22.3.6` (`reference rules: mesa-22.3 (lavapipe Mesa 22.3, ...)`)",
        "renderer/environment.py",
        'mesa = re.search(r"Mesa (\\d+(?:\\.\\d+)*(?:-devel|-rc\\d+)?)", env["driver_info"])',
        'mesa = re.search(r"Mesa (\\d+(?:\\.\\d+)?(?:-devel|-rc\\d+)?)", env["driver_info"])',
        ("tests/test_drivers.py", "tests/test_cli_commands.py", "tests/test_compare.py")),
    # doc: docs/performance.md: "When a context opens, glibc's mmap and trim thresholds are fixed
    #      (renderer/vulkan/heap.py: mmap threshold 32 MiB, trim threshold 128 MiB; `RENDERER_MALLOPT=0` keeps
    #      glibc's defaults)."
    Bug("mallopt-values-swapped",
        "the heap policy asks glibc for a 128 MiB mmap threshold and a 32 MiB trim threshold (the two values "
        "swapped): glibc refuses the first, `renderer info` says heap `default` without RENDERER_MALLOPT=0, and "
        "resubmitted whole draws fault their freed memory in again",
        "renderer/vulkan/heap.py",
        "if mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD) != 1 or mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD) != 1:",
        "if mallopt(M_MMAP_THRESHOLD, TRIM_THRESHOLD) != 1 or mallopt(M_TRIM_THRESHOLD, MMAP_THRESHOLD) != 1:",
        ("tests/test_heap.py", "tests/test_speed.py")),
    # doc: docs/reliability.md: "lavapipe cannot interrupt a running shader; in a Python process that goes on
    #      (the API), a timed-out renderer refuses further frames and must be replaced."
    Bug("timeout-not-abandoned",
        "from Python, after a frame timed out (renderer.deadline.set_timeout, a runaway shader), the same Session "
        "renders again on the still-busy device instead of refusing with `cannot render again; open a new one`, "
        "and closing it waits for the runaway shader (vkDeviceWaitIdle)",
        "renderer/vulkan/waits.py",
        "        ctx.abandoned = True  # KeyboardInterrupt or the deadline: the device is still busy, never wait "
        "for it\n",
        "",
        ("tests/test_reliability.py", "tests/test_robust.py", "tests/test_doc_claims_reliability.py")),
    # doc: docs/shaders.md: "A fragment shader that never writes `out_color` compiles, but its pixels are
    #      undefined; the renderer reads the SPIR-V and says so (exit 0, the image is written)"
    Bug("out-color-component-writes-unseen",
        "a custom fragment shader that writes out_color one component at a time (`out_color.rgb = c; out_color.a "
        "= 1.0;` ends in a per-component store through OpAccessChain) gets `warning: ...: the fragment shader "
        "never writes out_color` though it does",
        "renderer/vulkan/reflect.py",
        "_OP_ACCESS_CHAINS = (65, 66, 67)",
        "_OP_ACCESS_CHAINS = (66, 67)",
        ("tests/test_custom_shaders.py", "tests/test_doc_claims_render.py")),
    # doc: docs/performance.md: "`renderer` and `python -m renderer` turn cyclic garbage collection off first; once
    #      the command's heavy modules are loaded, everything alive is frozen into the permanent generation and
    #      collection turned back on."
    Bug("collector-left-off",
        "after `renderer` (or python -m renderer) has loaded its modules the cyclic garbage collector stays off for "
        "the command's own work (gc.isenabled() is False once startup.started() ran): a long `renderer watch` "
        "never frees its reference cycles",
        "renderer/startup.py",
        "        gc.freeze()\n        gc.enable()",
        "        gc.freeze()",
        ("tests/test_startup.py",)),
    # doc: docs/drivers.md: "`renderer.parity.compare_backends` chooses the same way (or takes `generation=`)."
    Bug("parity-generation-ignored",
        "renderer.parity.compare_backends(scene, generation=rules.by_name('mesa-25.0')) on a Mesa 22.3 device runs "
        "the reference under mesa-22.3's rules anyway (its result's `rules` is the device's): the given "
        "generation is ignored",
        "renderer/parity.py",
        "        if generation is None:\n            generation = rules.for_renderer(renderer)",
        "        generation = rules.for_renderer(renderer)",
        ("tests/test_reference_parity.py", "tests/test_parity_scenes.py", "tests/test_drivers.py")),
    # doc: docs/scene-format.md: "Unlit shows vertex colors, else the material's diffuse color." (docs/api.md:
    #      "Vertex colors show with `shading="unlit"`.")
    Bug("unlit-vertex-colors-dropped",
        "an unlit object with vertex colors (api.md's trimesh box with colors [102, 102, 102, 255]) is drawn in "
        "its material's diffuse color: image[32, 32] prints [204 204 204 255], not [102 102 102 255], on both "
        "backends",
        "renderer/interfaces.py",
        'if shading == "gouraud" or (shading == "unlit" and vertex_colors):',
        'if shading == "gouraud":',
        ("tests/test_interfaces.py", "tests/test_api.py", "tests/test_doc_claims_api.py",
         "tests/test_render_analytic.py")),
    # doc: docs/accuracy.md: "Measured with `python -m renderer.accuracy.cli --filtering --json OUT.json --plot
    #      docs/filtering.png` (renderer/accuracy/filtering.py; `--quick` is a 200 x 120 version)."
    Bug("filtering-quick-ladder-config",
        "python -m renderer.accuracy.cli --filtering --quick (and renderer bench --filtering --quick) fails with "
        "an AttributeError traceback (the ladder's quick configuration, which has no far_from, is handed to the "
        "filtering run); --filtering alone and --ladder --quick work",
        "renderer/accuracy/cli.py",
        "config = module.QUICK if args.quick else module.FULL",
        "config = ladder.QUICK if args.quick else module.FULL",
        ("tests/test_accuracy.py",)),
    # doc: docs/performance.md: "`renderer bench --peers` also runs a sphere (199,808 triangles) and a torus
    #      (65,536) at 1024², a 20-frame turntable in one process (...), ours with the default `cull = "auto"`
    #      against ours with `"none"` and against moderngl drawing every triangle"
    Bug("peers-refuse-cull-auto",
        "renderer bench --peers gives moderngl and wgpu no timing in the closed-mesh case (`unsupported: peers draw "
        "with cull = none (or auto) only`) and its closed-mesh target is NOT MEASURED: a scene with cull = \"auto\" "
        "is refused by the peers",
        "renderer/bench/base.py",
        'if scene.render.cull not in ("none", "auto"):',
        'if scene.render.cull != "none":',
        ("tests/test_bench_peers.py",)),
    # doc: docs/performance.md: "Medians of 7 repetitions for the main cases, 5 for ladders."
    Bug("ladder-reps-four",
        "renderer bench --peers (full run) times the triangle and pixel ladder cases in 4 repetitions (their "
        "rep_medians_ms have 4 entries, the line says `x 4 rep(s)`), not 5",
        "renderer/bench/harness.py",
        'ladder_reps = reps if case.group == "main" else max(3, reps - 2)',
        'ladder_reps = reps if case.group == "main" else max(3, reps - 3)',
        ("tests/test_bench_peers.py",)),
    # doc: docs/drivers.md: "It runs the reference on every probe under every combination of the rule switches
    #      above (32), and keeps the combinations that reproduce every probe exactly: images, coverage and vertex
    #      records, bit for bit."
    Bug("probe-twin-wrong-component",
        "renderer calibrate finds no combination on any driver, a measured one included (exit 1, `the closest ... "
        "differs in: vertex: shader math (probe.vert: ...)`): the probe's twin takes dot(vec4(position, normal.x), "
        "vec4(normal, position.z)) where probe.vert has position.y",
        "renderer/calibration/probe_twin.py",
        "n4 = np.concatenate([n, p[:, 1:2]], axis=1)",
        "n4 = np.concatenate([n, p[:, 2:3]], axis=1)",
        ("tests/test_calibration.py",)),
    # doc: docs/cli.md: "| `RENDERER_CACHE_DIR` | the SPIR-V cache's folder (`~/.cache/renderer`); without it,
    #      `$XDG_CACHE_HOME/renderer` when that is set |"
    Bug("xdg-cache-no-subfolder",
        "with XDG_CACHE_HOME=/x and no RENDERER_CACHE_DIR the SPIR-V cache and the calibrations are written "
        "straight into /x (/x/KEY.spv, /x/calibrations), not into /x/renderer",
        "renderer/cachedir.py",
        'return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "renderer"',
        'return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache" / "renderer"))',
        ("tests/test_reliability.py", "tests/test_robust.py", "tests/test_doc_claims_reliability.py",
         "tests/test_cli_contract.py")),
    # doc: docs/performance.md: "After main returns: the atexit handlers, a flush of stdout and stderr, then
    #      `os._exit`, skipping the module-by-module teardown; not when a non-daemon Python thread is still alive
    #      or a flush fails (then the normal exit)."
    # (Its first run edited the flush's old handler, `return` -> `pass`: the quick exit taken with status 0. The
    # handler now says the failure itself and exits 2; the same bug there is its exit skipped.)
    Bug("quick-exit-after-failed-flush",
        "`renderer info > /dev/full` (stdout on a full disk, stdout buffered) exits 0: the failed flush of stdout "
        "is said but the quick exit taken with the command's status, instead of exit 2",
        "renderer/process.py",
        "        os._exit(2)\n    except ValueError:",
        "        pass\n    except ValueError:",
        ("tests/test_startup.py", "tests/test_cli.py")),
    # doc: docs/transparency.md: "**Depth**: tested as for every object (with `depth_test = true`), never written:
    #      a transparent object hides nothing drawn after it."
    Bug("transparent-writes-depth",
        "a transparent object (opacity < 1 or blend = \"add\") writes the depth buffer on lavapipe: a transparent "
        "object drawn after it and behind it is hidden, outputs=\"depth\" holds the glass, and renderer compare of "
        "scenes/glass_sphere.toml is NOT EQUIVALENT (depth stage)",
        "renderer/vulkan/pipelines.py",
        "depthWriteEnable=vk.VK_FALSE if key.blend else vk.VK_TRUE",
        "depthWriteEnable=vk.VK_TRUE",
        ("tests/test_blend.py", "tests/test_compare.py", "tests/test_outputs.py")),
    # doc: docs/reports.md: "then **crops of the largest differences**, bad pixels first: 24x24 pixels around
    #      each, enlarged 8x nearest-neighbour, so a one-pixel edge of a sub-pixel camera nudge is an 8x8 block"
    Bug("crop-past-right-edge",
        "diff --html (and compare --html) of a 64x64 pair whose difference is 4 pixels from the right or bottom "
        "edge shows a crop cut short (16x24 pixels, 128 px wide), not a 24x24 window moved inside the image",
        "renderer/reports/page.py",
        "x0 = min(max(x - sw // 2, 0), w - sw)",
        "x0 = max(x - sw // 2, 0)",
        ("tests/test_reports.py", "tests/test_imagediff.py")),
    # doc: docs/api.md: "Each image is bit-identical to the image of that frame's scene written out and rendered
    #      from scratch, and `renderer.compare(prepared)` judges an updated frame as any other."
    Bug("camera-update-keeps-object-blocks",
        "prepared.update(camera={\"eye\": ...}) then session.render(prepared) draws the objects where the previous "
        "camera saw them (their blocks, clip_from_object included, are kept when only the camera changed); a "
        "render --frames N --orbit D sequence does not turn",
        "renderer/scene/prepared.py",
        "            if scene.camera == before.camera and scene.output == before.output:",
        "            if scene.output == before.output:",
        ("tests/test_prepared.py", "tests/test_per_frame.py", "tests/test_api.py")),
    # doc: docs/cli.md: "`batch`: see [batch.md](batch.md). A progress bar as `render --frames` has one (on a
    #      terminal unless `--no-progress`, anywhere with `--progress`); Dask's own messages go to
    #      `OUTDIR/dask.log`."
    Bug("batch-progress-default-off",
        "renderer batch SPEC -o OUT on a terminal shows no progress bar unless --progress is given (the option's "
        "default is off, not `only on a terminal`)",
        "renderer/batching/cli.py",
        'p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,',
        'p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=False,',
        ("tests/test_batch.py", "tests/test_doc_claims_cli.py")),
    # doc: docs/cli.md: "`bench`: `--peers` against moderngl and wgpu-py ([performance.md](performance.md)),
    #      `--ladder` speed against accuracy, `--filtering` the texture filtering trade"
    Bug("bench-peers-always",
        "renderer bench without --peers times moderngl and wgpu-py too (and says `unavailable` where they are not "
        "installed): the peers are run whether or not --peers is given",
        "renderer/bench/cli.py",
        'names = ["ours", *(PEER_NAMES if args.peers else ()), "reference"]',
        'names = ["ours", *PEER_NAMES, "reference"]',
        ("tests/test_bench_peers.py", "tests/test_cli_commands.py")),
    # doc: docs/api.md: "The API is `renderer/api.py`; `import renderer` re-exports its names (`dir(renderer)`,
    #      `help(renderer)`, `renderer.__all__`), and `renderer.__version__` is the installed package's version."
    Bug("all-without-error-kinds",
        "renderer.__all__ (and so `from renderer import *`, and dir(renderer) before first use) leaves out "
        "InputTypeError and InputValueError, though renderer.InputValueError itself works",
        "renderer/__init__.py",
        '_EXPORTS.update(InputTypeError="renderer.errors", InputValueError="renderer.errors")\n'
        '__all__ = list(_EXPORTS)',
        '__all__ = list(_EXPORTS)\n'
        '_EXPORTS.update(InputTypeError="renderer.errors", InputValueError="renderer.errors")',
        ("tests/test_api.py", "tests/test_doc_claims_api.py", "tests/test_import_graph.py")),
    # doc: docs/reports.md: "`renderer compare SCENE --html OUT.html`: EQUIVALENT / NOT EQUIVALENT, the
    #      cause-colored image with its legend (pixels per cause), the per-stage table, ..., crops (8x) of the worst
    #      pixels, the figures, the environment."
    Bug("compare-crops-smallest",
        "renderer compare --html of a NOT EQUIVALENT scene with more than 6 listed differences crops the 6 "
        "smallest of the report's `worst` list (the last ones), not the largest",
        "renderer/reports/compare_page.py",
        "        for item in worst:",
        "        for item in reversed(worst):",
        ("tests/test_reports.py", "tests/test_compare.py")),
    # doc: docs/accuracy.md: "**frame ms**: median of lavapipe's timestamps over 24 resubmits of a recorded frame
    #      (first submit, which JIT-compiles the shaders, discarded), pooled over 3 sweeps of the whole ladder"
    Bug("ladder-first-submit-kept",
        "bench --ladder (and --filtering) pools each point's first submit, which pays LLVM's shader compile, into "
        "its frame times: device_samples has repeats + 1 entries, the first the JIT frame",
        "renderer/accuracy/ladder.py",
        "device, wall = [], []",
        'device, wall = [first.stats["device_ms"]], [first.stats["submit_ms"]]',
        ("tests/test_accuracy.py",)),
    # doc: docs/accuracy.md: "**Regions**: *far* is the floor more than 12 units ahead, where a pixel is taller
    #      than a square (4,800 pixels); *near* the floor within 3 units, where a square is 13 or more pixels
    #      tall (29,200 pixels)."
    Bug("filtering-far-from-near",
        "bench --filtering's far region starts 3 units ahead (near_until), not 12: config.far_pixels counts "
        "most of the floor and the `RMSE far` / `p99 far` columns come out lower",
        "renderer/accuracy/filtering.py",
        "far = floor & (distance >= config.far_from)",
        "far = floor & (distance >= config.near_until)",
        ("tests/test_accuracy.py",)),
    # doc: docs/cli.md: "`--validation` runs with VK_LAYER_KHRONOS_validation and fails on any message."
    Bug("validation-warnings-unheard",
        "render --validation (and batch --validation, the suite's validation switch) records only the layer's "
        "errors: a validation warning is not a message and the render succeeds",
        "renderer/vulkan/context.py",
        "messageSeverity=vk.VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT\n"
        "                | vk.VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT,",
        "messageSeverity=vk.VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT,",
        ("tests/test_reliability.py", "tests/test_cli.py")),
    # doc: docs/scene-format.md: "| `camera_relative` | shade in eye-relative coordinates composed in float64 on
    #      the host (far from the origin); custom shaders then see world_position relative to the eye | `false` |"
    Bug("camera-relative-point-light",
        "with camera_relative = true a point light is placed at its world position in the eye-relative shading "
        "space (the eye's offset not subtracted): a scene near the origin lit by a point light renders otherwise "
        "than with camera_relative = false, on both backends",
        "renderer/layouts.py",
        'block["light_vector"][0, i] = (*(np.asarray(light.position, dtype=np.float64) - origin), 1.0)',
        'block["light_vector"][0, i] = (*np.asarray(light.position, dtype=np.float64), 1.0)',
        ("tests/test_layouts.py", "tests/test_analytic_lighting.py", "tests/test_extremes.py")),
    # doc: docs/performance.md: "The harness prints the load average at its start and end."
    Bug("bench-load-end-is-start",
        "renderer bench's report heads its run `load average 0.6 at the start, 0.6 at the end`: the figure given "
        "for the end is the start's load average",
        "renderer/bench/report.py",
        "+ (f\", {m['load_end']} at the end\" if \"load_end\" in m else \"\")",
        "+ (f\", {m['load_start']} at the end\" if \"load_end\" in m else \"\")",
        ("tests/test_bench_peers.py",)),
    # doc: docs/performance.md: "Each repetition times a few frames of every peer (enough to fill ~0.4 s), the
    #      order rotating each repetition; the ratio ours/peer is taken per repetition and its median printed."
    Bug("ratio-peer-over-ours",
        "renderer bench prints each ratio and its per-repetition figures as peer/ours (2.0 where ours is twice as "
        "fast, 0.5 expected), while ratio_of_medians stays ours/peer",
        "renderer/bench/checks.py",
        "per_rep = [a / b for a, b in zip(ours, theirs, strict=False) if b > 0]",
        "per_rep = [b / a for a, b in zip(ours, theirs, strict=False) if b > 0]",
        ("tests/test_bench_peers.py",)),
    # doc: docs/textures.md: "The filter names the mip mode too: `filter = \"nearest\"` takes the nearest level
    #      (VK_SAMPLER_MIPMAP_MODE_NEAREST), `\"linear\"` blends bilinear samples of two levels
    #      (VK_SAMPLER_MIPMAP_MODE_LINEAR: trilinear)."
    Bug("nearest-mip-blended",
        "a texture with filter = \"nearest\" and mipmaps = true blends two mip levels on lavapipe (nearest texels, "
        "linear mip mode): renderer compare of such a scene is NOT EQUIVALENT in the color stage",
        "renderer/vulkan/textures.py",
        'MIPMAP_MODES = {"nearest": vk.VK_SAMPLER_MIPMAP_MODE_NEAREST,',
        'MIPMAP_MODES = {"nearest": vk.VK_SAMPLER_MIPMAP_MODE_LINEAR,',
        ("tests/test_mipmaps.py", "tests/test_textures.py", "tests/test_samplers.py")),
    # doc: docs/transparency.md: "An object's distance is the view-space depth of its bounding sphere's centre (the
    #      centre of its vertices' bounding box, through its transform): -z in view space, or z for the `screen`
    #      projection."
    Bug("transparent-depth-untransformed",
        "two transparent spheres of the same mesh placed by their transforms at different depths are drawn in "
        "scene order (`--explain`: draw order: 0, 1, the nearer first), not back to front: each one's depth is "
        "its mesh's centre taken without its transform",
        "renderer/scene/variant.py",
        "view = view_from_world @ scene.objects[i].world_from_object @ np.append(centre, 1.0)",
        "view = view_from_world @ np.append(centre, 1.0)",
        ("tests/test_blend.py", "tests/test_explain_record.py", "tests/test_doc_claims_render.py")),
    # doc: docs/drivers.md: "A combination is out at its first differing probe, and the one nearest the newest
    #      measured generation not newer than the driver is tried first."
    Bug("calibrate-prefers-older",
        "renderer calibrate on Mesa 25.0 prefers mesa-22.3's switches (the record's `preferred` is mesa-22.3, the "
        "line ends `the one nearest mesa-22.3 is recorded`): a generation equal to the driver's is not taken as "
        "`not newer`",
        "renderer/calibration/search.py",
        "older = [r for r in rules.measured_rule_sets() if r.series <= series]",
        "older = [r for r in rules.measured_rule_sets() if r.series < series]",
        ("tests/test_calibration.py",)),
    # doc: docs/api.md: "Every `InputError` raised is also Python's own kind: `InputTypeError` (a `TypeError`: a
    #      value of the wrong type, an unknown key or keyword argument) or `InputValueError` (a `ValueError`: a
    #      value out of range or not one of the choices)."
    Bug("unknown-keyword-value-error",
        "renderer.render(scene, wdith=64) (and prepare, Session.render, PreparedScene.update with a misspelt "
        "keyword) raises InputValueError, a ValueError: `except TypeError` no longer catches an unknown keyword",
        "renderer/errors.py",
        "                              python=TypeError)",
        "                              python=ValueError)",
        ("tests/test_api.py", "tests/test_doc_claims_api.py", "tests/test_python_user.py")),
    SET_START,
    # doc: docs/reports.md: "each crop flips between A and B (button, a click on the crop, or the F key)"
    Bug("flip-key-shift-only",
        "on a diff, golden or compare HTML page, pressing f does nothing: only Shift+F (the key 'F') flips "
        "A and B; the button and a click on a crop still flip",
        "renderer/reports/page.py",
        "(e.key==='f'||e.key==='F')",
        "(e.key==='F')",
        ("tests/test_reports.py",)),
    # doc: docs/reliability.md: "The frame's fence is waited for in 50 ms slices; at the limit, or on
    #      Ctrl-C, the process prints one line and ends at once (`os._exit`: lavapipe's threads end with it;
    #      no `vkDeviceWaitIdle` sitting out the shader), exit 2 for the timeout, 130 for Ctrl-C."
    Bug("fence-slice-half-second",
        "render --timeout 1 of a runaway shader exits about 1.5 s into the frame, not 1.0-1.1 s, and "
        "Ctrl-C during a long frame takes up to half a second to end it: the fence is waited for in 500 ms "
        "slices",
        "renderer/vulkan/waits.py",
        "SLICE_NS = 50_000_000  #",
        "SLICE_NS = 500_000_000  #",
        ("tests/test_robust.py", "tests/test_reliability.py", "tests/test_doc_claims_reliability.py")),
    # doc: docs/shaders.md: "A fragment shader that never writes `out_color` compiles, but its pixels are
    #      undefined; the renderer reads the SPIR-V and says so (exit 0, the image is written)"
    Bug("out-color-warning-never",
        "a custom fragment shader that never writes out_color renders its transparent black pixels without "
        "any `warning: ...: the fragment shader never writes out_color` line (the check looks for the name "
        "among the Input variables, where it never is)",
        "renderer/vulkan/reflect.py",
        "_STORAGE_OUTPUT = 3",
        "_STORAGE_OUTPUT = 1",
        ("tests/test_custom_shaders.py", "tests/test_doc_claims_render.py")),
    # doc: docs/transparency.md: "The painter's algorithm, per object: first the opaque objects in scene
    #      order, then the transparent ones from the farthest to the nearest."
    Bug("vulkan-draw-order-ignored",
        "on lavapipe every object is drawn in scene order, whatever --explain's `draw order:` says: a "
        "glass sphere listed before the cube behind it is overwritten by the cube, two overlapping "
        "transparent quads blend differently in the two scene orders, and renderer compare finds such "
        "scenes NOT EQUIVALENT",
        "renderer/vulkan/backend.py",
        "for index in self.key.order or range(len(self.draws)):",
        "for index in range(len(self.draws)):",
        ("tests/test_blend.py", "tests/test_flush_pieces.py")),
    # doc: docs/extremes.md: "a vertex exactly on a clip plane is kept; depth exactly 1.0 fails LESS against
    #      the 1.0 clear"
    Bug("depth-less-or-equal",
        "the depth test passes equal depths (LESS_OR_EQUAL): a screen-space triangle at z = 1 is drawn "
        "over the 1.0 clear, and of two coplanar surfaces the one drawn last shows instead of the first",
        "renderer/vulkan/pipelines.py",
        "else vk.VK_COMPARE_OP_LESS)",
        "else vk.VK_COMPARE_OP_LESS_OR_EQUAL)",
        ("tests/test_render_analytic.py", "tests/test_extremes.py", "tests/test_doc_claims_render.py")),
    # doc: docs/architecture.md: "SPIR-V is cached on disk (...) by the main source, the defines, the
    #      include path and the compiler, each entry recording the files the compile read (glslang's
    #      depfile) with their hashes, re-checked on use"
    Bug("spirv-deps-unchecked",
        "after editing a file a custom shader #includes (or the shader file itself), renderer render draws "
        "the old shader again: the cached SPIR-V is used without re-checking the hashes of the files its "
        "compile read (renderer watch does not show the fix either)",
        "renderer/vulkan/spirv.py",
        "        if any(_digest(Path(path)) != digest for path, digest in deps):\n            return None\n",
        "",
        ("tests/test_custom_shaders.py", "tests/test_robust.py")),
    # doc: docs/culling.md: "every connected part encloses a volume of the same sign; a part wound against
    #      the others, or a flat closed sheet (no volume), counts as not closed"
    Bug("closed-parts-any-sign",
        'an object of two closed parts, one of them wound inside out, counts as closed: cull = "auto" '
        "culls its back faces (--explain: `cull=back (auto: closed, seen from outside)`), and the inverted "
        "part shows its inside",
        "renderer/scene/geometry.py",
        "    if (volume > 0).all():\n",
        "    if (volume > 0).any():\n",
        ("tests/test_visibility.py", "tests/test_scene_preparation.py")),
    # doc: docs/diff.md: "Two tolerances, both checked **both ways** — A's pixel against B's neighbourhood
    #      and B's pixel against A's — so that something that vanished from B, or appeared in it, still
    #      fails"
    Bug("shift-range-one-way",
        "renderer diff A.png B.png --shift 1 passes (exit 0) when B has a dot or thin line that A has "
        "nowhere near (8- and 16-bit images): only A's pixels are held against B's window ranges",
        "renderer/imagediff/shift.py",
        "for v, other in ((x, y), (y, x)):",
        "for v, other in ((x, y),):",
        ("tests/test_imagediff_motion.py", "tests/test_imagediff.py", "tests/test_doc_claims_diff.py")),
    # doc: docs/performance.md: "\"Within noise\" is computed by the harness: the median ratio at most 1, or
    #      1 inside the per-repetition quartiles (for 7 repetitions the 2nd and 6th order statistics: the
    #      87.5% sign-test confidence interval of the median)."
    Bug("noise-quartiles-inclusive",
        "renderer bench --peers's `within noise` target uses interpolated quartiles (between the 2nd and "
        "3rd, and the 5th and 6th of the 7 per-repetition ratios), so its note and its MET / NOT MET "
        "verdict differ from the 2nd and 6th order statistics",
        "renderer/bench/harness.py",
        "statistics.quantiles(per_rep, n=4)",
        'statistics.quantiles(per_rep, n=4, method="inclusive")',
        ("tests/test_bench_peers.py", "tests/test_bench_report.py")),
    # doc: docs/api.md: "`renderer.batch` is `renderer batch` ([batch.md](batch.md)): `spec_or_jobs` is a
    #      SPEC file's path or a list of job tables"
    Bug("batch-export-module",
        "renderer.batch(...) raises AttributeError (module 'renderer.batching' has no attribute 'batch'): "
        "the name is looked up in the package, not in renderer.batching.python",
        "renderer/__init__.py",
        '"batch": "renderer.batching.python",',
        '"batch": "renderer.batching",',
        ("tests/test_api.py", "tests/test_batch.py", "tests/test_doc_claims_api.py")),
    # doc: docs/scene-format.md: "Gouraud evaluates this per vertex and interpolates the color; Phong and
    #      Blinn per fragment with the interpolated normal renormalized; flat once per triangle, with the
    #      face normal at the provoking (first) vertex."
    Bug("flat-colors-interpolated",
        'shading = "flat" interpolates the three vertex colors across each triangle: under a point light '
        "or with a specular term a flat-shaded face shows a gradient instead of one color",
        "renderer/interfaces.py",
        '        return (), ("vertex_color",)\n',
        '        return ("vertex_color",), ()\n',
        ("tests/test_interfaces.py", "tests/test_analytic_lighting.py", "tests/test_render_analytic.py")),
    # doc: docs/accuracy.md: "`*` marks the Pareto front over all points (frame ms against whole-image
    #      RMSE)."
    Bug("pareto-strict-both",
        "bench --ladder marks points as Pareto (`*`) that another point beats on time at an equal RMSE "
        "(the fp64 rows, whose error is fp32's to the digit): a point counts as dominated only when beaten "
        "on both",
        "renderer/accuracy/ladder.py",
        "(cj < ci or ej < ei)",
        "(cj < ci and ej < ei)",
        ("tests/test_accuracy.py",)),
    # doc: docs/performance.md: "the ratio ours/peer is taken per repetition and its median printed."
    Bug("case-ratio-of-medians",
        "renderer bench --peers prints, for each case, the ratio of the two medians as the ours/peer "
        "figure beside the per-repetition ratios, not the median of those per-repetition ratios",
        "renderer/bench/report.py",
        'extra = f"  {r[\'median\']:.3f}      (',
        'extra = f"  {r[\'ratio_of_medians\']:.3f}      (',
        ("tests/test_bench_report.py",)),
    # doc: docs/performance.md: "A full run takes a few minutes on 2 cores (`--quick`: fewer repetitions);
    #      `--json OUT.json` keeps every sample, `--plot OUT.png` draws the ladders and ratios."
    Bug("bench-json-plot-swapped",
        "renderer bench --json OUT.json writes no JSON: the run ends trying to draw the plot into OUT.json "
        "(and --plot OUT.png writes the figures as JSON text into OUT.png)",
        "renderer/bench/cli.py",
        "write_bench_outputs(results, args.json, args.plot, report.plot",
        "write_bench_outputs(results, args.plot, args.json, report.plot",
        ("tests/test_bench_report.py", "tests/test_cli_commands.py")),
    # doc: docs/accuracy.md: "nearest and bilinear filtering read one or four texels of level 0 for a pixel
    #      that covers many squares, so the far floor is moire (RMSE 89 to 94 levels, p99 175 to 180)"
    Bug("p99-far-whole-image",
        "bench --filtering's table gives the whole image's p99 in its `p99 far` column, not the far floor's",
        "renderer/accuracy/filtering.py",
        'f"{f[\'p99\']:.0f} | {n[\'rmse\']:.2f} |"',
        'f"{e[\'p99\']:.0f} | {n[\'rmse\']:.2f} |"',
        ("tests/test_accuracy.py",)),
    # doc: docs/performance.md: "`renderer bench --peers` also runs a sphere (199,808 triangles) and a torus
    #      (65,536) at 1024², a 20-frame turntable in one process"
    Bug("closed-torus-half",
        "renderer bench --peers's closed-mesh case draws a torus of 16,384 triangles (64 subdivisions), "
        "not 65,536: its heading reads `sphere + torus (216,192 triangles)`",
        "renderer/bench/sequences.py",
        "minor_radius=0.3, subdivisions=128,",
        "minor_radius=0.3, subdivisions=64,",
        ("tests/test_bench_peers.py",)),
    # doc: docs/performance.md: "**Pixel-heavy frames** (16 lights; 2048², 4096²) are fragment-shader bound
    #      and equal within noise; at 4096² the numpy copy of the 64 MB image out of the mapped target costs
    #      ~10 ms per frame into a reused array."
    Bug("pixel-ladder-no-4096",
        "a full renderer bench --peers run stops the resolution ladder at 2048x2048: no `100k sphere at "
        "4096x4096` case, row or plot point",
        "renderer/bench/cases.py",
        "(256, 512, 2048, 4096)",
        "(256, 512, 2048)",
        ("tests/test_bench_peers.py", "tests/test_bench_report.py")),
    # doc: docs/batch.md: "every file their `#include`s can resolve to (beside the including file, beside
    #      the user's shader, in the `[shaders] include` directories; all candidates are shipped, so glslang
    #      picks the same one as on the client)"
    # (Its first run edited the search list as it was, `[dirname(current), dirname(shader)]`; the search now
    # also looks beside each file that included the current one, and the same bug there is this edit.)
    Bug("include-beside-includer-unshipped",
        "a batch job whose shader includes lib/helper.glsl, which includes common.glsl beside it, fails on "
        "the worker (common.glsl not found) though renderer render draws it: an include is looked for "
        "beside the user's shader and in the include folders only, not beside the file that includes it",
        "renderer/batching/inputs.py",
        "search = list(dict.fromkeys(chain)) + sorted(d for d in dirs)",
        "search = [os.path.dirname(shader)] + sorted(d for d in dirs)",
        ("tests/test_batch.py",)),
    # doc: README.md: "Bad input of any kind is one line naming file, line and key, exit code 2, and nothing
    #      is written:"
    Bug("key-line-without-table",
        "an error in a key of a table (materials[0].shininess = -4 on line 31) names the line of the "
        "table's header (`[[materials]]`), not the key's own line: keys are recorded without their table",
        "renderer/scene/locate.py",
        "value_owner = table + _split_dotted(key.group(1))",
        "value_owner = _split_dotted(key.group(1))",
        ("tests/test_key_lines.py", "tests/test_scene_messages.py", "tests/test_doc_claims_scene.py")),
    # doc: docs/performance.md: "A flush that fails ends the process too: stdout that cannot be written
    #      (`renderer info > /dev/full`) is one `error: output: ...` line and exit 2, a reader that went
    #      away exit 141."
    Bug("broken-pipe-exit-1",
        "renderer info | true (a reader that went away before the output was flushed) exits 1, as an "
        "internal failure, not 141",
        "renderer/process.py",
        "os._exit(141)",
        "os._exit(1)",
        ("tests/test_startup.py", "tests/test_robust.py", "tests/test_cli_contract.py",
         "tests/test_cli.py")),
    # doc: docs/scene-format.md: "`L = ambient + sum (diffuse * max(n.l, 0) + specular * s) * color *
    #      intensity * att`"
    Bug("light-intensity-dropped",
        "a light's intensity is ignored: intensity = 2 (or --set lights.key.intensity=0.2) renders as 1",
        "renderer/layouts.py",
        "radiance = np.asarray(light.color, dtype=np.float64) * light.intensity",
        "radiance = np.asarray(light.color, dtype=np.float64)",
        ("tests/test_layouts.py", "tests/test_analytic_lighting.py", "tests/test_render_analytic.py")),
    # doc: docs/performance.md: "`renderer bench --peers` renders the same scenes with this project, with
    #      **moderngl** (...) and with **wgpu-py** (wgpu-native on its Vulkan backend, pinned to lavapipe by
    #      `VK_ICD_FILENAMES`), in one process, and prints medians and the ratios **ours/peer**"
    Bug("peers-without-wgpu",
        "renderer bench --peers times moderngl alone: wgpu-py (installed) gets no row, no ours/wgpu ratio "
        "and no whole-process start, and the `ours/wgpu` target says NOT MEASURED",
        "renderer/bench/peers.py",
        'PEER_NAMES = ("moderngl", "wgpu")',
        'PEER_NAMES = ("moderngl",)',
        ("tests/test_bench_peers.py",)),
    # doc: docs/scene-format.md: "`{rotate = {axis = [x, y, z], degrees = d}}` (or `{rotate = [[x, y, z],
    #      d]}`)"
    Bug("rotate-degrees-as-radians",
        "a rotate step of 60 degrees turns the object by 60 radians (about 198 degrees); multiples of 90 "
        "degrees still turn right",
        "renderer/scene/transforms.py",
        "    r = math.radians(d)\n",
        "    r = d\n",
        ("tests/test_transforms.py", "tests/test_render_analytic.py")),
    # doc: docs/cli.md: "**Precision.** `[render] precision` (or `--precision`) picks the built-in shaders'
    #      arithmetic type: `fp32`; `fp64` (`double` throughout, except `pow`, which GLSL has only in
    #      float32); ..."
    Bug("fp64-not-offered",
        'renderer render SCENE --precision fp64 (or precision = "fp64") is refused on lavapipe, which has '
        "shaderFloat64: `render.precision: this device has no fp64 shader arithmetic (it has fp32, fp16)`",
        "renderer/vulkan/context.py",
        '("fp64",) if available.shaderFloat64 else ())',
        "())",
        ("tests/test_drivers.py", "tests/test_render_analytic.py", "tests/test_doc_claims_render.py")),
    # doc: docs/diff.md: "bytes follow IEND (`damaged PNG: 9 bytes of trailing data after IEND`);"
    Bug("png-trailing-data-accepted",
        "renderer diff of a PNG with bytes appended after its IEND chunk compares it (exit 0 or 1) instead "
        "of exit 2 with `damaged PNG: N bytes of trailing data after IEND`",
        "renderer/imagediff/io.py",
        "    if pos != len(data):\n",
        "    if pos > len(data):\n",
        ("tests/test_imagediff.py", "tests/test_imagediff_ci.py", "tests/test_doc_claims_diff.py")),
    # doc: docs/diff.md: "When no pixel is bad, the report crops the largest differences within tolerance
    #      instead."
    Bug("crops-in-ignored-rectangle",
        "diff --ignore X,Y,W,H --html of a pair with no bad pixel crops the differences inside the ignored "
        "rectangle (a timestamp overlay), which are not judged and in no statistic",
        "renderer/reports/diff_page.py",
        "np.where(bad | ignored, 0.0, diff)",
        "np.where(bad, 0.0, diff)",
        ("tests/test_reports.py", "tests/test_imagediff.py")),
    # doc: docs/scene-format.md: "| `material` | a material's name | a matte grey (ambient 0.1, diffuse 0.8)
    #      |"
    Bug("default-material-no-ambient",
        "an object that names no material has no ambient term: its side turned away from the lights "
        "renders black, not 0.1 grey",
        "renderer/scene/model.py",
        'DEFAULT_MATERIAL = Material("default", ambient=(0.1, 0.1, 0.1),',
        'DEFAULT_MATERIAL = Material("default", ambient=(0.0, 0.0, 0.0),',
        ("tests/test_scene_contract.py", "tests/test_render_analytic.py", "tests/test_doc_claims_scene.py")),
    # doc: docs/drivers.md: "Measured figures (2 seeds, 113 probes): on Mesa 26.1.6 with its measured rules
    #      hidden (`RENDERER_RULES_UNMEASURED=mesa-26.1`, which makes a measured generation look new),
    #      exactly 1 of the 32 combinations reproduces every probe, and it is `mesa-26.1`'s."
    Bug("calibrate-one-seed-default",
        "renderer calibrate without --seeds runs one scene per case (57 probes, not 113), and the record "
        "says `calibrated on this driver from 56 rasterization probes and 1 shader-math probe`",
        "renderer/calibration/cli.py",
        '"--seeds", type=int, default=2,',
        '"--seeds", type=int, default=1,',
        ("tests/test_calibration.py",)),
    # doc: docs/extremes.md: "**Vulkan (lavapipe).** 1x1 renders the pixel-center sample; 16384 x 1 renders
    #      (cheap); 16385 is refused at load naming output.width / output.height; NaN and Inf are refused at
    #      load with file:line:key."
    Bug("extremes-no-height-limit-row",
        "python -m renderer.accuracy.extremes --report writes the limits table without its `height 16385` "
        "row: the output.height refusal is never tried",
        "renderer/accuracy/extremes.py",
        'for dim in ("width", "height"):',
        'for dim in ("width",):',
        ("tests/test_extremes.py",)),
    # doc: docs/reliability.md: "the first write into a folder (and the first compile of a process) removes
    #      this machine's whose process no longer runs (after `kill -9`)."
    Bug("sweep-once-per-folder",
        "a killed writer's `.out.png.renderer-HOST-PID-XXXXXXXX.tmp.png` in the temp folder stays after "
        "renderer render -o /tmp/out.png when that run compiled a shader first: a folder swept for compile "
        "folders is not swept again for output temporaries",
        "renderer/tempfiles.py",
        "key = (os.path.abspath(folder), pattern.pattern)",
        "key = (os.path.abspath(folder),)",
        ("tests/test_robust.py", "tests/test_atomic.py", "tests/test_doc_claims_reliability.py")),
    SET_START,
    # The fourteenth list: written blind (its author read none of the tests), one bug in each of 30
    # renderer modules.
    # doc: docs/cli.md: "Nothing is written on an error: outputs go to a temporary file renamed into place
    # only after the render succeeded."
    Bug("atomic-failure-renames-partial-temp",
        "a write that fails half-way (full disk, Ctrl-C during encoding) renames the partial temp file over "
        "the destination instead of removing it, so a truncated PNG/JSON replaces the old file",
        "renderer/atomic.py",
        "        with contextlib.suppress(OSError):\n            tmp.unlink()\n        raise",
        "        with contextlib.suppress(OSError):\n            os.replace(tmp, dest)\n        raise",
        ("tests/test_atomic.py", "tests/test_robust.py")),

    # doc: docs/cli.md: "`render`, `watch` and `compare` also take `--timeout SECONDS` (default
    # `$RENDERER_TIMEOUT`, else 60 s per frame; exit 2)"
    Bug("deadline-env-beats-timeout-option",
        "with RENDERER_TIMEOUT=60 exported, `renderer render --timeout 1` of a runaway shader still waits "
        "60 s: the environment variable wins over the command-line option",
        "renderer/deadline.py",
        "    if _timeout is not None:\n        return _timeout\n    raw = os.environ.get(ENV)\n"
        "    return DEFAULT_TIMEOUT if raw in (None, \"\") else parse_seconds(raw, ENV)",
        "    raw = os.environ.get(ENV)\n    if raw not in (None, \"\"):\n        return "
        "parse_seconds(raw, ENV)\n"
        "    return DEFAULT_TIMEOUT if _timeout is None else _timeout",
        ("tests/test_robust.py", "tests/test_reliability.py", "tests/test_cli.py",
         "tests/test_cli_contract.py")),

    # doc: docs/reliability.md: "the first write into a folder (and the first compile of a process) removes
    # this machine's whose process no longer runs (after `kill -9`)."
    Bug("tempfiles-dead-pid-counts-alive",
        "after a `renderer render` is killed with SIGKILL, its `.OUT.png.renderer-HOST-PID-*.tmp.png` is "
        "never swept by later runs: a pid that no longer exists is judged still running",
        "renderer/tempfiles.py",
        "    except ProcessLookupError:\n        return False",
        "    except ProcessLookupError:\n        return True",
        ("tests/test_atomic.py", "tests/test_robust.py")),

    # doc: docs/cli.md: "(an edge of a primitive visible there passes within 3 sub-pixel steps of the pixel
    # center, the conformance suite's PARTIAL class)"
    Bug("edges-default-one-subpixel",
        "`renderer render scene.toml --edges EDGES.png` marks only pixels whose center is within 1 "
        "sub-pixel "
        "step of an edge instead of 3, so `diff --mask EDGES.png` misses legitimate rasterizer differences",
        "renderer/edges.py",
        "subpixels: float = 3.0",
        "subpixels: float = 1.0",
        ("tests/test_edges.py",)),

    # doc: docs/reliability.md: "an include cycle (a file including itself, or a pair including each other)
    # unless every file in it has an include guard"
    Bug("files-include-cycle-one-guard-enough",
        "a shader pair a.glsl <-> b.glsl where only a.glsl has an include guard is accepted, and glslang "
        "then expands the cycle until --timeout instead of a one-line include-cycle error",
        "renderer/files.py",
        "                if not all(guarded for _, _, guarded in loop):",
        "                if not any(guarded for _, _, guarded in loop):",
        ("tests/test_files.py", "tests/test_robust.py", "tests/test_fuzz.py")),

    # doc: docs/reliability.md: "every argparse error of every subcommand (...), `--frames` < 1, `--fps`
    # <= 0,
    # `--orbit` without a sequence"
    Bug("cliargs-fps-zero-accepted",
        "`renderer render s.toml --frames 4 --orbit 90 --fps 0 -o f_%04d.png` is not refused with a "
        "one-line "
        "`--fps: must be a positive number` error (exit 2); it divides by zero later (exit 1)",
        "renderer/cliargs.py",
        "    if not math.isfinite(args.fps) or args.fps <= 0:",
        "    if not math.isfinite(args.fps) or args.fps < 0:",
        ("tests/test_cli.py", "tests/test_robust.py", "tests/test_cli_contract.py")),

    # doc: docs/cli.md: "`--linear-depth L.npy` (the distance along the view axis)"
    Bug("cli-linear-depth-writes-window-depth",
        "`renderer render s.toml --linear-depth L.npy` writes the window depth in [0, 1] (what "
        "--depth writes) "
        "instead of the distance along the view axis",
        "renderer/cli.py",
        "    array = outputs[\"linear_depth\" if option == \"--linear-depth\" else OUTPUT_OPTIONS[option]]",
        "    array = outputs[OUTPUT_OPTIONS[option]]",
        ("tests/test_outputs.py", "tests/test_cli_commands.py")),

    # doc: docs/reliability.md: "With a float format (`rgba16f`, `rgba32f`), a shader that writes NaN or Inf
    # leaves those values in the image: `renderer render` counts them and warns"
    Bug("output-inf-pixels-not-counted",
        "an rgba32f scene whose shader writes +Inf (not NaN) renders without the `pixels are NaN or Inf` "
        "warning, and `--strict` does not fail: only NaN channels are counted",
        "renderer/output.py",
        "    count = int(np.count_nonzero(~np.isfinite(image).all(axis=-1)))",
        "    count = int(np.count_nonzero(np.isnan(image).any(axis=-1)))",
        ("tests/test_robust.py", "tests/test_reliability.py", "tests/test_doc_claims_render.py",
         "tests/test_outputs.py")),

    # doc: docs/api.md: "`object_names` | `\"object_id\"` | {id: the object's `name`}" (example prints
    # {1: 'ball', 2: 'floor'})
    Bug("outputs-object-names-by-index",
        "`renderer.render(scene, outputs=\"object_id\")['object_names']` is {0: 'ball', 1: 'floor'}: keyed "
        "by the object index, not by the id the object_id array holds (index + 1)",
        "renderer/outputs.py",
        "        result[\"object_names\"] = {i + 1: obj.name for i, obj in enumerate(scene.objects)}",
        "        result[\"object_names\"] = {i: obj.name for i, obj in enumerate(scene.objects)}",
        ("tests/test_outputs.py", "tests/test_api.py")),

    # doc: docs/scene-format.md: "`direction` | xyz, non-zero, the way the light travels"
    Bug("layouts-directional-light-reversed",
        "a directional light with direction = [0, -1, -1] lights the faces turned away from it: the frame "
        "block packs the travel direction instead of the unit vector towards the light",
        "renderer/layouts.py",
        "(*transforms.unit(-np.asarray(light.direction, dtype=np.float64)), 0.0)",
        "(*transforms.unit(np.asarray(light.direction, dtype=np.float64)), 0.0)",
        ("tests/test_analytic_lighting.py", "tests/test_render_analytic.py", "tests/test_scenes.py")),

    # doc: docs/api.md: "Every `InputError` raised is also Python's own kind: `InputTypeError` (a `TypeError`
    # ...) or `InputValueError` (a `ValueError`: a value out of range or not one of the choices)."
    Bug("errors-plain-inputerror-not-valueerror",
        "`renderer.render('missing.toml')` raises an InputError that `except ValueError` does not catch: "
        "errors raised as plain InputError are no longer InputValueError",
        "renderer/errors.py",
        "        return super().__new__(InputValueError if cls is InputError else cls, *args, **kwargs)",
        "        return super().__new__(cls, *args, **kwargs)",
        ("tests/test_api.py", "tests/test_doc_claims_api.py")),

    # doc: docs/textures.md: "after an odd side the last texel takes three (2i, 2i + 1, 2i + 2), so no texel
    # is left out"
    Bug("textures-mip-odd-side-divides-by-two",
        "a mipmapped texture with an odd side (a 5x3 texels PNG) gets wrong (too bright, wrapped) texels in "
        "the last column/row of its next level: the 3-texel box is divided as if it held 2",
        "renderer/scene/textures.py",
        "    count[-1] = size - first[-1]",
        "    count[-1] = min(2, size)",
        ("tests/test_mipmaps.py", "tests/test_textures.py")),

    # doc: docs/scene-format.md: "`transform` | steps applied in list order (the first acts first on the
    # vertices)"
    Bug("transforms-compose-reversed",
        "an object with transform = [{scale = 2}, {translate = [1, 0, 0]}] ends up at x = 2: the steps are "
        "composed so that the last acts first",
        "renderer/scene/transforms.py",
        "    for t in transforms:\n        m = t @ m",
        "    for t in transforms:\n        m = m @ t",
        ("tests/test_transforms.py", "tests/test_scene_contract.py")),

    # doc: docs/transparency.md: "`cull = \"auto\"` does not cull a transparent object (its back faces show
    # through its front faces)"
    Bug("visibility-auto-culls-transparent",
        "a glass sphere (opacity 0.5) under the default cull = \"auto\" is drawn with back faces "
        "culled, so its "
        "far side no longer shows through; --explain says `cull=back (auto: closed ...)`",
        "renderer/scene/visibility.py",
        "    if obj.material.transparent:\n"
        "        return \"none\", \"auto: transparent (its back faces show through its front faces)\"\n"
        "    if not scene.render.depth_test:",
        "    if not scene.render.depth_test:",
        ("tests/test_visibility.py", "tests/test_blend.py")),

    # doc: docs/scene-format.md: "a wrong type, a missing required key, an unknown or misspelled key, a value
    # out of range, NaN or Inf anywhere is an error naming file, line and key."
    Bug("locate-array-of-tables-off-by-one",
        "a bad key in the second [[objects]] table is reported at a line of the first one (and one in the "
        "first at its [[objects]] header): array-of-tables entries are numbered from 1",
        "renderer/scene/locate.py",
        "                        index = self._array_counts.get(name, 0)",
        "                        index = self._array_counts.get(name, 1)",
        ("tests/test_key_lines.py", "tests/test_scene_messages.py")),

    # doc: README.md: "| `[[lights]]` | `point` or `directional`, `name`, `color`, `intensity`, `attenuation`
    # (at most 16) |"
    Bug("load-sixteen-lights-refused",
        "a scene with exactly 16 [[lights]] is refused (`16 lights; the shaders support at most "
        "16`) instead "
        "of rendering",
        "renderer/scene/load.py",
        "    if len(lights) > MAX_LIGHTS:",
        "    if len(lights) >= MAX_LIGHTS:",
        ("tests/test_scene_validation.py", "tests/test_doc_claims_scene.py", "tests/test_scene_contract.py")),

    # doc: docs/textures.md: "**OBJ files**: the `vt` lines, as (u, 1 - v): an OBJ's v runs up its image."
    Bug("meshes-obj-texcoords-not-flipped",
        "a textured OBJ (scenes/textured_spot.toml) shows its diffuse_map upside down: the file's vt v is "
        "taken as the texture row coordinate without 1 - v",
        "renderer/scene/meshes.py",
        "    return np.stack([uv[:, 0], 1.0 - uv[:, 1]], axis=-1)",
        "    return np.stack([uv[:, 0], uv[:, 1]], axis=-1)",
        ("tests/test_textures.py", "tests/test_mesh_welding.py")),

    # doc: docs/scene-format.md: "`blend` | `\"alpha\"` (...) or `\"add\"` (src_alpha, one: light added;
    # transparent at any opacity)"
    Bug("model-add-blend-opaque-at-opacity-1",
        "a material with blend = \"add\" and the default opacity 1.0 is drawn as an opaque object "
        "(no blending, "
        "depth writes, scene order) instead of adding its light",
        "renderer/scene/model.py",
        "        return self.opacity < 1.0 or self.blend == \"add\"",
        "        return self.opacity < 1.0",
        ("tests/test_blend.py", "tests/test_doc_claims_render.py")),

    # doc: docs/diff.md: "`--max-bad N` or `P%` | how many bad pixels are allowed: a count, or a
    # percentage of
    # the compared (not ignored) pixels, rounded down"
    Bug("imagediff-max-bad-percent-of-all-pixels",
        "`renderer diff a.png b.png --max-bad 1% --ignore 0,0,64,32` allows 1% of every pixel of the image, "
        "ignored ones included, so allowed_bad is too large and a failing pair passes",
        "renderer/imagediff/compare.py",
        "    allowed = o.max_bad.allowed(n_judged)",
        "    allowed = o.max_bad.allowed(a.width * a.height)",
        ("tests/test_imagediff.py", "tests/test_imagediff_contract.py", "tests/test_doc_claims_diff.py")),

    # doc: docs/diff.md: "Spots are ordered worst first (largest difference, then most bad pixels, then
    # top to
    # bottom and left to right)."
    Bug("spots-ordered-by-count-first",
        "`renderer diff --json` lists first the spot with the most bad pixels rather than the one with the "
        "largest difference, and the HTML crops follow that order",
        "renderer/imagediff/spots.py",
        "    spots.sort(key=lambda s: (-s[\"max_abs\"], -s[\"bad_pixels\"], s[\"y\"], s[\"x\"]))",
        "    spots.sort(key=lambda s: (-s[\"bad_pixels\"], -s[\"max_abs\"], s[\"y\"], s[\"x\"]))",
        ("tests/test_imagediff.py", "tests/test_reports.py")),

    # doc: docs/diff.md: "bytes follow IEND (`damaged PNG: 9 bytes of trailing data after IEND`);"
    Bug("imagediff-io-trailing-data-accepted",
        "`renderer diff golden.png out.png` where golden.png has bytes appended after IEND compares "
        "(exit 0) "
        "instead of exit 2 `damaged PNG: N bytes of trailing data after IEND`",
        "renderer/imagediff/io.py",
        "    if pos != len(data):",
        "    if pos > len(data):",
        ("tests/test_imagediff.py", "tests/test_imagediff_contract.py", "tests/test_imagediff_ci.py",
         "tests/test_doc_claims_diff.py")),

    # doc: docs/batch.md: "`<value>` the value as written (a whole float as an integer, `true`/`false`, ...)"
    # ... "`teapot_shininess-8_fov_y-30`"
    Bug("spec-whole-float-not-integer-in-id",
        "a SPEC sweep { \"materials.0.shininess\" = [8.0, 32.5] } names its first job "
        "`teapot_shininess-8.0` (and its PNG) instead of `teapot_shininess-8`",
        "renderer/batching/spec.py",
        "    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:\n"
        "        return str(int(value))",
        "    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:\n"
        "        return str(value)",
        ("tests/test_batch_spec_contract.py", "tests/test_batch.py")),

    # doc: docs/batch.md: "**`--resume`** skips a job when batch.json holds an ok record of the same id, ...
    # and the PNG on disk still has the recorded sha256."
    Bug("run-resume-ignores-png-checksum",
        "`renderer batch spec.toml -o out --resume` keeps a job whose PNG was overwritten or "
        "corrupted since "
        "the last run: only the file's existence is checked, not its recorded sha256",
        "renderer/batching/run.py",
        "    return regular_sha256(out / job.output) == old.get(\"sha256\")",
        "    return regular_sha256(out / job.output) is not None",
        ("tests/test_batch.py",)),

    # doc: docs/reliability.md: "On disk each SPIR-V entry carries its sha256 and size (...), checked on
    # every
    # read: a truncated or overwritten entry (...) is removed, recompiled and reported once on stderr."
    Bug("spirvcache-checks-size-only",
        "a SPIR-V cache entry overwritten with other bytes of the same length is handed to lavapipe "
        "(crash or "
        "VkErrorUnknown, or the wrong shader) instead of being removed and recompiled with a warning",
        "renderer/vulkan/spirvcache.py",
        "    elif meta[\"size\"] != len(spv) or meta[\"sha256\"] != hashlib.sha256(spv).hexdigest():",
        "    elif meta[\"size\"] != len(spv):",
        ("tests/test_reliability.py", "tests/test_robust.py")),

    # doc: docs/shaders.md: "every error of the stage, each with its file and line (the first 8, then a
    # count)"
    Bug("compile-errors-nine-shown",
        "a custom fragment shader with 12 errors lists 9 of them in the error line, and the trailing "
        "`(and N more error(s))` count is one too high",
        "renderer/vulkan/compile_errors.py",
        "for f, n, m in shown[1:MAX_SHOWN])",
        "for f, n, m in shown[1:MAX_SHOWN + 1])",
        ("tests/test_custom_shaders.py", "tests/test_scene_messages.py")),

    # doc: docs/reports.md: "The golden summary `tests/results/index.html` ...: failures first, each with
    # expected / actual / heatmap thumbnails"
    Bug("golden-summary-failures-last",
        "the golden summary index.html lists the failed and missing checks after every passed one "
        "instead of "
        "first, so the failures are not on the first screen",
        "renderer/reports/golden_summary.py",
        "    records = sorted(records, key=lambda r: (r.get(\"status\") not in BAD, ",
        "    records = sorted(records, key=lambda r: (r.get(\"status\") in BAD, ",
        ("tests/test_reports.py", "tests/test_pytest_plugin.py")),

    # doc: docs/diff.md: "`--update-goldens` | goldens that are missing or out of tolerance are written
    # (atomically) and the test passes; goldens still within tolerance, and their records, are left byte for
    # byte alone, so re-running never churns files in git"
    Bug("pytest-plugin-update-rewrites-passing-goldens",
        "`pytest --update-goldens` rewrites every golden that is still within tolerance (and its NAME.json "
        "record, with a new time), status `updated` instead of `passed`",
        "renderer/pytest_plugin.py",
        "                if result.equal:\n                    self._record(place, \"passed\", "
        "result.summary(), "
        "golden)",
        "                if result.equal and not self._state.update:\n"
        "                    self._record(place, \"passed\", result.summary(), golden)",
        ("tests/test_pytest_plugin.py", "tests/test_pytest_plugin_runs.py",
         "tests/test_pytest_plugin_contract.py")),

    # doc: docs/performance.md: "(...) in one process, and prints medians and the ratios **ours/peer**"
    Bug("bench-ratios-inverted",
        "`renderer bench --peers` reports per-repetition ratios (and their median) as peer/ours, so "
        "a slower "
        "renderer shows a ratio below 1 and passes `<= 1.0 within noise`",
        "renderer/bench/checks.py",
        "    per_rep = [a / b for a, b in zip(ours, theirs, strict=False) if b > 0]",
        "    per_rep = [b / a for a, b in zip(ours, theirs, strict=False) if a > 0]",
        ("tests/test_bench_peers.py", "tests/test_bench_report.py")),

    # doc: docs/drivers.md: "If none reproduces the driver, it prints, for the combination that came closest,
    # every probe that differs, ...; removes any record for the driver; exits 1; and `renderer compare` keeps
    # refusing the driver."
    Bug("calibrate-failure-keeps-old-record",
        "`renderer calibrate` on a driver no rule combination reproduces exits 1 but leaves an earlier "
        "calibration record in place, so `renderer compare` goes on accepting the driver",
        "renderer/calibration/cli.py",
        "        forget(info)\n        name, row = result.closest()",
        "        name, row = result.closest()",
        ("tests/test_calibration.py",)),

    # doc: docs/scene-format.md: "`shininess` | >= 0; 0 makes the specular factor 1 (pow's 0^0 is defined
    # here)"
    Bug("groundtruth-shininess-zero-cuts-at-zero",
        "`renderer bench --ladder` and the analytic ground truth give shininess 0 a specular factor "
        "of 0 where "
        "r.v <= 0 (pow(0, 0) as 0), so they disagree with the renders' factor 1",
        "renderer/accuracy/groundtruth.py",
        "    if shininess == 0:\n        return np.ones_like(cos_angle)",
        "    if shininess == 0:\n        return (cos_angle > 0).astype(np.float64)",
        ("tests/test_accuracy.py", "tests/test_analytic_lighting.py", "tests/test_extremes.py")),
    SET_START,
    # The fifteenth list: written blind (its author read none of the tests), 30 bugs in the renderer
    # modules with the fewest seeded bugs per line so far.

    # doc: docs/extremes.md: "Reversed-Z stores 1 - d instead (near -> 1, far -> 0)"
    Bug("extremes-theory-reversed-z-inverted",
        "`python -m renderer.accuracy.extremes` (and theory_separation) computes the standard "
        "depth theory dz from 1 - d and the reversed-Z one from d, so the theory columns and "
        "gains are swapped.",
        "renderer/accuracy/extremes.py",
        "stored = 1.0 - d if reversed_z else d",
        "stored = d if reversed_z else 1.0 - d",
        ("tests/test_extremes.py",)),
    # doc: renderer/accuracy/extremes.py: "Pixel centers strictly below the first edge (float64 line through"
    Bug("extremes-expected-coverage-pixel-corner",
        "The extremes report's expected coverage of the huge triangles samples pixel corners "
        "instead of pixel centers, so exact lavapipe coverage is reported as differing from the "
        "expected pixels.",
        "renderer/accuracy/extremes.py",
        "    y, x = np.mgrid[0:size, 0:size] + 0.5\n",
        "    y, x = np.mgrid[0:size, 0:size]\n",
        ("tests/test_extremes.py",)),
    # doc: docs/extremes.md: "a gain of ulp(d) / ulp(1 - d) ~ z / (2 n) over the standard mapping"
    Bug("extremes-reversed-z-gain-inverted",
        "The depth-precision case reports the reversed-Z measured gain as reversed dz / standard "
        "dz, so a large gain of reversed-Z comes out as a value below 1.",
        "renderer/accuracy/extremes.py",
        'row["reversed-Z measured gain"] = hi / rev_hi',
        'row["reversed-Z measured gain"] = rev_hi / hi',
        ("tests/test_extremes.py",)),
    # doc: renderer/vulkan/backend.py: "other objects or geometry, another variant, another output"
    Bug("backend-update-ignores-output-change",
        "Frame.update (Session.render / sequence of the same objects) accepts a scene with "
        "another [output] (background, size) and resubmits the old recording: the old background,"
        " or a wrong-sized readback.",
        "renderer/vulkan/backend.py",
        "        if (prepared.key != self.key or scene.output != self.scene.output\n",
        "        if (prepared.key != self.key\n",
        ("tests/test_per_frame.py", "tests/test_prepared.py", "tests/test_api.py")),
    # doc: renderer/vulkan/backend.py: "A flush follows each ~`per_batch` primitives of the frame"
    Bug("backend-draw-pieces-flush-off-by-one",
        "draw_pieces does not flush a split draw when exactly per_batch primitives have "
        "accumulated, so the pieces run one batch long and the flushes drift from the documented "
        "cadence.",
        "renderer/vulkan/backend.py",
        "flush = since_flush >= per_batch\n",
        "flush = since_flush > per_batch\n",
        ("tests/test_flush_pieces.py", "tests/test_draw_segments.py")),
    # doc: docs/api.md: "the object index + 1 of the depth test's winner (scene order), 0 for the background"
    Bug("backend-object-id-push-constant-dropped",
        "render(..., outputs=(\"object_id\",)) no longer pushes each draw's object index, so every "
        "object's pixels get the same (undefined) id instead of its own index + 1.",
        "renderer/vulkan/backend.py",
        'if self.capture or "object_id" in self.outputs:',
        "if self.capture:",
        ("tests/test_outputs.py", "tests/test_api.py")),
    # doc: renderer/bench/sequences.py: "The same triangles as one object"
    Bug("sequences-merged-scene-index-base",
        "renderer bench --peers' 64-objects case merges the spheres with index offsets advanced "
        "by the index count instead of the vertex count, so the 'one object' scene draws other "
        "(or out-of-range) triangles.",
        "renderer/bench/sequences.py",
        "        base += len(g.positions)\n",
        "        base += len(g.indices)\n",
        ("tests/test_bench_peers.py",)),
    # doc: renderer/bench/sequences.py: "ratio many/one, taken per repetition, median printed"
    Bug("sequences-many-over-one-swapped",
        "measure_objects reports many_over_one as the one-object time over the 64-object time "
        "(the inverse ratio), so the '<= 1.15' target is judged on the wrong figure.",
        "renderer/bench/sequences.py",
        'r = ratios(cpu[name]["many"], cpu[name]["one"])',
        'r = ratios(cpu[name]["one"], cpu[name]["many"])',
        ("tests/test_bench_peers.py", "tests/test_bench_report.py")),
    # doc: docs/extremes.md: "big.toml:2: output.width: must be <= 16384, got 16385"
    Bug("extremes-scenes-limit-scene-swapped",
        "limit_scene('width', 16385) makes a 1 x 16385 scene, so the extremes' 'width 16385' row "
        "is refused naming output.height (and the height row naming output.width).",
        "renderer/accuracy/extremes_scenes.py",
        'w, h = (value, 1) if dimension == "width" else (1, value)',
        'w, h = (1, value) if dimension == "width" else (value, 1)',
        ("tests/test_extremes.py",)),
    # doc: renderer/bench/harness.py: "A quarter second per frame: five single frames"
    Bug("harness-reference-reps-off-by-one",
        "renderer bench's measure_case times the numpy reference in six repetitions instead of "
        "five (one more rep median than documented).",
        "renderer/bench/harness.py",
        'if name == "reference" and rep >= min(reps, 5):',
        'if name == "reference" and rep > min(reps, 5):',
        ("tests/test_bench_peers.py",)),
    # doc: docs/performance.md: "the median ratio at most 1, or 1"
    Bug("harness-within-noise-and-instead-of-or",
        "evaluate_targets calls the 100k frame 'within noise' only when the median ratio is <= 1 "
        "AND 1 lies in the quartiles, so a median below 1 with fewer than 4 reps (or tight "
        "quartiles) is not met.",
        "renderer/bench/harness.py",
        "(r <= 1.0 or (q1 is not None and q1 <= 1.0 <= q3))",
        "(r <= 1.0 and (q1 is not None and q1 <= 1.0 <= q3))",
        ("tests/test_bench_peers.py", "tests/test_bench_report.py")),
    # doc: docs/diff.md: "6·√k·c, so it needs more than 36 such pixels in one tile"
    Bug("netchange-sigmas-four",
        "renderer diff --shift N's net-change test allows 4 standard deviations of noise instead "
        "of 6, so sub-pixel moves of textured or noisy pictures are counted bad.",
        "renderer/imagediff/netchange.py",
        "SIGMAS = 6.0",
        "SIGMAS = 4.0",
        ("tests/test_imagediff_motion.py", "tests/test_imagediff.py")),
    # doc: docs/diff.md: "widened by allowances worked out for the tile: *curvature*, at each end"
    Bug("netchange-curvature-sign-low-end",
        "renderer diff --shift N narrows the low end of each tile's interval by the curvature "
        "allowance instead of widening it, so a sub-pixel move whose tile sum dips between whole-"
        "pixel offsets fails.",
        "renderer/imagediff/netchange.py",
        "np.maximum(np.maximum(lo - bend - value, value - hi - bend), 0.0)",
        "np.maximum(np.maximum(lo + bend - value, value - hi - bend), 0.0)",
        ("tests/test_imagediff_motion.py", "tests/test_imagediff.py")),
    # doc: docs/diff.md: "matches it on every channel within the threshold, checked both ways"
    Bug("shift-offset-match-one-way",
        "renderer diff --offset-match N keeps the smaller of the A-to-B and B-to-A distances, so "
        "a dot or line present in only one image passes.",
        "renderer/imagediff/shift.py",
        "np.maximum(m_ab, m_ba, out=m_ab)",
        "np.minimum(m_ab, m_ba, out=m_ab)",
        ("tests/test_imagediff_motion.py", "tests/test_imagediff.py")),
    # doc: renderer/imagediff/shift.py: "keeps every differing pixel's window, allowance box"
    Bug("shift-changed-columns-margin-short",
        "renderer diff --shift N on integer images crops each band to the changed columns widened"
        " by N instead of N + 2, so pixels at the span's edge lose their curvature and continued-"
        "slope allowance.",
        "renderer/imagediff/shift.py",
        "s0, s1 = _changed_columns(pa, pb, width, n + 2)",
        "s0, s1 = _changed_columns(pa, pb, width, n)",
        ("tests/test_imagediff_motion.py", "tests/test_imagediff.py")),
    # doc: renderer/accuracy/ladder.py: "A point is dominated when another is no worse on both and strictly"
    Bug("ladder-pareto-needs-both-strict",
        "renderer bench --ladder's pareto_front keeps a point that another beats on one axis and "
        "ties on the other, so dominated points are marked on the Pareto front.",
        "renderer/accuracy/ladder.py",
        "(cj < ci or ej < ei)",
        "(cj < ci and ej < ei)",
        ("tests/test_accuracy.py",)),
    # doc: renderer/accuracy/ladder.py: "`features` times the same scene with one feature switched at a time"
    Bug("ladder-extra-lights-off-by-one",
        "make_scene(lights=n) for n > 2 adds one light fewer than asked, so the ladder's 4- and "
        "16-light feature rows render 3 and 15 lights and fail their light-count check.",
        "renderer/accuracy/ladder.py",
        "for i in range(len(chosen), lights):",
        "for i in range(len(chosen) + 1, lights):",
        ("tests/test_accuracy.py",)),
    # doc: docs/scene-format.md: "Unlit shows vertex colors, else the material's diffuse color."
    Bug("interfaces-unlit-vertex-colors-dropped",
        "An unlit object with vertex colors no longer passes the vertex_color varying, so "
        "renderer render shows the material's diffuse color instead of its vertex colors.",
        "renderer/interfaces.py",
        'if shading == "gouraud" or (shading == "unlit" and vertex_colors):',
        'if shading == "gouraud":',
        ("tests/test_interfaces.py", "tests/test_scenes.py", "tests/test_doc_claims_render.py")),
    # doc: docs/drivers.md: "the one nearest the newest measured generation"
    Bug("calibration-nearest-measured-strict",
        "renderer calibrate prefers the measured generation strictly older than the driver, so on"
        " a measured series (e.g. Mesa 25.0) it reports and tries the previous generation's rules"
        " first.",
        "renderer/calibration/search.py",
        "older = [r for r in rules.measured_rule_sets() if r.series <= series]",
        "older = [r for r in rules.measured_rule_sets() if r.series < series]",
        ("tests/test_calibration.py", "tests/test_drivers.py")),
    # doc: docs/compare.md: "`{\"x\", \"y\", \"stage\", \"cause\", \"diff\", \"budget\"}`, the largest first"
    Bug("equivalence-worst-smallest-first",
        "renderer compare --report lists `worst` with the smallest differences first, so the 16 "
        "kept are the least informative ones.",
        "renderer/equivalence.py",
        'entries.sort(key=lambda e: (-e["diff"], e["cause"] != "unknown"))',
        'entries.sort(key=lambda e: (e["diff"], e["cause"] != "unknown"))',
        ("tests/test_compare.py", "tests/test_reports.py")),
    # doc: docs/compare.md: "(a pixel with an unknown difference in any stage is red)"
    Bug("equivalence-cause-map-first-cause-wins",
        "renderer compare --diff colors a pixel by the first cause marked there, so an unknown "
        "difference on a pixel already marked as explained is not shown red.",
        "renderer/equivalence.py",
        "np.where((current == 0) | (index == len(CAUSES)), index, current)",
        "np.where(current == 0, index, current)",
        ("tests/test_compare.py", "tests/test_compare_mutations.py", "tests/test_reports.py",
         "tests/test_doc_claims_cli.py")),
    # doc: renderer/vulkan/backend.py: "the frame and per-object uniform blocks"
    Bug("resources-buffer-write-ignores-offset",
        "Buffer.write drops its offset, so every object's uniform block lands in slot 0: in a "
        "scene of several objects the first is drawn with the last one's transform and material "
        "and the others read an empty block.",
        "renderer/vulkan/resources.py",
        "count=raw.size, offset=offset)[:] = raw",
        "count=raw.size)[:] = raw",
        ("tests/test_layouts.py", "tests/test_scenes.py", "tests/test_render_analytic.py")),
    # doc: docs/diff.md: "**no alpha is opaque**: an image without alpha against one with alpha is"
    Bug("bands-alpha-needs-both-images",
        "renderer diff of an RGB image against an RGBA one drops the alpha channel (it is "
        "compared only when both have alpha), so transparent pixels of the RGBA image pass "
        "against opaque ones.",
        "renderer/imagediff/bands.py",
        'has_alpha = (a.has_alpha or b.has_alpha) and alpha != "ignore"',
        'has_alpha = (a.has_alpha and b.has_alpha) and alpha != "ignore"',
        ("tests/test_imagediff.py", "tests/test_imagediff_contract.py")),
    # doc: docs/batch.md: "**The worker lays them out once per content**"
    Bug("worker-tree-key-missing-digest",
        "renderer batch workers key the laid-out file tree by the files' paths only, so a mesh or"
        " shader edited between batches is rendered from the stale copy.",
        "renderer/batching/worker.py",
        "listing = sorted((path, digest) for path, digest, _ in files)",
        "listing = sorted(path for path, digest, _ in files)",
        ("tests/test_batch.py", "tests/test_doc_claims_reliability.py")),
    # doc: docs/extremes.md: "(depth 1 at near, GREATER, cleared to 0)"
    Bug("pipelines-cache-key-missing-reversed-z",
        "The pipeline cache key leaves out reversed_z, so a Session that rendered a scene and "
        "then renders it with [render] reversed_z = true reuses the LESS pipeline against a 0 "
        "clear (and draws nothing).",
        "renderer/vulkan/pipelines.py",
        "frame.depth_test, frame.reversed_z, frame.guard_depth,",
        "frame.depth_test, frame.guard_depth,",
        ("tests/test_api.py", "tests/test_per_frame.py", "tests/test_extremes.py")),
    # doc: renderer/accuracy/groundtruth.py: "with n = 1 that is the pixel center at +0.5"
    Bug("groundtruth-samples-at-pixel-corner",
        "ground_truth places its rays at (x + i/n, y + j/n) instead of sub-pixel centers, so the "
        "1-ray truth samples pixel corners and every accuracy figure is shifted by half a sample.",
        "renderer/accuracy/groundtruth.py",
        "offsets = (np.arange(n) + 0.5) / n",
        "offsets = np.arange(n) / n",
        ("tests/test_accuracy.py", "tests/test_analytic_lighting.py", "tests/test_extremes.py")),
    # doc: renderer/vulkan/spirv.py: "a hit re-hashes them, so an edit to any include recompiles"
    Bug("spirv-cache-ignores-edited-dependencies",
        "A SPIR-V cache hit is rejected only when a dependency is missing, not when its hash "
        "changed, so an edited custom shader or include keeps rendering the old SPIR-V (renderer "
        "render / watch).",
        "renderer/vulkan/spirv.py",
        "if any(_digest(Path(path)) != digest for path, digest in deps):",
        "if any(_digest(Path(path)) is None for path, digest in deps):",
        ("tests/test_custom_shaders.py", "tests/test_cli_commands.py")),
    # doc: docs/api.md: "located at the line of the call that set the key"
    Bug("builder-locate-skips-own-key",
        "SceneBuilder errors name the line of the table's first call (or the builder's creation) "
        "instead of the call that set the bad key, e.g. output(height=-1) on a later line.",
        "renderer/scene/builder.py",
        "for cut in range(len(path), -1, -1):",
        "for cut in range(len(path) - 1, -1, -1):",
        ("tests/test_scene_builder_contract.py", "tests/test_api.py", "tests/test_scene_messages.py")),
    # doc: docs/culling.md: "follows the mesh's own winding (the sign of each part's volume)"
    Bug("geometry-closed-winding-cross-swapped",
        "closed_winding computes each part's volume with the cross product reversed, so cull = "
        '"auto" takes the built-in sphere, cube and torus as wound clockwise and culls their '
        "front faces.",
        "renderer/scene/geometry.py",
        "np.cross(b, c)",
        "np.cross(c, b)",
        ("tests/test_visibility.py", "tests/test_mesh_welding.py", "tests/test_builtin_meshes.py")),
    # doc: docs/diff.md: "child does not finish (it fails, is killed, or cannot be started) the parent"
    Bug("forked-range-map-redoes-finished-bands",
        "When the forked --shift child dies mid-way, range_map redoes the bands that were "
        "finished and leaves the unfinished ones zero, so their differences pass.",
        "renderer/imagediff/forked.py",
        "if not self._done[k]])",
        "if self._done[k]])",
        ("tests/test_imagediff_forked.py",)),
    SET_START,
    # The sixteenth list: written blind (its author read none of the tests), 30 bugs in the renderer
    # modules with the fewest seeded bugs per line so far.

    # doc: renderer/bench/peer_ours.py: "`device_time()` submits a second recording with timestamps"
    Bug("peer-ours-rerecord-drops-timestamps",
        "After a turntable view that needs a new recording, the ours peer's device-time frame is recorded "
        "without timestamps, so device_time() fails (no device_ms) instead of reporting lavapipe's time.",
        "renderer/bench/peer_ours.py",
        "self.timestamped = renderer.prepare(scene, timestamps=True)",
        "self.timestamped = renderer.prepare(scene)",
        ("tests/test_bench_peers.py",)),
    # doc: renderer/bench/peer_moderngl.py: "Takes a parsed `Scene` (phong or blinn objects"
    Bug("peer-moderngl-blinn-define-from-specular",
        "The moderngl peer's GLSL header defines SHADING_BLINN whenever the object has specular, so a "
        "Phong scene is drawn with Blinn highlights and disagrees with ours.",
        "renderer/bench/peer_moderngl.py",
        'blinn="#define SHADING_BLINN" if blinn else ""',
        'blinn="#define SHADING_BLINN" if specular else ""',
        ("tests/test_bench_peers.py",)),
    # doc: renderer/bench/peer_wgpu.py: "copies need rows aligned to 256 bytes"
    Bug("peer-wgpu-row-bytes-rounded-down",
        "The wgpu peer rounds its readback row pitch down instead of up to 256 bytes, so any width that "
        "is not a multiple of 64 pixels fails the copy (or a 0-byte buffer) instead of rendering.",
        "renderer/bench/peer_wgpu.py",
        "self.row_bytes = -(-w * 4 // 256) * 256",
        "self.row_bytes = w * 4 // 256 * 256",
        ("tests/test_bench_peers.py",)),
    # doc: docs/extremes.md: "The far plane (red) is drawn first, the near (green) second"
    Bug("extremes-scenes-far-plane-at-near-offset",
        "depth_scene puts the red 'far' plane at -sep/2 too, so both planes sit at the same depth and "
        "z-fight at every separation: the depth-precision scan never resolves.",
        "renderer/accuracy/extremes_scenes.py",
        'b.object(vertices=quad(separation / 2, 1.45, True), material="far", shading="unlit")',
        'b.object(vertices=quad(-separation / 2, 1.45, True), material="far", shading="unlit")',
        ("tests/test_extremes.py",)),
    # doc: docs/extremes.md: "(depth 1 at near, GREATER, cleared to 0)"
    Bug("backend-reversed-z-clears-depth-to-one",
        "With [render] reversed_z the depth attachment is cleared to 1 instead of 0, so the GREATER test "
        "rejects every fragment and the image is background only.",
        "renderer/vulkan/backend.py",
        "far = 0.0 if self.scene.render.reversed_z else 1.0",
        "far = 1.0",
        ("tests/test_visibility.py", "tests/test_parity_scenes.py")),
    # doc: renderer/vulkan/backend.py: "leaves up to `in_flight` of its frames there for the next one"
    Bug("backend-sequence-pool-keeps-one-too-few",
        "A sequence with a pool (renderer.Session) leaves in_flight - 1 finished frames instead of "
        "in_flight, so the next render prepares (and records) a frame again instead of reusing one.",
        "renderer/vulkan/backend.py",
        "while len(free) > (0 if pool is None else in_flight):",
        "while len(free) > (0 if pool is None else in_flight - 1):",
        ("tests/test_per_frame.py", "tests/test_api.py")),
    # doc: renderer/vulkan/backend.py: "every piece but a draw's last is a whole number of them"
    Bug("backend-pieces-ignore-draw-segments",
        "draw_pieces no longer rounds a piece to whole draw-module segments, so big strips and lists are "
        "cut where lavapipe does not cut the whole draw: images differ by an ulp from the unsplit draw.",
        "renderer/vulkan/backend.py",
        "take = min(max(take // segment, 1) * segment, left) * per",
        "take = min(max(take, 1), left) * per",
        ("tests/test_flush_pieces.py", "tests/test_draw_segments.py")),
    # doc: docs/extremes.md: "d(z) = z_c / w_c = f / (f - n) * (1 - n / z)"
    Bug("extremes-depth01-far-plus-near",
        "depth01 scales by f/(f+n) instead of f/(f-n): the far plane no longer maps to depth 1 and the "
        "one-ulp theory dz in the depth-precision table is wrong.",
        "renderer/accuracy/extremes.py",
        "return far / (far - near) * (1 - near / z)",
        "return far / (far + near) * (1 - near / z)",
        ("tests/test_extremes.py",)),
    # doc: renderer/accuracy/extremes.py: "Pixels the floor covers whose four neighbors it covers too"
    Bug("extremes-floor-interior-keeps-last-row",
        "floor_interior clears only the first image row, so floor pixels on the last row (whose lower "
        "neighbour is outside the image) count as interior and enter the texture truth figures.",
        "renderer/accuracy/extremes.py",
        "inner[[0, -1]] = False",
        "inner[[0]] = False",
        ("tests/test_extremes.py",)),
    # doc: renderer/accuracy/extremes.py: "over the depths z0 (1 +- tilt) they span (the far end"
    Bug("extremes-theory-drops-far-half",
        "theory_separation samples depths only from z0 (1 - 2 tilt) to z0, missing the far end where dz "
        "is largest: the theory dz is too small and measured/theory too large.",
        "renderer/accuracy/extremes.py",
        "z = z0 * np.linspace(1 - 2 * tilt, 1 + 2 * tilt, 257)",
        "z = z0 * np.linspace(1 - 2 * tilt, 1, 257)",
        ("tests/test_extremes.py",)),
    # doc: renderer/bench/sequences.py: "run 0 primes every cache (SPIR-V, Mesa's) and gives the images"
    Bug("sequences-turntable-counts-priming-run",
        "The turntable figures include the priming run (cold shader caches) among the samples: one "
        "sample too many and a CPU/wall median biased upwards.",
        "renderer/bench/sequences.py",
        "if rep > 0:",
        "if rep >= 0:",
        ("tests/test_bench_peers.py", "tests/test_speed.py")),
    # doc: renderer/bench/sequences.py: "with this project's PNG writer at our default level"
    Bug("sequences-same-png-without-project-writer",
        "The moderngl_same_png turntable command loses --writer project, so it writes with Pillow like "
        "the plain loop and the 'same PNG writer' figure compares nothing new.",
        "renderer/bench/sequences.py",
        'commands[same] = [python, str(script), *common, "--writer", "project", "-o",',
        'commands[same] = [python, str(script), *common, "-o",',
        ("tests/test_bench_peers.py",)),
    # doc: docs/performance.md: "wall is within a few percent of lavapipe's own timestamps"
    Bug("harness-wall-over-device-inverted",
        "wall_over_device is device/wall instead of wall/device, so it reads below 1 and the "
        "'ours wall/device <= 1.05' target is always met.",
        "renderer/bench/harness.py",
        'row["wall_over_device"] = row["median_ms"] / row["device_ms"]',
        'row["wall_over_device"] = row["device_ms"] / row["median_ms"]',
        ("tests/test_bench_report.py", "tests/test_bench_peers.py")),
    # doc: renderer/bench/harness.py: "[0]: the priming run"
    Bug("harness-warm-cpu-includes-priming",
        "The warm whole-process CPU figure takes the median over the priming run too (cold caches), "
        "overstating the warm-render CPU target's measurement.",
        "renderer/bench/harness.py",
        "statistics.median(cpu[name][1:])",
        "statistics.median(cpu[name])",
        ("tests/test_bench_peers.py", "tests/test_bench_report.py")),
    # doc: renderer/imagediff/netchange.py: "Tiles are square, TILE pixels and every doubling of that"
    Bug("netchange-skips-image-of-exactly-one-tile",
        "An image exactly TILE + 2N pixels on a side, which holds one whole tile, gets no net-change test: "
        "a changed shade there passes --shift.",
        "renderer/imagediff/netchange.py",
        "if height < TILE + 2 * n or width < TILE + 2 * n:",
        "if height <= TILE + 2 * n or width <= TILE + 2 * n:",
        ("tests/test_imagediff_motion.py", "tests/test_imagediff.py")),
    # doc: renderer/imagediff/netchange.py: "sqrt(|T| ((s_A^2 + s_B^2)/12 + t^2/3) + L_T)"
    Bug("netchange-rounding-and-threshold-weights-swapped",
        "The per-pixel noise variance weighs the stored step by 1/3 and the threshold by 1/12: 8-bit "
        "images get a much wider allowance, and shading changes pass the net-change test.",
        "renderer/imagediff/netchange.py",
        "per_pixel = (steps[0] ** 2 + steps[1] ** 2) / 12.0 + threshold * threshold / 3.0",
        "per_pixel = (steps[0] ** 2 + steps[1] ** 2) / 3.0 + threshold * threshold / 12.0",
        ("tests/test_imagediff_motion.py", "tests/test_imagediff.py")),
    # doc: renderer/imagediff/netchange.py: "the tiles flush with the far ends (the last column and row"
    Bug("netchange-far-row-of-tiles-only-corner",
        "The tiling flush with the bottom end keeps only its corner tile: a region near the bottom of the "
        "image lies whole only in smaller tiles, and a net change there can go unflagged.",
        "renderer/imagediff/netchange.py",
        "            grids.append((ends[0], cols))",
        "            grids.append((ends[0], ends[1]))",
        ("tests/test_imagediff_motion.py",)),
    # doc: renderer/bench/sequences.py: "64 small spheres (one draw each) against the same ... triangles"
    Bug("report-objects-many-one-swapped",
        "The objects line of the bench report prints the one-object CPU time as 'many' and the 64-object "
        "time as 'one'.",
        "renderer/bench/report.py",
        "many {row['many_cpu_ms']:.1f}, one {row['one_cpu_ms']:.1f}",
        "many {row['one_cpu_ms']:.1f}, one {row['many_cpu_ms']:.1f}",
        ("tests/test_bench_report.py",)),
    # doc: renderer/interfaces.py: "a custom one reads them all; ... reads `uv` too"
    Bug("interfaces-custom-fragment-drops-uv",
        "A custom fragment shader that samples a texture no longer gets the uv varying (CONSUMES_UV is "
        "not defined): its texture lookups read uv = 0 and the object shows one texel.",
        "renderer/interfaces.py",
        "return tuple(v.name for v in VARYINGS) + ((UV.name,) if texcoords else ()), ()",
        "return tuple(v.name for v in VARYINGS), ()",
        ("tests/test_interfaces.py", "tests/test_custom_shaders.py", "tests/test_samplers.py")),
    # doc: renderer/interfaces.py: "the varyings at their own width, as float32"
    Bug("interfaces-read-attachment-cuts-to-three",
        "Captured varying attachments are read back cut to 3 channels, so vertex_color loses its alpha "
        "in renderer compare's captures.",
        "renderer/interfaces.py",
        "return image[..., :VARYING[capture.name].width] if capture.name in VARYING else image",
        "return image[..., :3] if capture.name in VARYING else image",
        ("tests/test_interfaces.py", "tests/test_compare.py")),
    # doc: renderer/imagediff/shift.py: "Bands of rows carry N rows of halo so the result is the same"
    Bug("shift-range-halo-one-row-short",
        "The range test's bands carry N rows of halo instead of N + 1, so the curvature allowance at "
        "band boundaries differs from the whole image's: large images get a different --shift map.",
        "renderer/imagediff/shift.py",
        'halo = n + 1 if mode == "range" else n',
        "halo = n",
        ("tests/test_imagediff_motion.py", "tests/test_imagediff.py")),
    # doc: renderer/imagediff/shift.py: "A NaN matches only a NaN at the same pixel"
    Bug("shift-nan-matches-numbers",
        "Under --shift on float images a NaN pixel facing a finite one passes (difference 0), while NaN "
        "against NaN is marked infinite.",
        "renderer/imagediff/shift.py",
        "d[np.isnan(v) & ~np.isnan(other)] = np.inf",
        "d[np.isnan(v) & np.isnan(other)] = np.inf",
        ("tests/test_imagediff_motion.py", "tests/test_imagediff.py")),
    # doc: renderer/bench/base.py: "peers draw rgba8 at 1 sample only"
    Bug("base-peers-accept-float-or-msaa",
        "A scene in rgba32f at 1 sample, or rgba8 at 4 samples, is no longer refused as Unsupported: "
        "peers draw it in rgba8 at 1 sample and are reported as disagreeing or compared on other work.",
        "renderer/bench/base.py",
        'if out.format != "rgba8" or out.samples != 1:',
        'if out.format != "rgba8" and out.samples != 1:',
        ("tests/test_bench_peers.py",)),
    # doc: renderer/accuracy/filtering.py: "rays per pixel at (x + (i + 0.5)/n, y + (j + 0.5)/n)"
    Bug("filtering-truth-rays-off-center",
        "The filtering ground truth's rays start at the pixel corner instead of the sub-pixel centres, "
        "shifting the truth by half a sub-pixel and inflating every RMSE figure.",
        "renderer/accuracy/filtering.py",
        "offsets = (np.arange(n) + 0.5) / n",
        "offsets = np.arange(n) / n",
        ("tests/test_accuracy.py", "tests/test_textures.py", "tests/test_mipmaps.py")),
    # doc: renderer/reports/compare_page.py: "one spot per cause present, unknown first"
    Bug("compare-page-unknown-spots-last",
        "Without a report 'worst' list the crops list the explained causes first and the extra round "
        "goes to the first explained cause, not to the unknown pixels that fail the comparison.",
        "renderer/reports/compare_page.py",
        'key=lambda i: causes[i] != "unknown")',
        'key=lambda i: causes[i] == "unknown")',
        ("tests/test_reports.py", "tests/test_compare.py")),
    # doc: renderer/accuracy/ladder.py: "not the guard of a frame without depth test"
    Bug("ladder-guard-depth-counts-as-depth-buffer",
        "The feature checks count the guard depth attachment as a tested depth buffer, so 'depth buffer "
        "off' reports a depth buffer and its check fails.",
        "renderer/accuracy/ladder.py",
        "return frame.depth is not None and not frame.key.guard_depth",
        "return frame.depth is not None",
        ("tests/test_accuracy.py",)),
    # doc: renderer/bench/cases.py: "subdivisions 158 is 99,224 triangles (4 s^2 - 4 s)"
    Bug("cases-ladder-triangle-count-formula",
        "The triangle-ladder cases are named and placed by 4 s^2 triangles instead of 4 s^2 - 4 s: "
        "wrong case names, titles and x positions on the plot.",
        "renderer/bench/cases.py",
        "tris = 4 * s * s - 4 * s",
        "tris = 4 * s * s",
        ("tests/test_bench_peers.py", "tests/test_speed.py")),
    # doc: renderer/parity.py: "comparing probe images compares coverage and visibility exactly"
    Bug("parity-coverage-mismatch-needs-all-channels",
        "A probe pixel counts as a coverage mismatch only when every channel differs, so a pixel where "
        "only the alpha (coverage) or only the object id differs is reported as matching.",
        "renderer/parity.py",
        "probe_diff = np.any(ref_probe != vk_probe, axis=-1)",
        "probe_diff = np.all(ref_probe != vk_probe, axis=-1)",
        ("tests/test_reference_parity.py", "tests/test_parity_scenes.py")),
    # doc: renderer/calibration/search.py: "The preferred generation's own switches first"
    Bug("search-candidates-farthest-first",
        "Calibration tries the candidates farthest from the preferred generation first, so among several "
        "exact ones it records the least likely switches instead of the preferred generation's.",
        "renderer/calibration/search.py",
        "pool.sort(key=lambda c: sum(getattr(c, n) != getattr(preferred, n) for n in switches()))",
        "pool.sort(key=lambda c: sum(getattr(c, n) != getattr(preferred, n) for n in switches()),"
        " reverse=True)",
        ("tests/test_calibration.py",)),
    # doc: renderer/vulkan/context.py: "Device and driver identity, recorded beside goldens and reports"
    Bug("context-api-version-minor-mask",
        "device_info's api_version masks the minor version with 12 bits instead of 10, so Vulkan 1.3 "
        "is recorded as 1.1027 in goldens and reports.",
        "renderer/vulkan/context.py",
        '"api_version": f"{api >> 22}.{(api >> 12) & 0x3FF}.{api & 0xFFF}",',
        '"api_version": f"{api >> 22}.{(api >> 12) & 0xFFF}.{api & 0xFFF}",',
        ("tests/test_startup.py", "tests/test_drivers.py")),
]


SETS = [[]]
for _entry in _LISTED:
    if _entry is SET_START:
        SETS.append([])
    else:
        SETS[-1].append(_entry)
BUGS = [bug for bugs in SETS for bug in bugs]


def _cell(text: str) -> str:
    """Text for a cell of a Markdown table: its pipes escaped."""
    return text.replace("|", "\\|")


def write_doc(results: list) -> None:
    """The rows of the bugs run rewritten in the doc's table (new bugs added in BUGS' order), the total
    counted over every row."""
    text = DOC.read_text()
    head, rest = text.split(BEGIN, 1)
    body, tail = rest.split(END, 1)
    # A row is found by its bug's cell: a bug's words may hold " | " (a shell pipe), escaped in the table.
    cells = {f"| {_cell(b.what)} | `": b.what for b in BUGS}
    rows = {cells[line[:line.index(" | `") + 4]]: line for line in body.splitlines()
            if line.startswith("| ") and " | `" in line and line[:line.index(" | `") + 4] in cells}
    for bug, caught, _ in results:
        rows[bug.what] = f"| {_cell(bug.what)} | `{bug.file}` | {' '.join(bug.tests) if caught else '**escaped**'} |"
    ordered = [rows[b.what] for b in BUGS if b.what in rows]
    caught = sum(not row.endswith("**escaped** |") for row in ordered)
    lines = ["| bug | file | test files run: caught |", "|---|---|---|", *ordered,
             f"\n{caught} of {len(ordered)} caught ({100 * caught / len(ordered):.0f}%)."]
    DOC.write_text(head + BEGIN + "\n" + "\n".join(lines) + "\n" + END + tail)


def run_tests(tree: Path, tests: tuple[str, ...], env: dict, show: bool = False) -> int:
    """pytest's exit code for `tests` in `tree`; with `show`, its last lines on a failure (what failed)."""
    python = str(ROOT / ".venv" / "bin" / "python")
    proc = subprocess.run([python, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-p", "no:xdist", *tests],
                          cwd=tree, env=env, capture_output=True, text=True)
    if show and proc.returncode:
        print("\n".join((proc.stdout + proc.stderr).splitlines()[-40:]), file=sys.stderr)
    return proc.returncode


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("bugs", nargs="*", help="bug ids (default: all)")
    parser.add_argument("--set", type=int, choices=range(1, len(SETS) + 1), help="run the N-th list alone")
    parser.add_argument("--no-doc", action="store_true")
    args = parser.parse_args()
    pool = SETS[args.set - 1] if args.set else BUGS
    unknown = set(args.bugs) - {b.id for b in BUGS}
    if unknown:
        sys.exit(f"seeded: no bug {', '.join(sorted(unknown))}")
    chosen = [b for b in pool if not args.bugs or b.id in args.bugs]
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
                clean[bug.tests] = run_tests(tree, bug.tests, env, show=True)
                if clean[bug.tests] != 0:
                    sys.exit(f"seeded: the tests {' '.join(bug.tests)} fail without any bug (exit {clean[bug.tests]})")
            start = time.monotonic()
            path.write_text(original.replace(old, new))
            try:
                code = run_tests(tree, bug.tests, env)
            finally:
                path.write_text(original)
            # A run killed by a signal (a peer's native library aborting on the bug) fails CI as a failure does.
            if code not in (0, 1, 2) and code >= 0:
                sys.exit(f"seeded: {bug.id}: pytest exit {code} (not a pass or a failure)")
            results.append((bug, code != 0, time.monotonic() - start))
            verdict = "ESCAPED" if not code else "caught" if code > 0 else f"caught (the run died of signal {-code})"
            print(f"seeded: {bug.id}: {verdict} ({time.monotonic() - start:.0f} s)", flush=True)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    caught = sum(c for _, c, _ in results)
    print(f"seeded: {caught} of {len(results)} caught: {100 * caught / len(results):.0f}%")
    if not args.no_doc:
        write_doc(results)

if __name__ == "__main__":
    main()
