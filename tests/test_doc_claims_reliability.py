"""docs/reliability.md, docs/reports.md and docs/batch.md, claim by claim, where no other test pins the claim
strongly (tier: unit). Values come from the documents, never from the code's constants.

Checked: the batch job limit at its default edge; the geometry budget's documented bytes per vertex and
triangle, exact to the byte and to the triangle; the documented cache sizes and RENDERER_CACHE_MAX_BYTES; the
SPEC's size keys (height, samples) refused beside their `set`/`sweep` key paths and `fps` without `frames`; the
file names of a job's `outputs`; batch.json's records and summary (fields and values, SPEC order, `attempts` and
`lost_workers` from the start events, the `ID: error: ...` line, exit codes 0 / 1 per outcome, --compare's
counts) through `run_batch` with a stand-in Dask client; --resume's rules one condition at a time; what
`inputs_sha256` depends on; the client shipping each distinct file once keyed by its SHA-256; the worker's tree
`renderer-batch/trees/<digest>/<client path>`; the local cluster's defaults; an unreachable --scheduler; the diff
page self-contained with its sections in the documented order; the compare page's verdict. No Dask cluster runs.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import types
from pathlib import Path

import numpy as np
import pytest
from test_batch_spec_contract import refusal  # a SPEC's refusal line

from renderer.batching import run
from renderer.batching.inputs import InputGatherer
from renderer.batching.spec import load_spec
from renderer.errors import InputError

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

SCENE = """\
[output]
width = 8
height = 8
[camera]
projection = "screen"
[[objects]]
vertices = [[0, 0, 0.5], [8, 0, 0.5], [0, 8, 0.5]]
"""

MESH_SCENE = """\
[output]
width = 8
height = 8
[[objects]]
mesh = "m.obj"
"""

OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"


def write_spec(folder: Path, text: str, scene: str = SCENE, scene_name: str = "s.toml") -> Path:
    (folder / scene_name).write_text(scene)
    path = folder / "spec.toml"
    path.write_text(text)
    return path


# ------------------------------------------------------------------ reliability.md: limits and budgets


def test_the_job_limit_is_100000_by_default_at_its_very_edge(tmp_path):
    """reliability.md: "A SPEC's jobs are counted (sweep combinations times frames) before any is built: over
    100,000 is an error at the job's line." """
    path = write_spec(tmp_path, '[[jobs]]\nscene = "s.toml"\nframes = 100000\n')
    jobs = load_spec(path)
    assert len(jobs) == 100_000 and jobs[-1].id == "s_99999"
    path.write_text('[[jobs]]\nscene = "s.toml"\nframes = 50000\n[[jobs]]\nscene = "s.toml"\nname = "t"\n'
                    'sweep = { "output.width" = [4, 5] }\nframes = 25001\n')
    assert refusal(path) == (f"{path}:7: jobs[1].sweep: the SPEC expands to 100,002 jobs, over the limit of 100,000 "
                             "(raise it with [limits] jobs = N)")
    path.write_text('[[jobs]]\nscene = "s.toml"\nframes = 100001\n')
    assert refusal(path) == (f"{path}:3: jobs[0].frames: the SPEC expands to 100,001 jobs, over the limit of "
                             "100,000 (raise it with [limits] jobs = N)")


def test_the_geometry_budget_counts_the_documented_bytes_and_triangles_to_the_unit():
    """reliability.md: "A built-in mesh counts 64 bytes a vertex (float64 positions, normals and texture
    coordinates) and 12 a triangle (uint32 indices), once however many objects share it; every object adds 48
    bytes a vertex (its draw's world positions and normals, float64). Over the limit, the error names the object
    and the figure." and "A scene's triangles (summed over its objects, each drawn on its own)". """
    from renderer.scene import meshes, parse_scene

    mesh = meshes.builtin("sphere", {"subdivisions": 8})
    vertices, triangles = len(mesh.positions), mesh.triangle_count
    body = '[[objects]]\nmesh = "sphere"\nsubdivisions = 8\n'
    one = 64 * vertices + 12 * triangles + 48 * vertices
    two = one + 48 * vertices  # the second object shares the mesh: only its draw's arrays are added

    def scene(limits: str, objects: int):
        return parse_scene(SCENE.split("[[objects]]")[0] + f"[limits]\n{limits}\n" + body * objects, "g.toml")

    assert len(scene(f"geometry_bytes = {one}", 1).objects) == 1
    assert len(scene(f"geometry_bytes = {two}", 2).objects) == 2
    for limit, objects, where in ((one - 1, 1, 0), (two - 1, 2, 1)):
        with pytest.raises(InputError) as info:
            scene(f"geometry_bytes = {limit}", objects)
        assert f"objects[{where}].mesh: the scene's geometry reaches " in str(info.value)
        assert "raise it with [limits] geometry_bytes = N" in str(info.value)
    assert len(scene(f"triangles = {2 * triangles}", 2).objects) == 2
    with pytest.raises(InputError) as info:
        scene(f"triangles = {2 * triangles - 1}", 2)
    assert (f"objects[1].mesh: the scene's geometry reaches {2 * triangles:,} triangles here, over the limit of "
            f"{2 * triangles - 1:,}") in str(info.value)


def test_the_caches_have_their_documented_sizes_and_the_disk_cap_its_variable(monkeypatch):
    """reliability.md: "the in-process pipeline cache is an LRU of 64 pipelines ..., shader modules 64, SPIR-V in
    memory 256." and "The disk cache is capped at `RENDERER_CACHE_MAX_BYTES` (32 MiB)". """
    from renderer.vulkan import pipelines, spirv, spirvcache

    assert (pipelines.MAX_PIPELINES, pipelines.MAX_MODULES, spirv.MEMORY_ENTRIES) == (64, 64, 256)
    monkeypatch.delenv("RENDERER_CACHE_MAX_BYTES", raising=False)
    assert spirvcache.max_bytes() == 32 * 1024 * 1024
    monkeypatch.setenv("RENDERER_CACHE_MAX_BYTES", "123456")
    assert spirvcache.max_bytes() == 123456


# ------------------------------------------------------------------ batch.md: the SPEC


@pytest.mark.parametrize("key", ["height", "samples"])
@pytest.mark.parametrize("table", ["set", "sweep"])
def test_height_and_samples_may_not_be_set_twice_either(tmp_path, key, table):
    """batch.md: "nor `output.width` in `set` or `sweep` beside `width` (the same for `height` and `samples`)"."""
    value = "4"
    given = f"[{value}]" if table == "sweep" else value
    path = write_spec(tmp_path, f'[[jobs]]\nscene = "s.toml"\n{table} = {{ "output.{key}" = {given} }}\n'
                      f"{key} = {value}\n")
    assert refusal(path) == (f"{path}:4: jobs[0].{key}: the job sets output.{key} in `{table}` too; keep one")


def test_fps_applies_with_frames_only(tmp_path):
    """batch.md: "fps = 30.0   # optional, with frames: time = frame / fps" and "`orbit` without `frames` is one
    line, `error: SPEC:LINE: ...`" """
    path = write_spec(tmp_path, '[[jobs]]\nscene = "s.toml"\nfps = 24.0\n')
    assert refusal(path) == f"{path}:3: jobs[0].fps: applies to a turntable: add `frames`"
    path.write_text('[[jobs]]\nscene = "s.toml"\nframes = 2\nfps = 24.0\n')
    assert [j.fps for j in load_spec(path)] == [24.0, 24.0]


def test_the_outputs_are_written_under_the_documented_names(tmp_path):
    """batch.md: "`"depth"` as `<id>.depth.npy` (window depth) and `<id>.linear_depth.npy`, `"normal"` as
    `<id>.normal.npy`, `"object_id"` as `<id>.object_id.png`" beside `<id>.png`."""
    path = write_spec(tmp_path, '[[jobs]]\nscene = "s.toml"\nname = "job"\n'
                      'outputs = ["object_id", "normal", "depth"]\n')
    (job,) = load_spec(path)
    assert job.output == "job.png"
    assert job.output_files == {"depth": "job.depth.npy", "linear_depth": "job.linear_depth.npy",
                                "normal": "job.normal.npy", "object_id": "job.object_id.png"}


# ------------------------------------------------------------------ batch.md: batch.json through run_batch


class _Future:
    def __init__(self, key, result):
        self.key, self._result = key, result

    def result(self):
        return self._result

    def release(self):
        pass


class FakeClient:
    """A stand-in for a Dask client: `respond(task)` is the worker's result; `starts[id]` the workers that logged
    a start of the job (the events `run_job` logs on the scheduler)."""

    def __init__(self, respond, starts=None):
        self.respond, self.starts = respond, starts or {}
        self.scheduler = types.SimpleNamespace(address="tcp://127.0.0.1:40211")
        self.dashboard_link = "http://127.0.0.1:1/status"
        self.scattered, self.submitted = [], []

    def scatter(self, data, broadcast=False):
        self.scattered.append((dict(data), broadcast))
        return {key: f"future-of-{key}" for key in data}

    def submit(self, fn, task, files, key=None, pure=True):
        self.submitted.append((task, files))
        return _Future(key, self.respond(task))

    def get_events(self, topic):
        assert topic.startswith("renderer-batch-")
        return [(0.0, {"job": job, "worker": w}) for job, workers in self.starts.items() for w in workers]


@pytest.fixture
def fake_cluster(monkeypatch):
    """run_batch with `FakeClient`: results complete in the reverse of the SPEC order."""
    import distributed

    made = []

    def install(client):
        @contextlib.contextmanager
        def fake(scheduler, workers, origin=("command line", None)):
            made.append((scheduler, workers))
            yield client

        monkeypatch.setattr(run, "_client", fake)
        return made

    monkeypatch.setattr(distributed, "as_completed", lambda futures: list(reversed(futures)))
    return install


def png_of(task) -> bytes:
    return b"\x89PNG not really " + task["id"].encode()


def ok(task, worker="tcp://10.0.0.7:41137", **more) -> dict:
    return {"status": "ok", "error": None, "png": png_of(task), "worker": worker, "seconds": 0.031,
            "pipelines_built": 0, "spirv_compiled": 0} | more


def test_batch_json_records_the_documented_fields_in_spec_order_and_exits_1_on_a_failure(tmp_path, monkeypatch,
                                                                                         capsys, fake_cluster):
    """batch.md: "Job records are in SPEC order."; `output` "the PNG, relative to OUTDIR; null for a failed job";
    `sha256` "of the PNG file"; `attempts` "more than 1 when a worker was lost while running it"; `lost_workers`
    "the workers that started the job and died before finishing it"; `summary` counts the jobs (`ok`, `failed`,
    `skipped`, `retried`); "1 when any job failed (every other job is still rendered and listed)"; "Each failed
    job's line is also printed on stderr as `ID: error: ...`"; "a scene that does not exist is that job's
    failure, as `renderer render` would report it" (`error: scenes/nowhere.toml: scene file not found`)."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "m.obj").write_text(OBJ)
    write_spec(tmp_path, '[[jobs]]\nscene = "s.toml"\nname = "a"\nsweep = { "output.width" = [4, 5, 6] }\n'
               '[[jobs]]\nscene = "scenes/nowhere.toml"\n'
               '[[jobs]]\nscene = "s.toml"\nname = "d"\ndefines = { TINT = 0.5 }\ninclude = ["."]\n',
               scene=MESH_SCENE)
    lost, finisher = "tcp://10.0.0.9:1", "tcp://10.0.0.7:41137"
    client = FakeClient(ok, starts={"a_width-4": [finisher], "a_width-5": [lost, finisher], "a_width-6": [finisher],
                                    "d": [finisher]})
    fake_cluster(client)
    assert run.run_batch("spec.toml", "out", workers=1, quiet=True) == 1
    err = capsys.readouterr().err
    assert "nowhere: error: scenes/nowhere.toml: scene file not found\n" in err
    batch = json.loads(Path("out/batch.json").read_text())
    records = batch["jobs"]
    assert [r["id"] for r in records] == ["a_width-4", "a_width-5", "a_width-6", "nowhere", "d"]
    for record in records[:3] + records[4:]:
        data = Path("out", record["output"]).read_bytes()
        assert record["output"] == f"{record['id']}.png" and data == b"\x89PNG not really " + record["id"].encode()
        assert record["sha256"] == hashlib.sha256(data).hexdigest()
        assert (record["status"], record["error"], record["worker"], record["frame"]) == ("ok", None, finisher, None)
        assert re.fullmatch(r"[0-9a-f]{64}", record["inputs_sha256"])
        assert record["scene"] == "s.toml"
    assert [(r["attempts"], r["lost_workers"]) for r in records] == [(1, []), (2, [lost]), (1, []), (1, []),
                                                                     (1, [])]
    failed = records[3]
    assert (failed["status"], failed["output"], failed["sha256"], failed["error"]) == (
        "error", None, None, "error: scenes/nowhere.toml: scene file not found")
    assert not Path("out/nowhere.png").exists()
    assert [r["set"] for r in records[:3]] == [{"output.width": 4}, {"output.width": 5}, {"output.width": 6}]
    # `defines`, `include`: "only when the job has them".
    assert records[4]["defines"] == {"TINT": "0.5"} and records[4]["include"] == [str(tmp_path)]
    assert all("defines" not in r and "include" not in r for r in records[:4])
    summary = batch["summary"]
    assert {k: summary[k] for k in ("jobs", "ok", "failed", "skipped", "pending", "retried", "scheduler",
                                    "compare")} == {"jobs": 5, "ok": 4, "failed": 1, "skipped": 0, "pending": 0,
                                                    "retried": 1, "scheduler": "tcp://127.0.0.1:40211",
                                                    "compare": False}
    assert "complete" not in summary and summary["seconds"] > 0 and summary["jobs_per_second"] > 0
    # "Each distinct file is read once and scattered to the cluster once, keyed by its SHA-256".
    digest = hashlib.sha256(OBJ.encode()).hexdigest()
    ((scattered, _),) = client.scattered
    assert list(scattered) == [f"renderer-file-{digest}"] and scattered[f"renderer-file-{digest}"] == OBJ.encode()
    assert len(client.submitted) == 4
    assert all(files == [(str(tmp_path / "m.obj"), digest, f"future-of-renderer-file-{digest}")]
               for _, files in client.submitted)


def test_resume_keeps_the_earlier_records_without_a_cluster(tmp_path, monkeypatch, capsys, fake_cluster):
    """batch.md: `skipped` "true when `--resume` kept the PNG of an earlier run (the record is that run's)";
    "`--resume` skips a job when batch.json holds an ok record of the same id, scene, overrides and frame, with
    the same `inputs_sha256` ..., and the PNG on disk still has the recorded sha256. Everything else runs
    again."; exit 0 "when every job is ok"."""
    monkeypatch.chdir(tmp_path)
    write_spec(tmp_path, '[[jobs]]\nscene = "s.toml"\nsweep = { "output.width" = [4, 5] }\n')
    fake_cluster(FakeClient(ok))
    assert run.run_batch("spec.toml", "out", quiet=True) == 0
    first = json.loads(Path("out/batch.json").read_text())["jobs"]
    client = FakeClient(lambda task: ok(task, worker="tcp://elsewhere:2"))
    made = fake_cluster(client)
    made.clear()
    assert run.run_batch("spec.toml", "out", resume=True, quiet=True) == 0
    assert made == [] and client.submitted == []  # nothing to run: no cluster at all
    again = json.loads(Path("out/batch.json").read_text())
    assert again["jobs"] == [r | {"skipped": True} for r in first]
    assert (again["summary"]["skipped"], again["summary"]["ok"]) == (2, 2)
    Path("out/s_width-5.png").write_bytes(b"changed")
    assert run.run_batch("spec.toml", "out", resume=True, quiet=True) == 0
    assert [task["id"] for task, _ in client.submitted] == ["s_width-5"]
    records = json.loads(Path("out/batch.json").read_text())["jobs"]
    assert records[0].get("skipped") is True and "skipped" not in records[1]
    assert records[1]["worker"] == "tcp://elsewhere:2"


def test_compare_counts_and_exit_codes_per_verdict(tmp_path, monkeypatch, capsys, fake_cluster):
    """batch.md: "0 when every job is ok (and, with `--compare`, equivalent); 1 when any job failed ... or was not
    equivalent"; `summary` "with `--compare` the `equivalent` and `not_equivalent` counts and `environments` (per
    worker ...)"; each record with `equivalent` and `compare`."""
    monkeypatch.chdir(tmp_path)
    write_spec(tmp_path, '[[jobs]]\nscene = "s.toml"\nsweep = { "output.width" = [4, 5] }\n')
    environment = {"device": "llvmpipe", "mesa": "22.3.6"}

    def verdicts(*equivalent):
        def respond(task):
            return ok(task, equivalent=equivalent[int(task["id"][-1]) - 4], compare={"stages": {}},
                      environment=environment)
        return respond

    for out, (equivalent, code) in enumerate((((True, True), 0), ((True, False), 1))):
        fake_cluster(FakeClient(verdicts(*equivalent)))
        assert run.run_batch("spec.toml", f"out{out}", compare=True, quiet=True) == code
        batch = json.loads(Path(f"out{out}/batch.json").read_text())
        assert [r["equivalent"] for r in batch["jobs"]] == list(equivalent)
        assert all(r["compare"] == {"stages": {}} for r in batch["jobs"])
        summary = batch["summary"]
        assert (summary["compare"], summary["ok"], summary["failed"]) == (True, 2, 0)
        assert (summary["equivalent"], summary["not_equivalent"]) == (sum(equivalent), 2 - sum(equivalent))
        assert summary["environments"] == {"tcp://10.0.0.7:41137": environment}


def test_resume_needs_every_documented_condition(tmp_path):
    """batch.md: "`--resume` skips a job when batch.json holds an ok record of the same id, scene, overrides and
    frame, with the same `inputs_sha256` ..., and the PNG on disk still has the recorded sha256. Everything else
    runs again." """
    path = write_spec(tmp_path, '[[jobs]]\nscene = "s.toml"\nset = { "output.width" = 4 }\n')
    (job,) = load_spec(path)
    bundle = InputGatherer().bundle(job)
    out = tmp_path / "out"
    out.mkdir()
    (out / job.output).write_bytes(b"png")
    old = {"id": job.id, "status": "ok", "output": job.output, "scene": "s.toml", "set": {"output.width": 4},
           "frame": None, "inputs_sha256": bundle.digest, "sha256": hashlib.sha256(b"png").hexdigest()}
    assert run._reusable(old, job, bundle, out, compare=False)
    for change in ({"status": "error"}, {"output": "other.png"}, {"scene": "./s.toml"},
                   {"set": {"output.width": 5}}, {"set": {}}, {"frame": 0}, {"inputs_sha256": "0" * 64},
                   {"sha256": hashlib.sha256(b"other").hexdigest()}):
        assert not run._reusable(old | change, job, bundle, out, compare=False), change
    assert not run._reusable(None, job, bundle, out, compare=False)
    (out / job.output).write_bytes(b"png!")
    assert not run._reusable(old, job, bundle, out, compare=False)


def test_inputs_sha256_follows_the_scene_text_the_shipped_files_the_overrides_and_the_frame(tmp_path):
    """batch.md: `inputs_sha256` "a digest of everything the image depends on: scene text, shipped files,
    overrides, frame"."""
    (tmp_path / "m.obj").write_text(OBJ)
    path = write_spec(tmp_path, '[[jobs]]\nscene = "s.toml"\nset = { "output.width" = 4 }\nframes = 2\n',
                      scene=MESH_SCENE)

    def digests():
        return [InputGatherer().bundle(job).digest for job in load_spec(path)]

    first = digests()
    assert first == digests() and first[0] != first[1]  # the frame
    (tmp_path / "m.obj").write_text(OBJ.replace("v 0 1 0", "v 0 2 0"))
    changed_mesh = digests()
    assert changed_mesh[0] != first[0]
    (tmp_path / "s.toml").write_text(MESH_SCENE + "# edited\n")
    changed_text = digests()
    assert changed_text[0] not in (first[0], changed_mesh[0])
    path.write_text('[[jobs]]\nscene = "s.toml"\nset = { "output.width" = 5 }\nframes = 2\n')
    assert digests()[0] not in (first[0], changed_mesh[0], changed_text[0])


def test_the_worker_lays_the_files_out_once_per_content_at_their_client_paths(tmp_path):
    """batch.md: "The worker lays them out once per content under its local directory, at their absolute client
    paths below `renderer-batch/trees/<digest>/`" and "Because a tree's path depends only on the contents, ...
    stays warm across batches of the same shaders"."""
    from renderer.batching import worker

    root = tmp_path / "local" / "renderer-batch"
    data = OBJ.encode()
    files = [("/home/u/p/m.obj", hashlib.sha256(data).hexdigest(), data)]
    tree = worker._materialize(root, files, ["/home/u/p"])
    assert Path(tree).parent == root / "trees" and re.fullmatch(r"[0-9a-f]+", Path(tree).name)
    assert (Path(tree) / "home/u/p/m.obj").read_bytes() == data
    (Path(tree) / "home/u/p/m.obj").write_bytes(b"mark")  # the same content again: the tree is not rebuilt
    assert worker._materialize(root, list(files), ["/home/u/p"]) == tree
    assert (Path(tree) / "home/u/p/m.obj").read_bytes() == b"mark"
    other = b"v 0 0 0\n"
    assert worker._materialize(root, [("/home/u/p/m.obj", hashlib.sha256(other).hexdigest(), other)],
                               ["/home/u/p"]) != tree
    assert not [p for p in (root / "trees").iterdir() if p.name.startswith(".")]  # no staging left behind


def test_the_local_cluster_has_a_worker_process_per_core_by_default_and_its_dashboard_on_loopback(monkeypatch):
    """batch.md: "without `--scheduler` on a `distributed.LocalCluster` of worker processes on this machine
    (`--workers N`, default the number of cores)" and the dashboard "on a free port of loopback"."""
    import distributed

    made = []

    class Cluster:
        def __init__(self, **kwargs):
            made.append(kwargs)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

    class Client(Cluster):
        def __init__(self, cluster):
            pass

    monkeypatch.setattr(distributed, "LocalCluster", Cluster)
    monkeypatch.setattr(distributed, "Client", Client)
    for workers, expected in ((None, os.cpu_count()), (3, 3)):
        with run._client(None, workers):
            pass
        kwargs = made.pop()
        assert (kwargs["n_workers"], kwargs["processes"]) == (expected, True)
        assert kwargs["dashboard_address"] == "127.0.0.1:0" and kwargs["host"] == "127.0.0.1"


def test_an_unreachable_scheduler_is_one_line_exit_2_and_nothing_written(tmp_path, monkeypatch, capsys):
    """batch.md: "2 when the SPEC or the command line is invalid (including an unreachable `--scheduler` ...), with
    one `error:` line and nothing written"."""
    from renderer.cli import main

    monkeypatch.chdir(tmp_path)
    write_spec(tmp_path, '[[jobs]]\nscene = "s.toml"\n')
    monkeypatch.setattr(run, "CONNECT_TIMEOUT_S", 2)
    assert main(["batch", "spec.toml", "-o", "out", "--scheduler", "tcp://127.0.0.1:1"]) == 2
    captured = capsys.readouterr()
    assert captured.err.startswith("error: command line: --scheduler tcp://127.0.0.1:1: cannot connect")
    assert captured.err.count("\n") == 1 and captured.out == ""
    assert not Path("out").exists()


# ------------------------------------------------------------------ reports.md


def test_the_diff_page_is_self_contained_and_in_the_documented_order(tmp_path, capsys):
    """reports.md: "the verdict, A, B and the heatmap with its legend, then **crops of the largest differences**
    ...; then the whole image as a flip, then the figures. Self-contained (data URIs)." and "nothing fetched"."""
    from PIL import Image

    from renderer.cli import main

    a = np.zeros((40, 48, 4), np.uint8)
    a[..., 3] = 255
    b = a.copy()
    b[10, 20, :3] = 200
    Image.fromarray(a).save(tmp_path / "a.png")
    Image.fromarray(b).save(tmp_path / "b.png")
    page = tmp_path / "d.html"
    assert main(["diff", str(tmp_path / "a.png"), str(tmp_path / "b.png"), "--html", str(page)]) == 1
    html = page.read_text()
    sources = re.findall(r'\b(?:src|href)="([^"]*)"', html)
    assert sources and all(s.startswith("data:") or s.startswith("#") for s in sources), sources
    assert not re.search(r"https?://|file:|@import|url\((?!data:)", html)
    marks = [html.index('class="verdict bad">DIFFERENT'), html.index('id="image-a"'), html.index('id="image-b"'),
             html.index('id="image-heat"'), html.index('id="crops"'), html.index('class="crop"'),
             html.index('class="flipwhole"'), html.index("<h2>Figures</h2>")]
    assert marks == sorted(marks)
    assert 'data-x="20" data-y="10"' in html  # the crop is of the one differing pixel


def test_the_compare_page_says_equivalent_or_not_equivalent_first():
    """reports.md: "`renderer compare SCENE --html OUT.html`: EQUIVALENT / NOT EQUIVALENT, the cause-colored image
    with its legend (pixels per cause), the per-stage table, ..." """
    from renderer.reports.compare_page import compare_html

    image = np.zeros((6, 8, 4), np.uint8)
    causes = np.zeros((6, 8), np.int8)
    for equivalent, verdict in ((True, "EQUIVALENT"), (False, "NOT EQUIVALENT")):
        report = {"equivalent": equivalent, "scene": "s.toml", "worst": [], "legend": {},
                  "stages": {"color": {"elements": 48, "mismatches": 0, "max_abs": 0.0, "max_ulp": 0, "causes": {}}}}
        html = compare_html(report, image, causes)
        first = re.search(r'<span class="verdict (good|bad)">([A-Z ]+)</span>', html)
        assert first.group(2) == verdict and first.group(1) == ("good" if equivalent else "bad")
        marks = [first.start(), html.index('<img class="diffimg"'), html.index('class="legend-table'),
                 html.index("<h2>Stages</h2>"), html.index("<h2>Environment</h2>")]
        assert marks == sorted(marks)
        assert ("NOT EQUIVALENT" in html) is not equivalent


@pytest.mark.unit
def test_a_diff_pages_crop_is_24_pixels_around_the_difference_enlarged_8x(tmp_path):
    """reports.md: "crops of the largest differences, bad pixels first: 24x24 pixels around each, enlarged 8x
    nearest-neighbour, so a one-pixel edge of a sub-pixel camera nudge is an 8x8 block"."""
    import base64
    import io

    from PIL import Image

    from renderer.imagediff.cli import main as diff_main

    rng = np.random.default_rng(5)
    a = rng.integers(0, 256, (80, 100, 3), dtype=np.uint8)
    b = a.copy()
    b[40, 50] ^= 0x80
    Image.fromarray(a).save(tmp_path / "a.png")
    Image.fromarray(b).save(tmp_path / "b.png")
    for threshold, verdict in (("0", 1), ("200", 0)):  # a bad pixel's spot, and the largest within tolerance
        page = tmp_path / "r.html"
        assert diff_main([str(tmp_path / "a.png"), str(tmp_path / "b.png"), "--html", str(page), "-q",
                          "--threshold", threshold]) == verdict
        text = page.read_text()
        assert "each crop is a 24x24-pixel tile at 8x" in text
        images = [np.asarray(Image.open(io.BytesIO(base64.b64decode(uri))).convert("RGB"))
                  for uri in re.findall(r"data:image/png;base64,([A-Za-z0-9+/=]+)", text)]
        crops = [im for im in images if im.shape[:2] == (24 * 8, 24 * 8)]
        assert crops and _a_window_around(crops, a, b), (threshold, [im.shape for im in images])


def _a_window_around(crops, a, b) -> bool:
    """Some crop is a 24x24 window of A or B holding pixel (50, 40), enlarged 8x nearest-neighbour."""

    def window_of(crop, image):
        small = crop[::8, ::8]
        if not np.array_equal(np.kron(small, np.ones((8, 8, 1), np.uint8)), crop):
            return None  # not nearest-neighbour blocks of 8
        return next(((y, x) for y in range(17, 41) for x in range(27, 51)
                     if np.array_equal(image[y:y + 24, x:x + 24], small)), None)

    found = [window_of(crop, image) for crop in crops for image in (a, b)]
    return any(w is not None and w[0] <= 40 < w[0] + 24 and w[1] <= 50 < w[1] + 24 for w in found)
