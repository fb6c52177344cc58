#!/usr/bin/env python3
"""Writes the many-lights scenes of docs/culling.md ("Sparse and dense lights", issue 23).

  python3 scripts/sparse-lights.py     # rewrites docs/perf-scenes/{sparse,dense}-*.toml

- sparse-1024.toml: 1024 strongly attenuated point and spot lights (k_q 300 to 900) scattered
  over a 50 x 50 plane, 0.1 to 0.6 above it, at 800x600 (the scene of issue 23);
- sparse-1.toml: the same plane and camera, lit by the first of those lights only;
- dense-1024.toml: 1024 weak point and spot lights high above a smaller plane, each lighting
  every visible pixel (the overlapping case);
- dense-1.toml: the same plane, lit by one of them.
Deterministic: Python's random with a fixed seed.
"""
import math
import os
import random

HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "docs", "perf-scenes")

SPARSE_HEAD = """[image]
width = 800
height = 600
[camera]
eye = [0, 21, 21]
target = [0, 0, -2]
near = 0.1
[materials.matte]
diffuse = [0.6, 0.5, 0.4]
specular = [0.2, 0.2, 0.2]
shininess = 16
[[objects]]
mesh = "plane"
material = "matte"
scale = [25, 1, 25]
"""

DENSE_HEAD = """[image]
width = 800
height = 600
[camera]
eye = [0, 6, 7]
target = [0, 0, 0]
near = 0.1
[shading]
ambient = [0.02, 0.02, 0.02]
[materials.matte]
diffuse = [0.6, 0.5, 0.4]
specular = [0.2, 0.2, 0.2]
shininess = 16
[[objects]]
mesh = "plane"
material = "matte"
scale = [6, 1, 6]
"""


def f(x):
    return f"{x:.6f}"


def vec(v):
    return "[" + ", ".join(f(x) for x in v) + "]"


def sparse_lights(rng, count):
    out = []
    for i in range(count):
        spot = i % 2 == 1
        color = [rng.uniform(0.02, 0.12) for _ in range(3)]
        position = [rng.uniform(-25, 25), rng.uniform(0.1, 0.6), rng.uniform(-25, 25)]
        attenuation = [1, rng.uniform(0, 4), rng.uniform(300, 900)]
        text = "[[lights]]\n"
        if spot:
            direction = [rng.uniform(-0.5, 0.5), -1, rng.uniform(-0.5, 0.5)]
            text += 'type = "spot"\n'
            text += f"direction = {vec(direction)}\n"
            text += f"cutoff = {f(rng.uniform(15, 70))}\n"
            text += f"exponent = {rng.randrange(0, 16)}\n"
        else:
            text += 'type = "point"\n'
        text += f"position = {vec(position)}\ncolor = {vec(color)}\nattenuation = {vec(attenuation)}\n"
        out.append(text)
    return out


def dense_lights(rng, count):
    # High above the plane (8 to 12 units), colours summing to about 0.5 over the 1024, wide cones
    # pointing down: every light reaches every visible pixel.
    out = []
    share = 0.5 / count
    for i in range(count):
        spot = i % 2 == 1
        color = [share * rng.uniform(0.5, 1.5) * 100 for _ in range(3)]
        r = 4 * math.sqrt(rng.random())
        a = rng.uniform(0, 2 * math.pi)
        position = [r * math.cos(a), rng.uniform(8, 12), r * math.sin(a)]
        attenuation = [1, rng.uniform(0, 0.5), rng.uniform(0.5, 1.5)]
        text = "[[lights]]\n"
        if spot:
            direction = [rng.uniform(-0.1, 0.1), -1, rng.uniform(-0.1, 0.1)]
            text += 'type = "spot"\n'
            text += f"direction = {vec(direction)}\n"
            text += f"cutoff = {f(rng.uniform(60, 80))}\n"
            text += f"exponent = {rng.randrange(0, 4)}\n"
        else:
            text += 'type = "point"\n'
        text += f"position = {vec(position)}\ncolor = {vec(color)}\nattenuation = {vec(attenuation)}\n"
        out.append(text)
    return out


def write(name, comment, head, lights):
    with open(os.path.join(HERE, name), "w") as out:
        out.write(comment + head + "".join(lights))


def main():
    sparse = sparse_lights(random.Random(23), 1024)
    note = "# docs/culling.md, \"Sparse and dense lights\" (issue 23); written by scripts/sparse-lights.py.\n"
    write("sparse-1024.toml", note + "# 1024 strongly attenuated point and spot lights over a 50 x 50 plane.\n",
          SPARSE_HEAD, sparse)
    write("sparse-1.toml", note + "# sparse-1024.toml's plane lit by its first light only.\n",
          SPARSE_HEAD, sparse[:1])
    dense = dense_lights(random.Random(24), 1024)
    write("dense-1024.toml", note + "# 1024 weak point and spot lights, each reaching every visible pixel.\n",
          DENSE_HEAD, dense)
    write("dense-1.toml", note + "# dense-1024.toml's plane lit by its first light only.\n", DENSE_HEAD, dense[:1])


if __name__ == "__main__":
    main()
