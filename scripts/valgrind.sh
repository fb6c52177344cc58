#!/usr/bin/env bash
# Runs one integration test binary (the test profile's build, with debug info) under valgrind's
# memcheck, on lavapipe under the validation layer, to catch what a crash that comes at random
# hides: reads and writes of freed or unallocated memory, in illum, the loader, the layer or Mesa.
#
#   bash scripts/valgrind.sh [TEST] [FILTER...]     # default: bench (tests/bench.rs), every test
#
# FILTER and any further arguments go to the test binary (e.g. a test name, --test-threads=1).
# --smc-check=all-non-file lets valgrind see the code llvmpipe compiles at run time; --fair-sched
# interleaves threads more like the kernel does; scripts/valgrind.supp suppresses the dynamic
# linker's known false positive. Leaks are not reported (the drivers keep caches
# for the process's life); invalid accesses are, each with its stack, and any of them makes the
# exit status 99. Slow: expect 20 to 100 times the normal run time. The log is target/valgrind/TEST.log.
set -euo pipefail
cd "$(dirname "$0")/.."

test=${1:-bench}
[ $# -eq 0 ] || shift
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/illum-runtime-$(id -u)}"
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
# What cargo's [env] would set for a test it runs (.cargo/config.toml).
export ILLUM_PIPELINE_CACHE="${ILLUM_PIPELINE_CACHE:-$PWD/target/pipeline-cache/pipelines.bin}"

bin=$(cargo test --all-features --test "$test" --no-run 2>&1 |
  sed -n "s/^ *Executable .*(\(.*\))$/\1/p" | tail -n 1)
[ -n "$bin" ] && [ -x "$bin" ] || { echo "valgrind: no test binary for $test" >&2; exit 2; }
mkdir -p target/valgrind
log="target/valgrind/$test.log"
echo "valgrind: $bin $* (log: $log)" >&2
status=0
valgrind --tool=memcheck --error-exitcode=99 --leak-check=no --track-origins=no \
  --smc-check=all-non-file --fair-sched=yes --num-callers=40 --trace-children=no \
  --suppressions=scripts/valgrind.supp \
  --log-file="$log" "$bin" "$@" || status=$?
grep -E '^==[0-9]+== (ERROR SUMMARY|Invalid|Use of uninit|Conditional jump|Process terminating)' \
  "$log" | sort | uniq -c | sort -rn | head -n 20 >&2 || true
exit "$status"
