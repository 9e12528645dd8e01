"""Command-line plumbing shared by every subcommand: one-line argparse errors, --version, option checks.

Takes raw arguments and parsed namespaces from renderer/cli.py; hands on either the
namespace or one `error: command line: ...` line with exit 2. `OneLineParser`
replaces argparse's usage block (subparsers inherit the class, so `diff`'s and
`bench`'s options are covered too); `check_render_options` refuses what argparse's
types let through (--fps 0, --frames 0, --orbit without a sequence).
"""

from __future__ import annotations

import argparse
import math
import sys

from .errors import InputError, one_line


class OneLineParser(argparse.ArgumentParser):
    """argparse with the project's error format: one line on stderr, exit 2."""

    def _print_message(self, message, file=None):
        # argparse drops a failed write: `--help` to a full disk would pass for a help printed.
        if message:
            (file or sys.stderr).write(message)

    def error(self, message: str):
        import re

        choice = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)$", message)
        if choice:  # a misspelled command or choice: what it was most likely meant to be
            import difflib

            options = re.findall(r"'([^']*)'", choice.group(2)) or choice.group(2).split(", ")
            # One wording on every Python: 3.12 and newer list the choices without quotes.
            listed = ", ".join(f"'{o}'" for o in options)
            message = f"{message[:choice.start()]}invalid choice: '{choice.group(1)}' (choose from {listed})"
            close = difflib.get_close_matches(choice.group(1), options, n=1)
            if close:
                message += f" (did you mean '{close[0]}'?)"
        command = self.prog.split(" ", 1)[1] if " " in self.prog else ""
        where = f"{command}: " if command else ""
        sys.stderr.write(f"error: command line: {where}{one_line(message)}\n")
        sys.exit(2)


def version_text(verbose: bool) -> str:
    """`renderer --version`: the package version; verbose adds the driver and the binding."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        text = f"renderer {version('renderer')}"
    except PackageNotFoundError:
        text = "renderer (not installed)"
    if not verbose:
        return text
    from .environment import environment

    env = environment()
    lines = [text, f"driver: {env['driver_name']} {env['driver_info']} ({env['device']}, Vulkan {env['api_version']})",
             f"mesa: {env['mesa_version']}, llvm: {env['llvm_version']}",
             f"vulkan binding: {env['binding_version']}"]
    return "\n".join(lines)


def wants_version(argv: list[str]) -> bool | None:
    """None unless the options before any command ask for --version; else whether -v was given too."""
    head = []
    for arg in argv:
        if not arg.startswith("-"):
            break
        head.append(arg)
    if "--version" not in head:
        return None
    return any(a in ("-v", "--verbose") for a in head)


def check_render_options(args):
    """The sequence options, checked before anything is loaded or written."""
    def refuse(message):
        raise InputError(message, file="command line")

    if args.frames < 1:
        refuse(f"--frames: must be >= 1, got {args.frames}")
    if not math.isfinite(args.fps) or args.fps <= 0:
        refuse(f"--fps: must be a positive number of frames per second, got {args.fps:g}")
    if not math.isfinite(args.orbit):
        refuse(f"--orbit: must be a finite number of degrees, got {args.orbit:g}")
    if args.orbit and args.frames < 2:
        refuse("--orbit turns the camera over a sequence: give --frames N (N >= 2) and an -o pattern "
               "such as frame_%04d.png")


def refuse_overwriting_scene(scene: str, outputs):
    """An output naming the scene file itself (`render same.png -o same.png`) would overwrite the input."""
    from .files import same_file

    for out in outputs:
        if out is not None and same_file(scene, out):
            raise InputError(f"{out}: is the scene file itself; writing it would destroy the input",
                             file="command line")


def scene_files(scene) -> set:
    """Every file a scene reads besides shader includes: the scene, its meshes, texture files, custom shaders,
    twins."""
    from pathlib import Path

    files = {Path(scene.path).resolve()}
    files |= {t.source for m in scene.materials for t in (m.diffuse_map, m.specular_map)
              if t is not None and t.source}
    for obj in scene.objects:
        if obj.mesh.source is not None:
            files.add(obj.mesh.source)
        if obj.shader is not None:
            files |= {p for p in (obj.shader.vertex, obj.shader.fragment, obj.shader.twin) if p is not None}
            files |= {t.source for t in obj.shader.textures if t.source}
    return files


def included_files(scene) -> set:
    """The real paths of the custom shaders and every file they #include, as glslang would find them; read
    from the sources, so known even when a shader does not compile (watch follows them then too)."""
    from pathlib import Path

    from .files import check_includes

    project_shaders = Path(__file__).resolve().parent.parent / "shaders"
    included: set = set()
    for obj in scene.objects:
        for source in (obj.shader.vertex, obj.shader.fragment) if obj.shader is not None else ():
            if source is not None:
                check_includes(source, [Path(source).parent, *scene.include_dirs, project_shaders], included)
    return included


def refuse_overwriting_inputs(scene, outputs, frames: int = 1):
    """After loading: no output (a sequence's every frame) may be a file the scene reads: a mesh, a custom
    shader, what it #includes, a twin (`-o toon.frag` would replace the shader with a PNG)."""
    import os

    inputs = {os.path.realpath(p) for p in scene_files(scene)} | included_files(scene)
    for out in outputs:
        if out is None:
            continue
        for index in range(frames) if "%" in str(out) and frames > 1 else [None]:
            path = str(out) if index is None else str(out) % index
            if os.path.realpath(path) in inputs:
                raise InputError(f"{path}: is a file the scene reads; writing it would destroy the input",
                                 file="command line")


def define(text) -> tuple[str, str]:
    """A `-D NAME[=VALUE]` (or the golden plugin's render_options defines item): a bare NAME is 1, as a C
    compiler's -D takes it."""
    name, _, value = str(text).partition("=")
    return name.strip(), value if value else "1"
