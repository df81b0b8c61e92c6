"""Reading images and label maps from disk, and the one resize training and evaluation share.

Everything here returns numpy arrays in a fixed layout: colour images (H,W,3) uint8 RGB, 16-bit
maps (H,W) uint16, label maps (H,W) uint8. An unreadable file is a ``DataError`` naming it.
OpenCV's own thread pool is switched off (``cv2.setNumThreads(0)``) when this module is imported,
so several DataLoader workers do not oversubscribe the cores.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import torch

from dipe.data.errors import DataError

cv2.setNumThreads(0)
cv2.ocl.setUseOpenCL(False)

__all__ = ["read_rgb", "read_bgr", "image_size", "png_size", "file_image_size", "read_uint16_png", "read_label_png", "resize_image",
           "RESIZE_METHODS", "prepare_image", "VOC_COLORMAP"]


def read_rgb(path: str | Path) -> np.ndarray:
    """An 8-bit colour image as (H,W,3) uint8 RGB."""
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise DataError(f"{path}: cannot read the image (missing, empty or not an image file)")
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


def read_bgr(path: str | Path) -> np.ndarray:
    """An 8-bit colour image as OpenCV reads it, (H,W,3) uint8 BGR (convert after resizing)."""
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise DataError(f"{path}: cannot read the image (missing, empty or not an image file)")
    return image


def image_size(path: str | Path) -> tuple[int, int]:
    """(width, height) of an image file (decodes it; use sparingly)."""
    image = read_rgb(path)
    return image.shape[1], image.shape[0]


def png_size(path: str | Path) -> tuple[int, int]:
    """(width, height) of a PNG from its header, without decoding it."""
    try:
        with open(path, "rb") as handle:
            head = handle.read(24)
    except OSError as err:
        raise DataError(f"{path}: cannot read: {err}") from None
    if len(head) < 24 or head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        raise DataError(f"{path}: not a PNG file")
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def file_image_size(path: str | Path) -> tuple[int, int]:
    """(width, height) of an image file: from the header for PNG, else by decoding it."""
    if str(path).lower().endswith(".png"):
        return png_size(path)
    return image_size(path)


def read_uint16_png(path: str | Path) -> np.ndarray:
    """A single-channel 16-bit PNG (depth x 256, disparity) as (H,W) uint16."""
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise DataError(f"{path}: cannot read the PNG (missing, empty or not an image file)")
    if image.ndim != 2 or image.dtype != np.uint16:
        raise DataError(f"{path}: expected a single-channel 16-bit PNG, got shape {image.shape} "
                        f"dtype {image.dtype}")
    return image


# The colours labelme (and PASCAL VOC) give label indices 0..; used when a palette PNG comes back
# as colour (OpenCV expands palettes).
def _voc_colormap(n: int = 256) -> np.ndarray:
    cmap = np.zeros((n, 3), np.uint8)
    for i in range(n):
        c, r, g, b = i, 0, 0, 0
        for j in range(8):
            r |= ((c >> 0) & 1) << (7 - j)
            g |= ((c >> 1) & 1) << (7 - j)
            b |= ((c >> 2) & 1) << (7 - j)
            c >>= 3
        cmap[i] = (r, g, b)
    return cmap


VOC_COLORMAP = _voc_colormap()


def read_label_png(path: str | Path, max_label: int | None = None) -> np.ndarray:
    """A label map as (H,W) uint8 indices.

    Grey PNGs are read as they are; palette PNGs (as labelme writes them) give their palette
    indices (through Pillow when it is installed, else by mapping the VOC colours back).
    """
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such label file")
    labels = None
    try:
        from PIL import Image  # optional: installed with matplotlib
    except ImportError:  # pragma: no cover - Pillow is present in the pinned environment
        Image = None
    if Image is not None:
        try:
            with Image.open(path) as im:
                if im.mode in ("P", "L", "I;16", "I"):
                    labels = np.asarray(im)
                elif im.mode in ("RGB", "RGBA"):
                    labels = _colours_to_indices(np.asarray(im.convert("RGB")), path)
                else:
                    raise DataError(f"{path}: unsupported label PNG mode {im.mode!r}")
        except DataError:
            raise
        except Exception as err:  # Pillow raises several types for broken files
            raise DataError(f"{path}: cannot read the label PNG: {err}") from err
    else:  # pragma: no cover
        image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if image is None:
            raise DataError(f"{path}: cannot read the label PNG")
        labels = image if image.ndim == 2 else _colours_to_indices(
            cv2.cvtColor(image[..., :3], cv2.COLOR_BGR2RGB), path)
    if labels.ndim != 2:
        raise DataError(f"{path}: expected a single-channel label map, got shape {labels.shape}")
    if max_label is not None and labels.size and int(labels.max()) > max_label:
        raise DataError(f"{path}: label value {int(labels.max())} out of range 0..{max_label}")
    return labels.astype(np.uint8)


def _colours_to_indices(rgb: np.ndarray, path: Path) -> np.ndarray:
    codes = (rgb[..., 0].astype(np.int32) << 16) | (rgb[..., 1].astype(np.int32) << 8) | rgb[..., 2]
    table = (VOC_COLORMAP[:, 0].astype(np.int32) << 16) | (VOC_COLORMAP[:, 1].astype(np.int32) << 8) \
        | VOC_COLORMAP[:, 2]
    lookup = {int(c): i for i, c in enumerate(table)}
    out = np.zeros(codes.shape, np.uint8)
    for code in np.unique(codes):
        if int(code) not in lookup:
            r, g, b = (int(code) >> 16) & 255, (int(code) >> 8) & 255, int(code) & 255
            raise DataError(f"{path}: colour ({r},{g},{b}) is not a label colour")
        out[codes == code] = lookup[int(code)]
    return out


RESIZE_METHODS = ("lanczos", "area")
"""``data.resize``: ``lanczos`` (the authors': PIL's antialiased Lanczos, every pyramid level from
the one above) or ``area`` (OpenCV area averaging, a 2x2 box pyramid)."""


def resize_image(image: np.ndarray, height: int, width: int, method: str = "lanczos") -> np.ndarray:
    """Resize (H0,W0,C) or (H0,W0) uint8 to (height,width) (the one resize of the project's images).

    ``lanczos``: Pillow's ``Image.resize(..., Image.LANCZOS)`` (= ``ANTIALIAS``, what the authors'
    ``transforms.Resize`` calls): a Lanczos-3 kernel whose support grows with the shrink factor,
    so it antialiases (OpenCV's ``INTER_LANCZOS4`` has a fixed 8x8 support and aliases: on the
    mini world's 416x128 -> 192x64 frames it differs from Pillow's by 2.9 grey levels on average,
    which is why it is not used). ``area``: area averaging (for a factor between 1 and 2 as a
    bilinear resample to twice the target and the exact 2x2 average, 2-3x faster than OpenCV's
    fractional area path); enlarging is bilinear.
    """
    h0, w0 = image.shape[:2]
    if (h0, w0) == (height, width):
        return image
    if method == "lanczos":
        return _pil_lanczos(image, height, width)
    if method != "area":
        raise ValueError(f"resize_image: method must be one of {', '.join(RESIZE_METHODS)}, got {method!r}")
    if height <= h0 and width <= w0:
        if h0 < 2 * height and w0 < 2 * width:
            double = cv2.resize(image, (2 * width, 2 * height), interpolation=cv2.INTER_LINEAR)
            return cv2.resize(double, (width, height), interpolation=cv2.INTER_AREA)
        return cv2.resize(image, (width, height), interpolation=cv2.INTER_AREA)
    return cv2.resize(image, (width, height), interpolation=cv2.INTER_LINEAR)


def _pil_lanczos(image: np.ndarray, height: int, width: int) -> np.ndarray:
    from PIL import Image

    if image.dtype != np.uint8 or image.ndim not in (2, 3) or (image.ndim == 3 and image.shape[2] != 3):
        raise ValueError(f"resize_image: lanczos takes (H,W) or (H,W,3) uint8, got {image.shape} {image.dtype}")
    resized = Image.fromarray(np.ascontiguousarray(image)).resize((width, height), Image.Resampling.LANCZOS)
    return np.asarray(resized)


def prepare_image(image: np.ndarray, height: int, width: int, method: str = "lanczos") -> torch.Tensor:
    """(H0,W0,3) uint8 RGB -> (1,3,height,width) float32 in [0,1], resized as in training
    (``method``: ``cfg.data.resize``)."""
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ValueError(f"prepare_image: expected (H,W,3) uint8 RGB, got {image.shape} {image.dtype}")
    resized = resize_image(image, height, width, method)
    tensor = torch.from_numpy(np.ascontiguousarray(resized.transpose(2, 0, 1)))
    return tensor.unsqueeze(0).float().div_(255.0)


def nearest_depth_per_pixel(rows: np.ndarray, cols: np.ndarray, depth: np.ndarray,
                            height: int, width: int) -> np.ndarray:
    """Scatter depths (N,) at integer pixels (rows, cols) (N,) into a (height,width) float32 map
    (0 = none), keeping the nearest (smallest) depth where several land on one pixel."""
    flat = rows.astype(np.int64) * width + cols.astype(np.int64)
    order = np.lexsort((depth, flat))  # by pixel, nearest first
    flat, depth = flat[order], depth[order]
    first = np.ones(flat.size, bool)
    first[1:] = flat[1:] != flat[:-1]
    out = np.zeros(height * width, np.float32)
    out[flat[first]] = depth[first]
    return out.reshape(height, width)
