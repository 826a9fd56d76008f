"""The peer benchmark's outputs: peers.csv (every number), peers.md (the table, the machine and
what was matched, to paste into docs/BENCHMARKS.md) and a bar chart."""
import csv
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 (after choosing the non-interactive back end)

RENDERERS = ("tilecast", "vtk-fp", "vtk-smart")
LABELS = {"tilecast": "Tilecast", "vtk-fp": "VTK fixed-point", "vtk-smart": "VTK smart (ray cast)"}
CSV_FIELDS = ["scene", "size", "step_mm", "tilecast_step_mm", "smart_step_mm", "iou_fp", "iou_smart"] + [
    f"{r}_{what}" for r in RENDERERS for what in ("ms", "psnr_all_db", "psnr_covered_db", "runs_ms")]


def db(value):
    return "∞" if math.isinf(value) else f"{value:.1f}"


def write_csv(rows, path):
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, CSV_FIELDS)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (" ".join(f"{v:.1f}" for v in row[k]) if k.endswith("runs_ms") else row[k])
                             for k in CSV_FIELDS})


def table(rows):
    lines = ["| scene | step mm: Tilecast / VTK-FP | Tilecast ms | VTK-FP ms | VTK-Smart ms | × vs FP | × vs Smart "
             "| PSNR Tilecast | PSNR VTK-FP | PSNR VTK-Smart | IoU FP / Smart |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        ms = [r[f"{k}_ms"] for k in RENDERERS]
        psnr = [f"{db(r[f'{k}_psnr_all_db'])} / {db(r[f'{k}_psnr_covered_db'])}" for k in RENDERERS]
        steps = f"{r['tilecast_step_mm']:.3g} / {r['step_mm']:.3g}"
        lines.append(f"| {r['scene']} ({r['size']}) | {steps} | {ms[0]:.0f} | {ms[1]:.0f} | {ms[2]:.0f} "
                     f"| {ms[1] / ms[0]:.2f} | {ms[2] / ms[0]:.2f} | {' | '.join(psnr)} "
                     f"| {r['iou_fp']:.3f} / {r['iou_smart']:.3f} |")
    return "\n".join(lines)


def write_markdown(rows, header, fairness, path):
    """fairness: (what is matched, what is not), lists of sentences."""
    text = "\n".join([
        "Medians of interleaved runs (Tilecast, VTK-FP, VTK-Smart, Tilecast, ...), ms per frame after",
        "warm-up; × = VTK's time ÷ Tilecast's (above 1: Tilecast is faster); PSNR in dB against Tilecast's",
        "reference image, over the whole image / over the pixels where either image covers the volume",
        "(alpha > 0, or for an image without alpha a lit colour over black); IoU: silhouette overlap of",
        "each VTK image with Tilecast's image.", "", table(rows), "", "Machine and run:", "",
        *[f"- {k}: {v}" for k, v in header.items()], "", "Matched:", "",
        *[f"- {line}" for line in fairness[0]], "", "Not matched (VTK's design):", "",
        *[f"- {line}" for line in fairness[1]], ""])
    with open(path, "w") as f:
        f.write(text)


def write_chart(rows, path, date):
    fig, ax = plt.subplots(figsize=(9, 0.5 * len(rows) + 1.5))
    height = 0.27
    ys = range(len(rows))
    for i, k in enumerate(RENDERERS):
        ax.barh([y + (i - 1) * height for y in ys], [r[f"{k}_ms"] for r in rows], height, label=LABELS[k])
    ax.set_yticks(list(ys))
    ax.set_yticklabels([f"{r['scene']} ({r['size']})" for r in rows], fontsize=8)
    ax.invert_yaxis()
    ax.set_xscale("log")
    ax.set_xlabel("ms per frame (median, log scale; shorter is faster)")
    ax.set_title(f"Tilecast and VTK's CPU ray casters, same scenes, 2 threads\n{date}", fontsize=10)
    ax.grid(axis="x", which="both", alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_all(rows, header, fairness, out_dir, chart_path):
    os.makedirs(out_dir, exist_ok=True)
    write_csv(rows, os.path.join(out_dir, "peers.csv"))
    write_markdown(rows, header, fairness, os.path.join(out_dir, "peers.md"))
    write_chart(rows, chart_path, header["date"])
    return table(rows)
