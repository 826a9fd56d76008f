#!/usr/bin/env python3
"""Fits the per-task costs of `tilecast simulate` to measured frames, and checks the model's
prediction for the threads the machine has against the measured run, for each scheduler.

  bench/fit_schedule_model.py TILECAST [--rounds 7] [--data ../shared/data] [--threads 2]

Each round renders the same frame (CT head, or a phantom without the data; 512x512, 5 levels,
tile 16) with each scheduler, with one thread and with --threads N, in turn, each with --trace.
From a trace: the tile phase is the first tile-level's start to the last one's end, and the
one-thread run's scheduling cost per task is (phase - summed tile-level cost) / tasks; its median
is the model's per-task cost of that scheduler (flowGraphTaskUs, queuePopUs, counterTakeUs).
Then `tilecast simulate` replays every N-thread trace on N virtual processors with the model as
built, and the script prints the predicted against the measured phase, and how much more the
same tile-levels cost when N threads run at once than when one does (caches, memory, the VM). Fixed inputs, no
randomness; the machine and the load average (which lags) are printed.
"""
import argparse
import csv
import json
import os
import statistics
import subprocess
import tempfile

from bench_common import DEFAULT_DATA, ct_head_or_phantom, machine_line


def tile_levels(trace_file):
    events = json.load(open(trace_file))["traceEvents"]
    return [e for e in events if e.get("ph") == "X" and e.get("cat") == "tile-level"]


def phase_ms(events):
    return (max(e["ts"] + e["dur"] for e in events) - min(e["ts"] for e in events)) / 1000


def render(binary, volume, scheduler, threads, trace):
    subprocess.run([binary, "render", volume, "--size", "512x512", "--levels", "5", "--scheduler", scheduler,
                    "--threads", str(threads),
                    "--trace", trace, "-q", "-o", os.path.join(os.path.dirname(trace), "frame.png")],
                   check=True, capture_output=True)


def simulated_ms(binary, trace, procs, scheduler):
    with tempfile.NamedTemporaryFile(suffix=".csv") as out:
        subprocess.run([binary, "simulate", trace, "--procs", str(procs), "--csv", out.name], check=True,
                       capture_output=True)
        rows = [r for r in csv.DictReader(open(out.name)) if r["policy"] == scheduler]
        return float(rows[0]["makespan_ms"])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("tilecast")
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--data", default=DEFAULT_DATA)
    o = ap.parse_args()
    volume = ct_head_or_phantom(o.data)
    print(machine_line())
    print(f"volume {volume}, 512x512, 5 levels, tile 16; {o.rounds} rounds, each scheduler with 1 and "
          f"{o.threads} threads in turn\n")
    schedulers = ("flowgraph", "queues", "levels")
    per_task_us = {s: [] for s in schedulers}
    rows = {s: [] for s in schedulers}
    inflation = {s: [] for s in schedulers}
    with tempfile.TemporaryDirectory() as work:
        for i in range(o.rounds):
            for s in schedulers:
                one, many = os.path.join(work, f"{s}-one{i}.json"), os.path.join(work, f"{s}-many{i}.json")
                render(o.tilecast, volume, s, 1, one)
                render(o.tilecast, volume, s, o.threads, many)
                ev, ev_many = tile_levels(one), tile_levels(many)
                per_task_us[s].append((phase_ms(ev) - sum(e["dur"] for e in ev) / 1000) * 1000 / len(ev))
                rows[s].append((phase_ms(ev_many), simulated_ms(o.tilecast, many, o.threads, s)))
                inflation[s].append(sum(e["dur"] for e in ev_many) / sum(e["dur"] for e in ev))
    print("| scheduler | one thread: cost per task, median (min–max) | "
          f"{o.threads}-thread tile phase, measured ms (median) | model / measured, median (worst) | "
          f"summed tile-level cost, {o.threads} threads / 1, median (min–max) |")
    print("|---|---|---|---|---|")
    for s in schedulers:
        ratios = [m / r for r, m in rows[s]]
        worst = max(ratios, key=lambda x: abs(x - 1))
        print(f"| {s} | {statistics.median(per_task_us[s]):.3f} us ({min(per_task_us[s]):.3f}–"
              f"{max(per_task_us[s]):.3f}) | {statistics.median(r for r, _ in rows[s]):.2f} | "
              f"{statistics.median(ratios):.3f} ({worst:.3f}) | {statistics.median(inflation[s]):.3f} "
              f"({min(inflation[s]):.3f}–{max(inflation[s]):.3f}) |")


if __name__ == "__main__":
    main()
