"""What the Python benchmarks share: the volume they render and the line saying where they ran."""
import os
import platform

DEFAULT_DATA = os.path.join(os.path.dirname(__file__), "../../shared/data")


def ct_head_or_phantom(data):
    """The CT head from the shared data, or a built-in phantom where the data is absent."""
    head = os.path.join(data, "ct-head/CThead_256x256x113_int16_BE.raw.nhdr")
    return head if os.path.exists(head) else "phantom:shepp-logan:256"


def machine_line():
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    return f"machine: {cpu}, {os.cpu_count()} cores, {platform.system()}; load {os.getloadavg()[0]:.2f}"
