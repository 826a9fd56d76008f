#!/usr/bin/python3
"""Self-test of tools/tilecast_client.py.

    /usr/bin/python3 tests/transport/test_python_client.py [PATH_TO_TILECAST_BINARY]

Part A needs no server: messages built here by hand from docs/PROTOCOL.md (an encoder independent
of the client's decoder), decoding (fill records too), assembly with pixel replication, rejection
of malformed messages, and the Client against an in-process fake server (sequence gap -> snapshot).
Part B runs only with a tilecast binary that has a `serve` sub-command: it follows a zoomed-out
frame (with fills) from `tilecast serve` and compares it with `tilecast render` of the same view.
"""
import json
import os
import select
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
import unittest
import zlib

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import tilecast_client as tc  # noqa: E402

try:
    import zmq
except ImportError:
    zmq = None

BINARY = None  # set from argv

# ---------------------------------------------------------------- an encoder, from the spec


def new_positions(w, h, levels, level):
    """Brute force: the pixels first rendered at `level`, rows top-down, each left to right."""
    s = (1 << (levels - 1)) >> level
    new = [(x, y) for y in range(h) for x in range(w)
           if x % s == 0 and y % s == 0 and (level == 0 or x % (2 * s) or y % (2 * s))]
    return sorted(new, key=lambda p: (p[1], p[0]))


def colour(x, y):
    return bytes(((x * 13 + 5) & 255, (y * 29 + 1) & 255, (x * y + 7) & 255, 200 + (x + y) % 50))


def tile_level_pixels(w, h, levels, ts, tx, ty, level, fn=colour):
    tw, th = min(ts, w - tx * ts), min(ts, h - ty * ts)
    return b"".join(fn(tx * ts + x, ty * ts + y) for x, y in new_positions(tw, th, levels, level))


def _lz4_len(n):
    out = bytearray()
    while n >= 255:
        out.append(255)
        n -= 255
    out.append(n)
    return bytes(out)


def lz4_sequence(literals, offset=None, mlen=None):
    lit, m = len(literals), (mlen - 4 if mlen is not None else 0)
    token = (min(lit, 15) << 4) | min(m, 15)
    out = bytes([token]) + (_lz4_len(lit - 15) if lit >= 15 else b"") + literals
    if offset is not None:
        out += struct.pack("<H", offset) + (_lz4_len(m - 15) if m >= 15 else b"")
    return out


def lz4_literals(data):
    """A valid LZ4 block of one literal run."""
    return lz4_sequence(data)


def lz4_one_match(data, lit, offset):
    """A block: `lit` literals, one match of `offset` up to the last 5 bytes, 5 literals.
    Asserts that data really repeats that way."""
    mlen = len(data) - lit - 5
    assert mlen >= 4 and 0 < offset <= lit
    out = bytearray(data[:lit])
    for _ in range(mlen):
        out.append(out[-offset])
    assert bytes(out) == data[:lit + mlen], "data does not repeat with this offset"
    return lz4_sequence(data[:lit], offset, mlen) + lz4_sequence(data[-5:])


def record(tx, ty, level, pixels, codec=0, fmt=1, npix=None, raw=None, payload=None, crc=None, reserved=0):
    npix = len(pixels) // (4 if fmt == 1 else 16) if npix is None else npix
    raw = len(pixels) if raw is None else raw
    if payload is None:
        payload = pixels if codec in (0, 3) else lz4_literals(pixels)
    head = struct.pack("<HHBBBBIII", tx, ty, level, fmt, codec, reserved, npix, raw, len(payload))
    crc = zlib.crc32(pixels, zlib.crc32(head)) if crc is None else crc
    return head + struct.pack("<I", crc) + payload


def message(records, w, h, levels, ts, mtype=1, flags=0, epoch=1, seq=1, magic=0x54534354,
            version=4, count=None, reserved=0):
    head = struct.pack("<IHBBQQHHBBHI", magic, version, mtype, flags, epoch, seq, w, h, levels, reserved, ts,
                       len(records) if count is None else count)
    return head + struct.pack("<I", zlib.crc32(head)) + b"".join(records)


def refix_header_crc(msg):
    return msg[:36] + struct.pack("<I", zlib.crc32(msg[:36])) + msg[40:]


def fill_record(w, h, ts, tx, ty, pixel, fmt=1):
    """A fill: every pixel of tile (tx, ty) is `pixel` (one packed pixel)."""
    npix = min(ts, w - tx * ts) * min(ts, h - ty * ts)
    return record(tx, ty, 0, pixel, codec=3, fmt=fmt, npix=npix, raw=npix * len(pixel))


FILL_PIXEL = bytes((9, 8, 7, 0))


def with_fills(fn, ts, fill_tiles):
    """fn, except that the pixels of fill_tiles are all FILL_PIXEL."""
    return lambda x, y: FILL_PIXEL if (x // ts, y // ts) in fill_tiles else fn(x, y)


def frame_records(w, h, levels, ts, codec=0, fill_tiles=()):
    """A whole frame, level by level; the tiles in fill_tiles are one fill each (of FILL_PIXEL),
    sent among the level-0 records."""
    tiles = [(tx, ty) for ty in range(-(-h // ts)) for tx in range(-(-w // ts))]
    return [fill_record(w, h, ts, tx, ty, FILL_PIXEL) if (tx, ty) in fill_tiles else
            record(tx, ty, k, tile_level_pixels(w, h, levels, ts, tx, ty, k), codec=codec)
            for k in range(levels) for tx, ty in tiles if k == 0 or (tx, ty) not in fill_tiles]


# ---------------------------------------------------------------- Part A


def best_grid(frame):
    """The frame's best level per tile, as rows of columns."""
    return [[frame.best_level(tx, ty) for tx in range(frame.tiles_x)] for ty in range(frame.tiles_y)]


class LatticeTest(unittest.TestCase):
    def test_counts_8x8_in_4_levels(self):
        self.assertEqual([len(tc.lattice_positions(8, 8, 4, 8, k)) for k in range(4)], [1, 3, 12, 48])
        self.assertEqual([tc.new_pixels(8, 8, 4, k) for k in range(4)], [1, 3, 12, 48])

    def test_lattice_order_matches_the_spec(self):
        for levels, ts in ((1, 16), (3, 4), (3, 8), (4, 8), (5, 16)):
            for w, h in ((ts, ts), (1, 1), (3, ts), (ts, min(5, ts)), (ts - 1, 2)):
                for k in range(levels):
                    got = tc.lattice_positions(w, h, levels, ts, k)
                    self.assertEqual(got, new_positions(w, h, levels, k), (levels, ts, w, h, k))
                    self.assertEqual(len(got), tc.new_pixels(w, h, levels, k))
                covered = sorted(p for k in range(levels) for p in tc.lattice_positions(w, h, levels, ts, k))
                self.assertEqual(covered, sorted((x, y) for x in range(w) for y in range(h)))


class Lz4Test(unittest.TestCase):
    def check(self, block, data):
        self.assertEqual(tc.lz4_block_decompress(block, len(data)), data)
        if tc._lz4 is not None:  # cross-check the hand-made blocks against liblz4
            self.assertEqual(tc._lz4.decompress(block, uncompressed_size=len(data)), data)
        self.assertEqual(tc._lz4_decompress(block, len(data)), data)

    def test_valid_blocks(self):
        noise = bytes((i * 73 + 11) % 251 for i in range(700))
        self.check(lz4_literals(b""), b"")
        self.check(lz4_literals(noise[:14]), noise[:14])
        self.check(lz4_literals(noise[:15]), noise[:15])
        self.check(lz4_literals(noise), noise)  # literal length with 255-extensions
        rep = noise[:8] * 2 + noise[8:13]  # non-overlapping match (offset 8, length 8)
        self.check(lz4_one_match(rep, 8, 8), rep)
        run = b"\x01\x02\x03\x04" * 300 + b"tail!"  # overlapping match, length with extensions
        self.check(lz4_one_match(run, 4, 4), run)

    def test_corrupt_blocks(self):
        data = b"abcd" * 10 + b"12345"
        good = lz4_one_match(data, 4, 4)
        bad = {
            "offset 0": good[:6] + b"\0\0" + good[8:],
            "offset past the output": good[:6] + b"\x09\0" + good[8:],
            "truncated": good[:-1],
            "ends after a match": good[:-6],
            "empty": b"",
        }
        for name, block in bad.items():
            with self.assertRaises(ValueError, msg=name):
                tc.lz4_block_decompress(block, len(data))
            with self.assertRaises(ValueError, msg=name):
                tc._lz4_decompress(block, len(data))
        with self.assertRaises(ValueError):  # decodes to more than rawSize
            tc.lz4_block_decompress(good, len(data) - 1)
        with self.assertRaises(ValueError):  # decodes to fewer than rawSize
            tc._lz4_decompress(good, len(data) + 1)


W, H, L, T = 19, 10, 3, 8  # 3 × 2 tiles, partial at the right (3 px) and bottom (2 px); cell 4


class DecodeTest(unittest.TestCase):
    def test_round_trip_none_and_lz4(self):
        for codec in (0, 1):
            recs = frame_records(W, H, L, T, codec)
            msg = message(recs, W, H, L, T, flags=1, epoch=7, seq=42)
            h, out = tc.decode_message(msg)
            self.assertEqual((h["type"], h["flags"], h["epoch"], h["sequence"], h["width"], h["height"],
                              h["levels"], h["tile_size"], h["record_count"]), (1, 1, 7, 42, W, H, L, T, len(recs)))
            for r in out:
                self.assertEqual(r["codec"], codec)
                self.assertEqual(r["pixels"], tile_level_pixels(W, H, L, T, r["tile_x"], r["tile_y"], r["level"]))

    def test_uniform_tile_with_an_lz4_match(self):
        px = b"\x10\x20\x30\xff" * 48  # 8 × 8 tile, level 3 of 4
        msg = message([record(0, 0, 3, px, codec=1, payload=lz4_one_match(px, 4, 4))], 8, 8, 4, 8)
        self.assertEqual(tc.decode_message(msg)[1][0]["pixels"], px)

    def test_rgba32f_record(self):
        vals = [0.0, 0.5, 1.0, 1.0] * 1
        px = struct.pack("<4f", *vals)
        h, recs = tc.decode_message(message([record(0, 0, 0, px, fmt=2)], 4, 4, 3, 4))
        self.assertEqual(recs[0]["format"], 2)
        self.assertEqual(tc._to_rgba8(recs[0]), bytes([0, 128, 255, 255]))

    def test_fill_records(self):
        px32 = struct.pack("<4f", 0.25, 0.5, 1.0, 0.0)
        recs = [fill_record(W, H, T, 2, 1, FILL_PIXEL),  # the partial corner tile: 3 x 2 pixels
                fill_record(W, H, T, 0, 0, px32, fmt=2),
                record(1, 0, 0, tile_level_pixels(W, H, L, T, 1, 0, 0))]
        h, out = tc.decode_message(message(recs, W, H, L, T))
        self.assertEqual([(r["tile_x"], r["tile_y"], r["level"], r["codec"], r["pixel_count"]) for r in out],
                         [(2, 1, 0, 3, 6), (0, 0, 0, 3, 64), (1, 0, 0, 0, 4)])
        self.assertEqual(out[0]["pixels"], FILL_PIXEL)
        self.assertEqual(tc._to_rgba8(out[1]), bytes([64, 128, 255, 0]))
        f = tc.Frame.from_header(h)
        for r in out:
            f.apply(r)
        self.assertEqual(best_grid(f), [[L - 1, 0, -1], [-1, -1, L - 1]])
        self.assertEqual(f.pixels, 6 + 64 + 4)  # level 0 of a tile of 3 levels: 4 pixels
        self.assertEqual(bytes(f.rgba[4 * (9 * W + 18):4 * (9 * W + 19)]), FILL_PIXEL)
        self.assertEqual(bytes(f.rgba[4 * (7 * W + 7):4 * (7 * W + 8)]), bytes([64, 128, 255, 0]))

    def test_malformed_fill_records_are_rejected(self):
        good = fill_record(W, H, T, 2, 1, FILL_PIXEL)
        tc.decode_message(message([good], W, H, L, T))
        fill = lambda **kw: message([record(2, 1, kw.pop("level", 0), kw.pop("px", FILL_PIXEL), codec=3,
                                            npix=kw.pop("npix", 6), raw=kw.pop("raw", 24), **kw)], W, H, L, T)
        cases = {
            "level: 1 is not 0": fill(level=1),
            "pixelCount: 1 should be 6": fill(npix=1, raw=4),  # level 0's count, not the tile's
            "rawSize": fill(raw=4),
            "payloadSize: 8 is not one pixel": fill(px=FILL_PIXEL * 2),
            "payloadSize: 0 is not one pixel": fill(px=b""),
            "recordCrc": fill(crc=zlib.crc32(FILL_PIXEL * 6, zlib.crc32(good[:20]))),  # over the tile: wrong
        }
        for field, data in cases.items():
            with self.assertRaisesRegex(ValueError, field, msg=f"{field} not rejected"):
                tc.decode_message(data)

    def test_malformed_messages_are_rejected(self):
        px0 = tile_level_pixels(W, H, L, T, 0, 0, 0)
        px1 = tile_level_pixels(W, H, L, T, 2, 1, 1)  # partial tile, level 1
        good = message([record(0, 0, 0, px0), record(2, 1, 1, px1, codec=1)], W, H, L, T)
        tc.decode_message(good)
        hdr = lambda **kw: message([record(0, 0, 0, px0)], kw.pop("w", W), kw.pop("h", H), kw.pop("levels", L),
                                   kw.pop("ts", T), **kw)
        one = lambda **kw: message([record(0, 0, kw.pop("level", 0), kw.pop("px", px0), **kw)], W, H, L, T)
        flipped = bytearray(good)
        flipped[-1] ^= 1
        cases = {
            "magic": hdr(magic=0x54534355),
            "version: 1": hdr(version=1),  # no fills yet
            "version: 2": hdr(version=2),  # the older parameter table
            "version: 3": hdr(version=3),  # no fetch
            "version: 5": hdr(version=5),
            "headerCrc": good[:36] + bytes([good[36] ^ 1]) + good[37:],
            "type": hdr(mtype=4),
            "flags": hdr(flags=4),
            "width": hdr(w=0),
            "levels": hdr(levels=9),
            "reserved": hdr(reserved=1),
            "tileSize": hdr(ts=6),
            "recordCount": hdr(count=3),
            "size": good[:39],
            "payload": good[:-1],  # truncated inside the last payload
            "tileX": message([record(3, 0, 0, px0)], W, H, L, T),
            "level": one(level=3),
            "pixelFormat": one(fmt=3),
            "codec": one(codec=5),
            "reserved \\(byte 7\\)": one(reserved=1),
            "pixelCount": one(npix=2, px=px0 + px0),
            "rawSize": one(raw=8),
            "payloadSize": one(payload=px0 + b"\0"),
            "recordCrc": refix_header_crc(bytes(flipped)),
            "lz4": message([record(2, 1, 1, px1, codec=1, payload=lz4_literals(px1)[:-1])], W, H, L, T),
            "trailing": good + b"\0",
        }
        # two records promised, room for both headers, but the second one runs past the end
        cases["record 1: header"] = message([record(0, 0, 0, px0)], W, H, L, T, count=2) + b"\0" * 8
        if tc._zstd is None:
            cases["zstandard"] = one(codec=2, payload=b"\x28\xb5\x2f\xfd")
        for field, data in cases.items():
            with self.assertRaisesRegex(ValueError, field, msg=f"{field} not rejected"):
                tc.decode_message(data)


class FrameTest(unittest.TestCase):
    def decoded(self, level, epoch=1):
        tiles = [(tx, ty) for ty in range(2) for tx in range(3)]
        recs = [record(tx, ty, level, tile_level_pixels(W, H, L, T, tx, ty, level)) for tx, ty in tiles]
        return tc.decode_message(message(recs, W, H, L, T, epoch=epoch))

    def expect(self, frame, level):
        s = (1 << (L - 1)) >> level
        want = b"".join(colour(x - x % s, y - y % s) for y in range(H) for x in range(W))
        self.assertEqual(bytes(frame.rgba), want, f"image after level {level}")

    def test_progressive_assembly_with_replication(self):
        h, recs = self.decoded(0)
        f = tc.Frame.from_header(h)
        self.assertEqual(best_grid(f), [[-1] * 3] * 2)
        for k in range(L):
            h, recs = self.decoded(k)
            self.assertFalse(f.complete)
            for r in recs:
                f.apply(r)
            self.expect(f, k)
        self.assertTrue(f.complete)
        self.assertEqual(f.pixels, W * H)
        self.assertEqual(len(f.rgb()), W * H * 3)

    def test_levels_out_of_order_wait_and_snapshot_replaces(self):
        f = tc.Frame.from_header(self.decoded(0)[0])
        for r in self.decoded(1)[1]:
            f.apply(r)  # level 1 before level 0: held back
        self.assertEqual(f.best_level(0, 0), -1)
        self.assertEqual(bytes(f.rgba), bytes(W * H * 4))
        for r in self.decoded(0)[1]:
            f.apply(r)
        self.assertEqual(best_grid(f), [[1] * 3] * 2)
        self.expect(f, 1)
        for r in self.decoded(0)[1]:  # a replacing record resets its tile
            f.apply(r, replace_tile=True)
        self.assertEqual(best_grid(f), [[0] * 3] * 2)
        self.expect(f, 0)

    def test_levels_without_pixels_count_as_present(self):
        f = tc.Frame(1, 9, 9, 4, 8)  # tiles (1, *) and (*, 1) are partial; (1, 1) is one pixel
        self.assertEqual([tc.new_pixels(1, 1, 4, k) for k in range(4)], [1, 0, 0, 0])
        for ty in range(2):
            for tx in range(2):
                for k in range(4):
                    px = tile_level_pixels(9, 9, 4, 8, tx, ty, k)
                    if px or (tx, ty) != (1, 1):  # a sender may leave out empty tile-levels
                        f.apply(tc.decode_message(message([record(tx, ty, k, px)], 9, 9, 4, 8))[1][0])
        self.assertTrue(f.complete)
        self.assertEqual(bytes(f.rgba), b"".join(colour(x, y) for y in range(9) for x in range(9)))

    def test_ppm_and_png_writers(self):
        f = tc.Frame.from_header(self.decoded(0)[0])
        for k in range(L):
            for r in self.decoded(k)[1]:
                f.apply(r)
        with tempfile.TemporaryDirectory() as d:
            f.write_ppm(os.path.join(d, "f.ppm"))
            with open(os.path.join(d, "f.ppm"), "rb") as fp:
                self.assertEqual(fp.read(), b"P6\n19 10\n255\n" + f.rgb())
            f.write_png(os.path.join(d, "f.png"))
            self.assertEqual(read_png(os.path.join(d, "f.png")), (W, H, 3, f.rgb()))


class TrustNothingTest(unittest.TestCase):
    """Findings 2 and 4 of issue 12, in the Python client: a record that disagrees with its frame
    is refused, and an announced frame costs nothing until its pixels come."""

    def test_an_announced_frame_allocates_nothing_and_oversized_ones_are_refused(self):
        f = tc.Frame(1, 8192, 8192, 5, 16)
        self.assertEqual(f.allocated, 0)
        with self.assertRaisesRegex(ValueError, "width/height"):
            tc.Frame(1, 16384, 16, 5, 16)
        with self.assertRaisesRegex(ValueError, "width/height"):
            tc.decode_message(message([], 16384, 16384, 1, 16))

    def test_a_record_beyond_the_frames_levels_is_refused_without_harm(self):
        # A frame of one level, tile 16; then a record of level 1 (as a 2-level, tile-2 message says).
        f = tc.Frame(1, 16, 16, 1, 16)
        f.apply(tc.decode_message(message([record(0, 0, 0, tile_level_pixels(16, 16, 1, 16, 0, 0, 0))],
                                          16, 16, 1, 16))[1][0])
        self.assertTrue(f.complete)
        before = bytes(f.rgba)
        alien = dict(tile_x=0, tile_y=0, level=1, format=1, codec=0, pixel_count=3, pixels=bytes(12))
        with self.assertRaisesRegex(ValueError, "level 1"):
            f.apply(alien)
        self.assertEqual(bytes(f.rgba), before)

    def test_check_parameters_names_the_field(self):
        tc.check_parameters("set_params", {"step": 0.5, "size": [64, 32], "background": [0, 0.5, 1],
                                           "crop": [-10, 10, -5, 5, 0, 20], "clip": [[0, 0, 1, 4], [1, 0, 0, -3]]})
        tc.check_parameters("set_params", {"crop": [], "clip": []})
        for fields, name in (({"stepMm": 1}, "stepMm"), ({"background": [1e308, 0, 0]}, "background"),
                             ({"size": [16384, 16]}, "size"), ({"shade": 1}, "shade"), ({"mode": "x"}, "mode"),
                             ({"azimuth": 1}, "azimuth"), ({"crop": [0, 1, 0, 1]}, "crop"),
                             ({"clip": [0, 0, 1, 4]}, "clip"), ({"clip": [[0, 0, 1, 4]] * 7}, "clip")):
            with self.assertRaisesRegex(ValueError, "^" + name, msg=str(fields)):
                tc.check_parameters("set_params", fields)
        with self.assertRaisesRegex(ValueError, "^azimuth"):
            tc.check_parameters("set_camera", {"azimuth": float("nan")})


FAKE_FILLS = {(1, 0), (2, 1)}  # tiles of the fake server's frame that are empty: one fill each


class FakeServer(threading.Thread):
    """ROUTER + XPUB speaking the protocol for one frame (with fills); publishes after the first
    snapshot once the subscription has arrived, and drops message `skip` (as a full HWM would)."""

    def __init__(self, skip_index=2, broken_snapshots=False):
        super().__init__(daemon=True)
        self.ctx = zmq.Context.instance()
        self.router, self.xpub = self.ctx.socket(zmq.ROUTER), self.ctx.socket(zmq.XPUB)
        for s in (self.router, self.xpub):
            s.setsockopt(zmq.LINGER, 0)
            s.bind("tcp://127.0.0.1:*")
        self.control = self.router.getsockopt(zmq.LAST_ENDPOINT).decode()
        self.pub = self.xpub.getsockopt(zmq.LAST_ENDPOINT).decode()
        recs = frame_records(W, H, L, T, codec=1, fill_tiles=FAKE_FILLS)
        self.stream = [(recs[i], i == len(recs) - 1) for i in range(len(recs))]
        self.skip, self.first_seq = skip_index, 100
        self.sent = 0  # stream messages "published" so far (including the dropped one)
        self.broken_snapshots, self.snapshots = broken_snapshots, 0
        self.stop, self.error = threading.Event(), None

    def snapshot_parts(self, rid):
        parts = [message([r for r, _ in self.stream[:self.sent]], W, H, L, T, mtype=2, flags=2, epoch=5,
                         seq=self.first_seq + self.sent - 1)] if self.sent else []
        if self.broken_snapshots and self.sent:
            # The frame's epoch, but 2 levels in tiles of 2 with a level-1 record (finding 2 of issue
            # 12): a snapshot that does not fit the frame it claims to be.
            parts = [message([record(0, 0, 1, tile_level_pixels(W, H, 2, 2, 0, 0, 1))], W, H, 2, 2, mtype=2,
                             flags=2, epoch=5, seq=self.first_seq + self.sent - 1)]
        return [json.dumps(dict(type="snapshot", epoch=5, sequence=self.first_seq + self.sent - 1,
                                parts=len(parts), id=rid)).encode()] + parts

    def run(self):
        try:
            subscribed = snapshotted = False
            poller = zmq.Poller()
            poller.register(self.router, zmq.POLLIN)
            poller.register(self.xpub, zmq.POLLIN)
            while not self.stop.is_set():
                publishing = subscribed and snapshotted and self.sent < len(self.stream)
                if publishing:
                    rec, last = self.stream[self.sent]
                    if self.sent != self.skip:
                        self.xpub.send(message([rec], W, H, L, T, flags=int(last), epoch=5,
                                               seq=self.first_seq + self.sent))
                    self.sent += 1
                events = dict(poller.poll(0 if publishing else 50))
                if self.xpub in events:
                    subscribed |= self.xpub.recv()[:1] == b"\x01"
                if self.router in events:
                    ident, body = self.router.recv_multipart()
                    req = json.loads(body)
                    if req["type"] == "hello":
                        reply = [json.dumps(dict(type="welcome", version=tc.VERSION, pub=self.pub, epoch=5, width=W,
                                                 height=H, levels=L, tileSize=T, format="rgba8",
                                                 codec="lz4", id=req.get("id"))).encode()]
                    elif req["type"] == "snapshot":
                        reply, snapshotted = self.snapshot_parts(req.get("id")), True
                        self.snapshots += 1
                    else:
                        reply = [json.dumps(dict(type="error", message=f"unknown type {req['type']}",
                                                 id=req.get("id"))).encode()]
                    self.router.send_multipart([ident] + reply)
        except Exception as e:  # reported by the test
            self.error = e
        finally:
            self.router.close(0)
            self.xpub.close(0)


@unittest.skipIf(zmq is None, "pyzmq is not installed (run with /usr/bin/python3)")
class ClientFakeServerTest(unittest.TestCase):
    def test_follow_frame_detect_gap_and_resnapshot(self):
        srv = FakeServer()
        srv.start()
        try:
            with tc.Client(timeout_s=5) as c:
                w = c.connect(srv.control)
                self.assertEqual((w["width"], w["pub"]), (W, srv.pub))
                frame = c.wait_complete(10)
                self.assertIsNotNone(frame, "frame did not complete")
                expected = with_fills(colour, T, FAKE_FILLS)
                self.assertEqual(bytes(frame.rgba), b"".join(expected(x, y) for y in range(H) for x in range(W)))
                self.assertEqual(frame.epoch, 5)
                self.assertGreaterEqual(c.stats["fills"], len(FAKE_FILLS))
                self.assertEqual(c.stats["gaps"], 1)
                self.assertGreaterEqual(c.stats["snapshots"], 2)
                self.assertEqual(c.stats["rejected"], 0)
                with self.assertRaisesRegex(RuntimeError, "unknown type"):
                    c.request({"type": "nonsense"})
        finally:
            srv.stop.set()
            srv.join(5)
        self.assertIsNone(srv.error)


@unittest.skipIf(zmq is None, "pyzmq is not installed (run with /usr/bin/python3)")
class SnapshotBackoffTest(unittest.TestCase):
    def test_a_server_whose_snapshots_never_fit_is_not_asked_again_at_once(self):
        # Finding 5 of issue 12: every snapshot is inconsistent; without back-off the client asks
        # again at once, thousands of times a second.
        srv = FakeServer(broken_snapshots=True)
        srv.start()
        try:
            with tc.Client(timeout_s=2) as c:
                c.connect(srv.control)
                start = time.monotonic()
                self.assertIsNone(c.wait_complete(1.5, idle_s=0.05))
                elapsed = time.monotonic() - start
                # 25, 50, 100, ... ms apart: at most a dozen in 1.5 s (and at least one repeat).
                self.assertLessEqual(srv.snapshots, 12, f"{srv.snapshots} snapshot requests in {elapsed:.2f} s")
                self.assertGreaterEqual(srv.snapshots, 2)
                self.assertGreater(c.stats["rejected"], 0)
        finally:
            srv.stop.set()
            srv.join(5)
        self.assertIsNone(srv.error)


# ---------------------------------------------------------------- Part B


def read_png(path):
    """Decodes an 8-bit, non-interlaced RGB or RGBA PNG: (width, height, channels, bytes)."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(f"{path}: not a PNG")
    at, idat, ihdr = 8, b"", None
    while at < len(data):
        n, kind = struct.unpack(">I4s", data[at:at + 8])
        body = data[at + 8:at + 8 + n]
        if kind == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        at += 12 + n
    w, h, depth, ctype, _, _, interlace = ihdr
    if depth != 8 or ctype not in (2, 6) or interlace:
        raise ValueError(f"{path}: only 8-bit non-interlaced RGB/RGBA PNGs are supported")
    bpp = 3 if ctype == 2 else 4
    raw, stride, out, prev = zlib.decompress(idat), w * bpp, bytearray(), bytearray(w * bpp)
    for y in range(h):
        ftype, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b, c = prev[i], (prev[i - bpp] if i >= bpp else 0)
            if ftype == 1:
                line[i] = (line[i] + a) & 255
            elif ftype == 2:
                line[i] = (line[i] + b) & 255
            elif ftype == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif ftype == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
            elif ftype != 0:
                raise ValueError(f"{path}: filter type {ftype}")
        out += line
        prev = line
    return w, h, bpp, bytes(out)


def read_line(proc, timeout_s):
    """The first stdout line of proc, waiting at most timeout_s."""
    buf, deadline = b"", time.monotonic() + timeout_s
    while b"\n" not in buf:
        left = deadline - time.monotonic()
        if left <= 0 or proc.poll() is not None and not select.select([proc.stdout], [], [], 0)[0]:
            break
        if select.select([proc.stdout], [], [], left)[0]:
            chunk = os.read(proc.stdout.fileno(), 4096)
            if not chunk:
                break
            buf += chunk
    return buf.split(b"\n", 1)[0].decode(errors="replace")


def find_endpoint(info, *keys):
    for k in keys:
        v = info.get(k)
        if isinstance(v, str) and v.startswith("tcp://"):
            return v
    return None


class ServerTest(unittest.TestCase):
    SIZE, AZ, EL, ZOOM = (64, 48), 30.0, 20.0, 0.6  # zoomed out: the corner tiles are empty

    def setUp(self):
        if not BINARY:
            self.skipTest("no tilecast binary given")
        if zmq is None:
            self.skipTest("pyzmq is not installed")
        top = subprocess.run([BINARY, "--help"], capture_output=True, text=True, timeout=10).stdout
        if not any(line.split()[:1] == ["serve"] for line in top.splitlines()):
            self.skipTest(f"{BINARY} has no 'serve' sub-command yet")
        self.help = subprocess.run([BINARY, "serve", "--help"], capture_output=True, text=True, timeout=10).stdout

    def test_the_client_parameter_table_is_the_servers(self):
        out = subprocess.run([BINARY, "params", "--json"], capture_output=True, text=True, timeout=10, check=True).stdout
        table = {}
        for p in json.loads(out):
            if p["request"] == "command line":  # the command line's inputs: not on the wire
                continue
            kind = p["type"]
            table[p["name"]] = (p["request"], kind, p.get("min"), p.get("max"), p.get("count"),
                                p.get("integer") if kind in ("integer", "numbers", "numbers or []", "list of numbers",
                                                             "lists of numbers") else None,
                                tuple(p["choices"]) if "choices" in p else None)
            if "maxLists" in p:
                self.assertEqual(tc.MAX_LISTS.get(p["name"]), p["maxLists"], f"parameter {p['name']}: lists")
        mine = {k: tuple(None if x is None else x for x in v) for k, v in tc.PARAMETERS.items()}
        self.assertEqual(sorted(mine), sorted(table), "parameter names differ from `tilecast params --json`")
        for name in table:
            self.assertEqual(mine[name], table[name], f"parameter {name}")

    def test_curve_admits_only_allowed_keys(self):
        if not zmq.has("curve"):
            self.skipTest("libzmq without CURVE")
        with tempfile.TemporaryDirectory() as d:
            allow = os.path.join(d, "allow")
            os.mkdir(allow)
            for args in (["keygen", os.path.join(d, "server")], ["keygen", os.path.join(allow, "viewer")],
                         ["keygen", os.path.join(d, "stranger")]):
                subprocess.run([BINARY] + args, check=True, capture_output=True, timeout=10)
            self.assertEqual(os.stat(os.path.join(d, "server.key")).st_mode & 0o777, 0o600)
            cmd = [BINARY, "serve", "phantom:sphere:16", "--bind", "tcp://127.0.0.1:0", "--pub", "tcp://127.0.0.1:0",
                   "--size", "32x32", "--levels", "3", "--key", os.path.join(d, "server.key"), "--allow", allow, "-q"]
            proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
            try:
                control = json.loads(read_line(proc, 10))["control"]
                server_pub = os.path.join(d, "server.pub")
                with tc.Client(timeout_s=5, key=os.path.join(allow, "viewer.key"), server_key=server_pub) as c:
                    c.connect(control)
                    self.assertIsNotNone(c.wait_complete(10), "the allowed key got no frame")
                for key in (os.path.join(d, "stranger.key"), None):
                    kw = dict(key=key, server_key=server_pub) if key else {}
                    with tc.Client(timeout_s=1, **kw) as c:
                        with self.assertRaises(TimeoutError, msg=f"key {key} was let in"):
                            c.connect(control)
                self.assertIsNone(proc.poll(), "the server died")
            finally:
                self.stop(proc)

    def test_frame_matches_render(self):
        has = lambda opt: opt in self.help
        cmd = [BINARY, "serve", "phantom:sphere:32", "--bind", "tcp://127.0.0.1:0"]
        if has("--pub"):
            cmd += ["--pub", "tcp://127.0.0.1:0"]
        if has("--size"):
            cmd += ["--size", "%dx%d" % self.SIZE]
        if has("--levels"):
            cmd += ["--levels", "4"]
        if has("--codec"):
            cmd += ["--codec", "lz4" if tc._zstd is None else "zstd"]
        err = tempfile.TemporaryFile()
        self.addCleanup(err.close)
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=err)
        stderr = lambda: (err.seek(0), err.read()[-2000:].decode(errors="replace").strip())[1]
        try:
            frame = self.follow(proc, cmd, stderr)
        except Exception as e:
            died = proc.poll()
            self.stop(proc)
            if died is not None:
                self.fail(f"tilecast serve died (exit status {died}) during the test: {type(e).__name__}: {e}; "
                          f"stderr: {stderr()!r}")
            raise
        rc = self.stop(proc)
        self.assertIsNotNone(rc, "tilecast serve did not exit within 5 s of SIGTERM (killed)")
        self.assertIn(rc, (0, -signal.SIGTERM, 128 + signal.SIGTERM),
                      f"tilecast serve exited with {rc} on SIGTERM; stderr: {stderr()!r}")
        for f in frame:
            self.compare_with_render(f)

    def follow(self, proc, cmd, stderr):
        line = read_line(proc, 10)
        try:
            info = json.loads(line)
        except ValueError:
            self.fail(f"`{' '.join(cmd)}` did not print a JSON line of endpoints within 10 s; "
                      f"got {line!r}; stderr: {stderr()!r}")
        control, pub = find_endpoint(info, "control", "bind"), find_endpoint(info, "pub", "tiles")
        self.assertIsNotNone(control, f"no control endpoint in {info}")
        with tc.Client(timeout_s=5) as c:
            w = c.connect(control)
            if pub:
                self.assertEqual(c.pub_endpoint, pub, "welcome's 'pub' differs from the printed endpoint")
            epoch = c.set_camera(azimuth=self.AZ, elevation=self.EL, zoom=self.ZOOM)
            self.assertGreater(epoch, int(w["epoch"]), "set_camera must start a newer epoch")
            frame = c.wait_complete(12)
            self.assertIsNotNone(frame, f"frame {epoch} not complete within 12 s; stats {c.stats}")
            self.assertEqual(frame.epoch, epoch)
            self.assertEqual(c.stats["rejected"], 0)
            self.assertGreater(c.stats["fills"], 0, "no empty tile arrived as a fill")
            self.assertEqual(c.request({"type": "bye"}, expect="bye")["type"], "bye")
        # The same view again through the per-viewer path: coarse first, by fetch requests.
        with tc.Client(timeout_s=5) as c:
            c.connect(control, fetch=True)
            epoch = c.set_camera(azimuth=self.AZ, elevation=self.EL, zoom=self.ZOOM)
            fetched = c.fetch_complete(12, credit=2048)
            self.assertIsNotNone(fetched, f"fetched frame {epoch} not complete within 12 s; stats {c.stats}")
            self.assertEqual(fetched.epoch, epoch)
            self.assertEqual(c.stats["messages"], 0, "a fetching client took messages of the stream")
            self.assertGreater(c.stats["fetches"], 1)
        return [frame, fetched]

    @staticmethod
    def stop(proc):
        """SIGTERM; the exit status, or None if it had to be killed."""
        proc.send_signal(signal.SIGTERM)
        try:
            return proc.wait(5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            return None
        finally:
            proc.stdout.close()

    def compare_with_render(self, frame):
        with tempfile.TemporaryDirectory() as d:
            ref = os.path.join(d, "ref.png")
            subprocess.run([BINARY, "render", "phantom:sphere:32", "-o", ref, "-q",
                            "--size", f"{frame.width}x{frame.height}", "--levels", str(frame.levels),
                            "--azimuth", str(self.AZ), "--elevation", str(self.EL), "--zoom", str(self.ZOOM)],
                           check=True, timeout=20)
            rw, rh, bpp, pixels = read_png(ref)
        self.assertEqual((rw, rh), (frame.width, frame.height))
        mine = frame.rgb() if bpp == 3 else bytes(frame.rgba)
        if mine != pixels:
            diff = [abs(a - b) for a, b in zip(mine, pixels)]
            self.fail(f"streamed frame differs from `tilecast render`: {sum(d > 0 for d in diff)} of "
                      f"{len(diff)} channels differ, max {max(diff)}")


if __name__ == "__main__":
    if len(sys.argv) > 1 and not sys.argv[1].startswith("-"):
        BINARY = shutil.which(sys.argv[1]) or os.path.abspath(sys.argv[1])
        del sys.argv[1]
    unittest.main(verbosity=2)
