#!/usr/bin/env python3
"""A TCP relay that adds delay and loss-like stalls, for links the kernel shapes (this kernel has no
netem). Listens on LISTEN_HOST at each given port and forwards to TARGET_HOST at the same port;
every chunk read from either side is written to the other `--delay-ms` later, in order (a fixed
one-way delay, so the round trip grows by twice that). With `--loss P`, each 1448-byte segment's
worth of data is, with probability P, held a retransmission time longer (`--rto-ms`, 200 ms by
default, as Linux's minimum RTO): what a lost packet costs a TCP stream, whose later bytes wait
behind it (head-of-line blocking). Seeded, so runs repeat.

  bench/link/delay_relay.py --listen 127.0.0.2 --target 127.0.0.1 --ports 5555,5556 \\
      --delay-ms 25 [--loss 0.01] [--seed 1]

Runs until killed. Rate limits stay with tbf on the namespace's interfaces.
"""
import argparse
import asyncio
import random

SEGMENT = 1448


async def pump(reader, writer, delay_s, loss, rto_s, rng):
    """Copies reader to writer, each chunk `delay_s` (plus stalls) after it was read, in order."""
    queue = asyncio.Queue()
    loop = asyncio.get_running_loop()

    async def write_out():
        while True:
            due, data = await queue.get()
            if data is None:
                break
            wait = due - loop.time()
            if wait > 0:
                await asyncio.sleep(wait)
            writer.write(data)
            await writer.drain()
        writer.close()

    sender = asyncio.create_task(write_out())
    last_due = 0.0
    try:
        while True:
            data = await reader.read(65536)
            if not data:
                break
            stall = sum(rto_s for _ in range((len(data) + SEGMENT - 1) // SEGMENT) if loss and rng.random() < loss)
            # In order: a stalled chunk holds back every later one.
            last_due = max(last_due, loop.time() + delay_s + stall)
            await queue.put((last_due, data))
    except ConnectionError:
        pass
    await queue.put((0.0, None))
    await sender


async def serve(listen, target, ports, delay_s, loss, rto_s, seed):
    rng = random.Random(seed)

    def handler(port):
        async def on_connect(client_reader, client_writer):
            try:
                server_reader, server_writer = await asyncio.open_connection(target, port)
            except OSError:
                client_writer.close()
                return
            await asyncio.gather(pump(client_reader, server_writer, delay_s, loss, rto_s, rng),
                                 pump(server_reader, client_writer, delay_s, loss, rto_s, rng),
                                 return_exceptions=True)
        return on_connect

    servers = [await asyncio.start_server(handler(p), listen, p) for p in ports]
    print(f"delay_relay: {listen} -> {target} ports {ports}, delay {delay_s * 1000:g} ms, loss {loss}", flush=True)
    await asyncio.gather(*(s.serve_forever() for s in servers))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--listen", required=True)
    p.add_argument("--target", required=True)
    p.add_argument("--ports", required=True, help="comma-separated")
    p.add_argument("--delay-ms", type=float, default=0)
    p.add_argument("--loss", type=float, default=0)
    p.add_argument("--rto-ms", type=float, default=200)
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    if not 0 <= a.loss < 1:
        raise SystemExit("--loss: expected a probability in [0, 1)")
    asyncio.run(serve(a.listen, a.target, [int(x) for x in a.ports.split(",")], a.delay_ms / 1000, a.loss,
                      a.rto_ms / 1000, a.seed))


if __name__ == "__main__":
    main()
