"""`renderer bench --ladder`: the speed-accuracy ladder and the feature costs, as a table, JSON and a plot.

`add_arguments(parser)` declares --ladder, --filtering, --json, --plot and --quick on a parser (skipping any
the bench subcommand already declares, so both can share one parser); `run(args)` runs
`renderer.accuracy.ladder` (the full ladder, or --quick's smaller one) or with --filtering
`renderer.accuracy.filtering` (the checker floor's filtering trade), prints the Markdown tables and
writes what was asked. Exit codes: 0 done, 2 bad usage (e.g. --plot without matplotlib), 1 the run
failed. Before the lead wires it in: `python -m renderer.accuracy.cli --ladder --json OUT.json`.
"""

from __future__ import annotations

import argparse
import sys


def add_arguments(parser: argparse.ArgumentParser) -> None:
    def once(flag, **kwargs):
        if flag not in parser._option_string_actions:  # the bench subcommand may declare it already
            parser.add_argument(flag, **kwargs)

    once("--ladder", action="store_true",
         help="speed against accuracy: shading x precision x tessellation x samples vs analytic ground truth")
    once("--filtering", action="store_true",
         help="the filtering trade: a checker floor at nearest / linear / mipmapped / mipmapped + 4x vs a "
              "supersampled ground truth")
    once("--json", metavar="OUT.json", help="write every figure as JSON")
    once("--plot", metavar="OUT.png", help="plot frame time against error, Pareto front highlighted (matplotlib)")
    once("--quick", action="store_true", help="fewer ladder points, smaller images (under 2 minutes)")


def run(args) -> int:
    filtering = getattr(args, "filtering", False)
    if not getattr(args, "ladder", False) and not filtering:
        print("error: nothing to do (use --ladder or --filtering)", file=sys.stderr)
        return 2
    if args.plot:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            print("error: --plot needs matplotlib: pip install matplotlib (or .[bench])", file=sys.stderr)
            return 2
    from ..errors import RendererError
    from ..output import write_bench_outputs
    from . import filtering as trade
    from . import ladder

    module = trade if filtering else ladder
    config = module.QUICK if args.quick else module.FULL
    log = lambda line: print(line, flush=True)  # noqa: E731
    try:
        result = trade.run(config, log=log) if filtering else ladder.run_ladder(config, log=log)
    except RendererError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    print()
    print(module.format_table(result))
    write_bench_outputs(result, args.json, args.plot, module.plot, json_default=str)
    failed = [f for f in result.get("features", []) if not f["ok"]]
    if failed:
        print(f"warning: {len(failed)} feature check(s) failed: an unused feature is being built", file=sys.stderr)
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="renderer bench", description=__doc__.splitlines()[0])
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
