#!/usr/bin/env bash
# Sets up the machine if needed and runs the whole test suite on lavapipe under the validation layer.
# Every test binary runs through scripts/test-runner.sh, which prints a backtrace of every thread
# when a test binary (or a process it started) dies of a crash signal. A runner already set in the
# environment wins.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/illum-runtime-$(id -u)}"
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
host=$(rustc -vV | sed -n 's/^host: //p')
runner_var="CARGO_TARGET_$(printf '%s' "$host" | tr 'a-z-' 'A-Z_')_RUNNER"
export "$runner_var=${!runner_var:-$PWD/scripts/test-runner.sh}"
cargo test --all-targets --all-features "$@"
