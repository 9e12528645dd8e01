"""tests/runseed.py: the fresh seeds of a run are the same in every process of it (pytest-xdist's workers
collect the same test ids), fresh from one run to the next, and drawn again from RENDERER_TEST_SEED (tier: unit)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import runseed

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.unit
def test_a_name_draws_the_same_seeds_under_one_run_seed_and_others_under_another(monkeypatch):
    monkeypatch.setenv(runseed.ENV, "12345")
    first = runseed.fresh_seeds("textured", 5, 0, 10**6)
    assert first == runseed.fresh_seeds("textured", 5, 0, 10**6)
    assert len(set(first)) == 5 and all(0 <= s < 10**6 for s in first)
    assert first != runseed.fresh_seeds("mipmapped", 5, 0, 10**6)  # one sequence per name
    monkeypatch.setenv(runseed.ENV, "12346")
    assert first != runseed.fresh_seeds("textured", 5, 0, 10**6)


@pytest.mark.unit
def test_the_first_process_to_ask_draws_the_run_seed_and_puts_it_in_the_environment(monkeypatch):
    monkeypatch.delenv(runseed.ENV, raising=False)
    seed = runseed.run_seed()
    assert os.environ[runseed.ENV] == str(seed)
    assert runseed.run_seed() == seed
    monkeypatch.delenv(runseed.ENV)
    assert runseed.run_seed() != seed  # the next run draws anew (one chance in 2**32 to be the same)


@pytest.mark.unit
def test_a_process_started_by_this_run_collects_the_same_fresh_test_ids():
    """What an xdist worker does: a child of this process, inheriting its environment, collects the
    fresh-seeded tests with the seeds this process drew."""
    assert os.environ.get(runseed.ENV)  # drawn by tests/conftest.py before any worker could start
    proc = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider",
                           "tests/test_samplers.py", "-k", "every_declaration"],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    collected = [int(s) for s in re.findall(r"every_declaration[^\[]*\[(\d+)\]", proc.stdout)]
    assert collected == runseed.fresh_seeds("sampler declarations", 40, 0, 10**9)
