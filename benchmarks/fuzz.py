"""The long fuzz run: 10,000 hostile scenes, reporting crashes and hangs. Prints figures, asserts nothing.

The same generators and property as the CI suite (tests/fuzzing.py, tests/test_fuzz.py), without its
bounded example count: structured scenes are loaded and, when they load, rendered on lavapipe (with
the validation layer, every message counted); mutated scenes are loaded; one in 25 structured scenes
also goes through the whole CLI in-process (`renderer render`), whose stderr must be at most one line
and whose exit code 0 or 2. A crash is any other exception or a broken property; a hang is a scene
still loading after 10 s (SIGALRM) or a frame still running after 10 s (--timeout). Then the hostile
loads of the issue, timed: 1 MB of one kind of content each (goal: well under a second).

With --cli N: N cases through the whole CLI in-process (`renderer render`, a quarter each of
structured scenes, hostile mesh files, custom-shader include graphs, and batch SPECs through the
SPEC loader), each a fresh draw of its generator: exit 0 or 2 with at most one stderr line, never 1
on bad input, never past 10 s (a hang), never echoing the secret beside the scene's folder.

Run: .venv/bin/python benchmarks/fuzz.py [--scenes 10000] [--cli 1000] [--seed 0]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import signal
import sys
import tempfile
import time
import traceback
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

HANG_SECONDS = 10


class Hang(Exception):
    pass


def _alarm(_signum, _frame):
    raise Hang()


def hostile_loads() -> list[tuple[str, float, float, str]]:
    """(case, wall seconds, CPU seconds, verdict): CPU time, since wall time on a shared machine is mostly
    the other processes' (load average 9 on 2 cores made the wall figures 3-4x the CPU ones)."""
    from renderer.errors import InputError
    from renderer.scene import parse_scene

    base = '[output]\nwidth = 8\nheight = 8\n[camera]\nprojection = "screen"\n'
    lit = ('[output]\nwidth = 8\nheight = 8\n[camera]\nprojection = "perspective"\neye = [0, 0, 5]\n'
           'target = [0, 0, 0]\nfov_y = 40\nnear = 0.1\nfar = 10\n')
    cases = {
        "one 1 MB string": base + 'x = "' + "a" * 1_000_000 + '"\n',
        "one 1 MB key": base + "a" * 1_000_000 + " = 1\n",
        "100,000 inline-table keys": base + "x = {" + ", ".join(f"k{i} = 1" for i in range(100_000)) + "}\n",
        "1 MB of 'a=' in a string": base + 'x = "' + "a=" * 500_000 + '"\n',
        "1 MB comment": base + "#" + "a" * 1_000_000 + "\n",
        "1 MB of newlines": base + "\n" * 1_000_000,
        "1,000-deep arrays": base + "x = " + "[" * 1000 + "]" * 1000 + "\n",
        "60,000 vertices (1 MB)": base + "[[objects]]\nvertices = ["
        + ",".join("[1.5, 2.5, 0.5]" for _ in range(60_000)) + "]\n",
        "35,000 objects (1 MB)": lit + '[[objects]]\nmesh = "plane"\n' * 35_000,
        "34,000 teapots (1 MB)": lit + '[[objects]]\nmesh = "teapot"\n' * 34_000,
        "60,000 transform steps": lit + '[[objects]]\nmesh = "plane"\ntransform = ['
        + ",".join(["{scale = 1.5}"] * 60_000) + "]\n",
    }
    out = []
    for name, text in cases.items():
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            parse_scene(text, "big.toml")
            verdict = "loaded"
        except InputError as exc:
            verdict = "refused: " + str(exc)[:70]
        out.append((name, time.perf_counter() - t0, time.process_time() - c0, verdict))
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=10_000, help="total scenes (structured + mutated)")
    parser.add_argument("--cli", type=int, default=0, help="cases through the whole CLI (0: none)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if args.cli:
        cli_cases(args.cli, args.seed)
    if not args.scenes:
        return 0

    from fuzzing import check_outcome, mutated_scenes, structured_scenes
    from hypothesis import HealthCheck, given, seed, settings

    from renderer import cli, deadline
    from renderer.vulkan import VulkanRenderer

    deadline.set_timeout(HANG_SECONDS)
    signal.signal(signal.SIGALRM, _alarm)
    outcomes: Counter = Counter()
    crashes: list[str] = []
    slowest = [0.0, ""]
    cli_codes: Counter = Counter()
    base = (ROOT / "scenes" / "triangle_strip_fan.toml").read_text()
    half = args.scenes // 2
    tmp = Path(tempfile.mkdtemp(prefix="fuzz-"))

    def record(kind, text, renderer):
        signal.alarm(HANG_SECONDS)
        t0 = time.perf_counter()
        try:
            before = len(renderer.validation_messages) if renderer else 0
            outcome = check_outcome(text, renderer)
            if renderer is not None and renderer.validation_messages[before:]:
                raise AssertionError(f"validation: {renderer.validation_messages[before]}")
            outcomes[(kind, outcome)] += 1
        except Hang:
            outcomes[(kind, "hang")] += 1
            crashes.append(f"HANG ({kind}): {text[:300]!r}")
        except deadline.DeadlineExceeded:
            outcomes[(kind, "hang")] += 1
            crashes.append(f"HANG on the device ({kind}): {text[:300]!r}")
            raise SystemExit("a frame hung: the device is abandoned, stopping") from None
        except Exception:
            outcomes[(kind, "crash")] += 1
            crashes.append(f"CRASH ({kind}): {text[:300]!r}\n{traceback.format_exc(limit=4)}")
        finally:
            signal.alarm(0)
        elapsed = time.perf_counter() - t0
        if elapsed > slowest[0]:
            slowest[:] = [elapsed, f"{kind}: {text[:80]!r}"]

    def through_cli(text):
        path = tmp / "scene.toml"
        path.write_text(text, encoding="utf-8", errors="surrogateescape")
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            try:
                code = cli.main(["render", str(path), "-o", str(tmp / "out.png"), "--timeout", str(HANG_SECONDS)])
            except SystemExit as exc:
                code = exc.code
        lines = err.getvalue().strip("\n").split("\n") if err.getvalue() else []
        cli_codes[code] += 1
        if code not in (0, 2) or len(lines) > 1 or any(not line.isprintable() for line in lines):
            crashes.append(f"CLI exit {code}, stderr {err.getvalue()!r}: {text[:300]!r}")

    common = dict(deadline=None, database=None, suppress_health_check=list(HealthCheck))
    t_start = time.perf_counter()
    with VulkanRenderer(validation=True) as renderer:
        count = [0]

        @seed(args.seed)
        @settings(max_examples=half, **common)
        @given(structured_scenes())
        def structured(text):
            record("structured", text, renderer)
            count[0] += 1
            if count[0] % 25 == 0:
                through_cli(text)

        @seed(args.seed)
        @settings(max_examples=args.scenes - half, **common)
        @given(mutated_scenes(base))
        def mutated(text):
            record("mutated", text, None)

        structured()
        mutated()
        validation = len(renderer.validation_messages)
    seconds = time.perf_counter() - t_start

    total = sum(outcomes.values())
    print(f"fuzz: {total} scenes in {seconds:.0f} s (seed {args.seed})")
    for kind in ("structured", "mutated"):
        row = {o: n for (k, o), n in outcomes.items() if k == kind}
        print(f"  {kind:10s} " + ", ".join(f"{o} {n}" for o, n in sorted(row.items())))
    print(f"  through the CLI: {sum(cli_codes.values())} scenes, exit codes {dict(sorted(cli_codes.items()))}")
    n_crash = sum(n for (_, o), n in outcomes.items() if o == "crash")
    n_hang = sum(n for (_, o), n in outcomes.items() if o == "hang")
    print(f"  crashes {n_crash}, hangs {n_hang}, CLI violations {len(crashes) - n_crash - n_hang}, "
          f"validation messages {validation}; slowest scene {slowest[0] * 1e3:.0f} ms ({slowest[1]})")
    for line in crashes[:20]:
        print("  " + line.replace("\n", "\n    "))
    print(f"hostile loads (goal: well under a second each), load average {os.getloadavg()[0]:.1f}:")
    for name, secs, cpu, verdict in hostile_loads():
        print(f"  {name:28s} CPU {cpu * 1e3:5.0f} ms, wall {secs * 1e3:5.0f} ms  {verdict}")
    return 0


class CliHang(BaseException):
    """Past HANG_SECONDS in one CLI case: a BaseException, so the CLI's own handlers cannot take it."""


def cli_cases(n: int, seed_value: int):
    from fuzzing import SECRET, check_spec, mesh_scenes, shader_trees, spec_texts, structured_scenes, write_case
    from hypothesis import HealthCheck, given, seed, settings

    from renderer import cli

    def on_alarm(_signum, _frame):
        raise CliHang()

    signal.signal(signal.SIGALRM, on_alarm)
    codes: Counter = Counter()
    violations: list[str] = []
    hangs = [0]
    tmp = Path(tempfile.mkdtemp(prefix="fuzz-cli-"))
    count = [0]

    def run(kind, argv, shown):
        err = io.StringIO()
        signal.alarm(HANG_SECONDS)
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                try:
                    code = cli.main(argv)
                except SystemExit as exc:
                    code = exc.code
        except CliHang:
            hangs[0] += 1
            violations.append(f"HANG ({kind}): {shown[:300]!r}")
            return
        finally:
            signal.alarm(0)
        lines = err.getvalue().strip("\n").split("\n") if err.getvalue() else []
        codes[(kind, code)] += 1
        bad = [line for line in lines if not line.startswith("warning: ")]
        if code not in (0, 2) or len(bad) > 1 or any(not line.isprintable() for line in lines) \
                or SECRET in err.getvalue():
            violations.append(f"{kind}: exit {code}, stderr {err.getvalue()[:300]!r}: {shown[:300]!r}")

    def folder():
        count[0] += 1
        path = tmp / f"case{count[0]}"
        path.mkdir()
        return path

    common = dict(deadline=None, database=None, suppress_health_check=list(HealthCheck))
    quarter = n // 4

    @seed(seed_value)
    @settings(max_examples=n - 3 * quarter, **common)
    @given(structured_scenes())
    def scenes(text):
        path = folder() / "scene.toml"
        path.write_text(text, encoding="utf-8")
        run("scene", ["render", str(path), "-o", str(path.parent / "out.png"), "--timeout", "8"], text)

    @seed(seed_value)
    @settings(max_examples=quarter, **common)
    @given(mesh_scenes())
    def meshes(case):
        scene = write_case(case, folder())
        run("mesh", ["render", scene, "-o", str(tmp / "out.png"), "--timeout", "8"], repr(case))

    @seed(seed_value)
    @settings(max_examples=quarter, **common)
    @given(shader_trees())
    def shaders(case):
        scene = write_case(case, folder())
        run("shader", ["render", scene, "-o", str(tmp / "out.png"), "--timeout", "8"], repr(case))

    @seed(seed_value)
    @settings(max_examples=quarter, **common)
    @given(spec_texts())
    def specs(text):
        from renderer.errors import InputError

        signal.alarm(HANG_SECONDS)
        try:
            codes[("spec", 0 if check_spec(text, folder()) == "loaded" else 2)] += 1
        except InputError:  # check_spec takes the one-line refusals itself; this would be a broken one
            codes[("spec", 2)] += 1
        except CliHang:
            hangs[0] += 1
            violations.append(f"HANG (spec): {text[:300]!r}")
        except Exception:
            codes[("spec", 1)] += 1
            violations.append(f"spec: {traceback.format_exc(limit=3)}: {text[:300]!r}")
        finally:
            signal.alarm(0)

    t0 = time.perf_counter()
    for cases in (scenes, meshes, shaders, specs):
        cases()
    total = sum(codes.values()) + hangs[0]
    print(f"fuzz --cli: {total} cases in {time.perf_counter() - t0:.0f} s (seed {seed_value})")
    for kind in ("scene", "mesh", "shader", "spec"):
        row = {c: k for (name, c), k in codes.items() if name == kind}
        print(f"  {kind:7s} exit codes {dict(sorted(row.items()))}")
    exit_1 = sum(k for (_, c), k in codes.items() if c == 1)
    print(f"  exit 1: {exit_1}, hangs: {hangs[0]}, violations (exit not 0/2, >1 line, secret echoed): "
          f"{len(violations)}")
    for line in violations[:20]:
        print("  " + line.replace("\n", "\n    "))


if __name__ == "__main__":
    sys.exit(main())
