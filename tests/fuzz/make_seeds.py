#!/usr/bin/env python3
"""Writes the seed corpora of the fuzz targets (tests/fuzz/corpus/TARGET/). Run from anywhere:
   /usr/bin/python3 tests/fuzz/make_seeds.py [TILECAST_BINARY]
Seeds are small valid inputs (and a few near misses) from which libFuzzer mutates; the default
build replays them through the targets as tests."""
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
CORPUS = os.path.join(HERE, "corpus")
TILECAST = sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "..", "..", "build", "tools", "tilecast", "tilecast")
DICOM = os.path.join(HERE, "..", "..", "..", "shared", "data", "dicom-rt")


def write(target, name, data):
    os.makedirs(os.path.join(CORPUS, target), exist_ok=True)
    with open(os.path.join(CORPUS, target, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


# ---- packet: docs/PROTOCOL.md's header (40 bytes) and records (24 bytes + payload)
def record(tx, ty, level, pixels, codec=0, fmt=1, npix=None):
    payload = pixels if codec != 1 else pixels  # LZ4 seeds would need the lz4 module; raw and fill only
    n = len(pixels) // 4 if npix is None else npix
    raw = len(pixels)
    head = struct.pack("<HHBBBBIII", tx, ty, level, fmt, codec, 0, n, raw, len(payload))
    return head + struct.pack("<I", zlib.crc32(head[:20] + payload)) + payload


def message(records, w, h, levels, ts, mtype=1, flags=0, epoch=1, seq=1):
    head = struct.pack("<IHBBQQHHBBHI", 0x54534354, 3, mtype, flags, epoch, seq, w, h, levels, 0, ts, len(records))
    return head + struct.pack("<I", zlib.crc32(head)) + b"".join(records)


write("packet", "one-tile-one-level", message([record(0, 0, 0, bytes(range(64)))], 4, 4, 1, 4, flags=1))
write("packet", "two-levels", message([record(0, 0, 0, bytes(4)), record(0, 0, 1, bytes(12))], 2, 2, 2, 2))
write("packet", "fill", message([record(1, 0, 0, bytes([9, 8, 7, 255]), codec=3, npix=64)], 16, 8, 4, 8))
write("packet", "snapshot", message([record(0, 0, 0, bytes(4))], 8, 8, 4, 8, mtype=2, flags=2, seq=7))
write("packet", "largest-frame-announced", message([], 8192, 8192, 5, 16))
write("packet", "level-beyond-frame", message([record(0, 0, 1, bytes(12))], 16, 16, 1, 16))

# ---- control: first byte 0 set_camera, 1 set_params, 2 set_transfer_function
for name, kind, body in [
        ("camera-orbit", 0, {"type": "set_camera", "azimuth": 30, "elevation": 10, "zoom": 1.2}),
        ("camera-lookat", 0, {"eye": [0, -300, 0], "lookAt": [0, 0, 0], "up": [0, 0, 1], "ortho": True, "fov": 20}),
        ("camera-ortho-yes", 0, {"ortho": "yes"}),
        ("params", 1, {"mode": "mip", "window": [0, 100], "size": [64, 32], "levels": 3, "tile": 8}),
        ("params-quality", 1, {"quality": 50, "step": 0, "ert": "auto", "shade": False, "light": [0.2, 0.7, 0.3, 16]}),
        ("params-xray", 1, {"mode": "xray", "mu": 0.03, "muZero": 0, "background": [0, 0.5, 1]}),
        ("params-layout", 1, {"layout": "blocked", "blockSize": 4, "scheduler": "queues", "skip": False}),
        ("tf-preset", 2, {"tf": "ct-bone", "huOffset": 1024}),
        ("tf-object", 2, {"tf": {"colour": [[0, 0, 0, 0], [1, 1, 1, 1]], "opacity": [[0, 0], [1, 0.5]],
                                 "relative": True}})]:
    write("control", name, bytes([kind]) + json.dumps(body).encode())
write("control", "nested", bytes([1]) + b'{"size": ' + b"[" * 20 + b"]" * 20 + b"}")

# ---- transfer function (README's format)
write("transfer_function", "absolute",
      json.dumps({"name": "t", "unitLengthMm": 2, "colour": [[0, 0, 0, 0], [1000, 1, 0.9, 0.8]],
                  "opacity": [[0, 0], [300, 0], [1000, 0.8]]}))
write("transfer_function", "relative", json.dumps({"relative": True, "color": [[0, 1, 0, 0], [1, 0, 0, 1]],
                                                   "opacity": [[0, 0], [0.5, 1], [1, 0]]}))
write("transfer_function", "unknown-field", json.dumps({"colour": [[0, 1, 1, 1]], "opacity": [[0, 1]], "x": 1}))

# ---- volume loaders: first byte chooses the file name (fuzz_volume_loaders.cpp's kNames)
NRRD, MHA, NII, DCM, TIF, PNG, MHD, NHDR = range(8)
with tempfile.TemporaryDirectory() as tmp:
    nrrd = os.path.join(tmp, "s.nrrd")
    subprocess.run([TILECAST, "phantom", "sphere", "--size", "6", "-o", nrrd], check=True, stdout=subprocess.DEVNULL)
    with open(nrrd, "rb") as f:
        write("volume_loaders", "nrrd-raw", bytes([NRRD]) + f.read())
    subprocess.run([TILECAST, "phantom", "sphere", "--size", "6", "--gzip", "-o", os.path.join(tmp, "g.nrrd")],
                   check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(tmp, "g.nrrd"), "rb") as f:
        write("volume_loaders", "nrrd-gzip", bytes([NRRD]) + f.read())
    for ext, kind in (("png", PNG), ("tif", TIF)):
        out = os.path.join(tmp, "s." + ext)
        subprocess.run(["oiiotool", "--pattern", "checker:width=2:height=2", "4x3", "3", "-d", "uint8", "-o", out],
                       check=True)
        with open(out, "rb") as f:
            write("volume_loaders", ext, bytes([kind]) + f.read())
write("volume_loaders", "metaimage", bytes([MHA]) +
      b"ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementSpacing = 1 1 2\nElementType = MET_SHORT\n"
      b"BinaryData = True\nBinaryDataByteOrderMSB = False\nElementDataFile = LOCAL\n" + bytes(range(16)))
write("volume_loaders", "metaimage-detached", bytes([MHD]) +
      b"NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nElementDataFile = missing.raw\n")
write("volume_loaders", "nrrd-detached", bytes([NHDR]) +
      b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\ndata file: missing.raw\n")
# NIfTI-1: a 348-byte header, the 4-byte extension flag, then 2x2x2 int16 voxels.
hdr = bytearray(348)
struct.pack_into("<i", hdr, 0, 348)
struct.pack_into("<8h", hdr, 40, 3, 2, 2, 2, 1, 1, 1, 1)
struct.pack_into("<hh", hdr, 70, 4, 16)  # datatype INT16, bitpix
struct.pack_into("<8f", hdr, 76, 1, 1, 1, 1.5, 1, 1, 1, 1)
struct.pack_into("<f", hdr, 108, 352)  # vox_offset
struct.pack_into("<h", hdr, 252, 1)  # qform_code
struct.pack_into("<4s", hdr, 344, b"n+1\0")
write("volume_loaders", "nifti", bytes([NII]) + bytes(hdr) + bytes(4) + struct.pack("<8h", *range(8)))
if os.path.isdir(DICOM):
    for name in ("rtdose_1frame.dcm", "rtdose.dcm"):
        with open(os.path.join(DICOM, name), "rb") as f:
            write("volume_loaders", "dicom-" + name[:-4], bytes([DCM]) + f.read())
print("seeds written to", CORPUS)
