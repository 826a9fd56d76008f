"""The peer benchmark's scenes, fixed before any speed work: volumes, transfer functions, views.

Transfer functions are piecewise linear in the stored values, with opacity per unit_mm of
material (Tilecast's unitLengthMm, VTK's ScalarOpacityUnitDistance). Every scene's "glass"
function gives every value at least 0.004 opacity per mm, so no sample can be skipped.
"""
import json
import os
from dataclasses import dataclass

import numpy as np

DATA = os.environ.get("TILECAST_DATA") or os.path.normpath(
    os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "shared", "data"))
SYNTHETIC_SEED = 20261213
SYNTHETIC_DIMS = (512, 512, 218)
SYNTHETIC_SPACING_MM = (0.8, 0.8, 1.5)


@dataclass(frozen=True)
class TransferFunction:
    name: str
    colour: tuple  # ((value, r, g, b), ...)
    opacity: tuple  # ((value, alpha per unit_mm), ...)
    unit_mm: float = 1.0

    def write_json(self, path):
        with open(path, "w") as f:
            json.dump({"unitLengthMm": self.unit_mm, "colour": self.colour, "opacity": self.opacity}, f)


@dataclass(frozen=True)
class Scene:
    volume: str  # a key of volume_paths()
    tf: TransferFunction
    shade: bool
    size: tuple = (512, 512)
    azimuth: float = 30.0
    elevation: float = 20.0
    zoom: float = 1.3
    # "default": Tilecast at its defaults (step and early termination chosen for --quality 45), VTK
    # at one voxel (the smallest spacing, its own default); "voxel": both at one voxel.
    step: str = "default"

    @property
    def name(self):
        step = "" if self.step == "default" else ", 1-voxel step"
        return f"{self.volume}, {self.tf.name}, shade {'on' if self.shade else 'off'}{step}"


BROWN_TO_WHITE = ((0.55, 0.25, 0.15), (0.88, 0.6, 0.32), (1, 0.94, 0.84), (1, 1, 1))


def bone(name, values, alphas):
    """A bone-like function: transparent up to values[0], then brown to white and nearly opaque."""
    colour = tuple((v, *c) for v, c in zip(values, BROWN_TO_WHITE))
    return TransferFunction(name, colour, tuple(zip(values, alphas)))


def glass(name, lo, mid, hi):
    """A very transparent ramp: 0.004 opacity per mm at lo, rising to 0.03 per mm at hi."""
    colour = ((lo, 0.3, 0.45, 0.7), (mid, 0.8, 0.8, 0.85), (hi, 1, 1, 1))
    return TransferFunction(name, colour, ((lo, 0.004), (mid, 0.01), (hi, 0.03)))


TFS = {
    "ct-head": (bone("bone", (1150, 1300, 1700, 2500), (0, 0.2, 0.7, 0.95)), glass("glass", 0, 1300, 2500)),
    "engine": (bone("bone", (100, 140, 200, 255), (0, 0.3, 0.8, 0.95)), glass("glass", 0, 140, 255)),
    "synthetic": (bone("bone", (170, 195, 225, 255), (0, 0.3, 0.8, 0.95)), glass("glass", 0, 130, 255)),
}
STEEP = TransferFunction("steep", ((1150, 0.88, 0.6, 0.32), (1400, 1, 0.97, 0.92)),
                         ((1150, 0), (1250, 0.5), (1400, 0.95)))


def all_scenes(smoke=False):
    """Per volume: bone and glass, shading on and off; the CT head also at one voxel per step; the
    steep head-and-neck scene last. Smoke mode keeps the list but shrinks every image."""
    scenes = []
    for volume, tfs in TFS.items():
        scenes += [Scene(volume, tf, shade) for tf in tfs for shade in (True, False)]
    scenes += [Scene("ct-head", tf, shade, step="voxel") for tf in TFS["ct-head"] for shade in (True, False)]
    scenes.append(Scene("hn-ct", STEEP, True, size=(256, 256), azimuth=37, elevation=21))
    if smoke:
        scenes = [Scene(s.volume, s.tf, s.shade, (64, 64), s.azimuth, s.elevation, s.zoom, s.step) for s in scenes]
    return scenes


def volume_paths(cache_dir, smoke=False):
    """Volume key -> header path, or None when its data are missing."""
    def existing(path):
        return path if os.path.exists(path) else None

    return {
        "ct-head": existing(os.path.join(DATA, "ct-head", "CThead_256x256x113_int16_BE.raw.nhdr")),
        "engine": existing(os.path.join(DATA, "engine", "engine_256x256x128_uint8.nhdr")),
        "synthetic": synthetic_volume(cache_dir, smoke),
        "hn-ct": existing(os.path.join(DATA, "hn-ct-dose", "ct_128x128x128_int16.raw.nhdr")),
    }


def synthetic_volume(cache_dir, smoke=False):
    """Writes (once) the synthetic CT-like u8 volume as .nhdr + .raw in cache_dir; returns the .nhdr."""
    dims = (64, 64, 28) if smoke else SYNTHETIC_DIMS
    spacing = tuple(s * SYNTHETIC_DIMS[0] / dims[0] for s in SYNTHETIC_SPACING_MM) if smoke else SYNTHETIC_SPACING_MM
    base = os.path.join(cache_dir, f"synthetic_{dims[0]}x{dims[1]}x{dims[2]}_u8_seed{SYNTHETIC_SEED}")
    if not os.path.exists(base + ".nhdr"):
        os.makedirs(cache_dir, exist_ok=True)
        synthetic_voxels(dims).tofile(base + ".raw")
        with open(base + ".nhdr", "w") as f:
            f.write("NRRD0004\n# Synthetic CT-like volume of bench/peers (numpy, fixed seed)\ntype: uint8\n"
                    f"dimension: 3\nsizes: {dims[0]} {dims[1]} {dims[2]}\nspacings: {' '.join(map(str, spacing))}\n"
                    f"endian: little\nencoding: raw\ndata file: {os.path.basename(base)}.raw\n")
    return base + ".nhdr"


def synthetic_voxels(dims):
    """A smooth ellipsoidal body of soft tissue (~135), a bone shell (~220) around a brain (~118)
    with two darker ventricles, slow variations and Gaussian noise; x fastest, as NRRD wants."""
    nx, ny, nz = dims
    rng = np.random.default_rng(SYNTHETIC_SEED)
    width = 2.0 / min(nx, ny)  # edges about two voxels wide, so the data are smooth
    y, x = np.meshgrid(np.linspace(-1, 1, ny), np.linspace(-1, 1, nx), indexing="ij")
    out = np.empty((nz, ny, nx), np.uint8)
    for k, z in enumerate(np.linspace(-1, 1, nz)):
        r = np.sqrt((x / 0.85) ** 2 + (y / 0.7) ** 2 + (z / 0.95) ** 2)

        def inside(edge):  # 1 inside the ellipsoid of radius edge, 0 outside, linear across the edge
            return np.clip((edge - r) / width + 0.5, 0, 1)

        v = 135.0 * inside(1.0)
        v += (118 - v) * inside(0.86)
        v += (220 - v) * (inside(0.94) - inside(0.86))
        for cx in (-0.15, 0.15):
            ventricle = np.sqrt(((x - cx) / 0.1) ** 2 + (y / 0.3) ** 2 + ((z - 0.1) / 0.25) ** 2)
            v += (100 - v) * np.clip((1 - ventricle) / (5 * width) + 0.5, 0, 1)
        v += 6 * np.sin(3 * x) * np.cos(2 * y) * np.sin(2 * z + 0.5) * inside(1.0)
        v += rng.normal(0, 3, v.shape)
        out[k] = np.clip(np.rint(v), 0, 255).astype(np.uint8)
    return out
