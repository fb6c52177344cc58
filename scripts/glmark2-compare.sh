#!/usr/bin/env bash
# illum against glmark2 on glmark2's own workload, side by side on this machine.
#
#   bash scripts/glmark2-compare.sh [ROUNDS]        # ROUNDS defaults to 3
#
# glmark2: `glmark2 --off-screen -s 800x600 -b shading:shading=blinn-phong-inf` (the cat, per-pixel
# Blinn-Phong, light and viewer at infinity) on llvmpipe under xvfb-run. illum: the same cat.3ds
# (from glmark2-data, converted to OBJ with assimp), camera, light, material and size, rendered with
# `illum bench` on lavapipe. The two alternate ROUNDS times; the script prints each pair and the
# median of the per-round ratios illum FPS / glmark2 FPS. See docs/performance.md, "Against glmark2".
#
# Environment: ANGLE (default 0) is the cat's rotation about the vertical axis in degrees for illum
# (glmark2 spins it at 36 degrees/s; 0 is its first frame and the one its --validate checks).
# FRAMES/WARMUP (default 300/30) are illum's timed and warm-up frames. illum is measured twice per
# round, one frame at a time (record, submit, wait; glmark2 also finishes every frame): on the f32
# colour target (bench variant "as given") and on the 8-bit target that `illum render` uses for
# rgba8 output, where the GPU quantises (variant "as given, 8-bit target"). The converted model and the
# scene go to $CARGO_TARGET_DIR/glmark2 (default target/glmark2), with cat-flat.toml and cat-tiny.toml
# (see below); nothing is written in the tree.
set -euo pipefail
cd "$(dirname "$0")/.."

rounds="${1:-3}"
angle="${ANGLE:-0}"
frames="${FRAMES:-300}"
warmup="${WARMUP:-30}"
case "$rounds" in ''|*[!0-9]*|0) echo "glmark2-compare: ROUNDS must be a positive integer, got '$rounds'" >&2; exit 2;; esac

die() { echo "glmark2-compare: $*" >&2; exit 1; }

# --- packages: illum's (scripts/setup.sh), then glmark2, its data, assimp and Xvfb -------------------
packages=(glmark2-x11 glmark2-data assimp-utils xvfb xauth)
bash scripts/setup.sh "${packages[@]}"
for c in glmark2 assimp xvfb-run python3; do
  command -v "$c" >/dev/null 2>&1 || die "'$c' not found after installing ${packages[*]}"
done

export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/illum-runtime-$(id -u)}"
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"

# --- illum -----------------------------------------------------------------------------------------
target_dir="${CARGO_TARGET_DIR:-$PWD/target}"
echo "glmark2-compare: building illum (release)" >&2
cargo build --release --quiet
illum="$target_dir/release/illum"
[ -x "$illum" ] || die "$illum was not built"

# --- the model: glmark2's cat.3ds, converted to OBJ --------------------------------------------------
cat3ds="$(dpkg -L glmark2-data | grep -m1 '/models/cat\.3ds$' || true)"
[ -n "$cat3ds" ] && [ -f "$cat3ds" ] || die "cat.3ds not found in glmark2-data (dpkg -L glmark2-data)"
cache="$target_dir/glmark2"
mkdir -p "$cache"
obj="$cache/cat.obj"
if [ ! -s "$obj" ] || [ "$cat3ds" -nt "$obj" ]; then
  echo "glmark2-compare: converting $cat3ds to $obj" >&2
  assimp export "$cat3ds" "$obj.tmp.obj" >/dev/null || die "assimp export $cat3ds failed"
  # assimp names the MTL after the output file; the scene overrides the material anyway.
  sed -i "s/^mtllib .*/mtllib cat.mtl/" "$obj.tmp.obj"
  mv "$obj.tmp.mtl" "$cache/cat.mtl" 2>/dev/null || true
  mv "$obj.tmp.obj" "$obj"
fi
grep -q '^vn ' "$obj" || echo "glmark2-compare: note: $obj has no normals; illum computes area-weighted ones" >&2

# --- the scene: glmark2's SceneShading, blinn-phong-inf ----------------------------------------------
# Everything glmark2 derives from the model's bounding box (in raw 3DS coordinates, Z up), computed
# from the OBJ: assimp maps raw (x, y, z) to (x, z, -y), so raw = (X, -Z, Y).
scene="$cache/cat.toml"
python3 - "$obj" "$scene" "$angle" <<'EOF'
import math, sys
obj, scene, angle = sys.argv[1], sys.argv[2], float(sys.argv[3])
lo = [math.inf] * 3; hi = [-math.inf] * 3
weld, ids, edges = {}, [], {}
with open(obj) as f:
    for line in f:
        if line.startswith("v "):
            X, Y, Z = map(float, line.split()[1:4])
            ids.append(weld.setdefault((X, Y, Z), len(weld)))
            for k, c in enumerate((X, -Z, Y)):
                lo[k] = min(lo[k], c); hi[k] = max(hi[k], c)
        elif line.startswith("f "):
            v = [ids[int(t.split("/")[0]) - 1] for t in line.split()[1:]]
            for a, b in zip(v, v[1:] + v[:1]):
                if a != b:
                    edges[(a, b)] = edges.get((a, b), 0) + 1
# Watertight as illum's cull = "auto" sees it: every directed edge once, and its reverse once.
open_edges = sum(1 for (a, b), n in edges.items() if n != 1 or edges.get((b, a)) != 1)
tight = ("the converted cat is watertight" if open_edges == 0 else
         f"the converted cat is not watertight ({open_edges} open or non-manifold directed edges),\n"
         "# so cull = \"auto\" would draw both sides")
if lo[0] == math.inf:
    sys.exit(f"glmark2-compare: {obj} has no vertices")
c = [(a + b) / 2 for a, b in zip(lo, hi)]
diameter = math.dist(lo, hi)
r = diameter / 2
fov = math.degrees(2 * math.atan(r / (2 + r)))
g = lambda v: "[" + ", ".join(f"{x:.9g}" for x in v) + "]"
with open(scene + ".tmp", "w") as f:
    f.write(f"""# Generated by scripts/glmark2-compare.sh: glmark2's `shading:shading=blinn-phong-inf` scene
# (src/scene-shading.cpp, data/shaders/light-advanced.{{vert,frag}}) for illum.
# Raw 3DS bounding box {g(lo)} .. {g(hi)}: centre {g(c)}, radius {r:.9g}.

[image]
width = 800
height = 600
format = "rgba8"
background = [0, 0, 0]

# glmark2: modelview = T(-c.x, -c.y, -(c.z + 2 + r)) * Ry(rotation); perspective(fovy, 4/3, 2, 2 + diameter)
[camera]
eye = {g([c[0], c[1], c[2] + 2 + r])}
target = {g(c)}
up = [0, 1, 0]
fov_y = {fov:.9g}
near = 2
far = {2 + diameter:.9g}

# Light and viewer at infinity: H = normalize(normalize(light) + (0, 0, 1)).
# glmark2's LightSourceAmbient (0.1) * MaterialAmbient (1) is the global ambient here.
[shading]
model = "blinn-phong"
rate = "fragment"
ambient = [0.1, 0.1, 0.1]
local_viewer = false

[materials.glmark2]
ambient = [1, 1, 1]
diffuse = [0, 0, 1]
specular = [1, 1, 1]
shininess = 100

# rotate x 90 undoes assimp's Z-up -> Y-up turn (glmark2 draws the raw 3DS coordinates); y is
# glmark2's spin, fixed here. glmark2 culls back faces (GL_CULL_FACE, GL_BACK), hence "back":
# {tight}.
[[objects]]
mesh = "cat.obj"
material = "glmark2"
rotate = [90, {angle:g}, 0]
cull = "back"

# LightSourcePosition (20, 20, 10, 1) is used as a direction in eye space; the camera is unrotated,
# so world = eye orientation. LightSourceDiffuse = LightSourceSpecular = 0.8.
[[lights]]
type = "directional"
direction = [-20, -20, -10]
color = [0.8, 0.8, 0.8]
""")
import os; os.replace(scene + ".tmp", scene)
EOF
[ -s "$scene" ] || die "could not write $scene"
# The two frames docs/performance.md splits the cat's cost with: without its light (cat-flat.toml:
# emission and ambient only), and that at 16x12 pixels (cat-tiny.toml: vertex work and per-frame
# overhead). Timed by hand: `illum bench "$cache/cat-flat.toml" --variant as-given-8-bit-target`.
python3 - "$scene" <<'EOF'
import re, sys
scene = sys.argv[1]
text = open(scene).read()
flat = text[: text.index("[[lights]]")].rstrip() + "\n"
tiny = re.sub(r"(?m)^height = 600$", "height = 12", re.sub(r"(?m)^width = 800$", "width = 16", flat))
for name, body in [("cat-flat.toml", flat), ("cat-tiny.toml", tiny)]:
    assert body != text
    out = scene[: -len("cat.toml")] + name
    open(out, "w").write("# Derived from cat.toml by scripts/glmark2-compare.sh.\n" + body)
EOF
# Check the scene once before timing anything.
"$illum" render "$scene" -o "$cache/illum-cat.png" >/dev/null || die "illum cannot render $scene"

# --- alternate ---------------------------------------------------------------------------------------
glmark2_fps() {
  local out fps
  out="$(xvfb-run -a glmark2 --off-screen -s 800x600 -b shading:shading=blinn-phong-inf 2>&1)" \
    || { echo "$out" >&2; die "glmark2 failed"; }
  fps="$(sed -n 's/.*\[shading\].*FPS: *\([0-9.]*\).*/\1/p' <<<"$out" | head -n1)"
  [ -n "$fps" ] || { echo "$out" >&2; die "no 'FPS:' line in glmark2's output"; }
  # Make sure it really ran on the CPU rasteriser it is being compared on.
  grep -q 'GL_RENDERER:.*llvmpipe' <<<"$out" || echo "glmark2-compare: warning: glmark2 is not on llvmpipe: $(grep GL_RENDERER <<<"$out")" >&2
  echo "$fps"
}
illum_fps() { # $1: the bench variant
  local out
  out="$("$illum" bench "$scene" --variant "$1" --frames "$frames" --warmup "$warmup" --json)" \
    || die "illum bench failed"
  python3 -c 'import json,sys; print(round(json.load(sys.stdin)["fps"], 1))' <<<"$out" \
    || die "cannot read fps from illum bench --json"
}

echo "glmark2-compare: $rounds rounds; illum: $scene (cat at ${angle} degrees), $frames frames after $warmup" >&2
printf '%-6s %12s %12s %8s %12s %8s\n' round glmark2_fps illum_f32 ratio illum_8bit ratio
ratios=(); ratios2=()
for i in $(seq 1 "$rounds"); do
  g="$(glmark2_fps)"
  m="$(illum_fps as-given)"
  m2="$(illum_fps as-given-8-bit-target)"
  q="$(python3 -c "print(f'{$m / $g:.3f}')")"
  q2="$(python3 -c "print(f'{$m2 / $g:.3f}')")"
  ratios+=("$q"); ratios2+=("$q2")
  printf '%-6s %12s %12s %8s %12s %8s\n' "$i" "$g" "$m" "$q" "$m2" "$q2"
done
med() { printf '%s\n' "$@" | python3 -c 'import statistics,sys; print(f"{statistics.median(float(l) for l in sys.stdin):.3f}")'; }
echo "median ratio illum/glmark2: $(med "${ratios[@]}") (f32 colour target, quantised on the host)"
echo "median ratio illum/glmark2: $(med "${ratios2[@]}") (8-bit target, the GPU quantises: what illum render does for rgba8)"
