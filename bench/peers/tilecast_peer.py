"""Tilecast's side of the peer benchmark: the `tilecast` command run as a subprocess."""
import hashlib
import json
import os
import re
import subprocess

# Tilecast's fixed lighting until `--light` exists; VTK's vtkVolumeProperty defaults once it does.
TILECAST_LIGHTING = (0.25, 0.7, 0.35, 24)
VTK_DEFAULT_LIGHTING = (0.1, 0.7, 0.2, 10)
# VTK's fixed-point ray caster stops a ray once its transmission falls below 255/32767.
VTK_ERT_ALPHA = 1 - 255 / 32767


def run(tilecast, args):
    return subprocess.run([tilecast, *args], check=True, capture_output=True, text=True).stdout


def has_light_option(tilecast):
    return "--light" in run(tilecast, ["render", "--help"])


def volume_info(tilecast, path):
    """dims, spacing, origin and value range as `tilecast info` reports them."""
    text = run(tilecast, ["info", path])

    def numbers(field):
        line = re.search(rf"^{field}:\s*(.*)$", text, re.M).group(1)
        return [float(n) for n in re.findall(r"-?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?", line)]

    return {"dims": numbers("dims")[:3], "spacing": numbers("spacing"), "origin": numbers("origin"),
            "range": numbers("range")}


def fmt(values):
    """X,Y,Z with every digit (repr), so VTK's camera reaches Tilecast unrounded."""
    return ",".join(repr(float(v)) for v in values)


def scene_args(tf_json, camera, size, shade, step_mm, lighting):
    """Everything that defines the image, shared by the timed renders and the reference. With
    step_mm None, Tilecast chooses its step and early termination (its defaults, --quality 45);
    with a step, it also stops where VTK's fixed-point caster does."""
    eye, look_at, up, fov = camera
    args = ["--tf", tf_json, "--eye", fmt(eye), "--look-at", fmt(look_at), "--up", fmt(up), "--fov", repr(fov),
            "--size", f"{size[0]}x{size[1]}", "--shade", "on" if shade else "off"]
    if step_mm is not None:
        args += ["--step", repr(step_mm), "--ert", repr(VTK_ERT_ALPHA)]
    if lighting is not None:
        args += ["--light", fmt(lighting)]
    return args


def timed_render(tilecast, volume, args, threads, repeat, out_png):
    """One process: two warm-up frames, then `repeat` timed frames; returns their render_ms."""
    stats = run(tilecast, ["render", volume, *args, "--threads", str(threads),
                           "--repeat", str(repeat), "--stats", "-q", "-o", out_png])
    last = json.loads(stats.strip().splitlines()[-1])
    return last["render_ms_runs"], last["step_mm"]


def reference(tilecast, volume, args, cache_dir):
    """The double-precision reference (step <= 1/16 voxel, no early termination) as EXR, cached
    by its command line and the volume file's size and time, since it takes seconds to minutes."""
    ref_args = list(args)
    for option in ("--step", "--ert"):  # the reference picks its own step and never stops early
        if option in ref_args:
            del ref_args[ref_args.index(option):ref_args.index(option) + 2]
    st = os.stat(volume)
    with open(ref_args[ref_args.index("--tf") + 1]) as f:
        tf_text = f.read()
    key = hashlib.sha256(json.dumps([volume, st.st_size, st.st_mtime, tf_text, ref_args]).encode()).hexdigest()[:16]
    path = os.path.join(cache_dir, f"reference-{key}.exr")
    if not os.path.exists(path):
        run(tilecast, ["render", volume, *ref_args, "--reference", "-q", "-o", path + ".tmp.exr"])
        os.replace(path + ".tmp.exr", path)
    return path
