"""`python -m renderer` is the `renderer` command."""

import sys

from .process import run

sys.exit(run())
