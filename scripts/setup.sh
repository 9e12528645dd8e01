#!/usr/bin/env bash
# Set-up on a fresh Debian 12 (bookworm) or 13 (trixie) machine, idempotent and quick when already done:
# Debian packages (lavapipe, the Vulkan loader, glslang, the validation layer), a .venv, the project.
# On another apt-based system it asks apt-get for the same package names and says so; without apt-get it
# installs nothing from the system and says which programs the project needs.
set -euo pipefail
cd "$(dirname "$0")/.."

codename="$(. /etc/os-release 2>/dev/null && echo "${VERSION_CODENAME:-}")" || codename=""
case "$codename" in
    bookworm | trixie) ;;
    *) if command -v apt-get > /dev/null; then
           echo "setup: '${codename:-unknown}' is not Debian 12 or 13: asking apt-get for Debian's package names"
       else
           echo "setup: no apt-get here: install lavapipe (Mesa's Vulkan on the CPU), the Vulkan loader,"\
                "glslangValidator and the Khronos validation layer yourself; setting up .venv only"
       fi ;;
esac

# libegl1 libegl-mesa0 libgl1-mesa-dri: OpenGL on llvmpipe for moderngl, the peer the tests agree with.
packages="mesa-vulkan-drivers libvulkan1 glslang-tools vulkan-validationlayers chromium chromium-driver"
packages="$packages libegl1 libegl-mesa0 libgl1-mesa-dri"
# Debian's python3 imports ensurepip without python3-venv but cannot make a venv with it: ask dpkg, where
# the system python is Debian's; a python3 of its own (pyenv, /usr/local) brings venv and ensurepip itself.
if [ "$(command -v python3)" = /usr/bin/python3 ]; then packages="$packages python3-venv"
else python3 -c 'import venv, ensurepip' 2>/dev/null || packages="$packages python3-venv"; fi
missing=""
for p in $packages; do
    case "$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null)" in *"install ok installed"*) ;; *) missing="$missing $p" ;; esac
done
if [ -n "$missing" ] && command -v apt-get > /dev/null; then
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
    if ! .venv/bin/python -m pip install -e ".[test,flip,bench]" > .venv/pip.log 2>&1; then
        cat .venv/pip.log
        exit 1
    fi
    echo "$want" > "$stamp"
fi
