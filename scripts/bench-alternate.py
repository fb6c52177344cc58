#!/usr/bin/env python3
"""Alternated rounds of `illum bench --timing-only`: builds against builds, scenes against scenes.

  python3 scripts/bench-alternate.py --rounds 5 --bin main=/tmp/illum-main --bin new=target/release/illum \
      --case docs/perf-scenes/sparse-1024.toml:as-given --case docs/perf-scenes/sparse-1.toml:as-given

Each round runs every (case, build) once, in that order, so slow spells of a shared machine fall on
all of them alike. Prints each round's medians (ms per frame, one frame at a time), the median over
the rounds, the medians of the per-round ratios of every case to the first case with its variant (same build)
and to the same case of the first build, and the load average before and after.
"""
import argparse
import os
import re
import statistics
import subprocess


def bench(binary, scene, variant, frames, warmup):
    out = subprocess.run(
        [binary, "bench", scene, "--variant", variant, "--timing-only",
         "--frames", str(frames), "--warmup", str(warmup)],
        check=True, capture_output=True, text=True).stdout
    rows = [line for line in out.splitlines() if line.startswith("| ") and "median" not in line
            and not line.startswith("|---")]
    if len(rows) != 1:
        raise SystemExit(f"{binary} {scene} {variant}: expected one row, got {rows}")
    return float(re.split(r"\s*\|\s*", rows[0])[2])


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--frames", type=int, default=100)
    parser.add_argument("--warmup", type=int, default=10)
    parser.add_argument("--bin", action="append", required=True, help="NAME=PATH")
    parser.add_argument("--case", action="append", required=True, help="SCENE:VARIANT")
    args = parser.parse_args()
    bins = [b.split("=", 1) for b in args.bin]
    cases = [c.rsplit(":", 1) for c in args.case]
    print("load average before:", " ".join(f"{x:.2f}" for x in os.getloadavg()))
    times = {}
    for r in range(args.rounds):
        for scene, variant in cases:
            for name, path in bins:
                t = bench(path, scene, variant, args.frames, args.warmup)
                times.setdefault((name, scene, variant), []).append(t)
        print(f"round {r + 1}: " + ", ".join(
            f"{name} {os.path.basename(scene)} {variant} {times[(name, scene, variant)][-1]:.2f}"
            for scene, variant in cases for name, _ in bins), flush=True)
    print("load average after:", " ".join(f"{x:.2f}" for x in os.getloadavg()))
    print("\n| build | scene | variant | median ms | rounds | / first case, same variant | / first build |")
    print("|---|---|---|---:|---|---:|---:|")
    for scene, variant in cases:
        first = next(c for c in cases if c[1] == variant)
        for name, _ in bins:
            ts = times[(name, scene, variant)]
            base = times[(name, first[0], first[1])]
            ratio = statistics.median(t / b for t, b in zip(ts, base))
            other = times[(bins[0][0], scene, variant)]
            by_build = statistics.median(t / b for t, b in zip(ts, other))
            print(f"| {name} | {os.path.basename(scene)} | {variant} | {statistics.median(ts):.2f} | "
                  f"{' '.join(f'{t:.2f}' for t in ts)} | {ratio:.2f} | {by_build:.2f} |")


if __name__ == "__main__":
    main()
