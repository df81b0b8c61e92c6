"""The photometric error of the paper (Eq. 13): ``PE(a,b) = α(1 - SSIM(a,b))/2 + (1 - α)|a - b|``.

SSIM is computed on 3x3 windows (a box filter, as Monodepth2 does) with reflection padding of one
pixel, ``C1 = 0.01²``, ``C2 = 0.03²`` (images in [0,1]); its dissimilarity ``(1 - SSIM)/2`` is
clamped to [0,1]. Both terms are averaged over the colour channels, giving one map per image pair.

Speed (the objective runs this for every source at every scale): the 3x3 mean is a separable sum
of shifted slices with its adjoint as the backward (:func:`box_mean3`, about twice as fast as
``avg_pool2d`` on the CPU, equal to it up to float rounding), and the target's own window
statistics (``μ_y``, ``E[y²]``) can be computed once per target (:func:`target_statistics`) and
shared by every source compared against it (``photometric_error(..., stats=...)``).

Pure tensor functions; depends on nothing of the project.
"""

from __future__ import annotations

from typing import NamedTuple, Optional

import torch
import torch.nn.functional as F

__all__ = ["SSIM_C1", "SSIM_C2", "box_mean3", "TargetStatistics", "target_statistics", "ssim",
           "photometric_error"]

SSIM_C1 = 0.01 ** 2
SSIM_C2 = 0.03 ** 2


def _check_pair(x: torch.Tensor, y: torch.Tensor) -> None:
    if x.shape != y.shape or x.dim() != 4:
        raise ValueError(f"images of shapes {tuple(x.shape)} and {tuple(y.shape)}: expected two "
                         "(B,C,H,W) tensors of the same shape")
    if x.shape[-1] < 2 or x.shape[-2] < 2:
        raise ValueError(f"image of shape {tuple(x.shape)}: reflection padding needs H, W >= 2")


def _box_sum3(a: torch.Tensor) -> torch.Tensor:
    """Sum over every 3x3 window ("valid"): (...,H,W) -> (...,H-2,W-2)."""
    rows = a[..., :-2] + a[..., 1:-1] + a[..., 2:]
    return rows[..., :-2, :] + rows[..., 1:-1, :] + rows[..., 2:, :]


class _BoxMean3(torch.autograd.Function):
    """The 3x3 mean of a padded map; backward: the same window sum of the zero-padded gradient
    (the adjoint of a "valid" correlation with a symmetric kernel)."""

    @staticmethod
    def forward(ctx, padded: torch.Tensor) -> torch.Tensor:  # type: ignore[override]
        return _box_sum3(padded) * (1.0 / 9.0)

    @staticmethod
    def backward(ctx, grad: torch.Tensor) -> torch.Tensor:  # type: ignore[override]
        return _box_sum3(F.pad(grad, (2, 2, 2, 2))) * (1.0 / 9.0)


def box_mean3(padded: torch.Tensor) -> torch.Tensor:
    """``avg_pool2d(padded, 3, 1)``: the mean of every 3x3 window, (B,C,H+2,W+2) -> (B,C,H,W)."""
    if padded.requires_grad:
        return _BoxMean3.apply(padded)
    return _box_sum3(padded) * (1.0 / 9.0)


class TargetStatistics(NamedTuple):
    """A target's window statistics for :func:`ssim`: ``padded`` (B,C,H+2,W+2) the reflection-
    padded image, ``mu`` (B,C,H,W) its 3x3 means, ``sigma`` (B,C,H,W) its 3x3 variances."""

    padded: torch.Tensor
    mu: torch.Tensor
    sigma: torch.Tensor

    def repeat(self, times: int) -> "TargetStatistics":
        """The statistics of the target repeated ``times`` along the batch dimension."""
        return TargetStatistics(*(t.repeat(times, 1, 1, 1) for t in self))


def target_statistics(y: torch.Tensor) -> TargetStatistics:
    """:class:`TargetStatistics` of ``y`` (B,C,H,W), computed once and shared by every image
    compared against it."""
    y_pad = F.pad(y, (1, 1, 1, 1), mode="reflect")
    mu_y = box_mean3(y_pad)
    return TargetStatistics(padded=y_pad, mu=mu_y, sigma=box_mean3(y_pad * y_pad) - mu_y * mu_y)


def ssim(x: torch.Tensor, y: torch.Tensor,
         stats: Optional[TargetStatistics] = None) -> torch.Tensor:
    """SSIM dissimilarity map ``(1 - SSIM(x, y)) / 2`` clamped to [0,1]: (B,C,H,W) -> (B,C,H,W).

    Local statistics are means over the 3x3 window around each pixel of the reflection-padded
    images: ``μ`` (mean), ``σ²`` (mean of squares minus squared mean), ``σ_xy``;
    ``SSIM = (2 μx μy + C1)(2 σxy + C2) / ((μx² + μy² + C1)(σx² + σy² + C2))``. ``stats``: ``y``'s
    statistics from :func:`target_statistics` (then ``y`` itself is not read again).
    """
    _check_pair(x, y)
    if stats is None:
        stats = target_statistics(y)
    x_pad = F.pad(x, (1, 1, 1, 1), mode="reflect")
    mu_x = box_mean3(x_pad)
    mu_y = stats.mu
    sigma_x = box_mean3(x_pad * x_pad) - mu_x * mu_x
    sigma_xy = box_mean3(x_pad * stats.padded) - mu_x * mu_y
    numerator = (2 * mu_x * mu_y + SSIM_C1) * (2 * sigma_xy + SSIM_C2)
    denominator = (mu_x * mu_x + mu_y * mu_y + SSIM_C1) * (sigma_x + stats.sigma + SSIM_C2)
    return torch.clamp((1 - numerator / denominator) / 2, 0, 1)


def photometric_error(pred: torch.Tensor, target: torch.Tensor, alpha: float = 0.85,
                      stats: Optional[TargetStatistics] = None) -> torch.Tensor:
    """``PE = α mean_c[(1 - SSIM)/2] + (1 - α) mean_c |pred - target|``: (B,C,H,W) x2 -> (B,1,H,W).

    ``stats``: the target's :func:`target_statistics` when several images are compared with it."""
    if not 0.0 <= alpha <= 1.0:
        raise ValueError(f"alpha = {alpha}: must lie in [0, 1]")
    _check_pair(pred, target)
    l1 = (pred - target).abs().mean(1, keepdim=True)
    if alpha == 0.0:
        return l1
    return alpha * ssim(pred, target, stats).mean(1, keepdim=True) + (1 - alpha) * l1
