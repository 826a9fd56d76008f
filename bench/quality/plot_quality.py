#!/usr/bin/env python3
"""Plots measured against target PSNR from bench/quality/run_quality.py's CSV: one point per scene
and target, the line measured = target and the acceptance line target - 0.5 dB.

  /usr/bin/python3 bench/quality/plot_quality.py docs/benchmarks/quality/quality.csv docs/plots/quality_control.png
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 (after choosing the non-interactive back end)


def main():
    rows = list(csv.DictReader(open(sys.argv[1])))
    fig, ax = plt.subplots(figsize=(6.5, 5))
    peer = [r for r in rows if not r["scene"].startswith("procedural")]
    proc = [r for r in rows if r["scene"].startswith("procedural")]
    for subset, label, marker in ((peer, "peer scenes", "o"), (proc, "procedural steep scenes", "^")):
        ax.scatter([float(r["target_db"]) for r in subset], [float(r["measured_db"]) for r in subset],
                   s=18, marker=marker, alpha=0.7, label=f"{label} ({len(subset)})")
    lo, hi = 28, 66
    ax.plot([lo, hi], [lo, hi], "k-", lw=0.8, label="measured = target")
    ax.plot([lo, hi], [lo - 0.5, hi - 0.5], "r--", lw=0.8, label="target − 0.5 dB (acceptance)")
    ax.set_xlim(lo, 57)
    ax.set_ylim(lo, hi)
    ax.set_xlabel("--quality target (dB)")
    ax.set_ylabel("measured PSNR against --reference (dB, whole image)")
    ax.set_title("Quality control: measured against target, 256×256")
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)


if __name__ == "__main__":
    main()
