"""Fresh seeds that every process of one test run agrees on.

Tests that put fresh seeds in their ids (parametrized at collection) must draw the same ones in every
pytest-xdist worker, or the workers collect different tests and the run stops before it starts. The run's
seed is RENDERER_TEST_SEED: tests/conftest.py draws it when the variable is unset, before xdist starts its
workers, which inherit it; the header of the run prints it, and setting it repeats the run's draws.
Hands on `fresh_seeds(name, count, low, high)`: `count` distinct integers in [low, high), one sequence per
name, so adding a test does not change another's draws.
"""

from __future__ import annotations

import os
import random
import secrets

ENV = "RENDERER_TEST_SEED"


def run_seed() -> int:
    """The run's seed, drawn and put in the environment by the first process that asks."""
    if not os.environ.get(ENV):
        os.environ[ENV] = str(secrets.randbits(32))
    return int(os.environ[ENV])


def fresh_seeds(name: str, count: int, low: int, high: int) -> list[int]:
    """`count` distinct seeds in [low, high) for the test `name`, the same in every worker of the run."""
    return random.Random(f"{run_seed()}:{name}").sample(range(low, high), count)
