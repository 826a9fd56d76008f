"""Image reading and comparison for the peer benchmark.

Images are compared as float RGB in 0..1 over black. The reference EXR is 32-bit float and is
read with OpenImageIO's Python module (Debian's python3-openimageio), which returns its floats
unchanged; an 8-bit PNG reads as exactly k/255, and VTK's framebuffer bytes are divided by 255
the same way, so nothing is rounded or resampled between the renderers and the comparison.
"""
import numpy as np

try:
    import OpenImageIO as oiio
except ImportError:  # the message says what to install; nothing else in the benchmark needs it
    oiio = None


def read(path):
    """(height, width, channels) float array, row 0 at the top."""
    if oiio is None:
        raise SystemExit("reading EXR needs OpenImageIO's Python module: apt-get install python3-openimageio")
    image = oiio.ImageInput.open(path)
    if image is None:
        raise SystemExit(f"{path}: {oiio.geterror()}")
    pixels = image.read_image("float")
    image.close()
    return np.asarray(pixels, dtype=np.float64)


def alpha_or_colour(image):
    """The image's alpha where it has one; else, over black, whether any colour channel is lit
    (an 8-bit image without alpha can only miss a pixel whose colour rounds to 0)."""
    if image.shape[2] >= 4:
        return image[..., 3]
    return image[..., :3].max(axis=2)


def psnr(test, ref, mask=None):
    """PSNR in dB over RGB (peak 1), over the whole image or the pixels where mask is set."""
    err = (test[..., :3] - ref[..., :3]) ** 2
    if mask is not None:
        err = err[mask]
    mse = err.mean() if err.size else 0.0
    return float("inf") if mse == 0 else 10 * np.log10(1 / mse)


def psnr_pair(test, ref):
    """(whole image, pixels where either image has alpha > 0). `tilecast render` writes colour
    over the background without alpha, the reference too: there a pixel counts where any colour
    channel is lit over black."""
    covered = (alpha_or_colour(test) > 0) | (alpha_or_colour(ref) > 0)
    return psnr(test, ref), psnr(test, ref, covered)


def silhouette_iou(a, b, level=3 / 255):
    """Intersection over union of the pixels brighter than `level` in two images: whether two
    renderers drew the volume in the same place from the same viewpoint."""
    sa, sb = a[..., :3].max(axis=2) > level, b[..., :3].max(axis=2) > level
    union = (sa | sb).sum()
    return float((sa & sb).sum() / union) if union else 1.0


def write_png(path, image):
    """8-bit RGB (the images come from 8-bit sources, so this is exact)."""
    rgb = np.clip(np.rint(image[..., :3] * 255), 0, 255).astype(np.uint8)
    out = oiio.ImageOutput.create(path)
    out.open(path, oiio.ImageSpec(rgb.shape[1], rgb.shape[0], 3, "uint8"))
    out.write_image(rgb)
    out.close()
