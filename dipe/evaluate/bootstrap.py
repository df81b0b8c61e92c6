"""Bootstrap confidence intervals over test images (beyond the paper).

The tables average per-image metrics over a few hundred images; whether the difference between two
rows is larger than the noise of that average is what a percentile bootstrap answers: resample the
images with replacement ``samples`` times (fixed seed, so the interval is reproducible), recompute
the table's average each time, and report the ``(1 − c)/2`` and ``(1 + c)/2`` percentiles.

For region metrics the average is the pixel-count-weighted one of Table IV; a resampled image keeps
its weight, so a resample's average is ``Σ n_i w_i e_i / Σ n_i w_i`` with ``n_i`` the number of
times image i was drawn. A resample that draws no image with pixels in a region is left out of that
region's percentiles.
"""

from __future__ import annotations

import numpy as np

__all__ = ["resample_counts", "bootstrap_intervals"]


def resample_counts(num_items: int, samples: int, seed: int = 0) -> np.ndarray:
    """(samples, num_items) int counts: how often each item is drawn in each resample of size
    ``num_items`` with replacement (a multinomial draw, equivalent to drawing indices)."""
    rng = np.random.default_rng(seed)
    return rng.multinomial(num_items, np.full(num_items, 1.0 / num_items), size=samples)


def bootstrap_intervals(values: np.ndarray, weights: np.ndarray | None, samples: int,
                        confidence: float = 0.95, seed: int = 0,
                        counts: np.ndarray | None = None) -> np.ndarray:
    """Percentile-bootstrap interval of the (weighted) mean over items, per column.

    ``values``: (N,M) per-item metrics; ``weights``: (N,) or None (plain mean). ``counts``: optional
    precomputed (samples, N) resample counts, so several regions share the same resamples.
    Returns (M,2) ``[lo, hi]``; NaN where no resample has positive weight.
    """
    values = np.asarray(values, dtype=np.float64)
    if values.ndim == 1:
        values = values[:, None]
    n = values.shape[0]
    if n == 0:
        return np.full((values.shape[1], 2), np.nan)
    if counts is None:
        counts = resample_counts(n, samples, seed)
    w = np.ones(n) if weights is None else np.asarray(weights, dtype=np.float64)
    cw = counts * w[None, :]  # (B,N)
    totals = cw.sum(axis=1)  # (B,)
    ok = totals > 0
    if not ok.any():
        return np.full((values.shape[1], 2), np.nan)
    means = (cw[ok] @ values) / totals[ok, None]  # (B',M)
    alpha = (1.0 - confidence) / 2.0
    lo, hi = np.percentile(means, [100 * alpha, 100 * (1 - alpha)], axis=0)
    return np.stack([lo, hi], axis=1)
