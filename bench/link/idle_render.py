#!/usr/bin/env python3
"""A frame's render time against the idle time before it, in one `tilecast serve` on loopback with
no viewer. Each round renders two other cameras back to back (warm), then leaves the server idle for
GAP seconds, then renders the measured camera and reads the server's own renderMs (frame_stats).
Gaps are interleaved within each round, so a drift of the machine hits every gap alike.

What the machine does during the gap is the experiment:
  sleep   nothing runs (as when a slow viewer's transfer is all that happens between frames);
  spin    two processes (one per core) spin on registers, touching next to no memory;
  thrash  two processes stream through 64 MiB each, evicting every cache level;
  awake   one spinner per core at the scheduler's idle class (SCHED_IDLE) runs through the gap and
          the frame: it only gets a core that nothing else wants, so no core ever halts.
If `sleep` is slower after a gap and `spin` is not, the slowness belongs to idle cores (the
hypervisor's scheduling or frequency), not to the renderer's caches; `thrash` tells the caches'
share.

  bench/link/idle_render.py build/tools/tilecast/tilecast [--gaps 0,0.1,0.5,1,2,4.5] [--rounds 6]
      [--during sleep,spin,thrash,awake]
"""
import argparse
import contextlib
import json
import os
import statistics
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import bench_common  # noqa: E402
import shaped_link  # noqa: E402  (its `serving`: a server up until the block ends)

import zmq  # noqa: E402  (Debian's python3-zmq)

ENDPOINT = "tcp://127.0.0.1:5593"
THRASH = "import numpy as np\na = np.ones(64 << 20, np.uint8)\nwhile True: a += 1"


class Client:
    """A control connection to the server at ENDPOINT that turns the camera and reads frame_stats."""

    def __init__(self):
        self.socket = zmq.Context().socket(zmq.DEALER)
        self.socket.setsockopt(zmq.LINGER, 0)
        self.socket.connect(ENDPOINT)
        self.ask({"type": "hello"})

    def ask(self, o):
        self.socket.send(json.dumps(o).encode())
        if not self.socket.poll(10000):
            raise SystemExit("no reply from the server")
        return json.loads(self.socket.recv_multipart()[0])

    def frame_ms(self, azimuth):
        epoch = self.ask({"type": "set_camera", "azimuth": azimuth})["epoch"]
        for _ in range(6000):  # bounded: 30 s
            st = self.ask({"type": "frame_stats"})
            if st["epoch"] == epoch and st["done"]:
                return st["renderMs"]
            time.sleep(0.005)
        raise SystemExit(f"the frame of azimuth {azimuth} did not complete within 30 s")


def wait(gap, during):
    if gap <= 0:
        return
    if during in ("sleep", "awake"):
        time.sleep(gap)
        return
    code = bench_common.SPIN if during == "spin" else THRASH
    busy = [subprocess.Popen(["timeout", str(gap), "/usr/bin/python3", "-c", code]) for _ in range(os.cpu_count() or 2)]
    for p in busy:
        p.wait()


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("tilecast")
    p.add_argument("--gaps", default="0,0.1,0.5,1,2,4.5")
    p.add_argument("--rounds", type=int, default=6)
    p.add_argument("--during", default="sleep,spin,thrash")
    p.add_argument("--size", default="512x512")
    p.add_argument("--tf", default="ct-bone")
    p.add_argument("--data", default=bench_common.DEFAULT_DATA)
    a = p.parse_args()
    gaps = [float(g) for g in a.gaps.split(",")]
    volume = bench_common.ct_head_or_phantom(a.data)
    print(bench_common.machine_line())
    print(f"volume {volume}, {a.size}, {a.tf}; the server's default threads; {a.rounds} rounds, gaps interleaved")
    print("\n| during the gap | " + " | ".join(f"{g:g} s" for g in gaps) + " |")
    print("|---|" + "---|" * len(gaps))
    for during in a.during.split(","):
        awake = shaped_link.Awake() if during == "awake" else contextlib.nullcontext()
        with shaped_link.serving([os.path.abspath(a.tilecast), "serve", volume, "--size", a.size, "--tf", a.tf,
                                  "--bind", ENDPOINT]), awake:
            client = Client()
            ms = {g: [] for g in gaps}
            for _ in range(a.rounds):
                for g in gaps:
                    client.frame_ms(30)
                    client.frame_ms(50)
                    wait(g, during)
                    ms[g].append(client.frame_ms(40))
        print(f"| {during} | " + " | ".join(f"{statistics.median(ms[g]):.1f}" for g in gaps) + " |", flush=True)
        for g in gaps:
            print(f"  {during}, gap {g:g} s: " + ", ".join(f"{x:.0f}" for x in ms[g]), file=sys.stderr)


if __name__ == "__main__":
    main()
