#!/usr/bin/env python3
"""Simulated speed-up per scheduler (from `tilecast simulate --csv`), Debian's python3 + matplotlib.

usage: plot_simulation.py OUT.png LABEL=SIM.csv [LABEL=SIM.csv ...]
One panel of speed-up against processors per CSV (e.g. one per tile size), with linear speed-up and
the paper's 96.5 % of linear at 63 processors marked.
"""
import csv
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(out, inputs):
    fig, axes = plt.subplots(1, len(inputs), figsize=(4.6 * len(inputs), 4), squeeze=False)
    for ax, spec in zip(axes[0], inputs):
        label, path = spec.split("=", 1)
        rows = defaultdict(list)
        for r in csv.DictReader(open(path)):
            rows[r["policy"].split()[0]].append((int(r["processors"]), float(r["speedup"])))
        top = max(p for pts in rows.values() for p, _ in pts)
        ax.plot([1, top], [1, top], color="grey", lw=0.8, label="linear")
        for policy, pts in sorted(rows.items()):
            pts.sort()
            ax.plot([p for p, _ in pts], [s for _, s in pts], marker="o", ms=3, label=policy)
        ax.plot([63], [0.965 * 63], "k*", ms=9, label="paper: 96.5% at 63")
        ax.set_title(label)
        ax.set_xlabel("virtual processors")
        ax.set_ylabel("simulated speed-up")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2:])
