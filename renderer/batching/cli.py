"""`renderer batch SPEC.toml -o OUTDIR [--scheduler ADDRESS] [--workers N] [--resume] [--compare]`: the parser.

Only argparse here, so `renderer --help` stays instant; Dask is imported when a batch runs.
"""

from __future__ import annotations


def add_parser(sub):
    p = sub.add_parser("batch", help="render (and compare) the jobs of a SPEC file on Dask: a local cluster "
                       "or an existing one (exit 0 all ok, 1 a job failed, 2 invalid SPEC)")
    p.add_argument("spec", metavar="SPEC.toml", help="the jobs: [[jobs]] scene, name, set, sweep, frames, orbit, "
                   "fps, defines, include, width, height, samples")
    p.add_argument("-o", "--output", metavar="OUTDIR", required=True,
                   help="directory for one PNG per job and batch.json")
    p.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask cluster, e.g. tcp://HOST:8786 "
                   "(default: a local cluster of worker processes)")
    p.add_argument("--workers", type=int, metavar="N", help="worker processes of the local cluster "
                   "(default: the number of cores)")
    p.add_argument("--resume", action="store_true",
                   help="skip jobs whose PNG exists with the sha256 batch.json recorded")
    p.add_argument("--compare", action="store_true",
                   help="also run renderer compare for each job; records `equivalent` and the stage figures")
    p.add_argument("--validation", action="store_true",
                   help="workers render with the Vulkan validation layer; any message fails the job")
    import argparse

    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="the progress bar (jobs done, failed, jobs/s) on stderr; default: only on a terminal")
    from ..drivers import add_option as add_driver_option

    # main() selects the driver before anything runs; the local cluster's worker processes inherit it.
    add_driver_option(p)
    p.set_defaults(func=cmd_batch)
    return p


def cmd_batch(args) -> int:
    from .run import run_batch

    size = {f"output.{name}": getattr(args, name) for name in ("width", "height", "samples")
            if getattr(args, name, None) is not None}
    return run_batch(args.spec, args.output, scheduler=args.scheduler, workers=args.workers, resume=args.resume,
                     compare=args.compare, validation=args.validation, size=size, progress=args.progress)
