#!/usr/bin/env bash
# Sets up the machine if needed, builds illum (release) and runs it with the given arguments.
# Example: bash scripts/illum.sh render examples/showcase.toml -o showcase.png
#          bash scripts/illum.sh view examples/showcase.toml   (builds with the "viewer" feature)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# The Vulkan loader and Mesa warn without a runtime dir (headless machines, CI).
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/illum-runtime-$(id -u)}"
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
features=()
[ "${1:-}" = view ] && features=(--features viewer)
cargo build --release --quiet "${features[@]}"
exec ./target/release/illum "$@"
