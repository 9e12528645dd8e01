"""Shared fixtures: one lavapipe renderer per test session, validation on, zero messages demanded.

RENDERER_VALIDATION=1 (set by scripts/test.sh) turns the validation layer on; every test
that renders through `vulkan` fails if the layer said anything during it. `backend` runs a test
on both executors (the analytic tier). Every test has a tier marker (pyproject.toml lists them).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from runseed import ENV as RUN_SEED_ENV
from runseed import run_seed

ROOT = Path(__file__).resolve().parent.parent
# Drawn here, in the controller, before pytest-xdist starts its workers: they inherit it and so collect
# the same fresh seeds (tests/runseed.py).
RUN_SEED = run_seed()


def pytest_report_header():
    return f"fresh seeds: {RUN_SEED_ENV}={RUN_SEED} (set it to draw this run's seeds again)"
VALIDATION = os.environ.get("RENDERER_VALIDATION", "1") != "0"
TIERS = ("unit", "analytic", "parity", "goldens", "fuzz")


def pytest_collection_modifyitems(items):
    """A test without a tier would escape every `-m TIER` run: refuse it."""
    untiered = [item.nodeid for item in items if not any(item.get_closest_marker(t) for t in TIERS)]
    if untiered:
        raise pytest.UsageError(f"tests without a tier marker ({', '.join(TIERS)}): {', '.join(untiered[:5])}")


@pytest.fixture(scope="session")
def _session_renderer():
    from renderer.vulkan import VulkanRenderer

    renderer = VulkanRenderer(validation=VALIDATION)
    yield renderer
    # Every frame a test prepared was destroyed: a frame left behind keeps its pipelines in use, beyond the
    # cache's bound (and the cache's own tests then see entries they did not make).
    held = [key[0].program.shading + " " + key[0].topology for key, count in renderer.pipelines._in_use.items()
            if count]
    renderer.close()
    assert renderer.validation_messages == [], renderer.validation_messages
    assert held == [], f"pipelines still held by frames no test destroyed: {held}"


@pytest.fixture(scope="session", autouse=True)
def _reference_rules(_session_renderer):
    """Every reference render of the run (subprocesses too) follows the rules of the generation of the
    driver under test (reference/rules.py), as renderer compare does by itself."""
    from reference import rules

    os.environ["RENDERER_REFERENCE_RULES"] = rules.for_renderer(_session_renderer).name


@pytest.fixture
def vulkan(_session_renderer):
    """The session's VulkanRenderer; the test fails on any validation message it caused."""
    before = len(_session_renderer.validation_messages)
    yield _session_renderer
    new = _session_renderer.validation_messages[before:]
    assert new == [], f"validation messages: {new}"


def _scene(scene):
    from renderer.scene import Scene, parse_scene

    return scene if isinstance(scene, Scene) else parse_scene(scene, "<test>", base_dir=ROOT / "scenes")


@pytest.fixture
def render(vulkan):
    """render(toml_text or Scene) -> image, with the session renderer."""
    return lambda scene, **kwargs: vulkan.render(_scene(scene), **kwargs).image


@pytest.fixture(params=["vulkan", "reference"])
def backend(request):
    """backend(toml_text or Scene) -> image, on each executor in turn: the session's VulkanRenderer
    (validation checked) and the numpy reference (at the scene's precision, the device's rules)."""
    if request.param == "vulkan":
        return request.getfixturevalue("render")
    import reference

    def _render(scene):
        scene = _scene(scene)
        return reference.render(scene, scene.render.precision)

    return _render


def image_size(path) -> tuple[int, int]:
    """(width, height) of the image file at `path`, the file closed again (Image.open(path).size leaves it open)."""
    from PIL import Image

    with Image.open(path) as image:
        return image.size


def stderr_on_a_terminal(argv: list, cwd=None, timeout: float = 120) -> tuple[int, str]:
    """Run `argv` with stderr on a pseudo-terminal nobody sized (0x0, as CI runners and `script` make) and
    stdout discarded: its exit code and everything it drew there."""
    import pty
    import subprocess

    leader, follower = pty.openpty()
    shown = b""
    try:
        done = subprocess.run([str(a) for a in argv], stderr=follower, stdout=subprocess.DEVNULL, cwd=cwd,
                              timeout=timeout)
        os.close(follower)
        while True:
            try:
                chunk = os.read(leader, 65536)
            except OSError:  # EIO: the terminal's other end is closed and everything was read
                break
            if not chunk:
                break
            shown += chunk
    finally:
        os.close(leader)
    return done.returncode, shown.decode()


def thread_count(pid: int) -> int:
    """The threads of process `pid` now (0 once it has ended): lavapipe's exist once its device is open."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return 0
    return int(next(line.split()[1] for line in status.splitlines() if line.startswith("Threads:")))


def waiting_on_the_device(pid: int) -> bool:
    """Process `pid`'s main thread asleep (the fence wait) while another of its threads runs (lavapipe
    rasterizing): a frame is on the device. A JIT compile or an import runs on the main thread itself."""
    states = {}
    try:
        for task in Path(f"/proc/{pid}/task").iterdir():
            # The state follows the command name's closing parenthesis (the name may hold spaces).
            states[int(task.name)] = (task / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return states.get(pid) == "S" and any(s == "R" for tid, s in states.items() if tid != pid)


# The mutation catalog's catch rate (tests/test_compare_mutations.py), judged where every result arrives: here
# in a serial run, on the controller under xdist (each worker's reports carry the results as user properties).
_catalog_results: dict = {}


def pytest_runtest_logreport(report):
    if report.when == "call":
        for name, value in report.user_properties:
            if name == "catalog_mutation":
                _catalog_results[value["id"]] = value


def pytest_sessionfinish(session):
    if hasattr(session.config, "workerinput") or not _catalog_results:
        return
    from test_compare_mutations import CATALOG, CATCH_RATE, catalog_summary

    if set(_catalog_results) != {m.id for m in CATALOG}:
        return  # a part of the catalog ran (-k, a failure under -x): no rate to judge
    summary = catalog_summary(_catalog_results)
    out = ROOT / "tests" / "results"
    out.mkdir(parents=True, exist_ok=True)
    (out / "mutations.json").write_text(json.dumps(summary, indent=2) + "\n")
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    line = (f"mutation catalog: {summary['caught']} of {summary['mutations']} caught, "
            f"catch rate {summary['catch_rate']:.3f} (at least {CATCH_RATE} wanted)")
    if reporter is not None:
        reporter.write_line(line, red=summary["catch_rate"] < CATCH_RATE)
    if summary["catch_rate"] < CATCH_RATE:
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
