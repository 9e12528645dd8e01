"""renderer batch's SPEC and input contract, without a cluster but for the last test (tier: unit):
docs/batch.md's defaults of a job (one frame, no orbit, 30 fps), `frames` and `[limits] jobs` at their
boundaries, job names from swept values (the key's last name, a trailing index joined on; numbered at the width
of the largest number when two would read the same), the refusals' lines, and what a job ships to a worker:
every shader the scene names (in [shaders] and per object), what they #include, and absolute paths by their key
path; batch.json marked incomplete while jobs complete."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from renderer.batching.inputs import InputGatherer
from renderer.batching.spec import load_spec
from renderer.errors import InputError
from tests.conftest import image_size

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

VALIDATION = os.environ.get("RENDERER_VALIDATION", "1") != "0"

SCENE = """\
[output]
width = 8
height = 8
[camera]
projection = "screen"
[[objects]]
vertices = [[0, 0, 0.5], [8, 0, 0.5], [0, 8, 0.5]]
"""


@pytest.fixture
def spec(tmp_path):
    (tmp_path / "s.toml").write_text(SCENE)

    def write(text: str) -> Path:
        path = tmp_path / "spec.toml"
        path.write_text(text)
        return path

    return write


def refusal(path: Path) -> str:
    with pytest.raises(InputError) as info:
        load_spec(path)
    return str(info.value)


def test_a_job_renders_one_frame_with_no_orbit_at_30_fps(spec):
    (job,) = load_spec(spec('[[jobs]]\nscene = "s.toml"\n'))
    assert (job.id, job.frame, job.frames, job.orbit, job.fps, job.outputs) == ("s", None, 1, 0.0, 30.0, ())
    jobs = load_spec(spec('[[jobs]]\nscene = "s.toml"\nframes = 2\norbit = 90.0\nfps = 24.0\n'))
    assert [(j.id, j.frame, j.frames, j.orbit, j.fps) for j in jobs] == [("s_0000", 0, 2, 90.0, 24.0),
                                                                          ("s_0001", 1, 2, 90.0, 24.0)]


def test_frames_from_one(spec):
    (job,) = load_spec(spec('[[jobs]]\nscene = "s.toml"\nframes = 1\n'))
    assert (job.id, job.frame, job.frames) == ("s_0000", 0, 1)
    path = spec('[[jobs]]\nscene = "s.toml"\nframes = 0\n')
    assert refusal(path) == f"{path}:3: jobs[0].frames: must be >= 1, got 0"


def test_the_job_limit_holds_at_its_value(spec):
    sweep = '[[jobs]]\nscene = "s.toml"\nsweep = { "materials.0.shininess" = [1, 2, 3] }\n'
    assert len(load_spec(spec(f"[limits]\njobs = 3\n{sweep}"))) == 3
    path = spec(f"[limits]\njobs = 2\n{sweep}")
    assert refusal(path) == (f"{path}:5: jobs[0].sweep: the SPEC expands to 3 jobs, over the limit of 2 "
                             "(raise it with [limits] jobs = N)")
    frames = '[limits]\njobs = 4\n[[jobs]]\nscene = "s.toml"\nframes = 4\n'
    assert len(load_spec(spec(frames))) == 4
    path = spec(frames.replace("jobs = 4", "jobs = 3"))
    assert refusal(path) == (f"{path}:5: jobs[0].frames: the SPEC expands to 4 jobs, over the limit of 3 "
                             "(raise it with [limits] jobs = N)")


def test_swept_jobs_are_named_by_the_keys_last_name_and_value(spec):
    jobs = load_spec(spec('[[jobs]]\nscene = "s.toml"\nsweep = { "camera.eye.2" = [1, 2.0], '
                          '"materials.0.shininess" = [8] }\n'))
    assert [j.id for j in jobs] == ["s_eye2-1_shininess-8", "s_eye2-2_shininess-8"]
    assert jobs[1].overrides == {"camera.eye.2": 2.0, "materials.0.shininess": 8}



def test_a_swept_string_keeps_letters_digits_and_dot_underscore_plus_minus_in_its_id(spec):
    # docs/batch.md: "a string with any character but letters, digits and `._+-` as `_`", over every
    # printable ASCII character (one job each, so ids that read the same are not numbered instead).
    chars = [chr(c) for c in range(32, 127) if chr(c) != "'"]  # a TOML literal string holds any but '
    jobs = "".join(f"[[jobs]]\nname = \"j{i}\"\nscene = \"s.toml\"\nsweep = {{ \"objects.0.shading\" = ['a{c}b'] }}\n"
                   for i, c in enumerate(chars))
    kept = set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789._+-")
    assert [j.id for j in load_spec(spec(jobs))] == [f"j{i}_shading-a{c if c in kept else '_'}b"
                                                    for i, c in enumerate(chars)]

def test_values_that_read_the_same_number_the_jobs_at_one_width(spec):
    values = ", ".join(["1", "1.0"] + [str(v) for v in range(2, 11)])  # 11 jobs: 00 to 10
    jobs = load_spec(spec(f'[[jobs]]\nscene = "s.toml"\nsweep = {{ "materials.0.shininess" = [{values}] }}\n'))
    assert [j.id for j in jobs] == [f"s_{n:02d}" for n in range(11)]


def test_a_misspelled_output_names_the_one_meant(spec):
    """cli.md: a misspelled choice names the closest one. Each of a job's outputs, misspelled by one edit (a
    letter added, dropped, changed, two swapped; drawn with a fresh seed), is refused at its line with the
    outputs there are and the one it misspells."""
    import random
    import string

    from renderer.outputs import OUTPUT_FILES

    seed = random.getrandbits(32)
    rng = random.Random(seed)
    for name in OUTPUT_FILES:
        for _ in range(4):
            i = rng.randrange(len(name))
            letter = rng.choice(string.ascii_lowercase)
            typo = rng.choice([name[:i] + letter + name[i:], name[:i] + name[i + 1:], name[:i] + letter + name[i + 1:],
                               name[:i] + name[i + 1:i + 2] + name[i] + name[i + 2:]])
            if typo in OUTPUT_FILES:
                continue
            path = spec(f'[[jobs]]\nscene = "s.toml"\noutputs = ["{typo}"]\n')
            assert refusal(path) == (f"{path}:3: jobs[0].outputs[0]: '{typo}' is not one of "
                                     f"{', '.join(OUTPUT_FILES)} (did you mean '{name}'?)"), seed


def test_a_spec_that_is_not_there_is_named(tmp_path):
    missing = tmp_path / "nope.toml"
    assert refusal(missing) == f"{missing}: SPEC file not found"


def test_a_scene_that_is_a_folder_is_refused_at_its_line(spec, tmp_path):
    (tmp_path / "dir.toml").mkdir()
    path = spec('[[jobs]]\nscene = "dir.toml"\n')
    assert refusal(path) == f"{path}:2: jobs[0].scene: dir.toml: a directory, not a regular file"


def test_a_job_ships_every_shader_the_scene_names_and_their_includes(tmp_path):
    lib = tmp_path / "lib"
    lib.mkdir()
    (lib / "common.glsl").write_text("float shade() { return 1.0; }\n")
    for name in ("v.vert", "f.frag", "obj.frag"):
        (tmp_path / name).write_text('#version 450\n #  include "common.glsl"\nvoid main() {}\n')
    (tmp_path / "twin.py").write_text("")
    scene = tmp_path / "s.toml"
    scene.write_text(f'[shaders]\nvertex = "v.vert"\nfragment = "f.frag"\ntwin = "twin.py"\ninclude = ["lib"]\n'
                     f'{SCENE}fragment = "{tmp_path / "obj.frag"}"\n')
    (job,) = load_spec(_spec_for(tmp_path, scene))
    bundle = InputGatherer().bundle(job)
    shipped = {Path(p).name for p, _ in bundle.files}
    assert shipped == {"v.vert", "f.frag", "twin.py", "obj.frag", "common.glsl"}
    assert bundle.absolute_keys == (("objects.0.fragment", str(tmp_path / "obj.frag")),)
    assert str(lib) in bundle.dirs


def _spec_for(folder: Path, scene: Path) -> Path:
    path = folder / "spec.toml"
    path.write_text(f'[[jobs]]\nscene = "{scene.name}"\n')
    return path


def test_batch_json_says_incomplete_until_the_last_job_is_in(spec, tmp_path, monkeypatch):
    # docs/batch.md, "Streaming": batch.json is rewritten while jobs complete; only the final one is complete.
    import renderer
    from renderer.batching import run

    written = []
    real = run.write_text_atomic

    def spy(path, text):
        written.append(json.loads(text)["summary"])
        return real(path, text)

    monkeypatch.setattr(run, "write_text_atomic", spy)
    monkeypatch.setattr(run, "WRITE_INTERVAL_S", 0.0)  # a write after every job
    path = spec('[[jobs]]\nscene = "s.toml"\nsweep = { "output.width" = [4, 5, 6] }\n')
    records = renderer.batch(str(path), tmp_path / "out", workers=1, validation=VALIDATION)
    assert [r["status"] for r in records] == ["ok"] * 3
    *during, final = written
    assert during and all(s["complete"] is False for s in during) and during[0]["pending"] == 2
    assert "complete" not in final and final["pending"] == 0 and final["ok"] == 3



def test_an_interrupted_batch_leaves_the_jobs_done_and_the_time_so_far(spec, tmp_path, monkeypatch):
    # docs/batch.md, "Streaming": an interrupted batch (Ctrl-C) leaves a batch.json of the jobs done, with
    # "complete": false in its summary, whose seconds are the batch's wall time up to then.
    import time

    import renderer
    from renderer.batching import run

    written = []
    real = run.write_bytes_atomic

    def interrupted_at_the_second_png(path, data):
        if written:
            raise KeyboardInterrupt
        written.append(path)
        return real(path, data)

    monkeypatch.setattr(run, "write_bytes_atomic", interrupted_at_the_second_png)
    path = spec('[[jobs]]\nscene = "s.toml"\nsweep = { "output.width" = [4, 5, 6] }\n')
    start = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        renderer.batch(str(path), tmp_path / "out", workers=1, validation=VALIDATION)
    elapsed = time.perf_counter() - start
    left = json.loads((tmp_path / "out" / "batch.json").read_text())
    assert [r["id"] for r in left["jobs"]] == [Path(written[0]).stem] and left["jobs"][0]["status"] == "ok"
    summary = left["summary"]
    assert summary["complete"] is False and (summary["jobs"], summary["ok"], summary["pending"]) == (3, 1, 2)
    assert 0 < summary["seconds"] <= elapsed


def test_every_file_a_batch_writes_is_written_atomically(spec, tmp_path, monkeypatch):
    # docs/batch.md, "Streaming": each PNG (and each further output) a temporary renamed into place, and
    # batch.json rewritten atomically: every file in OUTDIR arrived through the atomic writers.
    import renderer
    from renderer.batching import run

    written = set()

    def spied(real):
        def spy(path, data):
            written.add(Path(path).name)
            return real(path, data)
        return spy

    monkeypatch.setattr(run, "write_bytes_atomic", spied(run.write_bytes_atomic))
    monkeypatch.setattr(run, "write_text_atomic", spied(run.write_text_atomic))
    path = spec('[[jobs]]\nscene = "s.toml"\noutputs = ["depth"]\nsweep = { "output.width" = [4, 5] }\n')
    records = renderer.batch(str(path), tmp_path / "out", workers=1, validation=VALIDATION)
    assert [r["status"] for r in records] == ["ok"] * 2
    on_disk = {p.name for p in (tmp_path / "out").iterdir() if p.name != "dask.log"}
    assert {"s_width-4.png", "s_width-5.png", "batch.json"} <= on_disk
    assert on_disk == written


def test_a_swept_boolean_reads_true_or_false_in_the_job_id(spec):
    # docs/batch.md: a swept value in an id is written as written, true/false for booleans.
    jobs = load_spec(spec('[[jobs]]\nscene = "s.toml"\nsweep = { "render.depth_test" = [true, false] }\n'))
    assert [j.id for j in jobs] == ["s_depth_test-true", "s_depth_test-false"]


def test_a_python_job_value_of_no_toml_type_is_named_by_its_path(spec):
    import renderer

    path = str(spec('[[jobs]]\nscene = "s.toml"\n').parent / "s.toml")
    with pytest.raises(TypeError) as info:
        renderer.batch([{"scene": path, "sweep": {"camera.fov_y": [30, object()]}}])
    assert str(info.value).endswith(": jobs[0].sweep.camera.fov_y[1]: must be a number, a string, a boolean, an "
                                    "array or a table, not object"), info.value


def test_the_size_options_apply_to_every_job_over_the_specs(spec, tmp_path):
    # docs/batch.md: --width, --height and --samples (width=, height=, samples= from Python) apply to every
    # job and win over the SPEC's.
    import renderer

    path = spec('[[jobs]]\nscene = "s.toml"\nwidth = 4\nheight = 5\n[[jobs]]\nscene = "s.toml"\nname = "t"\n')
    records = renderer.batch(str(path), tmp_path / "out", workers=1, validation=VALIDATION, width=6, height=3)

    assert [(r["id"], r["status"], image_size(r["path"])) for r in records] == [("s", "ok", (6, 3)),
                                                                                      ("t", "ok", (6, 3))]


def test_resume_renders_again_a_job_whose_recorded_outputs_are_not_records(spec, tmp_path):
    # docs/batch.md, --resume: a job is skipped only when batch.json holds its outputs' files and sha256s.
    import renderer

    path = str(spec('[[jobs]]\nscene = "s.toml"\noutputs = ["depth"]\n'))
    out = tmp_path / "out"
    assert renderer.batch(path, out, workers=1, validation=VALIDATION)[0]["status"] == "ok"
    record = json.loads((out / "batch.json").read_text())
    assert renderer.batch(path, out, workers=1, validation=VALIDATION, resume=True)[0].get("skipped") is True
    record["jobs"][0]["outputs"] = {key: "damaged" for key in record["jobs"][0]["outputs"]}
    (out / "batch.json").write_text(json.dumps(record))
    again = renderer.batch(path, out, workers=1, validation=VALIDATION, resume=True)[0]
    assert again["status"] == "ok" and "skipped" not in again


def test_a_swept_entry_of_a_list_is_named_by_the_list_and_its_index(spec):
    # docs/batch.md: the key path's last name with a trailing index joined on, also when the list is the
    # only name (a whole light swept).
    jobs = load_spec(spec('[[jobs]]\nscene = "s.toml"\nsweep = { "lights.0" = [{ type = "point", '
                          'position = [1, 2, 3] }] }\n'))
    assert [j.id.split("-")[0] for j in jobs] == ["s_lights0"]


def test_a_workers_validation_messages_fail_its_job_as_render_says_it():
    # docs/batch.md: --validation on the workers, any message fails the job, as render --validation does
    # (tests/test_cli_commands.py: "N validation message(s); first: FIRST").
    from renderer.batching import worker
    from renderer.errors import RenderError

    worker._refuse_validation_messages([])
    with pytest.raises(RenderError) as info:
        worker._refuse_validation_messages(["VUID-one: first", "VUID-two: second"])
    assert str(info.value) == "2 validation message(s); first: VUID-one: first"

def test_the_python_options_of_the_wrong_type_are_named(spec):
    import renderer

    path = str(spec('[[jobs]]\nscene = "s.toml"\n'))
    for kwargs, said in (({"outdir": 5}, "outdir: must be a string or a path, not int"),
                         ({"scheduler": 3}, "scheduler: must be a string, not int"),
                         ({"resume": "yes"}, "resume: must be True or False, not str"),
                         ({"workers": 1.5}, "workers: must be an integer, not float")):
        with pytest.raises(TypeError) as info:
            renderer.batch(path, **kwargs)
        assert str(info.value).endswith(said), info.value


def _batch_error_is_the_render_error(capsys, tmp_path, monkeypatch, scene: str, named: str):
    """spec.toml's one job (`scene`) fails in batch with the very line `renderer render` gives, naming `named`
    and not the folder the worker copied the inputs to."""
    import renderer
    from renderer import cli

    monkeypatch.chdir(tmp_path)
    assert cli.main(["render", scene, "-o", "o.png"]) == 2
    line = capsys.readouterr().err.strip()
    assert named in line and str(tmp_path) not in line
    (record,) = renderer.batch("spec.toml", "out", workers=1, validation=VALIDATION)
    assert record["status"] == "error" and record["error"] == line, (record["error"], line)


def test_a_failed_jobs_line_is_render_s_for_a_scene_beside_the_spec(tmp_path, monkeypatch, capsys):
    # The worker renders a copy of the inputs; the line names the files as the user's `renderer render` does.
    (tmp_path / "s.toml").write_text(SCENE.replace("vertices = [[0, 0, 0.5], [8, 0, 0.5], [0, 8, 0.5]]",
                                                   'mesh = "gone.obj"'))
    (tmp_path / "spec.toml").write_text('[[jobs]]\nscene = "s.toml"\n')
    _batch_error_is_the_render_error(capsys, tmp_path, monkeypatch, "s.toml", "gone.obj")


def test_the_first_argument_of_batch_must_be_a_spec_or_job_tables():
    import renderer

    with pytest.raises(TypeError) as info:
        renderer.batch(5)
    assert str(info.value).endswith("spec_or_jobs: must be a SPEC file's path or a list of job tables (dicts), not int")


def test_a_size_given_twice_names_where_else_it_is_set(spec):
    for table in ("set", "sweep"):
        value = "[4]" if table == "sweep" else "4"
        path = spec(f'[[jobs]]\nscene = "s.toml"\n{table} = {{ "output.width" = {value} }}\nwidth = 4\n')
        assert refusal(path) == f"{path}:4: jobs[0].width: the job sets output.width in `{table}` too; keep one"


def test_a_job_name_that_is_not_a_file_name_is_refused_at_its_key(spec):
    path = spec('[[jobs]]\nscene = "s.toml"\nname = "a/b"\n')
    assert refusal(path) == f"{path}:3: jobs[0].name: 'a/b' is not a file name (no '/', not starting with '.')"


def test_nested_tables_in_set_are_key_paths(spec):
    (job,) = load_spec(spec('[[jobs]]\nscene = "s.toml"\n[jobs.set]\noutput = { width = 6 }\n'
                            'materials.0.shininess = 8\n'))
    assert job.overrides == {"output.width": 6, "materials.0.shininess": 8}


def test_a_texture_file_is_shipped_with_its_job(tmp_path):
    from PIL import Image

    Image.new("RGB", (2, 2)).save(tmp_path / "t.png")
    scene = tmp_path / "s.toml"
    scene.write_text(SCENE + '[[textures]]\nname = "t"\nfile = "t.png"\n')
    (job,) = load_spec(_spec_for(tmp_path, scene))
    assert {Path(p).name for p, _ in InputGatherer().bundle(job).files} == {"t.png"}


def test_the_dashboard_line_says_where_it_is_or_what_it_needs(monkeypatch):
    import importlib.util
    import types

    from renderer.batching import run

    client = types.SimpleNamespace(dashboard_link="http://127.0.0.1:4321/status")
    real = importlib.util.find_spec
    for bokeh in (True, False):
        monkeypatch.setattr(importlib.util, "find_spec",
                            lambda name, *a, bokeh=bokeh: (object() if bokeh else None) if name == "bokeh"
                            else real(name, *a))
        assert run._dashboard_line(client, None) == ("dask dashboard: http://127.0.0.1:4321/status" if bokeh else
                                                     "dask dashboard: none (pip install 'bokeh>=3.1' for Dask's "
                                                     "dashboard)")
    assert run._dashboard_line(client, "tcp://h:8786") == ("dask cluster: tcp://h:8786 (its dashboard, if it serves "
                                                           "one, is the scheduler's)")


def test_resume_renders_again_a_job_whose_output_file_was_changed(spec, tmp_path):
    # docs/batch.md, --resume: a job is skipped only while every file it wrote still has its recorded sha256.
    import renderer

    path = str(spec('[[jobs]]\nscene = "s.toml"\noutputs = ["depth"]\n'))
    out = tmp_path / "out"
    (first,) = renderer.batch(path, out, workers=1, validation=VALIDATION)
    depth = out / first["outputs"]["depth"]["file"]
    kept = depth.read_bytes()
    (again,) = renderer.batch(path, out, workers=1, resume=True, validation=VALIDATION)
    assert again.get("skipped")
    depth.write_bytes(kept[:-4] + b"\0\0\0\0" if kept[-4:] != b"\0\0\0\0" else kept[:-4] + b"\1\1\1\1")
    (redone,) = renderer.batch(path, out, workers=1, resume=True, validation=VALIDATION)
    assert not redone.get("skipped") and depth.read_bytes() == kept


def test_a_failed_jobs_line_names_a_file_outside_the_scenes_folder_as_render_does(tmp_path, monkeypatch, capsys):
    (tmp_path / "shaders").mkdir()
    (tmp_path / "shaders" / "bad.frag").write_text("void main() {\n    out_color = vec4(nope, 1.0);\n}\n")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "s.toml").write_text(SCENE + 'fragment = "../shaders/bad.frag"\n')
    (tmp_path / "spec.toml").write_text('[[jobs]]\nscene = "sub/s.toml"\n')
    _batch_error_is_the_render_error(capsys, tmp_path, monkeypatch, "sub/s.toml", "bad.frag:2")


@pytest.mark.parametrize("name", ["n" * 200, "é" * 100, "n" * 199 + "é"])
def test_a_job_id_passing_200_bytes_is_shortened_and_one_of_200_is_not(spec, name):
    """docs/reliability.md: a job whose output name would pass 200 bytes is shortened to its start and a hash
    of the whole name; one of 200 bytes or fewer keeps its name."""
    fits = len(name.encode()) <= 200
    (job,) = load_spec(spec(f'[[jobs]]\nscene = "s.toml"\nname = "{name}"\n'))
    if fits:
        assert job.id == name
    else:
        head, _, digest = job.id.rpartition("-")
        assert len(job.id.encode()) <= 200 and name.startswith(head) and len(digest) == 16
        assert set(digest) <= set("0123456789abcdef") and len(head) > 150
    (longer,) = load_spec(spec(f'[[jobs]]\nscene = "s.toml"\nname = "{name}x"\n'))
    head, _, digest = longer.id.rpartition("-")
    assert len(longer.id.encode()) <= 200 and (name + "x").startswith(head) and len(digest) == 16
    assert longer.id != job.id  # the hash is of the whole name
