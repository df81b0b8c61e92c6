"""Sensor effects applied to a rendered image: optical blur, exposure change, noise, 8-bit
quantisation and optional JPEG artefacts. Deterministic given the generator passed in."""

from __future__ import annotations

import cv2
import numpy as np

from dipe.config import RealismConfig

__all__ = ["expose", "exposure_gains"]


def exposure_gains(n: int, jitter: float, rng: np.random.Generator) -> np.ndarray:
    """(n,) auto-exposure gains of consecutive frames: the log gain is a mean-reverting random walk
    with standard deviation ``jitter`` whose frame-to-frame change is about a third of that."""
    if jitter <= 0:
        return np.ones(n)
    a = 0.95  # AR(1): stationary std = step / sqrt(1 - a^2)
    step = jitter * np.sqrt(1 - a * a)
    x = np.empty(n)
    x[0] = rng.normal(0.0, jitter)
    for i in range(1, n):
        x[i] = a * x[i - 1] + rng.normal(0.0, step)
    return np.exp(x)


def expose(rgb: np.ndarray, realism: RealismConfig, rng: np.random.Generator, gain: float = 1.0) -> np.ndarray:
    """(H,W,3) float RGB in [0,1] -> (H,W,3) uint8 RGB as a camera with exposure ``gain`` would
    record it: optical blur, gain, sensor noise, 8-bit quantisation, optional JPEG artefacts."""
    img = rgb.astype(np.float32)
    if realism.blur_sigma > 0:
        img = cv2.GaussianBlur(img, (0, 0), realism.blur_sigma, borderType=cv2.BORDER_REFLECT)
    img = img * np.float32(gain)
    if realism.noise_std > 0:
        img = img + rng.normal(0.0, realism.noise_std, img.shape).astype(np.float32)
    out = np.clip(np.rint(img * 255.0), 0, 255).astype(np.uint8)
    if realism.jpeg_quality > 0:
        ok, buf = cv2.imencode(".jpg", out[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, realism.jpeg_quality])
        out = cv2.imdecode(buf, cv2.IMREAD_COLOR)[..., ::-1].copy()
    return out
