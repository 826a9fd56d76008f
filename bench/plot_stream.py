#!/usr/bin/env python3
"""Plots of tilecast_bench_stream's CSV output (Debian's python3 with matplotlib).

usage: plot_stream.py PREFIX OUTDIR
Reads PREFIX-curves.csv and PREFIX-response.csv; writes OUTDIR/stream_pixels_vs_time.png (the
fraction of the image on screen against time after the camera change, overlapped vs one packet, one
panel per link: the paper's Figures 7 and 8) and OUTDIR/stream_response.png.
"""
import csv
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(prefix, outdir):
    curves = defaultdict(list)
    with open(prefix + "-curves.csv") as f:
        for row in csv.DictReader(f):
            curves[(row["link"], row["mode"])].append((float(row["ms"]), float(row["fraction"])))
    links = []
    for link, _ in curves:
        if link not in links:
            links.append(link)
    fig, axes = plt.subplots(1, len(links), figsize=(4.2 * len(links), 3.6), squeeze=False)
    for ax, link in zip(axes[0], links):
        for mode, style in (("overlapped", "-"), ("one-packet", "--")):
            pts = sorted(curves.get((link, mode), []))
            if not pts:
                continue
            xs = [0.0] + [p[0] / 1000 for p in pts]
            ys = [0.0] + [100 * p[1] for p in pts]
            ax.step(xs, ys, style, where="post", label=mode)
        ax.axhline(30, color="grey", lw=0.5)
        ax.set_title(link)
        ax.set_xlabel("seconds after the camera change")
        ax.set_ylabel("% of pixels displayed")
        ax.set_ylim(0, 102)
        ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(outdir + "/stream_pixels_vs_time.png", dpi=110)

    rows = list(csv.DictReader(open(prefix + "-response.csv")))
    fig, ax = plt.subplots(figsize=(7, 3.8))
    labels, first, p30, complete = [], [], [], []
    for r in rows:
        if r["viewers"] != "1":
            continue
        labels.append(f'{r["link"]}\n{r["mode"]}')
        first.append(float(r["first_ms"]) / 1000)
        p30.append(float(r["p30_ms"]) / 1000)
        complete.append(float(r["complete_ms"]) / 1000)
    x = range(len(labels))
    ax.bar([i - 0.27 for i in x], first, 0.27, label="first pixel")
    ax.bar(list(x), p30, 0.27, label="30 % of pixels")
    ax.bar([i + 0.27 for i in x], complete, 0.27, label="complete")
    ax.set_xticks(list(x))
    ax.set_xticklabels(labels, fontsize=7)
    ax.set_yscale("log")
    ax.set_ylabel("seconds (log)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(outdir + "/stream_response.png", dpi=110)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
