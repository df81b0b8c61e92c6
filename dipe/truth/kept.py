"""Which pixels each mask of the objective keeps, counted per motion pattern.

At the true depth and ego-motion a static pixel's reprojection is right, so what a mask drops
there is what the objective would drop once the networks are right: the moving and occluded
pixels it should drop, and the static ones it should not. Counts are over (pixel, source) pairs,
the unit every mask decides on. Pure functions.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np
import torch

from dipe.masks import (auto_mask, identity_automask, min_reprojection_mask, outlier_mask,
                        principled_mask)

__all__ = ["MASK_NAMES", "mask_decisions", "kept_counts", "detection_counts", "share_interval"]

MASK_NAMES: tuple[str, ...] = ("outlier", "min_reprojection", "identity_automask", "auto",
                               "principled", "dipe")
"""``outlier``: the band ``μ - lσ < P_s < μ + uσ`` (Eq. 3); ``min_reprojection``: the winner of the
per-pixel minimum (Eq. 8); ``identity_automask``: Monodepth2's, ``P_s`` below every identity error;
``auto``: Eq. 7, ``P_s < PE(I_t, I_s)``; ``principled``: inside the source image (Eq. 6);
``dipe``: all four of DiPE's together (Eq. 9)."""


@torch.no_grad()
def mask_decisions(errors: torch.Tensor, identity: torch.Tensor, grid: torch.Tensor,
                   lower: float = 1.0, upper: float = 0.5) -> dict[str, torch.Tensor]:
    """Every mask of :data:`MASK_NAMES` (each (1,S,H,W) bool, True = kept) and ``above_upper``, the
    pairs the outlier band drops for a too large error (``P_s >= μ + uσ``).

    ``errors``, ``identity`` (1,S,H,W): the warped and the unwarped sources' PE; ``grid``
    (S,H,W,2): the sampling coordinates of each source.
    """
    band = outlier_mask(errors, lower, upper)
    num_sources = errors.shape[1]
    inside = principled_mask(grid).permute(1, 0, 2, 3)  # (S,1,H,W) -> (1,S,H,W)
    decisions = {
        "outlier": band.mask,
        "min_reprojection": min_reprojection_mask(errors),
        "identity_automask": identity_automask(errors, identity, noise=0.0).mask,
        "auto": auto_mask(errors, identity),
        "principled": inside.expand(1, num_sources, -1, -1),
    }
    decisions["dipe"] = (decisions["outlier"] & decisions["min_reprojection"] & decisions["auto"]
                         & decisions["principled"])
    decisions["above_upper"] = errors >= (band.mu + band.upper * band.sigma).view(-1, 1, 1, 1)
    return decisions


def kept_counts(decisions: Mapping[str, torch.Tensor], labels: torch.Tensor,
                patterns: Mapping[str, tuple[int, ...]]) -> dict[str, dict[str, tuple[int, int, int, int]]]:
    """Per mask and pattern, ``(kept pairs, all pairs, kept pixels, all pixels)`` of the pattern's
    pixels; a pixel is kept when the mask keeps at least one of its sources.

    ``labels`` (H,W) motion-pattern ids; ``patterns``: name -> the label values it holds."""
    out: dict[str, dict[str, tuple[int, int, int, int]]] = {}
    for pattern, values in patterns.items():
        member = torch.isin(labels, torch.tensor(values, dtype=labels.dtype))  # (H,W)
        pixels = int(member.sum())
        for name in MASK_NAMES:
            keep = decisions[name][0]  # (S,H,W)
            out.setdefault(name, {})[pattern] = (int((keep & member).sum()), pixels * keep.shape[0],
                                                 int((keep.any(dim=0) & member).sum()), pixels)
    return out


def detection_counts(flagged: torch.Tensor, positive: torch.Tensor,
                     considered: torch.Tensor) -> tuple[int, int, int]:
    """True positives, false positives and false negatives of ``flagged`` against ``positive``
    over the ``considered`` pairs (all (1,S,H,W) bool)."""
    flagged, positive = flagged & considered, positive & considered
    return (int((flagged & positive).sum()), int((flagged & ~positive).sum()),
            int((~flagged & positive).sum()))


def share_interval(kept: np.ndarray, total: np.ndarray, samples: int = 1000, seed: int = 0,
                   confidence: float = 0.95) -> tuple[float | None, list[float] | None]:
    """The pooled share ``sum(kept) / sum(total)`` over frames and its bootstrap interval over
    frames (``kept``, ``total`` (N,) per frame); (None, None) when there is nothing to count."""
    kept, total = np.asarray(kept, np.float64), np.asarray(total, np.float64)
    if total.sum() <= 0:
        return None, None
    share = float(kept.sum() / total.sum())
    if samples <= 0 or kept.size < 2:
        return share, None
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, kept.size, size=(samples, kept.size))
    sums_total = total[picks].sum(axis=1)
    ok = sums_total > 0
    shares = kept[picks].sum(axis=1)[ok] / sums_total[ok]
    tail = (1 - confidence) / 2
    return share, [float(np.quantile(shares, tail)), float(np.quantile(shares, 1 - tail))]
