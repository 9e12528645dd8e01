#!/usr/bin/env bash
# The test job: set up, lint, then the whole test suite with the Vulkan validation layer on.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
.venv/bin/ruff check .
RENDERER_VALIDATION=1 .venv/bin/python -m pytest "$@"
