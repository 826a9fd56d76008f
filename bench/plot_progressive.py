#!/usr/bin/python3
"""Plots of the granularity sweep of tilecast_bench_progressive.

Usage: /usr/bin/python3 bench/plot_progressive.py GRANULARITY_CSV [OUTPUT_DIR]

Writes into OUTPUT_DIR (default docs/plots/ beside this script's repo):
  progressive_total.png     full-frame time vs tile size, per scheduler and thread count
  progressive_response.png  time to level 0, 25% and 30% of the pixels vs tile size
  progressive_overhead.png  scheduling overhead (time outside tile-level tasks) vs tile size
One column of panels per data set. The output depends only on the CSV (no dates, fixed
metadata), so rerunning on the same CSV gives the same files.
"""

import csv
import os
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

SCHEDULERS = ["flowgraph", "queues", "levels"]
COLOURS = {"flowgraph": "tab:blue", "queues": "tab:orange", "levels": "tab:green"}
STYLES = {1: "--", 2: "-"}
MARKERS = {"level0_ms": "o", "t25_ms": "s", "t30_ms": "^"}
SAVE = {"dpi": 110, "metadata": {"Software": None}}  # no version string: identical bytes on rerun


def read_rows(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for key in ("tile", "levels", "threads", "reps"):
            r[key] = int(r[key])
        for key in ("total_ms", "level0_ms", "t25_ms", "t30_ms", "overhead"):
            r[key] = float(r[key])
    return rows


def series(rows, dataset, scheduler, threads, field):
    pts = sorted((r["tile"], r[field]) for r in rows
                 if r["dataset"] == dataset and r["scheduler"] == scheduler and r["threads"] == threads)
    return [p[0] for p in pts], [p[1] for p in pts]


def datasets_of(rows):
    seen = []
    for r in rows:
        if r["dataset"] not in seen:
            seen.append(r["dataset"])
    return seen


def tile_axis(ax, rows):
    tiles = sorted({r["tile"] for r in rows})
    ax.set_xscale("log", base=2)
    ax.set_xticks(tiles)
    ax.set_xticklabels([str(t) for t in tiles])
    ax.set_xlabel("tile size (pixels; levels = log2(tile) + 1)")
    ax.grid(True, which="major", alpha=0.3)


def preset_of(rows, dataset):
    return next(r["preset"] for r in rows if r["dataset"] == dataset)


def plot_by_tile(rows, out, field, scale, ylabel, title, filename):
    """One panel per data set: `field` (times `scale`) against the tile size, per scheduler and
    thread count, from zero up."""
    names = datasets_of(rows)
    fig, axes = plt.subplots(1, len(names), figsize=(5.5 * len(names), 4.2), squeeze=False)
    for ax, ds in zip(axes[0], names):
        for s in SCHEDULERS:
            for t in (1, 2):
                x, y = series(rows, ds, s, t, field)
                if x:
                    ax.plot(x, [scale * v for v in y], STYLES[t], marker="o", color=COLOURS[s], label=f"{s}, {t} thr")
        tile_axis(ax, rows)
        ax.set_ylim(bottom=0)
        ax.set_ylabel(ylabel)
        ax.set_title(title(ds))
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, filename), **SAVE)
    plt.close(fig)


def plot_total(rows, out):
    plot_by_tile(rows, out, "total_ms", 1, "full frame (ms, median)",
                 lambda ds: f"{ds} ({preset_of(rows, ds)}), 512x512", "progressive_total.png")


def plot_response(rows, out):
    names = datasets_of(rows)
    fig, axes = plt.subplots(2, len(names), figsize=(5.5 * len(names), 8), squeeze=False)
    labels = {"level0_ms": "level 0", "t25_ms": "25% px", "t30_ms": "30% px"}
    for col, ds in enumerate(names):
        for row, t in enumerate((1, 2)):
            ax = axes[row][col]
            for s in SCHEDULERS:
                for field in ("level0_ms", "t25_ms", "t30_ms"):
                    x, y = series(rows, ds, s, t, field)
                    if x:
                        ax.plot(x, y, "-", marker=MARKERS[field], color=COLOURS[s], label=f"{s}: {labels[field]}")
            tile_axis(ax, rows)
            ax.set_yscale("log")
            ax.set_ylabel("ms since the request (median)")
            ax.set_title(f"{ds}, {t} thread{'s' if t > 1 else ''}")
            ax.legend(fontsize=7, ncol=3)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "progressive_response.png"), **SAVE)
    plt.close(fig)


def plot_overhead(rows, out):
    plot_by_tile(rows, out, "overhead", 100, "time outside tile-level tasks (% of threads x frame)",
                 lambda ds: f"{ds}: scheduling overhead", "progressive_overhead.png")


def main(argv):
    if len(argv) < 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = argv[2] if len(argv) > 2 else os.path.join(repo, "docs", "plots")
    os.makedirs(out, exist_ok=True)
    plt.rcParams["svg.hashsalt"] = "tilecast"
    rows = read_rows(argv[1])
    plot_total(rows, out)
    plot_response(rows, out)
    plot_overhead(rows, out)
    for name in ("progressive_total.png", "progressive_response.png", "progressive_overhead.png"):
        print(os.path.join(out, name))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
