#!/usr/bin/env bash
# What the range window and the smooth cone cost per pixel: one 800x600 plane lit by 16 spot lights
# (unculled: culling.enabled = false, so every fragment evaluates every light) in three variants —
# hard cones, smooth cones (inner_cutoff), smooth cones with a range — timed with `illum bench`
# (variant "as given", the specialised pipeline) in alternating rounds; prints the median of the
# per-round medians and the ratio to the hard-cone scene. With BASE=path/to/other/illum, that binary
# renders the hard-cone scene too (a build without these terms: the ratio shows a regression, if any).
#
#     bash scripts/bench-light-terms.sh [ROUNDS] [FRAMES]
set -euo pipefail
cd "$(dirname "$0")/.."
rounds="${1:-5}"
frames="${2:-40}"
illum="${ILLUM:-target/release/illum}"
[ -x "$illum" ] || cargo build --release --bin illum >&2
export ILLUM_PIPELINE_CACHE=off
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT

scene() { # $1: extra keys per light
  printf '[image]\nwidth = 800\nheight = 600\nformat = "rgba8"\n[culling]\nenabled = false\n'
  printf '[camera]\neye = [0, 9, 0.001]\ntarget = [0, 0, 0]\nup = [0, 0, -1]\nfov_y = 60\n'
  printf '[materials.m]\ndiffuse = [0.6, 0.6, 0.6]\nspecular = [0.3, 0.3, 0.3]\nshininess = 20\n'
  printf '[[objects]]\nmesh = "plane"\nmaterial = "m"\nscale = 20\n'
  for i in $(seq 0 15); do
    x=$(( (i % 4) * 3 - 5 )); z=$(( (i / 4) * 3 - 5 ))
    printf '[[lights]]\ntype = "spot"\nposition = [%s, 2, %s]\ndirection = [0, -1, 0]\n' "$x" "$z"
    printf 'cutoff = 50\nattenuation = [1, 0, 0.3]\ncolor = [0.2, 0.2, 0.2]\n%b' "$1"
  done
}
scene "" > "$dir/hard.toml"
scene 'inner_cutoff = 25\n' > "$dir/smooth.toml"
scene 'inner_cutoff = 25\nrange = 6\n' > "$dir/smooth-range.toml"

runs=("$illum:hard" "$illum:smooth" "$illum:smooth-range")
[ -n "${BASE:-}" ] && runs+=("$BASE:hard")
declare -A times
for round in $(seq 1 "$rounds"); do
  for run in "${runs[@]}"; do
    bin="${run%%:*}"; name="${run##*:}"
    ms=$("$bin" bench "$dir/$name.toml" --frames "$frames" --warmup 5 --variant as-given --json \
      | python3 -c 'import json,sys; print(json.load(sys.stdin)["variants"][0]["median_ms"])')
    times["$run"]+="$ms "
  done
done
median() { tr ' ' '\n' | grep -v '^$' | sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
base=$(echo "${times[$illum:hard]}" | median)
echo "device: $("$illum" info | sed -n 's/^chosen: //p'); $rounds alternating rounds of $frames frames"
for run in "${runs[@]}"; do
  m=$(echo "${times[$run]}" | median)
  printf '%-40s median %8.2f ms  x%.3f\n' "$run" "$m" "$(python3 -c "print($m / $base)")"
done
