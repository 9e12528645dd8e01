#!/usr/bin/env bash
# A Debian 13 (trixie) root under .drivers/debian-13/ (git-ignored), for running the project on trixie's
# lavapipes from another Debian release: debootstrap from Debian's own archive, the host's CA certificates
# and pip configuration copied in (pip inside the root reaches PyPI the way the host does), and a copy of
# this checkout at /project inside it. The system driver of the host is never touched.
#
#   scripts/debian13.sh make          build the root once (cached: a later call costs a stamp test)
#   scripts/debian13.sh test [ARGS]   copy the checkout in and run ./scripts/test.sh ARGS inside the root
#   scripts/debian13.sh run CMD...    copy the checkout in and run CMD inside the root, in /project
#
# Inside the root the checkout is a fresh Debian 13 machine's: test.sh there installs trixie's packages, makes
# its own .venv, fetches trixie-backports' lavapipe (scripts/drivers.sh) and runs the suite on each driver.
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/debian-sources.sh

root_dir="$PWD/.drivers/debian-13"
root="$root_dir/root"
stamp="$root_dir/.root-complete"
suite=trixie

make_root() {
    [ -f "$stamp" ] && [ -x "$root/usr/bin/python3" ] && return 0
    [ "$(id -u)" = 0 ] || { echo "debian13: making a root needs root (debootstrap, chroot)"; exit 1; }
    host_package debootstrap
    read -r uri keyring < <(debian_source "$(. /etc/os-release && echo "${VERSION_CODENAME:-}")")
    # A Debian 12 keyring carries trixie's keys (debian-archive-keyring 2023.3 and newer).
    [ "$keyring" != "-" ] || keyring=/usr/share/keyrings/debian-archive-keyring.gpg
    tmp="$root_dir/.root.tmp"
    umount_all "$tmp"
    rm -rf "$tmp"
    mkdir -p "$tmp" "$root_dir/debs"
    echo "debian13: debootstrap $suite from $uri into .drivers/debian-13/ (a few minutes, once)"
    debootstrap --variant=minbase --keyring="$keyring" --cache-dir="$root_dir/debs" \
        --include=ca-certificates,python3,python3-venv,git,rsync "$suite" "$tmp" "$uri" \
        > "$root_dir/debootstrap.log" 2>&1 || { tail -n 30 "$root_dir/debootstrap.log"; exit 1; }
    # The release's own suites, as a fresh install has them (deb822, Debian 13's default).
    rm -f "$tmp/etc/apt/sources.list"
    cat > "$tmp/etc/apt/sources.list.d/debian.sources" <<EOF
Types: deb
URIs: $uri
Suites: $suite $suite-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
    touch "$stamp.tmp-ok"
    rm -rf "$root"
    mv "$tmp" "$root"
    rm -f "$stamp.tmp-ok"
    touch "$stamp"
    echo "debian13: root ready: $(cat "$root/etc/debian_version")"
}

# Whatever the host trusts and how its pip reaches PyPI, refreshed on every entry.
host_config() {
    if [ -f /etc/ssl/certs/ca-certificates.crt ]; then
        mkdir -p "$root/usr/local/share/ca-certificates"
        cp /etc/ssl/certs/ca-certificates.crt "$root/usr/local/share/ca-certificates/host-bundle.crt"
        chroot "$root" /usr/sbin/update-ca-certificates > /dev/null 2>&1 || true
    fi
    [ -f /etc/pip.conf ] && cp /etc/pip.conf "$root/etc/pip.conf"
    cp /etc/resolv.conf "$root/etc/resolv.conf" 2>/dev/null || true
}

umount_all() {
    local base="$1" m
    [ -d "$base" ] || return 0
    # Deepest first.
    for m in $(awk -v b="$base" 'index($2, b) == 1 { print $2 }' /proc/mounts | sort -r); do
        umount -l "$m" 2>/dev/null || true
    done
}

mount_root() {
    umount_all "$root"
    mount -t proc proc "$root/proc"
    mount --rbind /dev "$root/dev"
    mount --rbind /sys "$root/sys"
    mkdir -p "$root/dev/shm"
    trap 'umount_all "$root"' EXIT
    trap 'exit 143' TERM; trap 'exit 130' INT  # a killed run unmounts too (EXIT runs on exit, not on a signal)
}

host_package() {  # a Debian package this script runs on the host, installed when it is missing
    command -v "$1" > /dev/null && return 0
    echo "debian13: installing the Debian package $1"
    apt-get install -y -q --no-install-recommends "$1" > /dev/null 2>&1 ||
        { apt-get update -q > /dev/null && apt-get install -y -q --no-install-recommends "$1"; }
}

copy_checkout() {
    host_package rsync  # not in a minimal Debian install
    mkdir -p "$root/project"
    # The root keeps its own .venv, .drivers and caches; everything else is this checkout as it is now.
    # No trailing slash on .venv and .drivers: a worktree's may be symlinks (to the main checkout's), which
    # a directory-only pattern would copy over the root's own.
    rsync -a --delete --exclude=/.venv --exclude=/.drivers --exclude=/.cache/ --exclude=/out/ \
        --exclude=/tests/results/ --exclude=__pycache__/ --exclude=/.pytest_cache/ --exclude=/.ruff_cache/ --exclude=*.egg-info/ \
        ./ "$root/project/"
}

run_inside() {
    # One run at a time: runs share the root's /project and its mounts.
    mkdir -p "$root_dir"
    exec 9> "$root_dir/.lock"
    flock -n 9 || { echo "debian13: waiting for another run inside the root to finish"; flock 9; }
    make_root
    host_config
    copy_checkout
    mount_root
    local pass=(HOME=/root PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin LANG=C.UTF-8
                TERM="${TERM:-dumb}" CI="${CI:-}")
    chroot "$root" /usr/bin/env -i "${pass[@]}" /bin/bash -c 'cd /project && "$@"' bash "$@"
}

case "${1:-}" in
    make) make_root ;;
    test) shift; run_inside ./scripts/test.sh "$@" ;;
    run) shift; [ $# -gt 0 ] || { echo "debian13: run needs a command"; exit 2; }; run_inside "$@" ;;
    *) echo "usage: scripts/debian13.sh make | test [PYTEST ARGS] | run CMD..."; exit 2 ;;
esac
