"""pytest plugin: compare rendered images against stored golden images.

Takes, per test, an image through the `golden_image` fixture —
`golden_image.check(image, name="sphere", threshold=1, max_bad="0.1%")` where
image is a numpy array (H,W[,C]), a PNG/.npy path, or a scene `.toml` path
rendered by `renderer.api.render_file` — and the options `--update-goldens`,
`--golden-results DIR` and ini `golden_dir` / `golden_results`.
Hands on a pass, or a failure naming the artifacts (actual, expected, heatmap,
JSON, HTML) it wrote to the results folder; at the end of the run an
`index.html` summary of every check there. With --update-goldens it (re)writes
goldens that are missing or out of tolerance, each with `NAME.json` recording
the environment that rendered it.

Registered through the `pytest11` entry point `renderer_goldens`. Under
pytest-xdist each worker writes one small JSON record per check into
`RESULTS/.run/`; the controller (the process without `config.workerinput`)
clears old records when it starts and merges them into index.html when it
finishes, so no inter-process messaging is needed.
"""

from __future__ import annotations

import datetime
import hashlib
import json
import os
import platform
import re
import shutil
import sys
import uuid
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from renderer.atomic import write_bytes_atomic, write_text_atomic
from renderer.errors import InputError
from renderer.imagediff import compare as cmp
from renderer.imagediff import report
from renderer.imagediff.io import Image, image_from_array, npy_bytes, png_bytes, read_image

RUN_DIR = ".run"
INDEX = "index.html"
_NAME_RE = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.\-]*(/[A-Za-z0-9_][A-Za-z0-9_.\-]*)*")


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("renderer-goldens", "golden image comparison (renderer)")
    group.addoption("--update-goldens", action="store_true", default=False,
                    help="write golden images that are missing or out of tolerance, instead of failing")
    group.addoption("--golden-results", metavar="DIR", default=None,
                    help="where failure artifacts and index.html go (default: ini golden_results, "
                         "tests/results under the rootdir)")
    parser.addini("golden_dir", "directory of golden images, relative to the rootdir",
                  default="tests/goldens")
    parser.addini("golden_results", "directory for failure artifacts, relative to the rootdir",
                  default="tests/results")


@dataclass
class _State:
    golden_dir: Path
    results_dir: Path
    update: bool
    is_worker: bool
    names: dict[str, str] = field(default_factory=dict)


_STATE = pytest.StashKey[_State]()


def pytest_configure(config: pytest.Config) -> None:
    root = config.rootpath
    results_opt = config.getoption("--golden-results")
    if results_opt:
        results = Path(config.invocation_params.dir, results_opt)
    else:
        results = root / config.getini("golden_results")
    state = _State(golden_dir=root / config.getini("golden_dir"), results_dir=results,
                   update=bool(config.getoption("--update-goldens")),
                   is_worker=hasattr(config, "workerinput"))
    config.stash[_STATE] = state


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
    return f"renderer goldens: {_show(state.golden_dir)}{mode}, results: {_show(state.results_dir)}"


def _show(path: Path) -> str:
    try:
        return os.path.relpath(path)
    except ValueError:
        return str(path)


def _clear_previous_run(results: Path) -> None:
    """Delete what the previous run left (artifacts named in its records, its index)."""
    run_dir = results / RUN_DIR
    if not run_dir.is_dir():
        return
    for rec_file in run_dir.glob("*.json"):
        try:
            record = json.loads(rec_file.read_text(encoding="utf-8"))
            for rel in record.get("artifacts", {}).values():
                target = (results / rel).resolve()
                # Never delete outside the results folder, whatever a record says.
                if results.resolve() in target.parents:
                    target.unlink(missing_ok=True)
        except (OSError, ValueError, AttributeError):
            pass
    shutil.rmtree(run_dir, ignore_errors=True)
    (results / INDEX).unlink(missing_ok=True)


def pytest_sessionfinish(session: pytest.Session) -> None:
    state = session.config.stash.get(_STATE, None)
    if state is None or state.is_worker:
        return
    records = _load_records(state.results_dir)
    if records:
        from renderer.reports.golden_summary import write_summary

        write_summary(state.results_dir / INDEX, records, state.golden_dir, _environment)


def pytest_terminal_summary(terminalreporter, config: pytest.Config) -> None:
    state = config.stash.get(_STATE, None)
    if state is None or state.is_worker:
        return
    records = _load_records(state.results_dir)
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
    records.sort(key=lambda r: (r.get("status") not in ("failed", "missing"), r.get("nodeid", ""),
                                r.get("name", "")))
    return records


@pytest.fixture
def golden_image(request: pytest.FixtureRequest) -> GoldenImage:
    """Compare images against goldens: `golden_image.check(image, name=..., threshold=..., max_bad=...)`."""
    state = request.config.stash.get(_STATE, None)
    if state is None:
        raise RuntimeError("renderer golden plugin is not configured")
    return GoldenImage(state, request.node)


class GoldenImage:
    """The fixture object; one per test."""

    def __init__(self, state: _State, node: pytest.Item):
        self._state = state
        self._node = node
        self._count = 0
        self._used: set[str] = set()

    def check(self, image, name: str | None = None, *, threshold: float = 0.0,
              max_bad: int | str = 0, metric: str = "abs", mask=None, mask_threshold: float = 255.0,
              ignore=(), render_options: dict | None = None) -> cmp.DiffResult | None:
        """Compare `image` with golden `name`; fail the test if it is missing or differs.

        image: numpy array (H,W[,C]) uint8/uint16/float/bool, a PNG or .npy path,
        or a scene .toml path (rendered with renderer.api.render_file).
        threshold/mask_threshold are in 8-bit levels, max_bad is a count or "P%",
        mask an array or image path, ignore a list of (x,y,w,h) or "x,y,w,h";
        render_options are passed to render_file (e.g. {"backend": "reference"}).
        Returns the DiffResult (None when a golden was just created).
        """
        __tracebackhide__ = True
        name = self._claim_name(name)
        try:
            options = cmp.DiffOptions(
                threshold=cmp.parse_levels(threshold), max_bad=cmp.parse_max_bad(max_bad),
                mask_threshold=cmp.parse_levels(mask_threshold, "mask_threshold"), metric=metric,
                ignore=tuple(_rect(r) for r in ignore))
        except ValueError as exc:
            raise ValueError(f"golden_image.check({name!r}): {exc}") from None
        actual, native = _load(image, render_options or {})
        mask_arr = _load_mask(mask)
        golden = self._find_golden(name, actual)

        result = None
        if golden is not None:
            try:
                expected = read_image(golden)
            except InputError as exc:
                if not self._state.update:
                    pytest.fail(f"golden {name!r} is unreadable: {exc}", pytrace=False)
                expected = None
            if expected is not None:
                try:
                    result = cmp.compare(expected, actual, options, mask=mask_arr)
                except InputError as exc:
                    pytest.fail(f"golden {name!r}: {exc}", pytrace=False)
                if result.equal:
                    self._record(name, "passed", result.summary(), golden)
                    return result

        if self._state.update:
            path = self._write_golden(name, actual, native, options)
            status = "created" if golden is None else "updated"
            self._record(name, status, f"{status} {_show(path)}", path)
            return result

        if golden is None:
            target = self._golden_path(name, actual)
            arts = self._write_artifacts(name, actual, native, None, None, None)
            self._record(name, "missing", f"no golden {_show(target)}", target, arts)
            pytest.fail(f"golden image {name!r} is missing ({_show(target)}); run pytest with "
                        f"--update-goldens to create it from this result "
                        f"(saved as {_show(self._state.results_dir / arts['actual'])})", pytrace=False)

        arts = self._write_artifacts(name, actual, native, expected, golden, result)
        self._record(name, "failed", result.summary(), golden, arts)
        pytest.fail(f"golden image {name!r} differs from {_show(golden)}: {result.details()}\n"
                    f"artifacts: {_show(self._state.results_dir / arts['html'])} "
                    f"(and {', '.join(sorted(k for k in arts if k != 'html'))}); "
                    f"run with --update-goldens to accept the new image", pytrace=False)

    # ---- names and files ------------------------------------------------

    def _claim_name(self, name: str | None) -> str:
        if name is None:
            base = re.sub(r"[^A-Za-z0-9_.\-]+", "_", self._node.name).strip("._") or "image"
            name = base if self._count == 0 else f"{base}_{self._count}"
        self._count += 1
        if not _NAME_RE.fullmatch(name) or ".." in name.split("/"):
            raise ValueError(f"golden name {name!r}: use letters, digits, _ . - and / only")
        owner = self._state.names.get(name)
        # Same name from the same test id in a new fixture instance is a rerun, not a clash.
        if name in self._used or (owner is not None and owner != self._node.nodeid):
            raise ValueError(f"golden name {name!r} is used twice ({owner} and {self._node.nodeid})")
        self._used.add(name)
        self._state.names[name] = self._node.nodeid
        return name

    def _golden_path(self, name: str, actual: Image) -> Path:
        return self._state.golden_dir / (name + (".npy" if actual.depth == "float" else ".png"))

    def _find_golden(self, name: str, actual: Image) -> Path | None:
        preferred = self._golden_path(name, actual)
        if preferred.exists():
            return preferred
        for suffix in (".png", ".npy"):
            candidate = self._state.golden_dir / (name + suffix)
            if candidate.exists():
                return candidate
        return None

    def _write_golden(self, name: str, actual: Image, native: np.ndarray, options: cmp.DiffOptions) -> Path:
        path = self._golden_path(name, actual)
        path.parent.mkdir(parents=True, exist_ok=True)
        blob = _encode(actual, native)
        write_bytes_atomic(path, blob)
        for suffix in (".png", ".npy"):
            # One golden per name, so lookups stay unambiguous after a format change.
            other = self._state.golden_dir / (name + suffix)
            if other != path:
                other.unlink(missing_ok=True)
        meta = {
            "name": name,
            "file": path.name,
            "sha256": hashlib.sha256(blob).hexdigest(),
            "format": actual.describe(),
            "test": self._node.nodeid,
            "recorded_at": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "tolerance": {"metric": options.metric, "threshold": options.threshold,
                          "max_bad": str(options.max_bad), "mask_threshold": options.mask_threshold,
                          "ignore": [str(r) for r in options.ignore]},
            "environment": _environment(),
        }
        write_text_atomic(path.with_name(path.name.rsplit(".", 1)[0] + ".json"),
                          json.dumps(meta, indent=2, default=str) + "\n")
        return path

    def _write_artifacts(self, name: str, actual: Image, native: np.ndarray, expected: Image | None,
                         golden: Path | None, result: cmp.DiffResult | None) -> dict[str, str]:
        results = self._state.results_dir
        (results / name).parent.mkdir(parents=True, exist_ok=True)
        arts: dict[str, str] = {}

        def put(key: str, rel: str, blob: bytes) -> None:
            write_bytes_atomic(results / rel, blob)
            arts[key] = rel

        ext = ".npy" if actual.depth == "float" else ".png"
        put("actual", f"{name}.actual{ext}", _encode(actual, native))
        if golden is not None and expected is not None and result is not None:
            put("expected", f"{name}.expected{golden.suffix}", golden.read_bytes())
            heat = report.heatmap(expected, result)
            if heat is not None:
                put("heatmap", f"{name}.diff.png", png_bytes(heat))
            data = report.result_dict(result, expected, actual)
            data["test"] = self._node.nodeid
            data["golden"] = str(golden)
            put("json", f"{name}.json", report.json_text(data).encode("utf-8"))
            page = report.html_page(data, expected, actual, heat, title=f"{self._node.nodeid}: {name}", result=result)
            put("html", f"{name}.html", page.encode("utf-8"))
        return arts

    def _record(self, name: str, status: str, summary: str, golden: Path | None,
                artifacts: dict[str, str] | None = None) -> None:
        run_dir = self._state.results_dir / RUN_DIR
        run_dir.mkdir(parents=True, exist_ok=True)
        record = {"nodeid": self._node.nodeid, "name": name, "status": status, "summary": summary,
                  "golden": None if golden is None else str(golden), "artifacts": artifacts or {}}
        # A random file name: xdist workers write here concurrently without coordinating.
        write_text_atomic(run_dir / f"{uuid.uuid4().hex}.json", json.dumps(record) + "\n")


def _rect(value) -> cmp.Rect:
    if isinstance(value, cmp.Rect):
        return value
    if isinstance(value, str):
        return cmp.parse_rect(value)
    return cmp.parse_rect(",".join(str(int(v)) for v in value))


def _load(image, render_options: dict) -> tuple[Image, np.ndarray]:
    """An Image plus the native array it came from (written back unchanged as golden/artifact)."""
    __tracebackhide__ = True
    if isinstance(image, (str, os.PathLike)):
        path = Path(image)
        if path.suffix.lower() == ".toml":
            try:
                from renderer.api import render_file
            except ImportError as exc:
                pytest.fail(f"cannot render {path}: renderer.api.render_file is unavailable ({exc})",
                            pytrace=False)
            arr = np.asarray(render_file(path, **render_options))
            return _from_array(arr, str(path)), arr
        try:
            img = read_image(path)
        except InputError as exc:
            pytest.fail(str(exc), pytrace=False)
        if path.suffix.lower() == ".npy" and img.depth == "float":
            return img, np.load(path, allow_pickle=False)
        return img, _native(img)
    if isinstance(image, np.ndarray):
        return _from_array(image, "<array>"), image
    raise TypeError(f"golden_image.check wants a numpy array or an image/scene path, not {type(image).__name__}")


def _from_array(arr: np.ndarray, source: str) -> Image:
    __tracebackhide__ = True
    try:
        return image_from_array(arr, source)
    except InputError as exc:
        pytest.fail(str(exc), pytrace=False)


def _load_mask(mask) -> np.ndarray | None:
    __tracebackhide__ = True
    if mask is None:
        return None
    if isinstance(mask, (str, os.PathLike)):
        try:
            return cmp.mask_from_image(read_image(mask))
        except InputError as exc:
            pytest.fail(str(exc), pytrace=False)
    arr = np.asarray(mask)
    if arr.ndim == 3:
        return cmp.mask_from_image(image_from_array(arr, "<mask>"))
    return arr != 0


def _native(img: Image) -> np.ndarray:
    if img.depth == "8" or img.depth == "bool":
        return np.rint(img.levels).astype(np.uint8)
    if img.depth == "16":
        return np.rint(img.levels * (65535.0 / 255.0)).astype(np.uint16)
    return (img.levels / 255.0).astype(np.float32)


def _encode(img: Image, native: np.ndarray) -> bytes:
    """Golden/artifact bytes: PNG for 8/16-bit (and bool, as 0/255), .npy for float."""
    if img.depth == "float":
        return npy_bytes(native)
    if img.depth == "bool":
        return png_bytes(np.asarray(native, dtype=np.uint8) * 255)
    return png_bytes(native)


def _environment() -> dict:
    env: dict = {
        "python": sys.version.split()[0],
        "implementation": platform.python_implementation(),
        "platform": platform.platform(),
        "machine": platform.machine(),
        "numpy": np.__version__,
    }
    try:
        from renderer.api import environment
    except ImportError:
        return env
    try:
        env["renderer"] = environment()
    except Exception as exc:  # an optional diagnostic must never fail the golden update
        env["renderer_error"] = f"{type(exc).__name__}: {exc}"
    return env
