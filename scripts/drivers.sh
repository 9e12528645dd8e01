#!/usr/bin/env bash
# Project-local second lavapipe: Mesa 25.0.x from Debian 12's backports suite, unpacked into
# .drivers/mesa-25.0/ (git-ignored) with its own ICD json. The system's driver is never touched:
# apt runs with a private source list, private package lists and a private cache under .drivers/apt/,
# so neither /etc/apt nor the installed packages change. The suite's URI and keyring are read from the
# system's own Debian source entry (no host is written here). Idempotent: once the stamp is there
# (a complete unpack and ICD json), this costs a few file tests and no apt-get update.
set -euo pipefail
cd "$(dirname "$0")/.."

name=mesa-25.0
series=25.0.
root="$PWD/.drivers"
dest="$root/$name"
icd="$dest/lvp_icd.x86_64.json"
stamp="$dest/.complete"
# Complete, and still where its ICD json says (a moved checkout is unpacked again).
if [ -f "$stamp" ] && [ -f "$icd" ] && [ -f "$(awk -F'"' '/library_path/ { print $4 }' "$icd")" ]; then
    exit 0
fi

codename="$(. /etc/os-release && echo "${VERSION_CODENAME:-}")"
[ -n "$codename" ] || { echo "drivers: no VERSION_CODENAME in /etc/os-release"; exit 1; }

# The URI and keyring of the system's entry for the release's main suite ("bookworm"):
# deb822 files first (Debian 12's default), then the one-line sources.list format.
uri="" keyring=""
for f in /etc/apt/sources.list.d/*.sources; do
    [ -f "$f" ] || continue
    read -r uri keyring < <(awk -v want="$codename" '
        function flush() {
            if (!done && uris != "" && types ~ /(^| )deb( |$)/ && (" " suites " ") ~ (" " want " ")) {
                split(uris, u, " "); print u[1], (signed == "" ? "-" : signed); done = 1
            }
            uris = ""; suites = ""; types = ""; signed = ""
        }
        /^[ \t]*$/ { flush(); next }
        /^[ \t]*#/ { next }
        { key = $1; sub(/:$/, "", key); $1 = ""; sub(/^ +/, "")
          if (key == "URIs") uris = $0; else if (key == "Suites") suites = $0
          else if (key == "Types") types = $0; else if (key == "Signed-By") signed = $0 }
        END { flush() }' "$f") || true
    [ -n "$uri" ] && break
done
if [ -z "$uri" ] && [ -f /etc/apt/sources.list ]; then
    # "deb [options] URI SUITE COMPONENTS...": the URI is the field before the suite.
    uri="$(awk -v want="$codename" '$1 == "deb" { for (i = 2; i < NF; i++) if ($(i + 1) == want) { print $i; exit } }' \
        /etc/apt/sources.list)"
    keyring="-"
fi
[ -n "$uri" ] || { echo "drivers: no Debian source entry for $codename in /etc/apt"; exit 1; }
[ "$keyring" != "-" ] || keyring=/usr/share/keyrings/debian-archive-keyring.gpg

echo "drivers: fetching $name lavapipe from $codename-backports into .drivers/ (the system driver stays)"
apt_dir="$root/apt"
mkdir -p "$apt_dir/lists/partial" "$apt_dir/cache/archives/partial" "$apt_dir/parts" "$apt_dir/debs"
cat > "$apt_dir/sources.list" <<EOF
deb [signed-by=$keyring] $uri $codename-backports main
EOF
apt_opts=(-q -o "Dir::Etc::SourceList=$apt_dir/sources.list" -o "Dir::Etc::SourceParts=$apt_dir/parts"
          -o "Dir::State::Lists=$apt_dir/lists" -o "Dir::Cache=$apt_dir/cache"
          -o "APT::Sandbox::User=root")
apt-get "${apt_opts[@]}" update > "$apt_dir/update.log" 2>&1 || { cat "$apt_dir/update.log"; exit 1; }

# lavapipe itself and the two libraries whose backports versions it needs (libdrm 2.4.123);
# every other dependency is satisfied by bookworm's own libraries (checked below with ldd).
packages="mesa-vulkan-drivers libdrm2 libdrm-amdgpu1"
rm -f "$apt_dir/debs/"*.deb
for p in $packages; do
    (cd "$apt_dir/debs" && apt-get "${apt_opts[@]}" download "$p/$codename-backports") \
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
lib="$(find "$tmp/root" -name libvulkan_lvp.so | head -n 1)"
[ -n "$lib" ] || { echo "drivers: libvulkan_lvp.so not found in the packages"; exit 1; }
libdir="$(dirname "$lib")"
final_libdir="$dest/${libdir#"$tmp/"}"
# The private libdrm (2.4.123, which 25.0 is built against) must win over the system's 2.4.114:
# a RUNPATH of $ORIGIN on the private copy of libvulkan_lvp.so makes the dynamic linker look beside it
# first, so any program that loads this ICD gets it, without LD_LIBRARY_PATH.
if ! command -v patchelf > /dev/null; then
    echo "drivers: installing the Debian package patchelf"
    sudo=""
    [ "$(id -u)" = 0 ] || sudo="sudo"
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends patchelf > /dev/null 2>&1 ||
        { $sudo apt-get update -q > /dev/null && DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends patchelf; }
fi
patchelf --set-rpath '$ORIGIN' "$lib"
missing="$(ldd "$lib" | awk '/not found/ { print $1 }')"
[ -z "$missing" ] || { echo "drivers: $lib needs libraries that are not installed: $missing"; exit 1; }
ldd "$lib" | grep -q "libdrm.so.2 => $libdir/" || { echo "drivers: $lib does not pick up the private libdrm"; exit 1; }
api="$(awk -F'"' '/api_version/ { print $4 }' "$(find "$tmp/root" -name 'lvp_icd*.json' | head -n 1)")"
[ -n "$api" ] || { echo "drivers: no api_version in the package's ICD json"; exit 1; }
cat > "$tmp/lvp_icd.x86_64.json" <<EOF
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
