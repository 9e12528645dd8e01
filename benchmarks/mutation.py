"""Mutation testing of renderer/, module by module: mutmut 2, in place, in a scratch copy.

Takes module names (keys of MODULES, default all of them); for each one copies the work tree
(without .git and .venv) to a scratch folder, runs `mutmut run` there on that module alone with
only the test files that exercise it, and hands on the score: killed / (mutants - equivalent),
printed, and written as that module's row of the table in docs/testing.md (between the
`mutation:begin` / `mutation:end` markers). Survivors are printed as diffs and kept in
tests/results/mutation/MODULE.txt. Prints figures; asserts nothing; not part of CI (minutes a module).

Why mutmut 2 in place rather than mutmut 3: mutmut 3 copies the code to mutants/ and switches
mutants through trampolines in that copy, but much of the suite runs `python -m renderer` in a
subprocess, which imports the installed (editable) package, not the copy, so every mutant only a
subprocess test reaches would survive falsely. mutmut 2 edits the file itself; the scratch copy
is put first on PYTHONPATH, so both pytest and every `python -m renderer` it starts import the
mutated file, and the developer's own tree is never touched.

Run: .venv/bin/python benchmarks/mutation.py atomic edges     (needs the `mutation` extra)
     .venv/bin/python benchmarks/mutation.py cli --sample 60   (60 mutants drawn at random: an estimate)
"""

from __future__ import annotations

import argparse
import ast
import os
import shutil
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "testing.md"
BEGIN, END = "<!-- mutation:begin -->", "<!-- mutation:end -->"

# module -> (paths to mutate, the test files (and -k) that exercise them). Each run takes minutes.
MODULES = {
    "atomic": (["renderer/atomic.py"], ["tests/test_atomic.py"]),
    # Without its one CLI test (four subprocesses a mutant): `render --edges` is renderer/cli.py's part.
    "edges": (["renderer/edges.py"], ["tests/test_edges.py", "-k", "not diff_with_the_edge_mask"]),
    "files": (["renderer/files.py"], ["tests/test_files.py", "tests/test_robust.py", "-k",
                                      "test_files or size_limits or fifos"]),
    # Last, watch's own subprocess tests (tests/test_custom_shaders.py): the includes it follows after an error.
    "cli": (["renderer/cli.py"], ["tests/test_cli_contract.py", "tests/test_cli.py", "tests/test_cli_commands.py",
                                  "tests/test_outputs.py::test_cli_writes_each_output_file",
                                  "tests/test_custom_shaders.py::test_watch_recovers_when_the_fix_is_made_in_an_"
                                  "included_file",
                                  "tests/test_custom_shaders.py::test_watch_broken_from_its_first_render_follows_"
                                  "the_include_that_breaks_it"]),
    # The contract file first: with -x most mutants fail in its seconds, before the pytester/xdist runs.
    "pytest_plugin": (["renderer/pytest_plugin.py"], ["tests/test_pytest_plugin_contract.py",
                                                      "tests/test_pytest_plugin_runs.py",
                                                      "tests/test_pytest_plugin.py"]),
    "imagediff": (["renderer/imagediff"], ["tests/test_imagediff_contract.py", "tests/test_imagediff.py",
                                          "tests/test_imagediff_ci.py", "tests/test_imagediff_motion.py",
                                          "tests/test_cli_commands.py::test_the_interface_is_the_recorded_one"]),
    "scene": (["renderer/scene"], ["tests/test_scene_validation.py", "tests/test_scene_contract.py",
                                   "tests/test_builtin_meshes.py", "tests/test_scene_builder_contract.py",
                                   "tests/test_scene_preparation.py",
                                   "tests/test_transforms.py",
                                   "tests/test_mesh_welding.py", "tests/test_api.py", "tests/test_scene_messages.py",
                                   "tests/test_key_lines.py", "tests/test_prepared.py", "tests/test_visibility.py",
                                   "tests/test_scene_refusals.py", "tests/test_explain_record.py",
                                   # The host's mip chain (textures.py): test_mipmaps.py's unit tests, not its renders.
                                   "tests/test_mipmaps.py::test_an_odd_level_folds_its_last_texel_into_a_box_of_three",
                                   "tests/test_mipmaps.py::test_the_mean_rounds_half_up_and_srgb_averages_light",
                                   "tests/test_mipmaps.py::test_the_chain_halves_each_side_down_to_one_texel"]),
    "batching": (["renderer/batching"], ["tests/test_batch.py", "tests/test_batch_spec_contract.py",
                                         "tests/test_cli_commands.py::test_the_interface_is_the_recorded_one"]),
}

# Mutants with no observable change, by module: (text of the mutated line after the change, reason), or
# ((that text, a line the mutant's diff must also hold), reason) for a line that occurs in several places.
# A mutant is counted equivalent only when its mutated line matches one of these exactly.
EQUIVALENT: dict[str, list[tuple[str | tuple[str, str], str]]] = {
    "atomic": [('parent = dest.parent if str(dest.parent) else Path("XX.XX")',
                "a Path's parent is never the empty string (Path('x').parent is '.'): the else branch is dead")],
    "files": [
        ("while chunk := fh.read(2 << 20):", "the size of each read does not change the digest of the whole file"),
        ('parent = path.parent if str(path.parent) else Path("XX.XX")',
         "a Path's parent is never the empty string (Path('x').parent is '.'): the else branch is dead"),
        ("exists = None",
         "None and False are both false: `if not exists: continue` takes either the same way"),
        ("data = fh.read(cap + 2)",
         "any read that returns more than `cap` bytes shows the file grew past the cap: cap + 1 or cap + 2 alike"),
    ],
    "cli": [
        *((f"for changes in watchfiles.watch(*directories, {timing}",
           "the watcher's debounce, step and timeout in ms: how soon a change is seen, not whether (every change "
           "is also seen by the files' signatures)")
          for timing in ("debounce=101, step=20, rust_timeout=250,", "debounce=100, step=21, rust_timeout=250,",
                         "debounce=100, step=20, rust_timeout=251,")),
        ('return parse_seconds(text, "XX--timeoutXX")',
         "the name only words the InputError, which _seconds replaces by argparse's own message; it is not the "
         "environment variable's either way, so the error's file is the command line's"),
        ("if path % 1 == path % 3:",
         "a %-conversion of an int either shows the number (1, 2 and 3 all differ) or drops it (%.0s: all equal)"),
    ],
    "pytest_plugin": [
        ('claim = claims / hashlib.sha256(target.encode("utf-8")).hexdigest()[:33]',
         "a claim's file name is private to the run (.run/claims/ goes at its end): 33 hex digits of the path's "
         "digest tell the paths apart as 32 do"),
        ('self._current: _Place | None = ""  # the check in progress, for its error record',
         "check() reads _current only after _check has set it (its first statement sets it to None): the value "
         "given in __init__ is never read"),
        ('records.sort(key=lambda r: (r.get("status") not in ("failed", "missing", "error"), r.get("nodeid", "XXXX"),',
         "every record has its nodeid (_record writes it): the default is never used"),
        ("self._state.names[target] = None",
         "the process's map of claimed names only spares re-reading the claim file, which holds the same nodeid: "
         "with no owner in the map the claim file is read and a clash or a rerun told apart by it, with the same "
         "message"),
        ('if r.get("pixel_sha256") or r.get("status") != "error"}',
         "only an error is recorded before the check's image is hashed (_check sets _pixel_hash before any other "
         "status can be recorded): a record that is not an error always has its pixel_sha256"),
    ],
    "imagediff": [
        ("rows = max(1, (1 << 21) // width)",
         "the heatmap's band height: each band is drawn from its own rows alone, so the map is the same for any"),
        ('return Image(data=self.frames[index - 1], depth=self.depth, source=f"{self.source} frame {index - 1}",',
         "a frame's own source label is never shown: reports name the two files and the frame by its number"),
        ("NONFINITE_RGB = (255, 255, 256)",
         "the heatmap is drawn in float32 and clipped to 0..255 before it is stored, and CSS clamps rgb() "
         "components to 0..255: the NaN/inf pixels and the legend's swatch are white either way"),
        ("dtype = np.uint8 if a.maxval < 255 else np.uint16",
         "two 8-bit images then work in uint16, which holds every 8-bit value: differences, sums and maps are the "
         "same numbers, and a cut capped at 65535 instead of 255 judges the same, no 8-bit difference being "
         "over 255 (300 random 8-bit pairs under random options: identical exit codes, lines, JSON, heatmaps)"),
        ("rows = max(1, (2 << 20) // width)",
         "the heatmap's band height: each band is drawn from its own rows alone, so the map is the same for any"),
        ("for x, y in zip(pa, pb, strict=False):",
         "both images' planes come from bands.planes with one common layout: always as many, so strict never "
         "raises"),
        ('band_fn, cost = (_range_band, 9) if mode == "range" else (_offset_band, (2 * n + 1) ** 2 // 4 + 1)',
         "the cost only sets how many rows a band has; each band is worked out with its window's halo, so the "
         "map is the same for any band height"),
        ('band_fn, cost = (_range_band, 8) if mode == "range" else (_offset_band, (2 * n + 2) ** 2 // 4 + 1)',
         "the cost only sets how many rows a band has; each band is worked out with its window's halo, so the "
         "map is the same for any band height"),
        ("s0, s1 = width, 1",
         "every tile is at least 32 wide, so a tile that meets the band ends past 1 (max(1, tx + size) is tx + "
         "size), and with none s0 = width >= 1 is not below 1 either: the same span or None"),
        ('if not getattr(args, "quiet", True):',
         "args always come from diff's own parser, which sets quiet (-q, default False): the default is never "
         "used"),
        ("e0, e1 = max(0, y0 - 1), min(height, y1 + 2)",
         "a second halo row below the band is dropped with the first: every kept row's neighbour range (_ring) and "
         "slope (_slope2) reach one row away, and `bottom` then differs only for a band ending two rows before the "
         "image's end, whose one-sided last row is that dropped halo row (900 random planes, bands of 1..200 "
         "samples: the same allowances)"),
        ("pool.shutdown(wait=False, cancel_futures=True)",
         "every future of the pool has been awaited when _judge returns (net.result(), the shifted map's bands), "
         "so waiting only joins idle threads; after an exception inside _judge (Ctrl-C) an unfinished net change "
         "is joined at the interpreter's exit instead: the same results and exit"),
        ("self.row_at = np.full(height + 1, -2, np.int64)",
         "row_at maps the wanted rows (the tiles' starts and ends, moved) to the table's rows; the filler of the "
         "others is never looked up (were it, -1 would index the last row and be as wrong)"),
        ("@dataclass(frozen=False)",
         "imagediff's four frozen dataclasses (Common, the ignore rectangle, MaxBad, DiffOptions) are made and "
         "then only read: nothing in the project assigns to their fields, hashes one or keeps one in a set or "
         "as a key"),
        ('count: int | None = ""',
         "count is read only as `count or 0` (allowed, str), where '' and None both give 0; no code compares "
         "MaxBad objects"),
        ("d = np.where(d >= slack, d - slack, 0.0)",
         "d is infinite only where v is an infinity the window lacks (set to inf just after, whatever the slack "
         "gives) or where the window is all infinities (its curvature allowance is 0); elsewhere d == slack is "
         "finite and d - slack is 0 either way"),
    ],
    "scene": [
        ("v = np.where(linear < 0.0031308, linear * 12.92, 1.055 * np.maximum(linear, 0.0) ** (1 / 2.4) - 0.055)",
         "the two branches differ only at linear == 0.0031308 exactly, where the line gives 10.81473 and the curve "
         "10.81473 of the byte's half-up rounding (v * 255 + 0.5): byte 10 either way"),
        ("top: float = None",
         "as for bottom: every orthographic Camera is made by the loader with all four bounds; no other "
         "projection reads them"),
        ("target: tuple[float, float, float] = (1.0, 0.0, -1.0)",
         "the default target is read only as the stand-in of a camera given as view_from_world, whose view is its "
         "matrix and whose position is the matrix's inverse; an orbit of it is refused and an update must give "
         "both eye and target"),
        ('texcoords: np.ndarray | None = ""  # (N, 2) float32, only for objects that sample a texture',
         "both DrawGeometry constructors (geometry.py) pass texcoords: the default is never used"),
        ('mesh = ctx.shared_mesh(("XXfileXX", value), lambda: meshes.load_mesh_file_cached(ctx.base_dir / value))',
         "the key's first item only tells a file's entry from a built-in's, whose first item is a built-in's "
         "name and second a tuple: neither 'file' nor 'XXfileXX' is one"),
        ("row = [i] + [1] * len(b)",
         "every cell of the row after the first is assigned (row[j] = min(...)) before anything reads it"),
        ("bottom: float = +1.0",
         "every orthographic Camera is made by the loader, which passes left, right, bottom and top (all four are "
         "required there); the perspective and screen projections never read them, and updates replace a "
         "camera keeping its bounds"),
        ("if 1e-150 < length < 2e+150:  # |v|^2 is exact enough here: the plain quotient, as it always was",
         "for 1e150 <= |v| < 2e150 |v|^2 stays below 4e300 (no overflow): both branches give v / |v|, which of the "
         "two computes it there is not a contract"),
        ('if array.dtype.kind not in "XXbiufXX":',
         "'X' is no numpy dtype kind: the same kinds pass"),
        ('return text if any(c not in text for c in ".en") else text + ".0"',
         "the repr of a finite float never holds all of '.', 'e' and 'n': the text is returned as before (the "
         "'.0' branch is dead either way)"),
        ("outputs: tuple[str, ...] = None  # the render outputs the pipelines write beside the color "
         "(ProgramKey.outputs)",
         "every FrameKey is made by variant.frame_key, which passes outputs: the default is never used"),
        ('_TABLE_ORDER = ("output", "camera", "render", "XXlimitsXX", "shaders", "lights", "materials", "objects")',
         "SceneBuilder has no call that writes a [limits] table, so that name's place in the order is never looked up"),
        ("""raise TextureFileError(f"texture {path} is {image.format or 'XXnot an imageXX'}, not a PNG")""",
         "PIL sets the format of every file Image.open opens (one it cannot identify raises instead): the fallback "
         "never shows"),
        ('return text if any(c in text for c in ".en") else text + "XX.0XX"',
         "the repr of a finite float always has a '.' or an exponent: the branch that appends '.0' is dead"),
        ("2: lambda: np.concatenate([grey, grey, grey, bytes8[..., 1:3]], axis=2),",
         "a grey+alpha texture has two channels: [..., 1:3] is [..., 1:2], its alpha"),
        ('cull: str = None  # the rasterizer\'s cull mode: [render] cull, "auto" resolved (visibility.py)',
         "every PipelineKey is made by variant.pipeline_key, which passes cull"),
        ("array = None",
         "for a numpy array the fallback branch computes the same np.asarray(value), which cannot raise on an "
         "array: the texels are the same"),
        ('depth[i] = float(view[2] * view[3]) if scene.camera.projection == "screen" else -float(view[2] / view[3])',
         "the screen projection has no camera and no object transforms: both matrices are the identity, so "
         "view[3] is exactly 1.0 and view[2] * 1.0 == view[2] / 1.0"),
    ],
    "batching": [
        ("include_dirs: tuple = None  # as render -I: absolute client paths",
         "every Job is made by spec._expand, which passes include_dirs: the default is never used"),
        ('outputs: tuple[str, ...] = None  # beyond the color PNG (renderer/outputs.py): "depth", "normal", '
         '"object_id"',
         "every Job is made by spec._expand, which passes outputs: the default is never used"),
        ('batch.finish(job, {"status": "error", "error": bundle.error, "XXworkerXX": None, "seconds": 0.0})',
         "finish reads the result's worker with result.get(\"worker\"), None when the key is absent as when it "
         "is None; only a compared result's worker is indexed, and a job refused before running has none"),
        ("origins: dict = None  # override key path -> (SPEC file, line) that set it",
         "every Job is made by spec._expand, which passes origins: the default is never used"),
        ('future = client.submit(run_job, task, files, key=f"XX{topic}-{job.index}XX", pure=False)',
         "a task's key is private to the batch: unique either way (the topic is the batch's, the index the job's), "
         "and read back only through future.key, the map's own"),
        (("break", "text = self.store[digest].decode(\"utf-8\", errors=\"replace\")"),
         "in the include walk only the user's shader itself can lack a stored text (every include is pushed only "
         "once _add has stored it), and it is then the one pending entry: break and continue both end the walk"),
    ],
    "edges": [
        ("t = np.clip(np.where(length2 > 0, (px * d[seg, 0] + py * d[seg, 1]) / length2, 1.0), 0, 1)",
         "the fallback is for a segment of no length, whose d is 0: t * d is 0 whatever t is"),
        ("last = np.clip(np.floor(hi - 0.5), -2, width - 1).astype(np.int64)",
         "first is >= 0, so a last of -1 or -2 both give no column"),
        ("last = np.clip(np.floor(hi - 0.5), -1, width + 1).astype(np.int64)",
         "the pieces are clipped to the frame (x <= width), so floor(hi - 0.5) <= width - 1 already"),
        ("count = np.maximum(last + first + 1, 0)",
         "it only adds columns past `last`, beyond the segment's reach: the exact distance check drops them"),
        ("count = np.maximum(last - first + 1, 1)",
         "the one column it adds to a segment with none lies outside [lo, hi]: the distance check drops it"),
        ("last = np.clip(np.floor(hi - 0.5), +1, width - 1).astype(np.int64)",
         "it only adds columns to a segment left of column 1; each added center is then measured exactly to the "
         "segment and dropped, being over a pixel away"),
        ("b = np.roll(window[..., :2], +1, axis=1).reshape(-1, 2)",
         "a triangle's three edges are the same segments walked from their other ends: the same distances"),
        ("a = window[..., :2].reshape(-2, 2)", "numpy reads any negative size as the one size it works out"),
        ("z < stored[ys, xs] + margin)",
         "< and <= differ only at an exact float64 tie of a plane's depth with a float32 depth plus 1e-5, "
         "which the margin (there for the plane's rounding) makes unreachable for geometry"),
        ("visible = (z > stored[ys, xs] - margin) if scene.render.reversed_z else (",
         "reversed Z's side of the same tie: > and >= differ only at z == stored - 1e-5 exactly"),
    ],
}


def copy_tree(dest: Path) -> None:
    ignore = shutil.ignore_patterns(".git", ".venv", "__pycache__", "results", ".mutmut-cache", "*.egg-info",
                                    ".pytest_cache", ".ruff_cache", ".cache", ".drivers", "out")
    shutil.copytree(ROOT, dest, ignore=ignore, symlinks=True)
    drivers = ROOT / ".drivers"
    if drivers.exists():
        (dest / ".drivers").symlink_to(drivers.resolve())


def mutants(scratch: Path) -> list[tuple[int, str, str, int]]:
    """(id, status, file, line number) of every mutant mutmut recorded."""
    db = sqlite3.connect(scratch / ".mutmut-cache")
    rows = db.execute("SELECT Mutant.id, Mutant.status, SourceFile.filename, Line.line_number FROM Mutant"
                      " JOIN Line ON Mutant.line = Line.id JOIN SourceFile ON Line.sourcefile = SourceFile.id"
                      " ORDER BY Mutant.id").fetchall()
    db.close()
    return rows


def annotation_only(diff: str) -> bool:
    """Whether the mutant changes nothing but an annotation: the removed and the added line, each parsed as a
    statement, are annotated assignments with the same target and value. With `from __future__ import
    annotations` (every module of renderer/) an annotation is a string that nothing evaluates."""
    removed = [line[1:].strip() for line in diff.splitlines() if line.startswith("-") and not line.startswith("---")]
    added = [line[1:].strip() for line in diff.splitlines() if line.startswith("+") and not line.startswith("+++")]
    files = [line[4:].strip() for line in diff.splitlines() if line.startswith("--- ")]
    if len(removed) != 1 or len(added) != 1 or not files or not (ROOT / files[-1]).is_file():
        return False
    if "from __future__ import annotations" not in (ROOT / files[-1]).read_text():
        return False  # annotations are evaluated there: a changed one can break the import
    try:
        before, after = (ast.parse(text.split("  #")[0]).body for text in (removed[0], added[0]))
    except SyntaxError:
        return False
    if not (len(before) == len(after) == 1 and all(isinstance(s, ast.AnnAssign) for s in before + after)):
        return False
    (b,), (a,) = before, after
    return (ast.dump(b.target) == ast.dump(a.target) and ast.dump(b.value or ast.Constant(None)) ==
            ast.dump(a.value or ast.Constant(None)) and ast.dump(b.annotation) != ast.dump(a.annotation))


def _equivalence(name: str, diff: str) -> str | None:
    """Why the mutant is equivalent (listed in EQUIVALENT by its line, or an annotation only), else None."""
    if annotation_only(diff):
        return "only an annotation changes: a string nothing evaluates (from __future__ import annotations)"
    changed = mutated_line(diff)
    for entry, why in EQUIVALENT.get(name, []):
        text, context = (entry, None) if isinstance(entry, str) else entry
        if text == changed and (context is None or context in diff):
            return why
    return None


def mutated_line(diff: str) -> str:
    added = [line[1:].strip() for line in diff.splitlines() if line.startswith("+") and not line.startswith("+++")]
    return added[0] if added else ""


def _scratch(name: str):
    """(python, scratch folder, its copy of the tree, the environment that imports that copy first)."""
    python = str(ROOT / ".venv" / "bin" / "python")
    scratch = Path(tempfile.mkdtemp(prefix=f"renderer-mutation-{name}-"))
    tree = scratch / "tree"
    copy_tree(tree)
    env = dict(os.environ, PYTHONPATH=str(tree), PYTHONDONTWRITEBYTECODE="1")
    env.pop("RENDERER_VALIDATION", None)
    return python, scratch, tree, env


def run_module(name: str, keep: bool) -> dict:
    paths, tests = MODULES[name]
    python, scratch, tree, env = _scratch(name)
    runner = " ".join([python, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-p", "no:xdist",
                       *(f"'{t}'" if " " in t else t for t in tests)])
    start = time.monotonic()
    cmd = [python, "-m", "mutmut", "run", "--paths-to-mutate", ",".join(paths), "--runner", runner,
           "--tests-dir", "tests/", "--no-progress", "--simple-output"]
    proc = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True)
    seconds = time.monotonic() - start
    rows = mutants(tree) if (tree / ".mutmut-cache").exists() else []
    if not rows:
        sys.exit(f"mutation: mutmut recorded no mutants for {name} (exit {proc.returncode}):\n"
                 f"{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    survivors, equivalent = [], []
    killed = 0
    for mutant_id, status, filename, line_number in rows:
        # Failed tests are a kill however long they took (mutmut says "suspicious" when slower than usual); a
        # mutant that makes the tests run past mutmut's limit (a loop that never ends) fails the suite too.
        if status in ("ok_killed", "ok_suspicious", "bad_timeout"):
            killed += 1
            continue
        diff = subprocess.run([python, "-m", "mutmut", "show", str(mutant_id)], cwd=tree, env=env,
                              capture_output=True, text=True).stdout
        reason = _equivalence(name, diff)
        entry = (mutant_id, status, filename, line_number + 1, diff.strip(), reason)
        (equivalent if reason and status == "bad_survived" else survivors).append(entry)
    total = len(rows)
    score = killed / max(1, total - len(equivalent))
    result = {"module": name, "paths": paths, "tests": tests, "total": total, "killed": killed,
              "equivalent": equivalent, "survivors": survivors, "score": score, "seconds": seconds}
    out = ROOT / "tests" / "results" / "mutation"
    out.mkdir(parents=True, exist_ok=True)
    with open(out / f"{name}.txt", "w") as fh:
        for mutant_id, status, filename, line, diff, reason in survivors + equivalent:
            fh.write(f"# {mutant_id} {status} {filename}:{line}{' (equivalent: ' + reason + ')' if reason else ''}\n"
                     f"{diff}\n\n")
    if keep:
        print(f"mutation: scratch copy kept at {tree}")
    else:
        shutil.rmtree(scratch, ignore_errors=True)
    return result


def run_sample(name: str, count: int, seed: int, only: set[int] | None = None) -> dict:
    """`count` of the module's mutants drawn at random (mutmut's own operators, applied with its API), each run
    against the module's tests like `mutmut run` does: an estimate for a module too big to run whole here.
    `only`: run just these members of the draw (by their number in it, from 1), e.g. a previous run's survivors
    after tests were added (a mutant the tests killed stays killed when tests are only added)."""
    import difflib
    import random

    from mutmut import Context, list_mutations, mutate

    paths, tests = MODULES[name]
    python, scratch, tree, env = _scratch(name)
    command = [python, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-p", "no:xdist", *tests]
    files = sorted(str(p.relative_to(tree)) for path in paths for p in
                   ([tree / path] if path.endswith(".py") else sorted((tree / path).glob("*.py"))))
    everyone = [(f, mid) for f in files
                for mid in list_mutations(Context(source=(tree / f).read_text(), filename=f, dict_synonyms=[]))]
    chosen = random.Random(seed).sample(everyone, min(count, len(everyone)))
    start = time.monotonic()
    baseline = subprocess.run(command, cwd=tree, env=env, capture_output=True, text=True)
    if baseline.returncode != 0:
        sys.exit(f"mutation: the tests of {name} fail unmutated:\n{baseline.stdout[-3000:]}")
    limit = max(60.0, 10 * (time.monotonic() - start))
    killed, survivors, equivalent = 0, [], []
    for number, (filename, mutation_id) in enumerate(chosen, 1):
        if only is not None and number not in only:
            continue
        path = tree / filename
        original = path.read_text()
        mutated, _ = mutate(Context(source=original, mutation_id=mutation_id, filename=filename, dict_synonyms=[]))
        path.write_text(mutated)
        try:
            code = subprocess.run(command, cwd=tree, env=env, capture_output=True, timeout=limit).returncode
        except subprocess.TimeoutExpired:
            code = "timeout"
        finally:
            path.write_text(original)
        diff = "".join(difflib.unified_diff(original.splitlines(True), mutated.splitlines(True), filename, filename))
        if code != 0:
            killed += 1
        else:
            reason = _equivalence(name, diff)
            entry = (number, "bad_survived", filename, mutation_id.line_number + 1, diff.strip(), reason)
            (equivalent if reason else survivors).append(entry)
        print(f"mutation: {name}: {number}/{len(chosen)} {'killed' if code != 0 else 'SURVIVED'}", flush=True)
    shutil.rmtree(scratch, ignore_errors=True)
    ran = len(chosen) if only is None else len(only & set(range(1, len(chosen) + 1)))
    judged = ran - len(equivalent)
    return {"module": name, "paths": paths, "tests": tests, "total": ran, "killed": killed,
            "equivalent": equivalent, "survivors": survivors, "score": killed / max(1, judged),
            "seconds": time.monotonic() - start, "sample": (len(chosen), len(everyone), seed)}


def wilson(k: int, n: int) -> tuple[float, float]:
    """The 95% Wilson interval of a rate k/n."""
    if n == 0:
        return 0.0, 1.0
    z, p = 1.96, k / n
    centre, half = p + z * z / (2 * n), z * ((p * (1 - p) + z * z / (4 * n)) / n) ** 0.5
    return (centre - half) / (1 + z * z / n), (centre + half) / (1 + z * z / n)


def write_row(result: dict) -> None:
    text = DOC.read_text()
    if BEGIN not in text:
        sys.exit(f"mutation: {DOC} has no {BEGIN} marker")
    head, rest = text.split(BEGIN, 1)
    table, tail = rest.split(END, 1)
    rows = {}
    for line in table.strip().splitlines()[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        rows[cells[0].strip("`")] = line
    name = result["module"]
    tests = " ".join(t for t in result["tests"] if t.startswith("tests/"))
    score = f"{100 * result['score']:.1f}%"
    if "sample" in result:
        drawn, everyone, seed = result["sample"]
        low, high = wilson(result["killed"], drawn - len(result["equivalent"]))
        score += f" (a sample of {drawn} of {everyone} mutants, seed {seed}; 95%: {100 * low:.0f}-{100 * high:.0f}%)"
    rows[name] = (f"| `{name}` | {result['killed']} / {result['total'] - len(result['equivalent'])} "
                  f"| {len(result['equivalent'])} | {len(result['survivors'])} | {score} "
                  f"| {result['seconds'] / 60:.0f} min | {tests} |")
    order = [m for m in MODULES if m in rows]
    lines = ["| module | killed / mutants | equivalent | survived | score | time | tests run |",
             "|---|---|---|---|---|---|---|", *(rows[m] for m in order)]
    DOC.write_text(head + BEGIN + "\n" + "\n".join(lines) + "\n" + END + tail)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("modules", nargs="*", help=f"of {', '.join(MODULES)}; default: all, one after the other")
    parser.add_argument("--keep", action="store_true", help="keep the scratch copy (to rerun `mutmut show` there)")
    parser.add_argument("--no-doc", action="store_true", help="print the figures only")
    parser.add_argument("--sample", type=int, metavar="N",
                        help="run N mutants drawn at random instead of all of them (an estimate, with its interval)")
    parser.add_argument("--seed", type=int, help="the draw's seed (default: a fresh one, printed)")
    parser.add_argument("--only", metavar="N,M,...", type=lambda text: {int(n) for n in text.split(",")},
                        help="with --sample and --seed: run only these members of the draw (numbered from 1, as "
                             "printed), e.g. the survivors of a run before tests were added; prints, writes no row")
    args = parser.parse_args()
    unknown = [m for m in args.modules if m not in MODULES]
    if unknown:
        parser.error(f"unknown module {unknown[0]!r}: choose from {', '.join(MODULES)}")
    if args.only is not None and (args.sample is None or args.seed is None):
        parser.error("--only needs --sample and --seed (the draw it picks from)")
    seed = args.seed if args.seed is not None else int.from_bytes(os.urandom(4), "big")
    for name in args.modules or list(MODULES):
        result = run_sample(name, args.sample, seed, args.only) if args.sample else run_module(name, args.keep)
        for mutant_id, status, filename, line, diff, _reason in result["survivors"]:
            print(f"--- {name}: mutant {mutant_id} {status} at {filename}:{line}\n{diff}\n")
        print(f"mutation: {name}: {result['killed']} killed of {result['total']} mutants, "
              f"{len(result['equivalent'])} equivalent, {len(result['survivors'])} not killed: "
              f"score {100 * result['score']:.1f}% in {result['seconds']:.0f} s")
        if not args.no_doc and args.only is None:
            write_row(result)


if __name__ == "__main__":
    main()
