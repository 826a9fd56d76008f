"""Tilecast side by side with VTK 9.1's CPU ray casters on the same scenes (bench/peers/README.md).

  xvfb-run -a -s "-screen 0 1024x768x24" /usr/bin/python3 bench/peers/run_peers.py \\
      --tilecast build/tools/tilecast/tilecast --out docs/benchmarks/peers \\
      --chart docs/plots/peers_vtk.png --cache /tmp/tilecast-peers

Writes peers.md and peers.csv to --out and the bar chart to --chart; the synthetic volume, the
cached reference images, the transfer functions and every renderer's image go to --cache, never
into the repository.
--smoke runs every scene at 64x64, one round, to check that the script still works.
"""
import argparse
import datetime
import os
import re
import shlex
import statistics
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fairness  # noqa: E402 (the modules beside this script)
import images  # noqa: E402
import report  # noqa: E402
import scenes  # noqa: E402
import tilecast_peer as tc  # noqa: E402
import vtk_peer  # noqa: E402


def parse_args():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--tilecast", required=True, help="the tilecast binary")
    p.add_argument("--out", help="folder for peers.md, peers.csv, peers.png (required but with --print-cases)")
    p.add_argument("--chart", help="where the bar chart goes (default: OUT/peers.png)")
    p.add_argument("--cache", default="/tmp/tilecast-peers", help="folder for volumes, references, images")
    p.add_argument("--rounds", type=int, default=5, help="interleaved rounds (each renderer once a round)")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--only", default="", help="run only the scenes whose name contains this")
    p.add_argument("--smoke", action="store_true", help="64x64 images, a small synthetic volume, one round")
    p.add_argument("--print-cases", action="store_true",
                   help="print each scene's Tilecast arguments as NAME=ARGS (for bench/interleave_render.py --case) "
                        "and stop")
    args = p.parse_args()
    if not args.out and not args.print_cases:
        p.error("--out is required")
    if args.smoke:
        args.rounds = 1
    return args


def cpu_model():
    with open("/proc/cpuinfo") as f:
        found = re.search(r"^(?:model name|Hardware)\s*:\s*(.*)$", f.read(), re.M)
    return found.group(1) if found else "unknown"


def load_average():
    with open("/proc/loadavg") as f:
        return f.read().strip()


def machine(args):
    import vtk
    return {"cpu": cpu_model(), "hardware threads": os.cpu_count(), "threads used": args.threads,
            "VTK": vtk.vtkVersion.GetVTKVersion(), "date": datetime.datetime.utcnow().strftime("%Y-%m-%d %H:%M UTC"),
            "load average at start": load_average(), "rounds": args.rounds}


def check_same_grid(info, image, path):
    """The VTK image must have the dims, spacing, origin and values Tilecast reads from the file."""
    vtk_grid = {"dims": list(image.GetDimensions()), "spacing": list(image.GetSpacing()),
                "origin": list(image.GetOrigin()), "range": list(image.GetScalarRange())}
    for key, ours in vtk_grid.items():
        if not np.allclose(ours, info[key], rtol=1e-5, atol=1e-6):
            raise SystemExit(f"{path}: VTK reads {key} {ours}, Tilecast {info[key]}")


def slug(scene):
    return re.sub(r"[^a-z0-9]+", "-", scene.name.lower()).strip("-")


class Peers:
    """The state shared by the scenes of one run."""

    def __init__(self, args):
        self.args = args
        self.tilecast = args.tilecast
        self.work = os.path.join(args.cache, "smoke" if args.smoke else "full")
        os.makedirs(self.work, exist_ok=True)
        self.light_option = tc.has_light_option(self.tilecast)
        self.lighting = tc.VTK_DEFAULT_LIGHTING if self.light_option else tc.TILECAST_LIGHTING
        self.lights = None

    def print_cases(self, path, volume_scenes):
        """NAME=ARGS per scene: what Tilecast is timed with, the volume and threads included."""
        image = vtk_peer.read_volume(path)
        views = {kind: vtk_peer.VtkView(kind, image, self.args.threads) for kind in vtk_peer.MAPPERS}
        for scene in volume_scenes:
            _, targs = self.prepare(scene, image, views)
            print(f"{scene.name}={shlex.join([path, *targs, '--threads', str(self.args.threads)])}", flush=True)
        for view in views.values():
            view.close()

    def run_volume(self, key, path, volume_scenes):
        image = vtk_peer.read_volume(path)
        check_same_grid(tc.volume_info(self.tilecast, path), image, path)
        views = {kind: vtk_peer.VtkView(kind, image, self.args.threads) for kind in vtk_peer.MAPPERS}
        rows = [self.run_scene(scene, path, image, views) for scene in volume_scenes]
        for view in views.values():
            view.close()
        return rows

    def prepare(self, scene, image, views):
        step = min(image.GetSpacing())  # VTK's: one voxel; Tilecast's too, or its default
        prop = vtk_peer.volume_property(scene.tf, scene.shade, self.lighting)
        for view in views.values():
            view.configure(scene, prop, step)
        camera = views["vtk-fp"].camera()
        if not np.allclose(np.hstack(camera), np.hstack(views["vtk-smart"].camera())):
            raise SystemExit(f"{scene.name}: the two VTK cameras differ")
        self.lights = self.lights or views["vtk-fp"].lights()
        tf_json = os.path.join(self.work, f"tf-{slug(scene)}.json")
        scene.tf.write_json(tf_json)
        light = self.lighting if self.light_option else None
        tilecast_step = step if scene.step == "voxel" else None
        return step, tc.scene_args(tf_json, camera, scene.size, scene.shade, tilecast_step, light)

    def time_rounds(self, path, targs, views, png):
        for view in views.values():  # the first render computes gradients and tables
            view.render_ms(), view.render_ms()
        runs = {k: [] for k in report.RENDERERS}
        for _ in range(self.args.rounds):
            ms, self.tilecast_step = tc.timed_render(self.tilecast, path, targs, self.args.threads, 1, png)
            runs["tilecast"] += ms
            for kind, view in views.items():
                runs[kind].append(view.render_ms())
        return runs

    def run_scene(self, scene, path, image, views):
        step, targs = self.prepare(scene, image, views)
        png = os.path.join(self.work, f"{slug(scene)}-tilecast.png")
        runs = self.time_rounds(path, targs, views, png)
        ref = images.read(tc.reference(self.tilecast, path, targs, self.args.cache))
        shots = {"tilecast": images.read(png), **{k: v.image() for k, v in views.items()}}
        for kind in vtk_peer.MAPPERS:
            images.write_png(os.path.join(self.work, f"{slug(scene)}-{kind}.png"), shots[kind])
        row = {"scene": scene.name, "size": f"{scene.size[0]}×{scene.size[1]}", "step_mm": step,
               "tilecast_step_mm": self.tilecast_step,
               "smart_step_mm": vtk_peer.smart_step_mm(image),
               "iou_fp": images.silhouette_iou(shots["vtk-fp"], shots["tilecast"]),
               "iou_smart": images.silhouette_iou(shots["vtk-smart"], shots["tilecast"])}
        for kind in report.RENDERERS:
            row[f"{kind}_ms"] = statistics.median(runs[kind])
            row[f"{kind}_runs_ms"] = runs[kind]
            row[f"{kind}_psnr_all_db"], row[f"{kind}_psnr_covered_db"] = images.psnr_pair(shots[kind], ref)
        print_row(row)
        return row


def print_row(row):
    ms = " ".join(f"{k} {row[f'{k}_ms']:.1f} ms" for k in report.RENDERERS)
    psnr = " ".join(f"{k} {row[k + '_psnr_all_db']:.1f}/{row[k + '_psnr_covered_db']:.1f} dB"
                    for k in report.RENDERERS)
    # A wrong viewpoint (mirrored, shifted) falls far below 0.75; the edge pixels alone, which the
    # half-voxel difference in the volumes' extent moves, cost up to 0.2 in 64x64 smoke images.
    warn = "  WARNING: the images do not overlap" if min(row["iou_fp"], row["iou_smart"]) < 0.75 else ""
    print(f"{row['scene']}: {ms}; PSNR {psnr}; silhouette IoU fp {row['iou_fp']:.3f} "
          f"smart {row['iou_smart']:.3f}{warn}", flush=True)


def main():
    args = parse_args()
    import vtk
    vtk.vtkMultiThreader.SetGlobalMaximumNumberOfThreads(args.threads)
    peers = Peers(args)
    paths = scenes.volume_paths(args.cache, args.smoke)
    todo = [s for s in scenes.all_scenes(args.smoke) if args.only in s.name]
    if args.print_cases:
        for key in dict.fromkeys(s.volume for s in todo):
            if paths[key] is not None:
                peers.print_cases(paths[key], [s for s in todo if s.volume == key])
        return
    header = machine(args)
    print("\n".join(f"# {k}: {v}" for k, v in header.items()), flush=True)
    rows = []
    for key in dict.fromkeys(s.volume for s in todo):
        if paths[key] is None:
            print(f"# {key}: skipped, its data are missing (set TILECAST_DATA to the data folder)", flush=True)
            continue
        rows += peers.run_volume(key, paths[key], [s for s in todo if s.volume == key])
    if not rows:
        raise SystemExit("no scene ran")
    header["load average at end"] = load_average()
    header["command"] = " ".join(sys.argv)
    notes = (fairness.matched(peers.lighting, peers.light_option, peers.lights, args.threads, tc.VTK_ERT_ALPHA),
             fairness.not_matched())
    print(report.write_all(rows, header, notes, args.out, args.chart or os.path.join(args.out, "peers.png")))


if __name__ == "__main__":
    main()
