"""renderer/cli.py's commands as a user meets them, in process (tier: unit): the help without a command, the
options' documented defaults, the error lines of each refusal, how main() turns every kind of failure into its
exit code and one line, `--explain`'s build line, `info`, `watch --count` and an edit made during a watch's
render; and the interface itself (every option of render, watch, compare, info, batch and diff with its help, metavar
and default) against docs/cli.md's synopsis and against tests/data/cli_interface.json, so that a change to what
`--help` shows is made on purpose.

Regenerate the interface file after a deliberate change: .venv/bin/python tests/test_cli_commands.py
"""

from __future__ import annotations

import argparse
import errno
import json
import os
import re
import signal
import sys
import threading
import types
from pathlib import Path

import numpy as np
import pytest

from renderer import cli
from renderer.errors import InputError

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

ROOT = Path(__file__).resolve().parent.parent
INTERFACE = ROOT / "tests" / "data" / "cli_interface.json"
OWN_COMMANDS = ("render", "watch", "compare", "info", "batch")  # renderer/cli.py's and renderer/batching/cli.py's

SCENE = """\
[output]
width = 24
height = 16
[camera]
projection = "screen"
[[objects]]
vertices = [[0, 0, 0.5], [24, 0, 0.5], [0, 16, 0.5]]
colors = [[{red}, 0.5, 1.0], [{red}, 0.5, 1.0], [{red}, 0.5, 1.0]]
"""


@pytest.fixture
def scene(tmp_path):
    path = tmp_path / "tri.toml"
    path.write_text(SCENE.format(red=0.25))
    return path


@pytest.fixture(autouse=True)
def _no_debug(monkeypatch):
    monkeypatch.delenv("RENDERER_DEBUG", raising=False)
    monkeypatch.delenv("RENDERER_TIMEOUT", raising=False)


def main(capsys, *argv):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err.strip()


def _options(sub: argparse.ArgumentParser) -> list[dict]:
    return [{"names": list(a.option_strings) or [a.dest], "help": a.help, "metavar": a.metavar,
             "default": repr(a.default), "required": a.required,
             "choices": None if a.choices is None or isinstance(a, argparse._SubParsersAction)
             else [str(c) for c in a.choices]}
            for a in sub._actions if not isinstance(a, argparse._HelpAction)]


def diff_parser() -> argparse.ArgumentParser:
    from renderer.imagediff.cli import add_parser

    return add_parser(argparse.ArgumentParser(prog="renderer").add_subparsers())


def interface() -> dict:
    """Each of cli.py's own parsers: its options as --help shows them (names, help, metavar, default, choices)."""
    parser = cli.build_parser(None)
    commands = parser._subparsers._group_actions[0].choices
    shown = {name: _options(sub) for name, sub in [("renderer", parser)] + [(c, commands[c]) for c in OWN_COMMANDS]}
    # `renderer diff` (renderer/imagediff/cli.py, documented in docs/diff.md) as its own parser shows it.
    shown["diff"] = _options(diff_parser())
    # The commands as `renderer --help` lists them, each with its one-line summary.
    shown["commands"] = [[c.dest, c.help] for c in parser._subparsers._group_actions[0]._choices_actions]
    return shown


def test_the_interface_is_the_recorded_one():
    recorded = json.loads(INTERFACE.read_text())
    now = interface()
    for command in now:
        assert now[command] == recorded.get(command), (
            f"`renderer {command}`'s options differ from {INTERFACE.name}; if the change is meant, regenerate it "
            f"with .venv/bin/python tests/test_cli_commands.py (and say it in docs/cli.md)")
    assert set(now) == set(recorded)


def test_the_synopsis_of_docs_cli_md_names_real_options_and_the_docs_every_option():
    synopsis = (ROOT / "docs" / "cli.md").read_text().split("```", 2)[1]
    text = "\n".join(p.read_text() for p in sorted((ROOT / "docs").glob("*.md")))
    for command in OWN_COMMANDS:
        lines = re.findall(rf"^renderer {command} .*(?:\n {{10,}}.*)*", synopsis, re.M)
        assert lines, f"docs/cli.md has no synopsis of renderer {command}"
        entries = [e for e in interface()[command] if e["names"][0].startswith("-")]
        names = {n for e in entries for n in e["names"]}
        shown = set(re.findall(r"(?<![\w-])(--?[A-Za-z][\w-]*)", lines[0]))
        assert shown <= names | {"--no-progress"}, (command, shown - names)
        for entry in entries:
            assert any(re.search(rf"(?<![\w-]){re.escape(n)}(?![\w-])", text) for n in entry["names"]), \
                f"docs/ never mention renderer {command} {entry['names']}"


def test_no_command_prints_the_help_on_stdout_and_exits_2(capsys):
    code, out, err = main(capsys)
    assert code == 2 and out.startswith("usage: renderer") and err == ""
    for command in ("render", "watch", "compare", "info", "diff", "batch", "bench"):
        assert re.search(rf"^\s+{command}\s", out, re.M), command


def test_the_render_and_watch_defaults(tmp_path):
    args = cli.build_parser().parse_args(["render", "s.toml", "-o", "o.png"])
    assert (args.frames, args.orbit, args.fps, args.progress, args.png_level, args.strict, args.explain) == \
        (1, 0.0, 30.0, None, None, False, False)
    assert (args.overrides, args.defines, args.include_dirs, args.validation, args.driver) == ([], [], [], False, None)
    watch = cli.build_parser().parse_args(["watch", "s.toml", "-o", "o.png"])
    assert watch.count is None and watch.backend == "vulkan"
    assert cli.build_parser().parse_args(["info"]).json is False


def test_watch_needs_an_output(capsys):
    with pytest.raises(SystemExit) as raised:
        cli.main(["watch", "s.toml"])
    code, err = raised.value.code, capsys.readouterr().err.strip()
    assert code == 2 and err == "error: command line: watch: the following arguments are required: -o/--output"


def test_set_values_are_toml_else_strings(tmp_path):
    args = cli.build_parser().parse_args(["render", "s.toml", "-o", "o.png", "--set", "a.b=3", "--set",
                                          "objects.0.shading=blinn", "--set", " c = [1, 2.5]", "--set", "d=x=y"])
    assert args.overrides == [("a.b", 3), ("objects.0.shading", "blinn"), ("c", [1, 2.5]), ("d", "x=y")]


def test_a_set_value_nested_too_deeply_is_named_by_its_key(capsys):
    with pytest.raises(SystemExit) as raised:
        cli.main(["render", "s.toml", "-o", "o.png", "--set", " deep =" + "[" * 5000 + "]" * 5000])
    assert raised.value.code == 2
    assert capsys.readouterr().err.strip() == ("error: command line: render: argument --set: deep: the value is "
                                               "nested too deeply")


def test_an_integer_option_that_is_not_an_integer_is_named(capsys):
    with pytest.raises(SystemExit) as raised:
        cli.main(["render", "s.toml", "-o", "o.png", "--width", "wide"])
    code, err = raised.value.code, capsys.readouterr().err.strip()
    assert code == 2 and err == "error: command line: render: argument --width: 'wide' is not an integer"


def test_render_with_nothing_to_write_is_refused(capsys, scene, tmp_path):
    code, out, err = main(capsys, "render", scene)
    assert code == 2 and out == ""
    assert err == "error: command line: nothing to write: give -o OUT.png and/or --npy OUT.npy"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tri.toml"]


def test_each_output_option_is_named_in_its_refusal(capsys, scene, tmp_path):
    only_png = "only .png output is supported (use --npy for raw values)"
    code, _, err = main(capsys, "render", scene, "--edges", tmp_path / "e.jpg")
    assert code == 2 and err == f"error: --edges {tmp_path / 'e.jpg'}: {only_png}"
    code, _, err = main(capsys, "compare", scene, "--diff", tmp_path / "d.jpg")
    assert code == 2 and err == f"error: --diff {tmp_path / 'd.jpg'}: {only_png}"
    code, _, err = main(capsys, "render", scene, "--frames", "2", "-o", tmp_path / "o.png")
    assert code == 2 and err == (f"error: command line: -o {tmp_path / 'o.png'}: a sequence needs a frame-number "
                                 f"pattern such as frame_%04d.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tri.toml"]


def test_linear_depth_alone_is_written(capsys, scene, tmp_path):
    code, _, err = main(capsys, "render", scene, "--linear-depth", tmp_path / "l.npy")
    assert code == 0, err
    depth = np.load(tmp_path / "l.npy")
    assert depth.shape == (16, 24) and depth.dtype == np.float32


def test_explain_prints_the_build_and_the_render_time_in_ms(capsys, scene, tmp_path, monkeypatch):
    clock = iter([100.0, 101.5])
    monkeypatch.setattr(cli, "time", types.SimpleNamespace(perf_counter=lambda: next(clock)))
    code, out, err = main(capsys, "render", scene, "--explain")
    assert code == 0, err
    last = out.strip().splitlines()[-1]
    assert re.fullmatch(r"built: \d+ pipeline\(s\), \d+ SPIR-V module\(s\) compiled \(others from cache\); "
                        r"render 1500 ms", last), last


@pytest.mark.parametrize("messages", [["VUID-one: first"], ["VUID-one: first", "VUID-two: second"]])
def test_a_validation_message_fails_the_render_naming_the_first_and_writes_nothing(capsys, scene, tmp_path,
                                                                                 monkeypatch, messages):
    from renderer import api

    real = api.Session.render_details

    def with_messages(self, *args, **kwargs):
        image, details = real(self, *args, **kwargs)
        return image, dict(details, validation_messages=list(messages))

    monkeypatch.setattr(api.Session, "render_details", with_messages)
    code, _, err = main(capsys, "render", scene, "-o", tmp_path / "o.png")
    assert code == 1 and err == f"error: {len(messages)} validation message(s); first: VUID-one: first"
    assert not (tmp_path / "o.png").exists()


def test_main_runs_openblas_on_one_thread_unless_the_user_chose(capsys, monkeypatch):
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    assert main(capsys, "--version")[0] == 0
    assert os.environ["OPENBLAS_NUM_THREADS"] == "1"
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "3")
    assert main(capsys, "--version")[0] == 0
    assert os.environ["OPENBLAS_NUM_THREADS"] == "3"


def _failing_info(monkeypatch, exc):
    def cmd_info(args):
        raise exc

    monkeypatch.setattr(cli, "cmd_info", cmd_info)


@pytest.mark.parametrize("exc, code, line", [
    (ValueError("boom"), 1,
     "error: internal failure (ValueError: boom); rerun with RENDERER_DEBUG=1 for a traceback"),
    (PermissionError(errno.EACCES, "Permission denied"), 1,
     "error: internal failure (PermissionError: [Errno 13] Permission denied); rerun with RENDERER_DEBUG=1 for "
     "a traceback"),
    (OSError(errno.ENOSPC, "No space left on device", "out.png"), 2,
     "error: out.png: the disk is full (no space left on device); nothing was written"),
    (KeyboardInterrupt(), 130, "error: interrupted"),
    (RecursionError(), 2, "error: input nested too deeply"),
    (InputError("bad\nthing", file="command line"), 2, "error: command line: bad\\nthing"),
])
def test_every_failure_is_its_exit_code_and_one_line(capsys, monkeypatch, exc, code, line):
    _failing_info(monkeypatch, exc)
    assert main(capsys, "info") == (code, "", line)


def test_an_internal_failure_with_renderer_debug_raises(capsys, monkeypatch):
    _failing_info(monkeypatch, ValueError("boom"))
    monkeypatch.setenv("RENDERER_DEBUG", "1")
    with pytest.raises(ValueError, match="boom"):
        cli.main(["info"])


@pytest.mark.parametrize("exc, code, line", [(InputError("too slow", file="command line"), 2,
                                              "error: command line: too slow"),
                                             (KeyboardInterrupt(), 130, "error: interrupted")])
def test_a_frame_still_running_ends_the_process_at_once_with_the_errors_code(capsys, monkeypatch, exc, code, line):
    # lavapipe still runs an abandoned frame: a normal exit would wait for its threads.
    _failing_info(monkeypatch, exc)
    monkeypatch.setitem(sys.modules, "renderer.vulkan.waits", types.SimpleNamespace(abandoned=lambda: True))

    def _exit(status):
        raise SystemExit(status)

    monkeypatch.setattr(os, "_exit", _exit)
    with pytest.raises(SystemExit) as ended:
        cli.main(["info"])
    assert ended.value.code == code
    assert capsys.readouterr().err.strip() == line


def test_info_lists_every_key_aligned_and_the_project_drivers(capsys, monkeypatch):
    import renderer.drivers

    monkeypatch.setattr(renderer.drivers, "installed", lambda: {})
    code, out, _ = main(capsys, "info", "--json")
    env = json.loads(out)
    assert code == 0 and env["project_drivers"] == {} and "device" in str(env)
    code, text, _ = main(capsys, "info")
    lines = text.splitlines()
    width = max(len(k) for k in env)
    assert code == 0 and [line[:width].rstrip() for line in lines] == list(env)
    assert all(line[width:width + 2] == "  " for line in lines)
    assert lines[-1] == f"{'project_drivers':<{width}}  none (scripts/drivers.sh installs them)"
    monkeypatch.setattr(renderer.drivers, "installed", lambda: {"mesa-9.9": Path("/x/lvp_icd.json")})
    assert main(capsys, "info")[1].splitlines()[-1].endswith("  mesa-9.9 (/x/lvp_icd.json)")


def test_watch_count_renders_that_many_times_and_reports_each(capsys, scene, tmp_path):
    out = tmp_path / "o.png"
    code, text, err = main(capsys, "watch", scene, "-o", out, "--count", "1")
    assert code == 0 and err == ""
    summary = r"\w+ triangle_list lights=\d+ specular=(True|False)"
    assert re.fullmatch(rf"rendered {re.escape(str(out))} in \d+ ms  \[{summary}\]", text.strip()), text
    assert out.is_file()


def test_watch_names_the_custom_shaders_of_each_pipeline(capsys, tmp_path):
    """cli.md: watch prints the pipeline variant of each render; a pipeline of custom shaders is named by them."""
    (tmp_path / "m.vert").write_text("void main() { gl_Position = vec4(position.xy / vec2(12.0, 8.0) - 1.0, "
                                     "0.5, 1.0); world_position = position; world_normal = vec3(0.0, 0.0, 1.0); "
                                     "vertex_color = vec4(1.0); }\n")
    (tmp_path / "m.frag").write_text("void main() { out_color = vec4(0.25, 0.5, 1.0, 1.0); }\n")
    scene = tmp_path / "tri.toml"
    scene.write_text(SCENE.format(red=0.25) + 'vertex = "m.vert"\nfragment = "m.frag"\n')
    out = tmp_path / "o.png"
    code, text, err = main(capsys, "watch", scene, "-o", out, "--count", "1")
    assert code == 0 and err == "", err
    summary = r"\w+ m\.vert m\.frag triangle_list lights=\d+ specular=(True|False)"
    assert re.fullmatch(rf"rendered {re.escape(str(out))} in \d+ ms  \[{summary}\]", text.strip()), text


def test_every_command_that_takes_driver_selects_it_before_anything_else(capsys, tmp_path):
    """cli.md: `--driver` (render, watch, compare, bench, info, batch, calibrate) chooses the driver; an unknown
    one is one line and exit 2 before the command reads anything (the scene and the SPEC named here do not
    exist)."""
    commands = cli.build_parser(None)._subparsers._group_actions[0].choices
    taking = {name for name, sub in commands.items() if any("--driver" in a.option_strings for a in sub._actions)}
    listed = re.search(r"`--driver system\|mesa-25\.0\|ICD\.json` \(([^)]+)\)", (ROOT / "docs" / "cli.md").read_text())
    assert taking == set(listed.group(1).split(", ")) == {"render", "watch", "compare", "bench", "info", "batch",
                                                          "calibrate"}
    missing = tmp_path / "none.toml"
    argv = {"render": [missing, "-o", tmp_path / "o.png"], "watch": [missing, "-o", tmp_path / "o.png"],
            "compare": [missing], "bench": [], "info": [], "batch": [missing, "-o", tmp_path / "out"],
            "calibrate": ["--json", tmp_path / "o.json"]}
    for name in sorted(taking):
        code, out, err = main(capsys, name, *argv[name], "--driver", "no-such-driver")
        assert (code, out) == (2, ""), (name, err)
        assert err.startswith("error: command line: --driver: 'no-such-driver' is neither a driver name"), (name, err)
    assert sorted(p.name for p in tmp_path.iterdir()) == []


@pytest.mark.parametrize(("command", "option", "name", "said"), [
    ("render", "-o", "o.jpg", "only .png output is supported (use --npy for raw values)"),
    ("render", "--npy", "o.png", "the file name must end in .npy"),
    ("render", "--edges", "e.npy", "only .png output is supported (use --npy for raw values)"),
    ("watch", "-o", "o.jpg", "only .png output is supported (use --npy for raw values)"),
    ("watch", "-o", "nowhere/o.png", "directory {dir}/nowhere does not exist"),
    ("compare", "--report", "r.txt", "the file name must end in .json"),
    ("compare", "--diff", "d.npy", "only .png output is supported (use --npy for raw values)"),
])
def test_an_output_refused_is_named_by_its_option(capsys, scene, tmp_path, command, option, name, said):
    """cli.md: bad input is one line naming the key, here the option and the path given to it; nothing is
    written."""
    extra = ["-o", tmp_path / "ok.png"] if command == "render" and option != "-o" else []
    extra += ["--count", "1"] if command == "watch" else []  # an output let through: one render, not forever
    path = tmp_path / name
    code, out, err = main(capsys, command, scene, *extra, option, path)
    assert (code, err) == (2, f"error: {option} {path}: {said.format(dir=tmp_path)}")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tri.toml"]


MESH = "v 0 0 0.5\nv 24 0 0.5\nv 0 16 0.5\nf 1 2 3\n"


def _watch_twice(capsys, scene, out):
    """`renderer watch --count 2` in process, under a watchdog: a watcher that never sees its second change
    is interrupted (exit 130) after a minute instead of hanging the suite."""
    watchdog = threading.Timer(60.0, lambda: os.kill(os.getpid(), signal.SIGINT))
    watchdog.start()
    try:
        return main(capsys, "watch", scene, "-o", out, "--count", "2")
    finally:
        watchdog.cancel()


@pytest.mark.parametrize("edited", ["scene", "mesh"])
def test_an_edit_made_while_watch_renders_is_rendered_next(capsys, tmp_path, monkeypatch, edited):
    # The edit lands after the files were read and before the watcher is armed: only the signatures taken as
    # the render read them can see it, for the scene and for every file it names. Without them watch would wait
    # for a change that already happened (the watchdog's SIGINT then ends it with 130).
    scene, mesh, out = tmp_path / "s.toml", tmp_path / "tri.obj", tmp_path / "o.png"
    mesh.write_text(MESH)
    scene.write_text("[output]\nwidth = 24\nheight = 16\n[camera]\nprojection = 'screen'\n"
                     "[[objects]]\nmesh = 'tri.obj'\nshading = 'unlit'\n")
    real = cli._checked_render
    calls = []

    def render_then_edit(session, loaded, outputs=None):
        result = real(session, loaded, outputs)
        if not calls:
            if edited == "scene":
                scene.write_text(scene.read_text() + "[[objects]]\nmesh = 'tri.obj'\nshading = 'unlit'\n")
            else:
                mesh.write_text(MESH.replace("v 24 0 0.5", "v 12.5 0 0.5"))  # a new size too, not only a new mtime
        calls.append(loaded)
        return result

    monkeypatch.setattr(cli, "_checked_render", render_then_edit)
    code, text, err = _watch_twice(capsys, scene, out)
    assert code == 0, err
    assert len(text.strip().splitlines()) == 2 and len(calls) == 2
    if edited == "scene":
        assert len(calls[1].objects) == 2
    else:
        assert np.asarray(calls[1].objects[0].mesh.positions)[1, 0] == 12.5


@pytest.mark.parametrize("edited", ["wood.png", "ramp.png", "m.frag", "w.vert", "inc.glsl", "m_twin.py"])
def test_watch_renders_again_when_any_file_the_scene_reads_changes(capsys, tmp_path, monkeypatch, edited):
    """cli.md: "`watch`: renders, then re-renders whenever the scene, a mesh file, a custom shader, anything a
    shader `#include`s, or a twin changes": a file of each kind (and a texture file of each use) edited after
    the first render; a watcher that missed it is interrupted by the watchdog (exit 130)."""
    from test_reliability import every_kind_scene

    scene, out = every_kind_scene(tmp_path), tmp_path / "o.png"
    real = cli._checked_render
    calls = []

    def render_then_edit(session, loaded, outputs=None):
        result = real(session, loaded, outputs)
        if not calls:
            path = tmp_path / edited
            if path.suffix == ".png":
                from PIL import Image

                Image.fromarray(np.full((3, 3, 3), 10, np.uint8)).save(path)
            else:
                path.write_text(path.read_text() + "\n// edited\n" if path.suffix != ".py" else
                                path.read_text() + "\n# edited\n")
        calls.append(loaded)
        return result

    monkeypatch.setattr(cli, "_checked_render", render_then_edit)
    code, text, err = _watch_twice(capsys, scene, out)
    assert code == 0 and len(calls) == 2, err


def test_watch_ignores_a_file_the_scene_does_not_use(capsys, scene, tmp_path, monkeypatch):
    # Another file written in the scene's folder once the watcher is armed (its first value) is no change; an
    # edit of the scene eight watcher steps later is, and is what the second render shows.
    import watchfiles

    real_watch, out = watchfiles.watch, tmp_path / "o.png"
    rendered = []
    real = cli._checked_render
    monkeypatch.setattr(cli, "_checked_render", lambda *a, **k: rendered.append(a[1]) or real(*a, **k))

    def watch(*args, **kwargs):
        for step, changes in enumerate(real_watch(*args, **kwargs)):
            if step == 0:
                (tmp_path / "notes.txt").write_text("not a scene file\n")
            elif step == 8:
                scene.write_text(SCENE.format(red=1.0))
            yield changes

    monkeypatch.setattr(watchfiles, "watch", watch)
    code, _, err = _watch_twice(capsys, scene, out)
    assert code == 0, err
    assert [float(r.objects[0].mesh.colors[0][0]) for r in rendered] == [0.25, 1.0]


if __name__ == "__main__":
    INTERFACE.parent.mkdir(parents=True, exist_ok=True)
    INTERFACE.write_text(json.dumps(interface(), indent=1) + "\n")
    print(f"wrote {INTERFACE}")


def test_watch_names_each_pipeline_of_the_render(capsys, tmp_path):
    # Two objects of two shadings are two pipelines: the line names each, as for one.
    path = tmp_path / "two.toml"
    path.write_text(SCENE.format(red=0.25) + "[[objects]]\nvertices = [[0, 0, 0.5], [8, 0, 0.5], [0, 8, 0.5]]\n")
    out = tmp_path / "o.png"
    code, text, err = main(capsys, "watch", path, "-o", out, "--count", "1")
    assert code == 0 and err == ""
    summary = r"unlit triangle_list lights=0 specular=False"
    assert re.fullmatch(rf"rendered {re.escape(str(out))} in \d+ ms  \[{summary}; {summary}\]", text.strip()), text


def test_render_edges_writes_the_edge_mask_of_its_render(capsys, scene, tmp_path):
    # docs/cli.md: --edges writes the mask of pixels where two correct rasterizers may differ, white on black,
    # for `renderer diff --mask`: the API's edge_mask of the same scene.
    from PIL import Image

    from renderer.edges import edge_mask
    from renderer.scene import load_scene

    scene.write_text(SCENE.format(red=0.25).replace("[[0, 0, 0.5], [24, 0, 0.5], [0, 16, 0.5]]",
                                                    "[[2.3, 1.7, 0.5], [20.6, 3.1, 0.5], [5.2, 14.8, 0.5]]"))
    code, _, err = main(capsys, "render", scene, "-o", tmp_path / "a.png", "--edges", tmp_path / "e.png")
    assert code == 0, err
    mask = edge_mask(load_scene(str(scene)))
    assert mask.any() and not mask.all()
    written = np.asarray(Image.open(tmp_path / "e.png").convert("RGBA"))
    expected = np.dstack([np.where(mask, 255, 0)] * 3 + [np.full(mask.shape, 255)])
    assert np.array_equal(written, expected)


def test_precision_sets_the_scenes_precision(capsys, scene, tmp_path):
    # docs/cli.md, "Precision": `[render] precision` (or `--precision`).
    for precision in ("fp16", "fp64"):
        code, text, err = main(capsys, "render", scene, "-o", tmp_path / "a.png", "--precision", precision,
                               "--explain")
        assert code == 0, err
        assert f" precision={precision}\n" in text.split("pipeline:")[0] + "\n", text


def test_compare_writes_its_report_and_html_each_alone(capsys, scene, tmp_path):
    report, html = tmp_path / "r.json", tmp_path / "r.html"
    code, text, err = main(capsys, "compare", scene, "--report", report)
    assert code == 0, err
    assert json.loads(report.read_text())["scene"] == str(scene) and not html.exists()
    report.unlink()
    code, text, err = main(capsys, "compare", scene, "--html", html)
    assert code == 0, err
    assert html.read_text().startswith("<!DOCTYPE html>") and not report.exists()


def test_compare_refuses_a_scene_it_cannot_judge(capsys, scene, tmp_path):
    # docs/cli.md: compare judges fp32 scenes; docs/batch.md: it refuses fp16, fp64 and a scene without objects.
    for precision in ("fp16", "fp64"):  # each precision it does not judge, not only the first
        code, _, err = main(capsys, "compare", scene, "--set", f"render.precision={precision}")
        assert (code, err) == (2, f"error: {scene}: render.precision: compare judges fp32 scenes; for {precision} "
                                  "use renderer bench --ladder")
    code, _, err = main(capsys, "compare", scene, "--set", "render.precision=fp32")
    assert code == 0, err
    empty = tmp_path / "empty.toml"
    empty.write_text(SCENE.split("[[objects]]")[0])
    code, _, err = main(capsys, "compare", empty)
    assert (code, err) == (2, f"error: {empty}: the scene has no objects: nothing to compare")


def test_frames_write_one_png_a_frame_by_the_pattern(capsys, scene, tmp_path):
    # docs/cli.md: `--frames N --orbit DEGREES -o out/frame_%04d.png`; every frame bit-identical to a render.
    from PIL import Image

    code, _, err = main(capsys, "render", scene, "--frames", "3", "-o", tmp_path / "f_%02d.png")
    assert code == 0, err
    assert sorted(p.name for p in tmp_path.glob("f_*.png")) == ["f_00.png", "f_01.png", "f_02.png"]
    assert main(capsys, "render", scene, "-o", tmp_path / "one.png")[0] == 0
    single = np.asarray(Image.open(tmp_path / "one.png"))
    for n in range(3):
        assert np.array_equal(np.asarray(Image.open(tmp_path / f"f_{n:02d}.png")), single)


def test_the_help_lists_the_same_commands_whatever_command_follows():
    # The heavy parsers (diff, bench) are built only when asked for; the help lists them the same either way.
    def listed(argv):
        return [[c.dest, c.help] for c in cli.build_parser(argv)._subparsers._group_actions[0]._choices_actions]

    every = listed(None)
    for command in ("render", "diff", "bench", "info"):
        assert listed([command]) == every, command


def test_python_m_renderer_cli_is_the_renderer_command():
    import subprocess

    runs = [subprocess.run([sys.executable, "-m", module, "--version"], capture_output=True, text=True, cwd=ROOT,
                           timeout=60) for module in ("renderer", "renderer.cli")]
    assert runs[0].returncode == 0 and runs[0].stdout.startswith("renderer ")
    assert [(r.returncode, r.stdout) for r in runs[1:]] == [(runs[0].returncode, runs[0].stdout)]
