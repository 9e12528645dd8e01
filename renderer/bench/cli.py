"""`renderer bench`: the benchmark subcommand; `--peers` adds moderngl and wgpu-py beside ours.

Takes the parsed arguments (`add_parser` declares them on the `renderer` command's subparsers);
hands them to renderer/bench/harness.py, prints the report (renderer/bench/report.py: medians, and
the ratios ours/peer pair by pair), and optionally writes the results as JSON and a plot. Without
`--peers` the same cases run with ours alone (and the numpy reference when `import reference` has
`render`). Exit codes: 0 done (a target not met is a finding, not a failure), 2 bad usage, 1 the run
itself failed. Also runnable before the lead wires it in: `python -m renderer.bench.cli --peers`.
"""

from __future__ import annotations

import argparse
import sys


def add_parser(subparsers) -> argparse.ArgumentParser:
    bench = subparsers.add_parser(
        "bench", help="benchmark the renderer (with --peers: against moderngl and wgpu-py, as ratios)",
        description="Render the benchmark scenes, alternating peers per repetition; print medians and ratios "
                    "ours/peer. A peer whose image disagrees with ours by more than 2 levels gets no timing.")
    _arguments(bench)
    bench.set_defaults(func=run)
    return bench


def _arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--peers", action="store_true",
                        help="also time moderngl (EGL, llvmpipe) and wgpu-py (Vulkan, lavapipe); pip install .[bench]")
    parser.add_argument("--quick", action="store_true", help="fewer repetitions and ladder points (under 2 minutes)")
    parser.add_argument("--json", metavar="OUT.json", help="write every figure as JSON")
    parser.add_argument("--plot", metavar="OUT.png", help="plot the ladders and ratios (needs matplotlib)")
    from ..accuracy.cli import add_arguments as add_ladder_arguments

    add_ladder_arguments(parser)  # --ladder: speed against accuracy (renderer/accuracy)
    from ..drivers import add_option as add_driver_option

    add_driver_option(parser)


def run(args) -> int:
    if getattr(args, "ladder", False):
        from ..accuracy.cli import run as run_ladder

        return run_ladder(args)
    if args.plot:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            print("error: --plot needs matplotlib: pip install .[bench]", file=sys.stderr)
            return 2
    from . import harness, report
    from .peers import PEER_NAMES

    names = ["ours", *(PEER_NAMES if args.peers else ()), "reference"]

    def log(line):
        print(line, flush=True)

    results = harness.run_benchmark(names, quick=args.quick, log=log)
    print()
    print(report.format_report(results))
    from ..output import write_bench_outputs

    write_bench_outputs(results, args.json, args.plot, report.plot, json_default=float)
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="renderer bench")
    _arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
