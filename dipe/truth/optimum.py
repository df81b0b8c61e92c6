"""The photometric optimum of a region: the depth scale its photometric error asks for.

For a region (an object instance, or a frame's background) the true depth ``D`` is scaled by each
``s`` of a log-spaced grid and the sources are warped with the true ego-motion; ``s*`` is the scale
that minimises the region's mean per-pixel minimum error over the sources (the training's own PE,
SSIM and minimum reprojection). A static region has ``s* = 1``; an object moving toward the camera
asks to be nearer (``s* < 1``, the paper's oncoming vehicles), one moving with the camera asks to
be far (``s*`` at the grid's far end: the "dark holes"). Every pixel's depth is scaled at once and
each region's mean read off, which equals scaling one region at a time up to SSIM's 3×3 window at
the regions' borders. Pure functions.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import torch

from dipe.truth.reprojection import ScaledReprojector

__all__ = ["SCALE_GRID", "scale_grid", "region_curves", "optimum_scales", "weighted_quantile",
           "summarise_optima"]


def scale_grid(low: float = 0.25, high: float = 4.0, count: int = 41) -> np.ndarray:
    """``count`` log-spaced scales from ``low`` to ``high`` (default: 0.25–4, a step of 7.2 %)."""
    if not 0 < low < 1 < high or count < 3:
        raise ValueError(f"scale grid {low}..{high} x {count}: need 0 < low < 1 < high, count >= 3")
    return np.exp(np.linspace(math.log(low), math.log(high), count))


SCALE_GRID = scale_grid()


@torch.no_grad()
def region_curves(target: torch.Tensor, sources: torch.Tensor, depth: torch.Tensor,
                  K: torch.Tensor, transforms: torch.Tensor, regions: torch.Tensor,
                  num_regions: int, scales: Sequence[float] = SCALE_GRID,
                  alpha: float = 0.85) -> np.ndarray:
    """Mean min-over-sources PE of each region at each depth scale: (R,G) float64.

    ``target`` (1,3,H,W), ``sources`` (S,3,H,W), ``depth`` (H,W) metres > 0, ``K`` (3,3),
    ``transforms`` (S,4,4) ``T_{t->s}``; ``regions`` (H,W) long, the region index of each pixel
    (-1: in none). A region without pixels has NaN curves.
    """
    flat = regions.reshape(-1)
    inside = flat >= 0
    index = flat[inside]
    counts = torch.bincount(index, minlength=num_regions).to(torch.float64)
    curves = np.full((num_regions, len(scales)), np.nan)
    warper = ScaledReprojector(target, sources, depth, K, transforms, alpha)
    for g, scale in enumerate(scales):
        errors = warper.errors(float(scale))
        least = errors.min(dim=1).values.reshape(-1)[inside].to(torch.float64)
        sums = torch.bincount(index, weights=least, minlength=num_regions)
        with np.errstate(invalid="ignore", divide="ignore"):
            curves[:, g] = (sums / counts).numpy()
    return curves


def optimum_scales(curves: np.ndarray, scales: Sequence[float] = SCALE_GRID) -> np.ndarray:
    """``s*`` of each region, the grid scale at the minimum of its curve: (R,G) -> (R,) (NaN for
    a region without pixels)."""
    scales = np.asarray(scales, dtype=np.float64)
    out = np.full(curves.shape[0], np.nan)
    filled = np.isfinite(curves).all(axis=1)
    out[filled] = scales[np.argmin(curves[filled], axis=1)]
    return out


def weighted_quantile(values: np.ndarray, weights: np.ndarray, q: float) -> float:
    """The ``q`` quantile of ``values`` with ``weights`` (the smallest value whose cumulative
    weight reaches ``q`` of the total); NaN when empty."""
    values, weights = np.asarray(values, np.float64), np.asarray(weights, np.float64)
    if values.size == 0 or weights.sum() <= 0:
        return float("nan")
    order = np.argsort(values, kind="stable")
    cumulative = np.cumsum(weights[order])
    return float(values[order][np.searchsorted(cumulative, q * cumulative[-1] - 1e-12)])


def summarise_optima(optima: np.ndarray, pixels: np.ndarray, scales: Sequence[float] = SCALE_GRID,
                     near: float = 0.8, far: float = 1.25) -> dict:
    """Pixel-weighted summary of a pattern's regions' ``s*`` (``optima`` (N,), ``pixels`` (N,)):
    median, quartiles, the weight shares with ``s* < near`` and ``s* > far`` and at the grid's
    ends (the optimum may lie beyond), and the counts."""
    optima, pixels = np.asarray(optima, np.float64), np.asarray(pixels, np.float64)
    keep = np.isfinite(optima) & (pixels > 0)
    optima, pixels = optima[keep], pixels[keep]
    total = pixels.sum()
    if total <= 0:
        return {"regions": 0, "pixels": 0, "median": None, "q25": None, "q75": None,
                "share_below": None, "share_above": None, "share_at_low_end": None,
                "share_at_high_end": None, "near": near, "far": far}
    scales = np.asarray(scales, np.float64)
    return {"regions": int(optima.size), "pixels": int(total),
            "median": weighted_quantile(optima, pixels, 0.5),
            "q25": weighted_quantile(optima, pixels, 0.25),
            "q75": weighted_quantile(optima, pixels, 0.75),
            "share_below": float(pixels[optima < near].sum() / total),
            "share_above": float(pixels[optima > far].sum() / total),
            "share_at_low_end": float(pixels[optima <= scales[0]].sum() / total),
            "share_at_high_end": float(pixels[optima >= scales[-1]].sum() / total),
            "near": near, "far": far}
