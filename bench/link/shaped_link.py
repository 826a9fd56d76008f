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
      [--delivery auto,stream,fetch] [--runs 5] [--size 512x512] [--tf ct-bone] [--data ../shared/data]

--delivery lists the viewer's ways of taking tiles to measure (`view --delivery`), each at every rate.
--delay-ms D [--loss P] puts bench/link/delay_relay.py between viewer and server (delay, and
loss-like stalls of a retransmission time). --mixed RATE measures three fast viewers beside one
behind RATE instead (two namespaces joined by a veth pair).

Every socket uses CURVE by default (`tilecast keygen` makes a server pair and an admitted viewer
pair for each run); --curve off measures plain TCP. Rates are bytes per second. R, the render time of the same views with no viewer (`render --stats`,
median of 5 frames), is printed beside them.
"""
import argparse
import contextlib
import json
import math
import os
import statistics
import subprocess
import sys
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import bench_common  # noqa: E402

PORT = 5555


# One spinner per core in the scheduler's idle class (SCHED_IDLE): any other runnable thread
# preempts it at once, so it only fills time a core would otherwise spend halted.
IDLE_CLASS_SPIN = "import os\nos.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))\n" + bench_common.SPIN


class Awake:
    """Keeps every core from halting while the block runs. On a virtual machine whose idle vCPUs
    halt, a frame after a pause renders up to a fifth slower (bench/link/idle_render.py, `awake`
    against `sleep`); this control takes the machine's idleness out of a comparison."""

    def __enter__(self):
        self.busy = [subprocess.Popen(["/usr/bin/python3", "-c", IDLE_CLASS_SPIN]) for _ in range(os.cpu_count() or 2)]
        return self

    def __exit__(self, *exc):
        for p in self.busy:
            p.kill()
            p.wait()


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

    def counters(self):
        """(bytes, packets) tbf has let through so far, as tbf counts them: whole packets, their
        headers (Ethernet, IP, TCP) included, both directions and both connections."""
        st = json.loads(self.run("tc", "-s", "-j", "qdisc", "show", "dev", "lo").stdout)[0]
        return st["bytes"], st["packets"]


class VethPair:
    """Two namespaces joined by a veth pair: the server's side at 10.77.0.1, the slow viewer's at
    10.77.0.2, both ends MTU 1500 and shaped by tbf to `rate` bytes/s. Inside the server's
    namespace, connections to 10.77.0.1 go over its own loopback, unshaped: the fast viewers.
    Both namespaces are removed on exit whatever happens."""

    def __init__(self, rate):
        self.server, self.slow = f"tilecast-srv-{os.getpid()}", f"tilecast-slow-{os.getpid()}"
        self.rate = rate

    def __enter__(self):
        sh("ip", "netns", "add", self.server)
        sh("ip", "netns", "add", self.slow)
        try:
            a, b = f"tca{os.getpid() % 100000}", f"tcb{os.getpid() % 100000}"
            sh("ip", "link", "add", a, "netns", self.server, "type", "veth", "peer", "name", b, "netns", self.slow)
            burst = max(3000, self.rate // 100)
            for ns, dev, addr in ((self.server, a, "10.77.0.1/24"), (self.slow, b, "10.77.0.2/24")):
                ex = lambda *c: sh("ip", "netns", "exec", ns, *c)  # noqa: E731
                ex("ip", "link", "set", "lo", "up")
                ex("ip", "link", "set", dev, "mtu", "1500")
                ex("ip", "addr", "add", addr, "dev", dev)
                ex("ip", "link", "set", dev, "up")
                ex("tc", "qdisc", "add", "dev", dev, "root", "tbf", "rate", f"{self.rate * 8}bit", "burst", str(burst),
                   "latency", "2s")
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def __exit__(self, *exc):
        for ns in (self.server, self.slow):
            sh("ip", "netns", "del", ns, check=False)

    def command(self, ns, *cmd):
        return ["ip", "netns", "exec", ns, *cmd]


class Keys:
    """CURVE keys for one run (`tilecast keygen`, in a temporary folder removed on exit): the
    server's pair, one viewer pair that the server admits (its .pub in the allow folder), and the
    options that give them to `serve`, to `view` and to the control clients below."""

    def __init__(self, tilecast):
        self.tilecast = tilecast

    def __enter__(self):
        import tempfile
        self.dir = tempfile.mkdtemp(prefix="tilecast-link-keys-")
        os.chmod(self.dir, 0o755)  # the processes in the namespaces run as the same user: readable is enough
        allow = os.path.join(self.dir, "allow")
        os.mkdir(allow)
        for name in ("server", "viewer"):
            sh(self.tilecast, "keygen", os.path.join(self.dir, name))
        os.replace(os.path.join(self.dir, "viewer.pub"), os.path.join(allow, "viewer.pub"))
        self.serve = ["--key", os.path.join(self.dir, "server.key"), "--allow", allow]
        self.view = ["--key", os.path.join(self.dir, "viewer.key"), "--server-key", os.path.join(self.dir, "server.pub")]
        self.client = [os.path.join(self.dir, "viewer.key"), os.path.join(self.dir, "server.pub")]
        return self

    def __exit__(self, *exc):
        import shutil
        shutil.rmtree(self.dir, ignore_errors=True)


class NoKeys:
    """--curve off: plain TCP (a namespace bind then needs `serve --insecure`)."""
    serve, view, client = ["--insecure"], [], []

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        pass


# The start of the two control clients below (run inside the server's namespace, with Debian's
# python3-zmq): a DEALER to the endpoint in argv[1], with CURVE when argv[-2:] name this client's
# secret certificate and the server's public one, a request/reply helper, hello.
CONTROL_CLIENT = r"""
import json, statistics, sys, time
import zmq, zmq.auth
s = zmq.Context().socket(zmq.DEALER)
s.setsockopt(zmq.LINGER, 0)
if len(sys.argv) > 2 and sys.argv[-1].endswith(".pub"):
    s.curve_publickey, s.curve_secretkey = zmq.auth.load_certificate(sys.argv[-2])
    s.curve_serverkey = zmq.auth.load_certificate(sys.argv[-1])[0]
s.connect(sys.argv[1])
def ask(o):
    s.send(json.dumps(o).encode())
    if not s.poll(10000):
        raise SystemExit("no reply from the server")
    return json.loads(s.recv_multipart()[0])
ask({"type": "hello"})
"""

# R measured in the server itself: set_camera with no viewer following, then the server's own
# renderMs of that frame (frame_stats), the median of n.
SERVER_RENDER = CONTROL_CLIENT + r"""
azimuth, n = float(sys.argv[2]), int(sys.argv[3])
ms = []
for _ in range(n):
    epoch = ask({"type": "set_camera", "azimuth": azimuth})["epoch"]
    for _ in range(3000):  # bounded: 30 s
        st = ask({"type": "frame_stats"})
        if st["epoch"] == epoch and st["done"]:
            ms.append(st["renderMs"])
            break
        time.sleep(0.01)
print(statistics.median(ms))
"""


# R at the viewers' cadence: for each "AZIMUTH GAP" line on stdin, wait GAP seconds with the server
# idle, turn the camera and print the server's renderMs of that frame. A frame that follows seconds
# of idleness renders slower on this VM than one that follows another frame (bench/link/idle_render.py),
# so a slow viewer's seconds between frames need the same seconds in the control.
CADENCE = CONTROL_CLIENT + r"""
for line in sys.stdin:
    azimuth, gap = map(float, line.split())
    time.sleep(gap)
    epoch = ask({"type": "set_camera", "azimuth": azimuth})["epoch"]
    for _ in range(3000):  # bounded: 30 s
        st = ask({"type": "frame_stats"})
        if st["epoch"] == epoch and st["done"]:
            print(st["renderMs"], flush=True)
            break
        time.sleep(0.01)
    else:
        print("nan", flush=True)
"""


def server_render_ms(command, endpoint, azimuth, keys, n=5):
    """R: the server's render time of this camera with no viewer, median of n frames."""
    out = sh(*command("/usr/bin/python3", "-c", SERVER_RENDER, endpoint, str(azimuth), str(n), *keys.client))
    return float(out.stdout.strip())


def last_json(text):
    for line in (text or "").strip().splitlines()[::-1]:
        if line.startswith("{"):
            return json.loads(line)
    return None


# A controller, not a viewer: reads azimuths on stdin, sends set_camera for each and prints the
# new epoch and the moment it asked (ms since 1970).
CONTROLLER = CONTROL_CLIENT + r"""
for line in sys.stdin:
    t0 = time.time() * 1000
    reply = ask({"type": "set_camera", "azimuth": float(line)})
    print(json.dumps({"epoch": reply["epoch"], "t0": t0}), flush=True)
"""


def read_line(proc, timeout_s):
    """The next line of proc's stdout, or None after timeout_s."""
    box = []
    t = threading.Thread(target=lambda: box.append(proc.stdout.readline()), daemon=True)
    t.start()
    t.join(timeout_s)
    return box[0] if box else None


def mixed(tilecast, volume, common, rate, runs, timeout_s, slow_delivery, keys, idle_s=0.0):
    """Three viewers on the server's loopback and one behind `rate`. R of every camera is measured
    in the server first, with no viewer. Then the viewers join (view --headless --next --frames:
    long-lived, as real viewers are) and a controller turns the camera once to warm them up and
    then `runs` times, waiting each time until every viewer has the frame. Returns per run R, the
    fast viewers' times from the request to complete, and the slow viewer's."""
    endpoint = "tcp://10.77.0.1:5555"
    azimuths = [30 + 10 * k for k in range(runs)]
    out = []
    with VethPair(rate) as net, serving(net.command(net.server, tilecast, "serve", volume, *common, "--bind", endpoint,
                                                    *keys.serve)) as server:
        r_each = {az: server_render_ms(lambda *c: net.command(net.server, *c), endpoint, az, keys) for az in azimuths}
        # "none": no fourth viewer; "fast": a fourth viewer on the fast side (the control for the
        # fourth process on this machine's two cores); else the slow one with that delivery.
        fourth = {"none": [], "fast": [(net.server, "auto")]}.get(slow_delivery, [(net.slow, slow_delivery)])
        places = [(net.server, "auto")] * 3 + fourth
        viewers = [subprocess.Popen(net.command(ns, tilecast, "view", "--headless", endpoint, "--next", "--frames",
                                                str(runs + 1), "--delivery", d, "--timeout", str(timeout_s),
                                                *keys.view),
                                    stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
                   for ns, d in places]
        controller = subprocess.Popen(net.command(net.server, "/usr/bin/python3", "-c", CONTROLLER, endpoint,
                                                  *keys.client),
                                      stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        try:
            for v in viewers:  # each says when it is in
                joined = read_line(v, 30)
                if not joined or not joined.startswith('{"joined"'):
                    raise SystemExit(f"a viewer did not join: {joined!r}")
            for k, az in enumerate([20] + azimuths):  # the first turn warms the viewers up
                time.sleep(idle_s)  # the control for the slow viewer's seconds between frames
                controller.stdin.write(f"{az}\n")
                controller.stdin.flush()
                asked = json.loads(read_line(controller, 30))
                lines = [read_line(v, timeout_s + 10) for v in viewers]
                stats = [json.loads(x) if x and x.startswith("{") else None for x in lines]
                if k == 0:
                    continue
                if any(not st or not st.get("complete") or st.get("epoch") != asked["epoch"] for st in stats):
                    out.append({"azimuth": az, "r_ms": r_each[az], "fast_ms": None, "slow_ms": None,
                                "error": f"asked {asked}, viewers {stats}"})
                    continue
                times = [st["complete_unix_ms"] - asked["t0"] for st in stats]
                time.sleep(0.05)  # the server prints a frame's line once it is complete: let it come (reporting only)
                served = server.frames.get(asked["epoch"])
                out.append({"azimuth": az, "r_ms": r_each[az], "fast_ms": max(times[:3]), "fast_each": times[:3],
                            "served_ms": served, "slow_ms": times[3] if len(times) > 3 else None, "error": "",
                            # the seconds the server was idle before this run's next frame
                            "gap_s": idle_s + 0.05 + max(0.0, (max(times) - (served or 0)) / 1000)})
        finally:
            for p in viewers + [controller]:
                p.kill()
                p.wait()
        # The control at the same cadence, in the same server with the viewers gone: each run's
        # camera after the idle time that preceded it in the run (the previous run's gap).
        done = [r for r in out if not r["error"]]
        if done:
            cadence = subprocess.run(net.command(net.server, "/usr/bin/python3", "-c", CADENCE, endpoint, *keys.client),
                                     input="".join(f"{r['azimuth']} {prev['gap_s']}\n"
                                                   for prev, r in zip([done[0]] + done, done)),
                                     capture_output=True, text=True, timeout=60 + sum(r["gap_s"] for r in done))
            for r, ms in zip(done, cadence.stdout.split()):
                r["r_cadence_ms"] = float(ms)
    return out


def namespaces_allowed():
    probe = f"tilecast-probe-{os.getpid()}"
    ok = subprocess.run(["ip", "netns", "add", probe], capture_output=True).returncode == 0
    if ok:
        subprocess.run(["ip", "netns", "del", probe], capture_output=True)
    return ok


def render_ms(tilecast, volume, common, azimuth):
    return bench_common.frame_ms(bench_common.render_stats(tilecast, [volume, *common, "--azimuth", str(azimuth)], 5))


@contextlib.contextmanager
def serving(command):
    """`tilecast serve` running until the block ends; yields once its first frame is out (the
    viewers join after it, as a user's would)."""
    server = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            line = server.stdout.readline()
            if not line:
                raise SystemExit(f"tilecast serve ended: rc {server.poll()}")
            if line.startswith("frame 1:"):
                break
        # Keep reading its output, so that a full pipe never blocks it; its per-frame lines
        # ("frame E: WxH, R ms render, ...") are kept by epoch.
        server.frames = {}

        def drain():
            for line in server.stdout:
                if line.startswith("frame ") and " ms render" in line:
                    head, rest = line.split(":", 1)
                    server.frames[int(head.split()[1])] = float(rest.split(",")[1].split()[0])
        threading.Thread(target=drain, daemon=True).start()
        yield server
    finally:
        server.terminate()
        try:
            server.wait(timeout=10)
        except subprocess.TimeoutExpired:
            server.kill()


@contextlib.contextmanager
def relayed(ns, delay_ms, loss):
    """With a delay or loss: bench/link/delay_relay.py in the namespace, from 127.0.0.2 to
    127.0.0.1 on both of the server's ports; yields the endpoint viewers use and the server's
    bind arguments."""
    if not delay_ms and not loss:
        yield f"tcp://127.0.0.1:{PORT}", ["--bind", f"tcp://127.0.0.1:{PORT}"]
        return
    relay = subprocess.Popen(ns.command("/usr/bin/python3", os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                                         "delay_relay.py"),
                                        "--listen", "127.0.0.2", "--target", "127.0.0.1", "--ports",
                                        f"{PORT},{PORT + 1}", "--delay-ms", str(delay_ms), "--loss", str(loss)),
                             stdout=subprocess.PIPE, text=True)
    try:
        relay.stdout.readline()  # it listens
        # The server advertises the relay's address for its tiles, so both connections go through it.
        yield f"tcp://127.0.0.2:{PORT}", ["--bind", f"tcp://127.0.0.1:{PORT}", "--advertise", "127.0.0.2"]
    finally:
        relay.kill()
        relay.wait()


def one_rate(tilecast, volume, common, rate, runs, timeout_s, delivery, keys, delay_ms=0.0, loss=0.0):
    rows = []
    # Through the relay every byte crosses the shaped loopback twice (viewer-relay, relay-server):
    # a bucket of twice the rate gives the link `rate`.
    shaped = rate * 2 if delay_ms or loss else rate
    with ShapedNamespace(shaped) as ns, relayed(ns, delay_ms, loss) as (endpoint, bind), \
            serving(ns.command(tilecast, "serve", volume, *common, *bind, *keys.serve)):
        for run in range(runs):
            azimuth = 30 + 10 * run  # a new camera each run, so a new frame
            before = ns.counters()
            v = ns.run(tilecast, "view", "--headless", endpoint, "--azimuth", str(azimuth),
                       "--timeout", str(timeout_s), "--delivery", delivery, *keys.view, check=False,
                       timeout=timeout_s + 30)
            after = ns.counters()
            rows.append({"azimuth": azimuth, "rc": v.returncode, "stats": last_json(v.stdout),
                         "wire_bytes": after[0] - before[0], "wire_packets": after[1] - before[1],
                         "error": (v.stderr.strip().splitlines() or [""])[-1] if v.returncode else ""})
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
    p.add_argument("--delivery", default="auto")
    p.add_argument("--mixed", type=int, default=0, metavar="RATE",
                   help="instead: three fast viewers and one behind RATE bytes/s (two namespaces, a veth pair), "
                        "the slow one with each --delivery (the controls: none, without a fourth viewer; fast, "
                        "with a fourth on the fast side)")
    p.add_argument("--delay-ms", type=float, default=0.0,
                   help="one-way delay added by bench/link/delay_relay.py (both connections, both directions)")
    p.add_argument("--loss", type=float, default=0.0,
                   help="... and the chance that a segment's worth of data stalls a retransmission time")
    p.add_argument("--idle", type=float, default=0.0, metavar="S",
                   help="with --mixed: wait S seconds before each camera turn (as long as the slow viewer takes)")
    p.add_argument("--curve", choices=["on", "off"], default="on",
                   help="CURVE keys on every socket (the default, as a deployment across machines has them); "
                        "off: plain TCP, the server started with --insecure")
    p.add_argument("--awake", action="store_true",
                   help="keep every core from halting throughout (class Awake: a SCHED_IDLE spinner per core), "
                        "R and the viewers alike")
    p.add_argument("--csv", help="write every viewer's times here")
    p.add_argument("--plot", help="draw first pixel, 30 %% and complete against the link rate into this PNG")
    p.add_argument("--data", default=bench_common.DEFAULT_DATA)
    a = p.parse_args()
    if not namespaces_allowed():
        print("shaped_link: cannot make network namespaces here (needs root or CAP_NET_ADMIN); skipped")
        return
    with Awake() if a.awake else contextlib.nullcontext():
        measure(a)


def measure(a):
    tilecast = os.path.abspath(a.tilecast)
    volume = bench_common.ct_head_or_phantom(a.data)
    keys = Keys(tilecast) if a.curve == "on" else NoKeys()
    common = ["--size", a.size, "--tf", a.tf]
    print(bench_common.machine_line())
    print(f"volume {volume}, {a.size}, {a.tf}; {a.runs} viewers per rate, each joining after the first frame "
          "and turning the camera (azimuth 30, 40, ...)"
          + (f"; relay: {a.delay_ms:g} ms one-way delay, loss {a.loss:g}" if a.delay_ms or a.loss else "")
          + ("; CURVE on both connections" if a.curve == "on" else "; plain TCP, no CURVE")
          + ("; cores kept awake (a SCHED_IDLE spinner per core)" if a.awake else ""))
    r_each = [render_ms(tilecast, volume, common, 30 + 10 * k) for k in range(a.runs)]
    r_ms = statistics.median(r_each)
    print(f"R (render time of these views with no viewer, median): {r_ms:.1f} ms "
          f"({', '.join(f'{r:.1f}' for r in r_each)})")
    if a.mixed:
        label = f"{a.mixed / 1e6:g} MB/s" if a.mixed >= 1e6 else f"{a.mixed / 1e3:g} KB/s"
        print("R here: the server's own render time of each camera with no viewer (frame_stats, median of 5), "
              "measured in the same server just before the viewers join")
        print("R at the cadence: the same cameras rendered in the same server afterwards, with no viewer, each after "
              "as many idle seconds as the run gave the server before it")
        print(f"\n| slow viewer ({label}) | fast viewers complete ms (median of the slowest of 3) | R ms (median) | "
              "÷ R (median of the runs) | R at the cadence ms (median) | ÷ R at the cadence | slow viewer complete ms | "
              "runs complete | failures |")
        print("|---|---|---|---|---|---|---|---|---|")
        for delivery in a.delivery.split(","):
            with keys:
                rows = mixed(tilecast, volume, common, a.mixed, a.runs, a.timeout, delivery, keys, a.idle)
            ok = [r for r in rows if r["fast_ms"] is not None]
            fast = statistics.median(r["fast_ms"] for r in ok) if ok else None
            slow = statistics.median(r["slow_ms"] for r in ok) if ok and delivery != "none" else None
            fails = "; ".join(sorted({r["error"][:200] for r in rows if r["error"]})) or "none"
            fmt = lambda v: "—" if v is None else f"{v:.0f}"  # noqa: E731
            ratio = statistics.median(r["fast_ms"] / r["r_ms"] for r in ok) if ok else None
            r_med = statistics.median(r["r_ms"] for r in rows)
            paced = [r for r in ok if not math.isnan(r.get("r_cadence_ms", math.nan))]
            rc_med = statistics.median(r["r_cadence_ms"] for r in paced) if paced else None
            rc_ratio = statistics.median(r["fast_ms"] / r["r_cadence_ms"] for r in paced) if paced else None
            print(f"| {delivery} | {fmt(fast)} | {fmt(r_med)} | {'—' if ratio is None else f'{ratio:.2f}'} | "
                  f"{fmt(rc_med)} | {'—' if rc_ratio is None else f'{rc_ratio:.2f}'} | "
                  f"{fmt(slow)} | {len(ok)} of {len(rows)} | {fails} |", flush=True)
            for r in rows:
                each = ", ".join(f"{x:.0f}" for x in r.get("fast_each") or [])
                print(f"  run azimuth {r['azimuth']}: R {r['r_ms']:.0f}, the server's render of this frame "
                      f"{fmt(r.get('served_ms'))}, fast [{each}], slow {fmt(r['slow_ms'])}, "
                      f"R after {r.get('gap_s', 0):.2f} s idle {fmt(r.get('r_cadence_ms'))}", flush=True)
        return
    # B per view: the frame as the stream publishes it once (every tile-level once, the default
    # codec), taken from a stream viewer of the same camera on an unshaped link.
    with keys:
        base = one_rate(tilecast, volume, common, 10**9, a.runs, a.timeout, "stream", keys)
    b_each = [r["stats"]["bytes"] if r["stats"] else None for r in base]
    print(f"B (each view's bytes on the stream, unshaped): {b_each}\n")
    print("| link | delivery | first pixel ms | 30 % of pixels ms | complete ms | viewers complete | bytes (median) | "
          "bound 1.1·B/rate + R ms (median) | runs within the bound | failures |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    table = []  # (rate, delivery, first pixel, 30 %, complete, bound) medians
    every = []  # one row per viewer
    for rate, delivery in [(int(r), d) for r in a.rates.split(",") for d in a.delivery.split(",")]:
        with keys:
            rows = one_rate(tilecast, volume, common, rate, a.runs, a.timeout, delivery, keys, a.delay_ms, a.loss)
        for row in rows:
            st = row["stats"] or {}
            every.append([rate, delivery, row["azimuth"], st.get("first_pixel_ms"), st.get("pixels30_ms"),
                          st.get("complete_ms"), st.get("bytes"), row["rc"]])
        fp, _ = med(rows, "first_pixel_ms")
        p30, _ = med(rows, "pixels30_ms")
        done, n = med(rows, "complete_ms")
        nbytes, _ = med(rows, "bytes")
        fails = "; ".join(sorted({r["error"] for r in rows if r["rc"]})) or "none"
        fmt = lambda v: "—" if v is None else f"{v:.0f}"  # noqa: E731
        label = f"{rate / 1e6:g} MB/s" if rate >= 1e6 else f"{rate / 1e3:g} KB/s"
        bounds = [1.1 * b / rate * 1000 + r if b else None for b, r in zip(b_each, r_each)]
        within = sum(1 for row, bd in zip(rows, bounds)
                     if bd and row["stats"] and 0 <= row["stats"].get("complete_ms", -1) <= bd)
        bound = statistics.median(b for b in bounds if b) if any(bounds) else None
        print(f"| {label} | {delivery} | {fmt(fp)} | {fmt(p30)} | {fmt(done)} | {n} of {len(rows)} | {fmt(nbytes)} | "
              f"{fmt(bound)} | {within} of {len(rows)} | {fails} |", flush=True)
        table.append((rate, delivery, fp, p30, done, bound))
        for row, b in zip(rows, b_each):
            st = row["stats"] or {}
            if st.get("complete_ms", -1) >= 0 and b:
                # What the link carried against B, and how much of the time was the link busy.
                print(f"  run azimuth {row['azimuth']}: complete {st['complete_ms']:.0f} ms; the viewer's bytes "
                      f"{st.get('bytes', 0) / b:.3f} B; tbf carried {row['wire_bytes']} bytes in "
                      f"{row['wire_packets']} packets = {row['wire_bytes'] / b:.3f} B, "
                      f"{row['wire_bytes'] / rate * 1000:.0f} ms at the rate", flush=True)
    if a.csv:
        with open(a.csv, "w") as f:
            f.write("rate_bytes_per_s,delivery,azimuth,first_pixel_ms,pixels30_ms,complete_ms,bytes,rc\n")
            for r in every:
                f.write(",".join("" if v is None else str(v) for v in r) + "\n")
    if a.plot:
        plot(table, a.plot)


def plot(table, path):
    """Response time against the link's rate: one panel per measure, a line per delivery."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(13, 4), sharey=True)
    targets = {"first pixel": {100000: 250, 1000000: 100}, "30 % of pixels": {100000: 2000}}
    for ax, (k, name) in zip(axes, [(2, "first pixel"), (3, "30 % of pixels"), (4, "complete")]):
        for delivery in dict.fromkeys(t[1] for t in table):
            pts = [(t[0], t[k]) for t in table if t[1] == delivery and t[k] is not None]
            if pts:
                ax.plot(*zip(*pts), marker="o", label=delivery)
        if k == 4:
            bounds = sorted({(t[0], t[5]) for t in table if t[5]})
            ax.plot(*zip(*bounds), "k--", label="bound 1.1·B/rate + R")
        for rate, ms in targets.get(name, {}).items():
            ax.plot([rate], [ms], "rv", markersize=9, label="target" if rate == 100000 else None)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("link, bytes per second")
        ax.set_title(name)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("ms after the camera request (median)")
    fig.suptitle("tilecast serve → view --headless through a tbf-shaped network namespace (CT head, 512², ct-bone)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
