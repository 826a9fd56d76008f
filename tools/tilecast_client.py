#!/usr/bin/python3
"""A Python client for the Tilecast wire protocol, version 4 (docs/PROTOCOL.md).

Library:  decode_message(), lattice_positions(), check_parameters(), Frame, Client.
CLI:      tilecast_client.py tcp://127.0.0.1:5555 [--azimuth A] [--elevation E] [--zoom Z]
                             [--timeout 30] [--out frame.ppm|frame.png] [--raw frame.rgba]
                             [--key client.key --server-key server.pub]
Prints one JSON line of statistics; exits 0 when the frame completed, 1 on timeout, 2 on error.

It trusts nothing it receives: every message is checked against the frame it belongs to, frames
are at most 8192 pixels a side and take memory only once their pixels arrive, and snapshot
retries back off. Requests are checked against PARAMETERS (the protocol's parameter table, which
tests/transport/test_python_client.py compares with `tilecast params --json`) before they go.

Needs only the standard library and pyzmq (the library part, decoding and assembly, needs no
zmq). LZ4 uses the lz4 module when installed, else a pure-Python block decoder; zstd records
need the zstandard module.
"""
from __future__ import annotations

import argparse
import json
import math
import struct
import sys
import time
import zlib

try:
    import lz4.block as _lz4
except ImportError:
    _lz4 = None
try:
    import zstandard as _zstd
except ImportError:
    _zstd = None

MAGIC, VERSION = 0x54534354, 4
HEADER, RECORD = struct.Struct("<IHBBQQHHBBHII"), struct.Struct("<HHBBBBIIII")
TILES, SNAPSHOT, FETCHED = 1, 2, 3
FLAG_FRAME_COMPLETE, FLAG_SNAPSHOT_END = 1, 2
RGBA8, RGBA32F = 1, 2
CODEC_NONE, CODEC_LZ4, CODEC_ZSTD, CODEC_FILL = 0, 1, 2, 3
MAX_MESSAGE_BYTES, MAX_RECORDS, MAX_SIDE = 64 << 20, 1 << 16, 8192
SNAPSHOT_BACKOFF_MIN_S, SNAPSHOT_BACKOFF_MAX_S = 0.025, 2.0

# The protocol's parameters: name -> (request, type, min, max, count, integer, choices).
# Types: "bool", "number", "integer", "string" (one of choices), "numbers" (count of them),
# "numbers or []" (count of them, or none), "list of numbers" (1 to count of them), "lists of numbers" (up to MAX_LISTS[name] lists of
# count numbers each), "number or auto", "string or object" (a preset name, one of choices where
# it has them, or a transfer-function object).
PARAMETERS = {
    "mode": ("set_params", "string", None, None, None, None, ("composite", "mip", "minip", "average", "xray", "iso")),
    "iso": ("set_params", "number", -1e30, 1e30, None, None, None),
    "step": ("set_params", "number", 0, 1000, None, None, None),
    "quality": ("set_params", "number", 0, 80, None, None, None),
    "shade": ("set_params", "bool", None, None, None, None, None),
    "light": ("set_params", "numbers", 0, 256, 4, False, None),
    "ert": ("set_params", "number or auto", 0.001, 1, None, None, None),
    "preintegrate": ("set_params", "bool", None, None, None, None, None),
    "skip": ("set_params", "bool", None, None, None, None, None),
    "macrocell": ("set_params", "integer", 2, 64, None, True, None),
    "background": ("set_params", "numbers", 0, 1, 3, False, None),
    "window": ("set_params", "numbers", -1e30, 1e30, 2, False, None),
    "mu": ("set_params", "number", 0, 100, None, None, None),
    "muZero": ("set_params", "number", -1e30, 1e30, None, None, None),
    "doseStyle": ("set_params", "string", None, None, None, None, ("isodose", "colormap", "surfaces")),
    "prescription": ("set_params", "number", 0, 1e4, None, None, None),
    "doseOpacity": ("set_params", "number", 0, 20, None, None, None),
    "doseTf": ("set_params", "string or object", None, None, None, None, ("wash", "hot", "red")),
    "doseFloor": ("set_params", "number", 0, 99, None, None, None),
    "doseInBody": ("set_params", "bool", None, None, None, None, None),
    "bodyValue": ("set_params", "number or auto", -1e30, 1e30, None, None, None),
    "isodose": ("set_params", "list of numbers", 1, 1000, 8, False, None),
    "surfaceOpacity": ("set_params", "number", 0, 1, None, None, None),
    "structureStyle": ("set_params", "string", None, None, None, None, ("surfaces", "outlines")),
    "crop": ("set_params", "numbers or []", -1e6, 1e6, 6, False, None),
    "clip": ("set_params", "lists of numbers", -1e6, 1e6, 4, False, None),
    "size": ("set_params", "numbers", 1, MAX_SIDE, 2, True, None),
    "levels": ("set_params", "integer", 1, 8, None, True, None),
    "tile": ("set_params", "integer", 1, 256, None, True, None),
    "scheduler": ("set_params", "string", None, None, None, None, ("flowgraph", "queues", "levels")),
    "layout": ("set_params", "string", None, None, None, None, ("linear", "blocked")),
    "blockSize": ("set_params", "integer", 2, 32, None, True, None),
    "tf": ("set_transfer_function", "string or object", None, None, None, None, None),
    "huOffset": ("set_transfer_function", "number or auto", -1e6, 1e6, None, None, None),
    "azimuth": ("set_camera", "number", -3600, 3600, None, None, None),
    "elevation": ("set_camera", "number", -180, 180, None, None, None),
    "zoom": ("set_camera", "number", 0.01, 100, None, None, None),
    "eye": ("set_camera", "numbers", -1e6, 1e6, 3, False, None),
    "lookAt": ("set_camera", "numbers", -1e6, 1e6, 3, False, None),
    "up": ("set_camera", "numbers", -1e6, 1e6, 3, False, None),
    "ortho": ("set_camera", "bool", None, None, None, None, None),
    "fov": ("set_camera", "number", 0.01, 170, None, None, None),
}
MAX_LISTS = {"clip": 6}


def _number_ok(v, lo, hi, integer) -> bool:
    return (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and lo <= v <= hi
            and (not integer or float(v).is_integer()))


def check_parameters(request: str, fields: dict) -> None:
    """Raises ValueError naming the first field that the protocol's table refuses for `request`
    (unknown, of another request, wrongly typed or out of range). The server checks the rest
    (combinations, and fields that have no meaning in the current mode)."""
    for name, v in fields.items():
        spec = PARAMETERS.get(name)
        if spec is None or spec[0] != request:
            raise ValueError(f"{name}: not a field of {request}")
        _, kind, lo, hi, count, integer, choices = spec
        ok = {
            "bool": lambda: isinstance(v, bool),
            "number": lambda: _number_ok(v, lo, hi, False),
            "integer": lambda: _number_ok(v, lo, hi, True),
            "string": lambda: isinstance(v, str) and v in choices,
            "numbers": lambda: isinstance(v, (list, tuple)) and len(v) == count and
            all(_number_ok(x, lo, hi, integer) for x in v),
            "list of numbers": lambda: isinstance(v, (list, tuple)) and 1 <= len(v) <= count and
            all(_number_ok(x, lo, hi, integer) for x in v),
            "numbers or []": lambda: isinstance(v, (list, tuple)) and len(v) in (0, count) and
            all(_number_ok(x, lo, hi, integer) for x in v),
            "lists of numbers": lambda: isinstance(v, (list, tuple)) and len(v) <= MAX_LISTS[name] and
            all(isinstance(g, (list, tuple)) and len(g) == count and all(_number_ok(x, lo, hi, integer) for x in g)
                for g in v),
            "number or auto": lambda: v == "auto" or _number_ok(v, lo, hi, False),
            "string or object": lambda: isinstance(v, dict) or (isinstance(v, str) and (not choices or v in choices)),
        }[kind]()
        if not ok:
            want = f"{kind}" + (f" in {lo}..{hi}" if lo is not None else "") + (f", {count} of them" if count else "") + \
                (f", one of {', '.join(choices)}" if choices else "")
            raise ValueError(f"{name}: expected {want}, got {v!r}"[:200])


def lz4_block_decompress(src: bytes, raw_size: int) -> bytes:
    """Decodes one LZ4 block that must expand to exactly raw_size bytes (pure Python)."""
    out, i, n = bytearray(), 0, len(src)

    def length(base: int) -> int:  # a 4-bit length, 15 meaning "add the following bytes"
        nonlocal i
        byte = 255 if base == 15 else 0
        while byte == 255:
            _check(i < n, "lz4: length runs past the end of the block")
            byte, i = src[i], i + 1
            base += byte
        return base

    while True:
        _check(i < n, "lz4: block ends without a final literal run")
        token, i = src[i], i + 1
        lit = length(token >> 4)
        _check(i + lit <= n and len(out) + lit <= raw_size, "lz4: literals run past the block or the raw size")
        out += src[i:i + lit]
        i += lit
        if i == n:
            break  # the last sequence holds literals only
        _check(i + 2 <= n, "lz4: match offset runs past the end of the block")
        offset, i = src[i] | (src[i + 1] << 8), i + 2
        mlen = length(token & 15) + 4
        _check(0 < offset <= len(out), f"lz4: match offset {offset} is out of range")
        _check(len(out) + mlen <= raw_size, "lz4: match runs past the raw size")
        start = len(out) - offset
        if offset >= mlen:
            out += out[start:start + mlen]
        else:  # overlapping copy: repeats the last `offset` bytes
            out += (out[start:] * (mlen // offset + 1))[:mlen]
    _check(len(out) == raw_size, f"lz4: block decodes to {len(out)} bytes, not {raw_size}")
    return bytes(out)


def _lz4_decompress(src: bytes, raw: int) -> bytes:
    if _lz4 is None:
        return lz4_block_decompress(src, raw)
    try:
        out = _lz4.decompress(src, uncompressed_size=raw)
    except Exception as e:  # lz4.block.LZ4BlockError
        raise ValueError(f"lz4: {e}") from None
    _check(len(out) == raw, f"lz4: block decodes to {len(out)} bytes, not {raw}")
    return out


def _zstd_decompress(src: bytes, raw: int) -> bytes:
    _check(_zstd is not None, "codec: a zstd record, but the 'zstandard' module is not installed; "
                              "run the server with codec none or lz4")
    try:
        _check(_zstd.get_frame_parameters(src).content_size == raw, "zstd: frame does not declare the raw size")
        out = _zstd.ZstdDecompressor().decompress(src, max_output_size=raw)
    except _zstd.ZstdError as e:
        raise ValueError(f"zstd: {e}") from None
    _check(len(out) == raw, f"zstd: frame decodes to {len(out)} bytes, not {raw}")
    return out


def new_pixels(w: int, h: int, levels: int, level: int) -> int:
    """Pixels first rendered at `level` in a (partial) tile of w × h pixels."""
    s = (1 << (levels - 1)) >> level
    total = -(-w // s) * -(-h // s)
    return total if level == 0 else total - -(-w // (2 * s)) * -(-h // (2 * s))


def lattice_positions(tile_w: int, tile_h: int, levels: int, tile_size: int, level: int):
    """Tile-local (x, y) of the pixels new at `level`, in lattice order."""
    if tile_w > tile_size or tile_h > tile_size:
        raise ValueError("tile_w/tile_h: larger than the tile size")
    s = (1 << (levels - 1)) >> level
    out = []
    for y in range(0, tile_h, s):
        if level > 0 and y % (2 * s) == 0:
            out.extend((x, y) for x in range(s, tile_w, 2 * s))
        else:
            out.extend((x, y) for x in range(0, tile_w, s))
    return out


def _check(ok: bool, message: str) -> None:
    if not ok:
        raise ValueError(message)


def decode_message(data: bytes):
    """Decodes and validates a tile message. Returns (header dict, list of record dicts);
    raises ValueError naming the offending field. A fill record (codec 3) has its tile's
    pixel_count and the one pixel that all of them equal in pixels."""
    data = bytes(data)
    size = len(data)
    _check(size >= HEADER.size, f"size: {size} bytes is shorter than the 40-byte header")
    _check(size <= MAX_MESSAGE_BYTES, f"size: {size} bytes exceeds the limit of {MAX_MESSAGE_BYTES}")
    (magic, version, mtype, flags, epoch, seq, width, height, levels, reserved, tile_size, count,
     hcrc) = HEADER.unpack_from(data)
    _check(magic == MAGIC, f"magic: 0x{magic:08x} is not 0x{MAGIC:08x} ('TCST')")
    _check(version == VERSION, f"version: {version} is not supported (this client reads version {VERSION})")
    _check(hcrc == zlib.crc32(data[:36]), "headerCrc: mismatch")
    _check(mtype in (TILES, SNAPSHOT, FETCHED), f"type: {mtype} is not 1 (tiles), 2 (snapshot) or 3 (fetched)")
    _check(not flags & ~(FLAG_FRAME_COMPLETE | FLAG_SNAPSHOT_END), f"flags: unknown bits in 0x{flags:02x}")
    _check(1 <= width <= MAX_SIDE and 1 <= height <= MAX_SIDE,
           f"width/height: {width}x{height} is outside 1..{MAX_SIDE}")
    _check(1 <= levels <= 8, f"levels: {levels} is outside 1..8")
    _check(reserved == 0, "reserved (byte 29): must be 0")
    cell = 1 << (levels - 1)
    _check(1 <= tile_size <= 256 and tile_size % cell == 0,
           f"tileSize: {tile_size} is not a multiple of {cell} in 1..256")
    _check(count <= MAX_RECORDS and HEADER.size + RECORD.size * count <= size,
           f"recordCount: {count} records cannot fit in {size} bytes")
    header = dict(type=mtype, flags=flags, epoch=epoch, sequence=seq, width=width, height=height,
                  levels=levels, tile_size=tile_size, record_count=count)
    tiles_x, tiles_y = -(-width // tile_size), -(-height // tile_size)
    records, at = [], HEADER.size
    for r in range(count):
        where = f"record {r}: "
        _check(size - at >= RECORD.size, where + "header runs past the end of the message")
        tx, ty, level, fmt, codec, res, npix, raw, payload, rcrc = RECORD.unpack_from(data, at)
        _check(tx < tiles_x and ty < tiles_y,
               where + f"tileX/tileY: ({tx},{ty}) is outside the {tiles_x}x{tiles_y} grid")
        _check(level < levels, where + f"level: {level} is not < {levels}")
        _check(fmt in (RGBA8, RGBA32F), where + f"pixelFormat: {fmt} is unknown")
        _check(codec in (CODEC_NONE, CODEC_LZ4, CODEC_ZSTD, CODEC_FILL), where + f"codec: {codec} is unknown")
        _check(res == 0, where + "reserved (byte 7): must be 0")
        fill = codec == CODEC_FILL
        _check(not fill or level == 0, where + f"level: {level} is not 0, as a fill's must be")
        w, h = min(tile_size, width - tx * tile_size), min(tile_size, height - ty * tile_size)
        # A fill stands for every pixel of its tile, a tile-level for the level's new ones.
        expected = w * h if fill else new_pixels(w, h, levels, level)
        _check(npix == expected, where + f"pixelCount: {npix} should be {expected} for " +
               ("a fill of this tile" if fill else "this tile and level"))
        bpp = 4 if fmt == RGBA8 else 16
        _check(raw == npix * bpp, where + f"rawSize: {raw} does not match the pixel count and format")
        body = at + RECORD.size
        _check(payload <= size - body, where + "payloadSize: payload runs past the end of the message")
        src = data[body:body + payload]
        if fill:
            _check(payload == bpp, where + f"payloadSize: {payload} is not one pixel ({bpp} bytes) for a fill")
            pixels = src  # the one pixel; recordCrc covers just it
        elif codec == CODEC_NONE:
            _check(payload == raw, where + f"payloadSize: {payload} != rawSize {raw} for codec none")
            pixels = src
        else:
            try:
                pixels = (_lz4_decompress if codec == CODEC_LZ4 else _zstd_decompress)(src, raw)
            except ValueError as e:
                raise ValueError(where + str(e)) from None
        _check(zlib.crc32(pixels, zlib.crc32(data[at:at + 20])) == rcrc, where + "recordCrc: mismatch")
        records.append(dict(tile_x=tx, tile_y=ty, level=level, format=fmt, codec=codec,
                            pixel_count=npix, pixels=pixels))
        at = body + payload
    _check(at == size, f"size: {size - at} trailing bytes after the last record")
    return header, records


def _to_rgba8(record: dict) -> bytes:
    if record["format"] == RGBA8:
        return record["pixels"]
    floats = struct.unpack(f"<{len(record['pixels']) // 4}f", record["pixels"])  # a fill holds one pixel
    return bytes(0 if not v > 0 else 255 if v >= 1 else int(v * 255 + 0.5) for v in floats)


class Frame:
    """One frame's RGBA8 image, assembled from tile-levels and fills; missing pixels replicate
    the top-left pixel of their stride cell. Its pixels take memory once the first record
    arrives, never for a frame merely announced."""

    def __init__(self, epoch, width, height, levels, tile_size):
        _check(1 <= width <= MAX_SIDE and 1 <= height <= MAX_SIDE,
               f"width/height: {width}x{height} is outside 1..{MAX_SIDE}")
        _check(1 <= levels <= 8 and 1 <= tile_size <= 256 and tile_size % (1 << (levels - 1)) == 0,
               f"levels/tileSize: {levels}/{tile_size} is not a refinement")
        self.epoch, self.width, self.height = epoch, width, height
        self.levels, self.tile_size = levels, tile_size
        self.tiles_x, self.tiles_y = -(-width // tile_size), -(-height // tile_size)
        self._rgba = None  # bytearray(width * height * 4), made by the first record
        self.best = {}  # (tx, ty) -> best contiguous level; absent: -1
        self._complete_tiles = 0
        self._pending = {}  # (tx, ty) -> {level: rgba8 bytes} that arrived ahead of a missing level
        self.sequence = None  # of the newest message applied

    @classmethod
    def from_header(cls, h: dict) -> "Frame":
        return cls(h["epoch"], h["width"], h["height"], h["levels"], h["tile_size"])

    def matches(self, h: dict) -> bool:
        return (h["epoch"], h["width"], h["height"], h["levels"], h["tile_size"]) == \
            (self.epoch, self.width, self.height, self.levels, self.tile_size)

    @property
    def rgba(self) -> bytearray:
        if self._rgba is None:
            self._rgba = bytearray(self.width * self.height * 4)
        return self._rgba

    @property
    def allocated(self) -> int:
        """Bytes held for pixels (0 until a record arrived)."""
        return 0 if self._rgba is None else len(self._rgba)

    @property
    def complete(self) -> bool:
        return self._complete_tiles == self.tiles_x * self.tiles_y

    def best_level(self, tx, ty) -> int:
        return self.best.get((tx, ty), -1)

    def _set_best(self, tx, ty, level) -> None:
        top = self.levels - 1
        self._complete_tiles += (level == top) - (self.best_level(tx, ty) == top)
        if level < 0:
            self.best.pop((tx, ty), None)
        else:
            self.best[(tx, ty)] = level

    @property
    def pixels(self) -> int:
        """Pixels delivered so far (width × height once complete)."""
        n = 0
        for (tx, ty), b in self.best.items():
            w, h = self._tile_dims(tx, ty)
            n += sum(new_pixels(w, h, self.levels, k) for k in range(b + 1))
        return n

    def _tile_dims(self, tx, ty):
        T = self.tile_size
        return min(T, self.width - tx * T), min(T, self.height - ty * T)

    def apply(self, record: dict, replace_tile: bool = False) -> None:
        """Raises ValueError, changing nothing, for a record that does not fit this frame."""
        tx, ty, level = record["tile_x"], record["tile_y"], record["level"]
        _check(0 <= tx < self.tiles_x and 0 <= ty < self.tiles_y, f"record: tile ({tx},{ty}) is outside this frame")
        _check(0 <= level < self.levels, f"record: level {level} in a frame of {self.levels} levels")
        w, h = self._tile_dims(tx, ty)
        fill = record["codec"] == CODEC_FILL
        bpp = 4 if record["format"] == RGBA8 else 16
        _check(record["pixel_count"] == (w * h if fill else new_pixels(w, h, self.levels, level)) and
               len(record["pixels"]) == (bpp if fill else record["pixel_count"] * bpp),
               "record: pixel count does not match the tile")
        if replace_tile:
            self._set_best(tx, ty, -1)
            self._pending.pop((tx, ty), None)
        if fill:
            if self.best_level(tx, ty) < 0:  # else a repeat: the tile is complete already
                self._paint_tile(tx, ty, _to_rgba8(record))
                self._set_best(tx, ty, self.levels - 1)
                self._pending.pop((tx, ty), None)
            return
        pend = self._pending.setdefault((tx, ty), {})
        if level > self.best_level(tx, ty):
            pend[level] = _to_rgba8(record)
        while (k := self.best_level(tx, ty) + 1) < self.levels:  # levels apply in order; later ones wait
            if k in pend:
                self._paint(tx, ty, k, pend.pop(k))
            elif k == 0 or new_pixels(w, h, self.levels, k) > 0:
                break  # (a level without pixels in this partial tile counts as present)
            self._set_best(tx, ty, k)
        if not pend:
            del self._pending[(tx, ty)]

    def _paint(self, tx, ty, level, px: bytes) -> None:
        # Painting a new pixel over its whole stride-s cell, coarse levels first, gives every
        # pixel the value of the top-left corner of its cell at the best level.
        T, W, H = self.tile_size, self.width, self.height
        s = (1 << (self.levels - 1)) >> level
        w, h = self._tile_dims(tx, ty)
        x0, y0, img = tx * T, ty * T, self.rgba
        for i, (x, y) in enumerate(lattice_positions(w, h, self.levels, T, level)):
            gx, gy = x0 + x, y0 + y
            run = px[4 * i:4 * i + 4] * (min(gx + s, W) - gx)
            for yy in range(gy, min(gy + s, H)):
                o = 4 * (yy * W + gx)
                img[o:o + len(run)] = run

    def _paint_tile(self, tx, ty, px: bytes) -> None:
        """Every pixel of the tile is px (a fill)."""
        T, W = self.tile_size, self.width
        w, h = self._tile_dims(tx, ty)
        run = px * w
        for y in range(ty * T, ty * T + h):
            o = 4 * (y * W + tx * T)
            self.rgba[o:o + len(run)] = run

    def rgb(self) -> bytes:
        out = bytearray(self.width * self.height * 3)
        out[0::3], out[1::3], out[2::3] = self.rgba[0::4], self.rgba[1::4], self.rgba[2::4]
        return bytes(out)

    def write_ppm(self, path: str) -> None:
        with open(path, "wb") as f:
            f.write(b"P6\n%d %d\n255\n" % (self.width, self.height) + self.rgb())

    def write_png(self, path: str) -> None:  # RGB, 8 bits, like `tilecast render`
        rgb, stride = self.rgb(), self.width * 3
        raw = b"".join(b"\0" + rgb[y * stride:(y + 1) * stride] for y in range(self.height))

        def chunk(kind, body):
            return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
        with open(path, "wb") as f:
            f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", self.width, self.height, 8, 2, 0, 0, 0))
                    + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))


class Client:
    """Follows the frames of one Tilecast server (control DEALER + tiles SUB).

    With key (this client's secret certificate) and server_key (the server's public one), both
    sockets use CURVE; a server started with --key answers nothing else."""

    def __init__(self, timeout_s: float = 5.0, key: str | None = None, server_key: str | None = None):
        import zmq  # only the networking part needs pyzmq
        self._zmq, self.timeout_s = zmq, timeout_s
        self._ctx = zmq.Context.instance()
        self.control = self.sub = None
        self.frame: Frame | None = None
        self.welcome: dict = {}
        self.epoch = 0          # newest epoch seen (messages, snapshots, ok replies)
        self.target_epoch = 0   # the frame wait_complete() waits for
        self.last_seq = None    # sequence of the newest tiles message accounted for
        self.stats = dict(messages=0, bytes=0, gaps=0, snapshots=0, rejected=0, fills=0)
        self._next_id = 1
        self._backoff_s, self._next_snapshot_at, self._need_snapshot = 0.0, 0.0, False
        self._curve = None
        if (key is None) != (server_key is None):
            raise ValueError("key and server_key go together (this client's .key, the server's .pub)")
        if key is not None:
            if not zmq.has("curve"):
                raise RuntimeError("this pyzmq's libzmq has no CURVE")
            import zmq.auth
            public, secret = zmq.auth.load_certificate(key)
            server_public, _ = zmq.auth.load_certificate(server_key)
            if not secret:
                raise ValueError(f"{key}: holds no secret key (give NAME.key, not NAME.pub)")
            self._curve = (public, secret, server_public)

    def _socket(self, kind):
        s = self._ctx.socket(kind)
        s.setsockopt(self._zmq.LINGER, 0)
        if self._curve:
            s.curve_publickey, s.curve_secretkey, s.curve_serverkey = self._curve
        return s

    def connect(self, control_endpoint: str, fetch: bool = False) -> dict:
        """Says hello. With fetch, the tile stream is not subscribed to (nothing of it takes this
        client's link) and no snapshot is asked for: take frames with fetch_complete()."""
        zmq = self._zmq
        if not control_endpoint.startswith(("tcp://", "ipc://")):
            raise ValueError(f"endpoint '{control_endpoint}': expected tcp://HOST:PORT")
        self.control = self._socket(zmq.DEALER)
        self.control.connect(control_endpoint)
        try:
            w = self.request({"type": "hello", "client": "tilecast_client.py", "version": VERSION}, expect="welcome")
        except TimeoutError:
            raise TimeoutError(f"no answer from {control_endpoint} within {self.timeout_s} s (is a server running "
                               "there? one started with --key answers only clients with a key it knows)") from None
        if w.get("version") != VERSION:
            raise RuntimeError(f"server speaks protocol version {w.get('version')}, this client {VERSION}")
        pub = str(w["pub"])
        host = control_endpoint.rsplit(":", 1)[0]
        for wildcard in ("tcp://*", "tcp://0.0.0.0", "tcp://[::]"):  # a bound wildcard: use the control host
            if pub.startswith(wildcard + ":"):
                pub = host + pub[len(wildcard):]
        self.sub = self._socket(zmq.SUB)
        if not fetch:
            self.sub.setsockopt(zmq.SUBSCRIBE, b"")
        self.sub.connect(pub)
        self.welcome, self.pub_endpoint = w, pub
        self.target_epoch = self.epoch = max(self.epoch, int(w.get("epoch", 0)))
        if not fetch:
            self.snapshot()
        return w

    def close(self) -> None:
        for s in (self.sub, self.control):
            if s is not None:
                s.close(0)
        self.sub = self.control = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def request(self, obj: dict, expect: str = "ok", multipart: bool = False):
        """Sends one control request and waits (at most timeout_s) for its reply, matched by id
        (a late reply to an earlier request is skipped)."""
        rid, self._next_id = self._next_id, self._next_id + 1
        self.control.send(json.dumps(dict(obj, id=rid)).encode())
        deadline = time.monotonic() + self.timeout_s
        while True:
            left = deadline - time.monotonic()
            if left <= 0 or not self.control.poll(int(left * 1000)):
                raise TimeoutError(f"no reply to '{obj['type']}' within {self.timeout_s} s")
            frames = self.control.recv_multipart()
            try:
                reply = json.loads(frames[0])
            except ValueError as e:
                raise RuntimeError(f"reply to '{obj['type']}' is not JSON: {e}") from None
            if isinstance(reply, dict) and reply.get("id") == rid:
                break
        if reply.get("type") == "error":
            raise RuntimeError(f"server rejected '{obj['type']}': {reply.get('message')}")
        if reply.get("type") != expect:
            raise RuntimeError(f"expected a '{expect}' reply to '{obj['type']}', got {reply.get('type')!r}")
        return (reply, frames[1:]) if multipart else reply

    def _set(self, request: str, fields: dict) -> int:
        check_parameters(request, fields)
        epoch = int(self.request({"type": request, **fields})["epoch"])
        self.epoch = max(self.epoch, epoch)
        self.target_epoch = max(self.target_epoch, epoch)
        return epoch

    def set_camera(self, azimuth=None, elevation=None, zoom=None, eye=None, look_at=None, up=None,
                   ortho=None, fov=None) -> int:
        """Starts a new frame; returns its epoch (which wait_complete then waits for)."""
        fields = dict(azimuth=azimuth, elevation=elevation, zoom=zoom, eye=eye, lookAt=look_at, up=up,
                      ortho=ortho, fov=fov)
        return self._set("set_camera", {k: v for k, v in fields.items() if v is not None})

    def set_params(self, **params) -> int:
        return self._set("set_params", params)

    def set_transfer_function(self, tf, hu_offset=None) -> int:
        """tf: a preset name, "auto", or a dict in the transfer-function JSON format."""
        return self._set("set_transfer_function", {"tf": tf, **({} if hu_offset is None else {"huOffset": hu_offset})})

    def snapshot(self) -> None:
        """Requests the server's current frame and replaces the tiles it holds. A snapshot that
        does not hold together is rejected whole (counted), and the next one waits longer."""
        self._need_snapshot = False
        self._next_snapshot_at = time.monotonic() + self._backoff_s
        reply, parts = self.request({"type": "snapshot"}, expect="snapshot", multipart=True)
        self.stats["snapshots"] += 1
        before = (self.epoch, self.frame.pixels if self.frame else 0)
        try:
            self._apply_snapshot(reply, parts)
            progressed = (self.epoch, self.frame.pixels if self.frame else 0) != before or self._done()
        except (ValueError, KeyError, TypeError) as e:
            self.stats["rejected"] += 1
            progressed = False
            print(f"tilecast_client: rejected a snapshot: {e}", file=sys.stderr)
        # One that brought nothing (or did not fit) makes the next wait, twice as long each time.
        self._backoff_s = 0.0 if progressed else min(max(2 * self._backoff_s, SNAPSHOT_BACKOFF_MIN_S),
                                                     SNAPSHOT_BACKOFF_MAX_S)

    def _apply_snapshot(self, reply: dict, parts) -> None:
        _check(len(parts) == int(reply.get("parts", -1)),
               f"snapshot: {len(parts)} tile messages, but 'parts' says {reply.get('parts')}")
        epoch, seq = int(reply["epoch"]), int(reply["sequence"])
        decoded = []
        for i, part in enumerate(parts):
            h, recs = decode_message(part)  # a malformed snapshot is rejected as a whole
            _check(h["type"] == SNAPSHOT and h["epoch"] == epoch,
                   f"snapshot part {i}: type {h['type']} epoch {h['epoch']}, expected 2 / {epoch}")
            _check(not decoded or (h["width"], h["height"], h["levels"], h["tile_size"]) == tuple(
                decoded[0][0][k] for k in ("width", "height", "levels", "tile_size")),
                f"snapshot part {i}: another frame geometry than part 0")
            decoded.append((h, recs))
            self.stats["bytes"] += len(part)
        if decoded and self.frame is not None and self.frame.epoch == epoch:
            _check(self.frame.matches(decoded[0][0]), "snapshot: frame geometry differs from the frame of the same epoch")
        if self.last_seq is None or seq > self.last_seq:
            self.last_seq = seq
        if epoch < self.epoch or not decoded:
            self.epoch = max(self.epoch, epoch)
            return
        frame = self.frame if self.frame is not None and self.frame.epoch == epoch else Frame.from_header(decoded[0][0])
        # apply() checks each record before it changes anything; one that does not fit rejects the
        # rest of the snapshot (and the back-off above spaces out the next request).
        self.frame, self.epoch = frame, epoch
        replaced = set()
        for h, recs in decoded:
            for r in recs:
                key = (r["tile_x"], r["tile_y"])
                self._apply(r, replace_tile=key not in replaced)
                replaced.add(key)
        self.frame.sequence = seq

    def fetch(self, credit: int = 64 * 1024, wait_ms: float = 0, restart: bool = False) -> dict:
        """The per-viewer path: asks for up to `credit` bytes of the tile-levels of the server's
        newest frame that this connection has not been sent, coarse first; the server may hold
        the reply up to wait_ms for new tiles. Applies them and returns the reply ('epoch',
        'complete', 'bytes', 'parts', 'waitedMs')."""
        check = dict(type="fetch", credit=int(credit), waitMs=wait_ms, **({"restart": True} if restart else {}))
        saved, self.timeout_s = self.timeout_s, self.timeout_s + wait_ms / 1000
        try:
            reply, parts = self.request(check, expect="tiles", multipart=True)
        finally:
            self.timeout_s = saved
        _check(len(parts) == int(reply.get("parts", -1)), f"fetch: {len(parts)} tile messages, 'parts' says {reply.get('parts')}")
        epoch = int(reply["epoch"])
        for i, part in enumerate(parts):
            h, recs = decode_message(part)
            _check(h["type"] == FETCHED and h["epoch"] == epoch,
                   f"fetch part {i}: type {h['type']} epoch {h['epoch']}, expected 3 / {epoch}")
            self.stats["bytes"] += len(part)
            if epoch < self.epoch and (self.frame is None or epoch < self.frame.epoch):
                continue  # of a frame older than one we have: never applied
            if self.frame is None or epoch > self.frame.epoch:
                self.frame = Frame.from_header(h)
            _check(self.frame.matches(h), f"fetch part {i}: another frame geometry than its frame's")
            self.epoch = max(self.epoch, epoch)
            for r in recs:
                self._apply(r)  # levels of a tile come in order; repeats change nothing
        self.stats["fetches"] = self.stats.get("fetches", 0) + 1
        return reply

    def fetch_complete(self, timeout_s: float = 30.0, credit: int = 64 * 1024) -> Frame | None:
        """Fetches until the newest requested frame is complete; returns it, or None on timeout."""
        deadline = time.monotonic() + timeout_s
        while not self._done():
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            self.fetch(credit, wait_ms=min(1000.0, left * 1000))
        return self.frame

    def _apply(self, record: dict, replace_tile: bool = False) -> None:
        self.frame.apply(record, replace_tile)
        self.stats["fills"] += record["codec"] == CODEC_FILL  # fill records applied, snapshots included

    def _on_tiles(self, data: bytes) -> None:
        self.stats["messages"] += 1
        self.stats["bytes"] += len(data)
        try:
            h, recs = decode_message(data)
            _check(h["type"] == TILES, f"type: {h['type']} on the tile stream")
        except ValueError as e:
            self.stats["rejected"] += 1
            print(f"tilecast_client: rejected a tile message: {e}", file=sys.stderr)
            return
        seq = h["sequence"]
        if self.last_seq is not None and seq <= self.last_seq:
            return  # already in a snapshot
        gap = self.last_seq is not None and seq != self.last_seq + 1
        self.last_seq = seq
        if h["epoch"] >= self.epoch:
            if self.frame is None or h["epoch"] > self.frame.epoch:
                self.frame = Frame.from_header(h)
                self.epoch = h["epoch"]
            if self.frame.matches(h):
                try:
                    for r in recs:
                        self._apply(r)
                    self.frame.sequence = seq
                except ValueError:
                    self.stats["rejected"] += 1
                    self._need_snapshot = True
            else:
                self.stats["rejected"] += 1  # of this frame, but another geometry: not applied
                self._need_snapshot = True
        if gap:
            self.stats["gaps"] += 1
            self._need_snapshot = True
        self._repair()

    def _repair(self) -> None:
        """Asks for a snapshot if one is needed and the back-off allows it now."""
        if self._need_snapshot and time.monotonic() >= self._next_snapshot_at:
            self.snapshot()

    def poll(self, timeout_s: float, until=lambda: False) -> int:
        """Applies the tile messages that arrive within timeout_s (stopping early once until()
        holds); returns how many."""
        n, deadline = 0, time.monotonic() + timeout_s
        while not until():
            left = deadline - time.monotonic()
            if left <= 0:
                break
            if self._need_snapshot:  # waiting out a back-off: wake when it ends
                left = min(left, max(0.001, self._next_snapshot_at - time.monotonic()))
            if not self.sub.poll(int(left * 1000) + 1):
                self._repair()
                continue
            self._on_tiles(self.sub.recv())
            n += 1
        return n

    def _done(self) -> bool:
        return self.frame is not None and self.frame.epoch >= self.target_epoch and self.frame.complete

    def wait_complete(self, timeout_s: float = 30.0, idle_s: float = 0.5) -> Frame | None:
        """Waits for the newest requested frame to complete; returns it, or None on timeout.
        When the stream stays silent for idle_s while incomplete (messages lost before the
        subscription took effect), asks for a snapshot."""
        deadline = time.monotonic() + timeout_s
        while not self._done():
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            if self.poll(min(idle_s, left), until=self._done) == 0 and not self._done():
                self._need_snapshot = True
                self._repair()
        return self.frame


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Follow one frame of a Tilecast server and save it.")
    ap.add_argument("endpoint", help="control endpoint, e.g. tcp://127.0.0.1:5555")
    ap.add_argument("--azimuth", type=float)
    ap.add_argument("--elevation", type=float)
    ap.add_argument("--zoom", type=float)
    ap.add_argument("--timeout", type=float, default=30.0, help="seconds to wait for the frame")
    ap.add_argument("--fetch", action="store_true", help="take the tiles by fetch requests (coarse first) instead of the stream")
    ap.add_argument("--out", help="write the frame as .ppm (P6) or .png (RGB; alpha dropped)")
    ap.add_argument("--raw", help="write the frame as raw RGBA8 bytes")
    ap.add_argument("--key", help="CURVE: this client's secret certificate (NAME.key from tilecast keygen)")
    ap.add_argument("--server-key", help="CURVE: the server's public certificate (NAME.pub)")
    a = ap.parse_args(argv)
    try:
        with Client(timeout_s=min(5.0, a.timeout), key=a.key, server_key=a.server_key) as c:
            c.connect(a.endpoint, fetch=a.fetch)
            if a.azimuth is not None or a.elevation is not None or a.zoom is not None:
                c.set_camera(azimuth=a.azimuth, elevation=a.elevation, zoom=a.zoom)
            frame = c.fetch_complete(a.timeout) if a.fetch else c.wait_complete(a.timeout)
            f = frame or c.frame
            if f is not None and a.out:
                (f.write_png if a.out.lower().endswith(".png") else f.write_ppm)(a.out)
            if f is not None and a.raw:
                with open(a.raw, "wb") as out:
                    out.write(f.rgba)
            print(json.dumps(dict(epoch=f.epoch if f else None, complete=frame is not None,
                                  width=f.width if f else 0, height=f.height if f else 0,
                                  pixels=f.pixels if f else 0, **c.stats)))
            return 0 if frame is not None else 1
    except (OSError, RuntimeError, ValueError, KeyError) as e:
        print(f"tilecast_client: {type(e).__name__}: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
