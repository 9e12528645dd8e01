"""The batch driver: SPEC + OUTDIR in, PNGs and OUTDIR/batch.json out, on a Dask cluster.

Validates the SPEC (exit 2 before anything runs), gathers each job's inputs on the
client (inputs.py), ships every distinct file once (scattered by content hash), submits
one task per job (worker.py) to a LocalCluster of worker processes or to the cluster at
--scheduler, and writes each PNG atomically as its job completes; batch.json is rewritten
atomically as results arrive, so an interrupted batch can be --resume'd. A worker lost
mid-job costs nothing: the scheduler runs the job again elsewhere (Dask's
`distributed.scheduler.allowed-failures`), and each job's `attempts` / `lost_workers`
come from the start events the workers log. Exit 0 all ok, 1 any job failed (or, with
--compare, any not equivalent), 2 invalid SPEC or command line.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import logging
import os
import secrets
import sys
import time
from pathlib import Path

from ..atomic import write_bytes_atomic, write_text_atomic
from ..errors import InputError
from .inputs import Bundle, InputGatherer
from .spec import Job, load_spec

CONNECT_TIMEOUT_S = 10
WRITE_INTERVAL_S = 1.0  # batch.json is rewritten at most this often while jobs complete


DASK_LOG = "dask.log"  # in OUTDIR: what Dask logs while the batch runs, out of the user's terminal


def run_batch(spec: str, outdir: str, scheduler: str | None = None, workers: int | None = None,
              resume: bool = False, compare: bool = False, validation: bool = False, size: dict | None = None,
              progress: bool | None = None, jobs: list[Job] | None = None, origin: tuple = ("command line", None),
              quiet: bool = False) -> int:
    """`size`: output.width / height / samples for every job (--width, --height, --samples), over the SPEC's.
    `progress`: the bar on stderr (None: on a terminal). `jobs`: already expanded (renderer.batch from Python),
    then `spec` only names them; `origin` is where the options were given (errors in them name it). `quiet`:
    no lines on stdout (the dashboard, the summary)."""
    return batch_records(spec, outdir, scheduler, workers, resume, compare, validation, size, progress, jobs,
                         origin, quiet)[0]


def batch_records(spec, outdir, scheduler=None, workers=None, resume=False, compare=False, validation=False,
                  size=None, progress=None, jobs=None, origin=("command line", None), quiet=False):
    """run_batch's work: (exit code, the job records in SPEC order)."""
    file, line = origin
    option = "--workers" if file == "command line" else "workers="
    if workers is not None and workers < 1:
        raise InputError(f"{option} {workers}: must be at least 1", file, line)
    if workers is not None and scheduler:
        raise InputError(f"{option} sizes the local cluster; an existing cluster (scheduler) has its own workers",
                         file, line)
    if jobs is None:
        jobs = load_spec(spec)
    if size:  # from the command line: their errors say so, not the SPEC line they replace
        jobs = [dataclasses.replace(job, overrides=job.overrides | size,
                                    origins={k: v for k, v in job.origins.items() if k not in size}) for job in jobs]
    out = Path(outdir)
    shown = f"-o {outdir}" if file == "command line" else f"outdir {outdir}"
    if out.exists() and not out.is_dir():
        raise InputError(f"{shown}: exists and is not a directory", file, line)
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"{shown}: directory {parent} does not exist", file, line)
    previous = _previous(out / "batch.json") if resume else {}

    t0 = time.perf_counter()
    gatherer = InputGatherer()
    bundles = [gatherer.bundle(job) for job in jobs]
    batch = _Batch(out, jobs, bundles, compare, scheduler)
    todo = []
    for job, bundle in zip(jobs, bundles, strict=True):
        old = previous.get(job.id)
        if resume and _reusable(old, job, bundle, out, compare):
            batch.records[job.index] = old | {"skipped": True}
        elif bundle.error is not None:
            batch.finish(job, {"status": "error", "error": bundle.error, "worker": None, "seconds": 0.0})
            print(f"{job.id}: {bundle.error}", file=sys.stderr)
        else:
            todo.append(job)
    with contextlib.ExitStack() as stack:
        log = stack.enter_context(_dask_log())
        # The cluster first: an unreachable --scheduler is bad input, and then nothing is written.
        client = stack.enter_context(_client(scheduler, workers, origin)) if todo else None
        out.mkdir(exist_ok=True)
        log.write_to(out / DASK_LOG)
        if client is not None and not quiet:
            print(_dashboard_line(client, scheduler), flush=True)
        bar = stack.enter_context(_progress(len(jobs), len(jobs) - len(todo), batch.failed, progress))
        try:
            if client is not None:
                batch.scheduler = client.scheduler.address
                batch.run(client, todo, gatherer.store, validation, bar)
        except BaseException:
            batch.write(time.perf_counter() - t0, interrupted=True)
            raise
    summary = batch.write(time.perf_counter() - t0)
    if not quiet:
        print(f"{summary['jobs']} jobs: {summary['ok']} ok, {summary['failed']} failed, {summary['skipped']} "
              f"skipped{_compare_note(summary)} in {summary['seconds']:.1f} s -> {out / 'batch.json'}")
    code = 0 if summary["failed"] == 0 and summary.get("not_equivalent", 0) == 0 else 1
    return code, list(batch.records)


def _dashboard_line(client, scheduler: str | None) -> str:
    """One line: where Dask's dashboard is, or why there is none."""
    import importlib.util

    if scheduler:
        return f"dask cluster: {scheduler} (its dashboard, if it serves one, is the scheduler's)"
    if importlib.util.find_spec("bokeh") is None:  # the web server runs, but its pages need bokeh
        return "dask dashboard: none (pip install 'bokeh>=3.1' for Dask's dashboard)"
    return f"dask dashboard: {client.dashboard_link}"


class _DaskLog(logging.Handler):
    """Dask's log records (a port already in use, a lost worker, a slow event loop) while a batch runs: held
    until OUTDIR exists, then written to OUTDIR/dask.log; none reaches the terminal."""

    def __init__(self):
        super().__init__(logging.INFO)
        self.setFormatter(logging.Formatter("%(asctime)s %(name)s %(levelname)s %(message)s"))
        self._held: list[str] = []
        self._file = None

    def write_to(self, path: Path):
        self._file = open(path, "a", encoding="utf-8")  # noqa: SIM115 - closed by close()
        self._file.writelines(line + "\n" for line in self._held)
        self._file.flush()
        self._held = []

    def emit(self, record):
        try:
            line = self.format(record)
        except Exception:  # noqa: BLE001 - a record that cannot be formatted is dropped, not raised
            return
        if self._file is None:
            self._held.append(line)
        else:
            self._file.write(line + "\n")
            self._file.flush()

    def close(self):
        if self._file is not None:
            self._file.close()
        super().close()


_DASK_LOGGERS = ("distributed", "tornado", "bokeh", "asyncio", "py.warnings")


@contextlib.contextmanager
def _dask_log():
    import warnings

    handler = _DaskLog()
    saved = []
    for name in _DASK_LOGGERS:
        logger = logging.getLogger(name)
        saved.append((logger, logger.handlers[:], logger.level, logger.propagate))
        logger.handlers = [handler]
        logger.setLevel(logging.INFO)
        logger.propagate = False
    logging.captureWarnings(True)  # Dask's warnings.warn (versions, ports) go to the log as well
    try:
        with warnings.catch_warnings():
            yield handler
    finally:
        logging.captureWarnings(False)
        for logger, handlers, level, propagate in saved:
            logger.handlers, logger.level, logger.propagate = handlers, level, propagate
        handler.close()


def _compare_note(summary: dict) -> str:
    if "not_equivalent" not in summary:
        return ""
    return f", {summary['not_equivalent']} not equivalent"


class _Batch:
    """The records of one batch, in SPEC order, and their batch.json."""

    def __init__(self, out: Path, jobs: list[Job], bundles: list[Bundle], compare: bool, scheduler: str | None):
        self.out = out
        self.jobs = jobs
        self.bundles = bundles
        self.compare = compare
        self.scheduler = scheduler or "local"
        self.records: list[dict | None] = [None] * len(jobs)
        self.environments: dict = {}
        self.starts: dict[str, list[str]] = {}
        self.failed = 0
        self._written = 0.0

    def finish(self, job: Job, result: dict):
        record = {"id": job.id, "scene": job.scene, "set": job.overrides, "frame": job.frame, "output": None,
                  "status": result["status"], "error": result.get("error"), "sha256": None,
                  "seconds": result.get("seconds"), "worker": result.get("worker")}
        png = result.get("png")
        if png is not None:
            write_bytes_atomic(self.out / job.output, png)
            record["output"] = job.output
            record["sha256"] = hashlib.sha256(png).hexdigest()
        if result.get("files"):  # the job's outputs beyond color, each atomically, after its PNG
            record["outputs"] = {}
            for key, data in result["files"].items():
                name = job.output_files[key]
                write_bytes_atomic(self.out / name, data)
                record["outputs"][key] = {"file": name, "sha256": hashlib.sha256(data).hexdigest()}
        for key in ("pipelines_built", "spirv_compiled"):
            if key in result:
                record[key] = result[key]
        if job.defines:
            record["defines"] = job.defines
        if job.include_dirs:
            record["include"] = list(job.include_dirs)
        if self.compare and "equivalent" in result:
            record["equivalent"] = result["equivalent"]
            record["compare"] = result["compare"]
            if result.get("environment") is not None:
                self.environments[str(result["worker"])] = result["environment"]
        record["attempts"] = 1
        record["lost_workers"] = []
        record["inputs_sha256"] = self.bundles[job.index].digest
        self.records[job.index] = record
        self.failed += record["status"] != "ok"

    def run(self, client, todo: list[Job], store: dict, validation: bool, progress):
        from distributed import as_completed

        run_job = _task_function()
        token = secrets.token_hex(6)
        topic = f"renderer-batch-{token}"
        needed = sorted({digest for job in todo for _, digest in self.bundles[job.index].files})
        # Each distinct file once, keyed by its content, on every worker (broadcast): scattered data cannot be
        # recomputed, so a killed worker holding the only copy would cancel every job needing it ("already
        # forgotten"), not move them to another worker.
        scattered = client.scatter({f"renderer-file-{d}": store[d] for d in needed}, broadcast=True) if needed else {}
        futures = {}
        for job in todo:
            bundle = self.bundles[job.index]
            task = {"id": job.id, "topic": topic, "text": bundle.text, "shown": job.shown,
                    "scene_dir": bundle.scene_dir, "dirs": list(bundle.dirs),
                    "absolute_keys": list(bundle.absolute_keys), "overrides": job.overrides, "frame": job.frame,
                    "frames": job.frames, "orbit": job.orbit,
                    "fps": job.fps, "compare": self.compare, "validation": validation, "client_cwd": os.getcwd(),
                    "outputs": list(job.outputs), "output_files": job.output_files,
                    "defines": job.defines, "include_dirs": list(job.include_dirs), "origins": job.origins}
            files = [(path, digest, scattered[f"renderer-file-{digest}"]) for path, digest in bundle.files]
            future = client.submit(run_job, task, files, key=f"{topic}-{job.index}", pure=False)
            futures[future.key] = (future, job)
        for future in as_completed([f for f, _ in futures.values()]):
            _, job = futures.pop(future.key)
            try:
                result = future.result()
            except Exception as exc:  # noqa: BLE001 - e.g. KilledWorker: the job killed every worker it ran on
                result = {"status": "error", "error": f"error: internal failure ({type(exc).__name__}: {exc})",
                          "worker": None}
            future.release()
            self.finish(job, result)
            if self.records[job.index]["status"] != "ok":
                progress.write(f"{job.id}: {self.records[job.index]['error']}", file=sys.stderr)
            progress.set_postfix(failed=self.failed, refresh=False)
            progress.update(1)
            if time.monotonic() - self._written > WRITE_INTERVAL_S:
                self.write(None, partial=True)
        for _, event in client.get_events(topic):
            self.starts.setdefault(event["job"], []).append(event["worker"])
        for record in self.records:
            if record is not None and record["id"] in self.starts and not record.get("skipped"):
                starts = self.starts[record["id"]]
                record["attempts"] = max(1, len(starts))
                lost = list(starts)
                if record["worker"] in lost:
                    lost.remove(record["worker"])
                record["lost_workers"] = lost

    def write(self, seconds: float | None, partial: bool = False, interrupted: bool = False) -> dict:
        done = [r for r in self.records if r is not None]
        summary = {"jobs": len(self.jobs), "ok": sum(r["status"] == "ok" for r in done),
                   "failed": sum(r["status"] != "ok" for r in done),
                   "skipped": sum(bool(r.get("skipped")) for r in done),
                   "pending": len(self.jobs) - len(done), "retried": sum(r.get("attempts", 1) > 1 for r in done),
                   "seconds": None if seconds is None else round(seconds, 3), "scheduler": self.scheduler,
                   "compare": self.compare}
        if seconds:
            summary["jobs_per_second"] = round(len(done) / seconds, 3)
        if self.compare:
            summary["equivalent"] = sum(r.get("equivalent") is True for r in done)
            summary["not_equivalent"] = sum(r.get("equivalent") is False for r in done)
            summary["environments"] = self.environments
        if partial or interrupted:
            summary["complete"] = False
        # default=str: a TOML date in an override is shown, not a reason to lose the whole record.
        text = json.dumps({"jobs": done, "summary": summary}, indent=1, default=str)
        write_text_atomic(self.out / "batch.json", text + "\n")
        self._written = time.monotonic()
        return summary


def _task_function():
    """The function Dask runs for a job. Defined inside a function so that cloudpickle ships it by value: the
    scheduler deserializes the task graph, and a stock `dask scheduler` need not have this package installed;
    the worker, which must have it, imports the real work when the task runs."""

    def renderer_batch_job(task, files):
        import importlib

        return importlib.import_module("renderer.batching.worker").run_job(task, files)

    return renderer_batch_job


def _previous(path: Path) -> dict:
    """id -> record of the last run's batch.json (none there: nothing to resume)."""
    from .. import files

    if not os.path.lexists(path):
        return {}
    text = files.read_text(path, "record", "batch.json")  # a regular file within RENDERER_MAX_RECORD_BYTES
    try:
        data = json.loads(text)
    except (ValueError, RecursionError) as exc:
        raise InputError(f"cannot resume from it: {exc}", file=str(path)) from None
    jobs = data.get("jobs") if isinstance(data, dict) else None
    if not isinstance(jobs, list) or not all(isinstance(r, dict) and isinstance(r.get("id"), str) for r in jobs):
        raise InputError("cannot resume from it: not a batch.json (no list of jobs with ids)", file=str(path))
    return {r["id"]: r for r in jobs}


def _reusable(old: dict | None, job: Job, bundle: Bundle, out: Path, compare: bool) -> bool:
    """The last run's PNG stands only if it is the same job of the same inputs and the file is untouched."""
    if old is None or old.get("status") != "ok" or old.get("output") != job.output:
        return False
    if (old.get("scene"), old.get("set"), old.get("frame")) != (job.scene, job.overrides, job.frame):
        return False
    if old.get("inputs_sha256") != bundle.digest or (compare and "equivalent" not in old):
        return False
    from ..files import regular_sha256

    kept = old.get("outputs") or {}
    if not isinstance(kept, dict) or not all(isinstance(r, dict) for r in kept.values()):
        return False
    if {key: r.get("file") for key, r in kept.items()} != job.output_files or any(
            regular_sha256(out / name) != kept[key].get("sha256") for key, name in job.output_files.items()):
        return False
    return regular_sha256(out / job.output) == old.get("sha256")  # a FIFO in its place: re-rendered, not read


def _progress(total: int, initial: int, failed: int, progress: bool | None):
    from tqdm import tqdm

    from ..sequence import bar_size

    # As render --frames: on a terminal (an unsized one too) unless --no-progress, anywhere with --progress.
    bar = tqdm(total=total, initial=initial, desc="batch", unit="job", file=sys.stderr,
               disable=None if progress is None else not progress, **bar_size())
    bar.set_postfix(failed=failed, refresh=False)
    return bar  # a context manager: closed when the batch ends


@contextlib.contextmanager
def _client(scheduler: str | None, workers: int | None, origin: tuple = ("command line", None)):
    from distributed import Client, LocalCluster

    option = "--scheduler" if origin[0] == "command line" else "scheduler="
    with contextlib.ExitStack() as stack:
        if scheduler:
            try:
                client = stack.enter_context(Client(scheduler, timeout=CONNECT_TIMEOUT_S))
            except (OSError, TimeoutError, ValueError) as exc:
                raise InputError(f"{option} {scheduler}: cannot connect ({exc})", *origin) from None
            try:
                client.wait_for_workers(1, timeout=CONNECT_TIMEOUT_S)
            except TimeoutError:
                raise InputError(f"{option} {scheduler}: the cluster has no workers (waited "
                                 f"{CONNECT_TIMEOUT_S} s)", *origin) from None
        else:
            # The scheduler's web server (the dashboard, with bokeh) on a free port of loopback: never "Port
            # 8787 is already in use" beside another cluster.
            cluster = stack.enter_context(LocalCluster(
                n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                host="127.0.0.1", dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR))
            client = stack.enter_context(Client(cluster))
        yield client
