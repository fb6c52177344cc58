#!/usr/bin/env bash
# Renders an illum batch as a Slurm job array of 8 tasks. Task K renders shard K of 8 (the jobs whose
# index i in the whole batch has i % 8 == K); illum reads K and 8 from SLURM_ARRAY_TASK_ID and
# SLURM_ARRAY_TASK_COUNT itself, so the array size is the only place the shard count is written.
#
#   sbatch docs/batch/slurm-array.sh                                  # the bundled orbit sweep
#   sbatch docs/batch/slurm-array.sh 'scenes/*.toml' sweeps/fly.toml   # any inputs; quote globs
#   ILLUM_OUT=/shared/renders sbatch docs/batch/slurm-array.sh ...     # another output folder
#
# Submit from the folder the inputs are relative to; the output folder must be on storage that every
# node sees. ILLUM names the binary (default: illum on PATH).
#SBATCH --job-name=illum-batch
#SBATCH --array=0-7
#SBATCH --cpus-per-task=4
#SBATCH --mem=4G
#SBATCH --time=01:00:00
#SBATCH --output=illum-batch-%A_%a.out
set -euo pipefail

illum="${ILLUM:-illum}"
out="${ILLUM_OUT:-renders}"
[ "$#" -gt 0 ] || set -- examples/sweeps/orbit.toml

# The Vulkan loader and Mesa warn without a runtime dir on headless nodes.
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/illum-runtime-$(id -u)}"
mkdir -p "$XDG_RUNTIME_DIR" "$out" && chmod 700 "$XDG_RUNTIME_DIR"

# --resume: a requeued or resubmitted task skips the images it already wrote (they are written
# atomically, so an image that exists is complete). One manifest per task: tasks share no file.
exec "$illum" batch "$@" --out "$out" --resume \
  --json "$out/manifest-${SLURM_ARRAY_TASK_ID}.json"
