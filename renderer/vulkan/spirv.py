"""Shader compilation: a program variant -> SPIR-V per stage, through glslangValidator, cached on disk.

Takes a `ProgramKey` (built-in shading model or the user's GLSL files, #defines,
include directories); hands SPIR-V bytes to the pipeline builder. A user's shader
file is a GLSL body without `#version`: it is compiled through a two-line wrapper
that includes the project's interface header (shaders/interface_<stage>.glsl) and
then the user's file, so glslang reports errors against the user's own file and
line, and against included files by their path. Those errors become one
`InputError` (exit 2), mapped by compile_errors.py.

Cache: an entry is keyed by the compiler, the main source text, the defines and
the include path, and it stores the files the compile read (glslang's depfile)
with their hashes; a hit re-hashes them, so an edit to any include recompiles and
nothing else does. Both stages compile in parallel processes.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
from collections import OrderedDict
from pathlib import Path

from .. import tempfiles
from ..cachedir import cache_dir  # noqa: F401 - spirvcache and callers use it from here
from ..errors import RenderError
from ..scene.variant import ProgramKey
from . import spirvcache

# subprocess, tempfile and compile_errors are imported where a cache miss compiles: a warm start never does.

SHADER_DIR = Path(__file__).resolve().parent.parent.parent / "shaders"
STAGES = ("vert", "frag")
MEMORY_ENTRIES = 256  # SPIR-V modules kept in memory per compiler
BOUND_DIR = "bound"  # in a compile's folder: a fragment shader's copy with its textures' bindings




def _digest(path: Path) -> str | None:
    from .. import files

    try:
        return hashlib.sha256(files.read_regular(path, "shader")).hexdigest()  # a FIFO there must not block
    except (OSError, ValueError):
        return None


class ShaderCompiler:
    """Compiles and caches; `compiled` and `cache_hits` count what actually happened."""

    def __init__(self, shader_dir: Path = SHADER_DIR):
        self.shader_dir = Path(shader_dir)
        self.compiled = 0
        self.cache_hits = 0
        self._memory: OrderedDict[str, tuple[bytes, list]] = OrderedDict()  # bounded, least recent first
        self._glslang = shutil.which("glslangValidator")
        self.last_dependencies: set[Path] = set()
        self._checked_outputs: set[tuple] = set()  # fragment modules checked for writing out_color

    def _compiler_id(self) -> str:
        if self._glslang is None:
            raise RenderError("glslangValidator not found (Debian package glslang-tools)")
        st = os.stat(self._glslang)
        return f"{self._glslang}:{st.st_size}:{int(st.st_mtime)}"

    # ------------------------------------------------------------ sources

    def _stage_plan(self, program: ProgramKey, stage: str) -> tuple[Path | None, str, list[str], dict]:
        """(user file or None, main source text, include dirs, defines) of one stage. A fragment shader that
        declares textures is included as its copy with their bindings (samplers.bound), in BOUND_DIR."""
        user = program.vertex_shader if stage == "vert" else program.fragment_shader
        defines = dict(program.defines())
        includes = [str(d) for d in program.include_dirs] + [str(self.shader_dir)]
        if user is None:
            return None, (self.shader_dir / f"mesh.{stage}").read_text(), includes, defines
        user = Path(user)
        included = f"{BOUND_DIR}/{user.name}" if program.samplers and stage == "frag" else user.name
        wrapper = ("#version 450\n#extension GL_GOOGLE_include_directive : require\n"
                   f'#include "interface_{stage}.glsl"\n')
        # The user's main() becomes user_main(), run after the centroid varyings are read (fragment) and
        # before the centroid constant, the outputs' or the capture writes.
        before, after = [], []
        if program.centroid:
            (before if stage == "frag" else after).append("centroid_varyings" if stage == "frag"
                                                          else "centroid_vertex")
        if program.outputs and stage == "frag":
            wrapper += '#include "outputs_frag.glsl"\n'
            after.append("write_outputs")
        elif program.capture:
            wrapper += f'#include "capture_{stage}.glsl"\n'
            after.append("capture_vertex" if stage == "vert" else "capture_fragment")
        if not before and not after:
            wrapper += f'#include "{included}"\n'
        else:
            calls = "".join(f"    {name}();\n" for name in before + ["user_main"] + after)
            wrapper += f'#define main user_main\n#include "{included}"\n#undef main\nvoid main() {{\n{calls}}}\n'
        return user, wrapper, [str(user.parent)] + includes, defines

    def program(self, program: ProgramKey) -> dict[str, bytes]:
        """SPIR-V of both stages of `program`."""
        out: dict[str, bytes] = {}
        pending = {}
        self.last_dependencies = set()
        for stage in STAGES:
            user, text, includes, defines = self._stage_plan(program, stage)
            key = hashlib.sha256(json.dumps([self._compiler_id(), stage, text, str(user), includes,
                                             sorted(defines.items())]).encode()).hexdigest()
            hit = self._lookup(key)
            if hit is not None:
                out[stage], deps = hit
                self.last_dependencies.update(Path(p) for p, _ in deps)
                self.cache_hits += 1
            else:
                pending[stage] = (key, user, text, includes, defines)
        if pending:
            for stage, (spv, deps) in self._compile(pending).items():
                key = pending[stage][0]
                self._store(key, spv, deps)
                self.last_dependencies.update(Path(p) for p, _ in deps)
                out[stage] = spv
                self.compiled += 1
        if program.fragment_shader is not None and not program.capture:
            checked = (program.fragment_shader, hashlib.sha256(out["frag"]).digest())
            if checked not in self._checked_outputs:  # once per module, not once per frame
                self._checked_outputs.add(checked)
                _check_writes_out_color(out["frag"], Path(program.fragment_shader))
        return out

    def _lookup(self, key: str):
        entry = self._memory.get(key)
        if entry is None:
            entry = spirvcache.read(cache_dir() / "spirv", key)  # checksummed: a corrupted entry is a miss
            if entry is None:
                return None
        spv, deps = entry
        if any(_digest(Path(path)) != digest for path, digest in deps):
            return None
        self._remember(key, entry)
        return entry

    def _remember(self, key: str, entry):
        self._memory[key] = entry
        self._memory.move_to_end(key)
        while len(self._memory) > MEMORY_ENTRIES:
            self._memory.popitem(last=False)

    def _store(self, key: str, spv: bytes, deps: list):
        self._remember(key, (spv, deps))
        spirvcache.write(cache_dir() / "spirv", key, spv, deps)

    # ------------------------------------------------------------ compiling

    def _compile(self, pending: dict) -> dict[str, tuple[bytes, list]]:
        import subprocess
        import tempfile

        tempfiles.sweep(tempfile.gettempdir(), tempfiles.COMPILE_DIR)  # folders of killed compiles
        with tempfile.TemporaryDirectory(prefix=tempfiles.compile_prefix()) as tmp:
            folders = _Aliases(tmp)
            procs = {}
            for stage, (_key, user, text, includes, defines) in pending.items():
                if user is None:
                    source = self.shader_dir / f"mesh.{stage}"
                else:
                    source = Path(tmp) / f"main.{stage}"
                    source.write_text(text)
                    if f'#include "{BOUND_DIR}/' in text:  # the user's file with its samplers' bindings
                        copy = Path(tmp) / BOUND_DIR / user.name
                        copy.parent.mkdir(exist_ok=True)
                        from .. import files
                        from ..scene import samplers

                        copy.write_text(samplers.bound(files.read_regular(user, "shader").decode("utf-8", "replace")))
                        folders.bind(str(copy.parent), str(user.parent))
                target, depfile = Path(tmp) / f"{stage}.spv", Path(tmp) / f"{stage}.d"
                cmd = [self._glslang, "-V", "--target-env", "vulkan1.3", "-S", stage, "-o", str(target),
                       "--depfile", str(depfile)]
                cmd += ["-I" + folders.alias(d) for d in includes]
                cmd += [f"-D{k}={v}" for k, v in sorted(defines.items())]
                cmd.append(str(source))
                procs[stage] = (subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                                 text=True, errors="replace", cwd=tmp), target, depfile, user,
                                defines)
            results = {}
            failure = None
            for stage, (proc, target, depfile, user, defines) in procs.items():
                log = _communicate(proc, [p[0] for p in procs.values()], user or f"the {stage} shader")
                if proc.returncode != 0:
                    failure = failure or (stage, log, user, defines, procs[stage][0].args)
                    continue
                deps = [folders.real(p) for p in _parse_depfile(depfile.read_text(errors="replace"))
                        if Path(p).name != f"main.{stage}"]
                if user is not None:
                    deps.append(str(user))
                deps = sorted({str(Path(p).resolve()) for p in deps})
                results[stage] = (target.read_bytes(), [(p, _digest(Path(p))) for p in deps])
            if failure:
                from .compile_errors import compile_error

                stage, log, user, defines, cmd = failure
                raise compile_error(stage, log, user, defines, self.shader_dir,
                                    lambda d, cascade, cmd=cmd, tmp=tmp: _rerun(cmd, d, cascade, tmp),
                                    real_path=folders.real, include_dirs=pending[stage][3])
            return results


class _Aliases:
    """Include folders as glslang is given them. glslang writes an included file's path unquoted into the
    `#line` directives it emits (a `"` in a folder's name is a bogus `#line` error), cannot include from a
    folder whose name holds `\\` or a newline, and escapes spaces in its depfile: such a folder is passed
    as a plain-named symlink in the compile's temporary folder, and `real` maps what glslang reports
    (errors, dependencies) back to the user's path.
    """

    _PLAIN = re.compile(r"[A-Za-z0-9_./+@,:=~-]+")

    def __init__(self, tmp: str):
        self._tmp = tmp
        self._links: dict[str, str] = {}  # user's folder -> alias
        self._copies: dict[str, str] = {}  # folder of rewritten copies -> the user's folder they stand for

    def alias(self, folder: str) -> str:
        if self._PLAIN.fullmatch(folder):
            return folder
        if folder not in self._links:
            link = os.path.join(self._tmp, f"include-{len(self._links)}")
            os.symlink(folder, link)
            self._links[folder] = link
        return self._links[folder]

    def bind(self, copies: str, folder: str):
        """`copies` holds files standing for the same names in `folder`: what glslang reports there is the user's."""
        self._copies[copies] = folder

    def real(self, path: str) -> str:
        for folder, link in self._links.items():
            if path == link or path.startswith(link + "/"):
                return folder + path[len(link):]
        for copies, folder in self._copies.items():
            if path.startswith(copies + "/"):
                return folder + path[len(copies):]
        return path


def _check_writes_out_color(spirv: bytes, user: Path):
    from .reflect import discards, writes_output

    if not writes_output(spirv, "out_color"):
        import warnings

        from ..errors import ShaderWarning, shown_path

        # A discarded fragment leaves the attachment as it was (the background), not transparent black.
        outcome = ("the pixels it discards keep the background, the others come out transparent black"
                   if discards(spirv) else "its pixels come out transparent black")
        warnings.warn(ShaderWarning(f"{shown_path(user)}: the fragment shader never writes out_color; {outcome}"),
                      stacklevel=2)


def _communicate(proc, all_procs, shown) -> str:
    """glslang's output; a compile still running at the --timeout (a preprocessor bomb: 2^40 tokens) is
    killed, with its sibling, and refused like a runaway shader."""
    import subprocess

    from .. import deadline
    from ..errors import shown_path

    try:
        return proc.communicate(timeout=deadline.timeout())[0]
    except subprocess.TimeoutExpired:
        for other in all_procs:
            other.kill()
            other.wait()
        raise deadline.DeadlineExceeded(f"{shown_path(shown)}: glslang was still compiling after "
                                        f"{deadline.timeout():g} s (--timeout or {deadline.ENV}); a macro "
                                        "expanding exponentially?") from None


def _parse_depfile(text: str) -> list[str]:
    _, _, deps = text.partition(":")
    return deps.replace("\\\n", " ").split()


def _rerun(cmd: list, defines: dict, cascade: bool, cwd: str) -> str:
    """glslang's log for the failed compile again, with other defines and/or cascading errors (-C)."""
    import subprocess

    *options, source = cmd  # the source file is the last argument (see _compile)
    cmd = (options[:1] + (["-C"] if cascade else []) + [a for a in options[1:] if not a.startswith("-D")]
           + [f"-D{k}={v}" for k, v in sorted(defines.items())] + [source])
    try:
        return subprocess.run(cmd, capture_output=True, text=True, errors="replace", cwd=cwd, timeout=60).stdout
    except (OSError, subprocess.SubprocessError):
        return ""
