"""What the Python benchmarks share: the volume they render and the line saying where they ran."""
import json
import os
import platform
import statistics
import subprocess

DEFAULT_DATA = os.path.join(os.path.dirname(__file__), "../../shared/data")
# A process that spins on registers, touching next to no memory (`python3 -c SPIN`): keeps a core busy.
SPIN = "while True: pass"


def ct_head_or_phantom(data):
    """The CT head from the shared data, or a built-in phantom where the data is absent."""
    head = os.path.join(data, "ct-head/CThead_256x256x113_int16_BE.raw.nhdr")
    return head if os.path.exists(head) else "phantom:shepp-logan:256"


def machine_line():
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    return f"machine: {cpu}, {os.cpu_count()} cores, {platform.system()}; load {os.getloadavg()[0]:.2f}"


def render_stats(binary, args, repeat=0, env=None, output="/tmp/bench_render.png"):
    """The --stats line of `tilecast render ARGS` as a dict; with repeat N > 0 two warm-up frames, then
    N timed ones (render_ms_runs)."""
    extra = ["--repeat", str(repeat)] if repeat > 0 else []
    out = subprocess.run([binary, "render", *args, *extra, "--stats", "-q", "-o", output], check=True,
                         capture_output=True, text=True, env=env).stdout
    return json.loads(out.strip().splitlines()[-1])


def frame_ms(stats):
    """A stats line's frame time: the median of its timed frames, or its one frame's."""
    return statistics.median(stats["render_ms_runs"]) if "render_ms_runs" in stats else stats["render_ms"]
