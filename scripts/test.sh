#!/usr/bin/env bash
# The test job: set up, lint, then the whole test suite with the Vulkan validation layer on, twice:
# on the system's lavapipe (Debian 12: Mesa 22.3.6) and on the project's Mesa 25.0 (scripts/drivers.sh),
# each selected by VK_ICD_FILENAMES alone, as a user's own set-up would. Both runs always run; the job
# fails if either does.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/drivers.sh
.venv/bin/ruff check .
status=0
for icd in /usr/share/vulkan/icd.d/lvp_icd.x86_64.json "$PWD/.drivers/mesa-25.0/lvp_icd.x86_64.json"; do
    echo "test: the whole suite on $icd"
    env -u VK_DRIVER_FILES -u RENDERER_DRIVER VK_ICD_FILENAMES="$icd" RENDERER_VALIDATION=1 \
        .venv/bin/python -m pytest "$@" || status=$?
done
exit $status
