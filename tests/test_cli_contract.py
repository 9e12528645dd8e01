"""The command line's documented defaults and bounds, each read from docs/cli.md and checked against what the
options do (tier: unit): --timeout and RENDERER_TIMEOUT, a bare -D NAME, --png-level, the size options,
--backend, the SPIR-V cache's cap and folder, the sequence options' bounds, RENDERER_DEBUG and numpy's warnings."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

from renderer import cli, deadline
from renderer.errors import InputError

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

ROOT = Path(__file__).resolve().parent.parent
CLI_DOC = (ROOT / "docs" / "cli.md").read_text()


def parse(*argv):
    return cli.build_parser().parse_args([str(a) for a in argv])


def documented(pattern: str) -> str:
    match = re.search(pattern, CLI_DOC)
    assert match, f"docs/cli.md no longer says {pattern!r}"
    return match.group(1)


@pytest.fixture(autouse=True)
def _no_timeout_set(monkeypatch):
    monkeypatch.delenv(deadline.ENV, raising=False)
    deadline.set_timeout(None)
    yield
    deadline.set_timeout(None)


def test_the_default_timeout_is_the_documented_one(monkeypatch):
    assert float(documented(r"--timeout SECONDS` \(default `\$RENDERER_TIMEOUT`, else (\d+) s per")) == \
        float(documented(r"`RENDERER_TIMEOUT` \| the default `--timeout`, seconds per frame \((\d+)\)")) == \
        deadline.DEFAULT_TIMEOUT == deadline.timeout() == 60.0
    monkeypatch.setenv(deadline.ENV, "")
    assert deadline.timeout() == 60.0  # set but empty: the default
    monkeypatch.setenv(deadline.ENV, "2.5")
    assert deadline.timeout() == 2.5
    deadline.set_timeout(7.0)  # --timeout wins over the environment
    assert deadline.timeout() == 7.0
    deadline.set_timeout(None)
    assert deadline.timeout() == 2.5


@pytest.mark.parametrize("raw", ["0", "-1", "nan", "inf", "-inf", "soon", "1e999"])
def test_a_timeout_that_is_not_a_positive_finite_number_is_refused_where_it_was_given(monkeypatch, raw):
    monkeypatch.setenv(deadline.ENV, raw)
    with pytest.raises(InputError) as info:
        deadline.timeout()
    assert info.value.file == "environment"
    assert str(info.value) == f"environment: {deadline.ENV}: must be a positive number of seconds, got '{raw}'"
    with pytest.raises(InputError) as info:
        deadline.parse_seconds(raw, "--timeout")
    assert info.value.file == "command line"


@pytest.mark.parametrize("raw, seconds", [("1e-9", 1e-9), ("0.5", 0.5), ("60", 60.0), (" 3 ", 3.0)])
def test_the_smallest_timeouts_are_accepted(raw, seconds):
    assert deadline.parse_seconds(raw, "--timeout") == seconds


def test_the_commands_that_render_take_the_timeout_with_no_default_of_their_own(tmp_path):
    scene = tmp_path / "s.toml"
    for argv in (["render", scene, "-o", tmp_path / "o.png"], ["watch", scene, "-o", tmp_path / "o.png"],
                 ["compare", scene]):
        assert parse(*argv).timeout is None  # None: RENDERER_TIMEOUT, else the default, read when it runs
        assert parse(*argv, "--timeout", "0.25").timeout == 0.25
        with pytest.raises(SystemExit) as raised:
            parse(*argv, "--timeout", "0")
        assert raised.value.code == 2


def test_a_bare_define_is_one_and_a_valued_one_keeps_its_text(tmp_path):
    args = parse("render", tmp_path / "s.toml", "-o", tmp_path / "o.png", "-D", "BANDS", "-D", "COLOR=1.0 +",
                 "-D", "N=4", "-D", " SPACED=x")
    assert args.defines == [("BANDS", "1"), ("COLOR", "1.0 +"), ("N", "4"), ("SPACED", "x")]
    assert parse("render", tmp_path / "s.toml", "-o", tmp_path / "o.png").defines == []


def test_the_png_level_default_and_its_range(tmp_path):
    from renderer.output import DEFAULT_PNG_LEVEL

    assert int(documented(r"`--png-level N`: zlib level 0-9 of the PNGs, default \*\*(\d)\*\*")) == \
        DEFAULT_PNG_LEVEL == 1
    base = ["render", tmp_path / "s.toml", "-o", tmp_path / "o.png"]
    assert parse(*base).png_level is None  # the default applies when it writes
    for level in range(10):
        assert parse(*base, "--png-level", str(level)).png_level == level
    for bad in ("-1", "10", "1.5"):
        with pytest.raises(SystemExit) as raised:
            parse(*base, "--png-level", bad)
        assert raised.value.code == 2


def test_the_size_options_and_the_backend_default(tmp_path):
    args = parse("render", tmp_path / "s.toml", "-o", tmp_path / "o.png")
    assert (args.width, args.height, args.samples, args.backend) == (None, None, None, "vulkan")
    args = parse("compare", tmp_path / "s.toml", "--width", "1", "--height", "16384", "--samples", "4")
    assert (args.width, args.height, args.samples) == (1, 16384, 4)
    assert parse("render", tmp_path / "s.toml", "-o", "o.png", "--backend", "reference").backend == "reference"


def test_the_spirv_cache_cap_is_the_documented_one(monkeypatch):
    from renderer.vulkan import spirvcache

    assert documented(r"`RENDERER_CACHE_MAX_BYTES` \| the SPIR-V cache's cap \((\d+ MiB)\)") == "32 MiB"
    assert spirvcache.DEFAULT_MAX_BYTES == 32 << 20


def test_the_scene_file_is_never_an_output_by_any_of_its_names(tmp_path, monkeypatch):
    from renderer.cliargs import refuse_overwriting_scene

    scene = tmp_path / "s.toml"
    scene.write_text("")
    (tmp_path / "link.png").symlink_to(scene)
    os.link(scene, tmp_path / "hard.png")
    monkeypatch.chdir(tmp_path)
    for name in ("s.toml", str(scene), "./s.toml", "link.png", "hard.png", f"../{tmp_path.name}/s.toml"):
        with pytest.raises(InputError) as info:
            refuse_overwriting_scene(str(scene), [None, name])
        assert str(info.value) == f"command line: {name}: is the scene file itself; writing it would destroy the input"
    refuse_overwriting_scene(str(scene), [None, "other.png", str(tmp_path / "s.png")])  # other files: fine


def test_option_errors_are_the_documented_lines(tmp_path, capsys):
    with pytest.raises(SystemExit) as raised:
        parse("render", tmp_path / "s.toml", "-o", tmp_path / "o.png", "--set", "materials")
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert raised.value.code == 2 and err == "error: command line: render: argument --set: 'materials' is not KEY=VALUE"
    scene = tmp_path / "s.toml"
    scene.write_text("")
    code = cli.main(["render", str(scene), "-o", str(tmp_path / "f_%02d.png"), "--frames", "2",
                     "--edges", str(tmp_path / "e.png")])
    assert code == 2
    assert capsys.readouterr().err.strip() == "error: command line: --edges applies to a single frame, not a sequence"


def test_diff_and_bench_are_commands_whatever_comes_first():
    # Their parsers are added only when asked for (or for the full help): each must be there when named.
    assert cli.build_parser(["diff", "a.png", "b.png"]).parse_args(["diff", "a.png", "b.png"]).command == "diff"
    assert cli.build_parser(["bench"]).parse_args(["bench"]).command == "bench"
    commands = cli.build_parser(None)._subparsers._group_actions[0].choices
    assert {"render", "watch", "compare", "batch", "diff", "bench", "info"} <= set(commands)


def test_the_cache_folder_is_the_documented_one_unless_moved(monkeypatch, tmp_path):
    from renderer.cachedir import cache_dir

    default = documented(r"`RENDERER_CACHE_DIR` \| the SPIR-V cache's folder \(`([^`]+)`\)")
    assert default.startswith("~/")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    for unset in ("RENDERER_CACHE_DIR", "XDG_CACHE_HOME"):
        monkeypatch.delenv(unset, raising=False)
    assert cache_dir() == tmp_path / "home" / default[2:]
    monkeypatch.setenv("RENDERER_CACHE_DIR", "")  # set but empty: the default
    assert cache_dir() == tmp_path / "home" / default[2:]
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))  # the XDG base directory, when the user has one
    assert cache_dir() == tmp_path / "xdg" / "renderer"
    monkeypatch.setenv("RENDERER_CACHE_DIR", str(tmp_path / "mine"))
    assert cache_dir() == tmp_path / "mine"


def test_the_sequence_options_at_their_documented_bounds(tmp_path):
    """reliability.md: `--frames` < 1, `--fps` <= 0 and `--orbit` without a sequence (N >= 2 frames) are refused;
    each bound itself and the values beside it, on both sides."""
    from renderer.cliargs import check_render_options

    def verdict(*options):
        try:
            check_render_options(parse("render", tmp_path / "s.toml", "-o", tmp_path / "f_%02d.png", *options))
        except InputError as exc:
            return str(exc)
        return "ok"

    assert verdict() == "ok"  # the defaults: one frame, no orbit, 30 fps
    assert verdict("--frames", "1") == "ok"
    assert verdict("--frames", "0") == "command line: --frames: must be >= 1, got 0"
    assert verdict("--frames=-3") == "command line: --frames: must be >= 1, got -3"
    for fps in ("1e-300", "0.5", "240"):
        assert verdict("--frames", "3", f"--fps={fps}") == "ok"
    for fps in ("0", "-0.0", "-1", "nan", "inf"):
        assert verdict(f"--fps={fps}").startswith("command line: --fps: must be a positive number of frames per second")
    orbit_refused = ("command line: --orbit turns the camera over a sequence: give --frames N (N >= 2) and an -o "
                     "pattern such as frame_%04d.png")
    for frames in ("2", "3", "100"):
        for orbit in ("360", "-90", "1e-9"):
            assert verdict("--frames", frames, f"--orbit={orbit}") == "ok"
    for orbit in ("360", "-90", "1e-9"):
        assert verdict("--frames", "1", f"--orbit={orbit}") == orbit_refused
        assert verdict(f"--orbit={orbit}") == orbit_refused
    assert verdict("--frames", "1", "--orbit", "0") == "ok"  # no turn: a single frame is fine
    for orbit in ("nan", "inf", "-inf"):
        assert verdict("--frames", "4", f"--orbit={orbit}").startswith("command line: --orbit: must be a finite number")


@pytest.mark.parametrize("debug", [None, "1"])
def test_numpys_runtime_warnings_reach_stderr_only_with_renderer_debug(debug):
    """reliability.md: numpy's RuntimeWarnings stay off stderr; `RENDERER_DEBUG=1` shows them. A command that
    overflows float32 (info, replaced for the test) run as `renderer` runs, in a process of its own."""
    import subprocess
    import sys

    code = ("import sys, numpy as np\nfrom renderer import cli\n"
            "cli.cmd_info = lambda args: int(np.float32(3e38) * np.float32(10) < 0)\n"
            "sys.exit(cli.main(['info']))\n")
    env = {k: v for k, v in os.environ.items() if k != "RENDERER_DEBUG"} | ({"RENDERER_DEBUG": debug} if debug else {})
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=60)
    assert done.returncode == 0, done.stderr
    if debug:
        assert "RuntimeWarning: overflow encountered in" in done.stderr
    else:
        assert done.stderr == ""


NAN_SCENE = """\
[output]
width = 8
height = 6
format = "rgba32f"
[camera]
projection = "screen"
[[objects]]
vertices = [[0, 0, 0.5], [8, 0, 0.5], [0, 6, 0.5]]
fragment = "nan.frag"
"""
# frame_info.x is the frame number: z / z is NaN on frame FIRST and on no other, computed on the device.
NAN_FRAG = "void main() {{ float z = abs(frame.frame_info.x - {first}.0); out_color = vec4(z / z, 0.5, 0.5, 1.0); }}\n"


@pytest.mark.parametrize("frames, first", [(1, 0), (4, 0), (4, 1), (4, 2)])
def test_strict_makes_non_finite_pixels_an_error_with_nothing_written(tmp_path, capsys, frames, first):
    """reliability.md: with a float format `renderer render` counts NaN or Inf pixels and warns; "`--strict` makes
    this an error, exit code 1, with nothing written (in a sequence, nothing from that frame on: the frames before
    it are written whole, and the error says so)"."""
    (tmp_path / "s.toml").write_text(NAN_SCENE)
    (tmp_path / "nan.frag").write_text(NAN_FRAG.format(first=first))
    sequence = ("--frames", str(frames)) if frames > 1 else ()
    pattern = "f_%d" if sequence else "f"
    out = [str(tmp_path / f"{pattern}.png"), "--npy", str(tmp_path / f"{pattern}.npy")]
    code = cli.main(["render", str(tmp_path / "s.toml"), "-o", *out, *sequence, "--strict"])
    err = capsys.readouterr().err
    written = ("nothing was written" if not first else "frame 0 was written, none after it" if first == 1
               else f"frames 0-{first - 1} were written, none after them")
    where = f"frame {first}: " if sequence else ""
    covered = sum((x + 0.5) / 8 + (y + 0.5) / 6 < 1 for x in range(8) for y in range(6))  # the pixels drawn
    assert (code, err) == (1, f"error: {where}{covered} pixels are NaN or Inf (--strict); {written}\n")
    names = [f"f_{i}{s}" for i in range(first) for s in (".png", ".npy")] if sequence else []
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["nan.frag", "s.toml", *names])
    code = cli.main(["render", str(tmp_path / "s.toml"), "-o", *out, *sequence])
    err = capsys.readouterr().err
    assert code == 0 and err.startswith("warning: ") and "NaN or Inf" in err, err
    on_disk = sorted(p.name for p in tmp_path.iterdir() if p.suffix in (".png", ".npy"))
    assert on_disk == (sorted(f"f_{i}{s}" for i in range(frames) for s in (".png", ".npy")) if sequence
                       else ["f.npy", "f.png"])
