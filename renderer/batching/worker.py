"""Worker side: one batch job on a Dask worker -> PNG bytes or the error line, with a warm renderer.

Takes a task (the job's scene text, overrides, frame, and the shipped files as
(client path, sha256, bytes)); hands back a result dict: status, error, png, seconds,
worker, and with --compare the equivalence. The shipped files are laid out once per
distinct content under the worker's local directory, mirroring their absolute client
paths, so the scene's relative paths (and `..`) resolve as on the client, and the scene
is loaded with the loader, named by the path the user wrote: errors are the lines
`renderer render` prints, with any path into the copy mapped back to the client's.
Each worker thread keeps one Session (Vulkan instance, device, pipelines, SPIR-V
cache) across jobs; mesh files are parsed once per content by the loader's cache.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import secrets
import shutil
import tempfile
import threading
import time
from pathlib import Path

_local = threading.local()
_lock = threading.Lock()


def run_job(task: dict, files: list) -> dict:
    """The Dask task: never raises for a job's own failure (that is its `error`); a worker dying is Dask's."""
    t0 = time.perf_counter()
    worker = _worker()
    address = worker.address if worker is not None else "local"
    if worker is not None:
        # Every start is an event on the scheduler: a start without a result was a worker lost mid-job.
        worker.log_event(task["topic"], {"job": task["id"], "worker": address})
    result = {"status": "error", "error": None, "png": None, "worker": address}
    tree = ""
    try:
        root = _root(worker)
        tree = _materialize(root, files, task["dirs"])
        overrides = dict(task["overrides"])
        overrides |= {key: tree + path for key, path in task["absolute_keys"]}
        result |= _render(task, root, tree, overrides)
    except Exception as exc:  # noqa: BLE001 - every failure becomes the job's one error line
        result["error"] = _error_line(exc, tree, task)
        from ..errors import InputError

        if not isinstance(exc, InputError):
            _drop_renderers()  # a device or internal failure: the next job starts from a fresh renderer
    result["seconds"] = round(time.perf_counter() - t0, 4)
    return result


def _render(task: dict, root: Path, tree: str, overrides: dict) -> dict:
    from ..output import write_png
    from ..scene import parse_scene

    scene = parse_scene(task["text"], task["shown"], base_dir=Path(tree + task["scene_dir"]), overrides=overrides,
                        defines=task.get("defines"), include_dirs=[tree + d for d in task.get("include_dirs", ())],
                        override_origins=task.get("origins"))
    if task["frames"] > 1:  # as `renderer render --frames N --orbit D --fps F` renders frame i
        scene = scene.at_frame(task["frame"], task["frames"], task["orbit"], task["fps"])
    if task["compare"]:
        from ..equivalence import check_comparable

        check_comparable(scene)  # what `renderer compare` refuses (fp16/fp64, no objects) fails the job first
    outputs = tuple(task.get("outputs", ()))
    if outputs:  # the arrays beyond color (renderer/outputs.py), each file encoded as `renderer render` writes it
        from ..outputs import check_scene, encode

        check_scene(scene, outputs, (task["shown"], None))
        arrays, details = _session(task["validation"]).render_details(scene, ("color", *outputs))
        image = arrays["color"]
    else:
        image, details = _session(task["validation"]).render_details(scene)
    _refuse_validation_messages(details["validation_messages"])
    # Encoded by the very function `renderer render` uses, so the bytes are what it would write.
    png_path = root / "png" / f"{secrets.token_hex(8)}.png"
    png_path.parent.mkdir(parents=True, exist_ok=True)
    try:
        write_png(png_path, image)
        # What the warm renderer had to build for this job (0 and 0 once it has seen the variant).
        out = {"status": "ok", "png": png_path.read_bytes(),
               "pipelines_built": details["stats"].get("pipelines_built"),
               "spirv_compiled": details["stats"].get("spirv_compiled")}
        if outputs:
            out["files"] = {key: encode(key, arrays[key]) for key in task["output_files"]}
    finally:
        with contextlib.suppress(OSError):
            png_path.unlink()
    if task["compare"]:
        out |= _compare(details["prepared"], task["validation"], image)  # the render's geometry, not prepared again
    return out


def _pixels_differ(a, b) -> int:
    """Pixels where two images differ in any channel, by compare's rule (NaN equals NaN); every pixel when the
    shapes do."""
    from ..equivalence import _differ

    if a.shape != b.shape:
        return a.shape[0] * a.shape[1]
    return int(_differ(a, b).reshape(*a.shape[:2], -1).any(-1).sum())


def _compare(scene, validation: bool, written) -> dict:
    from ..equivalence import compare_scene

    renderer = getattr(_local, "compare_renderer", None)
    if renderer is None or renderer.ctx.validation != validation:
        from ..vulkan import VulkanRenderer

        if renderer is not None:
            renderer.close()
        renderer = _local.compare_renderer = VulkanRenderer(validation=validation)
    before = len(renderer.validation_messages)
    result = compare_scene(scene, renderer)
    _refuse_validation_messages(renderer.validation_messages[before:])
    report = json.loads(json.dumps(result.report(), default=_plain))
    environment = report.pop("environment", None)
    # compare judges its capture variant's frame: the verdict is the written image's only if that is the
    # same image, bit for bit (NaN for NaN).
    differ = report["written_image_pixels_differ"] = _pixels_differ(written, result.vulkan_image)
    return {"equivalent": bool(result.equivalent) and not differ, "compare": report, "environment": environment}


def _refuse_validation_messages(messages: list):
    """As `renderer render --validation` and `renderer compare --validation` fail on any message."""
    from ..errors import RenderError

    if messages:
        raise RenderError(f"{len(messages)} validation message(s); first: {messages[0]}")


def _plain(value):
    """numpy scalars and arrays (and Paths) in a report -> JSON values."""
    if hasattr(value, "tolist"):
        return value.tolist()
    return str(value)


def _session(validation: bool):
    from ..api import Session

    session = getattr(_local, "session", None)
    if session is None or session.validation != validation:
        if session is not None:
            session.close()
        # keep_frame: a job of the same geometry as the last one (another frame, another value of a sweep)
        # loaded again from its text rewrites only the uniforms of the worker's kept frame.
        session = _local.session = Session("vulkan", validation, keep_frame=True)
    return session


def _drop_renderers():
    for name in ("session", "compare_renderer"):
        renderer = getattr(_local, name, None)
        setattr(_local, name, None)
        if renderer is not None:
            with contextlib.suppress(Exception):
                renderer.close()


def _worker():
    try:
        from distributed import get_worker

        return get_worker()
    except (ImportError, ValueError):
        return None  # called outside a Dask worker (tests, a debugger): same job, no events


def _root(worker) -> Path:
    base = worker.local_directory if worker is not None else tempfile.gettempdir()
    # Resolved: the loader resolves shader paths, and the error mapping compares against this prefix.
    root = (Path(base) / "renderer-batch").resolve()
    root.mkdir(parents=True, exist_ok=True)
    return root


def _materialize(root: Path, files: list, dirs: list) -> str:
    """The job's files under root/trees/<digest of paths and contents>/<absolute client path>; built once."""
    listing = sorted((path, digest) for path, digest, _ in files)
    ident = hashlib.sha256(json.dumps([listing, sorted(dirs)]).encode()).hexdigest()[:24]
    tree = root / "trees" / ident
    if tree.is_dir():
        return str(tree)
    staging = root / "trees" / f".{ident}.{secrets.token_hex(4)}"
    try:
        for directory in dirs:
            (staging / directory.lstrip("/")).mkdir(parents=True, exist_ok=True)
        for path, digest, data in files:
            if hashlib.sha256(data).hexdigest() != digest:
                raise OSError(f"shipped file {path} arrived damaged")
            target = staging / path.lstrip("/")
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)
        staging.mkdir(parents=True, exist_ok=True)
        with _lock:
            if not tree.is_dir():
                os.rename(staging, tree)  # atomic: a tree that exists is complete
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return str(tree)


def _error_line(exc: Exception, tree: str, task: dict) -> str:
    """The line `renderer render` would print on the client for this failure."""
    from ..errors import InputError, RendererError

    if not isinstance(exc, RendererError):
        return f"error: internal failure ({type(exc).__name__}: {exc})"
    if tree and isinstance(exc, InputError) and exc.file is not None:
        path = os.path.normpath(os.path.join(os.getcwd(), exc.file))
        if path.startswith(tree + os.sep):
            exc.file = os.path.relpath(path[len(tree):], task["client_cwd"])
            exc.message = exc.message.replace(path, exc.file)  # a compile error names its file on every line
    text = str(exc)
    if tree:
        parent = str(Path(task["shown"]).parent)
        inside = tree + task["scene_dir"]
        # The loader names a mesh as base_dir / value; on the client base_dir is the scene path's parent.
        text = text.replace(inside + os.sep, "" if parent == "." else parent + os.sep).replace(inside, parent)
        text = text.replace(tree, "")
    return f"error: {text}"
