"""The direction of the errors: is a region predicted too near or too far?

Abs rel cannot tell a depth map 2x too far from one 2x too near; the log ratio
``log(pred / gt)`` can (+ = too far). Per region, over its pixels pooled across images (so each
image weighs by its pixel count, as the region protocol averages its metrics): the median and the
mean of the log ratio, and the shares of pixels more than ``tolerance`` too near
(``pred < gt / tolerance``) and too far (``pred > gt · tolerance``; 1.25, the threshold of δ < 1.25).
Pure numpy.
"""

from __future__ import annotations

import numpy as np

__all__ = ["TOLERANCE", "log_ratios", "signed_bias"]

TOLERANCE = 1.25


def log_ratios(gt: np.ndarray, pred: np.ndarray) -> np.ndarray:
    """``log(pred / gt)`` per pixel (both > 0), float32."""
    return np.log(np.asarray(pred, np.float64) / np.asarray(gt, np.float64)).astype(np.float32)


def signed_bias(ratios: np.ndarray, tolerance: float = TOLERANCE) -> dict[str, float | int] | None:
    """Median and mean of the log ratios (N,), the shares too near / too far by more than
    ``tolerance``, and the pixel count; None without pixels."""
    ratios = np.asarray(ratios, np.float64)
    if ratios.size == 0:
        return None
    limit = float(np.log(tolerance))
    return {"median_log_ratio": float(np.median(ratios)), "mean_log_ratio": float(ratios.mean()),
            "too_near": float((ratios < -limit).mean()), "too_far": float((ratios > limit).mean()),
            "pixels": int(ratios.size), "tolerance": float(tolerance)}
