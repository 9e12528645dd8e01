"""Client side of shipping: a job -> the scene text and every file it reads, by content hash.

Takes a `Job`; hands on a `Bundle`: the scene text, the files (meshes, custom shaders,
whatever those `#include`, twins) under their absolute client paths with SHA-256 digests,
the directories that must exist (the scene's, its include directories), and the keys that
hold absolute paths (the worker points them into its copy). File contents go to a shared
`store` (digest -> bytes) so each distinct file is read and sent once per batch. The scene
itself is not validated here: the worker does that with the loader, so a bad scene or
override fails its job with the exact line `renderer render` prints. Files that do not
exist are simply not shipped; the worker's loader then reports them as render would.
"""

from __future__ import annotations

import copy
import hashlib
import json
import os
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError
from ..files import read_regular, read_text
from .spec import Job

_INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]([^">]+)[">]', re.MULTILINE)
_SHADER_KEYS = ("vertex", "fragment", "twin")


@dataclass(frozen=True)
class Bundle:
    text: str | None  # the scene file's text; None when it could not be read (then `error`)
    error: str | None  # the line `renderer render` prints when the scene cannot even be read
    scene_dir: str  # absolute (lexical) directory of the scene on the client
    files: tuple[tuple[str, str], ...]  # (absolute client path, sha256)
    dirs: tuple[str, ...]  # absolute client directories the scene names (they must exist on the worker)
    absolute_keys: tuple[tuple[str, str], ...]  # (key path, absolute path) for values written as absolute paths
    digest: str  # of everything the job's image depends on: resume trusts a PNG only for the same digest


class InputGatherer:
    """Reads each scene and file once; `store` maps digest -> bytes for everything gathered."""

    def __init__(self):
        self.store: dict[str, bytes] = {}
        self._texts: dict[str, str | Exception] = {}
        self._files: dict[str, str | None] = {}

    def bundle(self, job: Job) -> Bundle:
        scene_path = os.path.abspath(job.shown)
        scene_dir = os.path.dirname(scene_path)
        text = self._text(job.shown)
        if isinstance(text, Exception):
            return Bundle(None, _unreadable(job), scene_dir, (), (), (), "")
        files: dict[str, str] = {}
        dirs = {scene_dir}
        absolute: list[tuple[str, str]] = []
        references = [(key, os.path.normpath(os.path.join(scene_dir, value)), os.path.isabs(value), kind)
                      for key, value, kind in _references(text, job.overrides)]
        dirs |= {target for _, target, _, kind in references if kind == "include"}  # searched by every shader
        dirs |= set(job.include_dirs)  # the job's own (`include`, as -I)
        for key, target, is_absolute, kind in references:
            if is_absolute:
                absolute.append((key, target))
            if (kind != "include" and self._add(target, files, kind if kind in ("mesh", "texture") else "shader")
                    and kind in ("vertex", "fragment")):
                self._add_includes(target, files, dirs)
        identity = [text, sorted(files.items()), sorted(dirs), sorted(absolute), job.overrides, job.frame,
                    job.frames, job.orbit, job.fps]
        if job.defines:  # only when given: the digests of batches before `defines` stay valid for --resume
            identity.append(sorted(job.defines.items()))
        digest = hashlib.sha256(json.dumps(identity, default=repr).encode()).hexdigest()
        return Bundle(text, None, scene_dir, tuple(sorted(files.items())), tuple(sorted(dirs)), tuple(absolute),
                      digest)

    def _text(self, shown: str):
        if shown not in self._texts:
            try:
                # The loader's guard: a FIFO or /dev/zero named as a scene is refused, never read.
                self._texts[shown] = read_text(shown, "scene", "scene file")
            except InputError as exc:
                self._texts[shown] = exc
        return self._texts[shown]

    def _add(self, path: str, found: dict, kind: str = "shader") -> bool:
        """Gather `path` if it is a regular file within its limit; anything else is left to the worker's
        loader, which refuses it with the line `renderer render` prints."""
        if path not in self._files:
            try:
                data = read_regular(path, kind)
            except (OSError, ValueError):
                data = None
            digest = None if data is None else hashlib.sha256(data).hexdigest()
            if digest is not None:
                self.store[digest] = data
            self._files[path] = digest
        if self._files[path] is None:
            return False
        found[path] = self._files[path]
        return True

    def _add_includes(self, shader: str, files: dict, dirs: set):
        """Every file an `#include` may resolve to, as glslang looks (renderer/files.py check_includes): beside
        the including file and each file that included it (the user's shader among them), then the include
        dirs. Shipping a candidate too many is harmless; glslang then picks the same one it picks on the client."""
        pending = [(shader, ())]  # a file, and the folders of the files that included it, innermost first
        seen = set()
        while pending:
            current, includers = pending.pop()
            if (current, frozenset(includers)) in seen:
                continue
            seen.add((current, frozenset(includers)))
            digest = self._files.get(current)
            try:
                text = self.store[digest].decode("utf-8", errors="replace")
            except KeyError:
                continue
            chain = (os.path.dirname(current), *includers)
            search = list(dict.fromkeys(chain)) + sorted(d for d in dirs)
            for name in _INCLUDE.findall(text):
                for directory in search:
                    candidate = os.path.normpath(os.path.join(directory, name))
                    if self._add(candidate, files):
                        pending.append((candidate, chain))


def _unreadable(job: Job) -> str:
    from ..scene import load_scene

    try:
        load_scene(job.shown, job.overrides)
    except InputError as exc:
        return f"error: {exc}"
    return f"error: {job.shown}: cannot read scene file"


def _references(text: str, overrides: dict):
    """(key path, path as written, kind) of every file or directory the scene names after the overrides.
    A scene that does not parse or take its overrides names nothing: the worker reports why."""
    from ..scene.load import _apply_override
    from ..scene.meshes import MESH_FILE_SUFFIXES

    try:
        data = tomllib.loads(text)
        if overrides:
            data = copy.deepcopy(data)
            for dotted, value in overrides.items():
                _apply_override(data, dotted, value)
    except (tomllib.TOMLDecodeError, InputError):
        return
    shaders = data.get("shaders")
    if isinstance(shaders, dict):
        for key in _SHADER_KEYS:
            if isinstance(shaders.get(key), str):
                yield f"shaders.{key}", shaders[key], key
        include = shaders.get("include")
        for i, d in enumerate(include if isinstance(include, list) else []):
            if isinstance(d, str):
                yield f"shaders.include.{i}", d, "include"
    textures = data.get("textures")
    for i, texture in enumerate(textures if isinstance(textures, list) else []):
        if isinstance(texture, dict) and isinstance(texture.get("file"), str):
            yield f"textures.{i}.file", texture["file"], "texture"
    objects = data.get("objects")
    for i, obj in enumerate(objects if isinstance(objects, list) else []):
        if not isinstance(obj, dict):
            continue
        mesh = obj.get("mesh")
        if isinstance(mesh, str) and Path(mesh).suffix.lower() in MESH_FILE_SUFFIXES:
            yield f"objects.{i}.mesh", mesh, "mesh"
        for key in _SHADER_KEYS:
            if isinstance(obj.get(key), str):
                yield f"objects.{i}.{key}", obj[key], key
