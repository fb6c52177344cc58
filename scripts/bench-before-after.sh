#!/usr/bin/env bash
# `cargo bench` before and after a change, side by side in one run: builds the bench executables of
# BASE (a commit, default HEAD~1) and of the working tree, then runs each named bench of both in
# alternation, ROUNDS times, printing every output under a header that says which tree and round.
#
#   bash scripts/bench-before-after.sh [BASE] [ROUNDS] [BENCH...]   # default: HEAD~1 2 culling scaling
#
# BASE is checked out into a temporary git worktree and built into its own target directory,
# target/before-after-base (cargo gives a path package the same unit hashes wherever it lies, so two
# trees in one target directory overwrite each other's build outputs). Compare the rounds of the same
# bench: on a shared machine only figures taken in the same run mean anything. The worktree is
# removed at the end.
set -euo pipefail
shopt -s inherit_errexit
cd "$(dirname "$0")/.."

base="${1:-HEAD~1}"
rounds="${2:-2}"
shift $(( $# > 2 ? 2 : $# ))
benches=("$@")
[ ${#benches[@]} -gt 0 ] || benches=(culling scaling)
case "$rounds" in ''|*[!0-9]*|0) echo "bench-before-after: ROUNDS must be a positive integer, got '$rounds'" >&2; exit 2;; esac
git rev-parse --verify --quiet "$base^{commit}" >/dev/null \
  || { echo "bench-before-after: '$base' is not a commit" >&2; exit 2; }

target="${CARGO_TARGET_DIR:-$PWD/target}"
tree="$(mktemp -d)"
cleanup() { git worktree remove --force "$tree" >/dev/null 2>&1 || rm -rf "$tree"; }
trap cleanup EXIT
git worktree add --detach --quiet "$tree" "$base"

# The executables `cargo bench --no-run` builds in DIR into TARGET, one per named bench, in order.
executables() {
  local dir="$1" into="$2" args=() name
  for name in "${benches[@]}"; do args+=(--bench "$name"); done
  (cd "$dir" && CARGO_TARGET_DIR="$into" cargo bench --no-run --message-format=json "${args[@]}") \
    | python3 -c '
import json, sys
wanted = sys.argv[1:]
found = {}
for line in sys.stdin:
    try:
        m = json.loads(line)
    except ValueError:
        continue
    if m.get("reason") == "compiler-artifact" and m.get("executable") and "bench" in m["target"]["kind"]:
        found[m["target"]["name"]] = m["executable"]
missing = [w for w in wanted if w not in found]
if missing:
    sys.exit("bench-before-after: no executable for " + ", ".join(missing))
print("\n".join(found[w] for w in wanted))
' "${benches[@]}"
}

echo "bench-before-after: building $base ($(git rev-parse --short "$base")) and the working tree" >&2
mapfile -t before < <(executables "$tree" "$target/before-after-base")
mapfile -t after < <(executables "$PWD" "$target")
[ ${#before[@]} -eq ${#benches[@]} ] && [ ${#after[@]} -eq ${#benches[@]} ] \
  || { echo "bench-before-after: a build failed" >&2; exit 1; }
echo "bench-before-after: load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
for round in $(seq 1 "$rounds"); do
  for i in "${!benches[@]}"; do
    echo "### ${benches[$i]}, round $round, before ($base)"
    (cd "$tree" && "${before[$i]}" --bench)
    echo "### ${benches[$i]}, round $round, after (working tree)"
    "${after[$i]}" --bench
  done
done
echo "bench-before-after: load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
