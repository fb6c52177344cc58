#!/usr/bin/env bash
# Two illum builds side by side on one scene: `illum bench --timing-only` (variant "as given, 8-bit
# target", as `illum render` draws rgba8), rounds alternating which binary goes first.
#
#   bash scripts/ab-bench.sh BASELINE_BINARY NEW_BINARY SCENE [FRAMES] [ROUNDS]   # 300 frames, 9 rounds
#
# Per round it prints both binaries' median and minimum frame time and their ratios new / baseline;
# then the median of each ratio over the rounds. On a shared machine other processes only ever add
# time to a frame, so the minimum over a few hundred frames is the steadier figure of what a frame
# costs; the median says what a user on that machine waits. Run it under `nice -n -20` (as root) to
# keep other builds' compilers off the measured process.
set -euo pipefail
[ $# -ge 3 ] || { sed -n 2,11p "$0" >&2; exit 2; }
base="$1" new="$2" scene="$3" frames="${4:-300}" rounds="${5:-9}"
for b in "$base" "$new"; do [ -x "$b" ] || { echo "ab-bench: $b is not an executable" >&2; exit 2; }; done
[ -f "$scene" ] || { echo "ab-bench: $scene not found" >&2; exit 2; }

times() { # $1: binary; prints "median_ms min_ms"
  "$1" bench "$scene" --variant as-given-8-bit-target --frames "$frames" --warmup 20 --json \
    --timing-only --frames-in-flight 2 \
    | python3 -c 'import json, sys; v = json.load(sys.stdin)["variants"][0]; print("%.4f %.4f" % (v["median_ms"], v["min_ms"]))'
}
echo "ab-bench: $scene, $frames frames, $rounds rounds; load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "round | base median  base min | new median   new min | median ratio  min ratio"
results=()
for r in $(seq "$rounds"); do
  if [ $((r % 2)) = 1 ]; then b="$(times "$base")"; n="$(times "$new")"; else n="$(times "$new")"; b="$(times "$base")"; fi
  read -r bm bmin <<<"$b"
  read -r nm nmin <<<"$n"
  line="$(python3 -c "print('%.3f %.3f' % ($nm / $bm, $nmin / $bmin))")"
  results+=("$line")
  printf '%5s | %11s %9s | %10s %9s | %12s %10s\n' "$r" "$bm" "$bmin" "$nm" "$nmin" $line
done
printf '%s\n' "${results[@]}" | python3 -c '
import statistics, sys
rows = [tuple(map(float, l.split())) for l in sys.stdin if l.strip()]
print("median over rounds (new / baseline): median frame %.3f, minimum frame %.3f" % (
    statistics.median(r[0] for r in rows), statistics.median(r[1] for r in rows)))'
echo "ab-bench: load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
