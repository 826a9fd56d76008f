#!/usr/bin/python3
"""Time per frame against PSNR, from the CSV of tilecast_bench_accuracy.

Usage: /usr/bin/python3 bench/plot_accuracy.py ACCURACY_CSV OUTPUT_PNG

One panel per scene: x = median time per frame (ms, log scale), y = PSNR against the reference
(dB). Marker and colour say the family of the point; the Pareto front (no other point is both
faster and more accurate) is drawn as a step line, the default settings as a labelled star, and
45 dB (the acceptance threshold) as a dashed line. PSNR "inf" (identical to the reference) is
drawn at the top of the panel with an upward triangle.

Also prints, per scene, the points on the Pareto front with their settings, and whether the
default is on it (and if not, which front points beat it on both counts). The PNG depends only
on the CSV (no dates, fixed metadata), so rerunning on the same CSV gives the same file.
"""

import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

DEFAULT_ERT = 0.99
PSNR_GOAL_DB = 45
FAMILIES = [  # name, colour, marker
    ("float, point-sampled", "tab:blue", "o"),
    ("float, pre-integrated", "tab:green", "s"),
    ("double", "tab:purple", "D"),
    ("ERT sweep", "tab:orange", "v"),
    ("skip off", "tab:red", "x"),
]
STYLE = {name: (colour, marker) for name, colour, marker in FAMILIES}
SAVE = {"dpi": 110, "metadata": {"Software": None}}  # no version string: identical bytes on rerun


def read_rows(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for key in ("width", "height", "skip", "preintegrate", "is_default"):
            r[key] = int(r[key])
        for key in ("step_voxels", "step_mm", "ert", "median_ms", "min_ms", "rmse", "max_abs_error"):
            r[key] = float(r[key])
        r["psnr_db"] = math.inf if r["psnr_db"] == "inf" else float(r["psnr_db"])
        r["family"] = family_of(r)
    return rows


# The CSV has no family column: the settings say which sweep a point belongs to. The default point
# is point-sampled float; it is also the ERT sweep's 0.99, so that sweep's line passes through it.
def family_of(r):
    if r["precision"] == "double":
        return "double"
    if not r["skip"]:
        return "skip off"
    if r["preintegrate"]:
        return "float, pre-integrated"
    if r["ert"] != DEFAULT_ERT:
        return "ERT sweep"
    return "float, point-sampled"


def scenes_of(rows):
    seen = []
    for r in rows:
        if r["scene"] not in seen:
            seen.append(r["scene"])
    return seen


def dominates(q, p):
    """q is at least as fast and as accurate as p, and better in one of the two."""
    return (q["median_ms"] <= p["median_ms"] and q["psnr_db"] >= p["psnr_db"]
            and (q["median_ms"] < p["median_ms"] or q["psnr_db"] > p["psnr_db"]))


# Ties count: of settings that give the same image (ERT thresholds a transparent scene never
# reaches, skipping on and off) only the fastest is on the front.
def pareto_front(points):
    """The points no other point dominates, fastest first."""
    front = [p for p in points if not any(dominates(q, p) for q in points)]
    return sorted(front, key=lambda p: (p["median_ms"], -p["psnr_db"]))


def settings_text(r):
    text = (f"step {r['step_voxels']:g} vox ({r['step_mm']:.4g} mm), ERT {r['ert']:g}, "
            f"skip {'on' if r['skip'] else 'off'}, pre-int {'on' if r['preintegrate'] else 'off'}, "
            f"{r['precision']}")
    return text + (" [default]" if r["is_default"] else "")


def psnr_text(db):
    return "inf" if math.isinf(db) else f"{db:.2f}"


def step_label(r):
    return {0.25: "1/4", 0.5: "1/2"}.get(r["step_voxels"], f"{r['step_voxels']:g}")


def plot_scene(ax, points, title):
    finite = [p["psnr_db"] for p in points if not math.isinf(p["psnr_db"])]
    top = (max(finite) if finite else PSNR_GOAL_DB) + 4
    bottom = min(finite + [PSNR_GOAL_DB]) - 3
    y = {id(p): top - 1 if math.isinf(p["psnr_db"]) else p["psnr_db"] for p in points}

    for name, colour, marker in FAMILIES:
        members = [p for p in points if p["family"] == name]
        if name == "ERT sweep":  # the sweep includes the default's 0.99
            members += [p for p in points if p["is_default"]]
            members.sort(key=lambda p: p["ert"])
            labels = [f"{p['ert']:g}" for p in members]
        else:
            members.sort(key=lambda p: p["step_voxels"])
            labels = [step_label(p) for p in members]
        if not members:
            continue
        ax.plot([p["median_ms"] for p in members], [y[id(p)] for p in members], "-", color=colour, alpha=0.35,
                linewidth=1)
        for p, label in zip(members, labels):
            inf = math.isinf(p["psnr_db"])
            ax.plot(p["median_ms"], y[id(p)], "^" if inf else marker, color=colour, markersize=6,
                    markerfacecolor="none" if marker != "x" else colour)
            ax.annotate(label, (p["median_ms"], y[id(p)]), textcoords="offset points", xytext=(4, -9), fontsize=6,
                        color=colour)
        ax.plot([], [], marker, color=colour, markerfacecolor="none" if marker != "x" else colour, label=name)

    front = pareto_front(points)
    xs = [p["median_ms"] for p in front]
    ys = [y[id(p)] for p in front]
    ax.plot(xs, ys, drawstyle="steps-post", color="black", linewidth=1.2, label="Pareto front")

    for p in points:
        if p["is_default"]:
            ax.plot(p["median_ms"], y[id(p)], "*", color="gold", markeredgecolor="black", markersize=16, zorder=5,
                    label="default settings")
            ax.annotate(f"default\n{psnr_text(p['psnr_db'])} dB, {p['median_ms']:.3g} ms", (p["median_ms"], y[id(p)]),
                        textcoords="offset points", xytext=(-12, 12), fontsize=7, ha="right")

    ax.axhline(PSNR_GOAL_DB, linestyle="--", color="grey", linewidth=1, label=f"{PSNR_GOAL_DB} dB")
    if any(math.isinf(p["psnr_db"]) for p in points):
        ax.axhline(top - 1, linestyle=":", color="grey", linewidth=0.8)
        ax.text(0.01, top - 1, " identical (inf)", transform=ax.get_yaxis_transform(), fontsize=6, va="bottom")
    ax.set_xscale("log")
    ax.set_ylim(bottom, top)
    ax.set_xlabel("time per frame (ms, median; log scale)")
    ax.set_ylabel("PSNR against the reference (dB)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.25)


def report(scene, points):
    front = pareto_front(points)
    print(f"{scene}: {len(front)} of {len(points)} points on the Pareto front (fastest first)")
    for p in front:
        print(f"  {p['median_ms']:10.2f} ms  {psnr_text(p['psnr_db']):>7} dB  max err {p['max_abs_error']:.4f}  "
              f"{settings_text(p)}")
    for d in (p for p in points if p["is_default"]):
        if d in front:
            print("  the default is on the front")
        else:
            better = [q for q in front if dominates(q, d)]
            print(f"  the default ({d['median_ms']:.2f} ms, {psnr_text(d['psnr_db'])} dB) is dominated by:")
            for q in better:
                print(f"    {q['median_ms']:.2f} ms, {psnr_text(q['psnr_db'])} dB: {settings_text(q)}")
    counts = {}
    for p in front:
        counts[p["family"]] = counts.get(p["family"], 0) + 1
    print("  front by family: " + ", ".join(f"{name} {n}" for name, n in counts.items()))


def main(argv):
    if len(argv) != 3:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    plt.rcParams["svg.hashsalt"] = "tilecast"
    rows = read_rows(argv[1])
    scenes = scenes_of(rows)
    if not scenes:
        print(f"{argv[1]}: no rows", file=sys.stderr)
        return 1
    cols = min(2, len(scenes))
    nrows = (len(scenes) + cols - 1) // cols
    fig, axes = plt.subplots(nrows, cols, figsize=(6.5 * cols, 5 * nrows), squeeze=False)
    for i, scene in enumerate(scenes):
        points = [r for r in rows if r["scene"] == scene]
        p0 = points[0]
        plot_scene(axes[i // cols][i % cols], points,
                   f"{scene} ({p0['preset']}), {p0['width']}x{p0['height']}")
        report(scene, points)
    for j in range(len(scenes), nrows * cols):
        axes[j // cols][j % cols].axis("off")
    # One legend for all panels, above them, so it hides no point.
    handles, labels = axes[0][0].get_legend_handles_labels()
    ncol = min(len(labels), 4 * cols)
    legend_rows = (len(labels) + ncol - 1) // ncol
    fig.legend(handles, labels, loc="upper center", ncol=ncol, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 1 - (0.1 + 0.25 * legend_rows) / fig.get_figheight()))
    fig.savefig(argv[2], **SAVE)
    plt.close(fig)
    print(argv[2])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
