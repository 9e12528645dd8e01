#!/usr/bin/env bash
# The main job: set up, then render every scene in scenes/ into out/ (PNG), with the validation layer on.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
mkdir -p out
status=0
for scene in scenes/*.toml; do
    name="$(basename "$scene" .toml)"
    start=$EPOCHREALTIME
    if .venv/bin/renderer render "$scene" -o "out/$name.png" --validation; then
        awk -v n="$name" -v a="$start" -v b="$EPOCHREALTIME" 'BEGIN { printf "%-24s out/%s.png  %.2f s\n", n, n, b - a }'
    else
        status=1
    fi
done
exit $status
