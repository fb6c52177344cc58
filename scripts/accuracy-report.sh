#!/usr/bin/env bash
# Regenerates the measured sections of docs/accuracy.md (speed-against-error tables for every bundled
# example, the plot, the heat maps) on this machine.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/illum-runtime-$(id -u)}"
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
cargo run --release --quiet --features report --bin illum-report -- --docs docs "$@" examples/*.toml examples/*.json docs/scenes/*.toml
