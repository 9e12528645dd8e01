"""The command line: `renderer render | info | diff`.

Parses arguments, loads the scene through the neutral model, hands it to a
backend, writes outputs atomically. Exit codes: 0 done, 2 bad input (one line
`error: FILE:LINE: key: message` on stderr), 1 internal failure. Heavy modules
(numpy, the Vulkan binding) are imported inside the commands so `--help` is instant.
"""

from __future__ import annotations

import argparse
import os
import sys
import time


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not an integer") from None
    return value


def _assignment(text: str) -> tuple[str, object]:
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"'{text}' is not KEY=VALUE")
    key, raw = text.split("=", 1)
    import tomllib

    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw  # a bare word is a string: --set objects.0.shading=blinn
    return key.strip(), value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="renderer", description="Offscreen Vulkan/GLSL renderer on lavapipe, "
                                     "with a numpy reference pipeline.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    render = sub.add_parser("render", help="render a scene file to an image")
    render.add_argument("scene", help="scene file (TOML)")
    render.add_argument("-o", "--output", metavar="OUT.png", help="PNG to write (16-bit for float formats)")
    render.add_argument("--npy", metavar="OUT.npy", help="also write the raw (H, W, 4) array")
    render.add_argument("--width", type=_positive_int, help="override output.width")
    render.add_argument("--height", type=_positive_int, help="override output.height")
    render.add_argument("--samples", type=_positive_int, help="override output.samples (1 or 4)")
    render.add_argument("--set", dest="overrides", action="append", type=_assignment, default=[],
                        metavar="KEY=VALUE", help="override any scene value, e.g. materials.0.shininess=64")
    render.add_argument("--backend", choices=("vulkan", "reference"), default="vulkan")
    render.add_argument("--explain", action="store_true", help="print the variant key and what was left out")
    render.add_argument("--validation", action="store_true",
                        help="run with the Vulkan validation layer; any message is an error")
    render.set_defaults(func=cmd_render)

    info = sub.add_parser("info", help="device, driver, Mesa and LLVM versions, limits, CPU flags")
    info.add_argument("--json", action="store_true", help="print as JSON")
    info.set_defaults(func=cmd_info)

    from .imagediff.cli import add_parser as add_diff

    add_diff(sub)
    return parser


def cmd_render(args) -> int:
    from .errors import InputError, RenderError
    from .output import check_output_path, write_npy, write_png

    if not args.output and not args.npy and not args.explain:
        raise InputError("nothing to write: give -o OUT.png and/or --npy OUT.npy", file="command line")
    png = check_output_path(args.output, "-o") if args.output else None
    npy = check_output_path(args.npy, "--npy") if args.npy else None
    overrides = dict(args.overrides)
    for name in ("width", "height", "samples"):
        if getattr(args, name) is not None:
            overrides[f"output.{name}"] = getattr(args, name)

    from .api import render_scene
    from .scene import load_scene

    t0 = time.perf_counter()
    scene = load_scene(args.scene, overrides)
    image, details = render_scene(scene, args.backend, validation=args.validation)
    if details["validation_messages"]:
        first = details["validation_messages"][0]
        raise RenderError(f"{len(details['validation_messages'])} validation message(s); first: {first}")
    if png is not None:
        write_png(png, image)
    if npy is not None:
        write_npy(npy, image)
    if args.explain:
        from .scene.variant import explain

        for line in explain(details["key"]):
            print(line)
        stats = details["stats"]
        if stats:
            print(f"built: {stats['pipelines_built']} pipeline(s), {stats['spirv_compiled']} SPIR-V module(s) "
                  f"compiled (others from cache); render {(time.perf_counter() - t0) * 1e3:.0f} ms")
    return 0


def cmd_info(args) -> int:
    import json
    import re

    from .api import environment

    env = environment()
    match = re.search(r"Mesa ([\w.\-]+)", env["driver_info"])
    llvm = re.search(r"LLVM ([\w.\-]+)", env["driver_info"] + " " + env["device"])
    env["mesa_version"] = match.group(1) if match else "unknown"
    env["llvm_version"] = llvm.group(1) if llvm else "unknown"
    if args.json:
        print(json.dumps(env, indent=2))
    else:
        width = max(len(k) for k in env)
        for key, value in env.items():
            shown = " ".join(value) if isinstance(value, list) else value
            print(f"{key:<{width}}  {shown}")
    return 0


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    from .errors import RendererError

    try:
        return args.func(args)
    except RendererError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug of ours: one line for the user, the traceback on request
        if os.environ.get("RENDERER_DEBUG"):
            raise
        print(f"error: internal failure ({type(exc).__name__}: {exc}); "
              "rerun with RENDERER_DEBUG=1 for a traceback", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
