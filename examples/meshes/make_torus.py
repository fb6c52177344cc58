#!/usr/bin/env python3
"""Writes torus.obj and torus.mtl next to this script: the example mesh for examples/obj-mtl.toml.

A low-poly torus (major radius 1, tube radius 0.4, 24 x 12 quads) around the Y axis, in two materials
that alternate every three segments. Faces wind counter-clockwise seen from outside and share their
`v` lines, so the mesh is watertight (cull = "auto" culls back faces). No `vn`: illum computes smooth
area-weighted normals. Run it again after changing a parameter; the output is deterministic.
"""
import math
import os

MAJOR, MINOR = 24, 12
R, r = 1.0, 0.4
here = os.path.dirname(os.path.abspath(__file__))


def vertex(i, j):
    u = 2 * math.pi * i / MAJOR
    v = 2 * math.pi * j / MINOR
    ring = R + r * math.cos(v)
    return (ring * math.cos(u), r * math.sin(v), -ring * math.sin(u))


def index(i, j):
    return (i % MAJOR) * MINOR + (j % MINOR) + 1


def face_normal_is_outward(quad):
    a, b, c = (vertex(*q) for q in quad[:3])
    e1 = [b[k] - a[k] for k in range(3)]
    e2 = [c[k] - a[k] for k in range(3)]
    n = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]]
    # Outward: away from the nearest point of the tube's centre circle.
    cx, cy, cz = (sum(vertex(*q)[k] for q in quad) / 4 for k in range(3))
    s = R / math.hypot(cx, cz)
    out = (cx - cx * s, cy, cz - cz * s)
    return sum(n[k] * out[k] for k in range(3)) > 0


faces = {"gold": [], "jade": []}
for i in range(MAJOR):
    for j in range(MINOR):
        quad = [(i, j), (i, j + 1), (i + 1, j + 1), (i + 1, j)]
        if not face_normal_is_outward(quad):
            quad.reverse()
        assert face_normal_is_outward(quad)
        faces["gold" if (i // 3) % 2 == 0 else "jade"].append(quad)

with open(os.path.join(here, "torus.obj"), "w") as f:
    f.write("# Low-poly torus for illum's examples/obj-mtl.toml, written by make_torus.py.\n")
    f.write("mtllib torus.mtl\no torus\n")
    for i in range(MAJOR):
        for j in range(MINOR):
            # Adding 0.0 after rounding writes 0 rather than -0.
            f.write("v %.6f %.6f %.6f\n" % tuple(round(c, 6) + 0.0 for c in vertex(i, j)))
    for name, quads in faces.items():
        f.write("usemtl %s\n" % name)
        for quad in quads:
            f.write("f %s\n" % " ".join(str(index(*q)) for q in quad))

with open(os.path.join(here, "torus.mtl"), "w") as f:
    f.write("# Materials for torus.obj, written by make_torus.py.\n")
    f.write("newmtl gold\nKa 0.25 0.2 0.07\nKd 0.75 0.61 0.23\nKs 0.63 0.56 0.37\nNs 51.2\n\n")
    f.write("newmtl jade\nKa 0.135 0.2225 0.1575\nKd 0.54 0.89 0.63\nKs 0.316 0.316 0.316\nNs 12.8\n")
