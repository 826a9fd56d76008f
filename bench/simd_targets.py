#!/usr/bin/env python3
"""Times `tilecast render` on each SIMD target (TILECAST_SIMD) side by side: per round every target
once, in turn, so that a noisy machine slows all alike. Prints per case and target the median
render_ms, the samples, ns per sample per thread, and the speed-up over the scalar code, as a
markdown table (BENCHMARKS §9).

  bench/simd_targets.py build/tools/tilecast/tilecast [--rounds 7] [--repeat 3] [--threads 1,2]
      [--targets scalar,avx2,avx3] [--data ../shared/data]

Each run renders a warm-up frame and --repeat timed ones and contributes their median.
"""
import argparse
import os
import statistics

import bench_common


def cases(data):
    head = bench_common.ct_head_or_phantom(data)
    engine = os.path.join(data, "engine/engine_256x256x128_uint8.nhdr")
    out = [
        ("CT head, ct-glass, shaded, 1-voxel step, no termination", [head, "--tf", "ct-glass", "--step", "1", "--ert", "1"]),
        ("CT head, ct-glass, unshaded, 1-voxel step, no termination",
         [head, "--tf", "ct-glass", "--shade", "off", "--step", "1", "--ert", "1"]),
        ("CT head, ct-bone, shaded (defaults)", [head, "--tf", "ct-bone"]),
        ("CT head, ct-glass, shaded (defaults)", [head, "--tf", "ct-glass"]),
    ]
    if os.path.exists(engine):
        out.append(("engine, default TF, shaded (defaults)", [engine]))
    return out


def run(binary, target, args, threads, repeat):
    stats = bench_common.render_stats(binary, [*args, "--size", "512x512", "--threads", str(threads)], repeat,
                                      env=dict(os.environ, TILECAST_SIMD=target))
    return bench_common.frame_ms(stats), stats["samples"]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("tilecast")
    p.add_argument("--rounds", type=int, default=7)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--threads", default="1,2")
    p.add_argument("--targets", default="scalar,avx2,avx3")
    p.add_argument("--data", default=bench_common.DEFAULT_DATA)
    a = p.parse_args()
    targets = a.targets.split(",")
    print(bench_common.machine_line())
    print(f"{a.rounds} interleaved rounds, each run the median of {a.repeat} frames after two warm-ups; 512x512")
    print()
    print("| scene | threads | " + " | ".join(f"{t} ms" for t in targets) + " | samples | "
          + " | ".join(f"{t} ns/sample" for t in targets) + " | " + " | ".join(f"{t} ×" for t in targets[1:]) + " |")
    print("|---" * (3 + 2 * len(targets) + len(targets) - 1) + "|")
    for name, args in cases(a.data):
        for threads in [int(t) for t in a.threads.split(",")]:
            times = {t: [] for t in targets}
            samples = {}
            for _ in range(a.rounds):
                for t in targets:
                    ms, n = run(a.tilecast, t, args, threads, a.repeat)
                    times[t].append(ms)
                    samples.setdefault(t, n)
            if len(set(samples.values())) != 1:
                raise SystemExit(f"{name}: the targets took different sample counts {samples}")
            med = {t: statistics.median(times[t]) for t in targets}
            n = samples[targets[0]]
            ns = {t: med[t] * 1e6 * threads / n for t in targets}
            print(f"| {name} | {threads} | " + " | ".join(f"{med[t]:.1f}" for t in targets) + f" | {n / 1e6:.2f} M | "
                  + " | ".join(f"{ns[t]:.1f}" for t in targets) + " | "
                  + " | ".join(f"{med[targets[0]] / med[t]:.2f}" for t in targets[1:]) + " |", flush=True)
    print(f"\nload at the end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
