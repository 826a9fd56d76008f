#!/usr/bin/env python3
"""Times `tilecast render` of two builds side by side: the same views, run in turn (A, B, A, B, ...)
so that a noisy, shared machine slows both alike. Reads render_ms from each run's --stats line
(the engine's request-to-last-tile time, without loading) and prints, per case, the medians and
the ratio B/A of the medians.

  bench/interleave_render.py OLD_TILECAST NEW_TILECAST [--rounds 9] [--repeat 0] [--data ../shared/data]
                             [--case 'NAME=RENDER ARGS' ...]

With --repeat N each run renders two warm-up frames and N timed ones (a session's steady state, the
volume's derived data built) and contributes the median of those N. --case (repeatable) times
the given render arguments instead of the built-in cases; the samples of both builds are printed
too, so a change that should take the same samples shows that it does.
"""
import argparse
import json
import os
import platform
import shlex
import statistics
import subprocess


def cases(data):
    head = os.path.join(data, "ct-head/CThead_256x256x113_int16_BE.raw.nhdr")
    volume = head if os.path.exists(head) else "phantom:shepp-logan:256"
    common = [volume, "--size", "512x512", "--threads", "2"]
    return volume, [
        ("ct-bone, one-shot", common + ["--tf", "ct-bone"]),
        ("ct-glass, one-shot", common + ["--tf", "ct-glass"]),
        ("ct-bone unshaded", common + ["--tf", "ct-bone", "--shade", "off"]),
        ("mip", common + ["--mode", "mip"]),
        ("ct-bone, 5 levels, flowgraph", common + ["--tf", "ct-bone", "--levels", "5"]),
        ("ct-bone, blocked 8", common + ["--tf", "ct-bone", "--layout", "blocked", "--block-size", "8"]),
    ]


def render_ms(binary, args, repeat):
    extra = ["--repeat", str(repeat)] if repeat > 0 else []
    out = subprocess.run([binary, "render", *args, *extra, "--stats", "-q", "-o", "/tmp/interleave.png"],
                         check=True, capture_output=True, text=True).stdout
    stats = json.loads(out.strip().splitlines()[-1])
    ms = statistics.median(stats["render_ms_runs"]) if repeat > 0 else stats["render_ms"]
    return ms, stats.get("samples"), stats.get("setup_ms", float("nan"))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--repeat", type=int, default=0, help="timed frames per run after two warm-up ones")
    ap.add_argument("--data", default=os.path.join(os.path.dirname(__file__), "../../shared/data"))
    ap.add_argument("--case", action="append", default=[], metavar="NAME=ARGS",
                    help="render arguments to time instead of the built-in cases (repeatable)")
    o = ap.parse_args()
    volume, todo = cases(o.data)
    if o.case:
        todo = [(c.split("=", 1)[0], shlex.split(c.split("=", 1)[1])) for c in o.case]
        volume = "as given"
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    print(f"machine: {cpu}, {os.cpu_count()} cores, {platform.system()}; 2 render threads; volume {volume}")
    frames = f", each the median of {o.repeat} frames after two warm-ups" if o.repeat > 0 else ""
    print(f"{o.rounds} rounds, interleaved A/B; medians of render_ms{frames}\n")
    print("(set-up: the last frame's setup_ms, the part of render_ms before the first tile: planning, the"
          " quality check, tables)\n")
    print("| case | A ms | B ms | B/A | set-up A ms | set-up B ms | samples A | samples B |\n"
          "|---|---|---|---|---|---|---|---|")
    for name, args in todo:
        a, b, ua, ub = [], [], [], []
        for _ in range(o.rounds):
            ta, sa, pa = render_ms(o.old, args, o.repeat)
            tb, sb, pb = render_ms(o.new, args, o.repeat)
            a.append(ta)
            b.append(tb)
            ua.append(pa)
            ub.append(pb)
        ma, mb = statistics.median(a), statistics.median(b)
        print(f"| {name} | {ma:.1f} | {mb:.1f} | {mb / ma:.3f} | {statistics.median(ua):.1f} | "
              f"{statistics.median(ub):.1f} | {sa} | {sb} |", flush=True)


if __name__ == "__main__":
    main()
