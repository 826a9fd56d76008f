#!/usr/bin/env python3
"""What a dose field costs over the anatomy alone: `tilecast render` of the same views with and
without --dose, skipping on and off, run in turn (every case once a round) so that a shared
machine slows all alike; per case the median render_ms (each run: two warm-up frames, then --repeat
timed ones, their median), the samples and the step the quality control chose, and the ratio to
the anatomy alone.

  bench/fusion_cost.py build/tools/tilecast/tilecast [--rounds 5] [--repeat 3] [--size 512x512] [--data ../shared/data]

Scenes: the built-in head with its seven-beam plan (phantom:head-dose, through ct-glass), and,
where ../shared/data has it, the OpenKBP head-and-neck CT with its IMRT dose (ct-bone, 70 Gy).
"""
import argparse
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_common  # noqa: E402


def scenes(data, size):
    out = [("built-in head, ct-glass", ["phantom:shepp-logan", "--tf", "ct-glass"], ["--dose", "phantom:head-dose"],
            None)]
    hn = os.path.join(data, "hn-ct-dose")
    ct = os.path.join(hn, "ct_128x128x128_int16.raw.nhdr")
    if os.path.exists(ct):
        names = "Brainstem,SpinalCord,RightParotid,LeftParotid,Esophagus,Larynx,Mandible,PTV56,PTV63,PTV70"
        out.append(("head-and-neck CT, ct-bone", [ct, "--tf", "ct-bone"],
                    ["--dose", os.path.join(hn, "dose_Gy_128x128x128_float32.raw.nhdr"), "--prescription", "70"],
                    ["--structures", os.path.join(hn, "structures_bitmask_128x128x128_uint16.raw.nhdr"),
                     "--names", names]))
    else:
        print(f"fusion_cost: {hn} not found; the head-and-neck case is skipped")
    view = ["--size", size, "--azimuth", "30", "--elevation", "15", "--threads", "2"]
    cases = []
    for name, anatomy, dose, structures in out:
        for skip in ("on", "off"):
            cases.append((name, "CT alone", skip, anatomy + view + ["--skip", skip]))
            for style in ("isodose", "colormap", "surfaces"):
                cases.append((name, f"+ dose, {style}", skip, anatomy + dose + ["--dose-style", style] + view +
                              ["--skip", skip]))
            if structures:
                cases.append((name, "+ 10 structures", skip, anatomy + structures + view + ["--skip", skip]))
                cases.append((name, "+ dose, isodose, + 10 structures", skip,
                              anatomy + dose + structures + view + ["--skip", skip]))
    return cases


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("tilecast")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--size", default="512x512")
    p.add_argument("--data", default=bench_common.DEFAULT_DATA)
    a = p.parse_args()
    print(bench_common.machine_line())
    cases = scenes(a.data, a.size)
    ms = {i: [] for i in range(len(cases))}
    last = {}
    for _ in range(a.rounds):
        for i, (_, _, _, args) in enumerate(cases):
            st = bench_common.render_stats(a.tilecast, args, a.repeat)
            ms[i].append(bench_common.frame_ms(st))
            last[i] = st
    print(f"{a.rounds} rounds, each case once a round; a run is two warm-up frames and {a.repeat} timed ones "
          f"(their median); {a.size}, 2 threads\n")
    print("| scene | fields | skip | render ms (median) | × CT alone | samples | step mm |")
    print("|---|---|---|---|---|---|---|")
    alone = {}
    for i, (scene, fields, skip, _) in enumerate(cases):
        med = statistics.median(ms[i])
        if fields == "CT alone":
            alone[(scene, skip)] = med
        ratio = med / alone[(scene, skip)]
        st = last[i]
        print(f"| {scene} | {fields} | {skip} | {med:.1f} | {ratio:.2f} | {st['samples'] / 1e6:.2f} M | "
              f"{st['step_mm']:.3g} |")


if __name__ == "__main__":
    main()
