#!/usr/bin/env python3
"""Hostile inputs to an illum binary, as a render server would meet them (issue 19,
docs/untrusted-input.md): special files, links, escapes from the model's folder, amplification,
batch planning, quadratic parsing, non-finite values, overflowing coordinates and oversized
messages. Each case is built in a scratch folder, run under a wall-clock limit and an address-space
cap, and reported as one table row: exit status (or `timeout`), seconds, peak RSS, output files,
non-finite EXR values, and the first line of the message.

    python3 scripts/untrusted-cases.py --illum target/release/illum [--only NAME...] [--timeout S]

Run it against two binaries (before and after a change) to compare; the tests in
tests/fuzz_import.rs, tests/untrusted_render.rs and tests/batch_plan.rs hold the same classes to
their outcomes."""
import argparse, json, os, shutil, signal, struct, subprocess, sys, tempfile, time, zlib

# --- glTF writing -------------------------------------------------------------------------------

def glb(doc, bin_bytes):
    js = json.dumps(doc, separators=(",", ":")).encode()
    js += b" " * (-len(js) % 4)
    body = struct.pack("<II", len(js), 0x4E4F534A) + js
    if bin_bytes is not None:
        bin_bytes = bin_bytes + b"\0" * (-len(bin_bytes) % 4)
        body += struct.pack("<II", len(bin_bytes), 0x004E4942) + bin_bytes
    return b"glTF" + struct.pack("<II", 2, 12 + len(body)) + body

TRIANGLE = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)

def triangle_doc(uri=None, length=36):
    buf = {"byteLength": length}
    if uri is not None:
        buf["uri"] = uri
    return {
        "asset": {"version": "2.0"},
        "buffers": [buf],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 0]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
        "scene": 0,
    }

def grid(n):
    """An n x n grid of quads: (positions bytes, index bytes, vertex count, index count)."""
    pos = bytearray()
    for y in range(n + 1):
        for x in range(n + 1):
            pos += struct.pack("<3f", x / n, y / n, 0)
    idx = bytearray()
    for y in range(n):
        for x in range(n):
            a = y * (n + 1) + x
            b, c, d = a + 1, a + n + 1, a + n + 2
            idx += struct.pack("<6I", a, b, d, a, d, c)
    return bytes(pos), bytes(idx), (n + 1) ** 2, 6 * n * n

def shared_accessor_glb(primitives, side):
    """`primitives` primitives that all draw one accessor of (side+1)^2 vertices, with its indices."""
    pos, idx, nv, ni = grid(side)
    doc = {
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": len(pos) + len(idx)}],
        "bufferViews": [{"buffer": 0, "byteLength": len(pos)},
                        {"buffer": 0, "byteOffset": len(pos), "byteLength": len(idx)}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": nv, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 0]},
                      {"bufferView": 1, "componentType": 5125, "count": ni, "type": "SCALAR"}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}] * primitives}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
        "scene": 0,
    }
    return glb(doc, pos + idx)

def many_nodes_glb(nodes, side):
    pos, idx, nv, ni = grid(side)
    doc = {
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": len(pos) + len(idx)}],
        "bufferViews": [{"buffer": 0, "byteLength": len(pos)},
                        {"buffer": 0, "byteOffset": len(pos), "byteLength": len(idx)}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": nv, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 0]},
                      {"bufferView": 1, "componentType": 5125, "count": ni, "type": "SCALAR"}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "nodes": [{"mesh": 0, "translation": [i % 1000, i // 1000, 0]} for i in range(nodes)],
        "scenes": [{"nodes": list(range(nodes))}],
        "scene": 0,
    }
    return glb(doc, pos + idx)

def cycle_glb(nodes):
    doc = triangle_doc()
    doc["nodes"] = [{"children": [(i + 1) % nodes]} for i in range(nodes)] + [{"mesh": 0}]
    doc["scenes"] = [{"nodes": [nodes]}]
    return glb(doc, TRIANGLE)

def light_glb(color, intensity):
    doc = triangle_doc()
    doc["extensionsUsed"] = ["KHR_lights_punctual"]
    doc["extensions"] = {"KHR_lights_punctual": {"lights": [
        {"type": "directional", "color": color, "intensity": intensity}]}}
    doc["nodes"].append({"extensions": {"KHR_lights_punctual": {"light": 0}},
                         "rotation": [-0.3826834, 0, 0, 0.9238795]})
    doc["scenes"][0]["nodes"].append(1)
    # Double-sided so the triangle is lit from either side.
    doc["materials"] = [{"doubleSided": True}]
    doc["meshes"][0]["primitives"][0]["material"] = 0
    return glb(doc, TRIANGLE)

# --- scene text ---------------------------------------------------------------------------------

LIGHT = '[[lights]]\ntype = "directional"\ndirection = [-1, -1, -1]\n'
CAMERA = '[camera]\neye = [0.5, 0.5, 3]\ntarget = [0.5, 0.5, 0]\n'

def obj_groups(groups):
    out = []
    for g in range(groups):
        x = float(g)
        out.append(f"o g{g}\nv {x} 0 0\nv {x + 1} 0 0\nv {x} 1 0\nf -3 -2 -1\n")
    return "".join(out)

# --- the cases ----------------------------------------------------------------------------------

def mkfifo(path):
    os.mkfifo(path)

def case_list():
    """(name, class, builder(dir) -> argv tail); argv tail uses {out} for the output folder."""
    cases = []
    def add(name, klass, build):
        cases.append((name, klass, build))

    def gltf_uri(uri, link=None):
        def build(d):
            if link:
                os.symlink(link, os.path.join(d, "b.bin"))
            open(os.path.join(d, "m.gltf"), "w").write(json.dumps(triangle_doc(uri)))
            return ["render", "m.gltf", "-o", "out.png", "--size", "32x32"]
        return build
    add("gltf buffer uri ../../../../dev/zero", "read", gltf_uri("../../../../../../../../../dev/zero"))
    add("gltf buffer symlink to /dev/zero", "read", gltf_uri("b.bin", "/dev/zero"))
    add("gltf buffer symlink to /dev/urandom", "read", gltf_uri("b.bin", "/dev/urandom"))

    def mesh_dev_zero(d):
        open(os.path.join(d, "s.toml"), "w").write('[[objects]]\nmesh = "/dev/zero"\n' + LIGHT)
        return ["render", "s.toml", "-o", "out.png", "--size", "32x32"]
    add("mesh = \"/dev/zero\"", "read", mesh_dev_zero)

    def include_link(d):
        os.symlink("/dev/zero", os.path.join(d, "b.bin"))
        open(os.path.join(d, "m.glb"), "wb").write(glb(triangle_doc("b.bin"), None))
        open(os.path.join(d, "s.toml"), "w").write('include = "m.glb"\n' + LIGHT)
        return ["render", "s.toml", "-o", "out.png", "--size", "32x32"]
    add("include = GLB whose buffer links to /dev/zero", "read", include_link)

    def mtllib_dev_zero(d):
        open(os.path.join(d, "m.obj"), "w").write("mtllib /dev/zero\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
        return ["render", "m.obj", "-o", "out.png", "--size", "32x32"]
    add("OBJ mtllib /dev/zero", "read", mtllib_dev_zero)

    def fifo_buffer(d):
        mkfifo(os.path.join(d, "b.bin"))
        open(os.path.join(d, "m.gltf"), "w").write(json.dumps(triangle_doc("b.bin")))
        return ["render", "m.gltf", "-o", "out.png", "--size", "32x32"]
    add("FIFO as a glTF buffer", "fifo", fifo_buffer)

    def fifo_mesh(d):
        mkfifo(os.path.join(d, "m.obj"))
        open(os.path.join(d, "s.toml"), "w").write('[[objects]]\nmesh = "m.obj"\n' + LIGHT)
        return ["render", "s.toml", "-o", "out.png", "--size", "32x32"]
    add("FIFO as a mesh", "fifo", fifo_mesh)

    def fifo_mtl(d):
        mkfifo(os.path.join(d, "m.mtl"))
        open(os.path.join(d, "m.obj"), "w").write("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
        return ["render", "m.obj", "-o", "out.png", "--size", "32x32"]
    add("FIFO as an MTL file", "fifo", fifo_mtl)

    def fifo_batch(d):
        mkfifo(os.path.join(d, "a.toml"))
        return ["batch", "a.toml", "--out", "{out}"]
    add("FIFO as a batch input", "fifo", fifo_batch)

    def fifo_scene(d):
        mkfifo(os.path.join(d, "s.toml"))
        return ["render", "s.toml", "-o", "out.png"]
    add("FIFO as the scene file", "fifo", fifo_scene)

    def confine_dotdot(d):
        os.makedirs(os.path.join(d, "up"))
        open(os.path.join(d, "secret.bin"), "wb").write(TRIANGLE)
        open(os.path.join(d, "up", "m.gltf"), "w").write(json.dumps(triangle_doc("../secret.bin")))
        return ["render", "up/m.gltf", "-o", "out.png", "--size", "32x32", "--confine", "up"]
    add("--confine: buffer ../secret.bin", "confine", confine_dotdot)

    def confine_link(d):
        os.makedirs(os.path.join(d, "up"))
        open(os.path.join(d, "secret.bin"), "wb").write(TRIANGLE)
        os.symlink("../secret.bin", os.path.join(d, "up", "b.bin"))
        open(os.path.join(d, "up", "m.gltf"), "w").write(json.dumps(triangle_doc("b.bin")))
        return ["render", "up/m.gltf", "-o", "out.png", "--size", "32x32", "--confine", "up"]
    add("--confine: buffer symlink out of the folder", "confine", confine_link)

    def long_buffer(d):
        open(os.path.join(d, "b.bin"), "wb").write(TRIANGLE + b"\0" * (64 << 20))
        open(os.path.join(d, "m.gltf"), "w").write(json.dumps(triangle_doc("b.bin")))
        return ["render", "m.gltf", "-o", "out.png", "--size", "32x32"]
    add("buffer file 64 MiB longer than byteLength", "read", long_buffer)

    def shared(d):
        open(os.path.join(d, "m.glb"), "wb").write(shared_accessor_glb(20000, 180))
        return ["render", "m.glb", "-o", "out.png", "--size", "64x64"]
    add("GLB: 20k primitives share one 32k-vertex accessor", "amplify", shared)

    def shared_small(d):
        open(os.path.join(d, "m.glb"), "wb").write(shared_accessor_glb(2000, 20))
        return ["render", "m.glb", "-o", "out.png", "--size", "64x64"]
    add("GLB: 2k primitives share one 441-vertex accessor", "amplify", shared_small)

    def many_nodes(d):
        open(os.path.join(d, "m.glb"), "wb").write(many_nodes_glb(200000, 100))
        return ["render", "m.glb", "-o", "out.png", "--size", "64x64"]
    add("GLB: 200k nodes x 20k-triangle mesh", "amplify", many_nodes)

    def sweeps(files, frames, extra=()):
        def build(d):
            open(os.path.join(d, "base.toml"), "w").write("[[objects]]\nmesh = \"sphere\"\n" + LIGHT)
            os.makedirs(os.path.join(d, "s"))
            for i in range(files):
                open(os.path.join(d, "s", f"s{i:05}.toml"), "w").write(
                    f'[sweep]\nbase = "../base.toml"\nframes = {frames}\n')
            return ["batch", "s/*.toml", "--out", "{out}"] + list(extra)
        return build
    add("batch: 10,000 sweeps x 100,000 frames (1e9)", "batch", sweeps(10000, 100000))
    add("batch: 1e9 frames, --max-frames 1e9", "batch",
        sweeps(10000, 100000, ["--max-frames", "1000000000", "--frames-in-flight", "1"]))
    add("batch: shard 0/1000 of 1e9 frames (1e6)", "batch",
        sweeps(10000, 100000, ["--shard", "0/1000"]))

    def many_lights(d):
        lights = "".join(f'[[lights]]\ntype = "point"\nposition = [{i % 100}, {i // 100}, 5]\n'
                         f'color = [0.0001, 0.0001, 0.0001]\n' for i in range(20000))
        open(os.path.join(d, "base.toml"), "w").write(
            "[image]\nwidth = 32\nheight = 32\n[[objects]]\nmesh = \"sphere\"\n" + lights)
        open(os.path.join(d, "s.toml"), "w").write(
            '[sweep]\nbase = "base.toml"\nframes = 100000\n'
            '[[sweep.vary]]\nkey = "image.background"\nrange = [[0, 0, 0], [1, 1, 1]]\n')
        return ["batch", "s.toml", "--out", "{out}", "--frames-in-flight", "1"]
    add("sweep of 1e5 frames over a 20k-light base varying [image]", "batch", many_lights)

    def vary(n):
        def build(d):
            open(os.path.join(d, "base.toml"), "w").write("[[objects]]\nmesh = \"sphere\"\n" + LIGHT)
            entries = "".join(f'[[sweep.vary]]\nkey = "materials.m{i}.shininess"\nvalues = [{i}]\n'
                              for i in range(n))
            open(os.path.join(d, "s.toml"), "w").write(
                '[sweep]\nbase = "base.toml"\nframes = 1\n' + entries)
            return ["batch", "s.toml", "--out", "{out}"]
        return build
    for n in (5000, 10000, 20000, 100000):
        add(f"sweep with {n} [[sweep.vary]] entries", "batch", vary(n))

    def groups(n):
        def build(d):
            open(os.path.join(d, "m.obj"), "w").write(obj_groups(n))
            return ["render", "m.obj", "-o", "out.png", "--size", "32x32"]
        return build
    for n in (10000, 20000, 40000):
        add(f"OBJ with {n} o groups", "obj", groups(n))

    def scene_exr(text):
        def build(d):
            open(os.path.join(d, "s.toml"), "w").write(text)
            return ["render", "s.toml", "-o", "out.exr"]
        return build
    base = "[image]\nwidth = 64\nheight = 48\n[[objects]]\nmesh = \"sphere\"\n"
    add("light colour 1e300", "finite",
        scene_exr(base + '[[lights]]\ntype = "directional"\ndirection = [0, 0, -1]\ncolor = [1e300, 1, 1]\n'))
    add("attenuation [1e-300, 0, 0]", "finite",
        scene_exr(base + '[[lights]]\ntype = "point"\nposition = [0, 0, 3]\nattenuation = [1e-300, 0, 0]\n'))

    def gltf_light(d):
        open(os.path.join(d, "m.glb"), "wb").write(light_glb([1e30, 1e30, 1e30], 1e30))
        return ["render", "m.glb", "-o", "out.exr", "--size", "64x48"]
    add("glTF light colour 1e30 x intensity 1e30", "finite", gltf_light)

    def huge_coords(d):
        open(os.path.join(d, "m.obj"), "w").write(
            "v -3e38 -3e38 0\nv 3e38 -3e38 0\nv 0 3e38 0\nf 1 2 3\n")
        return ["render", "m.obj", "-o", "out.exr", "--size", "64x48"]
    add("OBJ coordinates of +-3e38", "finite", huge_coords)

    def big_image(d):
        open(os.path.join(d, "s.toml"), "w").write(
            "[image]\nwidth = 16384\nheight = 16384\nsamples = 4\nformat = \"rgba32f\"\n"
            "[[objects]]\nmesh = \"sphere\"\n" + LIGHT)
        return ["render", "s.toml", "-o", "out.exr"]
    add("16384^2 image at 4x MSAA", "message", big_image)

    def cycle(d):
        open(os.path.join(d, "m.glb"), "wb").write(cycle_glb(100000))
        return ["render", "m.glb", "-o", "out.png", "--size", "32x32"]
    add("glTF: 100k-node cycle", "message", cycle)

    def long_line(d):
        open(os.path.join(d, "s.toml"), "w").write("[camera]\neye = [" + "1, " * 200000 + "@]\n")
        return ["render", "s.toml", "-o", "out.png"]
    add("TOML parse error on a 0.6 MB line", "message", long_line)
    return cases

# --- running ------------------------------------------------------------------------------------

def nonfinite_in_exr(path):
    """Counts NaN and Inf among the float values of a single-part EXR of float channels, scanline or
    tiled, uncompressed, RLE or ZIP (what the image crate writes); None where there is no such file."""
    try:
        data = open(path, "rb").read()
    except OSError:
        return None
    tiled = bool(data[5] & 0x02)
    at = 8
    channels, compression, window, tile = 0, None, None, None
    while data[at] != 0:
        end = data.index(b"\0", at); name = data[at:end].decode(); at = end + 1
        end = data.index(b"\0", at); at = end + 1
        size = struct.unpack_from("<i", data, at)[0]; at += 4
        value = data[at:at + size]; at += size
        if name == "channels":
            v = 0
            while value[v] != 0:
                v = value.index(b"\0", v) + 1
                if struct.unpack_from("<i", value, v)[0] != 2:
                    return None
                v += 16
                channels += 1
        elif name == "compression":
            compression = value[0]
        elif name == "dataWindow":
            window = struct.unpack("<4i", value)
        elif name == "tiles":
            tile = struct.unpack_from("<II", value)
    at += 1
    if compression not in (0, 1, 2, 3) or window is None or (tiled and tile is None):
        return None
    x0, y0, x1, y1 = window
    width, height = x1 - x0 + 1, y1 - y0 + 1
    if tiled:
        tw, th = tile
        chunks = ((width + tw - 1) // tw) * ((height + th - 1) // th)
    else:
        lines = {0: 1, 1: 1, 2: 1, 3: 16}[compression]
        chunks = (height + lines - 1) // lines
    offsets = struct.unpack_from(f"<{chunks}Q", data, at)
    bad = 0
    for off in offsets:
        if tiled:
            tx, ty = struct.unpack_from("<2i", data, off)
            size = struct.unpack_from("<I", data, off + 16)[0]
            payload = data[off + 20:off + 20 + size]
            w = min(tw, width - tx * tw)
            h = min(th, height - ty * th)
        else:
            y, size = struct.unpack_from("<iI", data, off)
            payload = data[off + 8:off + 8 + size]
            w, h = width, min(lines, y1 - y + 1)
        expect = w * h * channels * 4
        if compression != 0 and size < expect:
            if compression == 1:
                raw, i = bytearray(), 0
                while i < len(payload):
                    count = struct.unpack_from("b", payload, i)[0]; i += 1
                    if count < 0:
                        raw += payload[i:i - count]; i -= count
                    else:
                        raw += payload[i:i + 1] * (count + 1); i += 1
            else:
                raw = bytearray(zlib.decompress(payload))
            # Undo the predictor and the split into two halves.
            for i in range(1, len(raw)):
                raw[i] = (raw[i - 1] + raw[i] - 128) & 0xFF
            half = (len(raw) + 1) // 2
            out = bytearray(len(raw))
            out[0::2] = raw[:half]
            out[1::2] = raw[half:]
            payload = bytes(out)
        for (value,) in struct.iter_unpack("<f", payload[:expect - expect % 4]):
            if value != value or value in (float("inf"), float("-inf")):
                bad += 1
    return bad

def any_image(d):
    for root, _, files in os.walk(d):
        if any(f.endswith((".png", ".exr")) and not f.startswith(".") for f in files):
            return True
    return False

def group_hwm_kib(pid):
    """The largest VmHWM among the process `pid` and its children (GNU time runs illum)."""
    best, todo = 0, [pid]
    while todo:
        p = todo.pop()
        try:
            for line in open(f"/proc/{p}/status"):
                if line.startswith("VmHWM:"):
                    best = max(best, int(line.split()[1]))
            for task in os.listdir(f"/proc/{p}/task"):
                todo += [int(c) for c in open(f"/proc/{p}/task/{task}/children").read().split()]
        except (OSError, ValueError):
            pass
    return best

def run_case(illum, name, build, timeout, limit_gb):
    d = tempfile.mkdtemp(prefix="illum-case-")
    try:
        out = os.path.join(d, "out")
        argv = [a.replace("{out}", out) for a in build(d)]
        stats = os.path.join(d, ".time")
        cmd = ["/usr/bin/time", "-o", stats, "-f", "%M", illum] + argv
        limit = limit_gb << 30
        def cap():
            import resource
            resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
        start = time.monotonic()
        # Its own process group, so that a case past its time is ended whole, by the group's id.
        errors = open(os.path.join(d, ".stderr"), "wb")
        p = subprocess.Popen(cmd, cwd=d, stdout=subprocess.DEVNULL, stderr=errors,
                             preexec_fn=cap, start_new_session=True)
        first_image, peak_kib = None, 0
        while p.poll() is None and time.monotonic() - start < timeout:
            time.sleep(0.05)
            if first_image is None and any_image(d):
                first_image = time.monotonic() - start
            peak_kib = max(peak_kib, group_hwm_kib(p.pid))
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
            status = "timeout"
        else:
            status = str(p.returncode)
        errors.close()
        message = open(os.path.join(d, ".stderr"), "rb").read().decode(errors="replace")
        seconds = time.monotonic() - start
        try:
            rss = int(open(stats).read().split()[-1]) // 1024
        except (OSError, ValueError, IndexError):
            # Killed at the limit: the largest peak seen while it ran.
            rss = peak_kib // 1024 if peak_kib else None
        outputs = 0
        for root, _, files in os.walk(d):
            outputs += sum(1 for f in files if f.endswith((".png", ".exr")) and not f.startswith("."))
        nonfinite = nonfinite_in_exr(os.path.join(d, "out.exr"))
        lines = [l for l in message.splitlines() if l.strip() and not l.startswith("Command ")]
        errors = [l for l in lines if l.startswith("error")]
        shown = (errors or lines or [""])[0]
        return status, seconds, rss, outputs, first_image, nonfinite, len(message), shown
    finally:
        shutil.rmtree(d, ignore_errors=True)

def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--illum", required=True)
    parser.add_argument("--only", nargs="*", default=[])
    parser.add_argument("--timeout", type=float, default=60)
    parser.add_argument("--memory-gb", type=int, default=6)
    args = parser.parse_args()
    illum = os.path.abspath(args.illum)
    print("| case | exit | s | peak RSS MiB | images | first image s | non-finite | message bytes | message |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, klass, build in case_list():
        if args.only and not any(o in name for o in args.only):
            continue
        status, seconds, rss, outputs, first, nonfinite, length, shown = run_case(
            illum, name, build, args.timeout, args.memory_gb)
        shown = shown.replace("|", "\\|")
        if len(shown) > 200:
            shown = shown[:200] + "…"
        print(f"| {name} | {status} | {seconds:.1f} | {rss if rss is not None else '?'} | {outputs} | "
              f"{'' if first is None else f'{first:.1f}'} | {'' if nonfinite is None else nonfinite} | "
              f"{length} | {shown} |", flush=True)

if __name__ == "__main__":
    main()
