#!/usr/bin/env bash
# Writes the README's glTF model (examples/models/showcase.gltf, from tests/common/gltf_fixtures.rs:
# a ground, a gold sphere and a red box lit only by the file's own KHR_lights_punctual lights, seen
# by its own camera) and renders docs/images/gltf-showcase.png from it with illum.
set -euo pipefail
cd "$(dirname "$0")/.."
ILLUM_BLESS=1 cargo test --all-features --test gltf_validator the_readme_model_is_what_the_fixture_writes
cargo run -- render examples/models/showcase.gltf -o docs/images/gltf-showcase.png \
  --size 640x400 --samples 4 --validate
