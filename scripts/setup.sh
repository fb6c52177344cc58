#!/usr/bin/env bash
# Installs what illum needs on Debian 12: lavapipe (Mesa's CPU Vulkan driver), the Vulkan loader and
# validation layer, and the static glslang/SPIRV-Tools/shaderc libraries that build.rs links (see
# .cargo/config.toml), Xvfb and the X11 client libraries `illum view` loads at run time (the viewer
# test opens a window on its own Xvfb server), assimp's test models (tests/assimp_models.rs renders
# their OBJ files), node and the Khronos glTF-Validator (npm gltf-validator, installed locally into
# target/tools/gltf-validator for tests/gltf_validator.rs), Slurm and munge (tests/slurm.rs starts a
# one-node cluster of its own), gdb (scripts/test-runner.sh prints a crashed test's backtrace) and
# valgrind (scripts/valgrind.sh), plus any extra Debian packages named as arguments (for the
# benchmark scripts).
# Idempotent; uses sudo when not root. Installing starts no service: where no policy-rc.d forbids it
# already (containers usually have one), one is in place for the install only, so that munge's and
# Slurm's packages do not start system daemons; the tests start their own.
set -euo pipefail

packages=(
  mesa-vulkan-drivers     # lavapipe
  libvulkan1 libvulkan-dev
  vulkan-validationlayers # VK_LAYER_KHRONOS_validation, the test oracle
  vulkan-tools            # vulkaninfo, for diagnosis
  libshaderc-dev glslang-dev spirv-tools glslang-tools
  xvfb xdotool            # tests/view.rs: an X server without a screen, and a mouse for it
  libx11-6 libx11-xcb1 libxcursor1 libxi6 libxkbcommon-x11-0  # dlopened by winit (illum view)
  assimp-testmodels       # tests/assimp_models.rs: real-world OBJ files (/usr/share/assimp/models)
  slurmctld slurmd slurm-client munge  # tests/slurm.rs: docs/batch/slurm-array.sh on a real Slurm
  gdb valgrind            # scripts/test-runner.sh backtraces; scripts/valgrind.sh
  python3                 # .ci/run: scripts/check-architecture.py
  python3-venv            # tests/aov_batch.rs: OpenEXR, numpy and Pillow from PyPI (below)
  "$@"
)
# node runs the glTF-Validator; a node already on PATH (e.g. a newer one) is used as it is.
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  packages+=(nodejs npm)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  echo "setup: installing ${missing[*]}" >&2
  $sudo apt-get update -qq
  policy=/usr/sbin/policy-rc.d
  if [ ! -e "$policy" ]; then
    # 101: "action forbidden" (invoke-rc.d's policy interface); removed again below.
    printf '#!/bin/sh\nexit 101\n' | $sudo tee "$policy" >/dev/null
    $sudo chmod 755 "$policy"
    trap '$sudo rm -f "$policy"' EXIT
  fi
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi

# The Khronos glTF-Validator, pinned, local to this checkout (never global).
validator_dir="$(dirname "$0")/../target/tools/gltf-validator"
validator_version="2.0.0-dev.3.10"
if ! grep -qs "\"version\": \"$validator_version\"" "$validator_dir/node_modules/gltf-validator/package.json"; then
  echo "setup: installing gltf-validator $validator_version into $validator_dir" >&2
  mkdir -p "$validator_dir"
  npm install --prefix "$validator_dir" --no-audit --no-fund --no-save --loglevel=error \
    "gltf-validator@$validator_version" >&2
fi

# OpenEXR, numpy and Pillow from PyPI, pinned, in a virtual environment local to this checkout
# (never global), for tests/aov_batch.rs, which runs the Python example of docs/outputs.md.
python_dir="$(dirname "$0")/../target/tools/python"
python_pins="OpenEXR==3.5.3 numpy==2.4.6 Pillow==13.0.0"
if [ "$(cat "$python_dir/pins" 2>/dev/null)" != "$python_pins" ]; then
  echo "setup: installing $python_pins into $python_dir" >&2
  rm -rf "$python_dir"
  python3 -m venv "$python_dir"
  # shellcheck disable=SC2086 # the pins are separate arguments
  "$python_dir/bin/pip" install --quiet --disable-pip-version-check $python_pins >&2
  echo "$python_pins" > "$python_dir/pins"
fi

if ! command -v cargo >/dev/null 2>&1; then
  echo "setup: cargo not found: install Rust (stable, 1.80 or newer) with rustup first" >&2
  exit 1
fi
