#!/usr/bin/env bash
# What the lean core and each cargo feature cost to build (docs/features.md), as a dependency builds
# them: the library only (`--lib`), release profile, a fresh target dir each time.
#
# ROUNDS rounds, alternated (odd rounds in the order below, even rounds reversed, so a drift in the
# machine's load falls on every build alike):
#   - `base lean`: `--no-default-features` at BASE (default: main), what `default-features = false`
#     built before the lean core;
#   - `head lean`: `--no-default-features` at HEAD, the lean core;
#   - `head default`: the default features at HEAD (the whole of illum, today's default).
# Then, once, for each FEATURE: HEAD's lean target dir copied and built again with that feature
# alone, the time a clean build of the lean core plus the feature takes over the lean core's
# dependencies; beside them the control, illum alone built again, which every such figure includes.
# ROUNDS 0 runs only this part.
#
# Also prints, once, the crates each build pulls in (`cargo tree -e normal`, unique names and
# versions, illum and its link crate left out) and what each feature adds to the lean core's.
# The machine is whatever runs it: the load average is printed with every figure; compare medians
# of alternated rounds, not single runs. Uses a temporary folder under TMPDIR (about 3 GB at its
# largest) and removes it.
# Usage: bash scripts/bench-feature-build-time.sh [BASE] [ROUNDS] [FEATURES...]
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
base="${1:-main}"
rounds="${2:-1}"
shift $(( $# > 2 ? 2 : $# ))
features=("$@")
[ ${#features[@]} -gt 0 ] || features=(scene-files obj gltf images meshopt batch compare viewer testing cli)
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/base" "$work/head"
git -C "$repo" archive "$base" | tar -x -C "$work/base"
git -C "$repo" archive HEAD | tar -x -C "$work/head"
echo "base $(git -C "$repo" rev-parse --short "$base"), head $(git -C "$repo" rev-parse --short HEAD)"
echo "machine: $(nproc) CPUs ($(lscpu | sed -n 's/^Model name: *//p' | head -1)), $(free -g | awk '/^Mem:/ { print $2 }') GB; $(rustc -V)"
# Fetch once, so no build waits on the registry.
(cd "$work/base" && cargo fetch -q) && (cd "$work/head" && cargo fetch -q)
export CARGO_INCREMENTAL=0

crates() { # DIR ARGS...: the normal-dependency crates, illum's own two left out
  local dir="$1"; shift
  (cd "$dir" && cargo tree -q -e normal --prefix none "$@") | sed 's/ (\*)//; s/ (proc-macro)//; s/ (\/.*//' \
    | sort -u | grep -v '^illum ' | grep -v '^illum-glslang-link '
}
crates "$work/head" --no-default-features >"$work/lean.txt"
echo "crates, base lean:    $(crates "$work/base" --no-default-features | wc -l)"
echo "crates, base default: $(crates "$work/base" | wc -l)"
echo "crates, head lean:    $(wc -l <"$work/lean.txt"): $(tr '\n' ' ' <"$work/lean.txt")"
echo "crates, head default: $(crates "$work/head" | wc -l)"
echo "removed from the lean core: $(crates "$work/base" --no-default-features | comm -23 - "$work/lean.txt" | tr '\n' ' ')"
for f in "${features[@]}"; do
  echo "crates, lean + $f: $(crates "$work/head" --no-default-features --features "$f" | wc -l), adds: $(crates "$work/head" --no-default-features --features "$f" | comm -13 "$work/lean.txt" - | tr '\n' ' ')"
done

timed() { # LABEL DIR TARGET ARGS...: a build, timed
  local label="$1" dir="$2" target="$3"; shift 3
  local start end before
  before="$(cut -d' ' -f1 /proc/loadavg)"
  start=$(date +%s.%N)
  (cd "$dir" && CARGO_TARGET_DIR="$target" cargo build --release -q --lib "$@")
  end=$(date +%s.%N)
  awk -v r="$round" -v b="$label" -v s="$start" -v e="$end" -v l0="$before" -v l="$(cut -d' ' -f1-3 /proc/loadavg)" \
    'BEGIN { printf "round %s %-24s %6.1f s  (load before %s, after %s)\n", r, b, e - s, l0, l }'
}
build() { # NAME: one of the three clean builds of a round
  rm -rf "$work/target"
  case "$1" in
    base-lean) timed "base lean" "$work/base" "$work/target" --no-default-features ;;
    head-lean) timed "head lean" "$work/head" "$work/target" --no-default-features ;;
    head-default) timed "head default" "$work/head" "$work/target" ;;
  esac
}
for round in $(seq "$rounds"); do
  if (( round % 2 )); then order=(base-lean head-lean head-default); else order=(head-default head-lean base-lean); fi
  for b in "${order[@]}"; do build "$b"; done
done
rm -rf "$work/target"
round=features
if [ "${features[0]}" != none ]; then
  timed "head lean" "$work/head" "$work/target-lean" --no-default-features
  # The control: illum alone built again (build script and shaders too) over the same copy, the
  # part of each figure below that is not the feature's own crates.
  cp -a "$work/target-lean" "$work/target-f"
  (cd "$work/head" && cargo clean -q --release -p illum --target-dir "$work/target-f")
  timed "head lean, illum again" "$work/head" "$work/target-f" --no-default-features
  for f in "${features[@]}"; do
    rm -rf "$work/target-f"
    cp -a "$work/target-lean" "$work/target-f"
    timed "head lean + $f" "$work/head" "$work/target-f" --no-default-features --features "$f"
  done
fi
