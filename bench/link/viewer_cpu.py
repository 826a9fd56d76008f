#!/usr/bin/env python3
"""CPU time a viewer takes per frame, and while idle: one `tilecast serve` on loopback (plain TCP),
VIEWERS long-lived `tilecast view --headless --next` processes, and a control connection that turns
the camera FRAMES times, each time waiting until every viewer has the frame. The processes' user +
system times come from /proc/PID/stat (clock ticks), read after a warm-up frame and after the last
one; then, with nothing rendered, over IDLE seconds. With --response N, then N one-shot viewers
in turn (`view --headless --azimuth A --delivery stream`, the long-lived ones still subscribed)
give the medians of their first pixel, 30 % of the pixels, complete and messages a frame.

  bench/link/viewer_cpu.py build/tools/tilecast/tilecast [--viewers 3] [--frames 60] [--idle 10]
      [--response 0] [--size 512x512] [--tf ct-bone] [--data ../shared/data]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import bench_common  # noqa: E402

import zmq  # noqa: E402  (Debian's python3-zmq)

ENDPOINT = "tcp://127.0.0.1:5633"


def cpu_s(pid):
    """User + system CPU seconds of a process, all its threads."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("tilecast")
    p.add_argument("--viewers", type=int, default=3)
    p.add_argument("--frames", type=int, default=60)
    p.add_argument("--idle", type=float, default=10.0)
    p.add_argument("--response", type=int, default=0)
    p.add_argument("--size", default="512x512")
    p.add_argument("--tf", default="ct-bone")
    p.add_argument("--data", default=bench_common.DEFAULT_DATA)
    a = p.parse_args()
    tilecast = os.path.abspath(a.tilecast)
    volume = bench_common.ct_head_or_phantom(a.data)
    print(bench_common.machine_line())
    print(f"volume {volume}, {a.size}, {a.tf}; {a.viewers} viewers on loopback, {a.frames} frames, then {a.idle:g} s idle")
    server = subprocess.Popen([tilecast, "serve", volume, "--size", a.size, "--tf", a.tf, "--bind", ENDPOINT, "--insecure"],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    viewers = []
    try:
        deadline = time.monotonic() + 60
        while not server.stdout.readline().startswith("frame 1:"):
            if time.monotonic() > deadline or server.poll() is not None:
                raise SystemExit("tilecast serve did not render its first frame")
        threading.Thread(target=lambda: [None for _ in server.stdout], daemon=True).start()
        viewers = [subprocess.Popen([tilecast, "view", "--headless", ENDPOINT, "--next", "--frames", str(a.frames + 2),
                                     "--timeout", "30"], stdout=subprocess.PIPE, text=True)
                   for _ in range(a.viewers)]
        for v in viewers:
            if not v.stdout.readline().startswith('{"joined"'):
                raise SystemExit("a viewer did not join")
        control = zmq.Context().socket(zmq.DEALER)
        control.setsockopt(zmq.LINGER, 0)
        control.connect(ENDPOINT)

        def ask(o):
            control.send(json.dumps(o).encode())
            if not control.poll(10000):
                raise SystemExit("no reply from the server")
            return json.loads(control.recv_multipart()[0])

        def turn(azimuth):
            ask({"type": "set_camera", "azimuth": azimuth})
            for v in viewers:  # bounded by the viewers' own --timeout
                st = json.loads(v.stdout.readline() or "{}")
                if not st.get("complete"):
                    raise SystemExit(f"a viewer did not complete the frame: {st}")

        ask({"type": "hello"})
        turn(20)  # warm-up
        before = [cpu_s(v.pid) for v in viewers] + [cpu_s(server.pid)]
        t0 = time.monotonic()
        for k in range(a.frames):
            turn(30 + k % 40)
        wall = time.monotonic() - t0
        after = [cpu_s(v.pid) for v in viewers] + [cpu_s(server.pid)]
        per_frame = [1000 * (y - x) / a.frames for x, y in zip(before, after)]
        print(f"per frame ({1000 * wall / a.frames:.1f} ms of wall time each): viewers "
              + ", ".join(f"{ms:.1f}" for ms in per_frame[:-1]) + f" ms of CPU; the server {per_frame[-1]:.1f} ms")
        time.sleep(0.5)  # the last frame's stragglers; the viewers still wait for one more frame
        before = [cpu_s(v.pid) for v in viewers] + [cpu_s(server.pid)]
        time.sleep(a.idle)
        after = [cpu_s(v.pid) for v in viewers] + [cpu_s(server.pid)]
        per_s = [1000 * (y - x) / a.idle for x, y in zip(before, after)]
        print("idle, per second: viewers " + ", ".join(f"{ms:.1f}" for ms in per_s[:-1])
              + f" ms of CPU; the server {per_s[-1]:.1f} ms")
        keys = ("first_pixel_ms", "pixels30_ms", "complete_ms", "messages")
        seen = {k: [] for k in keys}
        for k in range(a.response):
            out = subprocess.run([tilecast, "view", "--headless", ENDPOINT, "--azimuth", str(100 + k % 40),
                                  "--delivery", "stream", "--timeout", "30"], capture_output=True, text=True).stdout
            st = json.loads((out.strip().splitlines() or ["{}"])[-1])
            for key in keys:
                seen[key].append(st.get(key, float("nan")))
        if a.response:
            print(f"one-shot viewers, medians of {a.response}: " + ", ".join(
                f"{key} {statistics.median(seen[key]):.1f}" for key in keys))
    finally:
        for v in viewers:
            v.kill()
            v.wait()
        server.terminate()
        server.wait()


if __name__ == "__main__":
    main()
