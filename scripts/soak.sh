#!/usr/bin/env bash
# Soak: loops the GPU test binaries under CPU load, to shake out crashes that come at random (a
# SIGSEGV in tests/bench.rs was seen once in three runs of the suite, issue 13).
#
#   bash scripts/soak.sh [--minutes M] [--load L] [--parallel P] [TEST...]
#
# TEST: integration test names (tests/NAME.rs); default: every test that touches the GPU, except
# the slow or special ones (slurm, view, dependent_crate). Until M minutes (default 30) have passed,
# it runs the chosen tests in a random order, P at a time (default 2: two binaries with their own
# contexts at once), each with a random --test-threads of 1, 2, 4 or 8, while L busy loops
# (default: one per core) compete for the CPUs. Every run goes through scripts/test-runner.sh, so a
# crash leaves a backtrace in its log. The logs of failed runs are kept in target/soak/; the summary
# lists them. Exit status: 0 when every run passed, 1 otherwise.
set -euo pipefail
cd "$(dirname "$0")/.."

minutes=30
load=$(nproc)
parallel=2
tests=()
while [ $# -gt 0 ]; do
  case "$1" in
    --minutes) minutes=$2; shift 2 ;;
    --load) load=$2; shift 2 ;;
    --parallel) parallel=$2; shift 2 ;;
    -h | --help) sed -n '2,16p' "$0"; exit 0 ;;
    -*) echo "soak: unknown option $1" >&2; exit 2 ;;
    *) tests+=("$1"); shift ;;
  esac
done
if [ ${#tests[@]} -eq 0 ]; then
  while IFS= read -r file; do
    name=$(basename "$file" .rs)
    case "$name" in slurm | view | dependent_crate) continue ;; esac
    tests+=("$name")
  done < <(grep -l -E 'Context::new|render_validated|validated\(\)|CARGO_BIN_EXE_illum|BareHost' tests/*.rs)
fi

export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/illum-runtime-$(id -u)}"
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
host=$(rustc -vV | sed -n 's/^host: //p')
runner_var="CARGO_TARGET_$(printf '%s' "$host" | tr 'a-z-' 'A-Z_')_RUNNER"
export "$runner_var=${!runner_var:-$PWD/scripts/test-runner.sh}"

echo "soak: building ${tests[*]}" >&2
build_args=()
for t in "${tests[@]}"; do build_args+=(--test "$t"); done
cargo test --all-features --no-run "${build_args[@]}" >&2

logs=target/soak
mkdir -p "$logs"
hogs=()
stop_hogs() {
  for pid in "${hogs[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${hogs[@]}"; do wait "$pid" 2>/dev/null || true; done
}
trap stop_hogs EXIT
for _ in $(seq 1 "$load"); do
  bash -c 'while :; do :; done' &
  hogs+=($!)
done
echo "soak: ${#tests[@]} tests for $minutes min, $parallel at a time, $load busy loops" >&2

deadline=$(($(date +%s) + minutes * 60))
runs=0
failed=()
signals=0
declare -A running=()   # pid -> log
# Waits for one of the running tests and records how it ended.
reap_one() {
  local pid="" status=0 log
  wait -n -p pid "${!running[@]}" || status=$?
  [ -n "$pid" ] || return 0
  log=${running[$pid]}
  unset "running[$pid]"
  runs=$((runs + 1))
  if [ "$status" -eq 0 ]; then
    rm -f "$log"
  else
    failed+=("$log (status $status)")
    if grep -q 'test-runner: .* died of SIG' "$log"; then signals=$((signals + 1)); fi
    echo "soak: FAILED: $log (status $status)" >&2
  fi
}
iteration=0
while [ "$(date +%s)" -lt "$deadline" ]; do
  for t in $(printf '%s\n' "${tests[@]}" | shuf); do
    [ "$(date +%s)" -lt "$deadline" ] || break
    while [ ${#running[@]} -ge "$parallel" ]; do reap_one; done
    iteration=$((iteration + 1))
    threads=$(shuf -n 1 -e 1 2 4 8)
    log="$logs/$(printf '%05d' "$iteration")-$t-t$threads.log"
    cargo test -q --all-features --test "$t" -- --test-threads="$threads" >"$log" 2>&1 &
    running[$!]=$log
  done
done
while [ ${#running[@]} -gt 0 ]; do reap_one; done

echo "soak: $runs runs, ${#failed[@]} failed, $signals died of a signal" >&2
for f in "${failed[@]}"; do echo "soak:   $f" >&2; done
[ ${#failed[@]} -eq 0 ]
