#!/usr/bin/env bash
# Clean release build times, side by side: the whole crate at BASE (default b563ee2, before the
# engine work), this tree as an engine builds it (`--no-default-features --lib`) and this tree
# whole. Each build gets a fresh target dir; ROUNDS rounds alternate the three. Run it on a quiet
# machine: the load average is printed with every figure.
# Usage: bash scripts/bench-build-time.sh [BASE] [ROUNDS]
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
base="${1:-b563ee2}"
rounds="${2:-2}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/base" "$work/head"
git -C "$repo" archive "$base" | tar -x -C "$work/base"
git -C "$repo" archive HEAD | tar -x -C "$work/head"
# Fetch once, so no build waits on the registry.
(cd "$work/base" && cargo fetch -q) && (cd "$work/head" && cargo fetch -q)
for round in $(seq "$rounds"); do
  for build in base head-engine head-whole; do
    case "$build" in
      base) dir="$work/base"; args=() ;;
      head-engine) dir="$work/head"; args=(--no-default-features --lib) ;;
      head-whole) dir="$work/head"; args=() ;;
    esac
    rm -rf "$work/target"
    start=$(date +%s.%N)
    (cd "$dir" && CARGO_TARGET_DIR="$work/target" cargo build --release -q "${args[@]}")
    end=$(date +%s.%N)
    awk -v r="$round" -v b="$build" -v s="$start" -v e="$end" -v l="$(cut -d' ' -f1-3 /proc/loadavg)" \
      'BEGIN { printf "round %s %-12s %6.1f s  (load %s)\n", r, b, e - s, l }'
  done
done
