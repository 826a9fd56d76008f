#!/usr/bin/env python3
"""Predicted against measured PSNR for `tilecast render --quality DB`.

For every peer scene (bench/peers/scenes.py) and for seeded procedural scenes with steep transfer
functions, and for each target of --targets, renders with the quality control, reads the step,
early termination and predicted PSNR from --stats, and measures the PSNR against the reference
(`--reference`: double precision, 1/16 voxel, no early termination) over the whole image and
over the pixels where either image has alpha > 0. Writes a Markdown table and a CSV; the
acceptance is measured >= target - 0.5 dB everywhere.

  /usr/bin/python3 bench/quality/run_quality.py --tilecast build/tools/tilecast/tilecast \
      --out docs/benchmarks/quality --cache /tmp/tilecast-quality [--size 256] [--smoke]

--seed and --procedural draw other procedural scenes (and --no-peers leaves the peer scenes out),
to check that what holds on the recorded table holds on scenes it was not tuned on.
"""
import argparse
import csv
import hashlib
import json
import os
import random
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "peers"))
import images  # noqa: E402  (bench/peers/images.py: EXR reading and PSNR)
import scenes  # noqa: E402  (bench/peers/scenes.py: the peer scenes)

PROCEDURAL_SEED = 20261216
PROCEDURAL_SCENES = 8


def parse_args():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tilecast", required=True)
    ap.add_argument("--out", required=True, help="folder for quality.md and quality.csv")
    ap.add_argument("--cache", required=True, help="reference images and the synthetic volume (not in the repo)")
    ap.add_argument("--size", type=int, default=256, help="image side (the references are slow)")
    ap.add_argument("--targets", default="30,35,40,45,50,55")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--smoke", action="store_true", help="tiny images, two targets, two procedural scenes")
    ap.add_argument("--seed", type=int, default=PROCEDURAL_SEED, help="the procedural scenes' seed")
    ap.add_argument("--procedural", type=int, default=PROCEDURAL_SCENES, help="how many procedural scenes")
    ap.add_argument("--no-peers", action="store_true", help="the procedural scenes only")
    return ap.parse_args()


def run(cmd):
    return subprocess.run(cmd, check=True, capture_output=True, text=True).stdout


class Case:
    """A volume, a transfer function (JSON file), shading and a view."""

    def __init__(self, name, volume, tf_json, shade, azimuth, elevation, zoom):
        self.name, self.volume, self.tf_json, self.shade = name, volume, tf_json, shade
        self.view = ["--azimuth", str(azimuth), "--elevation", str(elevation), "--zoom", str(zoom)]

    def args(self, size):
        return [self.volume, "--tf", self.tf_json, "--shade", "on" if self.shade else "off",
                "--size", f"{size}x{size}", *self.view]


def peer_cases(cache, smoke):
    paths = scenes.volume_paths(cache, smoke)
    cases = []
    for scene in scenes.all_scenes(smoke):
        if scene.step != "default" or not paths.get(scene.volume):
            continue  # the one-voxel variants fix the step: nothing to choose
        tf = os.path.join(cache, f"tf-{scene.volume}-{scene.tf.name}.json")
        scene.tf.write_json(tf)
        cases.append(Case(scene.name, paths[scene.volume], tf, scene.shade, scene.azimuth, scene.elevation, scene.zoom))
    return cases


def procedural_cases(tilecast, cache, smoke, seed=PROCEDURAL_SEED, count=PROCEDURAL_SCENES):
    """Steep ramps (0.5-5 % of the data range wide) at random places of random volumes, random
    colours, shading and views; seeded, so the same scenes every run."""
    rng = random.Random(seed)
    volumes = ["phantom:shepp-logan:128"] + [p for p in (scenes.volume_paths(cache, smoke).get(k) for k in
                                                          ("ct-head", "hn-ct", "engine")) if p]
    cases = []
    for i in range(2 if smoke else count):
        volume = rng.choice(volumes)
        info = json.loads(run([tilecast, "info", volume, "--json"]))
        lo, hi = info["range"]
        foot = lo + (hi - lo) * rng.uniform(0.25, 0.7)
        width = (hi - lo) * rng.uniform(0.005, 0.05)
        top = rng.uniform(0.3, 0.99)
        colour = [[foot, *[rng.uniform(0.2, 1) for _ in range(3)]], [foot + width, *[rng.uniform(0.5, 1) for _ in range(3)]]]
        tf = os.path.join(cache, f"tf-procedural-{i}.json" if seed == PROCEDURAL_SEED else f"tf-procedural-{seed}-{i}.json")
        with open(tf, "w") as f:
            json.dump({"unitLengthMm": 1, "colour": colour, "opacity": [[foot, 0], [foot + width, top]]}, f)
        name = f"procedural {i}: {os.path.basename(volume)}, ramp {width / (hi - lo) * 100:.1f} % wide"
        cases.append(Case(name, volume, tf, rng.random() < 0.7, rng.uniform(0, 360), rng.uniform(-60, 60),
                          rng.uniform(1.0, 1.8)))
    return cases


def reference(tilecast, case, size, cache, threads):
    key = hashlib.sha1(" ".join(case.args(size)).encode() + open(case.tf_json, "rb").read()).hexdigest()[:16]
    path = os.path.join(cache, f"ref-{key}.exr")
    if not os.path.exists(path):
        run([tilecast, "render", *case.args(size), "--reference", "--threads", str(threads), "-q", "-o", path])
    return path


def measure(tilecast, case, size, target, ref, cache, threads):
    out = os.path.join(cache, f"quality-{os.getpid()}.exr")  # two runs may share the cache
    stats = json.loads(run([tilecast, "render", *case.args(size), "--quality", str(target), "--threads", str(threads),
                            "--repeat", "3", "--stats", "-q", "-o", out]).strip().splitlines()[-1])
    whole, covered = images.psnr_pair(images.read(out), images.read(ref))
    return {"scene": case.name, "target_db": target, "step_mm": stats["step_mm"], "ert": stats["ert"],
            "predicted_db": stats["predicted_psnr_db"], "measured_db": whole, "measured_covered_db": covered,
            "render_ms": stats["render_ms"], "setup_ms": stats["setup_ms"], "samples": stats["samples"]}


def fmt(v, digits=1):
    if v is None:
        return "—"
    return "∞" if v == float("inf") else f"{v:.{digits}f}"


def write(rows, out, header):
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "quality.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    lines = [header, "", "| scene | target dB | step mm | ERT | predicted dB | measured dB (whole / alpha>0) | "
             "ms | set-up ms | ok |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        ok = r["measured_db"] >= r["target_db"] - 0.5
        lines.append(f"| {r['scene']} | {r['target_db']:g} | {r['step_mm']:.3f} | {r['ert']:.4f} | "
                     f"{fmt(r['predicted_db'])} | {fmt(r['measured_db'])} / {fmt(r['measured_covered_db'])} | "
                     f"{r['render_ms']:.1f} | {r['setup_ms']:.1f} | {'yes' if ok else '**no**'} |")
    worst = min(r["measured_db"] - r["target_db"] for r in rows)
    lines += ["", f"{sum(r['measured_db'] >= r['target_db'] - 0.5 for r in rows)} of {len(rows)} within 0.5 dB of "
              f"their target or above; the worst is {worst:+.2f} dB from it."]
    with open(os.path.join(out, "quality.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


def main():
    a = parse_args()
    os.makedirs(a.cache, exist_ok=True)
    size = 48 if a.smoke else a.size
    targets = [40.0, 45.0] if a.smoke else [float(t) for t in a.targets.split(",")]
    cases = ([] if a.no_peers else peer_cases(a.cache, a.smoke)) + procedural_cases(
        a.tilecast, a.cache, a.smoke, a.seed, a.procedural)
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    header = (f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; {cpu}, {os.cpu_count()} cores, "
              f"{a.threads} threads; {size}x{size}; render_ms is the median of 3 frames after two warm-ups; "
              f"{a.procedural} procedural scenes seeded with {a.seed}")
    rows = []
    for case in cases:
        ref = reference(a.tilecast, case, size, a.cache, a.threads)
        for t in targets:
            rows.append(measure(a.tilecast, case, size, t, ref, a.cache, a.threads))
            r = rows[-1]
            print(f"{case.name} @ {t:g}: step {r['step_mm']:.3f}, predicted {fmt(r['predicted_db'])}, "
                  f"measured {fmt(r['measured_db'])}", file=sys.stderr, flush=True)
    write(rows, a.out, header)


if __name__ == "__main__":
    main()
