"""The fuzz suite: hostile scenes never crash, hang or print more than one line (tier: fuzz, bounded).

Hypothesis generates scenes (tests/fuzzing.py): loading must give a Scene or one InputError, and
every scene that loads renders on lavapipe to a finite image with no validation message, or is refused
with an InputError. The example counts are bounded for CI (about 10 s here); benchmarks/fuzz.py runs
the same properties over 10,000 scenes and reports crashes and hangs.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from fuzzing import check_outcome, mutated_scenes, structured_scenes
from hypothesis import HealthCheck, given, settings

pytestmark = pytest.mark.fuzz  # the test tier (tests/conftest.py: every test has one)

ROOT = Path(__file__).resolve().parent.parent
BASE = (ROOT / "scenes" / "triangle_strip_fan.toml").read_text()

# deadline: a quadratic or blocking case shows up as a slow example; 2 s is ~50x the usual.
BOUNDED = settings(max_examples=120, deadline=2000, database=None, derandomize=True,
                   suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@BOUNDED
@given(structured_scenes())
def test_structured_scenes_load_or_are_refused_in_one_line(text):
    check_outcome(text)


@BOUNDED
@given(mutated_scenes(BASE))
def test_mutated_scenes_load_or_are_refused_in_one_line(text):
    check_outcome(text)


@settings(BOUNDED, max_examples=60)
@given(structured_scenes())
def test_scenes_that_load_render_finite_images_without_validation_messages(_session_renderer, text):
    before = len(_session_renderer.validation_messages)
    check_outcome(text, _session_renderer)
    assert _session_renderer.validation_messages[before:] == []
