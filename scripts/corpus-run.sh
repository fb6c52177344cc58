#!/usr/bin/env bash
# Renders every file of the glTF corpus (../shared/corpora/gltf-wild.tar.gz, outside the repository;
# read its README) with illum, and with f3d for comparison, and prints a table: per file the exit
# status, the seconds, and the first warning or error. Opt-in: the corpus is not part of the
# repository and the tests never need it.
#
#   bash scripts/corpus-run.sh [CORPUS_TARBALL]   # default ../shared/corpora/gltf-wild.tar.gz
#
# Writes under $CARGO_TARGET_DIR/corpus (default target/corpus): the unpacked files, illum/ID.png,
# f3d/ID.png (F3D=0 skips f3d), results.tsv, and contact sheets (sheet-illum.png, and
# sheet-versus.png with each illum image beside f3d's) when ImageMagick's montage is installed.
set -euo pipefail
cd "$(dirname "$0")/.."
tarball="${1:-../shared/corpora/gltf-wild.tar.gz}"
[ -f "$tarball" ] || { echo "corpus-run: $tarball not found (the corpus is outside the repository)" >&2; exit 2; }
target_dir="${CARGO_TARGET_DIR:-$PWD/target}"
out="$target_dir/corpus"
mkdir -p "$out/illum" "$out/f3d"
[ -d "$out/gltf-wild" ] || tar xzf "$tarball" -C "$out"
cargo build --release --quiet
illum="$target_dir/release/illum"
manifest="$out/gltf-wild/MANIFEST.tsv"
results="$out/results.tsv"
printf 'id\tillum rc\tseconds\tf3d rc\tfirst message\n' > "$results"
tail -n +2 "$manifest" | while IFS=$'\t' read -r id _group path _compression _required; do
  start=$(date +%s.%N)
  rc=0
  timeout 300 "$illum" render "$out/gltf-wild/$path" -o "$out/illum/$id.png" > "$out/illum/$id.log" 2>&1 || rc=$?
  seconds=$(python3 -c "import time; print(f'{time.time() - $start:.1f}')")
  f3d_rc=-
  if [ "${F3D:-1}" != 0 ] && command -v f3d >/dev/null && command -v xvfb-run >/dev/null; then
    f3d_rc=0
    timeout 120 xvfb-run -a f3d "$out/gltf-wild/$path" --output="$out/f3d/$id.png" \
      --resolution=640,480 > "$out/f3d/$id.log" 2>&1 || f3d_rc=$?
  fi
  message="$(grep -m1 -E '^(error|warning)' "$out/illum/$id.log" | cut -c1-160 || true)"
  printf '%s\t%s\t%s\t%s\t%s\n' "$id" "$rc" "$seconds" "$f3d_rc" "$message" | tee -a "$results"
done
rendered=$(awk -F'\t' 'NR > 1 && $2 == 0' "$results" | wc -l)
total=$(($(wc -l < "$results") - 1))
echo "corpus-run: illum rendered $rendered of $total files; table in $results" >&2
if command -v montage >/dev/null; then
  (cd "$out/illum" && montage -label '%t' -geometry 200x150+2+2 -tile 8x -pointsize 9 ./*.png "$out/sheet-illum.png")
  pairs=()
  for f in "$out"/f3d/*.png; do
    [ -f "$f" ] || continue
    id=$(basename "$f" .png)
    [ -f "$out/illum/$id.png" ] && pairs+=("$out/illum/$id.png" "$f")
  done
  [ ${#pairs[@]} -eq 0 ] || montage -label '%d/%t' -geometry 240x180+2+2 -tile 6x -pointsize 9 \
    "${pairs[@]}" "$out/sheet-versus.png"
  echo "corpus-run: contact sheets in $out/sheet-illum.png and $out/sheet-versus.png" >&2
fi
