#!/usr/bin/env bash
# What the lean core and each cargo feature cost to build (docs/features.md). ROUNDS rounds, each:
#   - a clean release build of the library with `--no-default-features` at BASE (default 787da10,
#     before the lean core) and at HEAD, alternated, each with a fresh target dir;
#   - for each feature, HEAD's lean target dir copied and built again with that feature alone:
#     the time a clean build of the lean core plus the feature takes over the lean core's
#     (`cli` and `report` build their binaries, the others the library).
# Also prints, once, the crates each build pulls in (`cargo tree -e normal`, unique names and
# versions, illum and its link crate left out). The machine is whatever runs it: the load
# average is printed with every figure; compare medians of alternated rounds, not single runs.
# Usage: bash scripts/bench-feature-build-time.sh [BASE] [ROUNDS] [FEATURES...]
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
base="${1:-787da10}"
rounds="${2:-1}"
shift $(( $# > 2 ? 2 : $# ))
features=("$@")
[ ${#features[@]} -gt 0 ] || features=(scene-files obj gltf images meshopt batch compare viewer testing cli report)
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/base" "$work/head"
git -C "$repo" archive "$base" | tar -x -C "$work/base"
git -C "$repo" archive HEAD | tar -x -C "$work/head"
# Fetch once, so no build waits on the registry.
(cd "$work/base" && cargo fetch -q) && (cd "$work/head" && cargo fetch -q)
export CARGO_INCREMENTAL=0

crates() { # DIR ARGS...: the normal-dependency crates, illum's own two left out
  local dir="$1"; shift
  (cd "$dir" && cargo tree -q -e normal --prefix none "$@") | sed 's/ (\*)//; s/ (proc-macro)//; s/ (\/.*//' \
    | sort -u | grep -v '^illum ' | grep -v '^illum-glslang-link '
}
echo "crates, lean core at $base: $(crates "$work/base" --no-default-features | wc -l)"
echo "crates, lean core at HEAD: $(crates "$work/head" --no-default-features | wc -l): $(crates "$work/head" --no-default-features | tr '\n' ' ')"
for f in "${features[@]}"; do
  lean="$work/lean.txt"; crates "$work/head" --no-default-features >"$lean"
  echo "crates, lean core + $f: $(crates "$work/head" --no-default-features --features "$f" | wc -l), adds: $(crates "$work/head" --no-default-features --features "$f" | comm -13 "$lean" - | tr '\n' ' ')"
done

timed() { # LABEL DIR TARGET ARGS...: a build, timed
  local label="$1" dir="$2" target="$3"; shift 3
  local start end
  start=$(date +%s.%N)
  (cd "$dir" && CARGO_TARGET_DIR="$target" cargo build --release -q "$@")
  end=$(date +%s.%N)
  awk -v r="$round" -v b="$label" -v s="$start" -v e="$end" -v l="$(cut -d' ' -f1-3 /proc/loadavg)" \
    'BEGIN { printf "round %s %-22s %6.1f s  (load %s)\n", r, b, e - s, l }'
}
for round in $(seq "$rounds"); do
  rm -rf "$work/target-base" "$work/target-lean"
  timed "base lean" "$work/base" "$work/target-base" --no-default-features --lib
  rm -rf "$work/target-base"
  timed "head lean" "$work/head" "$work/target-lean" --no-default-features --lib
  for f in "${features[@]}"; do
    rm -rf "$work/target-f"
    cp -a "$work/target-lean" "$work/target-f"
    case "$f" in
      cli | report) timed "head lean + $f" "$work/head" "$work/target-f" --no-default-features --features "$f" ;;
      *) timed "head lean + $f" "$work/head" "$work/target-f" --no-default-features --features "$f" --lib ;;
    esac
  done
  rm -rf "$work/target-f" "$work/target-lean"
done
