"""`renderer.batch(...)` in Python: a SPEC file, or a list of job tables, in; the job records out.

Takes what `renderer batch` takes, as keyword arguments (`scheduler`, `workers`, `resume`, `compare`,
`validation`, `progress`, `width`, `height`, `samples`), and job tables with a SPEC's keys whose `scene`
may also be a `SceneBuilder` (written with `to_toml` into a temporary folder). Hands back batch.json's
records in SPEC order, each with `path` (its PNG in `outdir`) or, without `outdir`, `image` (the PNG's
pixels as a numpy array; the temporary folder is gone). Bad input raises the CLI's InputError at the
caller's line; a failed job is a record with its `error`, as in batch.json.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

OPTIONS = ("scheduler", "workers", "resume", "compare", "validation", "progress", "width", "height", "samples")


def batch(spec_or_jobs, outdir: str | os.PathLike | None = None, **options) -> list[dict]:
    from ..api import _check_options
    from ..errors import input_error, python_caller
    from ..imagediff.io import read_image
    from ..scene.builder import options as checked_options
    from .run import batch_records

    origin = python_caller()
    _check_options("batch", options, OPTIONS)
    size = {}
    for name in ("width", "height", "samples"):
        if options.get(name) is not None:
            size[f"output.{name}"] = checked_options({name: options[name]}, None, None, origin)[0][name]
    for name in ("resume", "compare", "validation"):
        if not isinstance(options.get(name, False), bool):
            raise input_error(f"must be True or False, not {type(options[name]).__name__}", *origin, key=name,
                              python=TypeError)
    for name, value in (("scheduler", options.get("scheduler")), ("outdir", outdir)):
        if value is not None and not isinstance(value, str | os.PathLike):
            raise input_error(f"must be a string{' or a path' if name == 'outdir' else ''}, not "
                              f"{type(value).__name__}", *origin, key=name, python=TypeError)
    workers = options.get("workers")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)):
        raise input_error(f"must be an integer, not {type(workers).__name__}", *origin, key="workers",
                          python=TypeError)
    with contextlib.ExitStack() as stack:
        if isinstance(spec_or_jobs, str | os.PathLike):
            spec, jobs = os.fspath(spec_or_jobs), None
        elif isinstance(spec_or_jobs, list | tuple):
            folder = stack.enter_context(tempfile.TemporaryDirectory(prefix="renderer-batch-scenes-"))
            spec, jobs = origin[0], _jobs(list(spec_or_jobs), origin, Path(folder))
        else:
            raise input_error(f"must be a SPEC file's path or a list of job tables (dicts), not "
                              f"{type(spec_or_jobs).__name__}", *origin, key="spec_or_jobs", python=TypeError)
        keep = outdir is not None
        out = Path(outdir) if keep else Path(stack.enter_context(tempfile.TemporaryDirectory(
            prefix="renderer-batch-"))) / "out"
        _, records = batch_records(spec, str(out), options.get("scheduler"), workers, options.get("resume", False),
                                   options.get("compare", False), options.get("validation", False), size,
                                   options.get("progress"), jobs, origin, quiet=True)
        results = []
        for record in records:
            record = dict(record)
            png = out / record["output"] if record.get("output") else None
            if keep:
                record["path"] = None if png is None else str(png.resolve())
            else:
                record["image"] = None if png is None else read_image(png).data
            results.append(record)
        return results


def _jobs(tables: list, origin: tuple, folder: Path) -> list:
    """Job tables from Python -> the expanded jobs, validated as a SPEC's (errors at the caller's line); a
    SceneBuilder scene is written to `folder` as job<index>.toml (its name, unless the table gives one)."""
    from ..errors import input_error
    from ..scene.builder import SceneBuilder, _plain, _Refused
    from .spec import jobs_from_data

    data = []
    for i, table in enumerate(tables):
        if not isinstance(table, dict):
            raise input_error(f"a job is a dict of a SPEC job's keys (scene, name, set, sweep, ...), not "
                              f"{type(table).__name__}", *origin, key=f"jobs[{i}]", python=TypeError)
        plain = {}
        for key, value in table.items():
            if key == "scene" and isinstance(value, SceneBuilder):
                path = folder / f"job{i}.toml"
                path.write_text(value.to_toml(folder), encoding="utf-8")
                plain[key] = str(path)
                continue
            try:
                plain[str(key)] = _plain(value, (str(key),))
            except _Refused as refused:
                where = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in refused.where)
                raise input_error(refused.message, *origin, key=f"jobs[{i}]{where}", python=TypeError) from None
        data.append(plain)
    return jobs_from_data({"jobs": data}, origin[0], lambda path: origin, os.getcwd())
