#!/usr/bin/env bash
# Renders every bundled example into docs/images/ (the pictures in the README), under validation.
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p docs/images
for scene in examples/*.toml examples/*.json; do
  stem=$(basename "${scene%.*}")
  if grep -q rgba32f "$scene"; then ext=exr; else ext=png; fi
  bash scripts/illum.sh render "$scene" -o "docs/images/$stem.$ext" --validate
  echo "rendered docs/images/$stem.$ext"
done
