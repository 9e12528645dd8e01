"""The batch SPEC: a TOML file of [[jobs]] in, the list of single renders (`Job`) out.

Validated like a scene file (the loader's own table checks, so errors read
`error: SPEC:LINE: jobs[1].sweep: ...`); anything wrong with the SPEC itself is one
InputError (exit 2) before anything runs. What a job's scene and overrides mean is
not judged here: a bad scene or override is a failed job, reported by the worker with
the line `renderer render` would print, naming the SPEC line that set the override.
Each job is one PNG: a `sweep` expands into every combination (named by its values),
`frames` into one job per frame. `jobs_from_data` takes the same tables from Python
(`renderer.batch`), with errors at the caller's line.
"""

from __future__ import annotations

import hashlib
import itertools
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

from .. import files
from ..scene.load import MAX_DIMENSION, _array, _Context, _section, _Table, defines_table, parse_toml
from ..scene.locate import KeyLines

_NAME = re.compile(r"[^/\\\x00]+")
MAX_JOBS = 100_000  # expanded jobs (sweep combinations x frames) of one SPEC; [limits] jobs raises it
# The SPEC's tables and their keys (hints for a misspelled one come from here, as for a scene).
SPEC_KEYS = {
    "spec": ("limits", "jobs"),
    "limits": ("jobs",),
    "jobs": ("scene", "name", "set", "sweep", "frames", "orbit", "fps", "defines", "include", "width", "height",
             "samples", "outputs"),
}
MAX_ID_BYTES = 200  # a job's PNG is <id>.png, and file systems take 255 bytes a name (with room for temporaries)


@dataclass(frozen=True)
class Job:
    index: int  # position in the expanded SPEC order
    id: str  # unique in the batch; the PNG is OUTDIR/<id>.png
    scene: str  # as written in the SPEC
    shown: str  # the scene path `renderer render` would be given from here (SPEC dir joined), as it prints it
    overrides: dict = field(default_factory=dict)  # key path -> value: set and sweep merged
    frame: int | None = None
    frames: int = 1
    orbit: float = 0.0
    fps: float = 30.0
    outputs: tuple[str, ...] = ()  # beyond the color PNG (renderer/outputs.py): "depth", "normal", "object_id"
    defines: dict = field(default_factory=dict)  # as render -D: macro name -> value (a string)
    include_dirs: tuple = ()  # as render -I: absolute client paths
    origins: dict = field(default_factory=dict)  # override key path -> (SPEC file, line) that set it

    @property
    def output(self) -> str:
        return f"{self.id}.png"

    @property
    def output_files(self) -> dict[str, str]:
        """Each array the job's `outputs` write (the API's key) -> its file name in OUTDIR."""
        from ..outputs import OUTPUT_FILES

        return {key: f"{self.id}.{key}{suffix}" for name in self.outputs for key, suffix in OUTPUT_FILES[name]}


def load_spec(path: str | os.PathLike) -> list[Job]:
    shown = str(path)
    text = files.read_text(path, "spec", "SPEC file")  # a regular file within RENDERER_MAX_SPEC_BYTES
    data = parse_toml(text, shown)
    lines = KeyLines(text)
    return jobs_from_data(data, shown, lambda path: (shown, lines.line_of(path)), os.path.dirname(shown))


def jobs_from_data(data: dict, shown: str, locate, spec_dir: str) -> list[Job]:
    """The SPEC's tables (TOML's types) -> the expanded jobs; `locate(key path) -> (file, line)` for errors and
    for the origin of each override; paths are relative to `spec_dir`."""
    ctx = _Context(shown, locate, Path(spec_dir or "."))
    top = _Table(ctx, data, (), SPEC_KEYS["spec"])
    limits = _section(top, "limits", known=SPEC_KEYS["limits"])
    max_jobs = limits.take("jobs", "int", default=MAX_JOBS, minimum=1)
    limits.finish()
    raw_jobs = _array(top, "jobs")
    top.finish()
    if not raw_jobs:
        ctx.error(("jobs",), "the SPEC has no jobs: add [[jobs]] tables with a `scene`")
    jobs: list[Job] = []
    seen: dict[str, tuple] = {}
    for i, raw in enumerate(raw_jobs):
        for job in _expand(ctx, raw, ("jobs", i), spec_dir, len(jobs), max_jobs):
            if job.id in seen:
                ctx.error(("jobs", i, "name"), f"job '{job.id}' would overwrite the output of {_where(seen[job.id])}; "
                          "give the jobs distinct names")
            seen[job.id] = ("jobs", i)
            jobs.append(job)
    return jobs


def _where(path: tuple) -> str:
    return f"jobs[{path[1]}]"


def _expand(ctx: _Context, raw, path: tuple, spec_dir: str, start: int, max_jobs: int) -> list[Job]:
    t = _Table(ctx, raw, path, SPEC_KEYS["jobs"])
    scene = t.take("scene", "str")
    if not scene:
        ctx.error(path + ("scene",), "must name a scene file")
    name = t.take("name", "str", default=None)
    if name is None:
        name = Path(scene).stem
    elif not _NAME.fullmatch(name) or name.startswith("."):
        ctx.error(path + ("name",), f"'{name}' is not a file name (no '/', not starting with '.')")
    overrides = _key_paths(ctx, t, "set", path)
    sweep = _key_paths(ctx, t, "sweep", path)
    for key, values in sweep.items():
        if not isinstance(values, list) or not values:
            ctx.error(path + ("sweep",), f"'{key}': a sweep is a non-empty array of values")
        if key in overrides:
            ctx.error(path + ("sweep",), f"'{key}' is both in `set` and in `sweep`")
    frames = t.take("frames", "int", default=None, minimum=1)
    orbit = t.take("orbit", "float", default=None)
    fps = t.take("fps", "float", default=None, above=0.0)
    outputs = _outputs(ctx, t.take("outputs", "list", default=[]), path + ("outputs",))
    if frames is None and (orbit is not None or fps is not None):
        ctx.error(path + ("orbit" if orbit is not None else "fps",), "applies to a turntable: add `frames`")
    origins = {key: ctx.locate(path + ("set", key)) for key in overrides}
    origins |= {key: ctx.locate(path + ("sweep", key)) for key in sweep}
    # As render's --width, --height, --samples: the job's output size, over the scene's.
    for key, limits in (("width", {"minimum": 1, "maximum": MAX_DIMENSION}),
                        ("height", {"minimum": 1, "maximum": MAX_DIMENSION}), ("samples", {"choices": (1, 4)})):
        value = t.take(key, "int", default=None, **limits)
        if value is not None:
            dotted = f"output.{key}"
            if dotted in overrides or dotted in sweep:
                ctx.error(path + (key,), f"the job sets {dotted} in `{'set' if dotted in overrides else 'sweep'}` "
                          "too; keep one")
            overrides[dotted] = value
            origins[dotted] = ctx.locate(path + (key,))
    defines = defines_table(ctx, t)  # as render's -D
    include_dirs = []
    for k, d in enumerate(t.take("include", "list", default=[])):
        directory = os.path.normpath(os.path.join(os.path.abspath(spec_dir or "."), d)) if isinstance(d, str) else None
        if directory is None or not os.path.isdir(directory):
            ctx.error(path + ("include", k), f"not a directory: {d}")
        include_dirs.append(directory)
    t.finish()
    shown = str(Path(os.path.join(spec_dir, scene)))
    reason = files.problem(shown, "scene")
    if reason is not None and reason != "file not found":  # a missing scene is the job's failure, as render's
        ctx.error(path + ("scene",), f"{scene}: {reason}")
    # Counted before anything is built: 10^6 combinations or 10^8 frames must not fill memory first.
    count = math.prod(len(values) for values in sweep.values()) * (frames or 1)
    if start + count > max_jobs:
        ctx.error(path + ("sweep" if sweep else "frames",),
                  f"the SPEC expands to {start + count:,} jobs, over the limit of {max_jobs:,} "
                  "(raise it with [limits] jobs = N)")
    combos = list(itertools.product(*sweep.values())) if sweep else [()]
    bases = [name + "".join(f"_{_label(key)}-{_value_text(v)}" for key, v in zip(sweep, values, strict=True))
             for values in combos]
    if len(set(bases)) < len(bases):  # values that read the same in a file name (8 and 8.0, "a/b" and "a_b")
        width = len(str(len(combos) - 1))
        bases = [f"{name}_{c:0{width}d}" for c in range(len(combos))]
    jobs = []
    for base, values in zip(bases, combos, strict=True):
        merged = dict(overrides) | dict(zip(sweep, values, strict=True))
        for frame in range(frames) if frames is not None else [None]:
            job_id = _short_id(base if frame is None else f"{base}_{frame:04d}")
            jobs.append(Job(start + len(jobs), job_id, scene, shown, merged, frame, frames or 1,
                            orbit or 0.0, 30.0 if fps is None else fps, defines=dict(defines),
                            include_dirs=tuple(include_dirs), origins=dict(origins), outputs=outputs))
    return jobs


def _label(key: str) -> str:
    """A swept key path as a file name shows it: its last name (`materials.0.shininess` -> shininess), with a
    trailing index joined on (`camera.eye.2` -> eye2)."""
    parts = key.split(".")
    names = [p for p in parts if not p.isdigit()] or parts
    label = names[-1] + (parts[-1] if parts[-1].isdigit() and names[-1] != parts[-1] else "")
    return _file_safe(label)


def _value_text(value) -> str:
    """A swept value in a file name: a whole float as an integer (8.0 -> 8), true/false, a string as written."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    if isinstance(value, int | float | str):
        return _file_safe(str(value))
    import json

    return _file_safe(json.dumps(value, separators=(",", ":"), default=str))


def _file_safe(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._+-]", "_", text) or "_"


def _outputs(ctx: _Context, names: list, path: tuple) -> tuple[str, ...]:
    """`outputs = ["depth", "object_id"]`: the API's output names beyond color, checked as a scene key is."""
    from ..outputs import OUTPUT_FILES

    for i, name in enumerate(names):
        if not isinstance(name, str):
            ctx.error(path + (i,), f"must be a string ({', '.join(OUTPUT_FILES)})", TypeError)
        if name not in OUTPUT_FILES:
            import difflib

            close = difflib.get_close_matches(name, OUTPUT_FILES, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            ctx.error(path + (i,), f"'{name}' is not one of {', '.join(OUTPUT_FILES)}{hint}")
    return tuple(name for name in OUTPUT_FILES if name in names)


def _short_id(job_id: str) -> str:
    """`job_id` if its PNG's name fits a file system, else its start and a hash of the whole (still unique)."""
    if len(job_id.encode()) <= MAX_ID_BYTES:
        return job_id
    digest = hashlib.sha256(job_id.encode()).hexdigest()[:16]
    head = job_id.encode()[:MAX_ID_BYTES - 17].decode(errors="ignore")  # whole characters only
    return f"{head}-{digest}"


def _key_paths(ctx: _Context, t: _Table, key: str, path: tuple) -> dict:
    """`set` / `sweep` as key path -> value; dotted bare keys (output.width = 1) nest tables, so flatten them."""
    t._known(key)
    table = t.data.get(key, {})
    t.taken.add(key)
    if not isinstance(table, dict):
        ctx.error(path + (key,), "must be a table of key paths, e.g. { \"output.width\" = 200 }")
    flat: dict = {}

    def walk(prefix: str, node: dict):
        for k, v in node.items():
            dotted = f"{prefix}.{k}" if prefix else str(k)
            if isinstance(v, dict):
                walk(dotted, v)
            else:
                flat[dotted] = v

    walk("", table)
    return flat
