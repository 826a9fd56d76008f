#!/usr/bin/env python3
"""CPU time one slow viewer costs: `tilecast serve` in one namespace, one `tilecast view --headless`
behind a veth pair shaped to RATE (shaped_link.VethPair), turning the camera once; prints the CPU
time (user + system) of each of the server's threads over the viewer's whole run (the frame's render
and its transfer), and the viewer's own (/usr/bin/time). Needs root; says so and exits 0 otherwise.

  sudo bench/link/slow_cpu.py build/tools/tilecast/tilecast [--rate 100000] [--delivery fetch] [--curve on]
"""
import argparse
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import bench_common  # noqa: E402
import shaped_link as sl  # noqa: E402


def thread_ticks(pid):
    out = {}
    for t in os.listdir(f"/proc/{pid}/task"):
        st = open(f"/proc/{pid}/task/{t}/stat").read()
        fields = st[st.rindex(")") + 2:].split()
        out[t] = (st[st.index("(") + 1:st.rindex(")")], int(fields[11]) + int(fields[12]))
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("tilecast")
    p.add_argument("--rate", type=int, default=100000)
    p.add_argument("--delivery", default="fetch")
    p.add_argument("--curve", choices=["on", "off"], default="on")
    p.add_argument("--data", default=bench_common.DEFAULT_DATA)
    a = p.parse_args()
    if not sl.namespaces_allowed():
        print("slow_cpu: cannot make network namespaces here (needs root or CAP_NET_ADMIN); skipped")
        return
    tc = os.path.abspath(a.tilecast)
    volume = bench_common.ct_head_or_phantom(a.data)
    endpoint = "tcp://10.77.0.1:5555"
    print(bench_common.machine_line())
    with (sl.Keys(tc) if a.curve == "on" else sl.NoKeys()) as keys, sl.VethPair(a.rate) as net, \
            sl.serving(net.command(net.server, tc, "serve", volume, "--size", "512x512", "--tf", "ct-bone",
                                   "--bind", endpoint, *keys.serve)):
        pid = int(subprocess.run(["pgrep", "-f", "-n", "tilecast serve"], capture_output=True, text=True).stdout.split()[0])
        before = thread_ticks(pid)
        v = subprocess.run(net.command(net.slow, "/usr/bin/time", "-f", "viewer CPU: user %U s, system %S s, wall %e s",
                                       tc, "view", "--headless", endpoint, "--azimuth", "30", "--delivery", a.delivery,
                                       "--timeout", "60", *keys.view), capture_output=True, text=True)
        after = thread_ticks(pid)
    hz = os.sysconf("SC_CLK_TCK")
    print(f"rate {a.rate} B/s, delivery {a.delivery}, CURVE {a.curve}")
    print("viewer:", (v.stdout.strip().splitlines() or ["(no output)"])[-1][:160])
    print(*[line for line in v.stderr.splitlines() if line.startswith("viewer CPU")], sep="\n")
    total = 0
    for t, (name, ticks) in sorted(after.items()):
        d = ticks - before.get(t, (name, 0))[1]
        total += d
        if d:
            print(f"server thread {t} ({name}): {d / hz:.2f} s")
    print(f"server, all threads: {total / hz:.2f} s of CPU")


if __name__ == "__main__":
    main()
