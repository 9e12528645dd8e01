"""Shader compilation: GLSL program variant -> SPIR-V, through glslangValidator, cached on disk.

Takes a `ProgramKey` (its #defines) and the GLSL files in shaders/; hands SPIR-V
bytes to the pipeline builder. The cache key is a hash of every source file the
program includes, the defines, and the compiler's identity, so an edit to any of
them recompiles and nothing else does. Both stages compile in parallel processes.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from ..errors import RenderError

SHADER_DIR = Path(__file__).resolve().parent.parent.parent / "shaders"
STAGES = {"vert": "vert", "frag": "frag"}


def cache_dir() -> Path:
    root = os.environ.get("RENDERER_CACHE_DIR")
    if root:
        return Path(root)
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "renderer"


class ShaderCompiler:
    """Compiles and caches; `compiled` and `cache_hits` count what actually happened."""

    def __init__(self, shader_dir: Path = SHADER_DIR):
        self.shader_dir = Path(shader_dir)
        self.compiled = 0
        self.cache_hits = 0
        self._memory: dict[str, bytes] = {}
        self._glslang = shutil.which("glslangValidator")

    def _compiler_id(self) -> str:
        if self._glslang is None:
            raise RenderError("glslangValidator not found (Debian package glslang-tools)")
        st = os.stat(self._glslang)
        return f"{self._glslang}:{st.st_size}:{int(st.st_mtime)}"

    def _sources_digest(self) -> bytes:
        # Every .glsl/.vert/.frag of the shader dir: includes are few and small, and hashing them
        # all is simpler and safer than parsing #include chains.
        h = hashlib.sha256()
        for path in sorted(self.shader_dir.glob("*")):
            if path.suffix in (".glsl", ".vert", ".frag"):
                h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
        return h.digest()

    def program(self, name: str, defines: dict[str, str]) -> dict[str, bytes]:
        """SPIR-V for `name`.vert and `name`.frag with `defines`."""
        base = hashlib.sha256()
        base.update(self._compiler_id().encode())
        base.update(self._sources_digest())
        base.update(repr(sorted(defines.items())).encode())
        out: dict[str, bytes] = {}
        pending = {}
        directory = cache_dir() / "spirv"
        for stage in STAGES:
            key = hashlib.sha256(base.digest() + f"{name}.{stage}".encode()).hexdigest()
            if key in self._memory:
                out[stage] = self._memory[key]
                self.cache_hits += 1
                continue
            cached = directory / f"{key}.spv"
            if cached.is_file():
                out[stage] = self._memory[key] = cached.read_bytes()
                self.cache_hits += 1
                continue
            pending[stage] = (key, cached)
        if pending:
            results = self._compile({stage: self.shader_dir / f"{name}.{stage}" for stage in pending}, defines)
            directory.mkdir(parents=True, exist_ok=True)
            for stage, spv in results.items():
                key, cached = pending[stage]
                _write_atomic(cached, spv)
                out[stage] = self._memory[key] = spv
                self.compiled += 1
        return out

    def _compile(self, sources: dict[str, Path], defines: dict[str, str]) -> dict[str, bytes]:
        self._compiler_id()
        with tempfile.TemporaryDirectory(prefix="renderer-spv-") as tmp:
            procs = {}
            for stage, source in sources.items():
                target = Path(tmp) / f"{stage}.spv"
                cmd = [self._glslang, "-V", "--target-env", "vulkan1.3", "-S", STAGES[stage],
                       "-I" + str(self.shader_dir), "-o", str(target)]
                cmd += [f"-D{k}={v}" for k, v in sorted(defines.items())]
                cmd.append(str(source))
                procs[stage] = (subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                                 text=True), target, source)
            results = {}
            for stage, (proc, target, source) in procs.items():
                log, _ = proc.communicate()
                if proc.returncode != 0:
                    raise RenderError(f"{source}: shader does not compile:\n{_errors_only(log)}")
                results[stage] = target.read_bytes()
            return results


def _errors_only(log: str) -> str:
    lines = [line for line in log.splitlines() if line.startswith(("ERROR", "WARNING"))]
    return "\n".join(lines or log.splitlines())


def _write_atomic(path: Path, data: bytes):
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
