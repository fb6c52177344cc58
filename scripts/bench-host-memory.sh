#!/usr/bin/env bash
# Peak host memory and wall time of `illum render` for one lit sphere at SIZE x SIZE (issue 13 item 9;
# docs/performance.md, "Host memory"). For each binary given (default target/release/illum), renders
# the scene RUNS times, reads each run's peak resident set from GNU time (-f %M), and prints the
# medians: peak RSS, peak RSS over the output's pixel bytes (4 per pixel for PNG, 16 for EXR), wall
# time. Several binaries are measured in turn, run by run, so a baseline and a change see the same
# load.
#
# Usage: scripts/bench-host-memory.sh [--size N] [--runs K] [--format png|exr] [BINARY...]
# Defaults: --size 16384 --runs 3 --format png. Needs /usr/bin/time (Debian package `time`).
set -euo pipefail
size=16384 runs=3 format=png
binaries=()
while (($#)); do
    case "$1" in
        --size) size=$2; shift 2 ;;
        --runs) runs=$2; shift 2 ;;
        --format) format=$2; shift 2 ;;
        -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
        *) binaries+=("$1"); shift ;;
    esac
done
cd "$(dirname "$0")/.."
((${#binaries[@]})) || binaries=(target/release/illum)
case "$format" in
    png) bytes_per_pixel=4 ;;
    exr) bytes_per_pixel=16 ;;
    *) echo "--format: png or exr, not $format" >&2; exit 2 ;;
esac
for binary in "${binaries[@]}"; do
    [[ -x $binary ]] || { echo "$binary: not an executable (cargo build --release)" >&2; exit 2; }
done
work=$(mktemp -d "${TMPDIR:-/tmp}/illum-host-memory.XXXXXX")
trap 'rm -rf "$work"' EXIT
cat >"$work/sphere.toml" <<TOML
[image]
width = $size
height = $size

[camera]
eye = [0, 0, 3]
target = [0, 0, 0]

[[objects]]
mesh = "sphere"

[[lights]]
type = "point"
position = [2, 2, 2]
TOML

median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
pixel_bytes=$((size * size * bytes_per_pixel))
for ((run = 1; run <= runs; run++)); do
    for i in "${!binaries[@]}"; do
        /usr/bin/time -f '%M %e' -o "$work/time" "${binaries[$i]}" render "$work/sphere.toml" \
            -o "$work/out.$format" >/dev/null 2>"$work/stderr" || { cat "$work/stderr" >&2; exit 1; }
        cat "$work/time" >>"$work/runs.$i"
        rm -f "$work/out.$format"
    done
done
echo "one sphere, ${size}x${size} $format ($pixel_bytes pixel bytes), $runs runs each, on $(nproc) cores; load: $(cut -d' ' -f1-3 /proc/loadavg)"
printf '| binary | median peak RSS (MiB) | peak RSS / pixel bytes | median wall (s) |\n|---|---|---|---|\n'
for i in "${!binaries[@]}"; do
    rss_kib=$(cut -d' ' -f1 "$work/runs.$i" | median)
    wall=$(cut -d' ' -f2 "$work/runs.$i" | median)
    awk -v b="${binaries[$i]}" -v k="$rss_kib" -v p="$pixel_bytes" -v w="$wall" \
        'BEGIN { printf "| %s | %.0f | %.2f | %.1f |\n", b, k / 1024, k * 1024 / p, w }'
done
