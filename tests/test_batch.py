"""renderer batch: SPEC validation, jobs on a LocalCluster and on a real `dask scheduler` + `dask worker`
cluster, every image against a sequential render, error lines against `renderer render`'s, a worker
killed mid-batch, --resume, --compare, and the shipped inputs sufficing without the user's files."""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from runseed import fresh_seeds

from renderer.cli import main

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

VALIDATION = os.environ.get("RENDERER_VALIDATION", "1") != "0"
BIN = Path(sys.executable).parent

SPHERE = """
[output]
width = 32
height = 24
[camera]
projection = "perspective"
eye = [0, 0, 4]
target = [0, 0, 0]
fov_y = 40
near = 0.5
far = 10
[[lights]]
type = "directional"
direction = [-0.3, -0.5, -1.0]
[[materials]]
name = "m"
diffuse = [0.8, 0.4, 0.2]
specular = [0.5, 0.5, 0.5]
shininess = 16
[[objects]]
mesh = "sphere"
subdivisions = 12
material = "m"
"""

# A mesh file, a custom fragment shader that includes a file from an include directory, a define, a twin.
CUSTOM = """
[output]
width = 24
height = 24
[camera]
projection = "perspective"
eye = [0.5, 0.8, 3]
target = [0, 0, 0]
fov_y = 45
near = 0.5
far = 10
[shaders]
include = ["lib"]
defines = { TINT = 0.75 }
[[objects]]
mesh = "meshes/tetra.obj"
fragment = "shaders/tint.frag"
twin = "shaders/tint_twin.py"
"""

TETRA = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"


def make_project(root: Path) -> Path:
    (root / "scenes" / "meshes").mkdir(parents=True)
    (root / "scenes" / "shaders").mkdir()
    (root / "scenes" / "lib").mkdir()
    (root / "scenes" / "sphere.toml").write_text(SPHERE)
    (root / "scenes" / "custom.toml").write_text(CUSTOM)
    (root / "scenes" / "meshes" / "tetra.obj").write_text(TETRA)
    (root / "scenes" / "shaders" / "tint.frag").write_text(
        '#include "tint.glsl"\nvoid main() { out_color = vec4(tint(normalize(world_normal) * 0.5 + 0.5), 1.0); }\n')
    (root / "scenes" / "shaders" / "broken.frag").write_text(
        '#include "broken.glsl"\nvoid main() { out_color = vec4(broken(), 1.0); }\n')
    (root / "scenes" / "shaders" / "tint_twin.py").write_text("def fragment(u, varyings, *, key, defines):\n"
                                                              "    raise NotImplementedError\n")
    (root / "scenes" / "lib" / "tint.glsl").write_text("vec3 tint(vec3 c) { return c * TINT; }\n")
    (root / "scenes" / "lib" / "broken.glsl").write_text("vec3 broken() {\n    return vec3(1.0)\n}\n")
    return root


SPEC = """
[[jobs]]
scene = "scenes/sphere.toml"
sweep = { "materials.0.shininess" = [4.0, 64.0], "camera.fov_y" = [30.0, 50.0] }

[[jobs]]
scene = "scenes/custom.toml"
frames = 3
orbit = 120.0

[[jobs]]
scene = "scenes/sphere.toml"
name = "float16"
set = { "output.format" = "rgba16f", "output.samples" = 4 }

[[jobs]]
scene = "scenes/sphere.toml"
name = "bad_override"
set = { "materials.0.shininess" = -1.0 }

[[jobs]]
scene = "scenes/custom.toml"
name = "compile_error"
set = { "objects.0.fragment" = "shaders/broken.frag" }

[[jobs]]
scene = "scenes/custom.toml"
name = "missing_mesh"
set = { "objects.0.mesh" = "meshes/nowhere.obj", "output.width" = 16 }

[[jobs]]
scene = "scenes/nowhere.toml"

[[jobs]]
scene = "scenes/custom.toml"
name = "defined"
width = 20
defines = { TINT = 0.5 }
include = ["scenes/lib"]
"""


def spec_line(name: str, key: str = "set") -> int:
    """The line of SPEC that sets `key` in the job named `name`."""
    lines = SPEC.split("\n")
    start = lines.index(f'name = "{name}"')
    return next(i for i in range(start, len(lines)) if lines[i].startswith(f"{key} =")) + 1


def cli(args, capsys) -> tuple[int, str, str]:
    code = main([str(a) for a in args])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def flags(record: dict) -> list[str]:
    """The `renderer render` options of a batch.json record."""
    out = []
    for key, value in record["set"].items():
        out += ["--set", f"{key}={json.dumps(value)}"]
    for name, value in record.get("defines", {}).items():
        out += ["-D", f"{name}={value}"]
    for directory in record.get("include", []):
        out += ["-I", directory]
    return out


def sequential_image(record: dict, frames: int | None = None, orbit: float = 0.0) -> np.ndarray:
    """The record's image as `renderer render` makes it, one after the other, in this process."""
    from renderer.api import Session
    from renderer.scene import load_scene

    scene = load_scene(record["scene"], record["set"])
    if frames:
        scene = scene.at_frame(record["frame"], frames, orbit, 30.0)
    with Session("vulkan", VALIDATION) as session:
        image, details = session.render_details(scene)
    assert details["validation_messages"] == []
    return image


def read_png(path: Path) -> np.ndarray:
    return np.asarray(Image.open(path))


def check_records(out: Path, records: list[dict]):
    """Each record's fields as batch.md's table has them: the PNG's sha256, the error line, the job's seconds on
    its worker (a job refused before it ran spent none), its attempts, the inputs' digest."""
    for record in records:
        assert record["status"] in ("ok", "error"), record
        assert isinstance(record["seconds"], float) and record["seconds"] >= 0, record
        # lost_workers: "the workers that started the job and died before finishing it" - never the one that
        # finished it.
        assert record["attempts"] >= 1 and isinstance(record["lost_workers"], list), record
        assert record.get("worker") not in record["lost_workers"], record
        # A job whose scene could not be read has no inputs to digest.
        assert re.fullmatch(r"[0-9a-f]{64}" if record["status"] == "ok" else r"([0-9a-f]{64})?",
                            record["inputs_sha256"]), record
        if record["status"] == "ok":
            data = (out / record["output"]).read_bytes()
            assert hashlib.sha256(data).hexdigest() == record["sha256"]
            assert record["error"] is None and record["worker"] and record["seconds"] > 0
        else:
            assert record["error"].startswith("error: ") and record["output"] is None and record["sha256"] is None


# ------------------------------------------------------------------ the SPEC


@pytest.mark.parametrize("text, where", [
    ("[[jobs]]\nscene = 'a.toml'\nsweep = { 'camera.fov_y' = [] }\n", "spec.toml:3: jobs[0].sweep:"),
    ("[[jobs]]\nscene = 'a.toml'\nframs = 3\n", "spec.toml:3: jobs[0].frams: unknown key (did you mean 'frames'?)"),
    ("[[jobs]]\nscene = 'a.toml'\norbit = 90.0\n", "spec.toml:3: jobs[0].orbit: applies to a turntable"),
    ("[[jobs]]\nscene = 'a.toml'\nframes = 0\n", "spec.toml:3: jobs[0].frames: must be >= 1, got 0"),
    ("[[jobs]]\nname = 'x'\n", "spec.toml:1: jobs[0].scene: required key is missing"),
    ("[[jobs]]\nscene = 'a.toml'\nname = 'x'\n[[jobs]]\nscene = 'b.toml'\nname = 'x'\n",
     "spec.toml:6: jobs[1].name: job 'x' would overwrite the output of jobs[0]"),
    ("[[jobs]]\nscene = 'a.toml'\nset = { 'a.b' = 1 }\nsweep = { 'a.b' = [1, 2] }\n",
     "is both in `set` and in `sweep`"),
    ("jobs = 3\n", "spec.toml:1: jobs: must be an array of tables"),
    ("[[jobs]]\nscene = = 'a.toml'\n", "spec.toml:2: malformed TOML"),
    ("[job]\nscene = 'a.toml'\n", "spec.toml:1: job: unknown key (did you mean 'jobs'?)"),
    ("[[jobs]]\nscene = 'a.toml'\nwidth = 0\n", "spec.toml:3: jobs[0].width: must be >= 1, got 0"),
    ("[[jobs]]\nscene = 'a.toml'\nsamples = 2\n", "spec.toml:3: jobs[0].samples: 2 is not one of 1, 4"),
    ("[[jobs]]\nscene = 'a.toml'\nwidth = 8\nset = { 'output.width' = 9 }\n",
     "spec.toml:3: jobs[0].width: the job sets output.width in `set` too"),
    ("[[jobs]]\nscene = 'a.toml'\ninclude = ['nowhere']\n", "spec.toml:3: jobs[0].include[0]: not a directory"),
    ("[[jobs]]\nscene = 'a.toml'\ndefines = { 'GL_X' = 1 }\n", "spec.toml:3: jobs[0].defines.GL_X: 'GL_X' is not"),
    ("[[jobs]]\nscene = 'a.toml'\ndefines = 3\n", "spec.toml:3: jobs[0].defines: must be a table"),
])
def test_invalid_spec_is_one_line_exit_2_and_nothing_written(tmp_path, monkeypatch, capsys, text, where):
    monkeypatch.chdir(tmp_path)
    Path("spec.toml").write_text(text)
    code, out, err = cli(["batch", "spec.toml", "-o", "out"], capsys)
    assert code == 2 and err.count("\n") == 1 and err.startswith("error: ") and where in err, err
    assert not Path("out").exists()


@pytest.mark.parametrize("extra, message", [
    (["--workers", "0"], "error: command line: --workers 0: must be at least 1"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "error: command line: --workers sizes the local"),
    (["--resume"], "error: out/batch.json: cannot resume from it:"),
    (["--driver", "nosuch"], "error: command line: --driver: 'nosuch' is neither a driver name"),
])
def test_bad_command_line_is_one_line_exit_2(tmp_path, monkeypatch, capsys, extra, message):
    monkeypatch.chdir(tmp_path)
    Path("spec.toml").write_text("[[jobs]]\nscene = 'a.toml'\n")
    Path("out").mkdir()
    Path("out/batch.json").write_text("{not json")
    code, out, err = cli(["batch", "spec.toml", "-o", "out", *extra], capsys)
    assert code == 2 and err.count("\n") == 1 and err.startswith(message), err
    assert sorted(p.name for p in Path("out").iterdir()) == ["batch.json"]
    assert Path("out/batch.json").read_text() == "{not json"


def test_expansion_names_and_merged_overrides(tmp_path):
    from renderer.batching.spec import load_spec

    spec = tmp_path / "sub" / "spec.toml"
    spec.parent.mkdir()
    spec.write_text('[[jobs]]\nscene = "scenes/t.toml"\nset = { output.width = 8 }\n'
                    'sweep = { "a.b" = [1, 2, 3], "c" = ["x", "y"] }\nframes = 2\n')
    jobs = load_spec(spec)
    assert len(jobs) == 12 and len({j.id for j in jobs}) == 12
    assert jobs[0].id == "t_b-1_c-x_0000" and jobs[-1].id == "t_b-3_c-y_0001"
    assert jobs[7].overrides == {"output.width": 8, "a.b": 2, "c": "y"} and jobs[7].frame == 1
    assert jobs[7].id == "t_b-2_c-y_0001"
    assert jobs[0].shown == str(tmp_path / "sub" / "scenes" / "t.toml") and jobs[0].scene == "scenes/t.toml"
    # Each override remembers its SPEC line: a job's error names it, not the command line.
    assert jobs[0].origins == {"output.width": (str(spec), 3), "a.b": (str(spec), 4), "c": (str(spec), 4)}


@pytest.mark.parametrize("sweep, ids", [
    ('{ "materials.0.shininess" = [8.0, 32.5] }', ["teapot_shininess-8", "teapot_shininess-32.5"]),
    ('{ "camera.eye.2" = [-1, 2] }', ["teapot_eye2--1", "teapot_eye2-2"]),
    ('{ "objects.0.shading" = ["flat", "a/b"], "render.depth_test" = [true] }',
     ["teapot_shading-flat_depth_test-true", "teapot_shading-a_b_depth_test-true"]),
    ('{ "shaders.defines.STEPS" = [4, 4.0] }', ["teapot_0", "teapot_1"]),  # alike in a name: numbered
])
def test_sweep_outputs_are_named_by_their_values(tmp_path, sweep, ids):
    from renderer.batching.spec import load_spec

    spec = tmp_path / "spec.toml"
    spec.write_text(f'[[jobs]]\nscene = "teapot.toml"\nsweep = {sweep}\n')
    assert [j.id for j in load_spec(spec)] == ids


def test_a_job_takes_defines_include_and_the_size_as_render_does(tmp_path):
    from renderer.batching.spec import load_spec

    (tmp_path / "lib").mkdir()
    spec = tmp_path / "spec.toml"
    spec.write_text('[[jobs]]\nscene = "s.toml"\nwidth = 64\nheight = 48\nsamples = 4\n'
                    'defines = { STEPS = 8, MODE = "soft" }\ninclude = ["lib"]\n')
    job, = load_spec(spec)
    assert job.overrides == {"output.width": 64, "output.height": 48, "output.samples": 4}
    assert job.origins["output.height"] == (str(spec), 4)
    assert job.defines == {"STEPS": "8", "MODE": "soft"} and job.include_dirs == (str(tmp_path / "lib"),)


# ------------------------------------------------------------------ shipping


def test_shipped_inputs_suffice_without_the_users_files(tmp_path, monkeypatch, capsys):
    """The client's bundle is all a worker needs: the job renders (and fails) the same with the files gone."""
    from renderer.batching.inputs import InputGatherer
    from renderer.batching.spec import load_spec
    from renderer.batching.worker import _drop_renderers, run_job

    monkeypatch.chdir(make_project(tmp_path / "p"))
    Path("spec.toml").write_text(SPEC)
    jobs = {j.id: j for j in load_spec("spec.toml")}
    gatherer = InputGatherer()
    bundles = {name: gatherer.bundle(jobs[name]) for name in ("custom_0001", "compile_error", "missing_mesh")}
    shipped = {os.path.relpath(p) for b in bundles.values() for p, _ in b.files}
    assert shipped == {"scenes/meshes/tetra.obj", "scenes/shaders/tint.frag", "scenes/lib/tint.glsl",
                       "scenes/shaders/tint_twin.py", "scenes/shaders/broken.frag", "scenes/lib/broken.glsl"}
    expected_lines = {}
    for name in ("compile_error", "missing_mesh"):
        code, _, err = cli(["render", "scenes/custom.toml", "-o", "x.png", *flags({"set": jobs[name].overrides})],
                           capsys)
        assert code == 2
        expected_lines[name] = err.strip()
    assert "scenes/lib/broken.glsl:3: fragment shader does not compile" in expected_lines["compile_error"]
    assert "mesh file not found: scenes/meshes/nowhere.obj" in expected_lines["missing_mesh"]
    expected = sequential_image({"scene": "scenes/custom.toml", "set": {}, "frame": 1}, frames=3, orbit=120.0)

    shutil.move("scenes", "gone")  # the user's files are no longer where the scene names them
    for name, bundle in bundles.items():
        job = jobs[name]
        task = {"id": job.id, "topic": "t", "text": bundle.text, "shown": job.shown, "scene_dir": bundle.scene_dir,
                "dirs": list(bundle.dirs), "absolute_keys": list(bundle.absolute_keys), "overrides": job.overrides,
                "frame": job.frame, "frames": job.frames, "orbit": job.orbit, "fps": job.fps, "compare": False,
                "validation": VALIDATION, "client_cwd": os.getcwd()}
        files = [(p, d, gatherer.store[d]) for p, d in bundle.files]
        try:
            result = run_job(task, files)
        finally:
            _drop_renderers()  # this thread's warm renderer: not kept past the test
        if name == "custom_0001":
            assert result["status"] == "ok", result["error"]
            png = tmp_path / "got.png"
            png.write_bytes(result["png"])
            assert np.array_equal(read_png(png), expected)
        else:
            assert result["status"] == "error" and result["error"] == expected_lines[name]


@pytest.mark.unit
@pytest.mark.parametrize("seed", fresh_seeds("batch_include_graphs", 12, 0, 2**31))
def test_every_file_an_include_resolves_to_is_shipped(tmp_path, seed):
    """docs/batch.md: a job ships every file its shaders' `#include`s can resolve to. Include graphs made at
    random (a fresh seed each run, printed): files in the shader's folder, in subfolders and in an include
    folder, each `#include` naming its file from one of the places glslang looks (beside the includer, beside
    any file that included it, an include folder): everything the renderer's own resolution reaches
    (files.check_includes, as `renderer render` checks it) is in the job's bundle."""
    import random

    from renderer import files
    from renderer.batching.inputs import InputGatherer
    from renderer.batching.spec import load_spec

    rng = random.Random(seed)
    print(f"seed {seed}")
    shaders, inc = tmp_path / "scenes" / "shaders", tmp_path / "inc"
    folders = [shaders, shaders / "lib", shaders / "lib" / "sub", shaders / "other", inc, inc / "deep"]
    for folder in folders:
        folder.mkdir(parents=True, exist_ok=True)
    names = [f"f{i}.glsl" for i in range(rng.randint(3, 7))]
    placed = {name: rng.choice(folders[1:]) for name in names}  # each helper in one folder
    body = {name: [] for name in ["main.frag", *names]}
    where = {"main.frag": shaders, **placed}
    chains = {"main.frag": [shaders]}  # the folders of a file and of the files that included it
    order = ["main.frag"]
    for name in names:  # each helper included by one file included before it (often the last: deep chains)
        parent = rng.choice(order[-2:] if rng.random() < 0.7 else order)
        looks = [*chains[parent], inc]  # beside the includer and its includers, then the include folder
        base = rng.choice(looks)
        body[parent].append(f'#include "{os.path.relpath(placed[name] / name, base)}"')
        chains[name] = [placed[name], *chains[parent]]
        order.append(name)
    for name, lines in body.items():
        guard = name.replace(".", "_").upper()
        text = "\n".join(lines) + "\n"
        if name == "main.frag":
            text += "void main() { out_color = vec4(1.0); }\n"
        else:
            text = f"#ifndef {guard}\n#define {guard}\n{text}#endif\n"
        (where[name] / name).write_text(text)
    (tmp_path / "scenes" / "s.toml").write_text(SPHERE.replace("[[objects]]", '[shaders]\ninclude = ["../inc"]\n'
                                                               "[[objects]]", 1) + 'fragment = "shaders/main.frag"\n')
    (tmp_path / "spec.toml").write_text('[[jobs]]\nscene = "scenes/s.toml"\n')
    resolved: set = set()
    files.check_includes(shaders / "main.frag", [inc], resolved)
    assert len(resolved) == len(names) + 1, "the generated includes all resolve where the renderer looks"
    bundle = InputGatherer().bundle(load_spec(tmp_path / "spec.toml")[0])
    shipped = {os.path.realpath(p) for p, _ in bundle.files}
    assert resolved <= shipped, sorted(os.path.relpath(p, tmp_path) for p in resolved - shipped)


def test_mesh_files_are_parsed_once_per_content(tmp_path):
    from renderer.scene import meshes

    first, twin = tmp_path / "a.obj", tmp_path / "b.obj"
    first.write_text(TETRA)
    twin.write_text(TETRA)
    a = meshes.load_mesh_file_cached(first)
    assert meshes.load_mesh_file_cached(first).positions is a.positions and not a.positions.flags.writeable
    b = meshes.load_mesh_file_cached(twin)  # another path, the same bytes: the same parse
    assert b.positions is a.positions and b.source == twin.resolve() and a.source == first.resolve()
    first.write_text(TETRA.replace("v 1 0 0", "v 2 0 0"))  # an edit is new content: parsed again
    edited = meshes.load_mesh_file_cached(first)
    assert edited.positions[1, 0] == 2 and np.array_equal(edited.positions, meshes.load_mesh_file(first).positions)
    with pytest.raises(meshes.MeshFileError, match="mesh file not found"):
        meshes.load_mesh_file_cached(tmp_path / "none.obj")


# ------------------------------------------------------------------ a local cluster


def test_local_cluster_batch_matches_sequential_renders_and_resumes(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(make_project(tmp_path))
    Path("spec.toml").write_text(SPEC)
    args = ["batch", "spec.toml", "-o", "out", "--workers", "2"] + (["--validation"] if VALIDATION else [])
    code, out, err = cli(args, capsys)
    assert code == 1, err  # four jobs fail, all the others rendered
    assert "\r" not in err  # no progress bar when stderr is not a terminal
    batch = json.loads(Path("out/batch.json").read_text())
    records = {r["id"]: r for r in batch["jobs"]}
    sweep = ["sphere_shininess-4_fov_y-30", "sphere_shininess-4_fov_y-50", "sphere_shininess-64_fov_y-30",
             "sphere_shininess-64_fov_y-50"]
    assert list(records) == [*sweep, "custom_0000", "custom_0001", "custom_0002", "float16", "bad_override",
                             "compile_error", "missing_mesh", "nowhere", "defined"]
    for record in batch["jobs"]:
        assert set(record) >= {"id", "scene", "set", "frame", "output", "status", "error", "sha256", "seconds",
                               "worker"}
    assert records[sweep[3]]["set"] == {"materials.0.shininess": 64.0, "camera.fov_y": 50.0}
    assert records["defined"]["set"] == {"output.width": 20} and records["defined"]["defines"] == {"TINT": "0.5"}
    assert records["custom_0002"]["frame"] == 2 and records[sweep[0]]["frame"] is None
    assert batch["summary"]["ok"] == 9 and batch["summary"]["failed"] == 4
    assert len({r["worker"] for r in batch["jobs"] if r["status"] == "ok"}) == 2  # both workers took jobs
    check_records(Path("out"), batch["jobs"])
    for worker in {r["worker"] for r in batch["jobs"] if r["status"] == "ok"}:
        # A warm renderer per worker: the sphere's pipeline is built at most once on each, whatever the sweep.
        built = [r["pipelines_built"] for r in batch["jobs"] if r["worker"] == worker and r["id"].startswith("sphere")]
        assert sum(built) <= 1, built
    sequences = {}
    for record in batch["jobs"]:
        if record["status"] == "ok":
            # The very file `renderer render SCENE --set K=V ... [--frames 3 --orbit 120]` writes.
            single = ["-o", "single.png"] if record["frame"] is None else ["--frames", "3", "--orbit", "120",
                                                                            "-o", "frame_%04d.png"]
            key = (record["scene"], json.dumps(record["set"]), record["frame"] is None)
            if key not in sequences or record["frame"] is None:
                code, _, render_err = cli(["render", record["scene"], *flags(record), *single]
                                          + (["--validation"] if VALIDATION else []), capsys)
                assert code == 0, render_err
                sequences[key] = True
            expected = Path("single.png" if record["frame"] is None else f"frame_{record['frame']:04d}.png")
            assert (Path("out") / record["output"]).read_bytes() == expected.read_bytes(), record["id"]
        else:
            # The very line `renderer render` prints for that scene and those overrides, an override named
            # by the SPEC line that set it.
            code, _, render_err = cli(["render", record["scene"], "-o", "x.png", *flags(record)], capsys)
            expected = render_err.strip()
            if expected.startswith("error: command line: "):
                expected = expected.replace("command line", f"spec.toml:{spec_line(record['id'])}", 1)
            assert code == 2 and record["error"] == expected
            assert record["output"] is None and not Path("out", f"{record['id']}.png").exists()
    assert records["bad_override"]["error"] == (f"error: spec.toml:{spec_line('bad_override')}: materials[0]."
                                                "shininess: must be >= 0.0, got -1.0")
    assert records["missing_mesh"]["error"].startswith(f"error: spec.toml:{spec_line('missing_mesh')}: ")
    assert records["nowhere"]["error"] == "error: scenes/nowhere.toml: scene file not found"

    # --resume: untouched PNGs are kept, a damaged one is rendered again, and so is every job whose inputs
    # changed since, down to a file a shader includes.
    damaged = Path(f"out/{sweep[1]}.png")
    damaged.write_bytes(b"not a png")
    kept = Path(f"out/{sweep[2]}.png").stat().st_mtime_ns
    Path("scenes/lib/tint.glsl").write_text("vec3 tint(vec3 c) { return c * TINT * 0.5; }\n")
    code, out, err = cli(args + ["--resume"], capsys)
    assert code == 1
    again = {r["id"]: r for r in json.loads(Path("out/batch.json").read_text())["jobs"]}
    assert again[sweep[2]].get("skipped") and Path(f"out/{sweep[2]}.png").stat().st_mtime_ns == kept
    assert not again[sweep[1]].get("skipped") and again[sweep[1]]["sha256"] == records[sweep[1]]["sha256"]
    assert hashlib.sha256(damaged.read_bytes()).hexdigest() == records[sweep[1]]["sha256"]
    assert not again["bad_override"].get("skipped")
    for name in ("custom_0000", "custom_0001", "custom_0002", "defined"):
        assert not again[name].get("skipped") and again[name]["sha256"] != records[name]["sha256"], name
        assert again[name]["inputs_sha256"] != records[name]["inputs_sha256"]
    assert sum(bool(r.get("skipped")) for r in again.values()) == 4  # sweep[0], [2], [3] and float16


# ------------------------------------------------------------------ a real cluster


# `dask scheduler`, run where this package cannot be imported: a stock scheduler must do (only workers need it).
SCHEDULER_WITHOUT_RENDERER = """
import importlib.abc, sys
class Hide(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("renderer", "reference"):
            raise ImportError(f"{name} is not installed on this scheduler")
sys.meta_path.insert(0, Hide())
from distributed.cli.dask_scheduler import main
sys.argv = ["dask scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file", sys.argv[1]]
main()
"""


@contextlib.contextmanager
def dask_cluster(directory: Path, workers: int = 2):
    """A scheduler and `dask worker` processes on 127.0.0.1, all stopped afterwards, even on failure."""
    directory.mkdir()
    scheduler_file = directory / "scheduler.json"
    procs = []
    env = dict(os.environ)
    try:
        procs.append(subprocess.Popen([sys.executable, "-c", SCHEDULER_WITHOUT_RENDERER, scheduler_file],
                                      cwd=directory, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        for i in range(workers):
            # The workers run elsewhere (their own directory): what they read must come from the client.
            cwd = directory / f"w{i}"
            cwd.mkdir()
            procs.append(subprocess.Popen([BIN / "dask", "worker", "--scheduler-file", scheduler_file, "--host",
                                           "127.0.0.1", "--nthreads", "1", "--no-nanny", "--no-dashboard",
                                           "--name", f"w{i}", "--death-timeout", "120"], cwd=cwd, env=env,
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client

        # The scheduler writes its file in place, so it may exist before it parses: wait for a whole one.
        deadline = time.monotonic() + 120
        address = None
        while address is None:
            assert time.monotonic() < deadline, "dask scheduler did not start"
            try:
                address = json.loads(scheduler_file.read_text())["address"]
            except (OSError, ValueError, KeyError):
                time.sleep(0.05)
        with Client(address, timeout=120) as client:
            client.wait_for_workers(workers, timeout=120)
            info = client.scheduler_info()["workers"]
            pids = client.run(os.getpid)
        yield address, {w["name"]: (addr, pids[addr]) for addr, w in info.items()}
    finally:
        # Workers first (they say goodbye to a scheduler that is still there), then the scheduler.
        for group in (procs[1:], procs[:1]):
            for proc in group:
                if proc.poll() is None:
                    proc.terminate()
            for proc in group:
                try:
                    proc.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()


def test_real_cluster_batch_with_compare(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(make_project(tmp_path / "p"))
    Path("spec.toml").write_text('[[jobs]]\nscene = "scenes/sphere.toml"\n'
                                 'sweep = { "materials.0.shininess" = [8.0, 32.0, 96.0] }\n'
                                 '[[jobs]]\nscene = "scenes/sphere.toml"\nname = "bad"\n'
                                 'set = { "output.samples" = 3 }\n'
                                 '[[jobs]]\nscene = "scenes/sphere.toml"\nname = "fp64"\n'
                                 'set = { "render.precision" = "fp64" }\n')
    # batch.md: exit 0 when every job is ok and equivalent, 1 when one is not equivalent though all are ok.
    (tmp_path / "p" / "scenes" / "shaders" / "flat.frag").write_text("void main() { out_color = vec4(0.25, 0.5, "
                                                                   "BLUE, 1.0); }\n")
    (tmp_path / "p" / "scenes" / "shaders" / "flat_twin.py").write_text(
        "import numpy as np\n\n\ndef fragment(u, varyings, *, key, defines):  # BLUE as the scene has it\n"
        "    return np.tile(np.array([0.25, 0.5, 0.75, 1.0], np.float32), (len(varyings['world_position']), 1))\n")
    Path("scenes/flat.toml").write_text(SPHERE.replace('material = "m"', 'fragment = "shaders/flat.frag"\n'
                                                       'twin = "shaders/flat_twin.py"')
                                        + "[shaders]\ndefines = { BLUE = 0.75 }\n")
    Path("equal.toml").write_text('[[jobs]]\nscene = "scenes/flat.toml"\n')
    Path("unequal.toml").write_text('[[jobs]]\nscene = "scenes/flat.toml"\n[[jobs]]\nscene = "scenes/flat.toml"\n'
                                    'name = "bluer"\ndefines = { BLUE = 1.0 }\n')
    with dask_cluster(tmp_path / "cluster") as (address, workers):
        code, out, err = cli(["batch", "spec.toml", "-o", "out", "--scheduler", address, "--compare"]
                             + (["--validation"] if VALIDATION else []), capsys)
        verdicts = {}
        for spec in ("equal", "unequal"):
            verdicts[spec] = cli(["batch", f"{spec}.toml", "-o", spec, "--scheduler", address, "--compare"], capsys)
    for spec, (want_code, want) in {"equal": (0, {"flat": True}),
                                    "unequal": (1, {"flat": True, "bluer": False})}.items():
        summary = json.loads(Path(spec, "batch.json").read_text())
        assert verdicts[spec][0] == want_code, verdicts[spec][2]
        assert {r["id"]: (r["status"], r["equivalent"]) for r in summary["jobs"]} == {
            name: ("ok", same) for name, same in want.items()}
        assert (summary["summary"]["failed"], summary["summary"]["equivalent"],
                summary["summary"]["not_equivalent"]) == (0, sum(want.values()), len(want) - sum(want.values()))
    assert code == 1, err
    batch = json.loads(Path("out/batch.json").read_text())
    records = {r["id"]: r for r in batch["jobs"]}
    assert records["bad"]["error"] == "error: spec.toml:7: output.samples: 3 is not one of 1, 4"
    assert "bad: error: spec.toml:7: output.samples" in err
    # What `renderer compare` refuses fails the job with compare's own line.
    code, _, compare_err = cli(["compare", "scenes/sphere.toml", *flags(records["fp64"])], capsys)
    assert code == 2 and records["fp64"]["error"] == compare_err.strip() and records["fp64"]["output"] is None
    check_records(Path("out"), batch["jobs"])
    worker_addresses = {addr for addr, _ in workers.values()}
    for name in ("sphere_shininess-8", "sphere_shininess-32", "sphere_shininess-96"):
        record = records[name]
        assert record["status"] == "ok" and record["worker"] in worker_addresses
        assert np.array_equal(read_png(Path("out") / record["output"]), sequential_image(record))
        assert record["equivalent"] is True and "color" in record["compare"]["stages"]
        assert record["compare"]["written_image_pixels_differ"] == 0
    assert batch["summary"]["equivalent"] == 3 and set(batch["summary"]["environments"]) <= worker_addresses


SLOW_FRAG = """void main() {
    float a = world_position.x + world_position.z * 0.5;
    for (int i = 0; i < ITER; i++) { a = fract(a * 1.37 + sin(float(i) * 0.001 + a)); }
    out_color = vec4(vec3(a), 1.0);
}
"""

SLOW = """
[output]
width = 48
height = 48
[camera]
projection = "orthographic"
eye = [0, 5, 0]
target = [0, 0, 0]
up = [0, 0, -1]
left = -1.0
right = 1.0
bottom = -1.0
top = 1.0
near = 1
far = 10
[shaders]
defines = { ITER = 30000 }
[[objects]]
mesh = "plane"
fragment = "slow.frag"
"""


def _mid_job(client, address: str) -> bool:
    """True while the worker at `address` executes a job whose start it has logged (the batch's start events,
    renderer/batching/worker.py): more jobs started there than finished, and one executing now."""
    def executing_and_finished(dask_worker):
        return len(dask_worker.state.executing), dask_worker.state.executed_count

    def batch_topics(dask_scheduler):
        return [topic for topic in dask_scheduler._broker._topics if topic.startswith("renderer-batch-")]

    executing, finished = client.run(executing_and_finished, workers=[address])[address]
    # The batch's topics by name (from the broker's table: Dask has no public listing): all of the
    # scheduler's events include its own records, which do not serialize (WorkerState), and asking for
    # them all closes the connection.
    started = sum(event["worker"] == address for topic in client.run_on_scheduler(batch_topics)
                  for _, event in client.get_events(topic))
    return executing > 0 and started > finished


def test_a_worker_killed_mid_batch_loses_nothing(tmp_path):
    project = tmp_path / "p"
    project.mkdir()
    (project / "slow.frag").write_text(SLOW_FRAG)
    (project / "slow.toml").write_text(SLOW)
    # Six jobs of a few tenths of a second each (one program: the sweep changes only a uniform), so both
    # workers are always mid-job.
    (project / "spec.toml").write_text('[[jobs]]\nscene = "slow.toml"\n'
                                       'sweep = { "camera.left" = [-1.0, -1.1, -1.2, -1.3, -1.4, -1.5] }\n')
    out = project / "out"
    from distributed import Client

    with dask_cluster(tmp_path / "cluster") as (address, workers), Client(address, timeout=120) as watcher:
        killed, pid = workers["w0"]
        proc = subprocess.Popen([BIN / "renderer", "batch", "spec.toml", "-o", out, "--scheduler", address]
                                + (["--validation"] if VALIDATION else []), cwd=project,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            # Killed mid-job, whatever the machine's load: once w0 runs a job whose start it has logged.
            deadline = time.monotonic() + 300
            while not _mid_job(watcher, killed):
                assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
                time.sleep(0.02)
            os.kill(pid, signal.SIGKILL)
            stdout, stderr = proc.communicate(timeout=300)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    assert proc.returncode == 0, stderr
    batch = json.loads((out / "batch.json").read_text())
    assert batch["summary"]["ok"] == 6 and batch["summary"]["failed"] == 0
    check_records(out, batch["jobs"])
    retried = [r for r in batch["jobs"] if r["attempts"] > 1]
    assert retried and all(killed in r["lost_workers"] and r["worker"] != killed for r in retried)
    assert batch["summary"]["retried"] == len(retried)
    for record in batch["jobs"]:
        record = dict(record, scene=str(project / record["scene"]))
        assert np.array_equal(read_png(out / record["output"]), sequential_image(record)), record["id"]


# ------------------------------------------------------------------ from Python, and what the terminal shows


def test_renderer_batch_from_python_returns_the_records_with_the_images(tmp_path, monkeypatch):
    """renderer.batch over a SPEC file and over job tables with a SceneBuilder: records in order, each image
    what renderer.render makes of the same scene and overrides, errors at the caller's line."""
    import renderer
    from renderer.scene.builder import SceneBuilder

    monkeypatch.chdir(make_project(tmp_path))
    b = SceneBuilder()
    b.output(width=20, height=16).camera(projection="perspective", eye=[0, 0, 4], target=[0, 0, 0], fov_y=40,
                                         near=0.5, far=10)
    b.light(type="point", position=[2, 3, 4]).material(name="m", specular=[0.5, 0.5, 0.5])
    b.object(mesh="meshes/tetra.obj", material="m", transform=[{"rotate": [[0, 1, 0], 30]}])
    b.base_dir = tmp_path / "scenes"
    line = sys._getframe().f_lineno + 1
    records = renderer.batch([{"scene": b, "sweep": {"materials.0.shininess": [4.0, 64.0]}, "width": 24},
                              {"scene": "scenes/sphere.toml", "name": "bad", "set": {"materials.0.shininess": -1}}],
                             workers=1, validation=VALIDATION)
    assert [r["id"] for r in records] == ["job0_shininess-4", "job0_shininess-64", "bad"]
    for record, shininess in zip(records[:2], (4.0, 64.0), strict=True):
        assert record["status"] == "ok" and "path" not in record
        expected = renderer.render(b, overrides={"materials.0.shininess": shininess}, width=24)
        assert np.array_equal(record["image"], expected)
    from renderer.errors import shown_path

    assert records[2]["error"] == (f"error: {shown_path(__file__)}:{line}: materials[0].shininess: must be >= 0.0, "
                                   "got -1.0")
    Path("spec.toml").write_text('[[jobs]]\nscene = "scenes/sphere.toml"\nsamples = 4\n')
    kept = renderer.batch("spec.toml", tmp_path / "out", workers=1, compare=True)  # each option as batch's own
    assert kept[0]["path"] == str((tmp_path / "out" / "sphere.png").resolve()) and "image" not in kept[0]
    assert kept[0]["equivalent"] is True and "color" in kept[0]["compare"]["stages"]
    again = renderer.batch("spec.toml", "out", workers=1, resume=True)  # a relative outdir: paths still absolute
    assert again[0]["skipped"] is True and again[0]["sha256"] == kept[0]["sha256"]
    assert again[0]["path"] == kept[0]["path"]
    with pytest.raises(renderer.InputError, match=r"unexpected keyword argument 'wokers' \(did you mean 'workers'"):
        renderer.batch("spec.toml", wokers=1)
    with pytest.raises(renderer.InputError, match=r"jobs\[0\]\.swep: unknown key \(did you mean 'sweep'"):
        renderer.batch([{"scene": b, "swep": {}}])


def test_the_size_options_apply_to_every_job_and_win_over_the_specs_set(tmp_path, monkeypatch, capsys):
    """cli.md: `--width`, `--height` and `--samples` are taken by `batch`, where they apply to every job and win
    over the SPEC's `set`; renderer.batch's keywords of the same names do the same. Each job's record holds them
    in `set`, and its PNG is the render with them."""
    import renderer
    from renderer.imagediff.io import read_image

    monkeypatch.chdir(make_project(tmp_path))
    Path("spec.toml").write_text('[[jobs]]\nscene = "scenes/sphere.toml"\n'
                                 '[[jobs]]\nscene = "scenes/sphere.toml"\nname = "set"\n'
                                 'set = { "output.width" = 8, "output.samples" = 1, "materials.0.shininess" = 4.0 }\n')
    code, _, err = cli(["batch", "spec.toml", "-o", "out", "--workers", "1", "--width", "12", "--height", "10",
                        "--samples", "4"], capsys)
    assert code == 0, err
    size = {"output.width": 12, "output.height": 10, "output.samples": 4}
    records = json.loads(Path("out/batch.json").read_text())["jobs"]
    from_python = renderer.batch("spec.toml", workers=1, width=12, height=10, samples=4)
    for record, python_record in zip(records, from_python, strict=True):
        assert {key: record["set"][key] for key in size} == size, record["set"]
        assert python_record["set"] == record["set"]
        expected = renderer.render("scenes/sphere.toml", overrides=record["set"])
        assert expected.shape == (10, 12, 4)
        assert np.array_equal(read_image(Path("out") / record["output"]).data, expected)
        assert np.array_equal(python_record["image"], expected)
    assert records[1]["set"]["materials.0.shininess"] == 4.0


def test_the_terminal_shows_the_bar_the_dashboard_line_and_no_dask_warnings(tmp_path, monkeypatch, capsys):
    import socket

    monkeypatch.chdir(make_project(tmp_path))
    Path("spec.toml").write_text('[[jobs]]\nscene = "scenes/sphere.toml"\nsweep = { "camera.fov_y" = [30, 40] }\n')
    with socket.socket() as busy:  # Dask's default dashboard port taken, as by another cluster
        with contextlib.suppress(OSError):
            busy.bind(("127.0.0.1", 8787))
            busy.listen()
        code, out, err = cli(["batch", "spec.toml", "-o", "out", "--workers", "1", "--progress"], capsys)
    assert code == 0, err
    assert out.splitlines()[0].startswith("dask dashboard: ") and len(out.splitlines()) == 2, out
    assert "batch: 100%" in err and "2/2" in err  # --progress: the bar without a terminal too
    assert all(line.startswith("batch:") for line in err.replace("\r", "\n").split("\n") if line.strip()), err
    assert "INFO" in Path("out/dask.log").read_text()  # what Dask said went to the log
    code, out, err = cli(["batch", "spec.toml", "-o", "out2", "--workers", "1", "--no-progress"], capsys)
    assert code == 0 and err == "", err


def test_the_bar_is_shown_on_a_terminal_by_default_and_never_with_no_progress(tmp_path):
    """docs/batch.md: the bar on a terminal (an unsized one too), never when stderr is a file or a pipe, unless
    --progress or --no-progress says otherwise; the default, on a terminal and off it, as render --frames'."""
    from tests.conftest import stderr_on_a_terminal

    project = make_project(tmp_path)
    (project / "spec.toml").write_text('[[jobs]]\nscene = "scenes/sphere.toml"\n'
                                       'sweep = { "camera.fov_y" = [30, 40] }\n')
    command = [sys.executable, "-m", "renderer", "batch", "spec.toml", "--workers", "1", "-o"]
    code, shown = stderr_on_a_terminal([*command, "out"], cwd=project)
    assert code == 0 and "batch: 100%" in shown and "2/2" in shown, shown
    code, shown = stderr_on_a_terminal([*command, "out2", "--no-progress"], cwd=project)
    assert code == 0 and "batch:" not in shown and "2/2" not in shown, shown
    piped = subprocess.run([*command, "out3"], cwd=project, capture_output=True, text=True, timeout=120)
    assert piped.returncode == 0 and "batch:" not in piped.stderr, piped.stderr


@pytest.mark.unit
def test_a_compared_job_is_equivalent_only_if_its_written_image_is_the_judged_one(monkeypatch):
    """compare judges its capture frame; a written image that differs from it (here by two pixels, one of
    them a NaN against a number) makes the job not equivalent, however the stages came out."""
    from renderer import equivalence
    from renderer.batching import worker

    judged = np.zeros((4, 5, 4), np.float32)
    judged[0, 0] = np.nan

    class Verdict:
        equivalent, vulkan_image = True, judged

        def report(self):
            return {"equivalent": True, "stages": {}}

    class Renderer:
        validation_messages = []
        ctx = type("Ctx", (), {"validation": False})()

    monkeypatch.setattr(equivalence, "compare_scene", lambda scene, renderer: Verdict())
    monkeypatch.setattr(worker._local, "compare_renderer", Renderer(), raising=False)
    same = worker._compare(None, False, judged.copy())
    assert same["equivalent"] is True and same["compare"]["written_image_pixels_differ"] == 0
    written = judged.copy()
    written[0, 0, 2], written[3, 4, 1] = 0.0, 1.0
    other = worker._compare(None, False, written)
    assert other["equivalent"] is False and other["compare"]["written_image_pixels_differ"] == 2
    assert worker._compare(None, False, np.zeros((4, 4, 4), np.float32))["compare"]["written_image_pixels_differ"] == 16
