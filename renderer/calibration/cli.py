"""`renderer calibrate [--driver D] [--seeds N] [--scene FILE ...] [--json OUT] [--forget]`: the parser and the
command around renderer.calibration. Exit 0: a rule set reproduces this driver and is recorded; 1: none does
(the differing probes are printed, and compare keeps refusing the driver); 2: bad input.
"""

from __future__ import annotations


def add_parser(sub):
    p = sub.add_parser("calibrate", help="find and record the reference's rules for a lavapipe generation "
                       "that was not measured (exit 0 found, 1 none reproduces the driver)")
    p.add_argument("--seeds", type=int, default=2, metavar="N",
                   help="random scenes per rasterization probe case (default 2; 56 cases)")
    p.add_argument("--scene", action="append", default=[], metavar="FILE",
                   help="also a scene file as a probe (repeatable)")
    p.add_argument("--json", metavar="OUT.json", help="write the whole search: every candidate's probe counts")
    p.add_argument("--forget", action="store_true", help="remove this driver's recorded calibration and stop")
    from ..drivers import add_option as add_driver_option

    add_driver_option(p)
    p.set_defaults(func=cmd_calibrate)


def cmd_calibrate(args) -> int:
    import json

    from reference import rules

    from ..errors import InputError
    from ..output import check_output_path
    from ..vulkan import VulkanRenderer
    from .search import calibrate, forget, save, switches

    if args.seeds < 1:
        raise InputError(f"--seeds: must be >= 1, got {args.seeds}", file="command line")
    json_path = check_output_path(args.json, "--json") if args.json else None
    for path in args.scene:
        from ..scene import load_scene

        load_scene(path)  # a bad scene is refused before any probe renders
    with VulkanRenderer() as renderer:
        from ..environment import environment

        info = environment(renderer.ctx.device_info())
        version = info.get("mesa_version") or info.get("driver_info", "?")
        if args.forget:
            forget(info)
            print(f"calibrate: no calibration recorded for lavapipe Mesa {version} now")
            return 0
        measured = rules._measured(version)
        print(f"calibrate: lavapipe Mesa {version} ({info.get('driver_info')}, driver {info.get('driver')}); "
              + (f"measured rules {measured.name} exist and take precedence" if measured
                 else "no measured rules: searching the reference's switches"), flush=True)

        def progress(candidate, row):
            bad = next(((label, count) for label, count in row.items() if count), None)
            state = "exact" if bad is None else f"differs: {bad[0]} ({bad[1]} elements)"
            on = [n for n in switches() if getattr(candidate, n)]
            print(f"  {', '.join(on) or 'no switch on':<60} {state}", flush=True)

        result = calibrate(renderer, seeds=args.seeds, scenes=args.scene, progress=progress)
    if json_path is not None:
        from ..atomic import write_text_atomic

        write_text_atomic(json_path, json.dumps({"record": result.record(), "candidates": result.table},
                                                indent=1) + "\n")
    probes = len(result.probes)
    if result.chosen is None:
        forget(info)
        name, row = result.closest()
        print(f"calibrate: no combination of the reference's {len(switches())} switches reproduces this driver "
              f"({probes} probes, {result.seconds:.0f} s); the closest, {name}, differs in:")
        for probe in result.probes:
            if row.get(probe.label):
                print(f"  {probe.stage}: {probe.label}: {row[probe.label]} elements")
        print("renderer compare keeps refusing this driver")
        return 1
    path = save(result)
    on = [n for n in switches() if getattr(result.chosen, n)]
    print(f"calibrate: {result.chosen.name} = {', '.join(on) or 'no switch on'}: {len(result.exact)} of "
          f"{2 ** len(switches())} combinations reproduce all {probes} probes exactly ({result.seconds:.0f} s); "
          f"the one nearest {result.record()['preferred']} is recorded in {path}")
    if measured is None:
        print("renderer compare now accepts this driver and says its rules were calibrated")
    return 0
