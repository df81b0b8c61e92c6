"""Training augmentation and the image pyramid, in numpy/OpenCV (fast enough for data workers).

- Colour jitter as torchvision's ``ColorJitter(brightness=0.2, contrast=0.2, saturation=0.2,
  hue=0.1)`` defines it (factors drawn uniformly from [0.8, 1.2], hue shift from [-0.1, 0.1]
  turns, the four applied in a random order), drawn once per sample and applied identically to
  every frame of it, with probability 0.5. Only the network input is jittered.
- Horizontal flip with probability 0.5: the images are mirrored and the normalised principal
  point moves c_x -> 1 - c_x; the stereo direction flips with it.
- The pyramid: scale r is the image at 1/2^r of the network size, each scale resized from the
  one above with the chosen filter (``data.resize``: Pillow's Lanczos, or the 2x2 area average),
  uint8 channels-last.

Random draws use torch's generator, which DataLoader seeds per worker.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import torch

from dipe.data.images import nearest_depth_per_pixel, resize_image

cv2.setNumThreads(0)

__all__ = ["JitterParams", "sample_jitter", "apply_jitter", "jitter_uint8", "flip_intrinsics", "build_pyramid",
           "resize_sparse_depth", "GRAY_WEIGHTS"]

GRAY_WEIGHTS = np.array([0.299, 0.587, 0.114], np.float32)  # ITU-R 601 luma (OpenCV's RGB2GRAY)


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


def apply_jitter(images: np.ndarray, params: JitterParams) -> np.ndarray:
    """Jitter (F,H,W,3) float32 RGB in [0,1] with one set of parameters; returns a new array.

    Each op is clipped to [0,1] as torchvision does; contrast blends each frame with the mean of
    its own luma (luma = 0.299 R + 0.587 G + 0.114 B).
    """
    if images.ndim != 4 or images.shape[-1] != 3:
        raise ValueError(f"apply_jitter: expected (F,H,W,3), got {images.shape}")
    f, h, w, _ = images.shape
    out = np.array(images, dtype=np.float32, order="C", copy=True).reshape(f * h, w, 3)  # stacked
    spare = None
    for op in params.order:
        if op == 0 and params.brightness != 1.0:
            out *= np.float32(params.brightness)
        elif op == 1 and params.contrast != 1.0:
            c = np.float32(params.contrast)
            frames = out.reshape(f, h, w, 3)
            for i in range(f):  # cv2.mean of an (h,w,3) image: one mean per channel
                mean = float(np.dot(cv2.mean(frames[i])[:3], GRAY_WEIGHTS))
                frames[i] *= c
                frames[i] += np.float32((1 - c) * mean)
        elif op == 2 and params.saturation != 1.0:
            sat = np.float32(params.saturation)
            M = np.eye(3, dtype=np.float32) * sat + (1 - sat) * np.tile(GRAY_WEIGHTS, (3, 1))
            spare = np.empty_like(out) if spare is None else spare
            cv2.transform(out, M, dst=spare)
            out, spare = spare, out
        elif op == 3 and params.hue != 0.0:
            hsv = cv2.cvtColor(out, cv2.COLOR_RGB2HSV)  # float input in [0,1]: H in [0,360)
            # a shift in [0,360): OpenCV wraps hues >= 360 back (but not negative ones)
            hsv[..., 0] += np.float32((params.hue % 1.0) * 360.0)
            cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB, dst=out)
        else:
            continue
        np.clip(out, 0.0, 1.0, out=out)
    return out.reshape(f, h, w, 3)


def jitter_uint8(images: np.ndarray, params: JitterParams) -> np.ndarray:
    """``apply_jitter`` on (F,H,W,3) uint8 RGB: the same operations in float32 on ``x / 255``,
    rounded back to uint8 (what crosses the worker boundary)."""
    if images.dtype != np.uint8:
        raise ValueError(f"jitter_uint8: expected uint8 images, got {images.dtype}")
    out = apply_jitter(np.multiply(images, np.float32(1.0 / 255.0), dtype=np.float32), params)
    out *= np.float32(255.0)
    return np.rint(out, out=out).astype(np.uint8)


def flip_intrinsics(K_normalised: np.ndarray) -> np.ndarray:
    """Normalised (3,3) intrinsics of the mirrored image: c_x -> 1 - c_x."""
    out = np.array(K_normalised, dtype=np.float64, copy=True)
    out[0, 2] = 1.0 - out[0, 2]
    return out


def build_pyramid(images: np.ndarray, num_scales: int, method: str = "lanczos") -> list[np.ndarray]:
    """(F,H,W,3) uint8 -> list over scales r of (F,H/2^r,W/2^r,3) uint8, each level resized from
    the one above (as the authors' loader does): ``lanczos`` with Pillow's Lanczos per frame,
    ``area`` the 2x2 area average (OpenCV ``INTER_AREA``, rounded to uint8)."""
    if images.ndim != 4 or images.shape[-1] != 3 or images.dtype != np.uint8:
        raise ValueError(f"build_pyramid: expected (F,H,W,3) uint8, got {images.shape} {images.dtype}")
    f, h, w, _ = images.shape
    if h % (1 << (num_scales - 1)) or w % (1 << (num_scales - 1)):
        raise ValueError(f"build_pyramid: {h}x{w} is not divisible by 2^{num_scales - 1}")
    levels = [images]
    for r in range(1, num_scales):
        above = levels[-1]
        if method == "area":  # the frames stacked as one tall image: one call per level
            level = cv2.resize(above.reshape(f * (h >> (r - 1)), w >> (r - 1), 3),
                               (w >> r, f * (h >> r)), interpolation=cv2.INTER_AREA)
            levels.append(level.reshape(f, h >> r, w >> r, 3))
        else:
            levels.append(np.stack([resize_image(frame, h >> r, w >> r, method) for frame in above]))
    return levels


def resize_sparse_depth(depth: np.ndarray, height: int, width: int) -> np.ndarray:
    """Sparse depth (H0,W0) (0 = none) -> (height,width): every valid pixel moves to the pixel of
    the smaller grid that holds its centre, the nearest depth kept (no averaging with holes)."""
    h0, w0 = depth.shape
    rows, cols = np.nonzero(depth > 0)
    values = depth[rows, cols]
    r = np.minimum(((rows + 0.5) * (height / h0)).astype(np.int64), height - 1)
    c = np.minimum(((cols + 0.5) * (width / w0)).astype(np.int64), width - 1)
    return nearest_depth_per_pixel(r, c, values, height, width)
