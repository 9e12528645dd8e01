#!/usr/bin/env bash
# Project-local second lavapipe: the other Mesa generation that this Debian release's archive offers, from its
# backports suite, unpacked into .drivers/mesa-X.Y/ (git-ignored) with its own ICD json:
#   Debian 12 (bookworm): Mesa 25.0.x from bookworm-backports, with the backported libdrm it needs;
#   Debian 13 (trixie):   Mesa 26.1.x from trixie-backports, with trixie's libdisplay-info if not installed;
#   any other release:    nothing (one line says so); the suite then runs on the system's lavapipe alone.
# The system's driver is never touched: apt runs with a private source list, private package lists and a
# private cache under .drivers/apt/, so neither /etc/apt nor the installed packages change. The suite's URI and
# keyring are read from the system's own Debian source entry (no host is written here). Idempotent: once the
# stamp is there (a complete unpack and ICD json), this costs a few file tests and no apt-get update.
set -euo pipefail
cd "$(dirname "$0")/.."

. scripts/debian-sources.sh

codename="$(. /etc/os-release 2>/dev/null && echo "${VERSION_CODENAME:-}")" || codename=""
case "$codename" in
    # packages: lavapipe, then the libraries whose backports versions it needs; release_libs: libraries of the
    # release itself that it needs and a default install lacks. Both become private copies beside it.
    bookworm) name=mesa-25.0 series=25.0. packages="mesa-vulkan-drivers libdrm2 libdrm-amdgpu1" release_libs="" ;;
    trixie) name=mesa-26.1 series=26.1. packages="mesa-vulkan-drivers" release_libs="libdisplay-info2" ;;
    *) echo "drivers: no second lavapipe is known for '${codename:-this system}' (Debian 12 and 13 have one);" \
            "the suite runs on the system's lavapipe alone"
       exit 0 ;;
esac
root="$PWD/.drivers"
dest="$root/$name"
stamp="$dest/.complete"
# The ICD json keeps the package's own name (lvp_icd.x86_64.json in Debian 12's, lvp_icd.json in 13's).
icd="$(find "$dest" -maxdepth 1 -name 'lvp_icd*.json' 2>/dev/null | sort)" || icd=""
icd="${icd%%$'\n'*}"
# Complete, and still where its ICD json says (a moved checkout is unpacked again).
if [ -f "$stamp" ] && [ -n "$icd" ] && [ -f "$(awk -F'"' '/library_path/ { print $4 }' "$icd")" ]; then
    exit 0
fi

read -r uri keyring < <(debian_source "$codename") || true
[ -n "$uri" ] || { echo "drivers: no Debian source entry for $codename in /etc/apt"; exit 1; }
[ "$keyring" != "-" ] || keyring=/usr/share/keyrings/debian-archive-keyring.gpg

echo "drivers: fetching $name lavapipe from $codename-backports into .drivers/ (the system driver stays)"
apt_dir="$root/apt"
mkdir -p "$apt_dir/lists/partial" "$apt_dir/cache/archives/partial" "$apt_dir/parts" "$apt_dir/debs"
{
    echo "deb [signed-by=$keyring] $uri $codename-backports main"
    [ -z "$release_libs" ] || echo "deb [signed-by=$keyring] $uri $codename main"
} > "$apt_dir/sources.list"
apt_opts=(-q -o "Dir::Etc::SourceList=$apt_dir/sources.list" -o "Dir::Etc::SourceParts=$apt_dir/parts"
          -o "Dir::State::Lists=$apt_dir/lists" -o "Dir::Cache=$apt_dir/cache"
          -o "APT::Sandbox::User=root")
apt-get "${apt_opts[@]}" update > "$apt_dir/update.log" 2>&1 || { cat "$apt_dir/update.log"; exit 1; }

# Every dependency beyond $packages must be satisfied by the release's own libraries (checked below with ldd).
rm -f "$apt_dir/debs/"*.deb
for p in $packages; do
    (cd "$apt_dir/debs" && apt-get "${apt_opts[@]}" download "$p/$codename-backports") \
        > "$apt_dir/download.log" 2>&1 || { cat "$apt_dir/download.log"; exit 1; }
done
for p in $release_libs; do
    # Already installed on this machine: the system's copy serves.
    case "$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null)" in *"install ok installed"*) continue ;; esac
    (cd "$apt_dir/debs" && apt-get "${apt_opts[@]}" download "$p/$codename") \
        > "$apt_dir/download.log" 2>&1 || { cat "$apt_dir/download.log"; exit 1; }
done
version="$(dpkg-deb -f "$apt_dir/debs/"mesa-vulkan-drivers_*.deb Version)"
case "$version" in
    "$series"*) ;;
    *) echo "drivers: $codename-backports has mesa-vulkan-drivers $version, not $series*"; exit 1 ;;
esac

# Unpack into a fresh temporary folder, renamed into place only when complete.
tmp="$root/.$name.tmp"
rm -rf "$tmp"
mkdir -p "$tmp"
for deb in "$apt_dir/debs/"*.deb; do dpkg -x "$deb" "$tmp/root"; done
lib="$(find "$tmp/root" -name libvulkan_lvp.so -print -quit)"
[ -n "$lib" ] || { echo "drivers: libvulkan_lvp.so not found in the packages"; exit 1; }
libdir="$(dirname "$lib")"
final_libdir="$dest/${libdir#"$tmp/"}"
# Private libraries (Debian 12: libdrm 2.4.123, which 25.0 is built against; Debian 13: libdisplay-info)
# must win over the system's (or stand in for a missing one):
# a RUNPATH of $ORIGIN on the private copy of libvulkan_lvp.so makes the dynamic linker look beside it
# first, so any program that loads this ICD gets them, without LD_LIBRARY_PATH.
if [ "$(ls "$apt_dir/debs/"*.deb | wc -l)" -gt 1 ]; then
    if ! command -v patchelf > /dev/null; then
        echo "drivers: installing the Debian package patchelf"
        sudo=""
        [ "$(id -u)" = 0 ] || sudo="sudo"
        DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends patchelf > /dev/null 2>&1 ||
            { $sudo apt-get update -q > /dev/null && DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends patchelf; }
    fi
    patchelf --set-rpath '$ORIGIN' "$lib"
fi
# ldd's output is taken whole before it is searched: under pipefail, a reader that stops at its first match
# (grep -q) can end the pipe while ldd still writes, and ldd's SIGPIPE then fails the check on a loaded machine.
linked="$(ldd "$lib")"
missing="$(awk '/not found/ { print $1 }' <<< "$linked")"
[ -z "$missing" ] || { echo "drivers: $lib needs libraries that are not installed: $missing"; exit 1; }
case "$packages" in
    *libdrm2*) case "$linked" in
        *"libdrm.so.2 => $libdir/"*) ;;
        *) echo "drivers: $lib does not pick up the private libdrm:"; echo "$linked"; exit 1 ;;
    esac ;;
esac
package_icd="$(find "$tmp/root" -name 'lvp_icd*.json' | sort)"
package_icd="${package_icd%%$'\n'*}"
[ -n "$package_icd" ] || { echo "drivers: no lvp_icd*.json in the package"; exit 1; }
api="$(awk -F'"' '/api_version/ { print $4 }' "$package_icd")"
[ -n "$api" ] || { echo "drivers: no api_version in the package's ICD json"; exit 1; }
icd="$dest/$(basename "$package_icd")"
cat > "$tmp/$(basename "$package_icd")" <<EOF
{
    "ICD": {
        "api_version": "$api",
        "library_path": "$final_libdir/libvulkan_lvp.so"
    },
    "file_format_version": "1.0.0"
}
EOF
echo "$version" > "$tmp/VERSION"
touch "$tmp/.complete"
rm -rf "$dest"
mv "$tmp" "$dest"
echo "drivers: $name ready: mesa-vulkan-drivers $version, ICD $icd"
