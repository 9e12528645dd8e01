"""The long fuzz run: 10,000 hostile scenes, reporting crashes and hangs. Prints figures, asserts nothing.

The same generators and property as the CI suite (tests/fuzzing.py, tests/test_fuzz.py), without its
bounded example count: structured scenes are loaded and, when they load, rendered on lavapipe (with
the validation layer, every message counted); mutated scenes are loaded; one in 25 structured scenes
also goes through the whole CLI in-process (`renderer render`), whose stderr must be at most one line
and whose exit code 0 or 2. A crash is any other exception or a broken property; a hang is a scene
still loading after 10 s (SIGALRM) or a frame still running after 10 s (--timeout). Then the hostile
loads of the issue, timed: 1 MB of one kind of content each (goal: well under a second).

Run: .venv/bin/python benchmarks/fuzz.py [--scenes 10000] [--seed 0]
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
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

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


if __name__ == "__main__":
    sys.exit(main())
