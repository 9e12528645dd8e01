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

from .drivers import add_option as add_driver_option
from .startup import started


def _int(text: str) -> int:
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
    except RecursionError:
        raise argparse.ArgumentTypeError(f"{key.strip()}: the value is nested too deeply") from None
    except ValueError as exc:  # an integer beyond Python's 4,300-digit conversion limit
        raise argparse.ArgumentTypeError(f"{key.strip()}: {exc}") from None
    return key.strip(), value


def _scene_inputs(p: argparse.ArgumentParser):
    """What every command that loads a scene takes besides the file: overrides, defines, include dirs."""
    from .cliargs import define

    p.add_argument("--set", dest="overrides", action="append", type=_assignment, default=[],
                   metavar="KEY=VALUE", help="override any scene value, e.g. materials.0.shininess=64")
    p.add_argument("-D", dest="defines", action="append", type=define, default=[], metavar="NAME[=VALUE]",
                   help="a #define for custom shaders (adds to the scene's [shaders] defines, and wins)")
    p.add_argument("-I", dest="include_dirs", action="append", default=[], metavar="DIR",
                   help="an include directory for custom shaders (after the scene's [shaders] include)")


def _size_options(p: argparse.ArgumentParser):
    """The size of every command that renders: render, watch, compare, batch."""
    p.add_argument("--width", type=_int, help="override output.width")
    p.add_argument("--height", type=_int, help="override output.height")
    p.add_argument("--samples", type=_int, help="override output.samples (1 or 4)")


def _scene_options(p: argparse.ArgumentParser):
    _scene_inputs(p)
    p.add_argument("--backend", choices=("vulkan", "reference"), default="vulkan")
    p.add_argument("--validation", action="store_true",
                   help="run with the Vulkan validation layer; any message is an error")
    add_driver_option(p)
    _timeout_option(p)


def _timeout_option(p: argparse.ArgumentParser):
    from .deadline import DEFAULT_TIMEOUT

    p.add_argument("--timeout", type=_seconds, metavar="SECONDS",
                   help=f"give up a frame still running after SECONDS (default: $RENDERER_TIMEOUT, else "
                        f"{DEFAULT_TIMEOUT:g}); Ctrl-C also ends the render within a second")


def _seconds(text: str) -> float:
    from .deadline import parse_seconds
    from .errors import InputError

    try:
        return parse_seconds(text, "--timeout")
    except InputError:
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, got '{text}'") from None


def _load(args):
    from .scene import load_scene

    overrides = dict(args.overrides)
    for name in ("width", "height", "samples"):
        if getattr(args, name, None) is not None:
            overrides[f"output.{name}"] = getattr(args, name)
    if getattr(args, "precision", None) is not None:
        overrides["render.precision"] = args.precision
    return load_scene(args.scene, overrides, dict(args.defines), args.include_dirs)


# `renderer render`'s options for the outputs beyond color (renderer/outputs.py), by the output they write.
OUTPUT_OPTIONS = {"--depth": "depth", "--linear-depth": "depth", "--normals": "normal", "--ids": "object_id"}


def _write_output(path: str, option: str, outputs: dict, level: int):
    """One of --depth, --linear-depth, --normals, --ids, written atomically (.npy; ids also as 16-bit PNG)."""
    from .output import write_npy, write_png

    array = outputs["linear_depth" if option == "--linear-depth" else OUTPUT_OPTIONS[option]]
    if option == "--ids" and path.lower().endswith(".png"):
        write_png(path, array, level)
    else:
        write_npy(path, array)


def _checked_render(session, scene, outputs=None):
    from .errors import RenderError

    image, details = session.render_details(scene, outputs)
    if details["validation_messages"]:
        first = details["validation_messages"][0]
        raise RenderError(f"{len(details['validation_messages'])} validation message(s); first: {first}")
    return image, details


def build_parser(argv=None) -> argparse.ArgumentParser:
    from .cliargs import OneLineParser

    parser = OneLineParser(prog="renderer", description="Offscreen Vulkan/GLSL renderer on lavapipe, "
                           "with a numpy reference pipeline.")
    parser.add_argument("--version", action="store_true", help="print the version (with -v: also the driver's "
                        "and the Vulkan binding's) and exit")
    parser.add_argument("-v", "--verbose", action="store_true", help="with --version: more detail")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    render = sub.add_parser("render", help="render a scene file to an image")
    render.add_argument("scene", help="scene file (TOML)")
    render.add_argument("-o", "--output", metavar="OUT.png", help="PNG to write (16-bit for float formats)")
    render.add_argument("--npy", metavar="OUT.npy", help="also write the raw (H, W, 4) array")
    render.add_argument("--depth", metavar="D.npy", help="also write the window depth, (H, W) float32")
    render.add_argument("--linear-depth", metavar="L.npy",
                        help="also write the depth as distance along the view axis, (H, W) float32")
    render.add_argument("--normals", metavar="N.npy", help="also write the world-space normals, (H, W, 3) float32")
    render.add_argument("--ids", metavar="I.png", help="also write the object ids (index + 1, 0 = background): "
                        "a 16-bit grey PNG, or .npy (H, W) uint16")
    render.add_argument("--edges", metavar="EDGES.png", help="also write the mask of pixels where correct "
                        "rasterizers may differ (an edge within 3 sub-pixels of the center), for diff --mask")
    _size_options(render)
    render.add_argument("--precision", choices=("fp16", "fp32", "fp64"), help="override render.precision")
    _scene_options(render)
    render.add_argument("--explain", action="store_true", help="print the variant key and what was left out")
    render.add_argument("--frames", type=_int, default=1,
                        help="render a sequence of N frames; -o needs a %%d pattern (out/frame_%%04d.png)")
    render.add_argument("--orbit", type=float, default=0.0, metavar="DEGREES",
                        help="turn the camera about its up axis by DEGREES over the sequence")
    render.add_argument("--fps", type=float, default=30.0, help="frames per second: time = frame / fps")
    render.add_argument("--png-level", type=_int, choices=range(10), default=None, metavar="0-9",
                        help="PNG zlib level: 0 fastest and largest, 9 smallest and slowest (default 1)")
    render.add_argument("--strict", action="store_true",
                        help="exit 1, writing nothing, when a frame has NaN or Inf pixels (else a warning)")
    render.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                        help="a sequence's progress bar (frames/s) on stderr; default: only on a terminal")
    render.set_defaults(func=cmd_render)

    watch = sub.add_parser("watch", help="re-render whenever the scene, a mesh or a shader it uses changes")
    watch.add_argument("scene", help="scene file (TOML)")
    watch.add_argument("-o", "--output", metavar="OUT.png", required=True)
    watch.add_argument("--count", type=_int, default=None,
                       help="stop after N renders (successful or not), for scripts")
    _size_options(watch)
    _scene_options(watch)
    watch.set_defaults(func=cmd_watch)

    compare = sub.add_parser("compare", help="stage-by-stage equivalence of lavapipe and the numpy reference "
                             "(exit 0 equivalent, 1 not, 2 bad input)")
    compare.add_argument("scene", help="scene file (TOML)")
    compare.add_argument("--report", metavar="OUT.json", help="write the per-stage report as JSON")
    compare.add_argument("--diff", metavar="OUT.png", help="write the render dimmed, differing pixels colored by cause")
    compare.add_argument("--html", metavar="OUT.html", help="write a page: stages, causes with budgets, the "
                         "cause-colored image with its legend, crops of the worst pixels")
    _size_options(compare)
    _scene_inputs(compare)
    compare.add_argument("--validation", action="store_true", help="with the Vulkan validation layer")
    _timeout_option(compare)
    add_driver_option(compare)
    compare.set_defaults(func=cmd_compare)

    info = sub.add_parser("info", help="device, driver, Mesa and LLVM versions, limits, CPU flags")
    info.add_argument("--json", action="store_true", help="print as JSON")
    add_driver_option(info)
    info.set_defaults(func=cmd_info)

    from .batching.cli import add_parser as add_batch_parser

    _size_options(add_batch_parser(sub))
    from .calibration.cli import add_parser as add_calibrate_parser

    add_calibrate_parser(sub)

    # Commands with heavy parsers are built only when asked for (or for --help), so `render` starts fast.
    wanted = next((a for a in (argv or []) if not a.startswith("-")), None)
    # The summaries are the built parsers' own, so `renderer --help render` lists what `renderer --help` does.
    for name, summary in (("diff", "compare two images (exit 0 equal, 1 different, 2 error)"),
                          ("bench", "benchmark the renderer (with --peers: against moderngl and wgpu-py, as ratios)")):
        if wanted in (None, name):
            if name == "diff":
                from .imagediff.cli import add_parser
            else:
                from .bench.cli import add_parser
            add_parser(sub)
        else:
            sub.add_parser(name, help=summary)
    return parser


def cmd_render(args) -> int:
    from .cliargs import check_render_options, refuse_overwriting_scene
    from .errors import InputError, one_line
    from .output import DEFAULT_PNG_LEVEL, check_finite, check_output_path, write_npy, write_png

    check_render_options(args)
    extra = {option: value for option, value in (("--depth", args.depth), ("--linear-depth", args.linear_depth),
                                                 ("--normals", args.normals), ("--ids", args.ids)) if value}
    if not args.output and not args.npy and not args.explain and not args.edges and not extra:
        raise InputError("nothing to write: give -o OUT.png and/or --npy OUT.npy", file="command line")
    edges_path = check_output_path(args.edges, "--edges") if args.edges else None
    for option in ([] if edges_path is None else ["--edges"]) + list(extra):
        if args.frames > 1:
            raise InputError(f"{option} applies to a single frame, not a sequence", file="command line")
    sequence = args.frames > 1
    paths = {}
    for option, value in (("-o", args.output), ("--npy", args.npy), *extra.items()):
        if value:
            if sequence:
                value = _frame_pattern(value, option)
            paths[option] = value
            check_output_path(value % 0 if sequence else value, option)
    refuse_overwriting_scene(args.scene, [edges_path, *(p % 0 if sequence else p for p in paths.values())])

    import numpy as np

    from .api import Session

    level = DEFAULT_PNG_LEVEL if args.png_level is None else args.png_level
    t0 = time.perf_counter()
    scene = _load(args)
    from .cliargs import refuse_overwriting_inputs

    refuse_overwriting_inputs(scene, [edges_path, *paths.values()], args.frames)
    if args.backend == "vulkan":
        from . import vulkan  # noqa: F401 -- the session's first render would import it: before started()
    started()
    with Session(args.backend, args.validation) as session:
        if sequence:
            from .sequence import render_frames

            details = render_frames(session, scene, args.frames, args.orbit, args.fps, paths, level, args.progress,
                                    args.strict)
        else:
            from .outputs import check_scene

            for option in extra:
                check_scene(scene, (OUTPUT_OPTIONS[option],), (scene.path, None), option)
            wanted = tuple(name for option, name in OUTPUT_OPTIONS.items() if option in extra)
            image, details = _checked_render(session, scene, ("color", *wanted) if wanted else None)
            outputs, image = (image, image["color"]) if wanted else ({}, image)
            check_finite(image, args.strict)
            if "-o" in paths:
                write_png(paths["-o"], image, level)
            if "--npy" in paths:
                write_npy(paths["--npy"], image)
            for option in extra:
                _write_output(paths[option], option, outputs, level)
        if edges_path is not None:
            from .edges import edge_mask

            prepared = scene if sequence else details["prepared"]  # the render's geometry, not prepared again
            write_png(edges_path, np.where(edge_mask(prepared)[..., None], 255, 0).astype(np.uint8).repeat(3, -1),
                      level)
    if args.explain:
        from .scene.variant import explain, explain_meshes

        for line in explain(details["key"]) + explain_meshes(scene):
            print(one_line(line))  # it names the user's shader files: escape what they hold
        stats = details["stats"]
        if stats:
            print(f"built: {stats['pipelines_built']} pipeline(s), {stats['spirv_compiled']} SPIR-V module(s) "
                  f"compiled (others from cache); render {(time.perf_counter() - t0) * 1e3:.0f} ms")
    return 0


def _frame_pattern(path: str, option: str) -> str:
    from .errors import InputError

    try:
        if path % 1 == path % 2:
            raise TypeError
    except (TypeError, ValueError):
        raise InputError(f"{option} {path}: a sequence needs a frame-number pattern such as frame_%04d.png",
                         file="command line") from None
    return path


def cmd_watch(args) -> int:
    import signal
    import threading
    from pathlib import Path

    import watchfiles

    from .api import Session
    from .deadline import DeadlineExceeded
    from .errors import RendererError, one_line
    from .output import check_output_path, write_png

    out = check_output_path(args.output, "-o")
    from .cliargs import included_files, refuse_overwriting_inputs, refuse_overwriting_scene, scene_files

    refuse_overwriting_scene(args.scene, [out])
    files = {Path(args.scene).resolve()}
    last_good: set = set()  # the files of the last render that succeeded
    renders = 0
    with Session(args.backend, args.validation, keep_frame=True) as session:
        while True:
            # The files as this render reads them: an edit made while it runs, before the watcher below is
            # armed, shows in their signatures instead of being lost.
            read = _signatures(files)
            try:
                scene = _load(args)
                refuse_overwriting_inputs(scene, [out])
                # The includes too, read from the sources, and those of the last good render: after a failed
                # compile the fix may be made in an included file.
                files = scene_files(scene) | {Path(p) for p in included_files(scene)} | last_good
                read |= _signatures(files - read.keys())
                image, details = _checked_render(session, scene)
                files |= details["shader_files"]
                last_good = files
                read |= _signatures(files - read.keys())
                write_png(out, image)
                pipelines = "; ".join(_variant_summary(p) for p in details["key"].pipelines)
                print(one_line(f"rendered {out} in {details['ms']:.0f} ms  [{pipelines}]"), flush=True)
            except RendererError as exc:
                if isinstance(exc, DeadlineExceeded):
                    raise  # lavapipe is still running that shader: the process must end (see main)
                # Keep watching: the fix to the scene or shader will trigger the next render.
                print(f"error: {one_line(str(exc))}", file=sys.stderr, flush=True)
            renders += 1
            if args.count is not None and renders >= args.count:
                return 0
            watched = {str(f) for f in files}
            directories = sorted({str(Path(f).parent) for f in files if Path(f).parent.is_dir()})
            # The watcher is armed by the first value it yields (a change, or an empty set after rust_timeout
            # ms); from then on it sees every change, and the signatures cover the time before.
            # Ctrl-C while waiting only stops the watcher (a KeyboardInterrupt raised inside it, or between two
            # of its steps, could leave it half closed); once it has ended cleanly, KeyboardInterrupt: main's one
            # line and exit 130. While rendering, Ctrl-C raises as anywhere.
            stop = threading.Event()
            previous = signal.signal(signal.SIGINT, lambda _signum, _frame, stop=stop: stop.set())
            try:
                for changes in watchfiles.watch(*directories, debounce=100, step=20, rust_timeout=250,
                                                watch_filter=lambda _c, path, watched=watched: path in watched,
                                                yield_on_timeout=True, raise_interrupt=False, stop_event=stop):
                    if stop.is_set() or changes or _signatures(read.keys()) != read:
                        break
            finally:
                signal.signal(signal.SIGINT, previous)
            if stop.is_set():
                raise KeyboardInterrupt



def _signatures(paths) -> dict:
    """Path -> (mtime in ns, size), or None for a file that is not there: what tells an edited file apart."""
    signatures = {}
    for path in paths:
        try:
            stat = os.stat(path)
            signatures[path] = (stat.st_mtime_ns, stat.st_size)
        except OSError:
            signatures[path] = None
    return signatures


def _variant_summary(p) -> str:
    prog = p.program
    custom = "".join(f" {os.path.basename(path)}" for path in (prog.vertex_shader, prog.fragment_shader) if path)
    return f"{prog.shading}{custom} {p.topology} lights={p.light_count} specular={p.has_specular}"


def cmd_compare(args) -> int:
    import json

    from .atomic import write_text_atomic
    from .equivalence import check_comparable, compare_scene
    from .output import check_output_path, write_png

    report_path = check_output_path(args.report, "--report") if args.report else None
    diff_path = check_output_path(args.diff, "--diff") if args.diff else None
    html_path = check_output_path(args.html, "--html") if args.html else None
    from .cliargs import refuse_overwriting_scene

    refuse_overwriting_scene(args.scene, [report_path, diff_path, html_path])
    scene = _load(args)
    from .cliargs import refuse_overwriting_inputs

    refuse_overwriting_inputs(scene, [report_path, diff_path, html_path])
    check_comparable(scene)
    from .vulkan import VulkanRenderer

    with VulkanRenderer(validation=args.validation) as renderer:
        result = compare_scene(scene, renderer)
        messages = list(renderer.validation_messages)
    if messages:
        from .errors import RenderError

        raise RenderError(f"{len(messages)} validation message(s); first: {messages[0]}")
    print(result.table())
    if report_path is not None or html_path is not None:
        report = result.report()
        report["scene"] = scene.path
    if html_path is not None:
        from .reports.compare_page import compare_html

        page = compare_html(report, result.diff_image(), result.cause_map)  # built before anything is written
    if report_path is not None:
        write_text_atomic(report_path, json.dumps(report, indent=2) + "\n")
    if diff_path is not None:
        write_png(diff_path, result.diff_image())
    if html_path is not None:
        write_text_atomic(html_path, page)
    return 0 if result.equivalent else 1


def cmd_info(args) -> int:
    import json

    from .drivers import installed
    from .environment import environment

    env = environment()
    env["project_drivers"] = {name: str(icd) for name, icd in installed().items()}
    if args.json:
        print(json.dumps(env, indent=2))
    else:
        width = max(len(k) for k in env)
        for key, value in env.items():
            shown = " ".join(value) if isinstance(value, list) else value
            if isinstance(value, dict):
                shown = ", ".join(f"{k} ({v})" for k, v in value.items()) or "none (scripts/drivers.sh installs them)"
            print(f"{key:<{width}}  {shown}")
    return 0


def main(argv=None) -> int:
    # Before numpy loads: OpenBLAS would start a thread per core for 4x4 matrix products (a small render:
    # 262 -> 238 ms CPU with one).
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    argv = sys.argv[1:] if argv is None else list(argv)
    import warnings

    from .cliargs import version_text, wants_version
    from .errors import RendererError, one_line, warnings_as_lines

    if not os.environ.get("RENDERER_DEBUG"):
        # numpy's overflow/invalid warnings are not for the user: what they flag is refused with one
        # error line (values beyond float32, non-finite clip coordinates) or is harmless.
        warnings.filterwarnings("ignore", category=RuntimeWarning)
    warnings_as_lines()  # ShaderWarning (a shader that never writes out_color) -> one `warning:` line
    verbose = wants_version(argv)
    try:
        if verbose is not None:
            print(version_text(verbose))
            return 0
        parser = build_parser(argv)
        if not argv:  # no command: the help, on stdout, and exit 2 as argparse does for a missing argument
            parser.print_help()
            return 2
        args = parser.parse_args(argv)
        if hasattr(args, "timeout"):  # the commands that render
            from .deadline import set_timeout, timeout

            set_timeout(args.timeout)
            timeout()  # a bad RENDERER_TIMEOUT is refused before any work
        if getattr(args, "driver", None) is not None:
            from .drivers import select

            select(args.driver)
        if args.func is not cmd_render:
            started()  # render calls it itself, once its heavy modules are in (renderer/startup.py)
        return args.func(args)
    except RendererError as exc:
        _abandon_if_busy(f"error: {one_line(str(exc))}", exc.exit_code)
        print(f"error: {one_line(str(exc))}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        _abandon_if_busy("error: interrupted", 130)
        print("error: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (`renderer ... | head`): stop quietly, as other command-line tools do.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except RecursionError:
        print("error: input nested too deeply", file=sys.stderr)
        return 2
    except Exception as exc:  # a bug of ours: one line for the user, the traceback on request
        import errno

        if isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT):  # the disk, not us
            from .files import write_failure

            print(f"error: {write_failure(exc.filename or 'output', exc)}", file=sys.stderr)  # escaped (InputError)
            return 2
        if os.environ.get("RENDERER_DEBUG"):
            raise
        print(one_line(f"error: internal failure ({type(exc).__name__}: {exc}); "
                       "rerun with RENDERER_DEBUG=1 for a traceback"), file=sys.stderr)
        return 1


def _abandon_if_busy(line: str, code: int):
    """After a timeout or Ctrl-C during a frame lavapipe is still running the shader: print, and end the
    process now. A normal exit would wait for lavapipe's threads (a vkDeviceWaitIdle sat out the shader)."""
    waits = sys.modules.get("renderer.vulkan.waits")
    if waits is not None and waits.abandoned():
        print(line, file=sys.stderr)
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)


if __name__ == "__main__":
    sys.exit(main())
