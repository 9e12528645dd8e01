#!/usr/bin/env bash
# Set-up on a fresh Debian 12 machine, idempotent and quick when already done:
# Debian packages (lavapipe, the Vulkan loader, glslang, the validation layer), a .venv, the project.
set -euo pipefail
cd "$(dirname "$0")/.."

packages="mesa-vulkan-drivers libvulkan1 glslang-tools vulkan-validationlayers chromium chromium-driver"
python3 -c 'import venv, ensurepip' 2>/dev/null || packages="$packages python3-venv"
missing=""
for p in $packages; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -n "$missing" ]; then
    sudo=""
    [ "$(id -u)" = 0 ] || sudo="sudo"
    echo "setup: installing Debian packages:$missing"
    $sudo apt-get update -q
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends $missing
fi

python3 -c 'import sys; sys.exit(sys.version_info < (3, 11))' || { echo "setup: Python 3.11+ needed"; exit 1; }
[ -x .venv/bin/python ] || python3 -m venv .venv
stamp=.venv/.renderer-installed
want="$(cat pyproject.toml | sha256sum | cut -c1-16)"
if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
    echo "setup: installing the project into .venv"
    if ! .venv/bin/python -m pip install -e ".[test]" > .venv/pip.log 2>&1; then
        cat .venv/pip.log
        exit 1
    fi
    echo "$want" > "$stamp"
fi
