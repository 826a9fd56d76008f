#!/usr/bin/env python3
"""Parallel efficiency at N threads: the same frame rendered with one thread and with N, in turn,
so that a noisy machine slows both alike; efficiency = T1 / (N * TN) of the medians.

  bench/parallel_efficiency.py TILECAST [--baseline OLD_TILECAST] [--rounds 9] [--repeat 5]
                               [--threads 2] [--spin] [--data ../shared/data]

Cases: the CT head (a phantom without the data), 512x512, ct-bone, one-shot (--levels 1) and the
default progressive frame (5 levels, tile 16), for the default flow graph and the other two
schedulers. Each run renders two warm-up frames and --repeat timed ones (render_ms: request to last
tile, set-up included) and contributes their median. With --baseline, that build's flow graph is
measured in the same rounds, interleaved with this one's. With --spin, a process spins on registers
during every one-thread run, so that no core idles there either (on a VM an idle core can slow the
busy one).
"""
import argparse
import os
import statistics
import subprocess
import sys

from bench_common import DEFAULT_DATA, SPIN, ct_head_or_phantom, frame_ms, machine_line, render_stats


def render_ms(binary, args, repeat):
    return frame_ms(render_stats(binary, args, repeat))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("tilecast")
    ap.add_argument("--baseline")
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--spin", action="store_true")
    ap.add_argument("--data", default=DEFAULT_DATA)
    o = ap.parse_args()
    volume = ct_head_or_phantom(o.data)
    print(machine_line())
    print(f"volume {volume}, 512x512, ct-bone; {o.rounds} rounds, 1 and {o.threads} threads in turn, "
          f"each run the median of {o.repeat} frames after two warm-ups"
          + ("; a spinner on the other core during the one-thread runs" if o.spin else "") + "\n")
    cases = []
    for levels, name in (("1", "one-shot"), ("5", "progressive, 5 levels")):
        for scheduler in ("flowgraph", "levels", "queues"):
            cases.append((f"{name}, {scheduler}", o.tilecast, [volume, "--size", "512x512", "--tf", "ct-bone",
                                                               "--levels", levels, "--scheduler", scheduler]))
        if o.baseline:
            cases.append((f"{name}, flowgraph (baseline)", o.baseline,
                          [volume, "--size", "512x512", "--tf", "ct-bone", "--levels", levels]))
    times = {name: ([], []) for name, _, _ in cases}
    for _ in range(o.rounds):
        for name, binary, args in cases:
            spinner = subprocess.Popen([sys.executable, "-c", SPIN]) if o.spin else None
            try:
                times[name][0].append(render_ms(binary, args + ["--threads", "1"], o.repeat))
            finally:
                if spinner:
                    spinner.kill()
                    spinner.wait()
            times[name][1].append(render_ms(binary, args + ["--threads", str(o.threads)], o.repeat))
    print(f"| case | 1 thread ms | {o.threads} threads ms | efficiency | per-round efficiency, min–max |")
    print("|---|---|---|---|---|")
    for name, _, _ in cases:
        one, many = times[name]
        per_round = [a / (o.threads * b) for a, b in zip(one, many)]
        print(f"| {name} | {statistics.median(one):.1f} | {statistics.median(many):.1f} | "
              f"{100 * statistics.median(one) / (o.threads * statistics.median(many)):.1f} % | "
              f"{100 * min(per_round):.1f}–{100 * max(per_round):.1f} % |")
    print(f"\nload at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
