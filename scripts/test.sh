#!/usr/bin/env bash
# The test job: set up, lint, then the whole test suite with the Vulkan validation layer on, once per lavapipe:
# the system's (Debian 12: Mesa 22.3; Debian 13: Mesa 25.0) and the project's second generation
# (scripts/drivers.sh: 25.0 on Debian 12, 26.1 on Debian 13), each selected by VK_ICD_FILENAMES alone, as a
# user's own set-up would; the ICDs come from renderer/drivers.py, which finds them by any lvp_icd*.json name.
# The first run has PYTHONDONTWRITEBYTECODE unset and the second set, so that no test depends on it.
# On Debian 12 as root, the suite then runs again inside a Debian 13 root (scripts/debian13.sh) on trixie's
# two lavapipes; RENDERER_DEBIAN13=0 leaves that out. Every run always runs; the job fails if any does.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/drivers.sh
.venv/bin/ruff check .
mapfile -t icds < <(.venv/bin/python -m renderer.drivers --suite-icds)
[ "${#icds[@]}" -gt 0 ] || { echo "test: no lavapipe ICD found (renderer/drivers.py)"; exit 1; }
status=0
bytecode=(-u PYTHONDONTWRITEBYTECODE)
for icd in "${icds[@]}"; do
    echo "test: the whole suite on $icd"
    env -u VK_DRIVER_FILES -u RENDERER_DRIVER "${bytecode[@]}" VK_ICD_FILENAMES="$icd" RENDERER_VALIDATION=1 \
        .venv/bin/python -m pytest "$@" || status=$?
    bytecode=(PYTHONDONTWRITEBYTECODE=1)
done
codename="$(. /etc/os-release 2>/dev/null && echo "${VERSION_CODENAME:-}")" || codename=""
if [ "$codename" = bookworm ] && [ "${RENDERER_DEBIAN13:-1}" != 0 ]; then
    if [ "$(id -u)" = 0 ]; then
        echo "test: the whole suite inside a Debian 13 root (scripts/debian13.sh)"
        scripts/debian13.sh test "$@" || status=$?
    else
        echo "test: not root: the Debian 13 root (trixie's lavapipes) is left out; scripts/debian13.sh needs root"
    fi
fi
exit $status
