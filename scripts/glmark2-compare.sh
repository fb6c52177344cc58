#!/usr/bin/env bash
# illum against glmark2 on glmark2's own workload, side by side on this machine, split into the fixed
# cost of a frame and the cost of its pixels.
#
#   bash scripts/glmark2-compare.sh [ROUNDS]        # ROUNDS defaults to 3
#
# glmark2: `glmark2 --off-screen -s WxH -b shading:shading=blinn-phong-inf` (the cat, per-pixel
# Blinn-Phong, light and viewer at infinity) on llvmpipe under xvfb-run, at 800x600 and at 16x12.
# illum: the same cat.3ds (from glmark2-data, converted to OBJ with assimp), camera, light, material
# and size, timed with `illum bench --timing-only` on lavapipe as `illum render` draws it for rgba8
# (bench variant "as given, 8-bit target"): cat.toml (800x600), cat-tiny.toml (the same at 16x12)
# and cat-flat.toml (800x600 without its light), at several angles (below). A round runs them all
# in turn; ROUNDS rounds alternate. Per round, for both:
#   fixed cost = the 16x12 frame (vertex work, setup, submission; almost no pixels),
#   pixel cost = the 800x600 frame minus the 16x12 frame,
# and the ratios illum / glmark2 of the fixed costs, the pixel costs and the frame rates (FPS ratio
# = glmark2's 800x600 frame time / illum's). It prints every round and the median of each per-round
# figure. glmark2 finishes every frame (glFinish off screen), so illum is timed the same way, one
# frame at a time; its pipelined frame time (FRAMES_IN_FLIGHT submissions outstanding, as
# `illum batch` renders) is printed beside it. See docs/performance.md, "Against glmark2".
#
# glmark2 spins the cat about the vertical axis at 36 degrees/s, so its FPS is the mean over a turn
# (DURATION 10 s: one full turn), and what a frame costs depends on the angle (at 0 degrees, side
# on, illum's frame costs a third more than at 180). So illum renders the cat at ANGLES (default:
# 8 angles evenly over the turn glmark2 makes in DURATION seconds) and each illum figure of a
# round is the mean over them of the per-angle medians, the same average glmark2's FPS is.
#
# Environment: ANGLES (a space-separated list of degrees; "0" is glmark2's first frame, the one its
# --validate checks), FRAMES/TINY_FRAMES/WARMUP (default 200/500/20) illum's timed and warm-up
# frames per angle, DURATION (default 10) glmark2's seconds per run, FRAMES_IN_FLIGHT (default 2)
# illum's pipelined depth.
# BASELINE=path/to/another/illum also times that binary's cat and cat-tiny in every round (a
# before/after in one run; a binary without --timing-only also measures its error, which is slower).
# The converted model and the scenes go to $CARGO_TARGET_DIR/glmark2 (default target/glmark2), with
# the rounds' raw figures (glmark2-compare.rounds); nothing is written in the tree. The load average
# is printed before and after: on a shared machine only rounds taken under the same load compare.
set -euo pipefail
shopt -s inherit_errexit
cd "$(dirname "$0")/.."

rounds="${1:-3}"
frames="${FRAMES:-200}"
tiny_frames="${TINY_FRAMES:-500}"
warmup="${WARMUP:-20}"
duration="${DURATION:-10}"
case "$duration" in ''|*[!0-9]*|0) echo "glmark2-compare: DURATION must be a positive integer, got '$duration'" >&2; exit 2;; esac
# glmark2 turns the cat 36 degrees a second: 8 angles evenly over the part of a turn it shows.
span=$(( duration * 36 < 360 ? duration * 36 : 360 ))
angles="${ANGLES:-$(python3 -c "print(' '.join(f'{$span * i / 8:g}' for i in range(8)))")}"
for a in $angles; do
  python3 -c "import sys; float(sys.argv[1])" "$a" 2>/dev/null || { echo "glmark2-compare: ANGLES must be numbers, got '$a'" >&2; exit 2; }
done
in_flight="${FRAMES_IN_FLIGHT:-2}"
baseline="${BASELINE:-}"
positive() { case "$2" in ''|*[!0-9]*|0) echo "glmark2-compare: $1 must be a positive integer, got '$2'" >&2; exit 2;; esac; }
positive ROUNDS "$rounds"; positive FRAMES "$frames"; positive TINY_FRAMES "$tiny_frames"
positive DURATION "$duration"; positive FRAMES_IN_FLIGHT "$in_flight"
case "$warmup" in ''|*[!0-9]*) echo "glmark2-compare: WARMUP must be a whole number, got '$warmup'" >&2; exit 2;; esac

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
if [ -n "$baseline" ]; then
  [ -x "$baseline" ] || die "BASELINE=$baseline is not an executable"
fi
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
python3 - "$obj" "$scene" <<'EOF'
import math, sys
obj, scene = sys.argv[1], sys.argv[2]
angle = 0.0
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
# The frames the split needs, at every angle A of ANGLES: cat-A.toml (800x600), cat-tiny-A.toml (the
# same at 16x12 pixels: the vertex work and per-frame cost, as glmark2's -s 16x12) and cat-flat-A.toml
# (800x600 without its light: emission and ambient only, the cost of rasterising, testing and
# writing the pixels unlit). cat.toml itself is the cat at 0 degrees.
python3 - "$scene" $angles <<'EOF'
import re, sys
scene, angles = sys.argv[1], sys.argv[2:]
text = open(scene).read()
for angle in angles:
    turned = re.sub(r"(?m)^rotate = \[90, [^,]*, 0\]$", f"rotate = [90, {float(angle):g}, 0]", text)
    assert "rotate = [90," in turned
    flat = turned[: turned.index("[[lights]]")].rstrip() + "\n"
    tiny = re.sub(r"(?m)^height = 600$", "height = 12", re.sub(r"(?m)^width = 800$", "width = 16", turned))
    for name, body in [("cat", turned), ("cat-flat", flat), ("cat-tiny", tiny)]:
        out = scene[: -len("cat.toml")] + f"{name}-{angle}.toml"
        open(out, "w").write(f"# Derived from cat.toml by scripts/glmark2-compare.sh: the cat at {angle} degrees.\n" + body)
EOF
# Check the scene once before timing anything.
"$illum" render "$scene" -o "$cache/illum-cat.png" >/dev/null || die "illum cannot render $scene"

# --- alternate ---------------------------------------------------------------------------------------
glmark2_ms() { # $1: the size WxH; prints the frame time in ms (1000 / FPS)
  local out fps
  out="$(xvfb-run -a glmark2 --off-screen -s "$1" -b "shading:shading=blinn-phong-inf:duration=$duration" 2>&1)" \
    || { echo "$out" >&2; die "glmark2 failed"; }
  fps="$(sed -n 's/.*\[shading\].*FPS: *\([0-9.]*\).*/\1/p' <<<"$out" | head -n1)"
  [ -n "$fps" ] || { echo "$out" >&2; die "no 'FPS:' line in glmark2's output"; }
  # Make sure it really ran on the CPU rasteriser it is being compared on.
  grep -q 'GL_RENDERER:.*llvmpipe' <<<"$out" || echo "glmark2-compare: warning: glmark2 is not on llvmpipe: $(grep GL_RENDERER <<<"$out")" >&2
  python3 -c "print(f'{1000 / $fps:.4f}')"
}
# $1: the binary, $2: the scene, $3: timed frames. Prints "serial_ms pipelined_ms" of the variant
# "as given, 8-bit target" ("-" where the binary does not time it pipelined).
illum_ms() {
  local out args=(bench "$2" --variant as-given-8-bit-target --frames "$3" --warmup "$warmup" --json)
  if "$1" bench --help | grep -q -- --timing-only; then
    args+=(--timing-only --frames-in-flight "$in_flight")
  fi
  out="$("$1" "${args[@]}")" || die "$1 bench $2 failed"
  python3 -c '
import json, sys
v = json.load(sys.stdin)["variants"][0]
p = v.get("pipelined")
print("%.4f" % v["median_ms"], "%.4f" % p["median_ms"] if p else "-")' <<<"$out" \
    || die "cannot read the frame times from $1 bench --json"
}

# $1: the binary, $2: the scene name (cat, cat-tiny, cat-flat), $3: timed frames. Prints the means
# over ANGLES of "serial_ms pipelined_ms" (pipelined "-" where the binary does not report it).
illum_mean_ms() {
  local a out sum_serial=0 sum_piped=0 n=0 serial piped
  for a in $angles; do
    out="$(illum_ms "$1" "$cache/$2-$a.toml" "$3")"
    read -r serial piped <<<"$out"
    sum_serial="$(python3 -c "print($sum_serial + $serial)")"
    [ "$piped" = "-" ] && sum_piped="-" || [ "$sum_piped" = "-" ] || sum_piped="$(python3 -c "print($sum_piped + $piped)")"
    n=$((n + 1))
  done
  python3 -c "
s, p, n = $sum_serial, '$sum_piped', $n
print('%.4f' % (s / n), '-' if p == '-' else '%.4f' % (float(p) / n))"
}

echo "glmark2-compare: $rounds rounds; illum: the cat at $(wc -w <<<"$angles") angles ($angles degrees), $frames frames ($tiny_frames at 16x12) after $warmup each; glmark2: ${duration} s per run" >&2
echo "glmark2-compare: load average before: $(cut -d' ' -f1-3 /proc/loadavg)" >&2
results="$cache/glmark2-compare.rounds"
: > "$results"
header="$(printf '%-5s | %9s %9s | %9s %9s %9s | %9s %9s' round gl_800 gl_16 lit tiny flat lit_pipe tiny_pipe)"
[ -z "$baseline" ] || header+="$(printf ' | %9s %9s' base_lit base_tiny)"
echo "$header (ms; illum: means over the angles)"
for i in $(seq 1 "$rounds"); do
  g800="$(glmark2_ms 800x600)"
  g16="$(glmark2_ms 16x12)"
  # (Command substitutions, so that a failing run stops the script under `set -e`.)
  out="$(illum_mean_ms "$illum" cat "$frames")"; read -r lit lit_pipe <<<"$out"
  out="$(illum_mean_ms "$illum" cat-tiny "$tiny_frames")"; read -r tiny tiny_pipe <<<"$out"
  out="$(illum_mean_ms "$illum" cat-flat "$frames")"; read -r flat _ <<<"$out"
  base_lit=-; base_tiny=-; base=""
  if [ -n "$baseline" ]; then
    out="$(illum_mean_ms "$baseline" cat "$frames")"; read -r base_lit _ <<<"$out"
    out="$(illum_mean_ms "$baseline" cat-tiny "$tiny_frames")"; read -r base_tiny _ <<<"$out"
    base="$(printf ' | %9s %9s' "$base_lit" "$base_tiny")"
  fi
  echo "$g800 $g16 $lit $tiny $flat $lit_pipe $tiny_pipe $base_lit $base_tiny" >> "$results"
  printf '%-5s | %9s %9s | %9s %9s %9s | %9s %9s%s\n' "$i" "$g800" "$g16" "$lit" "$tiny" "$flat" "$lit_pipe" "$tiny_pipe" "$base"
done
echo "glmark2-compare: load average after: $(cut -d' ' -f1-3 /proc/loadavg)" >&2

# --- the split per round, and the median of each per-round figure ------------------------------------
python3 - "$results" <<'EOF'
import statistics, sys
rows = [line.split() for line in open(sys.argv[1])]
num = lambda x: None if x == "-" else float(x)
fmt = lambda v: "-" if v is None else f"{v:.3f}"
def ratio(a, b):
    return None if a is None or b is None else a / b
per = []
for r in rows:
    g800, g16, lit, tiny, flat, lit_p, tiny_p, base_lit, base_tiny = map(num, r)
    gpix, ipix = g800 - g16, lit - tiny
    per.append({
        "glmark2 fixed ms (16x12)": g16,
        "glmark2 pixel ms (800x600 - 16x12)": gpix,
        "illum fixed ms (16x12)": tiny,
        "illum pixel ms (800x600 - 16x12)": ipix,
        "illum unlit pixel ms (flat - 16x12)": flat - tiny,
        "**fixed ratio** illum / glmark2": tiny / g16,
        "**pixel ratio** illum / glmark2": ipix / gpix,
        "**FPS ratio** illum / glmark2": g800 / lit,
        "FPS ratio, illum pipelined": ratio(g800, lit_p),
        "fixed ratio, illum pipelined": ratio(tiny_p, g16),
        "baseline fixed ratio": ratio(base_tiny, g16),
        "baseline pixel ratio": ratio(None if base_lit is None else base_lit - base_tiny, gpix),
        "baseline FPS ratio": ratio(g800, base_lit),
    })
print()
print("| | " + " | ".join(f"round {i + 1}" for i in range(len(per))) + " | **median** |")
print("|---|" + "---:|" * (len(per) + 1))
for key in per[0]:
    values = [p[key] for p in per]
    if all(v is None for v in values):
        continue
    known = [v for v in values if v is not None]
    print(f"| {key} | " + " | ".join(fmt(v) for v in values) + f" | **{fmt(statistics.median(known))}** |")
EOF
