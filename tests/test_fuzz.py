"""The fuzz suite: hostile inputs never crash, hang or print more than one line (tier: fuzz, bounded).

Hypothesis generates (tests/fuzzing.py) scenes, mesh files (OBJ, PLY, STL), custom shaders with
include graphs, and batch SPECs: loading must give a Scene (or jobs) or one InputError, and every
scene that loads renders on lavapipe to a finite image with no validation message, or is refused with
an InputError. Each run draws a fresh seed (or RENDERER_FUZZ_SEED), printed with any failure so it
can be replayed; the example counts are a fixed budget per run (about a minute and a half here). benchmarks/fuzz.py
runs the same properties over 10,000 scenes and 1,000 cases through the whole CLI.
"""

from __future__ import annotations

import functools
import os
import secrets
from pathlib import Path

import pytest
from fuzzing import (
    check_file_case,
    check_outcome,
    check_spec,
    mesh_scenes,
    mutated_scenes,
    shader_trees,
    spec_texts,
    structured_scenes,
    write_case,
)
from hypothesis import HealthCheck, given, seed, settings

pytestmark = pytest.mark.fuzz  # the test tier (tests/conftest.py: every test has one)

ROOT = Path(__file__).resolve().parent.parent
BASE = (ROOT / "scenes" / "triangle_strip_fan.toml").read_text()
SEED = int(os.environ.get("RENDERER_FUZZ_SEED") or secrets.randbits(32))

# deadline: a quadratic or blocking case shows up as a slow example; 2 s is ~50x the usual.
BOUNDED = settings(max_examples=120, deadline=2000, database=None,
                   suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                          HealthCheck.function_scoped_fixture])


def fresh_seed(test):
    """The run's seed for `test`, named in its failure: RENDERER_FUZZ_SEED=N replays it."""
    seeded = seed(SEED)(test)

    @functools.wraps(seeded)
    def run(*args, **kwargs):
        try:
            return seeded(*args, **kwargs)
        except BaseException as exc:
            exc.add_note(f"fuzz seed {SEED}: replay with RENDERER_FUZZ_SEED={SEED}")
            raise

    return run


@fresh_seed
@BOUNDED
@given(structured_scenes())
def test_structured_scenes_load_or_are_refused_in_one_line(text):
    check_outcome(text)


@fresh_seed
@BOUNDED
@given(mutated_scenes(BASE))
def test_mutated_scenes_load_or_are_refused_in_one_line(text):
    check_outcome(text)


@fresh_seed
@settings(BOUNDED, max_examples=60)
@given(structured_scenes())
def test_scenes_that_load_render_finite_images_without_validation_messages(_session_renderer, text):
    before = len(_session_renderer.validation_messages)
    check_outcome(text, _session_renderer)
    assert _session_renderer.validation_messages[before:] == []


@fresh_seed
@settings(BOUNDED, max_examples=150)
@given(mesh_scenes())
def test_mesh_files_load_or_are_refused_in_one_line(tmp_path_factory, case):
    check_file_case(write_case(case, tmp_path_factory.mktemp("mesh")))


@fresh_seed
@settings(BOUNDED, max_examples=150)
@given(shader_trees())
def test_shader_include_graphs_load_or_are_refused_without_echoing_outside_files(tmp_path_factory, case):
    check_file_case(write_case(case, tmp_path_factory.mktemp("glsl")))


@fresh_seed
@settings(BOUNDED, max_examples=30, deadline=None)  # two glslang runs and the cascade's reruns; --timeout bounds them
@given(shader_trees())
def test_shader_include_graphs_that_load_compile_or_are_refused_at_the_users_file(_session_renderer,
                                                                                 tmp_path_factory, case):
    """What the loader lets through glslang either compiles or is one InputError naming the user's file,
    never a temporary path and never the text of a file outside the scene's folders; a shader that compiles
    but never writes out_color gets its ShaderWarning, which holds to the same."""
    import warnings

    from fuzzing import SECRET

    from renderer.errors import InputError, ShaderWarning
    from renderer.scene import load_scene

    root = tmp_path_factory.mktemp("compile")
    path = write_case(case, root)
    try:
        scene = load_scene(path)
    except InputError:
        return
    messages = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ShaderWarning)
        try:
            _session_renderer.render(scene)
        except InputError as exc:
            messages.append(str(exc))
    for warning in caught:
        if warning.category is not ShaderWarning:  # not this test's: shown as it would have been
            warnings.warn_explicit(warning.message, warning.category, warning.filename, warning.lineno)
            continue
        assert "never writes out_color" in str(warning.message), warning.message
        messages.append(str(warning.message))
    for message in messages:
        assert message.isprintable() and SECRET not in message and "renderer-spv" not in message, message


@fresh_seed
@settings(BOUNDED, max_examples=150)
@given(spec_texts())
def test_batch_specs_expand_within_their_limit_or_are_refused_in_one_line(tmp_path_factory, text):
    check_spec(text, tmp_path_factory.mktemp("spec"))
