"""pytest plugin: compare rendered images against stored golden images.

Takes, per test, an image through the `golden_image` fixture —
`golden_image.check(image, name="sphere", threshold=1, max_bad="0.1%")` where
image is a numpy array (H,W[,C]), a PNG/.npy path, or a scene `.toml` path
rendered with `render_options` (what `renderer render` accepts) — and the options
`--update-goldens`, `--golden-dir`, `--golden-hash-library FILE`,
`--golden-generate-hash-library FILE`, `--golden-pass-on-hash`, `--golden-threshold`,
`--golden-max-bad`, `--golden-results DIR` and ini `golden_dir` / `golden_results`.
Hands on a pass, or a failure naming the artifacts (actual, expected, heatmap,
JSON, HTML) it wrote to the results folder; at the end of the run an
`index.html` summary of every check there. With --update-goldens it (re)writes
goldens that are missing or out of tolerance, each with `NAME.json` recording
the environment that rendered it and the pixel hash that --golden-pass-on-hash uses.

Hash library mode (pytest-mpl's --mpl-hash-library): the pixel hash in the library
decides, no golden image is needed; a mismatch saves the actual image and, when a
golden image exists (the hybrid mode), the diff against it. The library is written
by --golden-generate-hash-library from the hashes of the run's checks.

Goldens live in `goldens/` beside each test file unless ini `golden_dir` or
--golden-dir names one folder for all; default names are qualified by the test's
module path, so two folders' `test_same` never share a golden. A golden path
claimed by two tests is an error, under pytest-xdist too: each claim is a file
created exclusively in `RESULTS/.run/claims/`.

Registered through the `pytest11` entry point `renderer_goldens`. Under
pytest-xdist each worker writes one small JSON record per check into
`RESULTS/.run/`; the controller (the process without `config.workerinput`)
clears the previous run's artifacts when it starts and, when it finishes,
merges the records into index.html and `RESULTS/results.json` and removes
`.run/`, so no inter-process messaging is needed and nothing is left behind.
"""

from __future__ import annotations

import datetime
import hashlib
import json
import math
import os
import re
import shutil
import uuid
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from renderer.atomic import write_bytes_atomic, write_text_atomic
from renderer.cliargs import define
from renderer.errors import InputError, RendererError
from renderer.imagediff import compare as cmp
from renderer.imagediff import report
from renderer.imagediff.io import Image, image_from_array, npy_bytes, png_bytes, read_image

RUN_DIR = ".run"
CLAIMS_DIR = "claims"
INDEX = "index.html"
MANIFEST = "results.json"
GOLDENS_BESIDE_TESTS = "goldens"
_NAME_RE = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.\-]*(/[A-Za-z0-9_][A-Za-z0-9_.\-]*)*")
# What render_options accepts: the options of `renderer render` that choose what is rendered.
RENDER_OPTIONS = ("backend", "driver", "validation", "overrides", "set", "defines", "include_dirs",
                  "width", "height", "samples", "precision")


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("renderer-goldens", "golden image comparison (renderer)")
    group.addoption("--update-goldens", action="store_true", default=False,
                    help="write golden images that are missing or out of tolerance, instead of failing")
    group.addoption("--golden-dir", metavar="DIR", default=None,
                    help="one folder for every golden, relative to the current directory (default: ini "
                         "golden_dir, else goldens/ beside each test file)")
    group.addoption("--golden-hash-library", metavar="FILE", default=None,
                    help="JSON of pixel hashes by golden key: the hash decides each check, no golden image is "
                         "needed; on a mismatch the actual image is saved, and the diff against the golden "
                         "image when there is one (hybrid mode)")
    group.addoption("--golden-generate-hash-library", metavar="FILE", default=None,
                    help="write the pixel hashes of this run's checks to FILE (a hash library)")
    group.addoption("--golden-pass-on-hash", action="store_true", default=False,
                    help="pass a check at once when the image's pixel hash equals the one recorded beside the "
                         "golden (the golden is not decoded); otherwise compare the images within tolerance")
    group.addoption("--golden-threshold", metavar="LEVELS", default=None,
                    help="default threshold (8-bit levels) for checks that give none (default 0)")
    group.addoption("--golden-max-bad", metavar="N|P%", default=None,
                    help="default allowed bad pixels for checks that give none (default 0)")
    group.addoption("--golden-results", metavar="DIR", default=None,
                    help="where failure artifacts and index.html go (default: ini golden_results, "
                         "tests/results under the rootdir)")
    parser.addini("golden_dir", "one folder for every golden, relative to the rootdir "
                                "(default: goldens/ beside each test file)", default="")
    parser.addini("golden_results", "directory for failure artifacts, relative to the rootdir",
                  default="tests/results")
    parser.addini("golden_threshold", "default threshold in 8-bit levels (--golden-threshold wins)", default="")
    parser.addini("golden_max_bad", "default allowed bad pixels, N or P% (--golden-max-bad wins)", default="")


@dataclass
class _State:
    golden_dir: Path | str  # the one golden folder, or a description of the per-test-folder default
    override_dir: Path | None
    results_dir: Path
    root: Path
    update: bool
    is_worker: bool
    hash_mode: bool = False  # --golden-pass-on-hash
    hash_library: dict[str, str] | None = None
    hash_library_path: Path | None = None
    generate_hash_library: Path | None = None
    threshold: float = 0.0
    max_bad: cmp.MaxBad = field(default_factory=cmp.MaxBad)
    names: dict[str, str] = field(default_factory=dict)
    sessions: dict = field(default_factory=dict)
    nodeids: set[str] | None = None
    final_records: list[dict] | None = None


_STATE = pytest.StashKey[_State]()


def pytest_configure(config: pytest.Config) -> None:
    root = config.rootpath
    results_opt = config.getoption("--golden-results")
    if results_opt:
        results = Path(config.invocation_params.dir, results_opt)
    else:
        results = root / config.getini("golden_results")
    dir_opt = config.getoption("--golden-dir")
    override = (Path(config.invocation_params.dir, dir_opt) if dir_opt
                else root / config.getini("golden_dir") if config.getini("golden_dir") else None)
    threshold = _run_default(config, "threshold", lambda v: cmp.parse_levels(v, "threshold"), 0.0)
    max_bad = _run_default(config, "max_bad", cmp.parse_max_bad, cmp.MaxBad(count=0))
    state = _State(golden_dir=override or f"{GOLDENS_BESIDE_TESTS}/ beside each test file",
                   override_dir=override, results_dir=results, root=root,
                   update=bool(config.getoption("--update-goldens")),
                   is_worker=hasattr(config, "workerinput"),
                   hash_mode=bool(config.getoption("--golden-pass-on-hash")), threshold=threshold, max_bad=max_bad)
    library = config.getoption("--golden-hash-library")
    if library:
        state.hash_library_path = Path(config.invocation_params.dir, library)
        state.hash_library = _read_hash_library(state.hash_library_path)
    generate = config.getoption("--golden-generate-hash-library")
    if generate:
        state.generate_hash_library = Path(config.invocation_params.dir, generate)
    config.stash[_STATE] = state


def _read_hash_library(path: Path) -> dict[str, str]:
    """{golden key: pixel sha256}; a missing or malformed library is a usage error naming the file."""
    where = f"--golden-hash-library {path}"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise pytest.UsageError(f"{where}: no such file (write one with --golden-generate-hash-library)") from None
    except (OSError, ValueError) as exc:
        raise pytest.UsageError(f"{where}: not a JSON hash library: {exc}") from None
    if not isinstance(data, dict) or not all(isinstance(k, str) and isinstance(v, str) and
                                             re.fullmatch(r"[0-9a-f]{64}", v) for k, v in data.items()):
        raise pytest.UsageError(f"{where}: must be one JSON object of golden key -> 64-digit sha256 hex")
    return data


def _run_default(config: pytest.Config, what: str, parse, default):
    """A run-wide tolerance: --golden-THING, else ini golden_THING, else `default`; a bad value is a usage error."""
    option = "--golden-" + what.replace("_", "-")
    given = config.getoption(option)
    where = f"command line: {option}"
    if given is None and config.getini("golden_" + what):
        given, where = config.getini("golden_" + what), f"ini golden_{what}"
    if given is None:
        return default
    try:
        return parse(given)
    except ValueError as exc:
        raise pytest.UsageError(f"{where}: {exc}") from None


def pytest_unconfigure(config: pytest.Config) -> None:
    state = config.stash.get(_STATE, None)
    if state is not None:
        for session in state.sessions.values():
            session.close()
        state.sessions.clear()


def pytest_sessionstart(session: pytest.Session) -> None:
    # Safe under xdist: workers write records only while running tests, and the
    # controller hands out tests only after every sessionstart hook has run.
    state = session.config.stash.get(_STATE, None)
    if state is not None and not state.is_worker:
        _clear_previous_run(state.results_dir)


def pytest_report_header(config: pytest.Config) -> str | None:
    state = config.stash.get(_STATE, None)
    if state is None:
        return None
    mode = " (updating goldens)" if state.update else ""
    where = _show(state.override_dir) if state.override_dir else state.golden_dir
    return f"renderer goldens: {where}{mode}, results: {_show(state.results_dir)}"


def _show(path: Path) -> str:
    try:
        return os.path.relpath(path)
    except ValueError:
        return str(path)


def _clear_previous_run(results: Path) -> None:
    """Delete what the previous run left: the artifacts its manifest (or, after a crash, its
    records) name, the manifest, its index."""
    records = []
    manifest = results / MANIFEST
    try:
        records = json.loads(manifest.read_text(encoding="utf-8")).get("checks", [])
    except (OSError, ValueError, AttributeError):
        pass
    run_dir = results / RUN_DIR
    for rec_file in run_dir.glob("*.json") if run_dir.is_dir() else ():
        try:
            records.append(json.loads(rec_file.read_text(encoding="utf-8")))
        except (OSError, ValueError):
            pass
    for record in records:
        try:
            for rel in record.get("artifacts", {}).values():
                target = (results / rel).resolve()
                # Never delete outside the results folder, whatever a record says.
                if results.resolve() in target.parents:
                    target.unlink(missing_ok=True)
        except (OSError, ValueError, AttributeError, TypeError):
            pass
    shutil.rmtree(run_dir, ignore_errors=True)
    manifest.unlink(missing_ok=True)
    (results / INDEX).unlink(missing_ok=True)


def pytest_sessionfinish(session: pytest.Session) -> None:
    state = session.config.stash.get(_STATE, None)
    if state is None or state.is_worker:
        return
    records = _load_records(state.results_dir)
    if records:
        from renderer.reports.golden_summary import write_summary

        write_summary(state.results_dir / INDEX, records, state.golden_dir, _environment)
        # One manifest instead of the per-check records: the next run deletes what it names.
        write_text_atomic(state.results_dir / MANIFEST, json.dumps({"version": 1, "checks": records}, indent=1)
                          + "\n")
    if state.generate_hash_library is not None:
        library = {r["key"]: r["pixel_sha256"] for r in records
                   if r.get("pixel_sha256") and r.get("status") != "error"}
        state.generate_hash_library.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(state.generate_hash_library, json.dumps(dict(sorted(library.items())), indent=1) + "\n")
    shutil.rmtree(state.results_dir / RUN_DIR, ignore_errors=True)
    state.final_records = records


def pytest_terminal_summary(terminalreporter, config: pytest.Config) -> None:
    state = config.stash.get(_STATE, None)
    if state is None or state.is_worker:
        return
    records = state.final_records if state.final_records is not None else _load_records(state.results_dir)
    if not records:
        return
    counts: dict[str, int] = {}
    for r in records:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    parts = ", ".join(f"{n} {s}" for s, n in sorted(counts.items()))
    terminalreporter.write_sep("-", "golden images")
    terminalreporter.write_line(f"{len(records)} checked: {parts}; "
                                f"summary: {_show(state.results_dir / INDEX)}")


def _load_records(results: Path) -> list[dict]:
    records = []
    for rec_file in sorted((results / RUN_DIR).glob("*.json")):
        try:
            records.append(json.loads(rec_file.read_text(encoding="utf-8")))
        except (OSError, ValueError):
            continue
    records.sort(key=lambda r: (r.get("status") not in ("failed", "missing", "error"), r.get("nodeid", ""),
                                r.get("name", "")))
    return records


@pytest.fixture
def golden_image(request: pytest.FixtureRequest) -> GoldenImage:
    """Compare images against goldens: `golden_image.check(image, name=..., threshold=..., max_bad=...)`."""
    state = request.config.stash.get(_STATE, None)
    if state is None:
        raise RuntimeError("renderer golden plugin is not configured")
    return GoldenImage(state, request.node)


@dataclass(frozen=True)
class _Place:
    """Where a check's golden lives: `root / name` (+ .png or .npy); `key` names its artifacts."""

    name: str
    root: Path
    key: str


class GoldenImage:
    """The fixture object; one per test."""

    def __init__(self, state: _State, node: pytest.Item):
        self._state = state
        self._node = node
        self._count = 0
        self._used: set[str] = set()
        self._current: _Place | None = None  # the check in progress, for its error record

    def check(self, image, name: str | None = None, *, threshold: float | None = None,
              max_bad: int | str | None = None, metric: str = "abs", mask=None, mask_threshold: float = 255.0,
              ignore=(), fail_above: float | None = None, shift: int = 0, offset_match: int = 0,
              alpha: str = "premultiplied", render_options: dict | None = None) -> cmp.DiffResult | None:
        """Compare `image` with golden `name`; fail the test if it is missing or differs.

        image: numpy array (H,W[,C]) uint8/uint16/float/bool, a PNG or .npy path,
        or a scene .toml path, rendered with `render_options` (see RENDER_OPTIONS:
        backend, driver, validation, overrides / set, defines, include_dirs, width,
        height, samples, precision). threshold, mask_threshold and fail_above are in
        8-bit levels, max_bad is a count or "P%" (threshold and max_bad default to
        --golden-threshold / --golden-max-bad), shift, offset_match and alpha are
        `renderer diff --shift`, `--offset-match` and `--alpha`,
        mask an array or image path, ignore a list of (x,y,w,h) or "x,y,w,h".
        Returns the DiffResult, or None when a golden was just created or a pixel
        hash decided (--golden-pass-on-hash, --golden-hash-library).
        """
        __tracebackhide__ = True
        try:
            return self._check(image, name, threshold, max_bad, metric, mask, mask_threshold, ignore,
                               fail_above, (shift, offset_match, alpha), render_options)
        except _CheckError as exc:
            line, place = exc.line, exc.place or self._current
        # Failed outside the except block, so the report shows the one line and no chained exception.
        if place is not None:
            self._record(place, "error", line, None)
        pytest.fail(line, pytrace=False)

    def _check(self, image, name, threshold, max_bad, metric, mask, mask_threshold, ignore, fail_above, motion,
               render_options) -> cmp.DiffResult | None:
        __tracebackhide__ = True
        self._current = None
        place = self._claim(name)
        self._current = place
        self._pixel_hash = None
        try:
            if metric not in cmp.METRICS:
                raise ValueError(f"unknown metric {metric!r} (choose from {', '.join(cmp.METRICS)})")
            shift, offset_match, alpha = motion
            if shift and offset_match:
                raise ValueError("give shift or offset_match, not both")
            if (shift or offset_match) and metric != "abs":
                raise ValueError(f"{'shift' if shift else 'offset_match'} works only with metric abs, not {metric}")
            if alpha not in cmp.ALPHA_MODES:
                raise ValueError(f"unknown alpha {alpha!r} (choose from {', '.join(cmp.ALPHA_MODES)})")
            options = cmp.DiffOptions(
                threshold=self._state.threshold if threshold is None else cmp.parse_levels(threshold),
                max_bad=self._state.max_bad if max_bad is None else cmp.parse_max_bad(max_bad),
                mask_threshold=cmp.parse_levels(mask_threshold, "mask_threshold"), metric=metric,
                ignore=tuple(_rect(r) for r in ignore),
                fail_above=None if fail_above is None else cmp.parse_levels(fail_above, "fail_above"),
                shift=_shift(offset_match or shift), shift_mode="offset" if offset_match else "range", alpha=alpha)
        except (ValueError, TypeError) as exc:
            raise _CheckError(f"error: golden_image.check({place.name!r}): {exc}") from None
        self._options = options
        actual, native = self._load(image, render_options or {})
        mask_arr = _load_mask(mask)
        stored = _stored(actual, native)
        pixel_hash = _pixel_hash(stored)
        self._pixel_hash = pixel_hash
        golden = self._find_golden(place, actual)
        meta = _read_meta(golden) if golden is not None else {}
        owner = meta.get("test")
        if owner and owner != self._node.nodeid and owner in self._session_nodeids():
            # Another test of this run recorded the golden: whichever test claims first in a run,
            # the other one fails, and neither overwrites the other's image.
            self._clash(place, owner)

        if self._state.generate_hash_library is not None and not self._state.update:
            # Generating a library: the check's hash is what is wanted of it (written at the session's end).
            self._record(place, "hashed", f"pixel hash {pixel_hash[:12]}... recorded for the hash library",
                         golden)
            return None
        if self._state.hash_library is not None:
            return self._check_hash(place, actual, stored, pixel_hash, golden, options, mask_arr)

        if golden is not None and self._state.hash_mode and meta.get("pixel_sha256") == pixel_hash:
            self._record(place, "passed", f"pixel hash matches {_show(golden)}", golden, hash_matched=True)
            return None

        result = None
        if golden is not None:
            try:
                expected = read_image(golden)
            except InputError as exc:
                if not self._state.update:
                    raise _CheckError(f"error: golden {place.name!r} is unreadable: {exc}") from None
                expected = None
            if expected is not None:
                try:
                    result = cmp.compare(expected, actual, options, mask=mask_arr)
                except InputError as exc:
                    raise _CheckError(f"error: golden {place.name!r}: {exc}") from None
                if result.equal:
                    self._record(place, "passed", result.summary(), golden)
                    return result

        if self._state.update:
            path = self._write_golden(place, actual, stored, options, pixel_hash)
            status = "created" if golden is None else "updated"
            self._record(place, status, f"{status} {_show(path)}", path)
            return result

        if golden is None:
            target = self._golden_path(place, actual)
            arts = self._write_artifacts(place, actual, stored, None, None, None)
            self._record(place, "missing", f"no golden {_show(target)}", target, arts)
            pytest.fail(f"golden image {place.name!r} is missing ({_show(target)}); run pytest with "
                        f"--update-goldens to create it from this result "
                        f"(saved as {_show(self._state.results_dir / arts['actual'])})", pytrace=False)

        arts = self._write_artifacts(place, actual, stored, expected, golden, result)
        self._record(place, "failed", result.summary(), golden, arts)
        pytest.fail(f"golden image {place.name!r} differs from {_show(golden)}: {result.details()}\n"
                    f"artifacts: {_show(self._state.results_dir / arts['html'])} "
                    f"(and {', '.join(sorted(k for k in arts if k != 'html'))}); "
                    f"run with --update-goldens to accept the new image", pytrace=False)

    def _check_hash(self, place: _Place, actual: Image, stored: np.ndarray, pixel_hash: str,
                    golden: Path | None, options: cmp.DiffOptions, mask_arr) -> None:
        """Hash library mode: the library's hash decides; a golden image, if any, only explains a mismatch."""
        __tracebackhide__ = True
        state = self._state
        library = _show(state.hash_library_path)
        expected_hash = state.hash_library.get(place.key)
        if expected_hash == pixel_hash:
            self._record(place, "passed", f"pixel hash matches {library}", golden, hash_matched=True)
            return None
        expected = result = None
        if golden is not None:  # hybrid: a diff against the golden image shows what changed
            try:
                expected = read_image(golden)
                result = cmp.compare(expected, actual, options, mask=mask_arr)
            except InputError:
                expected = result = None
        arts = self._write_artifacts(place, actual, stored, expected, golden, result)
        said = (f"{library} has no hash for {place.key!r}" if expected_hash is None
                else f"pixel hash {pixel_hash[:12]}... is not {expected_hash[:12]}... in {library}")
        compared = f"; against {_show(golden)}: {result.details()}" if result is not None else ""
        self._record(place, "failed", said + compared, golden, arts)
        shown = arts.get("html", arts["actual"])
        pytest.fail(f"golden image {place.name!r}: {said}{compared}\n"
                    f"artifacts: {_show(state.results_dir / shown)}; if the new image is right, regenerate "
                    f"the library with --golden-generate-hash-library", pytrace=False)

    # ---- names and files ------------------------------------------------

    def _place(self, name: str | None) -> _Place:
        """The golden's name, folder and artifact key; default names are qualified by the module path."""
        state = self._state
        test_file = Path(self._node.path)
        owner = state.root if state.override_dir else test_file.parent
        if name is None:
            module = _relative(test_file.with_suffix(""), owner)
            cls = getattr(self._node, "cls", None)
            test = _sanitize(self._node.name) or "image"
            if cls is not None:  # TestA::test_x and TestB::test_x in one module stay apart
                test = f"{_sanitize(cls.__name__)}.{test}"
            name = f"{module}.{test}" if self._count == 0 else f"{module}.{test}_{self._count}"
        self._count += 1
        if not _NAME_RE.fullmatch(name) or ".." in name.split("/"):
            raise _CheckError(f"error: golden name {name!r}: use letters, digits, _ . - and / only")
        if state.override_dir:
            return _Place(name, state.override_dir, name)
        folder = _relative(test_file.parent, state.root)
        return _Place(name, test_file.parent / GOLDENS_BESIDE_TESTS, name if folder == "." else f"{folder}/{name}")

    def _claim(self, name: str | None) -> _Place:
        """Reserve the golden path for this test: a second test (in any xdist worker) claiming it fails."""
        __tracebackhide__ = True
        place = self._place(name)
        target = str((place.root / place.name).resolve())
        nodeid = self._node.nodeid
        owner = self._state.names.get(target)
        # Same name from the same test id in a new fixture instance is a rerun, not a clash.
        if target in self._used or (owner is not None and owner != nodeid):
            self._clash(place, owner or nodeid)
        if owner is None:
            claims = self._state.results_dir / RUN_DIR / CLAIMS_DIR
            claims.mkdir(parents=True, exist_ok=True)
            claim = claims / hashlib.sha256(target.encode("utf-8")).hexdigest()[:32]
            try:
                fd = os.open(claim, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
                with os.fdopen(fd, "w", encoding="utf-8") as fh:
                    fh.write(nodeid)
            except FileExistsError:
                other = claim.read_text(encoding="utf-8")
                if other != nodeid:
                    self._clash(place, other)
        self._used.add(target)
        self._state.names[target] = nodeid
        return place

    def _session_nodeids(self) -> set[str]:
        # Every xdist worker collects the whole run, so each sees the same set.
        if self._state.nodeids is None:
            self._state.nodeids = {item.nodeid for item in self._node.session.items}
        return self._state.nodeids

    def _clash(self, place: _Place, other: str) -> None:
        raise _CheckError(f"error: golden name {place.name!r} is used twice ({other} and {self._node.nodeid}): "
                          f"both would be {_show(place.root / place.name)}; give one of them another name")

    def _golden_path(self, place: _Place, actual: Image) -> Path:
        return place.root / (place.name + (".npy" if actual.depth == "float" else ".png"))

    def _find_golden(self, place: _Place, actual: Image) -> Path | None:
        preferred = self._golden_path(place, actual)
        if preferred.exists():
            return preferred
        for suffix in (".png", ".npy"):
            candidate = place.root / (place.name + suffix)
            if candidate.exists():
                return candidate
        return None

    def _write_golden(self, place: _Place, actual: Image, stored: np.ndarray, options: cmp.DiffOptions,
                      pixel_hash: str) -> Path:
        path = self._golden_path(place, actual)
        path.parent.mkdir(parents=True, exist_ok=True)
        blob = _encode(actual, stored)
        write_bytes_atomic(path, blob)
        for suffix in (".png", ".npy"):
            # One golden per name, so lookups stay unambiguous after a format change.
            other = place.root / (place.name + suffix)
            if other != path:
                other.unlink(missing_ok=True)
        meta = {
            "name": place.name,
            "file": path.name,
            "sha256": hashlib.sha256(blob).hexdigest(),
            "pixel_sha256": pixel_hash,
            "format": actual.describe(),
            "test": self._node.nodeid,
            "recorded_at": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "tolerance": _tolerance(options),
            "environment": _environment(),
        }
        write_text_atomic(_meta_path(path), json.dumps(meta, indent=2, default=str) + "\n")
        return path

    def _write_artifacts(self, place: _Place, actual: Image, stored: np.ndarray, expected: Image | None,
                         golden: Path | None, result: cmp.DiffResult | None) -> dict[str, str]:
        results = self._state.results_dir
        key = place.key
        (results / key).parent.mkdir(parents=True, exist_ok=True)
        arts: dict[str, str] = {}

        def put(kind: str, rel: str, blob: bytes) -> None:
            write_bytes_atomic(results / rel, blob)
            arts[kind] = rel

        ext = ".npy" if actual.depth == "float" else ".png"
        put("actual", f"{key}.actual{ext}", _encode(actual, stored))
        if golden is not None and expected is not None and result is not None:
            put("expected", f"{key}.expected{golden.suffix}", golden.read_bytes())
            heat = report.heatmap(expected, result)
            if heat is not None:
                put("heatmap", f"{key}.diff.png", png_bytes(heat))
            data = report.result_dict(result, expected, actual)
            data["test"] = self._node.nodeid
            data["golden"] = str(golden)
            put("json", f"{key}.json", report.json_text(data).encode("utf-8"))
            page = report.html_page(data, expected, actual, heat, title=f"{self._node.nodeid}: {place.name}",
                                    result=result)
            put("html", f"{key}.html", page.encode("utf-8"))
        return arts

    def _record(self, place: _Place, status: str, summary: str, golden: Path | None,
                artifacts: dict[str, str] | None = None, hash_matched: bool = False) -> None:
        run_dir = self._state.results_dir / RUN_DIR
        run_dir.mkdir(parents=True, exist_ok=True)
        options = getattr(self, "_options", None)
        record = {"nodeid": self._node.nodeid, "name": place.name, "status": status, "summary": summary,
                  "golden": None if golden is None else str(golden), "artifacts": artifacts or {},
                  "key": place.key, "tolerance": _tolerance(options) if options else None,
                  "pixel_sha256": getattr(self, "_pixel_hash", None), "hash_matched": hash_matched}
        # A random file name: xdist workers write here concurrently without coordinating.
        write_text_atomic(run_dir / f"{uuid.uuid4().hex}.json", json.dumps(record) + "\n")

    # ---- loading ----------------------------------------------------------

    def _load(self, image, render_options: dict) -> tuple[Image, np.ndarray]:
        """An Image plus the native array it came from (written back unchanged as golden/artifact)."""
        if isinstance(image, (str, os.PathLike)):
            path = Path(image)
            if not path.is_absolute() and not path.exists():
                # Relative to the test file when not found from the current directory.
                beside = Path(self._node.path).parent / path
                path = beside if beside.exists() else path
            if path.suffix.lower() == ".toml":
                arr = np.asarray(self._render(path, render_options))
                return _from_array(arr, str(path)), arr
            if render_options:
                raise _CheckError("error: render_options: only for a scene (.toml) image")
            try:
                img = read_image(path)
            except InputError as exc:
                raise _CheckError(f"error: {exc}") from None
            if path.suffix.lower() == ".npy" and img.depth == "float":
                return img, np.load(path, allow_pickle=False)
            return img, _native(img)
        if isinstance(image, np.ndarray):
            return _from_array(image, "<array>"), image
        raise _CheckError(f"error: golden_image.check wants a numpy array or an image/scene path, "
                          f"not {type(image).__name__}")

    def _render(self, path: Path, options: dict) -> np.ndarray:
        """Render a scene file as `renderer render` would with the same options; one error line on failure."""
        unknown = sorted(set(options) - set(RENDER_OPTIONS))
        if unknown:
            raise _CheckError(f"error: render_options: unknown option {unknown[0]!r} "
                              f"(known: {', '.join(RENDER_OPTIONS)})")
        try:
            from renderer.errors import python_caller
            from renderer.scene import load_scene

            overrides = dict(options.get("overrides") or {})
            overrides.update(_assignments(options.get("set") or ()))
            for key, scene_key in (("width", "output.width"), ("height", "output.height"),
                                   ("samples", "output.samples"), ("precision", "render.precision")):
                if options.get(key) is not None:
                    overrides[scene_key] = options[key]
            defines = options.get("defines") or {}
            if not isinstance(defines, dict):
                defines = dict(define(d) for d in defines)
            include_dirs = [str(d) for d in options.get("include_dirs") or ()]
            # Their errors name the test's line that passed them, as the Python API's do (not the command line).
            scene = load_scene(path, overrides, {str(k): str(v) for k, v in defines.items()}, include_dirs,
                               options_origin=python_caller())
            session = self._session(options.get("backend", "vulkan"), options.get("driver"),
                                    bool(options.get("validation", False)))
            image, details = session.render_details(scene)
        except (InputError, RendererError) as exc:
            raise _CheckError(f"error: {exc}") from None
        if details.get("validation_messages"):
            raise _CheckError(f"error: {path}: validation layer: {details['validation_messages'][0]}")
        return image

    def _session(self, backend: str, driver: str | None, validation: bool):
        """One renderer.api.Session per (backend, driver, validation) for the whole test session."""
        from renderer.api import Session

        key = (backend, driver, validation)
        if key not in self._state.sessions:
            kwargs = {} if driver is None else {"driver": driver}
            try:
                self._state.sessions[key] = Session(backend, validation=validation, **kwargs)
            except TypeError:
                raise _CheckError("error: render_options: driver: this renderer cannot choose a driver") from None
        return self._state.sessions[key]


class _CheckError(Exception):
    """A check that cannot run (bad scene, unreadable image): `line` is the one `error:` line to show."""

    def __init__(self, line: str, place: _Place | None = None):
        super().__init__(line)
        self.line = line
        self.place = place


def _relative(path: Path, base: Path) -> str:
    """`path` relative to `base`, '/'-separated, each part made a valid name part."""
    try:
        rel = os.path.relpath(path, base)
    except ValueError:
        rel = path.name
    parts = [p for p in Path(rel).parts if p not in ("", ".")]
    if any(p == ".." for p in parts):
        parts = [path.name]
    return "/".join(_sanitize(p) or "_" for p in parts) or "."


def _sanitize(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.\-]+", "_", text).strip("._")


def _shift(value) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= cmp.MAX_SHIFT:
        raise ValueError(f"shift must be a whole number of pixels from 0 to {cmp.MAX_SHIFT}, not {value!r}")
    return value


def _assignments(items) -> dict:
    """`set` as {key: value} or ["KEY=VALUE", ...]; values parsed as TOML, else kept as strings (like --set)."""
    import tomllib

    if isinstance(items, dict):
        return dict(items)
    out = {}
    for item in items:
        key, sep, raw = str(item).partition("=")
        if not sep:
            raise InputError(f"{item!r} is not KEY=VALUE", file="render_options", key="set")
        try:
            out[key.strip()] = tomllib.loads(f"v = {raw}")["v"]
        except tomllib.TOMLDecodeError:
            out[key.strip()] = raw
    return out


def _tolerance(options: cmp.DiffOptions) -> dict:
    return {"metric": options.metric, "threshold": options.threshold, "max_bad": str(options.max_bad),
            "mask_threshold": options.mask_threshold, "ignore": [str(r) for r in options.ignore],
            "fail_above": options.fail_above, "shift": options.shift,
            "shift_mode": options.shift_mode if options.shift else None, "alpha": options.alpha}


def _meta_path(golden: Path) -> Path:
    return golden.with_name(golden.name.rsplit(".", 1)[0] + ".json")


def _read_meta(golden: Path) -> dict:
    """The NAME.json recorded beside a golden ({} when absent or unreadable)."""
    try:
        meta = json.loads(_meta_path(golden).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return meta if isinstance(meta, dict) else {}


def _pixel_hash(stored: np.ndarray) -> str:
    """sha256 of the pixels as the golden stores them (dtype, shape, little-endian samples), not of
    the file: two PNG encoders write the same pixels as different bytes."""
    arr = np.ascontiguousarray(stored)
    arr = arr.astype(arr.dtype.newbyteorder("<"), copy=False)
    head = f"{arr.dtype.str}:{','.join(str(n) for n in arr.shape)}:".encode("ascii")
    return hashlib.sha256(head + arr.tobytes()).hexdigest()


def _rect(value) -> cmp.Rect:
    if isinstance(value, cmp.Rect):
        return value
    if isinstance(value, str):
        return cmp.parse_rect(value)
    return cmp.parse_rect(",".join(str(int(v)) for v in value))


def _from_array(arr: np.ndarray, source: str) -> Image:
    try:
        return image_from_array(arr, source)
    except InputError as exc:
        raise _CheckError(f"error: {exc}") from None


def _load_mask(mask) -> np.ndarray | None:
    if mask is None:
        return None
    if isinstance(mask, (str, os.PathLike)):
        try:
            return cmp.mask_from_image(read_image(mask))
        except InputError as exc:
            raise _CheckError(f"error: {exc}") from None
    arr = np.asarray(mask)
    if arr.ndim == 3:
        return cmp.mask_from_image(_from_array(arr, "<mask>"))
    return arr != 0


def _native(img: Image) -> np.ndarray:
    if img.depth == "bool":
        return img.data != 0
    if img.depth in ("8", "16"):
        if img.maxval == _FULL_SCALE[img.depth]:
            return img.data
        # Fewer significant bits than the depth (a 16-bit PNG's sBIT): scaled to 16 bits as the PNG
        # specification scales them; _encode writes the sBIT back, so reading the golden gives these values.
        return np.rint(img.levels * (65535.0 / 255.0)).astype(np.uint16)
    return (img.levels / 255.0).astype(np.float32)


_FULL_SCALE = {"8": 255.0, "16": 65535.0}


def _significant_bits(img: Image) -> int | None:
    """The sBIT a golden of `img` carries: None at the full scale of its depth."""
    if img.depth not in _FULL_SCALE or img.maxval == _FULL_SCALE[img.depth]:
        return None
    return int(round(math.log2(img.maxval + 1)))


def _stored(img: Image, native: np.ndarray) -> np.ndarray:
    """The array the golden file holds: bool as uint8 0/255, everything else as given."""
    if img.depth == "bool":
        return np.asarray(native, dtype=np.uint8) * np.uint8(255)
    return np.asarray(native)


def _encode(img: Image, stored: np.ndarray) -> bytes:
    """Golden/artifact bytes: PNG for 8/16-bit (and bool, as 0/255), .npy for float."""
    if img.depth == "float":
        return npy_bytes(stored)
    return png_bytes(stored, _significant_bits(img))


def _environment() -> dict:
    from renderer import environment

    env = environment.host_environment()
    try:
        env["renderer"] = environment.environment()
    except Exception as exc:  # an optional diagnostic must never fail the golden update
        env["renderer_error"] = f"{type(exc).__name__}: {exc}"
    return env
