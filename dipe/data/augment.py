"""Training augmentation and the image pyramid, in numpy/OpenCV (fast enough for data workers).

- Colour jitter as torchvision's ``ColorJitter(brightness=0.2, contrast=0.2, saturation=0.2,
  hue=0.1)`` defines it (factors drawn uniformly from [0.8, 1.2], hue shift from [-0.1, 0.1]
  turns, the four applied in a random order), drawn once per sample and applied identically to
  every frame of it, with probability 0.5. Only the network input is jittered.
- Horizontal flip with probability 0.5: the images are mirrored and the normalised principal
  point moves c_x -> 1 - c_x; the stereo direction flips with it.
- The pyramid: scale r is the image at 1/2^r of the network size, each scale the 2x2 area
  average of the one above.

Random draws use torch's generator, which DataLoader seeds per worker.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import torch

cv2.setNumThreads(0)

__all__ = ["JitterParams", "sample_jitter", "apply_jitter", "flip_intrinsics", "build_pyramid",
           "resize_sparse_depth", "GRAY_WEIGHTS"]

GRAY_WEIGHTS = np.array([0.2989, 0.587, 0.114], np.float32)  # ITU-R 601, as torchvision


@dataclass(frozen=True)
class JitterParams:
    """One sample's colour jitter: factors, hue shift (turns) and the order of the four ops."""

    brightness: float = 1.0
    contrast: float = 1.0
    saturation: float = 1.0
    hue: float = 0.0
    order: tuple[int, ...] = (0, 1, 2, 3)  # 0 brightness, 1 contrast, 2 saturation, 3 hue


def sample_jitter(brightness: float = 0.2, contrast: float = 0.2, saturation: float = 0.2,
                  hue: float = 0.1, generator: torch.Generator | None = None) -> JitterParams:
    """Draw jitter parameters as torchvision's ColorJitter does."""
    u = torch.rand(4, generator=generator, dtype=torch.float64).tolist()
    order = tuple(torch.randperm(4, generator=generator).tolist())
    return JitterParams(
        brightness=1.0 - brightness + 2 * brightness * u[0],
        contrast=1.0 - contrast + 2 * contrast * u[1],
        saturation=1.0 - saturation + 2 * saturation * u[2],
        hue=-hue + 2 * hue * u[3],
        order=order,
    )


def _gray(images: np.ndarray) -> np.ndarray:
    """(..., 3) -> (..., 1) luma."""
    return (images @ GRAY_WEIGHTS)[..., None]


def apply_jitter(images: np.ndarray, params: JitterParams) -> np.ndarray:
    """Jitter (F,H,W,3) float32 RGB in [0,1] with one set of parameters; returns a new array.

    Contrast blends each frame with the mean of its own luma (as torchvision does per image).
    """
    if images.ndim != 4 or images.shape[-1] != 3:
        raise ValueError(f"apply_jitter: expected (F,H,W,3), got {images.shape}")
    out = np.array(images, dtype=np.float32, copy=True)
    f, h, w, _ = out.shape
    for op in params.order:
        if op == 0 and params.brightness != 1.0:
            out *= np.float32(params.brightness)
        elif op == 1 and params.contrast != 1.0:
            c = np.float32(params.contrast)
            mean = _gray(out).reshape(f, -1).mean(axis=1).reshape(f, 1, 1, 1)
            out *= c
            out += (1 - c) * mean
        elif op == 2 and params.saturation != 1.0:
            s = np.float32(params.saturation)
            gray = _gray(out)
            out *= s
            out += (1 - s) * gray
        elif op == 3 and params.hue != 0.0:
            np.clip(out, 0.0, 1.0, out=out)
            hsv = cv2.cvtColor(out.reshape(f * h, w, 3), cv2.COLOR_RGB2HSV)  # H in degrees
            hue = hsv[..., 0]
            hue += np.float32(params.hue * 360.0)
            np.mod(hue, 360.0, out=hue)
            out = cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB).reshape(f, h, w, 3)
        np.clip(out, 0.0, 1.0, out=out)
    return out


def flip_intrinsics(K_normalised: np.ndarray) -> np.ndarray:
    """Normalised (3,3) intrinsics of the mirrored image: c_x -> 1 - c_x."""
    out = np.array(K_normalised, dtype=np.float64, copy=True)
    out[0, 2] = 1.0 - out[0, 2]
    return out


def build_pyramid(images: np.ndarray, num_scales: int) -> list[np.ndarray]:
    """(F,H,W,3) float32 -> list over scales r of (F,H/2^r,W/2^r,3), by 2x2 area averaging."""
    f, h, w, c = images.shape
    if h % (1 << (num_scales - 1)) or w % (1 << (num_scales - 1)):
        raise ValueError(f"build_pyramid: {h}x{w} is not divisible by 2^{num_scales - 1}")
    levels = [images]
    stacked = images.reshape(f * h, w, c)  # halving a stack of even-height frames keeps them apart
    for r in range(1, num_scales):
        stacked = cv2.resize(stacked, (w >> r, (f * h) >> r), interpolation=cv2.INTER_AREA)
        levels.append(stacked.reshape(f, h >> r, w >> r, c))
    return levels


def resize_sparse_depth(depth: np.ndarray, height: int, width: int) -> np.ndarray:
    """Sparse depth (H0,W0) (0 = none) -> (height,width): every valid pixel moves to the pixel of
    the smaller grid that holds its centre, the nearest depth kept (no averaging with holes)."""
    h0, w0 = depth.shape
    rows, cols = np.nonzero(depth > 0)
    values = depth[rows, cols]
    r = np.minimum(((rows + 0.5) * (height / h0)).astype(np.int64), height - 1)
    c = np.minimum(((cols + 0.5) * (width / w0)).astype(np.int64), width - 1)
    flat = r * width + c
    order = np.lexsort((values, flat))
    flat, values = flat[order], values[order]
    first = np.ones(flat.size, bool)
    first[1:] = flat[1:] != flat[:-1]
    out = np.zeros(height * width, np.float32)
    out[flat[first]] = values[first]
    return out.reshape(height, width)
