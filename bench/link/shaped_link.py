#!/usr/bin/env python3
"""Response time through the real server and viewer over a link the kernel shapes.

Per rate, a private network namespace is made (iproute2), its loopback set to MTU 1500 and shaped
with a token bucket (`tc qdisc ... tbf`; this kernel has no netem), so both directions of both
connections (control and tiles) share the rate. `tilecast serve` and `tilecast view --headless`
run inside it; the viewer joins after the server's first frame and turns the camera, and its
statistics line gives the times from its request to the first pixel, 30 % of the pixels and the
complete frame. The namespace is removed afterwards whatever happens. Needs root (or
CAP_NET_ADMIN); without it, says so and exits 0.

  sudo bench/link/shaped_link.py build/tools/tilecast/tilecast [--rates 100000,1000000,10000000]
      [--runs 5] [--size 512x512] [--tf ct-bone] [--data ../shared/data]

Rates are bytes per second. R, the render time of the same views with no viewer (`render --stats`,
median of 5 frames), is printed beside them.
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

PORT = 5555


def sh(*cmd, check=True, **kw):
    return subprocess.run(list(cmd), check=check, capture_output=True, text=True, **kw)


class ShapedNamespace:
    """A namespace whose loopback carries `rate` bytes/s; removed on exit."""

    def __init__(self, rate):
        self.name = f"tilecast-link-{os.getpid()}"
        self.rate = rate

    def __enter__(self):
        sh("ip", "netns", "add", self.name)
        try:
            self.run("ip", "link", "set", "lo", "mtu", "1500")
            self.run("ip", "link", "set", "lo", "up")
            # A bucket of at least one packet (tbf drops packets larger than its burst); a queue of
            # up to 2 s of data before tbf drops, so TCP sees a slow link rather than loss.
            burst = max(3000, self.rate // 100)
            self.run("tc", "qdisc", "add", "dev", "lo", "root", "tbf", "rate", f"{self.rate * 8}bit",
                     "burst", str(burst), "latency", "2s")
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def __exit__(self, *exc):
        sh("ip", "netns", "del", self.name, check=False)

    def command(self, *cmd):
        return ["ip", "netns", "exec", self.name, *cmd]

    def run(self, *cmd, **kw):
        return sh(*self.command(*cmd), **kw)


def namespaces_allowed():
    probe = f"tilecast-probe-{os.getpid()}"
    ok = subprocess.run(["ip", "netns", "add", probe], capture_output=True).returncode == 0
    if ok:
        subprocess.run(["ip", "netns", "del", probe], capture_output=True)
    return ok


def render_ms(tilecast, volume, common, azimuth):
    return bench_common.frame_ms(bench_common.render_stats(tilecast, [volume, *common, "--azimuth", str(azimuth)], 5))


def one_rate(tilecast, volume, common, rate, runs, timeout_s):
    rows = []
    with ShapedNamespace(rate) as ns:
        server = subprocess.Popen(ns.command(tilecast, "serve", volume, *common, "--bind", f"tcp://127.0.0.1:{PORT}"),
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        try:
            # Wait for the server's first frame: the viewers join after it, as a user would.
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline:
                line = server.stdout.readline()
                if not line:
                    raise SystemExit(f"tilecast serve ended: rc {server.poll()}")
                if line.startswith("frame 1:"):
                    break
            # Keep reading its output, so that a full pipe never blocks it.
            threading.Thread(target=lambda: [None for _ in server.stdout], daemon=True).start()
            for run in range(runs):
                azimuth = 30 + 10 * run  # a new camera each run, so a new frame
                v = ns.run(tilecast, "view", "--headless", f"tcp://127.0.0.1:{PORT}", "--azimuth", str(azimuth),
                           "--timeout", str(timeout_s), check=False, timeout=timeout_s + 30)
                stats = None
                for line in v.stdout.strip().splitlines()[::-1]:
                    if line.startswith("{"):
                        stats = json.loads(line)
                        break
                rows.append({"azimuth": azimuth, "rc": v.returncode, "stats": stats,
                             "error": (v.stderr.strip().splitlines() or [""])[-1] if v.returncode else ""})
        finally:
            server.terminate()
            try:
                server.wait(timeout=10)
            except subprocess.TimeoutExpired:
                server.kill()
    return rows


def med(rows, key):
    vals = [r["stats"][key] for r in rows if r["stats"] and r["stats"].get(key, -1) >= 0]
    return (statistics.median(vals), len(vals)) if vals else (None, 0)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("tilecast")
    p.add_argument("--rates", default="100000,1000000,10000000")
    p.add_argument("--runs", type=int, default=5)
    p.add_argument("--size", default="512x512")
    p.add_argument("--tf", default="ct-bone")
    p.add_argument("--timeout", type=float, default=60)
    p.add_argument("--data", default=bench_common.DEFAULT_DATA)
    a = p.parse_args()
    if not namespaces_allowed():
        print("shaped_link: cannot make network namespaces here (needs root or CAP_NET_ADMIN); skipped")
        return
    tilecast = os.path.abspath(a.tilecast)
    volume = bench_common.ct_head_or_phantom(a.data)
    common = ["--size", a.size, "--tf", a.tf]
    print(bench_common.machine_line())
    print(f"volume {volume}, {a.size}, {a.tf}; {a.runs} viewers per rate, each joining after the first frame "
          "and turning the camera (azimuth 30, 40, ...)")
    r_ms = statistics.median(render_ms(tilecast, volume, common, 30 + 10 * k) for k in range(a.runs))
    print(f"R (render time of these views with no viewer, median): {r_ms:.1f} ms\n")
    print("| link | first pixel ms | 30 % of pixels ms | complete ms | viewers complete | bytes (median) | failures |")
    print("|---|---|---|---|---|---|---|")
    for rate in [int(r) for r in a.rates.split(",")]:
        rows = one_rate(tilecast, volume, common, rate, a.runs, a.timeout)
        fp, _ = med(rows, "first_pixel_ms")
        p30, _ = med(rows, "pixels30_ms")
        done, n = med(rows, "complete_ms")
        nbytes, _ = med(rows, "bytes")
        fails = "; ".join(sorted({r["error"] for r in rows if r["rc"]})) or "none"
        fmt = lambda v: "—" if v is None else f"{v:.0f}"  # noqa: E731
        label = f"{rate / 1e6:g} MB/s" if rate >= 1e6 else f"{rate / 1e3:g} KB/s"
        print(f"| {label} | {fmt(fp)} | {fmt(p30)} | {fmt(done)} | {n} of {len(rows)} | {fmt(nbytes)} | {fails} |",
              flush=True)


if __name__ == "__main__":
    main()
